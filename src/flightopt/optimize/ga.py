"""The total-cost genetic algorithm (METHOD.md section 6).

The problem (a batch of encoded plans -> total costs, through
``simulate_many``), the algorithm (selection, crossover, mutation, elitism)
and the stopping rule (a generation count, or Ctrl-C) are separate; one
``numpy.random.Generator`` made from the seed drives every operator.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from flightopt import simulate
from flightopt.aircraft.base import MMO_MARGIN
from flightopt.errors import FlightoptError
from flightopt.objective import GA_PENALTY_FUEL_FACTOR, GA_PENALTY_TIME_H, ga_penalty
from flightopt.optimize import hybrid
from flightopt.optimize import operators as op
from flightopt.optimize import published as pub
from flightopt.optimize.memo import Memo, simulate_once
from flightopt.plan import decode, encode
from flightopt.randomstream import Stream

if TYPE_CHECKING:
    from collections.abc import Callable

    from flightopt.plan import FlightPlan
    from flightopt.simulate.context import SimContext


@dataclass(frozen=True)
class GASettings:
    population: int = 30
    generations: int = 500
    elites: int = 2
    children: int = 16
    mutants: int = 6
    randoms: int = 6
    policy: str = "ncfp"
    penalty_fuel_factor: float = GA_PENALTY_FUEL_FACTOR       # x fuel on board
    penalty_time_h: float = GA_PENALTY_TIME_H
    fixed_alts: tuple | None = None         # speeds only: the cruise altitudes (thousands of ft) stay these
    hybrid: bool = False                    # GA + DP: optimal routes for the best vertical plans (optimize.hybrid)
    operators: str = "tuned"                # or "published": METHOD.md section 10 (optimize.published)

    def __post_init__(self):
        if self.population < 4 or self.generations < 0:
            raise FlightoptError(f"population {self.population} must be >= 4 and generations {self.generations} >= 0")
        pub.check(self.operators)
        if self.elites + self.children + self.mutants + self.randoms != self.population:
            raise FlightoptError(f"elites + children + mutants + randoms = "
                                 f"{self.elites + self.children + self.mutants + self.randoms} must equal the "
                                 f"population {self.population}")


@dataclass
class GAResult:
    best_lat: np.ndarray
    best_vert: np.ndarray
    best_cost: float
    best_valid: bool
    history: list = field(default_factory=list)    # (generation, best TC, median TC, valid share)
    evaluations: int = 0
    wall_s: float = 0.0
    interrupted: bool = False
    generations_done: int = 0
    sim_s: float = 0.0                  # of wall_s, the time spent in the simulation [s]
    final: tuple | None = None          # the last population: (lat rows, vert rows, costs), best first

    def plan(self) -> FlightPlan:
        return decode(self.best_lat[None, :], self.best_vert[None, :].astype(np.int32))[0]


class Problem:
    """Total cost of a batch of plans, with the invalid-plan penalty."""

    def __init__(self, ctx, ci: float, settings: GASettings):
        self.ctx = ctx.with_policy(settings.policy)
        self.ci = float(ci)
        self.penalty = ga_penalty(ctx.fuel_kg, self.ci, settings.penalty_fuel_factor, settings.penalty_time_h)
        self.evaluations = 0
        self.sim_s = 0.0                # time spent in the simulation [s]
        self.memo = Memo()              # plans already flown (flightopt.optimize.memo): children equal to a parent

    def evaluate(self, lat: np.ndarray, vert: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = time.perf_counter()
        r = simulate_once(self.memo, lat, vert, self.ctx, self.ci, ("valid", "total_cost_kg", "vert"))
        self.sim_s += time.perf_counter() - t
        self.evaluations += lat.shape[0]
        cost = np.where(r["valid"], r["total_cost_kg"], self.penalty)
        return cost, r["valid"], r["vert"]


def _random_vertical(rng, tab, bounds, fixed_alts=None, ops: pub.OperatorSet | None = None):
    if fixed_alts is None:
        return (ops or TUNED).random_vertical_row(rng, tab, bounds)
    return op.random_speeds_row(rng, tab, bounds, fixed_alts)


TUNED = pub.OperatorSet("tuned")


def initial_population(rng: np.random.Generator, ctx: SimContext, env: op.Envelope, bounds: op.Bounds, n: int,
                       fixed_alts: tuple | None = None,
                       ops: pub.OperatorSet = TUNED) -> tuple[np.ndarray, np.ndarray]:
    """The orthodrome, the two maximum-offset routes, routes parallel to the
    orthodrome at multiples of 3 lateral steps on both sides, then random
    routes; vertical plans drawn inside the envelope (at ``fixed_alts`` if
    given: the speed-only search), or as published (``ops``)."""
    g = ctx.grid
    lats = [op.parallel_lateral(g, 0), op.parallel_lateral(g, g.side), op.parallel_lateral(g, -g.side)]
    k = 3
    while len(lats) < n - 1 and k < g.side:
        lats.append(op.parallel_lateral(g, k))
        if len(lats) < n - 1:
            lats.append(op.parallel_lateral(g, -k))
        k += 3
    while len(lats) < n:
        lats.append(ops.random_lateral_row(rng, g))
    tab = op.section_table(ctx, env)
    verts = [_random_vertical(rng, tab, bounds, fixed_alts, ops) for _ in range(n)]
    # a third of the members fly their levels at the fastest valid speeds, so that
    # time-dominated costs (high CI) start near their optimum as low CI starts near its own
    for k in range(1, n, 3) if ops.seeds_fastest else ():
        verts[k] = op.fastest_row(verts[k], tab, bounds)
    return op.legal_routes(ctx, np.array(lats[:n], dtype=np.int64)), np.array(verts, dtype=np.int64)


ROULETTE_POWER = 4.0


def _median_sorted(c: np.ndarray) -> float:
    """``np.median`` of the ascending ``c`` (NaN sorted last: NaN as numpy
    gives it), from its middle values: the GA asks once per generation, and
    numpy's partition costs 60 us where two look-ups do."""
    n = c.size
    if n == 0 or c[n - 1] != c[n - 1]:
        return float(np.median(c))
    h = n // 2
    return float(c[h]) if n % 2 else float((c[h - 1] + c[h]) / 2.0)


