"""The default optimiser's last stage: a deterministic local search from the
GA's best plan, alternating two exact-or-steepest moves until neither
improves the total cost.

* Vertical (the route fixed): every neighbour of the vertical plan is
  simulated in one batch and the best one taken (steepest descent). The
  neighbours: each speed gene (climb CAS and Mach, each section's Mach, the
  final Mach, descent Mach and CAS) moved by +-1, 2, 5 and 10 units (kt or
  Mach / 1000); the same moves on blocks of sections (a section and all later
  ones; every cruise Mach with the final one); each section's altitude one
  level up (later sections raised to it) or down (earlier ones lowered to it);
  the sections from k on one level up or down together.
* Lateral (the vertical plan fixed): the routing-grid DP's optimal route
  (:mod:`flightopt.optimize.dp`), exact for that vertical plan.

Deterministic (no random draws), so the optimiser's result still depends on
the seed only through the GA. The GA's genetic search finds the basin; this
stage walks to its bottom, which the GA's random creep moves reach only
slowly (measured on demo, CI 30: the GA alone ends 0.2-0.35 % above the best
known plan).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from flightopt import simulate
from flightopt.optimize import hybrid
from flightopt.optimize.memo import Memo, simulate_once
from flightopt.simulate import layout as LY
from flightopt.plan import V_CLIMB_CAS, V_CLIMB_MACH, v_alt, v_descent_cas, v_descent_mach, v_final_mach, v_mach

if TYPE_CHECKING:
    from flightopt.optimize.operators import Bounds
    from flightopt.optimize.windows import Windows
    from flightopt.simulate.context import SimContext

STEPS = (1, 2, 5, 10, 20, 50)  # speed moves [kt or Mach / 1000]
ALT_STEPS = (1, 2, 3)          # altitude moves [levels of 1,000 ft]
MAX_ROUNDS = 400               # vertical descent steps (a safety stop; demo needs about 40)
RESTARTS = 3                   # descents from each block grid's best rows
MIN_GAIN_KG = 1e-6             # an improvement smaller than this is none


@dataclass
class PolishResult:
    lat: np.ndarray
    vert: np.ndarray
    cost: float
    start_cost: float
    rounds: int = 0
    dp_routes: int = 0
    evaluations: int = 0
    wall_s: float = 0.0
    interrupted: bool = False

    def summary(self) -> dict:
        return {"start_total_cost_kg": round(self.start_cost, 3), "total_cost_kg": round(self.cost, 3),
                "gain_kg": round(self.start_cost - self.cost, 3), "vertical_steps": self.rounds,
                "dp_routes": self.dp_routes, "evaluations": self.evaluations,
                "interrupted": self.interrupted}


def _speed_ranges(K: int, bounds: Bounds) -> list[tuple[list[int], int, int]]:
    """(gene positions moved together, lo, hi) for every speed move."""
    cm = bounds.cruise_mach
    groups = [([V_CLIMB_CAS], *bounds.climb_cas), ([V_CLIMB_MACH], *bounds.climb_mach),
              ([v_final_mach(K)], *cm), ([v_descent_mach(K)], *bounds.descent_mach),
              ([v_descent_cas(K)], *bounds.descent_cas)]
    for k in range(K):
        groups.append(([v_mach(K, k)], *cm))
    for k in range(K - 1):                          # section k and all later ones (with the final Mach)
        groups.append(([v_mach(K, q) for q in range(k, K)] + [v_final_mach(K)], *cm))
    return groups


def _altitude_moves(row, alts, k, lv):
    """Section k's altitude lv levels up (later ones raised to it) or down
    (earlier ones lowered to it); sections k.. or ..k moved together."""
    K = len(alts)
    up = row.copy()
    up[alts[k]] += lv
    for q in range(k + 1, K):
        up[alts[q]] = max(up[alts[q]], up[alts[k]])
    down = row.copy()
    down[alts[k]] -= lv
    for q in range(k):
        down[alts[q]] = min(down[alts[q]], down[alts[k]])
    moves = [up, down]
    tail = row.copy()
    tail[alts[k:]] -= lv
    if k == 0 or tail[alts[k]] >= tail[alts[k - 1]]:
        moves.append(tail)
    tail = row.copy()
    tail[alts[k:]] += lv
    moves.append(tail)
    head = row.copy()
    head[alts[:k + 1]] += lv
    if k == K - 1 or head[alts[k]] <= head[alts[k + 1]]:
        moves.append(head)
    head = row.copy()
    head[alts[:k + 1]] -= lv
    moves.append(head)
    return moves


_SPEED_DELTAS = np.array([sgn * st for st in STEPS for sgn in (1, -1)], dtype=np.int64)
_COMBO_DELTAS = np.array([sgn * st for st in (2, 5, 10, 20, 50) for sgn in (1, -1)], dtype=np.int64)


def _shifted(row: np.ndarray, pos: list[int], deltas: np.ndarray, lo: int, hi: int) -> np.ndarray:
    """``row`` with the genes at ``pos`` moved by each of ``deltas`` (in that
    order), those staying inside [lo, hi]."""
    r = np.repeat(row[None, :], deltas.size, axis=0)
    r[:, pos] += deltas[:, None].astype(row.dtype)
    g = r[:, pos]
    return r[((g >= lo) & (g <= hi)).all(axis=1)]


def neighbours(row: np.ndarray, K: int, bounds: Bounds, alt_lo: int, alt_hi: int, wide: bool = True) -> np.ndarray:
    """The vertical neighbours of the encoded row (see the module doc); rows
    outside the bounds are left out, duplicates removed (first kept).
    ``wide=False``: without the level changes of 2 and 3 levels and those
    combined with a Mach move (the cheap first tier). The moves of one gene
    group are built as one array (tests/test_polish.py holds the loop this
    replaced and checks the same rows in the same order)."""
    out = [_shifted(row, pos, _SPEED_DELTAS, lo, hi) for pos, lo, hi in _speed_ranges(K, bounds)]
    alts = [v_alt(K, k) for k in range(K)]
    for k in range(K):
        # the same level change with the section's Mach (the first section: or the climb Mach) moved
        moved = [(v_mach(K, k), bounds.cruise_mach)] + ([(V_CLIMB_MACH, bounds.climb_mach)] if k == 0 else [])
        for lv in ALT_STEPS if wide else ALT_STEPS[:1]:
            for r in _altitude_moves(row, alts, k, lv):
                if r[alts].min() >= alt_lo and r[alts].max() <= alt_hi:
                    out.append(r[None, :])
                    if wide:
                        out.extend(_shifted(r, [pos], _COMBO_DELTAS, lo, hi) for pos, (lo, hi) in moved)
    arr = np.concatenate(out) if out else np.zeros((0, row.size), dtype=row.dtype)
    first: dict[bytes, int] = {}
    for i, key in enumerate(map(bytes, arr)):
        first.setdefault(key, i)
    if len(first) == arr.shape[0]:
        return arr
    return arr[np.fromiter(first.values(), dtype=np.int64, count=len(first))]


def _score(r: dict, window: Windows | None) -> np.ndarray:
    """The objective of simulated plans: total cost, or with ``window`` (one
    arrival window) the fuel (+ the avoid areas' cost, as the RTA search scores
    it) of plans arriving inside it (inf otherwise)."""
    if window is None:
        return np.where(r["valid"], r["total_cost_kg"], np.inf)
    return np.where(r["valid"] & (window.index(r["time_s"]) == 0), r["fuel_kg"] + r["airspace_kg"], np.inf)


_FIELDS = ("valid", "total_cost_kg", "fuel_kg", "airspace_kg", "time_s")


def _simulate(memo: Memo, nctx, lat: np.ndarray, verts: np.ndarray, ci: float, base: np.ndarray) -> dict:
    """The fields :func:`_score` reads of the plans (route ``lat`` x each
    vertical row of ``verts``, moves of the row ``base``) at ``ci``, each plan
    simulated once per ``memo`` (:mod:`flightopt.optimize.memo`: a tier or a
    restart revisits about a quarter of the plans) and flown from the first
    section it changes (``simulate.simulate_from``: on demo's neighbours
    0.10 -> 0.07 s a batch, its descent grid 0.57 -> 0.17 s; the same bits)."""
    verts = np.asarray(verts, dtype=np.int64)
    lats = np.repeat(np.asarray(lat, dtype=np.int64)[None, :], verts.shape[0], axis=0)
    return simulate_once(memo, lats, verts, nctx, ci, _FIELDS, base=base)


def _route(nctx, vert: np.ndarray, ci: float, window: Windows | None) -> tuple[np.ndarray | None, float]:
    """The DP's route for an encoded vertical row and its objective value."""
    if window is None:
        row, tc, _ = hybrid.dp_route(nctx, vert, ci)
        return row, tc
    from flightopt.errors import PlanError
    from flightopt.optimize import dp
    from flightopt.plan import decode, encode

    v = decode(np.zeros((1, nctx.grid.n_seg + 1), dtype=np.int16), np.asarray(vert)[None, :].astype(np.int32))
    try:
        w = dp.solve(nctx, v[0].vertical, windows=window,
                     bucket_s=float(window.hi[0] - window.lo[0]) / 10.0).windows[0]
    except PlanError:
        return None, np.inf
    if w.plan is None:
        return None, np.inf
    return encode([w.plan])[0][0].astype(np.int64), float(w.fuel_kg + w.avoid_kg)


