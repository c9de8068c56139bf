"""The branch-and-bound certificate over wide spaces
(flightopt.optimize.certify_wide): against exhaustive enumeration of a small
space (every lateral x every vertical plan simulated) on the real GFS field
and on an analytic jet of one time, against the plain label search on a
wider space, below every upper bound; what it refuses."""

from __future__ import annotations

import numpy as np
import pytest
from test_certify import SPACE, _vertical_rows, enumerate_space
from test_dp import T_START, T_START_S, _scenario, all_laterals, moving_jet, write_grib2
from test_dp import jet_grib as jet_grib  # noqa: F401  (the fixture)

from flightopt import simulate
from flightopt.errors import PlanError
from flightopt.optimize import certify, certify_wide

ROW = np.array([310, 840, 33, 35, 840, 850, 840, 840, 290])


@pytest.fixture(scope="module", params=["gfs", "jet"])
def ctx1(request, tmp_path_factory):
    """The small route in a forecast of one time: the real GFS field, or a jet."""
    d = tmp_path_factory.mktemp("w")
    wx = "embedded"
    if request.param == "jet":
        wx = str(d / "jet1.grib2")
        write_grib2(wx, [T_START], [150, 200, 250, 300, 400, 500, 700, 750], np.arange(62.0, 38.0, -1.0),
                    np.arange(-30.0, 0.1, 1.0), moving_jet(T_START_S, lat0=50.0, drift_deg_per_h=2.0))
    return simulate.context(_scenario(d, wx, 1, cn="4", eoc=5))


def test_wide_certificate_equals_exhaustive_enumeration(ctx1):
    r, best = enumerate_space(ctx1, SPACE)
    assert r["valid"].sum() > 500
    loose = certify_wide.solve(ctx1, 30.0, SPACE, 1e9)
    assert loose.exact and loose.best_kg is not None and abs(loose.best_kg - best) < 1e-6
    for ub in (best + 40.0, best):
        w = certify_wide.solve(ctx1, 30.0, SPACE, ub)
        assert w.reasons == [] and w.search_reasons == [] and w.exact and w.lower_bound_kg is not None
        assert w.best_kg is not None and abs(w.best_kg - best) < 1e-6, (w.best_kg, best)
        assert w.lower_bound_kg == min(w.best_kg, ub)
        assert w.root_bound_kg <= best + 1e-9                   # the backward bound alone is below the optimum
        rr = simulate.simulate_many(w.lat[None, :], w.vert[None, :], ctx1.with_policy("ncfp"), ci=30.0)
        assert rr["valid"][0] and float(rr["total_cost_kg"][0]) == w.best_kg and SPACE.contains(w.vert)
        s = w.summary(ctx1.grid)
        assert s["proven"] and s["gap_pct"] == 0.0 and s["space"]["vertical_plans"] == 48
        # groups no plan below the upper bound passes are not flown backward
        assert w.stats["backward"]["expansions"] < loose.stats["backward"]["expansions"]
    # an upper bound below the optimum: nothing cheaper exists, and the bound says no more than that
    w = certify_wide.solve(ctx1, 30.0, SPACE, best - 25.0)
    assert w.exact and w.best_kg is None and w.lower_bound_kg == best - 25.0
    assert w.stats["search"]["over_ub"] > 0


def test_wide_certificate_over_climbs_and_descents_equals_exhaustive_enumeration(ctx1):
    """Several climb laws and descents: the climbs merge after the TOC, every descent is flown at every finish
    (the backward pass's zone included); the optimum and the bounds still those of every plan simulated."""
    import dataclasses

    space = dataclasses.replace(SPACE, descents=((840, 290), (800, 310), (780, 270)))
    r, best = enumerate_space(ctx1, space)
    r1, best1 = enumerate_space(ctx1, SPACE)
    for ub in (best + 40.0, best):
        w = certify_wide.solve(ctx1, 30.0, space, ub)
        assert w.exact and w.best_kg is not None and abs(w.best_kg - best) < 1e-6, (w.best_kg, best)
        assert w.root_bound_kg <= best + 1e-9 and space.contains(w.vert)
    assert best <= best1                                # a larger space: no worse
    assert w.summary(ctx1.grid)["space"]["vertical_plans"] == 3 * SPACE.vertical_plans()


