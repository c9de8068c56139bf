"""GA + DP for the RTA windows (``rta --hybrid``): every filled window's
vertical plan gets the routing-grid DP's minimum-fuel route for that window;
the window keeps the better plan (see :mod:`flightopt.optimize.hybrid` for
the total-cost hybrid)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from flightopt.plan import encode

if TYPE_CHECKING:
    from flightopt.optimize.rta import RTAResult
    from flightopt.simulate.context import SimContext


def window_routes(ctx: SimContext, res: RTAResult, bucket_s: float | None = None) -> dict:
    """For every filled window k of an RTA result, the DP's minimum-fuel plan
    for that window alone with the window's vertical plan: {k: WindowOptimum}
    (windows whose plan the DP does not support are left out)."""
    from flightopt.errors import PlanError
    from flightopt.optimize import dp
    W = res.windows
    out = {}
    for k in np.flatnonzero(res.filled):
        one = W.one(int(k))
        try:
            out[int(k)] = dp.solve(ctx, res.plan(k).vertical, windows=one, bucket_s=bucket_s).windows[0]
        except PlanError:
            continue
    return out


def refine_windows(ctx: SimContext, res: RTAResult) -> tuple[int, float]:
    """Every filled window of an RTA result keeps the better of its plan and
    the DP's minimum-fuel route for its vertical plan (:func:`window_routes`).
    Returns the number of windows improved and the total fuel saved [kg]."""
    improved, saved = 0, 0.0
    widths = res.windows.hi - res.windows.lo
    for k, w in window_routes(ctx, res, bucket_s=float(widths.min()) / 10.0).items():
        obj = w.fuel_kg + w.avoid_kg            # the RTA search's score: fuel + the avoid areas' cost
        if w.plan is not None and obj < res.ts_fuel[k] - 1e-9:
            lat, _ = encode([w.plan])
            saved += float(res.ts_fuel[k] - obj)
            res.ts_fuel[k], res.ts_time[k] = obj, w.time_s
            res.ts_lat[k] = lat[0]
            improved += 1
    return improved, saved
