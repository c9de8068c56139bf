"""Hardening: bad input refused early with one line, resource limits, escaped
reports, output folders that never mix two runs (interrupts: test_resume.py)."""

from __future__ import annotations

import json
import os
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from flightopt.cli import cli

EXE = shutil.which("flightopt") or str(Path(sys.executable).with_name("flightopt"))


def run(*args):
    return CliRunner().invoke(cli, list(map(str, args)))


def test_only_the_needed_forecast_times_are_read(tmp_path):
    """Nine 3-hourly steps; a 4-hour window needs three of them (the bracket):
    the others are never decoded, and files outside are skipped."""
    from flightopt import weather
    from flightopt.weather.synthetic import moving_jet, write_grib2

    t0 = np.datetime64("2011-01-15T00:00", "s")
    times = [t0 + np.timedelta64(3 * k, "h") for k in range(9)]
    field = moving_jet(float(t0.astype(np.int64)))
    one = tmp_path / "all.grib2"
    write_grib2(str(one), times, [250, 300], np.arange(60.0, 39.0, -2.0), np.arange(-40.0, 1.0, 2.0), field)
    full = weather.load([str(one)])
    cut = weather.load([str(one)], time_window=("2011-01-15T04:00Z", "2011-01-15T08:00Z"))
    assert full.times.size == 9 and cut.times.size == 3
    assert str(cut.times[0]) == "2011-01-15T03:00:00" and str(cut.times[-1]) == "2011-01-15T09:00:00"
    assert cut.data.nbytes * 3 == full.data.nbytes
    t = float(np.datetime64("2011-01-15T05:30", "s").astype(np.int64))
    np.testing.assert_allclose(np.stack(cut.interp(50.0, -20.0, 27000.0, t)),
                               np.stack(full.interp(50.0, -20.0, 27000.0, t)), rtol=1e-12)
    files = []
    for k, tk in enumerate(times):
        p = tmp_path / f"f{k}.grib2"
        write_grib2(str(p), [tk], [250, 300], np.arange(60.0, 39.0, -2.0), np.arange(-40.0, 1.0, 2.0), field)
        files.append(str(p))
    cut2 = weather.load(files, time_window=("2011-01-15T04:00Z", "2011-01-15T08:00Z"))
    assert [str(x) for x in cut2.times] == [str(x) for x in cut.times]
    assert len(cut2.sources) == 3


def test_oversized_grids_are_refused_up_front(tmp_path, monkeypatch):
    from flightopt import simulate
    from flightopt.errors import ResourceError
    from flightopt.scenario import load_scenario

    sc = load_scenario("demo", check=False)
    # 1 NM steps over a 7,000 NM route (Dubai -> Los Angeles): refused before anything is allocated
    far = sc.model_copy(update={"start": sc.start.model_copy(update={"airport": None, "lat": 25.25, "lon": 55.36}),
                                "end": sc.end.model_copy(update={"airport": None, "lat": 33.94, "lon": -118.41})})
    with pytest.raises(ResourceError, match=r"grid of .* segments .* MB, over the 1,024 MB budget.*"
                                            r"FLIGHTOPT_MEMORY_BUDGET_MB"):
        far.grid_model(step_nm=1.0)
    assert far.grid_model().n_seg > 100                  # the default 50 NM steps are fine
    # the ADM check counts the grid too; the budget is an environment variable
    monkeypatch.setenv("FLIGHTOPT_MEMORY_BUDGET_MB", "3")
    with pytest.raises(ResourceError, match=r"and its ADM \(16 levels\): 3,561 nodes need about \d+ MB, over the 3 MB"):
        simulate.context(sc)
    monkeypatch.setenv("FLIGHTOPT_MEMORY_BUDGET_MB", "lots")
    with pytest.raises(ResourceError, match="not a number"):
        sc.grid_model()
    # the CLI: one line, exit code 2
    monkeypatch.setenv("FLIGHTOPT_MEMORY_BUDGET_MB", "1")
    r = run("grid", "--scenario", "demo", "--step-nm", "1")
    assert r.exit_code == 2 and r.output.startswith("error: ") and "budget" in r.output