def test_wide_certificate_equals_the_label_search_on_a_wider_space(ctx1):
    space = certify.default_space(ctx1, ROW, alt_levels=2, mach_steps=2)
    exact = certify.solve(ctx1, 30.0, space)
    assert exact.certified
    start = certify.solve(ctx1, 30.0, certify.default_space(ctx1, ROW, alt_levels=0, mach_steps=0))
    assert start.best_kg > exact.best_kg            # the row's own best route: an upper bound, not the optimum
    w = certify_wide.solve(ctx1, 30.0, space, start.best_kg)
    assert w.exact and w.best_kg == exact.best_kg and w.lower_bound_kg == exact.best_kg
    assert w.stats["search"]["labels"] < exact.stats["labels"]      # the bounds pruned
    assert exact.best_kg * (1 - 0.01) < w.root_bound_kg <= exact.best_kg + 1e-9


def test_wide_certificate_refuses_what_it_does_not_model(tmp_path, jet_grib):  # noqa: F811
    ctx = simulate.context(_scenario(tmp_path, str(jet_grib), 1, cn="4", eoc=5))      # 3-hourly: several times
    with pytest.raises(PlanError, match="one time"):
        certify_wide.solve(ctx, 30.0, SPACE, 1e9)


def test_the_ladder_by_branch_and_bound(ctx1):
    """optimize --certify's spaces by branch and bound below the answer, largest first: the box of every level
    within +-2,000 ft and every Mach within +-0.004 certified at once, the plain label search's certificate with
    fewer labels; when it is not certified (here: the label limit), the next smaller one."""
    start = certify.solve(ctx1, 30.0, certify.default_space(ctx1, ROW, alt_levels=0, mach_steps=0))
    c, space, tried = certify_wide.solve_ladder(ctx1, 30.0, ROW, lat=start.lat, incumbent_kg=start.best_kg)
    plain = certify.solve(ctx1, 30.0, space)
    box = certify.default_space(ctx1, ROW, **certify_wide.LADDER_BB[-1])
    for k, sec in enumerate(box.sections):       # every level and every thousandth around the section's own
        assert sorted(sec) == [(ROW[2 + k] + da, ROW[4 + k] + dm) for da in range(-2, 3) for dm in range(-4, 5)]
    # and every climb law within +-4 kt x +-0.004 of the row's, every 1 kt and 0.001; the row's descent
    assert box.climbs == tuple((ROW[0] + dc, ROW[1] + dm) for dc in range(-4, 5) for dm in range(-4, 5))
    assert box.descents == ((ROW[-2], ROW[-1]),)
    assert space == box
    assert c.certified and c.best_kg == plain.best_kg and plain.certified
    assert [(a["method"], a["certified"], a["gap_pct"]) for a in tried] == [
        ("branch and bound below the answer", True, 0.0)]
    assert tried[0]["labels"] < plain.stats["labels"]
    limit = c.stats["passes"]["relaxation"]["labels"] - 1
    c1, space1, tried1 = certify_wide.solve_ladder(ctx1, 30.0, ROW, max_labels=limit, lat=start.lat,
                                                    incumbent_kg=start.best_kg)
    assert [a["certified"] for a in tried1] == [False, True] and "labels" in tried1[0]["not_certified_because"][0]
    assert space1 == certify.default_space(ctx1, ROW, **certify_wide.LADDER_BB[-2]) and c1.certified
    assert c1.best_kg >= c.best_kg        # the box (every thousandth) holds it and may hold cheaper plans
    rr = simulate.simulate_many(c.lat[None, :], c.vert[None, :], ctx1.with_policy("ncfp"), ci=30.0)
    assert float(rr["total_cost_kg"][0]) == c.best_kg
    # without the answer's route: the plain search
    c2, _, tried2 = certify_wide.solve_ladder(ctx1, 30.0, ROW)
    assert c2.best_kg == c1.best_kg and tried2[-1]["method"] == "label search"     # its largest: LADDER[-1]



# demo's default answer at CI 30 (seed 1): climb, levels and Machs of its 10 sections, final Mach, descent
DEMO_ROW = np.array([320, 880, 29, 32, 32, 33, 33, 33, 33, 34, 34, 34, 822, 832, 832, 832, 832, 831, 831, 831, 831,
                     831, 830, 760, 306])


