"""The routing-grid DP against brute force: on small grids every lateral plan
is simulated, and the DP must return the best one (and the best per window)."""

import json
import os

import numpy as np
import pytest

from flightopt import simulate
from flightopt.errors import PlanError
from flightopt.optimize import dp
from flightopt.optimize.rta import Windows
from flightopt.plan import FlightPlan, LateralPlan, VerticalPlan, encode
from flightopt.scenario import load_scenario
from flightopt.weather.synthetic import moving_jet, write_grib2

from conftest import T_START, T_START_S

# TOD convergence of the simulator (1 kg, 1 s): a plan's numbers carry that noise, so a pruned plan can beat the
# kept one by at most about this much
TOL_KG = 1.0 + 30.0 / 60.0

SMALL = """
name = "dp-small"
[aircraft]
type = "B77W"
[start]
lat = 50.0
lon = -10.0
alt_ft = 10000
cas_kt = 250
time_utc = 2011-01-15T12:00:00Z
mass_kg = 250000
fuel_kg = 40000
[end]
lat = 50.0
lon = -22.0
alt_ft = 10000
cas_kt = 250
[weather]
files = ["{wx}"]
[grid]
step_nm = 60
max_dev_nm = {dev}
lateral_step_nm = 10
max_lateral_steps = {nw}
[vertical]
cruise_alt_ft = [29000, 41000]
initial_cruise_node = 3
change_nodes = [{cn}]
eoc_node = {eoc}
step_climb_fpm = 500
[cost]
ci = 30
"""


def _scenario(tmp_path, wx, nw, dev=40, cn="4", eoc=5):
    p = tmp_path / f"s-{nw}-{dev}-{eoc}.toml"
    p.write_text(SMALL.format(wx=wx, nw=nw, dev=dev, cn=cn, eoc=eoc))
    return load_scenario(str(p))


@pytest.fixture(scope="module")
def jet_grib(tmp_path_factory):
    """A moving jet (3-hourly) over the small route, levels down to 750 hPa."""
    path = tmp_path_factory.mktemp("dpwx") / "jet.grib2"
    t = [T_START + np.timedelta64(3 * k, "h") for k in range(3)]
    write_grib2(str(path), t, [150, 200, 250, 300, 400, 500, 700, 750], np.arange(62.0, 38.0, -1.0),
                np.arange(-30.0, 0.1, 1.0), moving_jet(T_START_S, lat0=50.0, drift_deg_per_h=2.0))
    return path


def all_laterals(grid):
    """Every lateral plan of the grid (walks from offset 0 to 0 in the diamond)."""
    n, nw = grid.n_seg, grid.nw
    lim = grid.max_offset(np.arange(n + 1))
    out = []

    def walk(path):
        i = len(path)
        if i == n + 1:
            out.append(list(path))
            return
        for d in range(-nw, nw + 1):
            j = path[-1] + d
            if abs(j) <= lim[i]:
                walk(path + [j])

    walk([0])
    return np.array(out, dtype=np.int16)


def brute_force(ctx, vertical, ci):
    lat = all_laterals(ctx.grid)
    _, v = encode([FlightPlan(LateralPlan(lat[0]), vertical)])
    vert = np.repeat(v, lat.shape[0], axis=0)
    r = simulate.simulate_many(lat, vert, ctx.with_policy("ncfp"), ci=ci)
    return lat, r


def vplan(alts, machs, final=0.84):
    return VerticalPlan(climb_cas_kt=310, climb_mach=machs[0], cruise_alt_ft=alts, cruise_mach=machs,
                        final_mach=final, descent_mach=0.84, descent_cas_kt=290)