def descend(ctx: SimContext, ci: float, lat: np.ndarray, vert: np.ndarray, cost: float, *,
            deadline: float | None = None, res: PolishResult | None = None, window: Windows | None = None,
            wide_tier: bool = True, routes: bool = True, memo: Memo | None = None) -> PolishResult:
    """Steepest descent from the plan (lat row, vert row) of total cost
    ``cost`` [kg] at ``ci``: the best vertical neighbour while one improves,
    then the DP route for the vertical plan, until neither improves (without
    the context's ADM: vertical moves only). With ``window`` (a Windows of
    one window) the objective is the fuel of plans arriving inside it
    (``cost``: the start plan's fuel). ``wide_tier=False``: the cheap
    neighbours only; ``routes=False``: vertical moves only (no DP route).
    Counts into ``res`` if given. ``memo``: plans already simulated at ``ci``
    in this context (:func:`_simulate`; None: a new one)."""
    from flightopt.optimize import operators as op

    t0 = time.perf_counter()
    nctx = ctx.with_policy("ncfp")
    K = 1 + len(ctx.scenario.vertical.change_nodes)
    bounds = op.bounds_for(ctx)
    lo_ft, hi_ft = ctx.scenario.vertical.cruise_alt_ft
    alt_lo, alt_hi = int(np.ceil(lo_ft / 1000.0)), int(np.floor(hi_ft / 1000.0))
    out = PolishResult(np.asarray(lat, dtype=np.int64).copy(), np.asarray(vert, dtype=np.int64).copy(),
                       float(cost), float(cost))
    use_dp = routes and nctx.cf[LY.LEVEL0_FT] > -1e8
    routed = set()
    memo = Memo() if memo is None else memo
    wide = False
    try:
        while out.rounds < MAX_ROUNDS:
            if deadline is not None and time.perf_counter() > deadline:
                out.interrupted = True
                break
            nb = neighbours(out.vert, K, bounds, alt_lo, alt_hi, wide)
            if nb.shape[0]:
                r = _simulate(memo, nctx, out.lat, nb, ci, out.vert)
                out.evaluations += nb.shape[0]
                c = _score(r, window)
                k = int(np.argmin(c))
                if c[k] < out.cost - MIN_GAIN_KG:
                    out.vert, out.cost = nb[k].copy(), float(c[k])
                    out.rounds += 1
                    wide = False
                    continue
            if not wide and wide_tier:  # the cheap tier is stuck: the wide one
                wide = True
                continue
            wide = False
            key = tuple(int(x) for x in out.vert)
            if not use_dp or key in routed:
                break
            routed.add(key)
            row, tc = _route(nctx, out.vert, ci, window)
            out.dp_routes += 1
            if row is None or not tc < out.cost - MIN_GAIN_KG:
                break
            out.lat, out.cost = row, float(tc)
    except KeyboardInterrupt:
        out.interrupted = True
    out.wall_s = time.perf_counter() - t0
    if res is not None:
        res.rounds += out.rounds
        res.dp_routes += out.dp_routes
        res.evaluations += out.evaluations
        res.interrupted = res.interrupted or out.interrupted
    return out