def test_the_zone_bound_at_the_eoc_is_the_cost_to_go_from_the_optimums_own_mass():
    """Flown from the optimum's own mass at its EOC label (demo, every route, the answer's vertical plan), the
    backward pass's bound there (the zone searched on to WPT_final) is at most the optimum's real cost to go and
    within 0.05 % of it: a label the zone pruned is bounded by the labels of its own EOC label only (counting
    the labels of other EOC labels, which start from other masses, made it 2.3 % low)."""
    import dataclasses

    from flightopt.objective import total_cost
    from flightopt.optimize.dp_paths import F_VIRTUAL, G_LAB, L_FLAG, L_FM, L_I, L_J, L_M, L_PAR, L_ST, L_T
    from flightopt.scenario import load_scenario
    from flightopt.simulate import layout as LY

    ctx = simulate.context(load_scenario("demo"))
    space = certify.default_space(ctx, DEMO_ROW, alt_levels=0, mach_steps=0)
    cf = ctx.cf.copy()
    cf[LY.FUEL0] = np.inf
    relaxed = dataclasses.replace(ctx, cf=cf)
    mlo, tlo, glo = certify_wide._groups(ctx, space, certify._search(relaxed, 30.0, space, certify.MAX_LABELS, merge=True))
    e = certify._search(ctx, 30.0, space, certify.MAX_LABELS, cost_dom=True)
    cost = total_cost(e.fuel_kg, e.time_s, 30.0) + e.avoid_kg
    k = int(np.argmin(cost))
    n_fm, eoc = len(space.finals), int(ctx.ic[LY.IC_EOC])
    a, at_eoc = int(e.fin[k, G_LAB]), None
    while a >= 0:
        if int(e.lab[a, L_I]) == eoc and not int(e.lab[a, L_FLAG]) & F_VIRTUAL:
            at_eoc = e.lab[a].copy()
        a = int(e.lab[a, L_PAR])
    j, v = int(at_eoc[L_J]), int(at_eoc[L_ST]) * (n_fm + 1) + int(at_eoc[L_FM]) + 1
    togo = cost[k] - total_cost(ctx.cf[LY.M0] - at_eoc[L_M], at_eoc[L_T] - ctx.cf[LY.T0], 30.0)
    own = mlo.copy()
    own[eoc, j, v] = at_eoc[L_M]            # with no upper bound every group flies from the mass given here
    hc = np.zeros_like(mlo)
    certify._search(relaxed, 30.0, space, 0, merge=True, togo=(1, hc, own, tlo, glo, np.inf))
    assert togo * (1 - 0.0005) < hc[eoc, j, v] <= togo + 1e-6, (hc[eoc, j, v], togo)


def test_a_relaxation_that_proves_nothing_proves_no_certificate(ctx1, monkeypatch):
    """The bounds start from the relaxation's least masses, earliest times and least costs so far: when the
    relaxation met an event that breaks its argument (here one made up), nothing is proven and the search is not
    exact, though its best plan is still returned."""
    real = certify._search

    def search(*a, **kw):
        f = real(*a, **kw)
        if kw.get("merge") and kw.get("togo") is None:
            f.reasons.append("3 flights standing for others failed (made up)")
        return f

    r, best = enumerate_space(ctx1, SPACE)
    monkeypatch.setattr(certify, "_search", search)
    w = certify_wide.solve(ctx1, 30.0, SPACE, best + 40.0)
    assert not w.exact and w.lower_bound_kg is None and not w.summary(ctx1.grid)["proven"]
    assert w.reasons == ["the relaxation the bounds start from: 3 flights standing for others failed (made up)"]
    assert w.best_kg is not None and abs(w.best_kg - best) < 1e-6


def _window_case(ctx):
    """A 120 s arrival window around the median flight time of the enumerated space at CI 0: (every plan's fuel +
    avoid cost, inf where invalid; the window; which plans arrive inside it)."""
    from flightopt.optimize.windows import Windows

    r, _ = enumerate_space(ctx, SPACE, ci=0.0)
    fuel = np.where(r["valid"], r["fuel_kg"] + r["airspace_kg"], np.inf)
    t = np.asarray(r["time_s"])
    mid = float(np.median(t[np.isfinite(fuel)]))
    win = Windows.explicit([(mid - 60.0, mid + 60.0)])
    return fuel, win, (win.index(t) == 0) & np.isfinite(fuel)