CASES = [  # (weather, Nw, vertical plan, change nodes, EOC)
    ("jet", 1, vplan([33000, 35000], [0.84, 0.85]), "4", 5),
    ("jet", 2, vplan([31000, 35000], [0.83, 0.86], final=0.82), "4", 5),
    ("jet", 2, vplan([35000], [0.85]), "", 4),
    ("gfs", 1, vplan([33000, 37000], [0.84, 0.84]), "4", 5),
    ("gfs", 2, vplan([37000], [0.86], final=0.84), "", 4),
    # step climbs longer than a section: they reach past the next change node (and past the EOC)
    ("jet", 2, vplan([29000, 37000, 39000], [0.82, 0.84, 0.85]), "3, 4", 5),
    ("jet", 1, vplan([31000, 37000], [0.84, 0.84]), "4", 5),
]


@pytest.mark.parametrize("case", range(len(CASES)))
@pytest.mark.parametrize("depth", [3, 1])
def test_dp_returns_the_best_lateral_plan(tmp_path, jet_grib, case, depth):
    wx, nw, v, cn, eoc = CASES[case]
    sc = _scenario(tmp_path, str(jet_grib) if wx == "jet" else "embedded", nw, cn=cn, eoc=eoc)
    ctx = simulate.context(sc)
    assert 6 <= ctx.grid.n_seg <= 8
    lat, r = brute_force(ctx, v, 30.0)
    assert r["valid"].sum() > 100, "the case must have many valid plans"
    best = np.nanmin(np.where(r["valid"], r["total_cost_kg"], np.nan))
    res = dp.solve(ctx, v, ci=30.0, finish_depth=depth)
    assert res.certified, res.reasons
    # the DP's plan is a real plan (its numbers are the simulator's) and no plan beats it beyond the TOD noise
    assert res.total_cost_kg >= best - 1e-9
    assert res.total_cost_kg <= best + TOL_KG, (res.total_cost_kg, best, lat.shape[0])
    k = int(np.argmin(np.where(r["valid"], r["total_cost_kg"], np.inf)))
    print(f"case {case} depth {depth}: {lat.shape[0]} plans, best {best:.3f}, DP {res.total_cost_kg:.3f}, "
          f"same route {tuple(lat[k]) == res.plan.lateral.offsets}, stats {res.stats}")


@pytest.mark.parametrize("wx", ["jet", "gfs"])
def test_dp_equals_brute_force_on_random_vertical_plans(tmp_path, jet_grib, wx):
    """Random template vertical plans (any levels, Machs and step climbs the envelope allows)."""
    from flightopt.optimize import operators as op
    from flightopt.plan import decode

    ctx = simulate.context(_scenario(tmp_path, str(jet_grib) if wx == "jet" else "embedded", 1, cn="3, 4", eoc=5))
    rng = np.random.default_rng(11)
    env = op.envelope_for(ctx)
    tab, bounds = op.section_table(ctx, env), op.bounds_for(ctx)
    lat = all_laterals(ctx.grid)
    n_checked = 0
    for _ in range(8):
        row = op.random_vertical_row(rng, tab, bounds)
        v = decode(lat[:1], row[None, :].astype(np.int32))[0].vertical
        r = simulate.simulate_many(lat, np.repeat(row[None, :], lat.shape[0], axis=0), ctx.with_policy("ncfp"),
                                   ci=30.0)
        try:
            res = dp.solve(ctx, v, ci=30.0)
        except PlanError as e:                      # a manoeuvre longer than the DP handles: says so
            assert "not supported" in str(e)
            continue
        if not r["valid"].any():
            assert res.plan is None
            continue
        best = np.nanmin(np.where(r["valid"], r["total_cost_kg"], np.nan))
        assert res.plan is not None and best - 1e-9 <= res.total_cost_kg <= best + TOL_KG, (v, best, res.reasons)
        n_checked += 1
    assert n_checked >= 4


