"""The routing-grid DP and the certificates under areas with a level band or
an active period (flightopt.optimize.dp_bounds): the lower bound never
exceeds the best plan any brute-force enumeration finds, the answer is a
valid plan with the simulator's numbers, and the two meet (certified) when
the area does not bind the optimum."""

from __future__ import annotations

import numpy as np
import pytest
from test_airspace import box, with_areas
from test_certify import SPACE, enumerate_space
from test_dp import TOL_KG, _scenario, all_laterals, brute_force, vplan
from test_dp import jet_grib as jet_grib  # noqa: F401  (the fixture)
from test_dp import small as small  # noqa: F401  (the fixture)

from flightopt import simulate
from flightopt.optimize import certify, dp
from flightopt.optimize.windows import Windows
from flightopt.plan import FlightPlan, LateralPlan, encode
from flightopt.units import utc_iso

AREA = (-16.6, 49.8, -15.4, 50.25)       # where the small route's unconstrained optimum flies (test_airspace)


def _props(case: str, t0: float) -> tuple[dict, bool]:
    """The area's properties and whether it binds the unconstrained optimum."""
    return {
        "band overflown": ({"lower_fl": 0, "upper_fl": 200}, False),
        "band at the levels": ({"lower_fl": 300, "upper_fl": 400}, True),
        "closure ended before": ({"active_to": utc_iso(t0 - 600.0)}, False),
        "closure during the flight": ({"active_from": utc_iso(t0 - 600.0), "active_to": utc_iso(t0 + 36000.0)}, True),
        "avoid band at the levels": ({"kind": "avoid", "cost_kg_per_nm": 3.0, "lower_fl": 300, "upper_fl": 400},
                                     True),
    }[case]


CASES = ["band overflown", "band at the levels", "closure ended before", "closure during the flight",
         "avoid band at the levels"]


@pytest.mark.parametrize("case", CASES)
def test_dp_brackets_the_brute_force_optimum(tmp_path, jet_grib, case):  # noqa: F811
    sc = _scenario(tmp_path, str(jet_grib), 1)
    v = vplan([33000, 35000], [0.84, 0.85])
    free = dp.solve(simulate.context(sc), v, ci=30.0)
    props, binds = _props(case, simulate.context(sc).start_time_s)
    ctx = simulate.context(with_areas(sc, tmp_path, box("x", *AREA, **props)))
    assert ctx.airspace.dynamic.size == 1
    lat, r = brute_force(ctx, v, 30.0)
    best = float(np.min(np.where(r["valid"], r["total_cost_kg"], np.inf)))
    res = dp.solve(ctx, v, ci=30.0)
    # the lower bound is the optimum without the area (a relaxation): never above any valid plan
    assert res.lower_bound_kg == free.total_cost_kg and res.lower_bound_kg <= best + 1e-9
    # the answer is a valid plan, with the simulator's numbers under the area
    sim = simulate.simulate(res.plan, ctx, ci=30.0)
    assert sim.valid and sim.total_cost_kg == res.total_cost_kg
    assert best - 1e-9 <= res.total_cost_kg
    if binds:      # the area covers the optimum's levels and time: the restricted search finds the true optimum
        assert res.total_cost_kg <= best + TOL_KG and best > free.total_cost_kg + TOL_KG
        assert not res.certified and any("lower bound" in x for x in res.reasons), res.reasons
        assert res.summary()["lower_bound_kg"] == round(free.total_cost_kg, 3)
    else:          # it does not bind: the relaxed optimum is valid, bounds meet
        assert res.certified, res.reasons
        assert res.total_cost_kg == free.total_cost_kg and tuple(res.plan.lateral.offsets) == \
            tuple(free.plan.lateral.offsets)


