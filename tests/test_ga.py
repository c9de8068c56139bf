import json

import numpy as np
import pytest

from flightopt import simulate
from flightopt.errors import FlightoptError
from flightopt.optimize import ga
from flightopt.optimize import operators as op
from flightopt.plan import decode
from flightopt.scenario import load_scenario
from flightopt.units import KT


@pytest.fixture(scope="module")
def ctx():
    return simulate.context(load_scenario("demo"))


SMALL = ga.GASettings(generations=25)


def _check_member(ctx, lat, vert):
    for p in decode(lat, vert.astype(np.int32)):
        p.validate(ctx.grid, ctx.scenario.vertical, (ctx.aircraft.vmo_ms / KT, ctx.aircraft.mmo))


def test_operators_keep_plans_in_the_template(ctx):
    rng = np.random.default_rng(5)
    env = op.envelope_for(ctx)
    bounds = op.bounds_for(ctx)
    tab = op.section_table(ctx, env)
    K = 1 + len(ctx.scenario.vertical.change_nodes)
    g = ctx.grid
    lat, vert = ga.initial_population(rng, ctx, env, bounds, 30)
    _check_member(ctx, lat, vert)
    assert (lat[0] == 0).all() and lat[1].max() == g.side and lat[2].min() == -g.side
    kids_l, kids_v = [], []
    for _ in range(300):
        i, j = rng.integers(0, 30, 2)
        kids_l += [op.lateral_crossover(rng, lat[i], lat[j], g), op.lateral_mutation(rng, lat[i], g),
                   op.random_lateral_row(rng, g)]
        kids_v += [op.vertical_crossover(rng, vert[i], vert[j], K),
                   op.vertical_mutation(rng, vert[i], K, env, bounds, ctx.scenario.vertical),
                   op.random_vertical_row(rng, tab, bounds)]
    _check_member(ctx, np.array(kids_l), np.array(kids_v))


def test_lateral_crossover_transition(ctx):
    g = ctx.grid
    a = op.parallel_lateral(g, 30)
    b = op.parallel_lateral(g, -30)
    rng = np.random.default_rng(0)
    moved = 0
    for _ in range(50):
        child = op.lateral_crossover(rng, a, b, g)
        assert np.abs(np.diff(child)).max() <= g.nw and child[0] == 0 and child[-1] == 0
        if (child == a).all():
            continue
        moved += 1
        k = int(np.argmax(child != a))
        assert (child[:k] == a[:k]).all()
        # after the crossover node the child moves towards b by Nw per step until it meets it
        dist = np.abs(child[k - 1:] - b[k - 1:])
        assert (np.diff(dist) <= 0).all()
        if dist[0] > 2 * g.nw:
            assert child[k] == child[k - 1] - g.nw
    assert moved > 30


def test_ga_beats_the_baseline_and_is_deterministic(ctx):
    a = ga.run(ctx, 30.0, SMALL, seed=3)
    b = ga.run(ctx, 30.0, SMALL, seed=3)
    c = ga.run(ctx, 30.0, SMALL, seed=4)
    assert a.best_cost == b.best_cost and (a.best_lat == b.best_lat).all() and (a.best_vert == b.best_vert).all()
    assert a.history == b.history
    assert c.best_cost != a.best_cost or (c.best_lat != a.best_lat).any()
    base = ga.baseline(ctx, 30.0)
    assert a.best_valid and a.best_cost < base["total_cost_kg"]
    # the elites make the best cost non-increasing
    best = [h[1] for h in a.history]
    assert all(x >= y for x, y in zip(best, best[1:]))
    assert a.evaluations == 30 + 25 * 28


def test_ga_cfp_policy_runs(ctx):
    r = ga.run(ctx, 30.0, ga.GASettings(generations=5, policy="cfp"), seed=1)
    assert r.best_valid


def test_ctrl_c_returns_the_best_so_far(ctx):
    def stop(gen, best, valid):
        if gen == 3:
            raise KeyboardInterrupt

    r = ga.run(ctx, 30.0, SMALL, seed=1, progress=stop)
    assert r.interrupted and r.generations_done == 3 and np.isfinite(r.best_cost)


def test_bad_settings():
    with pytest.raises(FlightoptError, match="must equal the population 30"):
        ga.GASettings(children=10)


def test_optimize_cli_writes_everything(tmp_path):
    from click.testing import CliRunner

    from flightopt.cli import cli

    out = tmp_path / "opt"
    r = CliRunner().invoke(cli, ["optimize", "--scenario", "demo", "--generations", "15", "--out", str(out)])
    assert r.exit_code == 0, r.output
    s = json.loads((out / "summary.json").read_text())
    for k in ("fuel_kg", "time_s", "total_cost_kg", "ci", "seed", "policy", "generations", "evaluations", "wall_s",
              "valid", "route", "baseline", "improvement_pct"):
        assert k in s
    assert s["valid"] and set(s["baseline"]) == {"alt_ft", "mach", "fuel_kg", "time_s", "total_cost_kg"}
    for f in ("plan.json", "trajectory.csv", "route.geojson", "convergence.csv", "map.png", "profile.png"):
        assert (out / f).exists(), f
    gj = json.loads((out / "route.geojson").read_text())
    assert gj["features"][0]["geometry"]["type"] == "LineString"
    assert (out / "convergence.csv").read_text().splitlines()[0].startswith("generation,best_total_cost_kg")