def test_dp_windows_match_brute_force(tmp_path, jet_grib):
    wx, nw, v, cn, eoc = CASES[1]
    ctx = simulate.context(_scenario(tmp_path, str(jet_grib), nw, cn=cn, eoc=eoc))
    lat, r = brute_force(ctx, v, 0.0)
    ok = r["valid"]
    ft = r["time_s"]
    lo, hi = np.nanmin(ft[ok]), np.nanmax(ft[ok])
    win = Windows.contiguous(0.5 * (lo + hi), n=9, width_s=(hi - lo) / 8.0)
    res = dp.solve(ctx, v, windows=win, bucket_s=1.0)
    k_of = np.where(ok, win.index(np.nan_to_num(ft)), -1)
    n_cert = 0
    for k, w in enumerate(res.windows):
        inw = k_of == k
        if not inw.any():
            assert w.plan is None
            continue
        best = r["fuel_kg"][inw].min()
        assert w.plan is not None, f"window {k} has plans but the DP found none"
        assert win.index(np.array([w.time_s]))[0] == k
        assert w.fuel_kg >= best - 1e-9
        if w.certified:
            n_cert += 1
            assert w.fuel_kg <= best + 1.0, (k, w.fuel_kg, best)
        else:                                           # 1 s buckets: near-optimal (seen: within 3.1 kg)
            assert w.fuel_kg <= best + 5e-4 * best, (k, w.fuel_kg, best)
    # the fastest route is also the lightest here: only the first window is the best plan arriving by its end
    assert n_cert >= 1 and res.windows[0].certified


def test_dp_matches_or_beats_the_ga_on_demo():
    """On the demo grid (60 segments, +-50 lateral nodes) the DP's route for
    the GA optimum's vertical plan is no worse than the GA's own route."""
    from flightopt.optimize import ga

    ctx = simulate.context(load_scenario("demo"))
    g = ga.run(ctx, 30.0, ga.GASettings(generations=60), seed=3)
    plan = g.plan()
    res = dp.solve(ctx, plan.vertical, ci=30.0)
    assert res.certified, res.reasons
    assert res.total_cost_kg <= g.best_cost + 1e-6
    again = simulate.simulate(res.plan, ctx, ci=30.0)
    assert again.total_cost_kg == pytest.approx(res.total_cost_kg, abs=1e-6)


def test_dp_refuses_bad_input(tmp_path, jet_grib):
    ctx = simulate.context(_scenario(tmp_path, str(jet_grib), 1))
    with pytest.raises(PlanError, match="must be >= 0"):
        dp.solve(ctx, CASES[0][2], ci=-5)
    with pytest.raises(PlanError, match="cruise altitudes"):
        dp.solve(ctx, vplan([33000], [0.84]), ci=30)
    with pytest.raises(PlanError, match="label cap"):
        dp.solve(ctx, CASES[0][2], cap=-1)


def test_label_cap_is_reported_not_certified(tmp_path, jet_grib):
    wx, nw, v, cn, eoc = CASES[1]
    ctx = simulate.context(_scenario(tmp_path, str(jet_grib), nw, cn=cn, eoc=eoc))
    res = dp.solve(ctx, v, ci=30.0, cap=1)
    assert res.certified and res.stats["max_labels_per_node"] == 1     # the cap never bit
    lat, r = brute_force(ctx, v, 0.0)
    ft = r["time_s"][r["valid"]]
    win = Windows.contiguous(0.5 * (ft.min() + ft.max()), n=5, width_s=(ft.max() - ft.min()) / 4.0)
    res = dp.solve(ctx, v, windows=win, bucket_s=1.0, cap=2)
    assert not res.certified and "label cap" in res.reasons[0]
    assert not any(w.certified for w in res.windows) and res.stats["max_labels_per_node"] == 2


# ---------------------------------------------------------------- hybrid and command line
def _cli(*args):
    from click.testing import CliRunner

    from flightopt.cli import cli

    return CliRunner().invoke(cli, list(map(str, args)))


@pytest.fixture()
def small(tmp_path, jet_grib):
    """A small scenario file (Nw 2) and the vertical plan of CASES[1] as a plan file."""
    wx, nw, v, cn, eoc = CASES[1]
    p = tmp_path / "small.toml"
    p.write_text(SMALL.format(wx=jet_grib, nw=nw, dev=40, cn=cn, eoc=eoc))
    plan = tmp_path / "plan.json"
    plan.write_text(FlightPlan(LateralPlan([0, 1, 2, 2, 1, 1, 0, 0, 0]), v).to_json())
    return p, plan, v


