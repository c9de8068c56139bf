"""The local search after the GA (flightopt.optimize.polish) and its place in
the default optimiser."""

import time

import numpy as np
import pytest

from flightopt import simulate as sim
from flightopt.optimize import ga, polish
from flightopt.optimize import operators as op
from flightopt.plan import v_alts
from flightopt.scenario import load_scenario
from flightopt.workflows.optimize import OptimizeSettings, ga_settings, optimize


@pytest.fixture(scope="module")
def demo():
    ctx = sim.context(load_scenario("demo"))
    res = ga.run(ctx, 30.0, ga_settings(12, 15), seed=3)
    return ctx, res


def _cost(ctx, lat, vert):
    r = sim.simulate_many(lat[None, :], vert[None, :], ctx.with_policy("ncfp"), ci=30.0)
    assert r["valid"][0]
    return float(r["total_cost_kg"][0])


def test_polish_improves_and_reports_the_simulators_cost(demo):
    ctx, res = demo
    p = polish.polish(ctx, 30.0, res.best_lat, res.best_vert, res.best_cost)
    assert p.start_cost == pytest.approx(res.best_cost)
    assert p.cost < res.best_cost - 50.0            # a short GA leaves hundreds of kg
    assert _cost(ctx, p.lat, p.vert) == pytest.approx(p.cost, abs=1e-6)
    assert p.dp_routes >= 1 and p.rounds >= 1 and not p.interrupted
    s = p.summary()
    assert s["gain_kg"] == pytest.approx(p.start_cost - p.cost, abs=1e-3)


def test_polish_ends_at_a_local_optimum_and_is_deterministic(demo):
    ctx, res = demo
    p = polish.polish(ctx, 30.0, res.best_lat, res.best_vert, res.best_cost, restarts=1)
    q = polish.polish(ctx, 30.0, res.best_lat, res.best_vert, res.best_cost, restarts=1)
    assert np.array_equal(p.lat, q.lat) and np.array_equal(p.vert, q.vert) and p.cost == q.cost
    # no neighbour of the result is better, and the DP finds no better route for its vertical plan
    K = 1 + len(ctx.scenario.vertical.change_nodes)
    nb = polish.neighbours(p.vert, K, op.bounds_for(ctx), 28, 43)
    r = sim.simulate_many(np.repeat(p.lat[None, :], nb.shape[0], 0), nb, ctx.with_policy("ncfp"), ci=30.0)
    assert np.where(r["valid"], r["total_cost_kg"], np.inf).min() >= p.cost - 1e-6
    from flightopt.optimize import hybrid

    _, tc, _ = hybrid.dp_route(ctx, p.vert, 30.0)
    assert tc >= p.cost - 1e-6


def test_neighbours_stay_in_the_template():
    ctx = sim.context(load_scenario("demo"))
    K = 10
    b = op.bounds_for(ctx)
    row = np.array([300, 840] + [30, 31, 32, 33, 34, 35, 36, 37, 38, 43] + [830] * 10 + [830, 780, 300])
    nb = polish.neighbours(row, K, b, 28, 43)
    assert nb.shape[0] > 500 and len({tuple(r) for r in nb}) == nb.shape[0]
    alts = nb[:, v_alts(K)]
    assert (np.diff(alts, axis=1) >= 0).all() and alts.min() >= 28 and alts.max() <= 43
    assert not (nb == row).all(axis=1).any()
    machs = nb[:, 2 + K:2 + 2 * K + 1]
    assert machs.min() >= b.cruise_mach[0] and machs.max() <= b.cruise_mach[1]
    # the narrow tier is a subset of the wide one
    narrow = {tuple(r) for r in polish.neighbours(row, K, b, 28, 43, wide=False)}
    assert narrow < {tuple(r) for r in nb}


def _reference_neighbours(row, K, bounds, alt_lo, alt_hi, wide=True):
    """polish.neighbours as first written (one row at a time, np.unique): the reference the vectorised one
    must equal row for row."""
    from flightopt.plan import V_CLIMB_MACH, v_alt, v_mach

    out = []
    for pos, lo, hi in polish._speed_ranges(K, bounds):
        for st in polish.STEPS:
            for sgn in (1, -1):
                r = row.copy()
                r[pos] = r[pos] + sgn * st
                if (r[pos] >= lo).all() and (r[pos] <= hi).all():
                    out.append(r)
    alts = [v_alt(K, k) for k in range(K)]
    for k in range(K):
        for lv in polish.ALT_STEPS if wide else polish.ALT_STEPS[:1]:
            for r in polish._altitude_moves(row, alts, k, lv):
                if r[alts].min() >= alt_lo and r[alts].max() <= alt_hi:
                    out.append(r)
                    if not wide:
                        continue
                    moved = [(v_mach(K, k), bounds.cruise_mach)] + ([(V_CLIMB_MACH, bounds.climb_mach)] if k == 0 else [])
                    for pos, (lo, hi) in moved:
                        for st in (2, 5, 10, 20, 50):
                            for sgn in (1, -1):
                                q = r.copy()
                                q[pos] += sgn * st
                                if lo <= q[pos] <= hi:
                                    out.append(q)
    if not out:
        return np.zeros((0, row.size), dtype=row.dtype)
    arr = np.array(out)
    _, first = np.unique(arr, axis=0, return_index=True)
    return arr[np.sort(first)]


