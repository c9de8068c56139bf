"""Batch planning on a 2-worker Dask LocalCluster: failure isolation, a
killed batch resumed, distance-based templates, input errors."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from click.testing import CliRunner

pytest.importorskip("dask.distributed")

from flightopt.scenario import load_scenario, template_nodes  # noqa: E402
from flightopt.workflows import batch  # noqa: E402
from flightopt.cli import cli  # noqa: E402
from flightopt.errors import ScenarioError  # noqa: E402

EXE = shutil.which("flightopt") or str(Path(sys.executable).with_name("flightopt"))
GEN = "120"


def _results(d: Path) -> pd.DataFrame:
    return pd.read_parquet(d / "results.parquet").drop(columns=["wall_s"]).sort_values("id").reset_index(drop=True)


@pytest.fixture(scope="module")
def flights(tmp_path_factory):
    return batch.synthetic_flights(str(tmp_path_factory.mktemp("f") / "flights.csv"), 12, bad=1)


@pytest.fixture(scope="module")
def full(flights, tmp_path_factory):
    out = tmp_path_factory.mktemp("full")
    r = CliRunner().invoke(cli, ["batch", flights, "--out", str(out), "--workers", "2", "--generations", GEN])
    assert r.exit_code == 0, r.output
    return out


def test_eleven_ok_and_one_error_row(full):
    df = _results(full)
    assert len(df) == 12 and (df.status == "ok").sum() == 11
    bad = df[df.status == "error"].iloc[0]
    assert bad.id == "F000" and batch.UNKNOWN_AIRPORT in bad.error and "not a known ICAO code" in bad.error
    ok = df[df.status == "ok"]
    assert (ok.fuel_kg > 1000).all() and (ok.time_s > 1800).all() and ok.route.str.len().gt(10).all()
    for i in ok.id:
        assert (full / "plans" / i / "plan.json").exists() and (full / "plans" / i / "summary.json").exists()
    assert not (full / "plans" / "F000").exists()


def test_in_process_batch_gives_the_cluster_s_results(flights, full, tmp_path):
    """--workers 0 (no cluster, the flights planned here one after another): the same rows as the 2-worker
    cluster's, on the error row and two flights of the same set."""
    few = tmp_path / "few.csv"
    few.write_text("\n".join(Path(flights).read_text().splitlines()[:4]) + "\n")
    r = CliRunner().invoke(cli, ["batch", str(few), "--out", str(tmp_path / "o"), "--workers", "0",
                                 "--generations", GEN])
    assert r.exit_code == 0, r.output
    here = _results(tmp_path / "o")
    assert list(here.id) == ["F000", "F001", "F002"]
    pd.testing.assert_frame_equal(here, _results(full).iloc[:3])