def test_refined_population_takes_the_dp_routes(small):
    from flightopt.optimize import hybrid

    p, _, v = small
    ctx = simulate.context(load_scenario(str(p)))
    lat, vert = encode([FlightPlan(LateralPlan([0, 1, 2, 2, 1, 1, 0, 0, 0]), v)] * 3)
    r = simulate.simulate_many(lat, vert, ctx, ci=30.0)
    row, v_row, tc = hybrid.refine_population(ctx, 30.0, lat.astype(np.int64), vert.astype(np.int64),
                                              r["total_cost_kg"])
    best = dp.solve(ctx, v, ci=30.0)
    assert tc == pytest.approx(best.total_cost_kg, abs=1e-9) and tc < r["total_cost_kg"].min()
    assert tuple(row) == best.plan.lateral.offsets


def test_hybrid_ga_is_never_worse_than_the_plain_ga(small):
    from flightopt.optimize import ga

    p, _, _ = small
    ctx = simulate.context(load_scenario(str(p)))
    for seed in (2, 3):
        plain = ga.run(ctx, 30.0, ga.GASettings(generations=30), seed=seed)
        h = ga.run(ctx, 30.0, ga.GASettings(generations=30, hybrid=True), seed=seed)
        again = ga.run(ctx, 30.0, ga.GASettings(generations=30, hybrid=True), seed=seed)
        assert h.best_cost == again.best_cost and np.array_equal(h.best_lat, again.best_lat)      # reproducible
        assert h.history == plain.history            # the GA's own course is the plain GA's
        assert h.best_cost <= plain.best_cost
        d = dp.solve(ctx, h.plan().vertical, ci=30.0)
        assert h.best_cost <= d.total_cost_kg + TOL_KG   # its route is the DP's for its vertical plan


def test_dp_command_writes_the_optimize_outputs(small, tmp_path):
    p, plan, _ = small
    out = tmp_path / "dp"
    r = _cli("dp", "--scenario", p, "--plan", plan, "--ci", 30, "--out", out)
    assert r.exit_code == 0, r.output
    for f in ("summary.json", "plan.json", "trajectory.csv", "route.geojson", "map.png", "profile.png", "dp.json"):
        assert (out / f).exists(), f
    s = json.loads((out / "summary.json").read_text())
    assert s["certified"] and s["total_cost_kg"] <= s["input_plan_total_cost_kg"]
    assert "certified optimum" in r.output and "gap of the input route" in r.output
    again = simulate.simulate(FlightPlan.load(out / "plan.json"), simulate.context(load_scenario(str(p))), ci=30.0)
    assert again.total_cost_kg == pytest.approx(s["total_cost_kg"], abs=1e-6)
    # windows: the vertical part alone is enough
    vert_only = tmp_path / "vertical.json"
    d = json.loads(plan.read_text())
    del d["lateral"]
    vert_only.write_text(json.dumps(d))
    out2 = tmp_path / "dpr"
    r = _cli("dp", "--scenario", p, "--plan", vert_only, "--rta", "--windows", 5, "--window-s", 20, "--out", out2)
    assert r.exit_code == 0, r.output
    rows = (out2 / "rta_options.csv").read_text().splitlines()
    assert len(rows) == 6 and "certified" in rows[3]          # the centre window: the optimum's own arrival
    assert json.loads((out2 / "summary.json").read_text())["windows_filled"] >= 3


def test_dp_command_bad_input_is_one_line(small, tmp_path):
    p, plan, _ = small
    bad = tmp_path / "bad.json"
    bad.write_text("{nope")
    r = _cli("dp", "--scenario", p, "--plan", bad, "--out", tmp_path / "x")
    assert r.exit_code == 2 and "not valid JSON" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    r = _cli("dp", "--scenario", p, "--plan", tmp_path / "missing.json", "--out", tmp_path / "x")
    assert r.exit_code == 2 and "cannot read" in r.stderr