def _wheel(cost, penalty):
    """The roulette wheel of one population (its cumulative shares,
    :func:`operators.wheel`; the population's size when no member is valid:
    then uniform draws), spun by :func:`_draw`. Indices are drawn with
    probability proportional to a fitness favouring LOW
    cost: ((worst valid cost - cost) + 1 % of the valid range) ** ROULETTE_POWER;
    penalised (invalid) members get a tiny fitness, so that one invalid plan's
    huge cost does not flatten the wheel. The power 4 sharpens the selection:
    with the plain linear fitness the population's costs differ by well under
    1 % and the wheel is almost uniform (measured: best costs 0.1-0.3 % higher)."""
    c = np.asarray(cost, dtype=float)
    ok = c < penalty
    if not ok.any():
        return c.size
    hi, lo = c[ok].max(), c[ok].min()
    span = max(hi - lo, 1e-9)
    return op.wheel(np.where(ok, (hi - c + 0.01 * span) ** ROULETTE_POWER, (0.0001 * span) ** ROULETTE_POWER))


def _draw(rng, w, k):
    """``k`` indices on a wheel of :func:`_wheel` (the draws ``rng.choice`` makes on it)."""
    return rng.choice(w, size=k) if isinstance(w, int) else op.spin(rng, w, k)


def fingerprint(ctx: SimContext, ci: float, settings: GASettings, seed: int) -> str:
    """The inputs a checkpoint must share with the run that resumes it."""
    from dataclasses import asdict

    from flightopt.checkpoint import fingerprint as fp

    return fp(kind="ga", scenario=ctx.scenario.model_dump(mode="json"), ci=float(ci), settings=asdict(settings),
              seed=int(seed), backend=ctx.aircraft.backend_id, cf=ctx.cf.tolist(),
              **({} if ctx.airspace is None else {"airspace": ctx.airspace.digest}))


