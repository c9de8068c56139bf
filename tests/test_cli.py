import json
import shutil
import subprocess
import sys

import pytest
from click.testing import CliRunner

from flightopt.cli import cli

from conftest import shared_file


def run(*args):
    return CliRunner().invoke(cli, list(map(str, args)))


def test_weather_info_json_on_both_gfs_files():
    for name in ("gfs_2011011012_f120_2p5deg.grib2", "gfs_2011100800_f072_2p5deg.grib2"):
        r = run("weather", "info", shared_file(name), "--json")
        assert r.exit_code == 0, r.output
        info = json.loads(r.output)
        assert set(info) >= {"variables", "levels_hpa", "lat", "lon", "times"}
        assert info["variables"] == ["T", "U", "V"] and len(info["levels_hpa"]) == 26
        assert info["lat"] == [-90.0, 90.0, 2.5] and info["lon"] == [0.0, 357.5, 2.5]


def test_weather_info_table_embedded():
    r = run("weather", "info")
    assert r.exit_code == 0
    assert "levels (hPa)" in r.output and "2011-01-15T12:00:00Z" in r.output


def test_cmc_file_refused_with_one_line_and_exit_2():
    r = run("weather", "info", shared_file("cmc_reg_wind_300hPa_ps60km_2010052400_p012.grib1"))
    assert r.exit_code == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1
    assert "grid type polar_stereographic is not supported; need regular_ll" in lines[0]
    assert "Traceback" not in r.output


def test_missing_file_exit_2():
    r = run("weather", "info", "/no/such/file.grib2")
    assert r.exit_code == 2
    assert r.stderr.strip() == "error: /no/such/file.grib2: file not found"


def test_bench_weather_prints_result_line():
    r = run("bench", "weather", "--points", "20000")
    assert r.exit_code == 0, r.output
    last = r.output.strip().splitlines()[-1]
    assert last.startswith("RESULT interp_points_per_s=") and "scalar_points_per_s=" in last


@pytest.mark.parametrize("cmd", [[], ["weather"], ["weather", "info"], ["bench"], ["bench", "weather"], ["bench", "adm"], ["demo"], ["grid"], ["scenario"], ["scenario", "list"], ["scenario", "show"], ["aircraft"], ["aircraft", "info"], ["aircraft", "point"], ["aircraft", "compare"], ["aircraft", "envelope"], ["bench", "aircraft"], ["plan"], ["plan", "ort"], ["simulate"], ["bench", "simulate"], ["optimize"], ["experiment"], ["experiment", "ga"], ["rta"], ["experiment", "rta"]])
def test_every_command_has_help(cmd):
    r = run(*cmd, "--help")
    assert r.exit_code == 0
    if cmd and cmd[-1] not in ("weather", "bench", "scenario", "aircraft", "plan", "experiment") or cmd[:1] == ["bench"] and len(cmd) == 2:
        assert "Example:" in r.output