def test_dp_windows_bracket_the_brute_force_optimum(tmp_path, jet_grib):  # noqa: F811
    sc = _scenario(tmp_path, str(jet_grib), 1)
    v = vplan([33000, 35000], [0.84, 0.85])
    ctx = simulate.context(with_areas(sc, tmp_path, box("x", *AREA, lower_fl=300, upper_fl=400)))
    lat = all_laterals(ctx.grid)
    _, ve = encode([FlightPlan(LateralPlan(lat[0]), v)])
    r = simulate.simulate_many(lat, np.repeat(ve, lat.shape[0], 0), ctx.with_policy("ncfp"), ci=0.0)
    r0 = simulate.simulate_many(lat, np.repeat(ve, lat.shape[0], 0), simulate.context(sc).with_policy("ncfp"), ci=0.0)
    assert (r["valid"] != r0["valid"]).sum() > 10          # the band rules routes out
    ft = r0["time_s"]
    win = Windows.contiguous(0.5 * (ft.min() + ft.max()), n=5, width_s=(ft.max() - ft.min()) / 4.0)
    res = dp.solve(ctx, v, windows=win, bucket_s=1.0)
    assert any("lower_bound_kg" in w for w in res.summary()["windows"])
    for k, w in enumerate(res.windows):
        ok = r["valid"] & (win.index(r["time_s"]) == k)
        if w.plan is None:
            assert not ok.any()
            continue
        best = float((r["fuel_kg"] + r["airspace_kg"])[ok].min())
        sim = simulate.simulate(w.plan, ctx)
        assert sim.valid and win.index(np.array([sim.time_s]))[0] == k and sim.fuel_kg == w.fuel_kg
        assert w.fuel_kg + w.avoid_kg >= best - 1e-9
        if w.lower_bound_kg is not None:
            assert w.lower_bound_kg <= best + 1e-9
        if w.certified:
            assert w.fuel_kg + w.avoid_kg <= best + TOL_KG


def test_certificate_brackets_exhaustive_enumeration(tmp_path, jet_grib):  # noqa: F811
    """The band at the plan's levels (binding; where it does not bind, certify and dp take the same path, tested
    above with dp)."""
    sc = _scenario(tmp_path, str(jet_grib), 1, cn="4", eoc=5)
    props, _ = _props("band at the levels", 0.0)
    ctx = simulate.context(with_areas(sc, tmp_path, box("x", *AREA, **props)))
    free = certify.solve(simulate.context(sc), 30.0, SPACE)
    r, best = enumerate_space(ctx, SPACE)
    c = certify.solve(ctx, 30.0, SPACE)
    s = c.summary(ctx.grid)
    assert c.lower_bound_kg == free.best_kg <= best + 1e-9
    rr = simulate.simulate_many(c.lat[None, :], c.vert[None, :], ctx.with_policy("ncfp"), ci=30.0)
    assert rr["valid"][0] and float(rr["total_cost_kg"][0]) == c.best_kg >= best - 1e-9
    assert s["lower_bound_kg"] == round(free.best_kg, 3)
    assert not c.certified and s["gap_pct"] > 0.0 and c.best_kg <= best + TOL_KG
    # windows: the relaxed bound per window never exceeds the best valid plan arriving inside it
    W = Windows.contiguous(float(np.median(r["time_s"][r["valid"]])), 5, 60.0)
    bounds, _, _ = certify.solve_windows(ctx, SPACE, W)
    inside = W.index(r["time_s"])
    for k, b in enumerate(bounds):
        ok = r["valid"] & (inside == k)
        if b.best_kg is None:
            continue
        wbest = float((r["fuel_kg"] + r["airspace_kg"])[ok].min())
        assert b.lower_bound_kg <= wbest + 1e-9 and b.best_kg >= wbest - 1e-9 and b.gap_pct >= 0.0


def test_commands_take_banded_areas_and_report_the_bound(small, tmp_path):  # noqa: F811
    """dp --full and rta --hybrid (optimize --hybrid takes the same dp.solve) under a band at the plan's levels: they run (they were refused), the plan
    respects the band and the certificate states the relaxed bound and the gap."""
    import json

    from test_airspace import fc, write
    from test_dp import _cli

    p, plan, _ = small
    areas = write(tmp_path, fc(box("band", *AREA, lower_fl=300, upper_fl=400)))
    out = tmp_path / "full"
    r = _cli("dp", "--scenario", p, "--plan", plan, "--full", "--alt-levels", 0, "--mach-steps", 1,
             "--airspace", areas, "--no-plots", "--out", out)
    assert r.exit_code == 0, r.output
    c = json.loads((out / "summary.json").read_text())["certificate"]
    assert c["lower_bound_kg"] <= c["best_kg"] and c["gap_pct"] >= 0.0
    assert c["certified"] == (c["gap_pct"] == 0.0)
    r = _cli("rta", "--scenario", p, "--hybrid", "--windows", 3, "--window-s", 120, "--generations", 20, "--population", 20,
             "--airspace", areas, "--no-plots", "--out", tmp_path / "r")
    assert r.exit_code == 0, r.output
    assert json.loads((tmp_path / "r" / "summary.json").read_text())["filled"] >= 1
