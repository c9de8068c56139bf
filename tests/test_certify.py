"""The certified optimum over a space of whole plans (flightopt.optimize.certify)
against exhaustive enumeration: every lateral plan x every vertical plan of
the space simulated, on a moving analytic jet and on the real GFS field."""

import itertools
import json

import numpy as np
import pytest

from flightopt import simulate
from flightopt.optimize import certify, certify_wide, dp
from flightopt.optimize.windows import Windows
from flightopt.plan import decode

from test_dp import TOL_KG, _scenario, all_laterals, jet_grib  # noqa: F401  (jet_grib: the fixture)

SPACE = certify.Space(climbs=((310, 840), (330, 850)),
                      sections=(((33, 840), (35, 840), (33, 850), (35, 850)), ((35, 840), (35, 850), (37, 840))),
                      finals=(840, 830), descents=((840, 290),))


def _vertical_rows(space: certify.Space) -> np.ndarray:
    rows = []
    for cl, s0, s1, fm, de in itertools.product(space.climbs, *space.sections, space.finals, space.descents):
        if s1[0] < s0[0]:
            continue
        rows.append([cl[0], cl[1], s0[0], s1[0], s0[1], s1[1], fm, de[0], de[1]])
    return np.array(rows, dtype=np.int64)


def enumerate_space(ctx, space, ci: float = 30.0):
    """Every lateral plan x every vertical plan of ``space`` simulated: (results, the best valid total cost)."""
    lat = all_laterals(ctx.grid).astype(np.int64)
    rows = _vertical_rows(space)
    r = simulate.simulate_many(np.repeat(lat, rows.shape[0], axis=0), np.tile(rows, (lat.shape[0], 1)),
                               ctx.with_policy("ncfp"), ci=ci)
    return r, float(np.min(np.where(r["valid"], r["total_cost_kg"], np.inf)))


@pytest.mark.parametrize("wx", ["jet", "gfs"])
def test_certified_optimum_equals_exhaustive_enumeration(tmp_path, jet_grib, wx):  # noqa: F811
    ctx = simulate.context(_scenario(tmp_path, str(jet_grib) if wx == "jet" else "embedded", 1, cn="4", eoc=5))
    lat = all_laterals(ctx.grid).astype(np.int64)
    rows = _vertical_rows(SPACE)
    assert SPACE.vertical_plans() == rows.shape[0] == 2 * 12 * 2
    la = np.repeat(lat, rows.shape[0], axis=0)
    ve = np.tile(rows, (lat.shape[0], 1))
    r = simulate.simulate_many(la, ve, ctx.with_policy("ncfp"), ci=30.0)
    assert r["valid"].sum() > 500
    best = float(np.min(np.where(r["valid"], r["total_cost_kg"], np.inf)))
    c = certify.solve(ctx, 30.0, SPACE)
    assert c.certified, c.reasons
    assert best - 1e-9 <= c.best_kg <= best + TOL_KG, (c.best_kg, best)
    assert SPACE.contains(c.vert)
    # pruning by cost so far too (the default) keeps fewer labels and the same optimum as pruning by
    # (time, mass) alone
    c0 = certify.solve(ctx, 30.0, SPACE, cost_dom=False)
    assert c0.certified and c0.best_kg == c.best_kg and (tuple(c0.lat), tuple(c0.vert)) == (tuple(c.lat), tuple(c.vert))
    assert c.stats["labels"] <= c0.stats["labels"] and c.stats["pruned"] >= c0.stats["pruned"]
    # the certificate's plan is a plan of the space, and the simulator gives it the certificate's number
    rr = simulate.simulate_many(c.lat[None, :], c.vert[None, :], ctx.with_policy("ncfp"), ci=30.0)
    assert rr["valid"][0] and float(rr["total_cost_kg"][0]) == c.best_kg
    s = c.summary(ctx.grid, incumbent_kg=best, incumbent_in_space=True)
    assert s["lower_bound_kg"] == round(c.best_kg, 3) and s["gap_pct"] == 0.0
    assert s["space"]["vertical_plans"] == rows.shape[0]


def test_a_space_of_one_plan_is_the_lateral_dp(tmp_path, jet_grib):  # noqa: F811
    ctx = simulate.context(_scenario(tmp_path, str(jet_grib), 2, cn="4", eoc=5))
    row = np.array([310, 840, 33, 35, 840, 850, 840, 840, 290])
    sp = certify.around(row, alt_levels=0, mach_steps=0)
    assert sp.vertical_plans() == 1
    c = certify.solve(ctx, 30.0, sp)
    v = decode(np.zeros((1, ctx.grid.n_seg + 1), dtype=np.int16), row[None, :].astype(np.int32))[0].vertical
    d = dp.solve(ctx, v, ci=30.0)
    assert c.certified and d.certified
    assert c.best_kg == d.total_cost_kg and tuple(c.lat) == d.plan.lateral.offsets


