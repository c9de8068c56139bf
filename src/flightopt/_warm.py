"""Compile the kernels once, into numba's on-disk cache (``make test`` runs
this before pytest, so its workers load the kernels instead of each
compiling them): a few demo plans through the simulator, the routing-grid DP
(total cost and windows), the GA's operators and the airspace route repair.
Run as ``python -m flightopt._warm``; prints the seconds it took."""

from __future__ import annotations

import time


def main() -> float:
    import numpy as np

    from flightopt import airspace, simulate
    from flightopt.optimize import dp
    from flightopt.optimize import operators as op
    from flightopt.optimize.windows import Windows
    from flightopt.plan import encode
    from flightopt.scenario import load_scenario

    t0 = time.perf_counter()
    ctx = simulate.context(load_scenario("demo"))
    plans = op.random_plans(np.random.default_rng(1), ctx, 4)
    lat, vert = encode(plans)
    simulate.simulate_many(lat, vert, ctx)
    p = op.orthodrome_plan(ctx.grid, ctx.scenario.vertical, 35000, 0.84)
    ft = simulate.simulate(p, ctx, trajectory=True).time_s
    dp.solve(ctx, p.vertical)
    dp.solve(ctx, p.vertical, windows=Windows.contiguous(ft, 3, 60.0))
    area = airspace.parse({"type": "FeatureCollection", "features": [{
        "type": "Feature", "properties": {"name": "warm"},
        "geometry": {"type": "Polygon", "coordinates": [[[-30, 52], [-28, 52], [-28, 55], [-30, 55], [-30, 52]]]}}]})
    airspace.build(area, ctx.grid).repair(np.zeros(ctx.grid.n_seg + 1, dtype=np.int64))
    return time.perf_counter() - t0


if __name__ == "__main__":
    print(f"kernels compiled or loaded in {main():.1f} s")
