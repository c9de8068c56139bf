"""The RTA-window optimiser (METHOD.md section 7), an NSGA-II variant.

For N contiguous arrival windows (or any list of windows) it keeps a
tentative-solution set (TS): per window the lowest-fuel valid plan seen so far
whose flight time falls inside it. Ranking is per window (rank r = the r-th
lowest fuel in its window); plans outside every window or invalid form the
last front. Parents come from 4-member tournaments with the thesis'
tie-breaks; the extended population adds N_pop children and one mutated copy
of every TS member (local search); the best N_pop by fronts survive.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from flightopt import simulate
from flightopt.errors import FlightoptError
from flightopt.objective import RTA_PENALTY_FUEL_FACTOR, RTA_PENALTY_TIME_FACTOR, rta_penalty
from flightopt.optimize import ga
from flightopt.optimize import operators as op
from flightopt.optimize import published as pub
from flightopt.optimize.memo import Memo, simulate_once
from flightopt.optimize.windows import Windows
from flightopt.plan import decode, v_width
from flightopt.randomstream import Stream

if TYPE_CHECKING:
    from collections.abc import Callable

    from flightopt.plan import FlightPlan
    from flightopt.simulate.context import SimContext

VARIANTS = {
    1: {},
    2: {"time_fitness": True},
    3: {"local_search": False},
    4: {"local_search": False, "time_fitness": True},
    5: {"both_components": True},
    6: {"correct_initial": False},
    7: {"generations": 1000},
}


@dataclass(frozen=True)
class RTASettings:
    population: int = 62
    generations: int = 300
    mutation_rate: float = 0.1
    local_search: bool = True           # one mutated copy of every TS member per generation
    time_fitness: bool = False          # last-front fitness |ft - ft_RTA0| instead of the distance
    both_components: bool = False       # crossover on lateral and vertical at once
    correct_initial: bool = True        # CFP on the initial population only
    local_uniform_share: float = 0.5    # local search: share of uniform (vs creep) value draws
    local_lateral_uniform_share: float = 0.5   # the same for the lateral offset (creep = +-1 step)
    penalty_time_factor: float = RTA_PENALTY_TIME_FACTOR    # x ft_RTA0
    penalty_fuel_factor: float = RTA_PENALTY_FUEL_FACTOR    # x fuel on board
    operators: str = "tuned"            # or "published": METHOD.md section 10 (optimize.published)

    @classmethod
    def variant(cls, v: int, **overrides) -> "RTASettings":
        if v not in VARIANTS:
            raise FlightoptError(f"variant {v} is not one of 1..7")
        return cls(**{**VARIANTS[v], **overrides})


@dataclass
class RTAResult:
    windows: Windows
    ts_fuel: np.ndarray
    ts_time: np.ndarray
    ts_lat: np.ndarray
    ts_vert: np.ndarray
    reachable: np.ndarray
    reach_range: tuple
    first_found: np.ndarray            # generation of the first solution per window (-1 never)
    history: list = field(default_factory=list)     # per generation: TS fuel per window
    evaluations: int = 0
    wall_s: float = 0.0
    interrupted: bool = False
    last_fuel: np.ndarray | None = None
    last_time: np.ndarray | None = None
    sim_s: float = 0.0                  # of wall_s, the time spent in the simulation [s]

    @property
    def filled(self) -> np.ndarray:
        return np.isfinite(self.ts_fuel)

    def plan(self, k: int) -> FlightPlan:
        return decode(self.ts_lat[k:k + 1], self.ts_vert[k:k + 1].astype(np.int32))[0]


def reachable_range(ctx: SimContext, seed: int = 1, generations: int = 100) -> tuple:
    """(earliest, latest) achievable flight time [s]: short GA runs that minimise
    and maximise the flight time (CI = +999 and -999)."""
    out = []
    for ci in (999.0, -999.0):
        r = ga.run(ctx, ci, ga.GASettings(generations=generations), seed=seed)
        if r.interrupted:               # Ctrl-C: a cut-short search is no range; the command stops
            raise KeyboardInterrupt
        if not r.best_valid:
            raise FlightoptError("no valid plan found for the reachability search")
        out.append(simulate.simulate(r.plan(), ctx, ci=0.0).time_s)
    return out[0], out[1]


class _Evaluator:
    def __init__(self, ctx, settings, ft0):
        self.ctx_ncfp = ctx.with_policy("ncfp")
        self.ctx_cfp = ctx.with_policy("cfp")
        self.pen_fuel, self.pen_time = rta_penalty(ctx.fuel_kg, ft0, settings.penalty_fuel_factor,
                                                   settings.penalty_time_factor)
        self.evaluations = 0
        self.sim_s = 0.0                # time spent in the simulation [s]
        self.memo = (Memo(), Memo())    # plans already flown per policy (flightopt.optimize.memo)

    def __call__(self, lat, vert, cfp=False):
        t = time.perf_counter()
        r = simulate_once(self.memo[int(bool(cfp))], lat, vert, self.ctx_cfp if cfp else self.ctx_ncfp, 0.0,
                          ("valid", "fuel_kg", "airspace_kg", "time_s", "vert"))
        self.sim_s += time.perf_counter() - t
        self.evaluations += lat.shape[0]
        fuel = np.where(r["valid"], r["fuel_kg"] + r["airspace_kg"], self.pen_fuel)     # + avoid areas' cost
        ft = np.where(r["valid"], r["time_s"], self.pen_time)
        return fuel, ft, r["valid"], r["vert"]


def _rank(win, fuel, valid, n_windows):
    """Per-window fuel ranks (1 = best); -1 window or invalid -> the last front."""
    rank = np.full(win.size, 10 ** 6, dtype=np.int64)
    ok = valid & (win >= 0)
    order = np.lexsort((fuel, win))
    prev, r = -2, 0
    for i in order:
        if not ok[i]:
            continue
        if win[i] != prev:
            prev, r = win[i], 0
        r += 1
        rank[i] = r
    last = int(rank[ok].max()) + 1 if ok.any() else 1
    rank[~ok] = last
    return rank


def _last_front_fitness(fuel, ft, ft0, time_fitness):
    """Smaller is better: normalised distance to (min fuel, ft_RTA0), or |ft - ft_RTA0|."""
    if time_fitness:
        return np.abs(ft - ft0)
    fr = max(fuel.max() - fuel.min(), 1e-9)
    tr = max(ft.max() - ft.min(), 1e-9)
    return np.hypot((fuel - fuel.min()) / fr, (ft - ft0) / tr)


def _keys(rank, win, fuel, ft, windows, ft0, time_fitness):
    """Sort keys (lower = better) reproducing the tournament's comparisons."""
    counts = np.bincount(win[win >= 0], minlength=windows.n)
    in_win = win >= 0          # valid and inside a (reachable) window; the others form the last front
    crowd = np.where(win >= 0, counts[np.maximum(win, 0)], 0)
    centre_dist = np.where(win >= 0, np.abs(ft - windows.centre[np.maximum(win, 0)]), 0.0)
    last_fit = _last_front_fitness(fuel, ft, ft0, time_fitness)
    k2 = np.where(in_win, crowd, 0)
    k3 = np.where(in_win, 0.0, last_fit)
    return rank, k2, k3, fuel, centre_dist