def test_around_and_the_label_limit(tmp_path, jet_grib):  # noqa: F811
    ctx = simulate.context(_scenario(tmp_path, str(jet_grib), 2, cn="4", eoc=5))
    row = np.array([310, 840, 33, 35, 840, 850, 840, 840, 290])
    sp = certify.around(row, alt_range=(29, 41), mach_range=(700, 880))
    assert len(sp.sections[0]) == 9 and sp.contains(row) and sp.finals == (838, 840, 842)
    c = certify.solve(ctx, 30.0, sp, max_labels=50)
    assert not c.certified and any("labels" in r for r in c.reasons)
    assert c.summary(ctx.grid)["lower_bound_kg"] is None
    # climb and descent laws around the row's, every 1 kt and 0.001, clipped to their ranges; the row's own in
    sp = certify.around(row, climb_steps=1, descent_steps=2, speed_ranges=((250, 310), (452, 880), (250, 320),
                                                                             (452, 839)))
    assert sp.climbs == ((309, 839), (309, 840), (309, 841), (310, 839), (310, 840), (310, 841))
    assert sp.descents == tuple((m, c) for m in (838, 839) for c in range(288, 293)) + ((840, 290),)
    assert sp.contains(row) and sp.vertical_plans() == certify.around(row).vertical_plans() * 6 * 11
    assert certify.around(row, climb_steps=3, speed_ranges=((320, 330), None, None, None)).climbs == ((310, 840),)
    assert sp.headline() == ("per section (levels x Machs, states): 1: FL320-340 x M0.838-0.842 (9); "
                             "2: FL340-360 x M0.848-0.852 (9); final Mach M0.838-0.842 (3); climb laws 309-310 kt x "
                             "M0.839-0.841 (6); descents M0.838-0.840 x 288-292 kt (11)")


@pytest.mark.parametrize("wx", ["jet", "gfs"])
def test_window_bounds_equal_exhaustive_enumeration(tmp_path, jet_grib, wx):  # noqa: F811
    """Per arrival window: the lower bound is the least fuel of any plan of the space arriving by the window's end,
    the best plan the least fuel inside the window (both against every plan simulated)."""
    ctx = simulate.context(_scenario(tmp_path, str(jet_grib) if wx == "jet" else "embedded", 1, cn="4", eoc=5))
    lat = all_laterals(ctx.grid).astype(np.int64)
    rows = _vertical_rows(SPACE)
    la = np.repeat(lat, rows.shape[0], axis=0)
    ve = np.tile(rows, (lat.shape[0], 1))
    r = simulate.simulate_many(la, ve, ctx.with_policy("ncfp"), ci=0.0)
    ok = r["valid"]
    t, fuel = r["time_s"][ok], r["fuel_kg"][ok]
    W = Windows.contiguous(float(np.median(t)), 9, 30.0)
    bounds, stats, reasons = certify.solve_windows(ctx, SPACE, W)
    assert not reasons and len(bounds) == W.n
    inside = W.index(t)
    assert len(set(inside[inside >= 0])) >= 4          # the windows test something
    exact = 0
    for k, b in enumerate(bounds):
        by = t <= W.hi[k]
        if not by.any():
            assert b.lower_bound_kg is None and b.best_kg is None
            continue
        assert b.lower_bound_kg is not None and abs(b.lower_bound_kg - fuel[by].min()) <= TOL_KG, k
        if b.best_kg is not None:                    # a plan of the space inside the window: bound <= optimum <= it
            best = fuel[inside == k].min()
            assert b.lower_bound_kg - TOL_KG <= best <= b.best_kg + TOL_KG, k
            assert b.lower_bound_kg <= b.best_kg + 1e-9 and b.gap_pct >= 0.0
            assert SPACE.contains(b.vert) and W.index(np.array([b.time_s]))[0] == k
            if b.gap_pct == 0.0:
                exact += 1
        else:
            assert b.summary()["gap_pct"] is None
            assert not (inside == k).any() or fuel[inside == k].min() >= b.lower_bound_kg - TOL_KG
    assert exact >= 2


