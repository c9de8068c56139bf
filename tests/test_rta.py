import csv
import json

import numpy as np
import pytest
from click.testing import CliRunner

from flightopt import simulate
from flightopt.cli import cli
from flightopt.errors import FlightoptError
from flightopt.optimize import rta
from flightopt.plan import FlightPlan
from flightopt.scenario import load_scenario


@pytest.fixture(scope="module")
def ctx():
    return simulate.context(load_scenario("demo"))


def test_window_bounds():
    w = rta.Windows.contiguous(1000.0, 5, 20.0)
    assert w.lo.tolist() == [950.0, 970.0, 990.0, 1010.0, 1030.0]
    # [c - d/2, c + d/2) below the centre, closed for it, (c - d/2, c + d/2] above
    assert w.index(np.array([950.0, 970.0, 990.0, 1010.0, 1030.0, 1050.0, 949.9])).tolist() == [0, 1, 2, 2, 3, 4, -1]
    assert w.index(np.array([969.999, 1010.0001])).tolist() == [0, 3]
    e = rta.Windows.explicit([(0, 10), (100, 130)])
    assert e.index(np.array([10.0, 50.0, 100.0])).tolist() == [0, -1, 1]
    with pytest.raises(FlightoptError, match="odd"):
        rta.Windows.contiguous(1000.0, 4, 20.0)
    with pytest.raises(FlightoptError, match="variant 9"):
        rta.RTASettings.variant(9)


def test_rta_fills_windows_with_consistent_plans(ctx):
    reach = (23_700.0, 33_500.0)
    ft0 = 25_150.0
    w = rta.Windows.contiguous(ft0, 11, 20.0)
    r = rta.run(ctx, w, ft0, rta.RTASettings(generations=40), seed=2, reach=reach)
    assert r.filled.sum() >= 9
    for k in np.flatnonzero(r.filled):
        sim = simulate.simulate(r.plan(k), ctx)
        assert sim.valid
        assert w.index(np.array([sim.time_s]))[0] == k
        assert sim.fuel_kg == pytest.approx(r.ts_fuel[k], rel=1e-12)
    # determinism
    r2 = rta.run(ctx, w, ft0, rta.RTASettings(generations=40), seed=2, reach=reach)
    np.testing.assert_array_equal(r.ts_fuel, r2.ts_fuel)
    # neighbouring windows (200 s in all) hold plans of nearly the same fuel: a
    # TS member from a worse plan family would stand out
    f = r.ts_fuel[r.filled]
    assert (f.max() - f.min()) / f.min() < 0.005


def test_ctrl_c_keeps_the_ts(ctx):
    def stop(gen, filled, fuel):
        if gen == 5:
            raise KeyboardInterrupt

    w = rta.Windows.contiguous(25_150.0, 11, 20.0)
    r = rta.run(ctx, w, 25_150.0, rta.RTASettings(generations=40), seed=1, reach=(23_700.0, 33_500.0),
                progress=stop)
    assert r.interrupted and r.filled.any()


def test_rta_cli_with_unreachable_windows(tmp_path):
    out = tmp_path / "rta"
    # one window far too early (2 h flight), one reachable, one far too late
    wl = ("2011-01-15T14:00:00Z/2011-01-15T14:01:00Z,2011-01-15T19:00:00Z/2011-01-15T19:01:00Z,"
          "2011-01-16T12:00:00Z/2011-01-16T12:01:00Z")
    r = CliRunner().invoke(cli, ["rta", "--scenario", "demo", "--rta0", "2011-01-15T19:00:30Z", "--window-list", wl,
                                 "--generations", "20", "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert "2 window(s) unreachable: achievable flight times" in r.output
    rows = list(csv.DictReader((out / "rta_options.csv").read_text().splitlines()))
    assert [x["status"] for x in rows] == ["unreachable", "filled", "unreachable"]
    s = json.loads((out / "summary.json").read_text())
    assert s["windows"] == 3 and s["filled"] == 1 and s["unreachable"] == 2 and s["variant"] == 1
    plan = FlightPlan.load(out / rows[1]["plan_file"])
    sim = simulate.simulate(plan, simulate.context(load_scenario("demo")))
    assert sim.fuel_kg == pytest.approx(float(rows[1]["fuel_kg"]), abs=0.1)
    assert abs(sim.time_s - float(rows[1]["flight_time_s"])) < 0.1
    assert (out / "objective_space.png").exists() and (out / "evolution.png").exists()
    bad = CliRunner().invoke(cli, ["rta", "--scenario", "demo", "--rta0", "tomorrow", "--out", str(out)])
    assert bad.exit_code == 2 and "--rta0 'tomorrow' is not a UTC time" in bad.stderr


def test_experiment_rta_cli(tmp_path):
    r = CliRunner().invoke(cli, ["experiment", "rta", "--scenario", "demo", "--variants", "1,3", "--runs", "2",
                                 "--generations", "5", "--out", str(tmp_path)])
    assert r.exit_code == 0, r.output
    md = (tmp_path / "rta_experiment.md").read_text().strip().splitlines()
    assert md[0].startswith("| variant |") and len(md) == 4
    runs = list(csv.DictReader((tmp_path / "rta_runs.csv").read_text().splitlines()))
    exp = list(csv.DictReader((tmp_path / "rta_experiment.csv").read_text().splitlines()))
    for e in exp:          # the worst run's generation at which every window held a plan (-1: some never did)
        mine = [int(x["first_all_filled_generation"]) for x in runs if x["variant"] == e["variant"]]
        assert int(e["first_all_filled_generation"]) == (-1 if -1 in mine else max(mine))
    bad = CliRunner().invoke(cli, ["experiment", "rta", "--scenario", "demo", "--variants", "8", "--out", str(tmp_path)])
    assert bad.exit_code == 2 and "not one of 1..7" in bad.stderr
