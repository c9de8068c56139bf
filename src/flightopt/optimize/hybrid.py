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
* RTA windows (``rta --hybrid``): :mod:`flightopt.optimize.hybrid_rta`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from flightopt.plan import decode, encode

if TYPE_CHECKING:
    from flightopt.simulate.context import SimContext

DP_EVERY = 25          # generations between two DP routes of the GA's best member
TOP = 5                # distinct vertical plans of the final population that get a DP route


def dp_route(ctx: SimContext, vert_row: np.ndarray, ci: float) -> tuple[np.ndarray | None, float, bool]:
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


def refine_population(ctx: SimContext, ci: float, lat: np.ndarray, vert: np.ndarray, cost: np.ndarray,
                      top: int = TOP) -> tuple[np.ndarray, np.ndarray, float]:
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
