"""The whole-space lower bound (flightopt.optimize.bound): below the exhaustive
optimum of a small space and below every sampled plan of a wide one; the
mass monotonicity it rests on, checked on the simulator; what it refuses."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from test_certify import SPACE, _vertical_rows, enumerate_space
from test_dp import _scenario, all_laterals
from test_dp import jet_grib as jet_grib  # noqa: F401  (the fixture)

from flightopt import simulate
from flightopt.errors import PlanError
from flightopt.optimize import bound
from flightopt.plan import V_CLIMB_CAS, V_CLIMB_MACH, v_alt, v_descent_cas, v_descent_mach, v_final_mach, v_mach


@pytest.fixture(scope="module")
def gfs_ctx(tmp_path_factory):
    """The small route in the real (single-time) GFS forecast."""
    return simulate.context(_scenario(tmp_path_factory.mktemp("b"), "embedded", 1, cn="4", eoc=5))


def test_bound_is_proven_and_below_the_exhaustive_optimum(gfs_ctx):
    ctx = gfs_ctx
    rows = _vertical_rows(SPACE)
    _, best = enumerate_space(ctx, SPACE)
    b = bound.solve(ctx, 30.0, SPACE)
    assert b.lower_bound_kg is not None, b.reasons
    assert b.lower_bound_kg <= best + 1e-9
    assert b.lower_bound_kg >= best * (1.0 - 1e-3)          # and useful: within 0.1 % (measured 0.009 %)
    s = b.summary(ctx.grid, best_kg=best)
    assert s["proven"] and 0.0 <= s["gap_pct"] < 0.1 and s["space"]["vertical_plans"] == rows.shape[0]


def _random_rows(rng, space, K, n, max_step=99):
    """n random vertical rows of ``space`` (altitudes never decreasing, by at
    most ``max_step`` thousand ft from section to section)."""
    out = []
    secs = [sorted(s) for s in space.sections]
    while len(out) < n:
        states = [secs[k][rng.integers(len(secs[k]))] for k in range(K)]
        if any(not 0 <= states[k + 1][0] - states[k][0] <= max_step for k in range(K - 1)):
            continue
        row = np.zeros(3 * K + 5, dtype=np.int64)
        row[V_CLIMB_CAS], row[V_CLIMB_MACH] = space.climbs[rng.integers(len(space.climbs))]
        for k, (a, m) in enumerate(states):
            row[v_alt(K, k)], row[v_mach(K, k)] = a, m
        row[v_final_mach(K)] = space.finals[rng.integers(len(space.finals))]
        row[v_descent_mach(K)], row[v_descent_cas(K)] = space.descents[rng.integers(len(space.descents))]
        out.append(row)
    return np.array(out)


def test_wide_bound_is_below_every_sampled_plan_of_its_space(gfs_ctx):
    """Random plans of the wide space with step climbs of at most 2,000 ft (so that their manoeuvres stay inside
    their sections, as the space requires)."""
    ctx = gfs_ctx
    w = bound.wide_space(ctx, mach_step=20, climb=(70, 90), descent=(90, 70), levels=(31, 39))
    K = len(w.sections)
    assert w.vertical_plans() > 10**6
    b = bound.solve(ctx, 30.0, w)
    assert b.lower_bound_kg is not None, b.reasons
    rng = np.random.default_rng(3)
    lat = all_laterals(ctx.grid).astype(np.int64)
    rows = _random_rows(rng, w, K, 3000, max_step=2)
    la = lat[rng.integers(lat.shape[0], size=rows.shape[0])]
    r = simulate.simulate_many(la, rows, ctx.with_policy("ncfp"), ci=30.0)
    assert r["valid"].sum() > 100
    assert b.lower_bound_kg <= float(np.min(np.where(r["valid"], r["total_cost_kg"], np.inf))) + 1e-9


def test_fuel_grows_with_mass_and_a_lighter_flight_flies_where_a_heavier_does(tmp_path, jet_grib):  # noqa: F811
    """What the relaxation rests on, on random plans of the simulator: with the start mass lower by 2 t every
    valid plan stays valid (but for fuel) and burns less (the same time at fixed Machs, or less in climbs)."""
    sc = _scenario(tmp_path, "embedded", 1, cn="4", eoc=5)
    heavy = simulate.context(sc)
    light = simulate.context(sc.derive(start={**sc.start.model_dump(), "mass_kg": sc.start.mass_kg - 2000.0}))
    rng = np.random.default_rng(5)
    w = bound.wide_space(heavy, mach_step=10, climb=(20, 20), descent=(20, 20))
    rows = _random_rows(rng, w, len(w.sections), 2000)
    lat = all_laterals(heavy.grid).astype(np.int64)
    la = lat[rng.integers(lat.shape[0], size=rows.shape[0])]
    rh = simulate.simulate_many(la, rows, heavy.with_policy("ncfp"), ci=30.0)
    rl = simulate.simulate_many(la, rows, light.with_policy("ncfp"), ci=30.0)
    ok = rh["valid"]
    assert ok.sum() > 100
    assert rl["valid"][ok].all()
    assert (rl["fuel_kg"][ok] <= rh["fuel_kg"][ok] + 1e-6).all()
    # what the certificate's pruning by cost so far rests on: the lighter flight's total cost is no higher
    assert (rl["total_cost_kg"][ok] <= rh["total_cost_kg"][ok] + 1e-6).all()


def test_bound_refuses_what_it_does_not_model(tmp_path, jet_grib):  # noqa: F811
    ctx = simulate.context(_scenario(tmp_path, str(jet_grib), 1, cn="4", eoc=5))      # 3-hourly: several times
    with pytest.raises(PlanError, match="one time"):
        bound.solve(ctx, 30.0, SPACE)


def test_grid_keeps_both_ends():
    assert bound._grid(680, 880, 30) == [680, 710, 740, 770, 800, 830, 860, 880]
    assert list(itertools.islice(bound._grid(250, 250, 10), 3)) == [250]


def test_bound_command(tmp_path, jet_grib):  # noqa: F811
    import json

    from test_dp import _cli

    _scenario(tmp_path, "embedded", 1, cn="4", eoc=5)
    sc_file = tmp_path / "s-1-40-5.toml"
    r = _cli("plan", "ort", "--scenario", sc_file, "--alt-ft", 35000, "--mach", 0.84, "--out", tmp_path / "ort.json")
    assert r.exit_code == 0, r.output
    r = _cli("bound", "--scenario", sc_file, "--plan", tmp_path / "ort.json", "--mach-step", 40, "--speed-step", 100,
             "--levels", "31-39", "--out", tmp_path / "b")
    assert r.exit_code == 0, r.output
    d = json.loads((tmp_path / "b" / "bound.json").read_text())
    assert d["proven"] and d["lower_bound_kg"] <= d["plan_total_cost_kg"] and d["gap_pct"] >= 0.0
    assert "lower bound" in r.output and "within" in r.output
    # --certify over the same wide space: branch and bound below the great-circle plan's cost finds a cheaper
    # plan (written, and the simulator agrees); heavy flights fail at slow Machs (unstable speed) where the lighter
    # ones they pruned might not, so the first search is not exact; searched again with the same bounds, pruning
    # only by no heavier flights, it is: the certificate is exact, above the backward bound (the cases against
    # enumeration: tests/test_certify_wide.py)
    r = _cli("bound", "--scenario", sc_file, "--plan", tmp_path / "ort.json", "--mach-step", 40, "--speed-step", 100,
             "--levels", "31-39", "--certify", "--out", tmp_path / "bc")
    assert r.exit_code == 0, r.output
    c = json.loads((tmp_path / "bc" / "bound.json").read_text())["certificate"]
    assert "failed later" in c["stats"]["first_search"]["reasons"][0] and "no heavier" in c["pruning"]
    assert c["proven"] and c["exact"] and c["not_exact_because"] == [] and c["gap_pct"] == 0.0
    assert c["found_better"] and d["lower_bound_kg"] < c["backward_bound_kg"] <= c["lower_bound_kg"] == c["best_kg"]
    assert c["best_kg"] < d["plan_total_cost_kg"] and c["upper_bound_kg"] == round(d["plan_total_cost_kg"], 3)
    r2 = _cli("simulate", "--scenario", sc_file, "--plan", tmp_path / "bc" / "plan.json", "--no-plots",
              "--out", tmp_path / "bcs")
    assert r2.exit_code == 0, r2.output
    assert json.loads((tmp_path / "bcs" / "summary.json").read_text())["total_cost_kg"] == pytest.approx(
        c["best_kg"], abs=1e-3)
    assert "certified by branch and bound" in r.output and "a cheaper plan" in r.output
    no_route = _cli("bound", "--scenario", sc_file, "--certify", "--out", tmp_path / "bd")
    assert no_route.exit_code == 2 and "--plan" in no_route.output, no_route.output
    bad = _cli("bound", "--scenario", sc_file, "--levels", "39-31", "--out", tmp_path / "c")
    assert bad.exit_code == 2 and "LOW <= HIGH" in bad.output
    _scenario(tmp_path, str(jet_grib), 2, cn="4", eoc=5)
    multi = _cli("bound", "--scenario", tmp_path / "s-2-40-5.toml", "--out", tmp_path / "d")
    assert multi.exit_code == 2 and "one time" in multi.output, multi.output


def test_failed_finishes_count_at_their_cost_so_far_and_the_bound_holds(tmp_path):
    """At 260 t with the EOC at node 6 the relaxation's optimistic flights fail their descent (TOD not converged,
    no room to descend from the high levels) where the heavier flights they stand for might not: every such
    failure was in a finish, so each counts at a floor (the finish flown 50 kg lighter, else its label's cost so
    far): the bound is proven, at most the relaxed value, and below every plan of the space flown one by one."""
    from test_dp import SMALL

    from flightopt.optimize import certify
    from flightopt.scenario import load_scenario

    p = tmp_path / "s.toml"
    p.write_text(SMALL.format(wx="embedded", nw=1, dev=40, cn="4", eoc=6).replace("mass_kg = 250000",
                                                                                  "mass_kg = 260000"))
    ctx = simulate.context(load_scenario(str(p)))
    space = certify.Space(climbs=((310, 840),),
                          sections=(tuple((a, m) for a in (37, 39) for m in (760, 800, 840)),
                                    tuple((a, m) for a in (37, 39, 41) for m in (760, 800, 840))),
                          finals=(840, 800, 760), descents=((840, 290), (780, 250)))
    b = bound.solve(ctx, 30.0, space)
    st = b.stats
    assert st["marked_fails"] > 0 and st["marked_fails"] + st["spill_fails"] == st["zone_fails_at_no_cost"]
    assert b.reasons == [] and b.lower_bound_kg is not None
    assert b.lower_bound_kg == pytest.approx(min(b.relaxed_kg, st["fail_floor_kg"]))
    assert st["failures_at_no_cost"]["finishes"] == st["marked_fails"] + st["spill_fails"]
    _, best = enumerate_space(ctx, space)
    assert np.isfinite(best) and b.lower_bound_kg <= best + 1e-6, (b.lower_bound_kg, best)


def test_a_failure_outside_a_finish_still_proves_nothing():
    """The failures' floor only when every one was in a finish: one elsewhere (an expansion) keeps the reason."""
    from flightopt.optimize import dp

    reason = f"3 {dp.MARKED_FAILS_REASON} climb margin 3"
    stats = {"marked_fails": 3, "spill_fails": 0, "zone_fails_at_no_cost": 2, "fail_floor_kg": 9000.0}

    class F:                            # what bound.solve reads of a search
        pass

    f = F()
    f.stats = stats
    out = bound.Bound(None, 30.0, stats={}, reasons=[reason])
    assert bound._failures_at_no_cost(f, out) == np.inf and out.reasons == [reason]
    f.stats = {**stats, "zone_fails_at_no_cost": 3}
    assert bound._failures_at_no_cost(f, out) == 9000.0 and out.reasons == []