def test_hybrid_commands_and_gap_experiment(small, tmp_path):
    p, _, _ = small
    r = _cli("optimize", "--scenario", p, "--generations", 30, "--hybrid", "--no-plots", "--out", tmp_path / "o")
    assert r.exit_code == 0, r.output
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["hybrid"] is True and "GA + DP" in r.output
    r = _cli("rta", "--scenario", p, "--windows", 5, "--window-s", 30, "--rta0", "auto", "--generations", 20,
             "--hybrid", "--no-plots", "--out", tmp_path / "r")
    assert r.exit_code == 0, r.output
    assert "windows_improved" in json.loads((tmp_path / "r" / "summary.json").read_text())["hybrid"]
    r = _cli("experiment", "gap", "--scenario", p, "--runs", 2, "--generations", 20, "--out", tmp_path / "g")
    assert r.exit_code == 0, r.output
    md = (tmp_path / "g" / "gap_experiment.md").read_text()
    assert "GA gap: max" in md and "RTA window gap: max" in md
    import csv

    rows = list(csv.DictReader((tmp_path / "g" / "gap_runs.csv").read_text().splitlines()))
    assert len(rows) == 2 and all(float(x["gap_kg"]) >= -TOL_KG for x in rows)
    for x in csv.DictReader((tmp_path / "g" / "gap_windows.csv").read_text().splitlines()):
        if x["certified"] == "True":
            assert float(x["gap_kg"]) >= -1.0


def test_hybrid_ga_resumes_to_the_same_result(small, tmp_path):
    from flightopt.optimize import ga

    p, _, _ = small
    ctx = simulate.context(load_scenario(str(p)))
    st = ga.GASettings(generations=60, hybrid=True)
    whole = ga.run(ctx, 30.0, st, seed=4)
    ck = tmp_path / "ck"
    # the last checkpoint is at generation 50: the resumed run redoes 50..60, the DP step at 50 included
    first = ga.run(ctx, 30.0, st, seed=4, checkpoint_dir=str(ck), checkpoint_every=25)
    resumed = ga.run(ctx, 30.0, st, seed=4, checkpoint_dir=str(ck), checkpoint_every=25, resume=True)
    assert first.best_cost == whole.best_cost == resumed.best_cost
    assert np.array_equal(resumed.best_lat, whole.best_lat) and np.array_equal(resumed.best_vert, whole.best_vert)


def test_dp_full_certifies_route_and_profile(small, tmp_path):
    """dp --full: the optimum over routes and the profiles around the plan, never worse than the DP route alone;
    with --rta, per window bound <= best."""
    p, plan, _ = small
    out = tmp_path / "full"
    r = _cli("dp", "--scenario", p, "--plan", plan, "--full", "--alt-levels", 1, "--mach-steps", 1, "--no-plots",
             "--out", out)
    assert r.exit_code == 0, r.output
    s = json.loads((out / "summary.json").read_text())
    c = s["certificate"]
    assert c["certified"] and c["gap_pct"] == 0.0 and c["space"]["vertical_plans"] > 1
    assert s["total_cost_kg"] <= s["input_plan_total_cost_kg"] + 1e-9
    assert json.loads((out / "dp.json").read_text())["lower_bound_kg"] == c["lower_bound_kg"]
    again = simulate.simulate(FlightPlan.load(out / "plan.json"), simulate.context(load_scenario(str(p))), ci=30.0)
    assert again.total_cost_kg == pytest.approx(s["total_cost_kg"], abs=1e-6)
    lateral_only = _cli("dp", "--scenario", p, "--plan", plan, "--no-plots", "--out", tmp_path / "lat")
    assert lateral_only.exit_code == 0
    for d in (out, tmp_path / "lat"):                                   # --no-plots: neither images nor page
        assert (d / "plan.json").exists() and not [f for f in os.listdir(d) if f.endswith((".png", ".html"))]
    assert s["total_cost_kg"] <= json.loads((tmp_path / "lat" / "summary.json").read_text())["total_cost_kg"] + 1e-9
    # the climb and descent laws around the plan's too (every 1 kt and 0.001): a larger space, no worse
    r = _cli("dp", "--scenario", p, "--plan", plan, "--full", "--alt-levels", 1, "--mach-steps", 1, "--climb-steps", 1,
             "--descent-steps", 1, "--out", tmp_path / "laws")
    assert r.exit_code == 0, r.output
    cl = json.loads((tmp_path / "laws" / "summary.json").read_text())
    sp = cl["certificate"]["space"]
    assert len(sp["climbs_cas_kt_mach"]) > 1 and len(sp["descents_mach_cas_kt"]) > 1
    assert sp["vertical_plans"] == c["space"]["vertical_plans"] * len(sp["climbs_cas_kt_mach"]) * len(
        sp["descents_mach_cas_kt"])
    assert cl["certificate"]["certified"] and cl["total_cost_kg"] <= s["total_cost_kg"] + 1e-9
    # the summary and the page say what is proven and what is not
    assert "climb laws" in sp["summary"] and sp["not_covered"].startswith("not proven outside the space")
    page = (tmp_path / "laws" / "report.html").read_text()
    assert '<p id="certificate">Certified: no plan of the space' in page and "Not proven outside the space" in page
    assert "every 0.001 of Mach, 1 kt of CAS" in page                  # the sentence as written, not lower-cased
    out2 = tmp_path / "fullr"
    r = _cli("dp", "--scenario", p, "--plan", plan, "--full", "--rta", "--windows", 5, "--window-s", 20, "--out", out2)
    assert r.exit_code == 0, r.output
    w = json.loads((out2 / "summary.json").read_text())["windows"]
    assert len(w) == 5 and any(x["gap_pct"] == 0.0 for x in w)
    assert all(x["lower_bound_kg"] <= x["best_kg"] + 1e-9 for x in w if x["best_kg"] is not None)