def test_console_script_installed():
    exe = shutil.which("flightopt") or str(__import__("pathlib").Path(sys.executable).with_name("flightopt"))
    out = subprocess.run([exe, "weather", "info", "--json"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["times"] == ["2011-01-15T12:00:00Z"]


def test_the_quick_exit_keeps_every_byte_and_status(tmp_path):
    """The console script leaves with os._exit after its atexit handlers and a
    flush (cli._leave): piped output complete, files written, exit codes kept,
    the same as the normal exit."""
    import os

    from flightopt.scenario import load_scenario
    from flightopt.workflows.simulate import orthodrome

    exe = shutil.which("flightopt") or str(__import__("pathlib").Path(sys.executable).with_name("flightopt"))
    plan = tmp_path / "p.json"
    plan.write_text(orthodrome(load_scenario("demo", check_weather=False), 35000, 0.84).to_json())
    outs = {}
    for normal in ("0", "1"):
        env = dict(os.environ, FLIGHTOPT_NORMAL_EXIT=normal)
        sim = subprocess.run([exe, "simulate", "--scenario", "demo", "--plan", plan, "--out", tmp_path / normal],
                             env=env, capture_output=True, text=True, timeout=300)
        bad = subprocess.run([exe, "simulate", "--scenario", "nope", "--plan", plan, "--out", tmp_path / "x"],
                             env=env, capture_output=True, text=True, timeout=300)
        outs[normal] = (sim.returncode, sim.stdout.replace(str(tmp_path / normal), "OUT"), bad.returncode,
                        bad.stderr, {f: (tmp_path / normal / f).read_bytes() for f in ("summary.json",
                                                                                    "trajectory.csv", "navlog.csv")},
                        (tmp_path / normal / "profile.png").stat().st_size > 10_000)
    assert outs["0"] == outs["1"]
    rc, stdout, bad_rc, bad_err, _, png = outs["0"]
    assert rc == 0 and "wrote" in stdout and "total cost" in stdout and png
    assert bad_rc == 2 and bad_err.startswith("error: nope")


def test_grid_command_json_and_geojson(tmp_path):
    gj = tmp_path / "g.geojson"
    r = run("grid", "--scenario", "tsc601", "--json", "--geojson", gj)
    assert r.exit_code == 0, r.output
    info = json.loads(r.output)
    assert {k: info[k] for k in ("segments", "nodes_total", "max_across")} == {
        "segments": 55, "nodes_total": 3056, "max_across": 101}
    assert info["ort_nm"] == pytest.approx(2712.4, abs=0.1) and info["segment_nm"] < 50
    assert json.loads(gj.read_text())["type"] == "FeatureCollection"
    r = run("grid", "--scenario", "tsc601", "--max-dev-nm", "250", "--lateral-step-nm", "20",
            "--max-lateral-steps", "1", "--json")
    assert json.loads(r.output)["nodes_total"] == 1148


def test_grid_command_bad_scenario_exit_2(tmp_path):
    r = run("grid", "--scenario", "nosuch")
    assert r.exit_code == 2 and "not a bundled scenario" in r.stderr
    p = tmp_path / "bad.toml"
    p.write_text('name = "x"\n[aircraft]\ntype = "B77W"\ncolour = "red"\n')
    r = run("grid", "--scenario", p)
    assert r.exit_code == 2
    assert len(r.stderr.strip().splitlines()) == 1 and "unknown key 'aircraft.colour'" in r.stderr


def test_scenario_list_and_show():
    r = run("scenario", "list")
    assert r.exit_code == 0 and all(n in r.output for n in ("demo", "aal107", "swr40", "tsc601", "wk24"))
    r = run("scenario", "show", "demo", "--json")
    assert r.exit_code == 0 and json.loads(r.output)["aircraft"]["type"] == "B77W"


def test_bench_adm_prints_result_line():
    r = run("bench", "adm", "--lookups", "20000")
    assert r.exit_code == 0, r.output
    last = r.output.strip().splitlines()[-1]
    assert last.startswith("RESULT grids=4 nodes=2180,1148,3056,1556 max_abs_diff=")
    kv = dict(x.split("=") for x in last.split()[1:])
    assert float(kv["max_abs_diff"]) < 1e-10
    assert float(kv["lookup_speedup"]) > 1.0


def test_aircraft_point_json():
    r = run("aircraft", "point", "B77W", "--mass-kg", "300000", "--alt-ft", "35000", "--mach", "0.84", "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    for k in ("backend", "drag_n", "thrust_mcmb_n", "thrust_mcrz_n", "thrust_idle_n", "fuel_flow_kgh",
              "specific_range_nm_per_kg", "ceiling_ft", "mach_min", "mach_max"):
        assert k in d
    assert d["backend"] == "ps" and 35000 <= d["ceiling_ft"] <= 38000
    assert d["thrust_mcmb_n"] > d["thrust_mcrz_n"] > d["drag_n"] > d["thrust_idle_n"] > 0
    r = run("aircraft", "point", "B77W", "--mass-kg", "300000", "--alt-ft", "35000", "--mach", "0.84",
            "--backend", "openap", "--json")
    d = json.loads(r.output)
    assert d["ceiling_ft"] is None and d["mach_min"] is None


def test_aircraft_compare_shows_both_backends():
    r = run("aircraft", "compare", "B77W", "--mass-kg", "290000", "--alt-ft", "35000", "--mach", "0.84")
    assert r.exit_code == 0, r.output
    assert "ps" in r.output and "openap" in r.output and "19.96" in r.output and "14.89" in r.output


def test_aircraft_info_and_envelope(tmp_path):
    r = run("aircraft", "info", "A343", "--json")
    assert r.exit_code == 0 and json.loads(r.output)["n_engines"] == 4
    png = tmp_path / "env.png"
    r = run("aircraft", "envelope", "B77W", "--mass-kg", "300000", "--png", png)
    assert r.exit_code == 0, r.output
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("args, msg", [
    (["point", "B77X", "--mass-kg", "3e5", "--alt-ft", "35000", "--mach", "0.84"], "close names: "),
    (["point", "B77W", "--mass-kg", "4e5", "--alt-ft", "35000", "--mach", "0.84"], "above the B77W MTOW"),
    (["point", "B77W", "--mass-kg", "1e5", "--alt-ft", "35000", "--mach", "0.84"], "below the B77W OEW"),
    (["point", "B77W", "--mass-kg", "3e5", "--alt-ft", "55000", "--mach", "0.84"], "altitude 55000 ft is outside 0 .. 43100 ft"),
    (["point", "B77W", "--mass-kg", "3e5", "--alt-ft", "35000", "--mach", "0.95"], "Mach 0.95 is outside 0.2 .. 0.89"),
])
def test_aircraft_bad_input_exit_2(args, msg):
    r = run("aircraft", *args)
    assert r.exit_code == 2 and msg in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_bench_aircraft_result_line():
    r = run("bench", "aircraft", "--points", "20000")
    assert r.exit_code == 0, r.output
    assert r.output.strip().splitlines()[-1].startswith("RESULT points_per_s=")


def test_aircraft_point_bada4_dummy():
    pytest.importorskip("pyBADA")
    r = run("aircraft", "point", "Dummy-TWIN", "--backend", "bada4", "--mass-kg", "52000", "--alt-ft", "35000",
            "--mach", "0.78", "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    assert d["backend"] == "bada4" and "pyBADA" in d["backend_version"]
    assert d["drag_n"] == pytest.approx(33_537, abs=1) and d["fuel_flow_kgh"] == pytest.approx(0.6045 * 3600, abs=1)
    r = run("aircraft", "info", "Dummy-TWIN", "--backend", "bada4", "--bada-version", "4.3")
    assert r.exit_code == 2 and "BADA 4 version '4.3' not found" in r.stderr


def test_plan_ort_and_simulate(tmp_path):
    plan = tmp_path / "plan.json"
    r = run("plan", "ort", "--scenario", "demo", "--alt-ft", "35000", "--mach", "0.84", "--out", plan)
    assert r.exit_code == 0, r.output
    out = tmp_path / "sim"
    r = run("simulate", "--scenario", "demo", "--plan", plan, "--out", out)
    assert r.exit_code == 0, r.output
    s = json.loads((out / "summary.json").read_text())
    for k in ("fuel_kg", "time_s", "total_cost_kg", "valid", "reason", "toc", "eoc", "tod"):
        assert k in s
    assert s["valid"] and s["backend"] == "ps"
    lines = (out / "trajectory.csv").read_text().splitlines()
    assert lines[0] == ("time_utc,time_s,dist_nm,lat,lon,alt_ft,cas_kt,tas_kt,mach,gs_kt,mass_kg,fuel_flow_kgh,"
                        "phase")
    phases = {line.rsplit(",", 1)[1] for line in lines[1:]}
    assert {"climb", "cruise", "descent"} <= phases
    assert (out / "profile.png").read_bytes()[:4] == b"\x89PNG"


def test_simulate_bad_plan_exit_2(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "flightopt-plan/1", "lateral": {"offsets": [0, 5, 0]}, "vertical": {}}')
    r = run("simulate", "--scenario", "demo", "--plan", bad, "--out", tmp_path / "o")
    assert r.exit_code == 2 and "vertical: keys must be" in r.stderr
    r = run("plan", "ort", "--scenario", "demo", "--alt-ft", "35500", "--mach", "0.84", "--out", tmp_path / "p.json")
    assert r.exit_code == 2 and "multiple of 1,000 ft" in r.stderr


def test_bench_simulate_result_line():
    r = run("bench", "simulate", "--plans", "50")
    assert r.exit_code == 0, r.output
    last = r.output.strip().splitlines()[-1]
    assert last.startswith("RESULT plans_per_s=") and "valid_share=" in last and "reference_us_per_plan=" in last


def test_demo_writes_a_self_contained_report(tmp_path):
    """`flightopt demo`: the CI-30 optimisation, the 31 RTA windows and one
    HTML page with every image inlined (no external file, script or font)."""
    import re

    out = tmp_path / "demo-out"
    r = run("demo", "--out", out)
    assert r.exit_code == 0, r.output
    assert "flightopt demo: summary" in r.output and "31/31" in r.output
    for f in ("report.html", "map.png", "optimize/summary.json", "optimize/plan.json", "optimize/map.png",
              "optimize/profile.png", "rta/rta_options.csv", "rta/summary.json", "rta/evolution.png",
              "rta/plans/window_015.plan.json"):
        assert (out / f).exists(), f
    html = (out / "report.html").read_text()
    assert len(re.findall(r'<img [^>]*src="data:image/png;base64,', html)) == 5
    assert not re.search(r'src="(?!data:)', html)                 # nothing loaded from elsewhere
    links = re.findall(r'href="([^"]*)"', html)                    # links only to the demo's own offline pages
    assert links == ["rta/report.html", "optimize/report.html"] and all((out / h).exists() for h in links)
    assert html.count("<tr>") >= 31 + 8 and "great circle" in html and "RTA options" in html
    assert "exact best route (DP, certified)" in html and "exact route for that vertical plan" in r.output


@pytest.mark.parametrize("args, message, hint", [
    (["optimize", "--scenario", "demo", "--generations", "-3"], "Invalid value for '--generations'", "flightopt optimize --help"),
    (["optimize", "--frobnicate"], "No such option '--frobnicate'", "flightopt optimize --help"),
    (["nosuch"], "No such command 'nosuch'", "flightopt --help"),
    (["rta", "--scenario", "demo", "--polish", "--no-polish", "--out", "x"], "--polish and --no-polish: choose one",
     "flightopt rta --help"),
    (["aircraft", "point", "B77W"], "Missing option '--mass-kg'", "flightopt aircraft point --help"),
    (["simulate", "--scenario", "demo", "--plan", "p.json", "--policy", "maybe", "--out", "o"], "Invalid value for '--policy'",
     "flightopt simulate --help"),
])
def test_usage_errors_are_one_error_line_and_a_hint(args, message, hint):
    r = run(*args)
    assert r.exit_code == 2, r.output
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 2 and lines[0].startswith("error: ") and message in lines[0], r.stderr
    assert lines[1] == f"hint: {hint}" and "Usage:" not in r.stderr