def test_a_label_limit_the_machine_cannot_hold_is_refused_or_lowered(tmp_path, gfs_ctx, monkeypatch):
    """The label table doubles as it fills: a limit whose table would pass 80 % of the machine's memory would end
    in the kernel's out-of-memory kill, not an error. ``bound --max-labels`` over it is refused with the range this
    machine allows (exit 2, one line); a search whose limit is a default is run with the limit lowered to fit, and
    says so."""
    from test_dp import _cli

    from flightopt import resources
    from flightopt.errors import ResourceError

    from flightopt.optimize import dp_paths

    assert resources.LABEL_BYTES == dp_paths.N_L * 8                  # the estimate follows the label's layout
    monkeypatch.setattr(resources, "machine_bytes", lambda: 2.0 * 2 ** 30)          # a 2 GB machine
    fit = resources.labels_fitting(20_000_000)
    assert 1000 < fit < 20_000_000 and resources.label_table_bytes(fit) <= 0.8 * 2 * 2 ** 30
    assert resources.labels_fitting(fit) == fit and resources.labels_fitting(500_000) == 500_000
    with pytest.raises(ResourceError, match=f"allowed here: 1,000 to {fit:,}"):
        resources.check_labels("bound: --max-labels", 20_000_000)
    _scenario(tmp_path, "embedded", 1, cn="4", eoc=5)
    r = _cli("bound", "--scenario", tmp_path / "s-1-40-5.toml", "--max-labels", 20_000_000, "--out", tmp_path / "b")
    assert r.exit_code == 2 and "--max-labels 20,000,000" in r.output and f"1,000 to {fit:,}" in r.output, r.output
    assert len(r.output.strip().splitlines()) == 1 and not (tmp_path / "b").exists()
    b = bound.solve(gfs_ctx, 30.0, SPACE, max_labels=20_000_000)            # a default: lowered, and reported
    assert b.lower_bound_kg is not None and b.stats["label_limit_lowered_to"] == fit
    monkeypatch.setattr(resources, "machine_bytes", lambda: 64.0 * 2 ** 30)
    assert "label_limit_lowered_to" not in bound.solve(gfs_ctx, 30.0, SPACE, max_labels=20_000_000).stats