def test_report_escapes_user_strings(tmp_path):
    """A scenario named like a script renders as text in report.html."""
    from flightopt import simulate
    from flightopt.report.html import demo_report
    from flightopt.scenario import load_scenario

    sc = load_scenario("demo", check=False)
    evil = "<script>alert(1)</script>"
    sc = sc.model_copy(update={"name": evil, "description": evil})
    ctx = simulate.context(sc)
    opt = {"ci": 30.0, "fuel_kg": 1.0, "time_s": 2.0, "total_cost_kg": 3.0, "baseline": None,
           "improvement_pct": None, "route": evil, "evaluations": 1, "wall_s": 0.1}
    rows = [{"k": 0, "window_start_utc": "2011-01-15T19:00:00Z", "window_end_utc": "2011-01-15T19:00:20Z",
             "status": "filled", "arrival_utc": "2011-01-15T19:00:10Z", "fuel_kg": 1.0, "total_cost_kg": 2.0,
             "route": evil}]
    rs = {"filled": 1, "windows": 1, "rta0_utc": evil, "evaluations": 1, "wall_s": 0.1}
    path = demo_report(str(tmp_path / "r.html"), scenario=sc, ctx=ctx, opt=opt, rta_summary=rs, rta_rows=rows,
                       images={}, forecast={"sources": [evil], "times": [evil], "levels_hpa": [100, 750]},
                       wall={evil: 1.0})
    html = Path(path).read_text()
    assert "<script>" not in html and "&lt;script&gt;alert(1)&lt;/script&gt;" in html


# pickle only between a process and the plotting workers it forked, over anonymous pipes (never a file)
PICKLE_OVER_PIPES = {"report/parallel.py"}


def test_no_eval_or_pickle_of_user_files():
    src = Path(__file__).resolve().parents[1] / "src" / "flightopt"
    for p in src.rglob("*.py"):
        text = p.read_text()
        rel = p.relative_to(src).as_posix()
        for bad in ("import pickle", "pickle.load", "allow_pickle=True", " eval(", "marshal.load", "yaml.load("):
            if rel in PICKLE_OVER_PIPES and "pickle" in bad:
                assert "open(" not in text.replace("fdopen(", ""), "the pipe module opens no files"
                continue
            assert bad not in text, (p, bad)


def test_experiments_journal_finished_runs(tmp_path):
    out = tmp_path / "e"
    args = ["experiment", "ga", "--scenario", "demo", "--cis", "30", "--runs", 2, "--generations", 15, "--out", out]
    r = run(*args)
    assert r.exit_code == 0, r.output
    lines = (out / "runs.jsonl").read_text().splitlines()
    assert len(lines) == 2
    first = (out / "ga_runs.csv").read_text()
    # a killed experiment: the second run's line cut in half; the rerun redoes only that run
    (out / "runs.jsonl").write_text(lines[0] + "\n" + lines[1][:40])
    r = run(*args)
    assert r.exit_code == 0, r.output
    assert (out / "ga_runs.csv").read_text().split("\n")[1].split(",")[:4] == first.split("\n")[1].split(",")[:4]
    tc = lambda text: [row.split(",")[3] for row in text.strip().split("\n")[1:]]  # noqa: E731
    assert tc((out / "ga_runs.csv").read_text()) == tc(first)
    r = run("experiment", "ga", "--scenario", "demo", "--cis", "30", "--runs", 2, "--generations", 16, "--out", out)
    assert r.exit_code == 2 and "other settings" in r.output
    out2 = tmp_path / "r"
    r = run("experiment", "rta", "--scenario", "demo", "--variants", "1", "--runs", 1, "--generations", 10,
            "--out", out2)
    assert r.exit_code == 0, r.output
    before = (out2 / "rta_experiment.csv").read_text()
    r = run("experiment", "rta", "--scenario", "demo", "--variants", "1", "--runs", 1, "--generations", 10,
            "--out", out2)
    assert r.exit_code == 0 and (out2 / "rta_experiment.csv").read_text().split(",")[:8] == before.split(",")[:8]


