"""`--operators published` (METHOD.md section 10): each operator as the method
states it, and the runs that use them reproducible by seed."""

from __future__ import annotations

import numpy as np
import pytest

from flightopt import simulate
from flightopt.optimize import ga, rta
from flightopt.optimize import operators as op
from flightopt.optimize import published as pub
from flightopt.plan import LateralPlan, v_alt, v_alts, v_descent_cas, v_final_mach, v_mach, v_width
from flightopt.scenario import load_scenario


@pytest.fixture(scope="module")
def demo():
    ctx = simulate.context(load_scenario("demo"))
    env = op.envelope_for(ctx)
    return ctx, env, op.section_table(ctx, env), op.bounds_for(ctx)


def test_random_vertical_plans_as_published(demo):
    ctx, env, tab, bounds = demo
    K = tab.valid.shape[0]
    rng = np.random.default_rng(3)
    rows = np.array([pub.random_vertical_row(rng, tab, bounds) for _ in range(400)])
    for r in rows:
        j0 = r[v_alt(K, 0)] - tab.lv0
        assert tab.valid[0, j0] and tab.lo[0, j0] <= r[v_mach(K, 0)] <= tab.hi[0, j0]   # the first section valid
        assert r[1] == r[v_mach(K, 0)]                                                   # climb Mach = its Mach
        assert np.all(np.diff(r[v_alts(K)]) >= 0)                                        # no step descent
        assert bounds.climb_cas[0] <= r[0] <= bounds.climb_cas[1]
        assert bounds.cruise_mach[0] <= r[v_final_mach(K)] <= bounds.cruise_mach[1]
    # later sections: uniform over the ranges, no envelope filter: many outside the envelope table
    later = [(k, r[v_alt(K, k)] - tab.lv0, r[v_mach(K, k)]) for r in rows for k in range(1, K)]
    outside = np.mean([not (tab.valid[k, j] and tab.lo[k, j] <= m <= tab.hi[k, j]) for k, j, m in later])
    assert outside > 0.4
    machs = np.array([m for _, _, m in later])
    assert machs.min() <= bounds.cruise_mach[0] + 5 and machs.max() >= bounds.cruise_mach[1] - 5


def test_roulette_is_proportional_to_one_over_cost():
    rng = np.random.default_rng(0)
    cost = np.array([100.0, 200.0, 400.0, 800.0])
    draws = pub.roulette(rng, cost, 40000, penalty=1e9)
    freq = np.bincount(draws, minlength=4) / draws.size
    want = (1 / cost) / (1 / cost).sum()
    np.testing.assert_allclose(freq, want, atol=0.01)


def test_single_gene_mutation(demo):
    ctx, env, tab, bounds = demo
    K = tab.valid.shape[0]
    rng = np.random.default_rng(5)
    base = pub.random_vertical_row(rng, tab, bounds)
    for _ in range(300):
        child = pub.vertical_mutation(rng, base, K, tab, bounds)
        diff = np.flatnonzero(child != base)
        alts = set(range(v_alt(K, 0), v_alt(K, K)))
        assert len([d for d in diff if d not in alts]) <= 1           # at most one speed gene
        changed_alts = [d for d in diff if d in alts]
        if changed_alts:                                               # one altitude, and later ones raised
            assert not [d for d in diff if d not in alts]
            assert np.all(np.diff(child[v_alts(K)]) >= 0)
        assert child.size == v_width(K) and child[v_descent_cas(K)] >= bounds.descent_cas[0]


def test_random_routes_stay_inside_without_riding_the_edge(demo):
    ctx = demo[0]
    g = ctx.grid
    rng = np.random.default_rng(2)
    lim = op.diamond(g)
    edge = {"tuned": [], "published": []}
    for name in edge:
        ops = pub.OperatorSet(name)
        for _ in range(300):
            row = ops.random_lateral_row(rng, g)
            LateralPlan(row).validate(g)
            inner = np.arange(1, g.n_seg)
            edge[name].append(np.mean(np.abs(row[inner]) == lim[inner]))
    # the tuned draws hold a step up to the route's end and clip it at the grid's edge; published ones do not
    assert np.mean(edge["published"]) < 0.5 * np.mean(edge["tuned"])