def test_experiment_cli(tmp_path):
    from click.testing import CliRunner

    from flightopt.cli import cli

    r = CliRunner().invoke(cli, ["experiment", "ga", "--scenario", "demo", "--cis", "0,999", "--runs", "2",
                                 "--generations", "3", "--out", str(tmp_path)])
    assert r.exit_code == 0, r.output
    md = (tmp_path / "ga_experiment.md").read_text()
    assert md.startswith("| operators | policy | CI |") and len(md.strip().splitlines()) == 4
    rows = (tmp_path / "ga_experiment.csv").read_text().splitlines()
    assert "valid_share_initial" in rows[0] and "first_valid_generation_max" in rows[0]
    r = CliRunner().invoke(cli, ["experiment", "ga", "--scenario", "demo", "--cis", "zero", "--out", str(tmp_path)])
    assert r.exit_code == 2 and "--cis" in r.stderr


def test_experiment_ctrl_c_keeps_the_runs_done(tmp_path, monkeypatch):
    from click.testing import CliRunner

    from flightopt.cli import cli

    real = ga.run
    calls = []

    def fake(*args, **kwargs):
        r = real(*args, **kwargs)
        calls.append(1)
        if len(calls) == 2:
            r.interrupted = True
        return r

    monkeypatch.setattr(ga, "run", fake)
    r = CliRunner().invoke(cli, ["experiment", "ga", "--scenario", "demo", "--cis", "0,999", "--runs", "3",
                                 "--generations", "2", "--out", str(tmp_path)])
    assert r.exit_code == 0, r.output
    assert "interrupted" in r.output and len(calls) == 2
    assert len((tmp_path / "ga_runs.csv").read_text().strip().splitlines()) == 3


def test_the_wheel_draws_what_numpy_choice_draws():
    """The GA builds its roulette wheel once per population (operators.wheel) and spins it per pair: the same
    indices and the same random stream afterwards as rng.choice(n, size=k, p=p) for each draw -- for the
    tuned fitness (ga._wheel: the power-4 shares, penalised members, no valid member at all) and the
    published 1 / cost one."""
    from flightopt.optimize import published as pub

    gen = np.random.default_rng(3)
    for trial in range(300):
        n = int(gen.integers(2, 80))
        cost = 60_000.0 + gen.random(n) * gen.choice([1.0, 50.0, 5_000.0])
        if trial % 3 == 0:
            cost[gen.random(n) < 0.3] = 1e12                     # penalised members
        if trial % 50 == 7:
            cost[:] = 1e12                                       # none valid: uniform draws
        a, b = np.random.default_rng(trial), np.random.default_rng(trial)
        w = ga._wheel(cost, 1e11)
        pw = pub.roulette_wheel(cost, 1e11)
        for k in (2, 2, 1, 5):
            c = np.asarray(cost)
            ok = c < 1e11
            if ok.any():
                hi, lo = c[ok].max(), c[ok].min()
                span = max(hi - lo, 1e-9)
                f = np.where(ok, (hi - c + 0.01 * span) ** ga.ROULETTE_POWER, (0.0001 * span) ** ga.ROULETTE_POWER)
                want = a.choice(n, size=k, p=f / f.sum())
            else:
                want = a.choice(n, size=k)
            assert np.array_equal(ga._draw(b, w, k), want)
            f = 1.0 / np.maximum(c, 1e-9)
            assert np.array_equal(op.spin(b, pw, k), a.choice(n, size=k, p=f / f.sum()))
        assert a.random() == b.random()                                  # the streams stayed together


def test_the_sorted_median_is_numpys():
    """The GA's history takes the median of its sorted costs from their middle values (ga._median_sorted):
    bit for bit np.median, for odd and even sizes, ties, penalised (1e12) and infinite members and NaN."""
    gen = np.random.default_rng(5)
    for trial in range(2000):
        n = int(gen.integers(1, 70))
        c = 60_000.0 + gen.random(n) * gen.choice([1e-6, 1.0, 5_000.0])
        if trial % 4 == 0:
            c[gen.random(n) < 0.3] = 1e12
        if trial % 7 == 0:
            c[gen.random(n) < 0.2] = np.inf
        if trial % 11 == 0:
            c[int(gen.integers(0, n))] = np.nan
        if trial % 13 == 0:
            c = np.round(c, -3)                                              # ties
        c = np.sort(c, kind="stable")
        want, got = float(np.median(c)), ga._median_sorted(c)
        assert (np.isnan(want) and np.isnan(got)) or got == want, (c, got, want)


def test_mass_bin_is_searchsorted_then_clip(ctx):
    """Envelope.mass_bin (plain Python, asked by every mutation) equals np.searchsorted + np.clip, the table's
    masses themselves, the range's ends and beyond included."""
    env = op.envelope_for(ctx)
    m = env.masses_kg
    probes = np.concatenate([m, m - 0.5, m + 0.5, [m[0] - 1e5, m[-1] + 1e5, -np.inf, np.inf, np.nan],
                             np.random.default_rng(0).uniform(m[0] - 3e3, m[-1] + 3e3, 500)])
    for x in probes:
        want = int(np.clip(np.searchsorted(m, x), 0, m.size - 1))
        assert env.mass_bin(float(x)) == want and env.mass_bin(np.float64(x)) == want