def test_neighbours_equal_the_reference_row_for_row():
    ctx = sim.context(load_scenario("demo"))
    b = op.bounds_for(ctx)
    rng = np.random.default_rng(5)
    for _ in range(40):
        K = int(rng.integers(1, 12))
        alts = np.sort(rng.integers(28, 44, K))
        row = np.concatenate([[rng.integers(b.climb_cas[0], b.climb_cas[1] + 1),
                               rng.integers(b.climb_mach[0], b.climb_mach[1] + 1)], alts,
                              rng.integers(b.cruise_mach[0], b.cruise_mach[1] + 1, K + 1),
                              [rng.integers(b.descent_mach[0], b.descent_mach[1] + 1),
                               rng.integers(b.descent_cas[0], b.descent_cas[1] + 1)]]).astype(np.int64)
        for wide in (True, False):
            for lo_hi in ((28, 43), (int(alts.min()), int(alts.max()))):
                got, want = polish.neighbours(row, K, b, *lo_hi, wide), _reference_neighbours(row, K, b, *lo_hi, wide)
                assert got.dtype == want.dtype and np.array_equal(got, want)


def test_polish_stops_at_the_deadline_with_the_start_plan(demo):
    ctx, res = demo
    p = polish.polish(ctx, 30.0, res.best_lat, res.best_vert, res.best_cost, deadline=time.perf_counter() - 1)
    assert p.interrupted and p.cost == res.best_cost and np.array_equal(p.vert, res.best_vert)


def test_default_optimize_polishes_and_no_polish_is_the_ga():
    sc = load_scenario("demo")
    on = optimize(sc, OptimizeSettings(seed=2, population=12, generations=15))
    off = optimize(sc, OptimizeSettings(seed=2, population=12, generations=15, polish=False))
    assert off.summary["polish"] is None
    assert on.summary["polish"]["start_total_cost_kg"] == pytest.approx(off.summary["total_cost_kg"], abs=1e-3)
    assert on.summary["total_cost_kg"] < off.summary["total_cost_kg"]
    assert on.summary["evaluations"] > off.summary["evaluations"]



def test_the_memo_gives_the_simulators_values_and_the_same_search(demo, monkeypatch):
    """Plans met again are looked up, not flown again (flightopt.optimize.memo): the same values to the last
    bit as simulating every row, duplicates inside a batch and across batches included, a full memo starting
    again; the local search with the memo (its plans flown from the first section they change,
    simulate.simulate_from) and with every plan flown whole takes the same course."""
    from flightopt.optimize import memo

    ctx, res = demo
    nctx = ctx.with_policy("ncfp")
    K = 1 + len(ctx.scenario.vertical.change_nodes)
    nb = polish.neighbours(res.best_vert, K, op.bounds_for(ctx), 29, 43, False)[:40]
    verts = np.concatenate([nb, nb[:10], nb[::-1]])                 # duplicates inside the batch
    lats = np.repeat(res.best_lat[None, :], verts.shape[0], axis=0)
    fields = ("valid", "total_cost_kg", "fuel_kg", "time_s", "vert")
    full = sim.simulate_many(lats, verts, nctx, ci=30.0)
    m = memo.Memo()
    calls = []
    real = memo.simulate.simulate_many
    monkeypatch.setattr(memo.simulate, "simulate_many", lambda la, ve, c, ci: calls.append(la.shape[0]) or real(
        la, ve, c, ci=ci))
    for _ in range(2):                                              # the second time: every plan from the memo
        got = memo.simulate_once(m, lats, verts, nctx, 30.0, fields)
        for f in fields:
            assert got[f].dtype == full[f].dtype and np.array_equal(got[f], full[f]), f
    assert calls == [nb.shape[0]] and len(m.index) == m.n == nb.shape[0]
    monkeypatch.setattr(memo, "MAX_ENTRIES", 60)                    # full: starts again, still the same values
    got = memo.simulate_once(m, lats[:50], verts[:50], nctx, 30.0, fields)
    assert np.array_equal(got["total_cost_kg"], full["total_cost_kg"][:50]) and len(m.index) == m.n == 40
    assert calls == [nb.shape[0], nb.shape[0]]                      # flown again after the restart
    monkeypatch.undo()
    # one steepest descent (both tiers and the DP's routes: the memo meets the plans of a tier again in the next)
    seen = memo.Memo()
    with_memo = polish.descend(ctx, 30.0, res.best_lat, res.best_vert, res.best_cost, memo=seen)
    assert 0 < seen.n < with_memo.evaluations                       # some plans were looked up, not flown
    monkeypatch.setattr(polish, "simulate_once", lambda mm, la, ve, c, ci, fl, base=None: {   # every plan flown whole
        f: v for f, v in sim.simulate_many(la, ve, c, ci=ci).items() if f in fl})
    without = polish.descend(ctx, 30.0, res.best_lat, res.best_vert, res.best_cost)
    assert (with_memo.cost, with_memo.evaluations, with_memo.rounds) == (without.cost, without.evaluations,
                                                                         without.rounds)
    assert np.array_equal(with_memo.vert, without.vert) and np.array_equal(with_memo.lat, without.lat)