@pytest.mark.parametrize("value", ["nan", "inf", "-inf", "NaN"])
def test_non_finite_numbers_are_refused_everywhere(tmp_path, monkeypatch, value):
    """#24 class 6: NaN and infinity in options, scenario files, plan files and
    environment variables: one line naming the field, exit 2 / a typed error."""

    from flightopt.errors import PlanError, ResourceError, ScenarioError
    from flightopt.plan import FlightPlan
    from flightopt.resources import budget_bytes
    from flightopt.scenario import parse_scenario

    for args, field in ((["optimize", "--scenario", "demo", "--ci", value, "--out", tmp_path / "o"], "--ci"),
                        (["aircraft", "point", "B77W", "--mass-kg", value, "--alt-ft", "35000", "--mach", "0.84"],
                         "--mass-kg"),
                        (["grid", "--scenario", "demo", "--max-dev-nm", value], "--max-dev-nm"),
                        (["rta", "--scenario", "demo", "--window-s", value, "--out", tmp_path / "r"], "--window-s")):
        r = run(*args)
        assert r.exit_code == 2 and field in r.stderr and ("finite" in r.stderr or "not in the range" in r.stderr), \
            (args, r.output)
    toml = ('name = "x"\n[aircraft]\ntype = "B77W"\n[start]\nairport = "EGLL"\nmass_kg = 300000\nfuel_kg = 90000\n'
            'time_utc = 2011-01-15T12:00:00Z\n[end]\nairport = "KJFK"\n[cost]\nci = VALUE\n').replace("VALUE", value.lower())
    with pytest.raises(ScenarioError, match="cost.ci: Input should be a finite number"):
        parse_scenario(toml, "x.toml")
    plan = json.loads(run("plan", "ort", "--scenario", "demo", "--alt-ft", "35000", "--mach", "0.84", "--out",
                          tmp_path / "p.json").exit_code == 0 and (tmp_path / "p.json").read_text())
    for key in ("cruise_mach", "cruise_alt_ft"):
        bad = json.loads(json.dumps(plan))
        bad["vertical"][key][1] = float(value)
        with pytest.raises(PlanError, match=f"vertical.{key} must be a list of finite numbers"):
            FlightPlan.from_dict(bad, "p.json")
    bad = json.loads(json.dumps(plan))
    bad["vertical"]["final_mach"] = float(value)
    with pytest.raises(PlanError, match="vertical.final_mach must be a number"):
        FlightPlan.from_dict(bad, "p.json")
    monkeypatch.setenv("FLIGHTOPT_MEMORY_BUDGET_MB", value)
    with pytest.raises(ResourceError, match="must be a finite number > 0 MB"):
        budget_bytes()


@pytest.mark.parametrize("change, message", [
    (("mass_kg = 300000", "mass_kg = 400000"), "start mass 400000 kg exceeds MTOW"),
    (("fuel_kg = 90000", "fuel_kg = 250000"), "exceeds the aircraft's maximum fuel"),
    (("mass_kg = 300000", "mass_kg = 150000"), "is below OEW"),
    (('type = "B77W"', 'type = "ZZ99"'), "aircraft: aircraft type 'ZZ99' is not covered"),
])
def test_scenario_checks_come_before_any_work(tmp_path, change, message):
    """#24 class 7: masses against the aircraft and unknown types are refused by
    `scenario show` and `plan ort` (not only once a simulation starts)."""
    toml = ('name = "x"\n[aircraft]\ntype = "B77W"\n[start]\nairport = "EGLL"\nmass_kg = 300000\nfuel_kg = 90000\n'
            'time_utc = 2011-01-15T12:00:00Z\n[end]\nairport = "KJFK"\n').replace(*change)
    p = tmp_path / "s.toml"
    p.write_text(toml)
    for args in (["scenario", "show", p], ["plan", "ort", "--scenario", p, "--alt-ft", "35000", "--mach", "0.84",
                                           "--out", tmp_path / "p.json"]):
        r = run(*args)
        assert r.exit_code == 2 and message in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.output
    assert not (tmp_path / "p.json").exists()