def test_killed_batch_resumes_to_the_same_results(flights, full, tmp_path):
    out = tmp_path / "cut"
    p = subprocess.Popen([EXE, "batch", flights, "--out", str(out), "--workers", "2", "--generations", GEN],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    t0 = time.time()
    n = 0
    while time.time() - t0 < 180:
        if (out / "results.parquet").exists():
            try:
                n = len(pd.read_parquet(out / "results.parquet"))
            except (OSError, ValueError):
                n = 0
            if n >= 4:
                break
        if p.poll() is not None:
            pytest.fail("the batch finished before it could be killed")
        time.sleep(0.05)
    os.kill(p.pid, signal.SIGKILL)               # the client; its cluster's workers go with the session
    p.wait()
    try:
        os.killpg(p.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    partial = pd.read_parquet(out / "results.parquet")
    assert 4 <= len(partial) < 12
    done_before = set(partial.id)
    r = CliRunner().invoke(cli, ["batch", flights, "--out", str(out), "--workers", "2", "--generations", GEN])
    assert r.exit_code == 0, r.output
    assert f"{len(done_before)} done before" in r.output
    pd.testing.assert_frame_equal(_results(out), _results(full))


def test_distance_templates_fit_short_and_long_routes():
    t = template_nodes(60, 50.0)                       # 3,000 NM: as the demo's
    assert t["initial_cruise_node"] == 8 and t["eoc_node"] == 52 and t["change_nodes"][:3] == (8, 13, 18)
    t = template_nodes(7, 49.0)                        # ~340 NM: no change point beyond the initial node
    assert 1 <= t["initial_cruise_node"] < t["eoc_node"] < 7 and len(t["change_nodes"]) <= 1
    t = template_nodes(20, 50.0)                       # 1,000 NM: fewer change points
    assert t["initial_cruise_node"] <= 6 and t["eoc_node"] >= 13 and len(t["change_nodes"]) <= 2


def test_bad_flight_files(tmp_path):
    p = tmp_path / "f.csv"
    p.write_text("id,aircraft,origin,destination,departure_utc,mass_kg,fuel_kg,ci,colour\n")
    with pytest.raises(ScenarioError, match="unknown column.*colour"):
        batch.read_flights(str(p))
    p.write_text("id,aircraft,origin\n")
    with pytest.raises(ScenarioError, match="missing column"):
        batch.read_flights(str(p))
    p.write_text("id,aircraft,origin,destination,departure_utc,mass_kg,fuel_kg,ci\n"
                 "../x,A320,EGLL,LFPG,2011-01-15T12:00Z,60000,8000,30\n")
    with pytest.raises(ScenarioError, match="output folder"):
        batch.read_flights(str(p))
    r = CliRunner().invoke(cli, ["batch", str(tmp_path / "none.csv"), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2 and r.output.startswith("error: ")


def test_rta_mode_and_lat_lon_points(tmp_path):
    p = tmp_path / "f.csv"
    p.write_text("id,aircraft,origin,destination,departure_utc,mass_kg,fuel_kg,ci,windows,window_s\n"
                 'R1,A320,"51.47,-0.45",LEMD,2011-01-15T10:00:00Z,66000,9000,20,5,30\n')
    out = tmp_path / "o"
    s = batch.run(str(p), str(out), mode="rta", workers=0, generations=40)
    assert s["ok"] == 1
    df = pd.read_parquet(out / "results.parquet")
    assert df.windows_filled[0] >= 3
    assert (out / "plans" / "R1" / "rta_options.json").exists()


def test_rta_mode_runs_rtas_local_search_and_never_burns_more(tmp_path):
    """batch --mode rta searches each flight's windows as `rta` does: the GA, then each window's vertical
    local search (never more fuel than the GA alone, --no-polish)."""
    import json

    p = tmp_path / "f.csv"
    p.write_text("id,aircraft,origin,destination,departure_utc,mass_kg,fuel_kg,ci,windows,window_s\n"
                 "R1,A320,EGLL,LEMD,2011-01-15T10:00:00Z,66000,9000,20,3,30\n")
    row = batch.read_flights(str(p))[0]
    fuel = {}
    for polish in (False, True):
        out = tmp_path / str(polish)
        r = batch.plan_row(row, "demo", "rta", 1, str(out), 30, {}, {"polish": polish})
        assert r["status"] == "ok", r["error"]
        fuel[polish] = {w["k"]: w["fuel_kg"] for w in json.loads((out / "plans" / "R1" / "rta_options.json")
                                                               .read_text())}
    assert set(fuel[True]) == set(fuel[False]) and fuel[True]
    assert all(fuel[True][k] <= fuel[False][k] + 1e-9 for k in fuel[True])
    assert any(fuel[True][k] < fuel[False][k] - 1e-6 for k in fuel[True])


def test_a_flight_outside_its_forecast_is_an_error_row(tmp_path):
    import numpy as np

    from flightopt.weather.synthetic import moving_jet, write_grib2

    t0 = np.datetime64("2011-01-15T12:00", "s")
    wx = tmp_path / "west.grib2"                  # covers western Europe only (lon -30..10)
    write_grib2(str(wx), [t0], [150, 200, 250, 300, 400, 500, 600, 700, 750], np.arange(66.0, 29.0, -2.0),
                np.arange(-30.0, 10.1, 2.0), moving_jet(float(t0.astype(np.int64))))
    p = tmp_path / "f.csv"
    p.write_text("id,aircraft,origin,destination,departure_utc,mass_kg,fuel_kg,ci,weather\n"
                 f"IN,A320,EGLL,LEMD,2011-01-15T12:00:00Z,66000,9000,20,{wx}\n"
                 f"OUT,A320,EGLL,LGAV,2011-01-15T12:00:00Z,66000,9000,20,{wx}\n")
    s = batch.run(str(p), str(tmp_path / "o"), workers=0, generations=30)
    df = pd.read_parquet(tmp_path / "o" / "results.parquet").set_index("id")
    assert s["ok"] == 1 and df.loc["IN", "status"] == "ok"
    assert df.loc["OUT", "status"] == "error" and "longitude" in df.loc["OUT", "error"]


def test_a_changed_flight_is_planned_again_never_reused(tmp_path):
    """#24 class 1: a finished flight is reused only while its inputs are the
    same (row, mode, seed, template, generations, search settings, forecast files, version)."""
    gens = {"workers": 0, "generations": 5, "search": {"polish": False}}     # in this process: no cluster
    src = batch.synthetic_flights(str(tmp_path / "f.csv"), 3, bad=0)
    out = str(tmp_path / "out")
    first = batch.run(src, out, **gens)
    assert first["planned"] == 3 and first["changed"] == 0
    again = batch.run(src, out, **gens)
    assert again["planned"] == 0 and again["skipped"] == 3          # nothing changed: nothing recomputed
    lines = Path(src).read_text().splitlines()
    cols = lines[0].split(",")
    row = lines[2].split(",")
    row[cols.index("destination")] = "LIRF" if row[cols.index("destination")] != "LIRF" else "LEMD"
    lines[2] = ",".join(row)
    Path(src).write_text("\n".join(lines) + "\n")
    edited = batch.run(src, out, **gens)
    assert edited["planned"] == 1 and edited["changed"] == 1         # the edited row only
    by_id = {r["id"]: r for r in batch.load_results(out)}
    assert len({r["fingerprint"] for r in by_id.values()}) == 3
    reseeded = batch.run(src, out, **gens, seed=2)
    assert reseeded["planned"] == 3 and reseeded["changed"] == 3     # another seed: every flight again
    assert all(r["seed"] == 2 for r in batch.load_results(out))
    # the local search (optimize's default, and batch's): every flight again, never worse than its GA answer
    ga_only = {r["id"]: r["total_cost_kg"] for r in batch.load_results(out)}
    polished = batch.run(src, out, workers=0, generations=5, seed=2)
    assert polished["planned"] == 3 and polished["changed"] == 3
    assert all(r["total_cost_kg"] <= ga_only[r["id"]] + 1e-9 for r in batch.load_results(out))
    assert any(r["total_cost_kg"] < ga_only[r["id"]] - 1.0 for r in batch.load_results(out))
    # the search settings are part of a flight's fingerprint (the method as published plans it again)
    tpl = load_scenario("demo", check=False)
    row = batch.read_flights(src)[0]
    fp = {k: batch.flight_fingerprint(row, tpl, "optimize", 2, 5, {}, v) for k, v in
          (("default", None), ("polish", {"polish": True}), ("published", {"operators": "published", "policy": "cfp"}),
           ("ga", {"polish": False}))}
    assert fp["default"] == fp["polish"] and len({fp["default"], fp["published"], fp["ga"]}) == 3
    with pytest.raises(ScenarioError, match="search settings"):
        batch.run(src, out, workers=0, generations=5, search={"policy": "always"})


def test_short_routes_get_levels_their_climb_can_reach():
    """EGLL -> LFPG (188 NM) and EDDF -> LFPG (260 NM) on the A320: the template's lowest level follows the
    route length, so they plan (they ended in 'no valid plan found' with the long-haul FL280 floor)."""
    import flightopt
    from flightopt.scenario import route_template, load_scenario

    for orig, dest, top in (("EGLL", "LFPG", 22000), ("EDDF", "LFPG", 27000)):
        r = flightopt.plan_flight("A320", orig, dest, "2011-01-15T12:00:00Z", 66000, 5000, ci=30.0, generations=40,
                                  polish=False)
        assert r.summary["valid"], (orig, dest)
        assert max(r.plan.vertical.cruise_alt_ft) <= top and r.summary["fuel_kg"] < 2500
    v = load_scenario("demo").vertical
    assert route_template(v, 60, 50.0)["cruise_alt_ft"] == v.cruise_alt_ft        # long routes: unchanged
    short = route_template(v, 4, 47.0)
    assert short["cruise_alt_ft"][0] == 17000 and short["initial_cruise_node"] == 1