def test_a_window_by_branch_and_bound_equals_enumeration_and_the_plain_search(ctx1):
    """rta --certify's window by branch and bound below a plan inside it (the worst valid one, and the median):
    the least fuel of the window over the enumerated space, certified, as the windows' plain label search gives
    it; below the median plan the bounds drop labels."""
    fuel, win, inside = _window_case(ctx1)
    assert inside.sum() > 20
    best = float(fuel[inside].min())
    (p,), _, preasons = certify.solve_windows(ctx1, SPACE, win)
    assert preasons == [] and p.certified
    for incumbent in (float(fuel[inside].max()), float(np.median(fuel[inside]))):
        b, stats, reasons = certify_wide.solve_window(ctx1, SPACE, win, incumbent)
        assert reasons == [] and b.certified
        assert abs(b.best_kg - best) < 1e-6 and abs(b.lower_bound_kg - best) < 1e-6, (b, best)
        assert (b.lower_bound_kg, b.best_kg) == (p.lower_bound_kg, p.best_kg)
    assert stats["over_ub"] > 0


def _made_up(real, reason: str):
    """``real`` (returning a (result, statistics, reasons) triple) with a made-up reason appended."""
    def wrapped(*a, **kw):
        r, st, rs = real(*a, **kw)
        return r, st, rs + [reason]
    return wrapped


def test_a_window_branch_and_bound_does_not_certify_falls_back_to_the_plain_search(ctx1, monkeypatch):
    """rta --certify's window: when branch and bound is not certified (here a made-up failure), the plain
    windows' search is run and its certificate kept."""
    from flightopt.optimize import certify_rta
    fuel, win, inside = _window_case(ctx1)
    k = int(np.nonzero(inside)[0][0])                  # a plan inside the window: its fuel is the upper bound
    monkeypatch.setattr(certify_wide, "solve_window", _made_up(certify_wide.solve_window,
                                                               "2 flights standing for others failed (made up)"))
    # the plan's rows are only used under areas with a level band: none here
    b, stats, reasons = certify_rta._window(ctx1, SPACE, win, None, None, float(fuel[k]), certify.MAX_LABELS)
    assert reasons == [] and b.certified and stats["method"] == "label search"
    assert stats["branch_and_bound"]["not_certified_because"][-1].endswith("(made up)")
    assert abs(b.best_kg - float(fuel[inside].min())) < 1e-6


def test_a_window_search_not_exact_is_bounded_by_the_backward_pass(ctx1, monkeypatch):
    """rta --certify's window when the bounds are proven but the branch and bound's search is not exact (here a
    made-up failure of a pruning flight; on demo's window 24 a TOD that jumps with the mass): the window's lower
    bound is the backward pass's, below every plan of the space inside the window, certified with its gap; the
    plain search is tried too and its certificate kept when it is exact, else the backward bound with the
    cheaper of the two plans."""
    from flightopt.optimize import certify_rta
    fuel, win, inside = _window_case(ctx1)
    best = float(fuel[inside].min())
    k = int(np.nonzero(inside)[0][0])
    real_search = certify._search

    def not_exact(*a, **kw):
        f = real_search(*a, **kw)
        togo = kw.get("togo")
        if togo is not None and togo[0] == 0:           # the search below the bounds, not the passes making them
            f.reasons = list(f.reasons) + ["1 flight that had pruned another failed later (made up)"]
        return f

    monkeypatch.setattr(certify, "_search", not_exact)
    b, stats, reasons = certify_wide.solve_window(ctx1, SPACE, win, float(fuel[k]))
    assert reasons == [] and b.certified and stats["search_not_exact_because"][-1].endswith("(made up)")
    root = stats["passes"]["backward"]
    assert b.lower_bound_kg <= best + 1e-6 and b.best_kg >= best - 1e-6 and b.gap_pct >= 0.0, (b, best, root)
    assert "backward pass" in stats["lower_bound_from"]
    c, cstats, creasons = certify_rta._window(ctx1, SPACE, win, None, None, float(fuel[k]), certify.MAX_LABELS)
    assert creasons == [] and cstats["method"] == "label search" and abs(c.lower_bound_kg - best) < 1e-6
    monkeypatch.setattr(certify, "solve_windows", _made_up(certify.solve_windows,
                                                           "2 flights that had pruned another failed later (made up)"))
    d, dstats, dreasons = certify_rta._window(ctx1, SPACE, win, None, None, float(fuel[k]), certify.MAX_LABELS)
    assert dreasons == [] and d.certified and "backward pass" in dstats["lower_bound_from"]
    assert d.lower_bound_kg == b.lower_bound_kg and abs(d.best_kg - best) < 1e-6
    assert dstats["label_search"]["not_certified_because"][-1].endswith("(made up)")