def test_a_mach_range_restricts_the_space_and_one_outside_the_template_is_refused(tmp_path, gfs_ctx):
    """``bound --machs``: the cruise and final Machs of the space inside the range (its ends in, on the grid of
    --mach-step), the rest listed as not covered; a range outside the template's cruise Machs is refused in one
    line (exit 2)."""
    from test_dp import _cli

    from flightopt.optimize import operators as op

    lo, hi = op.bounds_for(gfs_ctx).cruise_mach
    w = bound.wide_space(gfs_ctx, mach_step=20, levels=(31, 33), machs=(lo + 30, lo + 75))
    assert sorted({m for sec in w.sections for _, m in sec}) == [lo + 30, lo + 50, lo + 70, lo + 75]
    assert list(w.finals) == [lo + 30, lo + 50, lo + 70, lo + 75]
    full = bound.wide_space(gfs_ctx, mach_step=20, levels=(31, 33))
    assert len(full.finals) > len(w.finals) and full.finals[0] == lo and full.finals[-1] == hi
    assert bound.wide_space(gfs_ctx, mach_step=20, levels=(31, 33), machs=(lo - 100, hi + 50)).finals == full.finals
    with pytest.raises(PlanError, match="outside the template"):
        bound.wide_space(gfs_ctx, machs=(hi + 1, hi + 10))
    _scenario(tmp_path, "embedded", 1, cn="4", eoc=5)
    sc = tmp_path / "s-1-40-5.toml"
    r = _cli("bound", "--scenario", sc, "--machs", f"{(hi + 5) / 1000:.3f}-0.990", "--out", tmp_path / "b")
    assert r.exit_code == 2 and "outside the template" in r.output and len(r.output.strip().splitlines()) == 1
    r = _cli("bound", "--scenario", sc, "--machs", "0.9-0.8", "--out", tmp_path / "b")
    assert r.exit_code == 2 and "LOW <= HIGH" in r.output, r.output
    r = _cli("bound", "--scenario", sc, "--levels", "31-33", "--mach-step", "20", "--speed-step", "90",
             "--machs", f"{(lo + 30) / 1000:.3f}-{(lo + 75) / 1000:.3f}", "--out", tmp_path / "b")
    assert r.exit_code == 0, r.output
    import json

    d = json.loads((tmp_path / "b" / "bound.json").read_text())
    assert d["not_covered"].startswith("cruise levels and Machs outside the space's")
    assert {m for sec in d["space"]["sections_alt_ft_mach"] for _, m in sec} == {
        round((lo + k) / 1000, 3) for k in (30, 50, 70, 75)}