def _better(i, j, keys, rng):
    for k in keys:
        if k[i] < k[j]:
            return i
        if k[j] < k[i]:
            return j
    return i if rng.random() < 0.5 else j


def _tournament(rng, keys, n):
    a, b, c, d = rng.choice(n, 4, replace=False)
    return _better(a, b, keys, rng), _better(c, d, keys, rng)


def fingerprint(ctx: SimContext, windows: Windows, ft0: float, settings: RTASettings, seed: int, reach: tuple[float, float]) -> str:
    from dataclasses import asdict

    from flightopt.checkpoint import fingerprint as fp

    return fp(kind="rta", scenario=ctx.scenario.model_dump(mode="json"), windows=[windows.lo.tolist(),
              windows.hi.tolist()], ft0=float(ft0), settings=asdict(settings), seed=int(seed),
              reach=[float(reach[0]), float(reach[1])], backend=ctx.aircraft.backend_id, cf=ctx.cf.tolist(),
              **({} if ctx.airspace is None else {"airspace": ctx.airspace.digest}))


def run(ctx: SimContext, windows: Windows, ft0: float, settings: RTASettings = RTASettings(), seed: int = 1,
        reach: tuple | None = None, progress: Callable[[int, int, float], None] | None = None,
        checkpoint_dir: str | None = None, checkpoint_every: int = 25,
        resume: bool = False, deadline: float | None = None) -> RTAResult:
    """Fill the windows with minimum-fuel plans. ``ft0`` is ft_RTA0 [s] (for the
    penalty and the last-front fitness); ``reach`` = (earliest, latest)
    achievable flight time (default: estimated with :func:`reachable_range`).
    Ctrl-C, or passing the ``deadline`` (a ``time.perf_counter()`` value),
    stops cleanly and returns the TS found so far. ``checkpoint_dir``,
    ``checkpoint_every`` and ``resume`` as in :func:`flightopt.optimize.ga.run`."""
    from flightopt import checkpoint as ckpt

    t0 = time.perf_counter()
    rng = Stream(np.random.default_rng(seed))   # numpy's draws, faster
    if reach is None:
        reach = reachable_range(ctx, seed)
    fp = fingerprint(ctx, windows, ft0, settings, seed, reach) if checkpoint_dir else None
    reachable = (windows.hi >= reach[0]) & (windows.lo <= reach[1])
    env = op.envelope_for(ctx)
    bounds = op.bounds_for(ctx)
    tab = op.section_table(ctx, env)
    ops = pub.OperatorSet(settings.operators)
    K = 1 + len(ctx.scenario.vertical.change_nodes)
    g = ctx.grid
    ev = _Evaluator(ctx, settings, ft0)
    n = settings.population
    nw = windows.n
    ts_fuel = np.full(nw, np.inf)
    ts_time = np.full(nw, np.nan)
    ts_lat = np.zeros((nw, g.n_seg + 1), dtype=np.int64)
    ts_vert = np.zeros((nw, v_width(K)), dtype=np.int64)
    first = np.full(nw, -1, dtype=np.int64)
    res = RTAResult(windows, ts_fuel, ts_time, ts_lat, ts_vert, reachable, reach, first)

    def update_ts(lat, vert, fuel, ft, valid, gen):
        win = windows.index(ft)
        win = np.where(valid & (win >= 0) & reachable[np.maximum(win, 0)], win, -1)
        for i in np.flatnonzero(win >= 0):
            k = win[i]
            if fuel[i] < ts_fuel[k]:
                ts_fuel[k], ts_time[k] = fuel[i], ft[i]
                ts_lat[k], ts_vert[k] = lat[i], vert[i]
                if first[k] < 0:
                    first[k] = gen
        return win

    start = 1
    if resume and ckpt.exists(checkpoint_dir):   # without one (killed before the first): from the start, same result
        arr, meta = ckpt.load(checkpoint_dir, "rta", fp)
        lat, vert, fuel, ft, valid, win = (arr[k] for k in ("lat", "vert", "fuel", "ft", "valid", "win"))
        ts_fuel[:], ts_time[:], ts_lat[:], ts_vert[:], first[:] = (arr[k] for k in ("ts_fuel", "ts_time", "ts_lat",
                                                                                      "ts_vert", "first"))
        res.history.extend(list(arr["history"]))
        rng.state = meta["rng"]
        ev.evaluations = int(meta["evaluations"])
        start = int(meta["next_gen"])
        t0 -= float(meta["wall_s"])
    else:
        lat = op.legal_routes(ctx, np.array([ops.random_lateral_row(rng, g) for _ in range(n)], dtype=np.int64))
        vert = np.array([ops.random_vertical_row(rng, tab, bounds) for _ in range(n)], dtype=np.int64)
        fuel, ft, valid, vert = ev(lat, vert, cfp=settings.correct_initial)
        win = update_ts(lat, vert, fuel, ft, valid, 0)
    gen = start - 1

    def save(next_gen: int) -> None:
        ckpt.save(checkpoint_dir, "rta", fp,
                  {"lat": lat, "vert": vert, "fuel": fuel, "ft": ft, "valid": valid, "win": win,
                   "ts_fuel": ts_fuel, "ts_time": ts_time, "ts_lat": ts_lat, "ts_vert": ts_vert,
                   "first": first, "history": np.array(res.history)},
                  {"next_gen": next_gen, "rng": rng.state, "evaluations": ev.evaluations,
                   "wall_s": time.perf_counter() - t0, "ft0": float(ft0),
                   "reach": [float(reach[0]), float(reach[1])], "windows_lo": windows.lo.tolist(),
                   "windows_hi": windows.hi.tolist(), "lo_closed": windows.lo_closed.tolist(),
                   "hi_closed": windows.hi_closed.tolist()})

    try:
        for gen in range(start, settings.generations + 1):
            if deadline is not None and time.perf_counter() > deadline and gen > start:
                res.interrupted = True
                if checkpoint_dir:      # between generations the state is whole: --resume goes on from here
                    save(gen)
                break
            rank = _rank(win, fuel, valid, nw)
            keys = _keys(rank, win, fuel, ft, windows, ft0, settings.time_fitness)
            kids_l, kids_v = [], []
            for _ in range(n // 2):
                i, j = _tournament(rng, keys, lat.shape[0])
                lat_cross = settings.both_components or rng.random() < 0.5
                vert_cross = settings.both_components or not lat_cross
                la1, la2 = lat[i].copy(), lat[j].copy()
                ve1, ve2 = vert[i].copy(), vert[j].copy()
                if lat_cross:
                    la1, la2 = op.lateral_crossover(rng, lat[i], lat[j], g), op.lateral_crossover(rng, lat[j], lat[i], g)
                if vert_cross:
                    ve1 = ops.rta_vertical_crossover(rng, vert[i], vert[j], K)
                    ve2 = ops.rta_vertical_crossover(rng, vert[j], vert[i], K)
                for la, ve in ((la1, ve1), (la2, ve2)):
                    if rng.random() < settings.mutation_rate:
                        if rng.random() < 0.5:
                            la = op.lateral_mutation(rng, la, g)
                        else:
                            ve = ops.vertical_mutation(rng, ve, K, env, bounds, ctx.scenario.vertical, tab)
                    kids_l.append(la)
                    kids_v.append(ve)
            if settings.local_search:
                for k in np.flatnonzero(np.isfinite(ts_fuel)):
                    if rng.random() < 0.5:
                        kids_l.append(op.lateral_mutation(rng, ts_lat[k], g, settings.local_lateral_uniform_share))
                        kids_v.append(ts_vert[k].copy())
                    else:
                        kids_l.append(ts_lat[k].copy())
                        kids_v.append(ops.vertical_mutation(rng, ts_vert[k], K, env, bounds, ctx.scenario.vertical, tab,
                                                            uniform_share=settings.local_uniform_share))
            kl, kv = op.legal_routes(ctx, np.array(kids_l, dtype=np.int64)), np.array(kids_v, dtype=np.int64)
            kf, kt, kval, kv = ev(kl, kv)
            kwin = update_ts(kl, kv, kf, kt, kval, gen)
            # extended population -> the best n by fronts
            lat = np.concatenate([lat, kl])
            vert = np.concatenate([vert, kv])
            fuel = np.concatenate([fuel, kf])
            ft = np.concatenate([ft, kt])
            valid = np.concatenate([valid, kval])
            win = np.concatenate([win, kwin])
            rank = _rank(win, fuel, valid, nw)
            keys = _keys(rank, win, fuel, ft, windows, ft0, settings.time_fitness)
            keep = np.lexsort(tuple(reversed(keys)))[:n]
            lat, vert, fuel, ft, valid, win = lat[keep], vert[keep], fuel[keep], ft[keep], valid[keep], win[keep]
            res.history.append(ts_fuel.copy())
            if checkpoint_dir and gen % checkpoint_every == 0 and gen < settings.generations:
                save(gen + 1)
            if progress is not None:
                progress(gen, int(np.isfinite(ts_fuel).sum()),
                         float(np.mean(ts_fuel[np.isfinite(ts_fuel)])) if np.isfinite(ts_fuel).any() else float("nan"))
    except KeyboardInterrupt:
        res.interrupted = True
    res.evaluations = ev.evaluations
    res.sim_s = ev.sim_s
    res.wall_s = time.perf_counter() - t0
    res.last_fuel, res.last_time = fuel, ft
    return res