def test_rta_bad_windows_refused_before_work_and_run_json(tmp_path):
    for args, message in ((["--windows", "4"], "--windows 4 must be odd"),
                          (["--window-list", "2011-01-15T19:00Z/2011-01-15T18:59Z"], "the end must be after the start"),
                          (["--window-list", "tomorrow/later"], "is not a UTC time")):
        out = tmp_path / "r"
        r = run("rta", "--scenario", "demo", *args, "--out", out)
        assert r.exit_code == 2 and message in r.stderr, r.output
        assert not out.exists()                                  # no run.json left behind


@pytest.mark.parametrize("command", ["optimize", "rta"])
def test_refused_runs_leave_nothing_behind(tmp_path, command):
    """#24 class 7: the scenario with every command-line option applied (via
    points on the grid, forecast files, masses, aircraft) is checked before
    run.json is written: a refused run leaves no folder."""
    cases = ((["--via", "10,10"], "via point '1000N01000E'"),
             (["--weather", str(tmp_path / "none.grib2")], "none.grib2"),
             (["--mass-kg", "400000"], "exceeds MTOW"),
             (["--aircraft", "ZZ99"], "aircraft type 'ZZ99' is not covered"),
             (["--to", "KJFK"], "--to needs --from"))
    for k, (args, message) in enumerate(cases):
        out = tmp_path / f"o{k}"
        r = run(command, "--scenario", "demo", *args, "--out", out)
        assert r.exit_code == 2 and message in r.stderr and len(r.stderr.strip().splitlines()) <= 2, r.output
        assert not out.exists(), (args, os.listdir(out))


def test_flight_options_beside_a_scenario_replace_its_values(tmp_path):
    """--aircraft/--departure/--mass-kg/--fuel-kg/--weather with --scenario are
    applied, not ignored."""
    from flightopt.cli._helpers import scenario_of

    src = Path(__file__).resolve().parents[1] / "src" / "flightopt" / "data" / "gfs_2011011512_uvt_100-750hPa_2p5deg.grib2"
    wx = shutil.copy(src, tmp_path / "wx.grib2")
    o = {"scenario_name": "demo", "mass_kg": 290000.0, "fuel_kg": 95000.0, "departure": "2011-01-15T13:00Z",
         "weather_files": [str(wx)], "aircraft_type": "B77W"}
    sc = scenario_of(o)
    assert (sc.start.mass_kg, sc.start.fuel_kg) == (290000.0, 95000.0)
    assert sc.start.time_utc.isoformat().startswith("2011-01-15T13:00")
    assert sc.weather_paths() == [str(wx)]
    base = scenario_of({"scenario_name": "demo"})
    assert base.start.mass_kg != 290000.0 and base.weather_paths() != [str(wx)]


def test_os_and_encoding_errors_are_one_line(tmp_path):
    """#24 class 5: unreadable or non-UTF-8 inputs, pathologically nested JSON,
    outputs that cannot be written, a truncated checkpoint: one error line
    naming the path, exit 2, no traceback."""
    bad_toml = tmp_path / "bad.toml"
    bad_toml.write_bytes(b'name = "\xff\xfe"\n')
    bad_json = tmp_path / "bad.json"
    bad_json.write_bytes(b'{"format": "\xff"}')
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100_000 + "]" * 100_000)
    ok_plan = tmp_path / "p.json"
    assert run("plan", "ort", "--scenario", "demo", "--alt-ft", "35000", "--mach", "0.84", "--out", ok_plan).exit_code == 0
    cases = [
        (["scenario", "show", bad_toml], f"{bad_toml}: not UTF-8 text"),
        (["simulate", "--scenario", "demo", "--plan", bad_json, "--out", tmp_path / "s"], f"{bad_json}: not UTF-8 text"),
        (["dp", "--scenario", "demo", "--plan", bad_json, "--out", tmp_path / "d"], f"{bad_json}: not UTF-8 text"),
        (["simulate", "--scenario", "demo", "--plan", deep, "--out", tmp_path / "s"], "nested too deeply"),
        (["track", "info", deep], "nested too deeply"),
        (["simulate", "--scenario", "demo", "--plan", tmp_path, "--out", tmp_path / "s"], "Invalid value for '--plan'"),
        (["plan", "ort", "--scenario", "demo", "--alt-ft", "35000", "--mach", "0.84", "--out",
          tmp_path / "missing" / "p.json"], f"{tmp_path / 'missing' / 'p.json'}: No such file or directory"),
        (["simulate", "--scenario", "demo", "--plan", ok_plan, "--out", "/proc/flightopt-test/out"],
         "/proc/flightopt-test"),
    ]
    for args, message in cases:
        r = run(*args)
        assert r.exit_code == 2 and message in r.stderr and "Traceback" not in r.output, (args, r.output)
        assert r.stderr.startswith("error: "), r.stderr
    out = tmp_path / "run"
    r = run("optimize", "--scenario", "demo", "--generations", 100_000, "--checkpoint-every", 5, "--max-wall-s", 0.5,
            "--no-plots", "--out", out)
    ck = out / "checkpoint.npz"
    assert r.exit_code == 0 and ck.exists(), r.output       # stopped by the deadline: the checkpoint is kept
    ck.write_bytes(ck.read_bytes()[:100])                   # truncated, then resumed
    r = run("optimize", "--resume", out)
    assert r.exit_code == 2 and "not a readable flightopt checkpoint" in r.stderr and "Traceback" not in r.output, \
        r.output