def test_whole_range_laws_find_a_cheaper_descent_and_none_past_the_best(ctx1):
    """optimize --certify's check of every gene over its whole range, one at a time (the rest of the plan
    fixed): the counts are the ranges', the best is the simulator's best, a plan with a poor descent is shown
    one cheaper, and the plan with that descent is shown none there."""
    from flightopt.optimize import manoeuvres
    from flightopt.optimize import operators as op

    start = certify.solve(ctx1, 30.0, certify.default_space(ctx1, ROW, alt_levels=0, mach_steps=0))
    bd = op.bounds_for(ctx1)
    poor = start.vert.copy()
    poor[-2], poor[-1] = bd.descent_mach[0], bd.descent_cas[0]          # the slowest descent
    cost = float(simulate.simulate_many(start.lat[None, :], poor[None, :], ctx1.with_policy("ncfp"),
                                        ci=30.0)["total_cost_kg"][0])
    w = manoeuvres.whole_range(ctx1, 30.0, start.lat, poor, cost)
    assert w["climb"]["plans"] == (bd.climb_cas[1] - bd.climb_cas[0] + 1) * (bd.climb_mach[1] - bd.climb_mach[0] + 1)
    assert w["descent"]["plans"] == (bd.descent_mach[1] - bd.descent_mach[0] + 1) * (
        bd.descent_cas[1] - bd.descent_cas[0] + 1)
    n_m = bd.cruise_mach[1] - bd.cruise_mach[0] + 1
    assert w["final_mach"]["plans"] == n_m and w["section_mach"]["plans"] == 2 * n_m     # 2 sections
    a0, a1 = int(poor[2]), int(poor[3])                       # levels: section 1 up to section 2's, 2 from 1's on
    assert w["section_level"]["plans"] == (a1 - 29 + 1) + (41 - a0 + 1)
    assert w["descent"]["cheaper"] and w["descent"]["best_kg"] < cost - 1.0 and "not optimal" in w["proven"]
    better = poor.copy()
    better[-2], better[-1] = w["descent"]["best"]
    c2 = float(simulate.simulate_many(start.lat[None, :], better[None, :], ctx1.with_policy("ncfp"),
                                      ci=30.0)["total_cost_kg"][0])
    assert round(c2, 3) == w["descent"]["best_kg"]
    again = manoeuvres.whole_range(ctx1, 30.0, start.lat, better, c2)
    assert not again["descent"]["cheaper"] and again["descent"]["best_kg"] == w["descent"]["best_kg"]


def test_optimize_certify_end_to_end(tmp_path):
    """`optimize --certify` on the small route in the real GFS field (one time: branch and bound): the box x
    the climbs certified, the summary and the output say the space, what it leaves out and the whole-range
    check of the climb and descent laws; the plan written is the certificate's."""
    import json

    from test_dp import _cli

    _scenario(tmp_path, "embedded", 1, cn="4", eoc=5)
    p = tmp_path / "s-1-40-5.toml"
    r = _cli("optimize", "--scenario", p, "--population", 10, "--generations", 8, "--seed", 2, "--certify",
             "--no-plots", "--out", tmp_path / "o")
    assert r.exit_code == 0, r.output
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    c = s["certificate"]
    assert c["certified"] and c["gap_pct"] == 0.0 and len(c["spaces_tried"]) == 1
    assert len(c["space"]["climbs_cas_kt_mach"]) > 1 and "climb laws" in c["space"]["summary"]
    w = c["whole_range_laws"]
    assert w["climb"]["plans"] > 1000 and w["descent"]["plans"] > 1000
    for law in ("climb", "descent", "section_mach", "final_mach", "section_level"):    # its own value is in
        assert w[law]["cheaper"] or abs(w[law]["best_kg"] - c["best_kg"]) < 1e-3
    text = " ".join(r.output.split())               # the console wraps long lines
    assert "the space:" in text and "whole range" in text and "not proven outside the space" in text
    assert abs(c["best_kg"] - s["total_cost_kg"]) < 1e-3