def _row(K, alts, machs):
    r = np.zeros(v_width(K), dtype=np.int64)
    r[0], r[1] = 300, 840
    r[v_alts(K)] = alts
    r[v_mach(K, 0):v_mach(K, K)] = machs
    r[v_final_mach(K):] = [830, 840, 290]
    return r


class _Fixed:
    """A generator whose draws are given: c (the change node), then the component."""

    def __init__(self, *values):
        self.values = list(values)

    def integers(self, lo, hi=None):
        return self.values.pop(0)


def test_chapter5_vertical_crossover():
    K = 4
    a = _row(K, [33, 35, 37, 39], [840, 841, 842, 843])
    b = _row(K, [31, 33, 37, 41], [850, 851, 852, 853])
    b[v_final_mach(K):] = [860, 870, 300]
    # speeds at c = 2: b's Machs from section 2, final Mach and descent; altitudes untouched
    c = pub.vertical_crossover(_Fixed(2, 0), a, b, K)
    assert list(c[v_mach(K, 0):v_mach(K, K)]) == [840, 841, 852, 853] and list(c[v_alts(K)]) == [33, 35, 37, 39]
    assert list(c[v_final_mach(K):]) == [860, 870, 300]
    # altitudes, equal at c = 2 (37 and 37): b's tail from there
    c = pub.vertical_crossover(_Fixed(2, 1), a, b, K)
    assert list(c[v_alts(K)]) == [33, 35, 37, 41]
    # a higher at c = 1 (35 vs 33): a swaps at the first later section where b is at or above 35: section 2
    c = pub.vertical_crossover(_Fixed(1, 1), a, b, K)
    assert list(c[v_alts(K)]) == [33, 35, 37, 41]
    # the first parent lower at c = 1 (b: 33 vs a: 35): a's tail from the node itself (no descent)
    c = pub.vertical_crossover(_Fixed(1, 1), b, a, K)
    assert list(c[v_alts(K)]) == [31, 35, 37, 39]
    # both components
    c = pub.vertical_crossover(_Fixed(3, 2), a, b, K)
    assert list(c[v_alts(K)]) == [33, 35, 37, 41] and c[v_mach(K, 3)] == 853


def test_published_ga_and_rta_are_reproducible_and_valid_with_cfp(demo):
    ctx = demo[0]
    st = ga.GASettings(generations=30, policy="cfp", operators="published")
    a, b = ga.run(ctx, 30.0, st, seed=4), ga.run(ctx, 30.0, st, seed=4)
    assert a.best_cost == b.best_cost and np.array_equal(a.best_lat, b.best_lat)
    assert a.best_valid
    ft0 = simulate.simulate(a.plan(), ctx).time_s
    w = rta.Windows.contiguous(ft0, 3, 60.0)
    st_r = rta.RTASettings(generations=15, operators="published")
    r1 = rta.run(ctx, w, ft0, st_r, seed=2, reach=(ft0 - 3600, ft0 + 3600))
    r2 = rta.run(ctx, w, ft0, st_r, seed=2, reach=(ft0 - 3600, ft0 + 3600))
    np.testing.assert_array_equal(r1.ts_fuel, r2.ts_fuel)
    with pytest.raises(Exception, match="operators"):
        ga.GASettings(operators="thesis")


def test_optimize_cli_with_published_operators(tmp_path):
    import json

    from click.testing import CliRunner

    from flightopt.cli import cli

    r = CliRunner().invoke(cli, ["optimize", "--scenario", "demo", "--operators", "published", "--policy", "cfp",
                                 "--generations", "5", "--no-plots", "--out", str(tmp_path / "o")])
    assert r.exit_code == 0, r.output
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["operators"] == "published" and s["polish"] is None         # the method as written: no local search
    r = CliRunner().invoke(cli, ["optimize", "--scenario", "demo", "--operators", "published", "--generations", "2",
                                 "--no-plots", "--out", str(tmp_path / "n")])
    assert r.exit_code == 0 and "no valid plan found" in r.output           # ncfp: uniform draws all invalid