def block_rows(vert: np.ndarray, K: int, bounds: Bounds, alt_lo: int) -> list[np.ndarray]:
    """Joint coarse grids over the genes single moves cannot change together:
    the climb (CAS every 10 kt x climb Mach every 0.01 x the initial level, up
    to the second section's) and the descent (final Mach x descent Mach every
    0.01 x descent CAS every 10 kt); the rest of the plan as it is."""
    grids = []
    rows = []
    for cas in range(bounds.climb_cas[0], bounds.climb_cas[1] + 1, 10):
        for cm in range(-(-bounds.climb_mach[0] // 10) * 10, bounds.climb_mach[1] + 1, 10):
            for a0 in range(alt_lo, int(vert[v_alt(K, min(1, K - 1))]) + 1):
                r = vert.copy()
                r[V_CLIMB_CAS], r[V_CLIMB_MACH], r[v_alt(K, 0)] = cas, cm, a0
                rows.append(r)
    grids.append(np.array(rows))
    rows = []
    cm_lo, cm_hi = bounds.cruise_mach
    for fm in range(-(-cm_lo // 10) * 10, cm_hi + 1, 10):
        for dm in range(-(-bounds.descent_mach[0] // 10) * 10, bounds.descent_mach[1] + 1, 10):
            for dc in range(bounds.descent_cas[0], bounds.descent_cas[1] + 1, 10):
                r = vert.copy()
                r[v_final_mach(K)], r[v_descent_mach(K)], r[v_descent_cas(K)] = fm, dm, dc
                rows.append(r)
    grids.append(np.array(rows))
    return grids


def polish(ctx: SimContext, ci: float, lat: np.ndarray, vert: np.ndarray, cost: float, *,
           restarts: int = RESTARTS, deadline: float | None = None) -> PolishResult:
    """The local search of the module doc from the plan (lat row, vert row)
    of total cost ``cost`` [kg] at ``ci``: steepest descent, then for each
    block grid (:func:`block_rows`) around the result a descent from each of
    its ``restarts`` best distinct rows, again while that improves. Returns a
    plan never worse. Ctrl-C or the ``deadline`` (a ``time.perf_counter()``
    value) stop it with the best plan so far."""
    from flightopt.optimize import operators as op

    t0 = time.perf_counter()
    res = PolishResult(np.asarray(lat, dtype=np.int64).copy(), np.asarray(vert, dtype=np.int64).copy(),
                       float(cost), float(cost))
    nctx = ctx.with_policy("ncfp")
    K = 1 + len(ctx.scenario.vertical.change_nodes)
    bounds = op.bounds_for(ctx)
    alt_lo = int(np.ceil(ctx.scenario.vertical.cruise_alt_ft[0] / 1000.0))

    def take(p: PolishResult) -> bool:
        if p.cost < res.cost - MIN_GAIN_KG:
            res.lat, res.vert, res.cost = p.lat.copy(), p.vert.copy(), p.cost
            return True
        return False

    memo = Memo()
    take(descend(ctx, ci, res.lat, res.vert, res.cost, deadline=deadline, res=res, memo=memo))
    improved = True
    try:
        while improved and not res.interrupted:
            improved = False
            for rows in block_rows(res.vert, K, bounds, alt_lo):
                r = _simulate(memo, nctx, res.lat, rows, ci, res.vert)
                res.evaluations += rows.shape[0]
                c = np.where(r["valid"], r["total_cost_kg"], np.inf)
                pool = [(float(c[k]), k) for k in range(rows.shape[0]) if np.isfinite(c[k])]
                lat0 = res.lat.copy()
                for _, k in _best_distinct(pool, rows, restarts):
                    if res.interrupted:
                        break
                    improved |= take(descend(ctx, ci, lat0, rows[k], c[k], deadline=deadline, res=res, memo=memo))
    except KeyboardInterrupt:
        res.interrupted = True
    res.wall_s = time.perf_counter() - t0
    return res


def _best_distinct(pool: list, rows: np.ndarray, n: int) -> list:
    """The n lowest-cost (cost, row index) entries of distinct rows (a stable
    sort: the first of equal costs wins)."""
    out, seen = [], set()
    for c, k in sorted(pool, key=lambda e: e[0]):
        key = tuple(int(x) for x in rows[k])
        if key in seen:
            continue
        seen.add(key)
        out.append((c, k))
        if len(out) == n:
            break
    return out


def polish_windows(ctx: SimContext, res, *, deadline: float | None = None, on_window=None,
                   routes: bool = True) -> dict:
    """The local search of ``rta``: every filled window of an RTA result (in
    place) gets the steepest descent of :func:`descend` on its fuel, arrivals
    kept inside the window: both neighbour tiers, alternating with the DP's
    route for the window (``routes``, ``rta --polish``) or vertical moves
    only (``routes=False``, rta's default: the DP route per window is most of
    the time, about 0.6 s per window on demo). Returns {windows_improved,
    fuel_saved_kg, evaluations, interrupted, routes, wall_s}."""
    W = res.windows
    out = {"windows_improved": 0, "fuel_saved_kg": 0.0, "evaluations": 0, "interrupted": False, "routes": routes}
    t0 = time.perf_counter()
    memo = Memo()                   # every window's search is at CI 0 in one context: plans met again are not re-flown
    for k in np.flatnonzero(res.filled):
        if deadline is not None and time.perf_counter() > deadline:
            out["interrupted"] = True
            break
        one = W.one(int(k))
        p = descend(ctx, 0.0, res.ts_lat[k], res.ts_vert[k], float(res.ts_fuel[k]), deadline=deadline,
                    window=one, routes=routes, memo=memo)
        out["evaluations"] += p.evaluations
        if p.cost < res.ts_fuel[k] - MIN_GAIN_KG:
            r = simulate.simulate_many(p.lat[None, :], p.vert[None, :], ctx.with_policy("ncfp"), ci=0.0)
            out["windows_improved"] += 1
            out["fuel_saved_kg"] += float(res.ts_fuel[k]) - p.cost
            res.ts_fuel[k], res.ts_time[k] = p.cost, float(r["time_s"][0])
            res.ts_lat[k] = p.lat.astype(res.ts_lat.dtype)
            res.ts_vert[k] = p.vert.astype(res.ts_vert.dtype)
        if p.interrupted:
            out["interrupted"] = True
            break
        if on_window is not None:
            on_window(int(k))
    out["fuel_saved_kg"] = round(out["fuel_saved_kg"], 1)
    out["wall_s"] = round(time.perf_counter() - t0, 3)
    return out