def test_gap_experiment_against_the_certified_optimum(small, tmp_path):
    p, _, _ = small
    r = _cli("experiment", "gap", "--scenario", p, "--runs", 2, "--generations", 15, "--no-rta", "--certified",
             "--out", tmp_path / "g")
    assert r.exit_code == 0, r.output
    import csv

    rows = list(csv.DictReader((tmp_path / "g" / "gap_runs.csv").read_text().splitlines()))
    assert len(rows) == 2
    for x in rows:
        lb = float(x["lower_bound_kg"])
        # the bound covers the default's own plan, so neither answer is below it; the default is never worse
        assert float(x["default_tc_kg"]) >= lb - 1e-6 and float(x["ga_tc_kg"]) >= float(x["default_tc_kg"]) - 1e-6
        assert float(x["default_vs_bound_pct"]) >= -1e-9
    md = (tmp_path / "g" / "gap_experiment.md").read_text()
    assert "certified optimum (route AND profile)" in md and "Certified in 2 of 2 runs" in md


def test_the_two_process_warm_up_runs(tmp_path):
    """`python -m flightopt._warm --jobs 2` (make demo's first step): a second process compiles the DP's label
    search from dp.kernel_args while this one compiles the rest; both end cleanly (kernels cached here: fast)."""
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-m", "flightopt._warm", "--jobs", "2"], capture_output=True, text=True,
                         timeout=600)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("kernels compiled or loaded in ")


def test_the_warm_up_compiles_the_descent_the_kernels_call():
    """The warm-up's second process compiles the simulator's backward descent by signature before either kernel
    reaches it (`_warm.descent_types`). The batch kernel and the DP's label search must call it with exactly that
    signature, or the early compilation would be wasted and a second one made: after both kernels ran here
    (loaded or compiled), numba's cache index of `segments.descent_back` holds that one signature, no other."""
    from flightopt import _warm
    from flightopt.optimize import operators as op
    from flightopt.simulate import segments

    ctx = simulate.context(load_scenario("demo"))
    p = op.orthodrome_plan(ctx.grid, ctx.scenario.vertical, 35000, 0.84)
    simulate.simulate(p, ctx)
    dp.solve(ctx, p.vertical)
    sigs = [key[0] for key in segments.descent_back._cache._cache_file._load_index()]
    assert sigs == [_warm.descent_types(ctx)]