@pytest.fixture(scope="module")
def heavy(tmp_path_factory):
    """The small route in the real GFS field at 260 t: near the ceiling the envelope binds (climb margin,
    unstable speed at slow Machs, no room to descend after the EOC from the highest levels)."""
    from test_dp import SMALL

    from flightopt.scenario import load_scenario

    p = tmp_path_factory.mktemp("heavy") / "s.toml"
    p.write_text(SMALL.format(wx="embedded", nw=1, dev=40, cn="4", eoc=5).replace("mass_kg = 250000",
                                                                                  "mass_kg = 260000"))
    return simulate.context(load_scenario(str(p)))


def _high(a0: int, machs: tuple) -> certify.Space:
    return certify.Space(climbs=((310, 840), (330, 850)),
                         sections=(tuple((a, m) for a in (a0, a0 + 2) for m in machs),
                                   tuple((a, m) for a in (a0 + 2, a0 + 4) for m in machs)),
                         finals=(840, 720), descents=((840, 290),))


def test_a_heavier_flights_failure_is_searched_again_by_lighter_flights_only(heavy):
    """Flights that had pruned lighter ones fail later (the climb margin, unstable speed): the search is run
    again with the same bounds, pruning only by no heavier flights; it is exact, and its optimum is the
    enumerated one."""
    space = _high(37, (700, 740, 840))
    r, best = enumerate_space(heavy, space)
    assert np.isfinite(best)
    for ub in (best + 40.0, best):
        w = certify_wide.solve(heavy, 30.0, space, ub)
        if ub > best:                       # (at the optimum itself the bounds leave too few labels to fail)
            first = w.stats["first_search"]
            assert first["marked_fails"] > 0 and "failed later" in first["reasons"][0]
            assert w.stats["search"]["pruning"] == certify_wide.LIGHTER_ONLY
            assert w.stats["search"]["marked_fails"] == 0
        assert w.exact and w.best_kg is not None and abs(w.best_kg - best) < 1e-6, (w.best_kg, best)


def test_a_backward_flight_that_cannot_descend_after_the_eoc_counts_its_group_at_no_cost(heavy):
    """From the highest levels a flight standing for a group at the EOC may find no room to descend (TOD before
    the EOC) where a heavier flight of the group would. It used to be dropped, and the bounds
    cut every plan (a certificate of 'nothing cheaper' over a space holding cheaper plans); then its failure made
    every bound unproven; now its EOC label's bound is 0 (no cost to go, true of every flight): the bounds are
    proven, and the certificate is the enumerated optimum."""
    space = _high(39, (700, 760, 840))
    r, best = enumerate_space(heavy, space)
    assert np.isfinite(best)
    w = certify_wide.solve(heavy, 30.0, space, best + 40.0)
    back = w.stats["backward"]
    assert back["zone_fails_at_no_cost"] >= 1 and back["zone_fails"] == 0 and not w.reasons, (back, w.reasons)
    assert w.root_bound_kg <= best + 1e-6
    assert w.exact and w.lower_bound_kg == pytest.approx(best, abs=1.0), (w.lower_bound_kg, best)
    # the certificate of the space around the enumerated optimum: never a bound above a plan of the space
    lat = all_laterals(heavy.grid).astype(np.int64)
    rows = _vertical_rows(space)
    k = int(np.argmin(np.where(r["valid"], r["total_cost_kg"], np.inf)))
    c = certify_wide.solve_space(heavy, 30.0, space, rows[k % rows.shape[0]], lat[k // rows.shape[0]], best)
    assert c.bound_kg is None or c.bound_kg <= best + 1e-6


def test_every_level_of_the_template_is_a_space(ctx1):
    """dp --full --alt-levels 15 (the option's range 0-30): the levels clipped to the template's cruise levels, so
    every level of the template is in every section (the demo's every-level certificate: docs/optimality.md)."""
    lo, hi = (int(a // 1000) for a in ctx1.scenario.vertical.cruise_alt_ft)
    space = certify.default_space(ctx1, ROW, alt_levels=15, mach_step=2, mach_steps=1)
    for k, sec in enumerate(space.sections):
        assert sorted({a for a, _ in sec}) == list(range(lo, hi + 1))
        assert sorted({m for _, m in sec}) == [ROW[4 + k] - 2, ROW[4 + k], ROW[4 + k] + 2]