def run(ctx: SimContext, ci: float, settings: GASettings = GASettings(), seed: int = 1,
        progress: Callable[[int, float, float], None] | None = None,
        checkpoint_dir: str | None = None, checkpoint_every: int = 25, resume: bool = False,
        deadline: float | None = None) -> GAResult:
    """Optimise the scenario of ``ctx`` for total cost at cost index ``ci``.

    ``progress(generation, best_cost, valid_share)`` is called after every
    generation. Ctrl-C (KeyboardInterrupt) stops the run cleanly: the best plan
    found so far is returned with ``interrupted=True``; so does passing the
    ``deadline`` (a ``time.perf_counter()`` value). With ``checkpoint_dir``
    the state (population, best, history, generation, random-generator state)
    is written there every ``checkpoint_every`` generations; ``resume=True``
    continues from that checkpoint, ending exactly as an uninterrupted run."""
    from flightopt import checkpoint as ckpt

    t0 = time.perf_counter()
    rng = Stream(np.random.default_rng(seed))   # numpy's draws, faster
    env = op.envelope_for(ctx)
    bounds = op.bounds_for(ctx)
    K = 1 + len(ctx.scenario.vertical.change_nodes)
    g = ctx.grid
    prob = Problem(ctx, ci, settings)
    tab = op.section_table(ctx, env)
    fixed = settings.fixed_alts
    ops = pub.OperatorSet(settings.operators)
    roulette_wheel = pub.roulette_wheel if ops.published else _wheel
    fp = fingerprint(ctx, ci, settings, seed) if checkpoint_dir else None
    start = 0
    if resume and ckpt.exists(checkpoint_dir):   # without one (killed before the first): from the start, same result
        arr, meta = ckpt.load(checkpoint_dir, "ga", fp)
        lat, vert, cost, valid = arr["lat"], arr["vert"], arr["cost"], arr["valid"]
        res = GAResult(best_lat=arr["best_lat"], best_vert=arr["best_vert"], best_cost=float(meta["best_cost"]),
                       best_valid=bool(meta["best_valid"]),
                       history=[tuple(row) for row in arr["history"].tolist()])
        rng.state = meta["rng"]
        prob.evaluations = int(meta["evaluations"])
        start = int(meta["next_gen"])
        t0 -= float(meta["wall_s"])
    else:
        lat, vert = initial_population(rng, ctx, env, bounds, settings.population, fixed, ops)
        cost, valid, vert = prob.evaluate(lat, vert)
        res = GAResult(best_lat=lat[0], best_vert=vert[0], best_cost=np.inf, best_valid=False)
    interrupted = False
    gen = start

    def save(next_gen: int) -> None:
        ckpt.save(checkpoint_dir, "ga", fp,
                  {"lat": lat, "vert": vert, "cost": cost, "valid": valid, "best_lat": res.best_lat,
                   "best_vert": res.best_vert, "history": np.array(res.history, dtype=np.float64)},
                  {"next_gen": next_gen, "best_cost": res.best_cost, "best_valid": res.best_valid,
                   "rng": rng.state, "evaluations": prob.evaluations,
                   "wall_s": time.perf_counter() - t0})

    try:
        for gen in range(start, settings.generations + 1):
            if deadline is not None and time.perf_counter() > deadline and gen > start:
                interrupted = True
                if checkpoint_dir:      # between generations the state is whole: --resume goes on from here
                    save(gen)
                break
            order = np.argsort(cost, kind="stable")
            lat, vert, cost, valid = lat[order], vert[order], cost[order], valid[order]
            if cost[0] < res.best_cost:
                res.best_lat, res.best_vert, res.best_cost, res.best_valid = lat[0].copy(), vert[0].copy(), \
                    float(cost[0]), bool(valid[0])
            if settings.hybrid and gen % hybrid.DP_EVERY == 0:
                # the DP route of the best member's vertical plan: a candidate for the result only (the
                # population, and so the GA's own course, stay those of the plain GA)
                row, tc, _ = hybrid.dp_route(prob.ctx, vert[0], ci)
                if row is not None and tc < res.best_cost:
                    res.best_lat, res.best_vert, res.best_cost, res.best_valid = row, vert[0].copy(), tc, True
            res.history.append((gen, float(cost[0]), _median_sorted(cost), float(valid.mean())))
            if progress is not None:
                progress(gen, float(cost[0]), float(valid.mean()))
            if gen == settings.generations:
                break
            new_lat, new_vert = [], []
            spun = roulette_wheel(cost, prob.penalty)      # the population's wheel, spun for every pair
            for _ in range(settings.children // 2):
                i, j = _draw(rng, spun, 2)
                if fixed is None and rng.integers(0, 2):          # lateral crossover
                    new_lat += [op.lateral_crossover(rng, lat[i], lat[j], g), op.lateral_crossover(rng, lat[j], lat[i], g)]
                    new_vert += [vert[i].copy(), vert[j].copy()]
                else:                           # vertical crossover
                    new_lat += [lat[i].copy(), lat[j].copy()]
                    new_vert += [op.vertical_crossover(rng, vert[i], vert[j], K),
                                 op.vertical_crossover(rng, vert[j], vert[i], K)]
            for _ in range(settings.mutants):
                i = int(rng.integers(0, lat.shape[0]))
                if fixed is not None:           # speeds only: the route and the levels stay
                    new_lat.append(lat[i].copy())
                    new_vert.append(op.speed_mutation(rng, vert[i], K, tab, bounds))
                elif rng.integers(0, 2):
                    new_lat.append(op.lateral_mutation(rng, lat[i], g))
                    new_vert.append(vert[i].copy())
                else:
                    new_lat.append(lat[i].copy())
                    new_vert.append(ops.vertical_mutation(rng, vert[i], K, env, bounds, ctx.scenario.vertical, tab))
            for _ in range(settings.randoms):
                new_lat.append(ops.random_lateral_row(rng, g))
                new_vert.append(_random_vertical(rng, tab, bounds, fixed, ops))
            nl, nv = op.legal_routes(ctx, np.array(new_lat, dtype=np.int64)), np.array(new_vert, dtype=np.int64)
            c_new, v_new, nv = prob.evaluate(nl, nv)
            e = settings.elites
            lat = np.concatenate([lat[:e], nl])
            vert = np.concatenate([vert[:e], nv])
            cost = np.concatenate([cost[:e], c_new])
            valid = np.concatenate([valid[:e], v_new])
            if checkpoint_dir and (gen + 1) % checkpoint_every == 0 and gen + 1 <= settings.generations:
                save(gen + 1)
        if settings.hybrid:
            row, v_row, tc = hybrid.refine_population(prob.ctx, ci, lat, vert, cost)
            if tc < res.best_cost:
                res.best_lat, res.best_vert, res.best_cost, res.best_valid = row, v_row, tc, True
    except KeyboardInterrupt:
        interrupted = True
    order = np.argsort(cost, kind="stable")
    res.final = (lat[order], vert[order], cost[order])
    res.evaluations = prob.evaluations
    res.sim_s = prob.sim_s
    res.wall_s = time.perf_counter() - t0
    res.interrupted = interrupted
    res.generations_done = gen
    return res


def baseline(ctx: SimContext, ci: float, machs: np.ndarray | None = None) -> dict | None:
    """The best great-circle plan at one constant level and Mach (scan of every
    template level and Machs 0.76 .. MMO - 0.01 in 0.01): (alt_ft, mach, result)."""
    sc, ac = ctx.scenario, ctx.aircraft
    levels = sc.vertical.cruise_levels_ft()
    hi = sc.vertical.cruise_mach_max or ac.mmo - MMO_MARGIN
    machs = np.round(np.arange(max(0.76, sc.vertical.cruise_mach_min), hi + 1e-9, 0.01), 3) if machs is None else machs
    plans = [op.orthodrome_plan(ctx.grid, sc.vertical, a, m, climb_cas_kt=300, descent_cas_kt=290)
             for a in levels for m in machs]
    lat, vert = encode(plans)
    r = simulate.simulate_many(lat, vert, ctx.with_policy("ncfp"), ci=ci)
    if not r["valid"].any():
        return None
    k = int(np.argmin(np.where(r["valid"], r["total_cost_kg"], np.inf)))
    return {"alt_ft": int(levels[k // len(machs)]), "mach": float(machs[k % len(machs)]),
            "fuel_kg": float(r["fuel_kg"][k]), "time_s": float(r["time_s"][k]),
            "total_cost_kg": float(r["total_cost_kg"][k]), "plan": plans[k]}