def test_rta_certify_per_window(tmp_path, jet_grib):  # noqa: F811
    """rta --certify: every filled window gets a certificate over the space around its plan, never a worse plan."""
    from flightopt.workflows.rta import RTARunSettings, rta_options

    sc = _scenario(tmp_path, str(jet_grib), 1, cn="4", eoc=5)
    plain = rta_options(sc, RTARunSettings(windows=3, window_s=60.0, generations=30, population=20),
                        out_dir=str(tmp_path / "a"))
    rr = rta_options(sc, RTARunSettings(windows=3, window_s=60.0, generations=30, population=20, certify=True),
                     out_dir=str(tmp_path / "b"))
    c = rr.summary["certificate"]
    assert len(c["windows"]) == 3 and c["windows_certified"] >= 1 and "every climb law within +-4 kt" in c["space"]
    for k, w in enumerate(c["windows"]):
        if not plain.result.filled[k]:
            continue
        assert w["incumbent_kg"] == round(float(plain.result.ts_fuel[k]), 3)
        assert w["incumbent_in_space"] and float(rr.result.ts_fuel[k]) <= plain.result.ts_fuel[k] + 1e-9
        # the climb laws around the window's plan are in its space too (every 1 kt and 0.001)
        v0 = plain.result.ts_vert[k].astype(np.int64)
        assert w["vertical_plans"] == certify.default_space(rr.ctx, v0, climb_steps=4).vertical_plans() > \
            certify.default_space(rr.ctx, v0).vertical_plans()
        if w["certified"]:
            assert w["lower_bound_kg"] <= w["best_kg"] + 1e-9
            assert abs(w["best_kg"] - float(rr.result.ts_fuel[k])) < 1e-3
    on_disk = json.loads((tmp_path / "b" / "summary.json").read_text())
    assert on_disk["certificate"]["windows"] == c["windows"]


def test_rta_polish_keeps_arrivals_inside_and_never_loses_fuel(tmp_path, jet_grib):  # noqa: F811
    """rta's local search (the default: vertical moves; --polish: with the DP's routes): per window the plan
    burns no more than the GA's (local_search=False, the method as published), arrives inside the window
    (re-simulated), and the run is reproducible byte for byte."""
    from flightopt.workflows.rta import RTARunSettings, rta_options

    sc = _scenario(tmp_path, str(jet_grib), 1, cn="4", eoc=5)
    kw = dict(windows=3, window_s=30.0, generations=12, population=16)
    plain = rta_options(sc, RTARunSettings(**kw, local_search=False), out_dir=str(tmp_path / "a"))
    assert "polish" not in plain.summary and plain.result.filled.sum() >= 3
    runs = {d: rta_options(sc, RTARunSettings(**kw, polish=d != "v"), out_dir=str(tmp_path / d))
            for d in ("v", "b", "c")}
    assert runs["v"].summary["polish"]["routes"] is False and runs["b"].summary["polish"]["routes"] is True
    for d in ("v", "b"):
        res, ctx = runs[d].result, runs[d].ctx
        assert runs[d].summary["polish"]["windows_improved"] >= 1
        for k in np.flatnonzero(plain.result.filled):
            assert res.ts_fuel[k] <= plain.result.ts_fuel[k] + 1e-9
            r = simulate.simulate_many(res.ts_lat[k:k + 1], res.ts_vert[k:k + 1], ctx.with_policy("ncfp"), ci=0.0)
            assert r["valid"][0] and float(r["fuel_kg"][0]) == pytest.approx(res.ts_fuel[k], abs=1e-9)
            assert res.windows.index(r["time_s"])[0] == k
    assert (tmp_path / "b" / "rta_options.csv").read_bytes() == (tmp_path / "c" / "rta_options.csv").read_bytes()


def test_the_ladder_returns_the_largest_certified_space(tmp_path, jet_grib):  # noqa: F811
    ctx = simulate.context(_scenario(tmp_path, str(jet_grib), 2, cn="4", eoc=5))
    row = np.array([310, 840, 33, 35, 840, 850, 840, 840, 290])
    spaces = [certify.default_space(ctx, row, **kw) for kw in certify_wide.LADDER]
    certs = [certify.solve(ctx, 30.0, sp) for sp in spaces]
    assert all(c.certified for c in certs)
    sizes = [sp.vertical_plans() for sp in spaces]
    assert sizes == sorted(set(sizes))                                       # each space larger ...
    assert all(a.best_kg >= b.best_kg for a, b in zip(certs, certs[1:]))     # ... and holding the one before
    plain = certify.solve(ctx, 30.0, spaces[1], cost_dom=False)              # pruning by (time, mass) alone
    assert plain.certified and plain.best_kg == certs[1].best_kg and plain.stats["pruned"] < certs[1].stats["pruned"]
    c, space, tried = certify_wide.solve_ladder(ctx, 30.0, row)
    assert space == spaces[-1] and c.best_kg == certs[-1].best_kg
    assert [a["certified"] for a in tried] == [True] * len(spaces)
    # a label limit between the first two searches' sizes: the smallest space's certificate, the next one
    # reported as not certified
    limit = (certs[0].stats["labels"] + certs[1].stats["labels"]) // 2
    c, space, tried = certify_wide.solve_ladder(ctx, 30.0, row, max_labels=limit)
    assert space == spaces[0] and c.certified and c.best_kg == certs[0].best_kg
    assert [a["certified"] for a in tried] == [True, False] and "labels" in tried[1]["not_certified_because"][0]
    assert tried[1]["vertical_plans"] == spaces[1].vertical_plans()
    # not even the smallest: its certificate, not certified
    c, space, tried = certify_wide.solve_ladder(ctx, 30.0, row, max_labels=certs[0].stats["labels"] // 2)
    assert space == spaces[0] and not c.certified and len(tried) == 1
