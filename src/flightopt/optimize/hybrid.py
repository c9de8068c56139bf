"""GA + DP hybrids: the genetic algorithms search vertical plans, the routing-
grid DP (:mod:`flightopt.optimize.dp`) gives each of the chosen vertical plans
its optimal lateral plan.

* Total cost (``optimize --hybrid``): every ``DP_EVERY`` generations the
  GA's best member's vertical plan gets its DP route, and at the end the
  ``TOP`` best distinct vertical plans of the final population get theirs;
  the best of these plans and the GA's own is the result. The DP plans are
  candidates only: the population, and so the GA's course, stay the plain
  GA's, so the result is never worse than the plain GA with the same seed.
  (Putting the DP routes back into the population, a memetic GA, was tried:
  on demo it gained more on average, -105 kg, but was worse than the plain
  GA in 2 of 10 seeds, by up to 86 kg.)
* RTA windows (``rta --hybrid``): every filled window's vertical plan gets the
  DP's minimum-fuel route for that window; the window keeps the better plan.
"""

from __future__ import annotations

import numpy as np

from flightopt.plan import decode, encode

DP_EVERY = 25          # generations between two DP routes of the GA's best member
TOP = 5                # distinct vertical plans of the final population that get a DP route


def dp_route(ctx, vert_row, ci: float):
    """The DP-optimal lateral row for one encoded vertical row, with its total
    cost and certificate; (None, inf, False) when the DP finds no valid plan
    or does not support the plan."""
    from flightopt.errors import PlanError
    from flightopt.optimize import dp

    v = decode(np.zeros((1, ctx.grid.n_seg + 1), dtype=np.int16), np.asarray(vert_row)[None, :].astype(np.int32))
    try:
        r = dp.solve(ctx, v[0].vertical, ci=ci)
    except PlanError:
        return None, np.inf, False
    if r.plan is None:
        return None, np.inf, False
    lat, _ = encode([r.plan])
    return lat[0].astype(np.int64), r.total_cost_kg, r.certified


def refine_population(ctx, ci: float, lat, vert, cost, top: int = TOP):
    """DP routes for the ``top`` best distinct vertical plans of a population
    (sorted by cost or not): returns (lat row, vert row, cost) of the best plan
    among them and the population's own best."""
    order = np.argsort(cost, kind="stable")
    best = (lat[order[0]].copy(), vert[order[0]].copy(), float(cost[order[0]]))
    seen = set()
    for i in order:
        key = tuple(int(x) for x in vert[i])
        if key in seen:
            continue
        seen.add(key)
        row, tc, _ = dp_route(ctx, vert[i], ci)
        if row is not None and tc < best[2]:
            best = (row, vert[i].copy(), float(tc))
        if len(seen) >= top:
            break
    return best


def window_routes(ctx, res, bucket_s: float | None = None) -> dict:
    """For every filled window k of an RTA result, the DP's minimum-fuel plan
    for that window alone with the window's vertical plan: {k: WindowOptimum}
    (windows whose plan the DP does not support are left out)."""
    from flightopt.errors import PlanError
    from flightopt.optimize import dp
    from flightopt.optimize.windows import Windows

    W = res.windows
    out = {}
    for k in np.flatnonzero(res.filled):
        one = Windows(W.lo[k:k + 1], W.hi[k:k + 1], W.lo_closed[k:k + 1], W.hi_closed[k:k + 1])
        try:
            out[int(k)] = dp.solve(ctx, res.plan(k).vertical, windows=one, bucket_s=bucket_s).windows[0]
        except PlanError:
            continue
    return out


def refine_windows(ctx, res):
    """Every filled window of an RTA result keeps the better of its plan and
    the DP's minimum-fuel route for its vertical plan (:func:`window_routes`).
    Returns the number of windows improved and the total fuel saved [kg]."""
    improved, saved = 0, 0.0
    widths = res.windows.hi - res.windows.lo
    for k, w in window_routes(ctx, res, bucket_s=float(widths.min()) / 10.0).items():
        if w.plan is not None and w.fuel_kg < res.ts_fuel[k] - 1e-9:
            lat, _ = encode([w.plan])
            saved += float(res.ts_fuel[k] - w.fuel_kg)
            res.ts_fuel[k], res.ts_time[k] = w.fuel_kg, w.time_s
            res.ts_lat[k] = lat[0]
            improved += 1
    return improved, saved