def test_an_output_folder_never_mixes_two_runs(tmp_path):
    """#24 class 4: a folder holding another run's files is refused (its
    checkpoint and run.json stay), unless --force, which replaces flightopt's
    own outputs only."""
    out = tmp_path / "o"
    assert run("optimize", "--scenario", "demo", "--generations", 100_000, "--checkpoint-every", 5, "--max-wall-s", 0.4,
               "--out", out).exit_code == 0
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    assert "checkpoint.npz" in before                               # a stopped, resumable run
    for args in (["optimize", "--scenario", "demo", "--generations", 5], ["rta", "--scenario", "demo", "--windows", 3,
                                                                          "--generations", 5]):
        r = run(*args, "--out", out)
        assert r.exit_code == 2 and "holds files of another run" in r.stderr and "--resume" in r.stderr, r.output
        assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == before   # nothing touched
    r = run("rta", "--scenario", "demo", "--windows", 3, "--generations", 5, "--no-plots", "--out", out, "--force")
    assert r.exit_code == 0, r.output
    names = {p.name for p in out.iterdir()}
    assert "rta_options.csv" in names and not names & {"plan.json", "convergence.csv", "checkpoint.npz", "map.png"}
    (out / "notes.txt").write_text("mine")
    r = run("optimize", "--scenario", "demo", "--generations", 5, "--out", out, "--force")
    assert r.exit_code == 2 and "also holds notes.txt" in r.stderr
    assert (out / "notes.txt").read_text() == "mine" and (out / "rta_options.csv").exists()


def test_simulate_dp_and_reference_never_mix_two_runs_in_one_folder(tmp_path):
    out = tmp_path / "o"
    assert run("optimize", "--scenario", "demo", "--generations", 5, "--no-polish", "--no-plots", "--out", out).exit_code == 0
    plan = tmp_path / "plan.json"
    plan.write_text((out / "plan.json").read_text())
    for args in (["simulate", "--scenario", "demo", "--plan", plan], ["dp", "--scenario", "demo", "--plan", plan],
                 ["reference", "--track", "src/flightopt/data/fr24_wk24_lszh_mmun_20240406.json", "--aircraft",
                  "A343", "--scenario", "wk24", "--generations", 2]):
        before = sorted(p.name for p in out.iterdir())
        r = run(*args, "--out", out)
        assert r.exit_code == 2 and "holds files of another run" in r.output, (args[0], r.output)
        assert sorted(p.name for p in out.iterdir()) == before           # nothing touched
    r = run("simulate", "--scenario", "demo", "--plan", plan, "--no-plots", "--out", out, "--force")
    assert r.exit_code == 0, r.output
    assert not (out / "convergence.csv").exists() and (out / "navlog.csv").exists()   # the old run's files gone
    (out / "mine.txt").write_text("a user's file")
    r = run("dp", "--scenario", "demo", "--plan", plan, "--out", out, "--force")
    assert r.exit_code == 2 and "mine.txt" in r.output and (out / "mine.txt").exists()

