"""Compile the kernels once, into numba's on-disk cache (``make test`` runs
this before pytest, so its workers load the kernels instead of each
compiling them; ``make demo`` before the demo): a few demo plans through the
simulator, the routing-grid DP (total cost and windows), the GA's operators
and the airspace route repair. Run as ``python -m flightopt._warm [--jobs
2]``; prints the seconds it took.

numba compiles in one thread. With ``--jobs 2`` a second process compiles
the DP's label search while this one compiles the simulator and the
operators; numba keeps one cache file per function, and a process loads a
function the other has already cached (or compiles it itself if the other
has not finished: the same code either way). Both kernels call the
simulator's phases (the climb, the cruise, the finish), so the second
process first compiles the backward descent (:func:`descent_types`: 8-10
s, which this process's batch kernel reaches two thirds of the way through
and the label search last), then the label search, whose climb, cruise and
finish this process has cached by the time it gets there, then the windows'
time to go (before: this process, after waiting for the other).
docs/performance.md has the timelines."""

from __future__ import annotations

import subprocess
import sys
import time


def _phase_types(ctx, *rest) -> tuple:
    """The numba types of a simulator phase's arguments as the batch kernel and the DP's label search call it:
    the backend, its parameters, the weather and ADM tuples and the flight constants of ``ctx``, the path's
    arrays (distances, positions, track directions, node ids), then ``rest`` (example values of the phase's
    own arguments)."""
    import numba
    import numpy as np

    f1, c1, i1 = np.zeros(2), np.zeros(2, dtype=np.complex128), np.zeros(2, dtype=np.int64)
    ac = ctx.aircraft
    args = (ac.backend_id, ac.params, ctx.w4, ctx.adm_args, ctx.cf, f1, f1, f1, c1, c1, i1, *rest)
    return tuple(numba.typeof(a) for a in args)


def descent_types(ctx) -> tuple:
    """:func:`flightopt.simulate.segments.descent_back`'s argument types (:func:`_phase_types`: the state at
    WPT_final, the cruise altitude, the final and descent speeds, the descent rows' buffer, the record flag),
    so that it can be compiled into the cache before either kernel reaches it (tests/test_dp.py checks the
    kernels use this signature)."""
    import numpy as np

    return _phase_types(ctx, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, np.zeros((1, 2)), False)


def _dp_kernel() -> None:
    """The simulator's descent, then the DP's label search and the windows' time to go, compiled on their own
    (without the re-simulation of the DP's result, which is the simulator's kernel: the other process's)."""
    import numpy as np

    from flightopt import simulate
    from flightopt.optimize import dp
    from flightopt.optimize import operators as op
    from flightopt.optimize.dp_prune import time_to_go
    from flightopt.scenario import load_scenario
    from flightopt.simulate import segments

    ctx = simulate.context(load_scenario("demo")).with_policy("ncfp")
    segments.descent_back.compile(descent_types(ctx))
    p = op.orthodrome_plan(ctx.grid, ctx.scenario.vertical, 35000, 0.84)
    no_go = np.zeros((ctx.grid.n_seg + 1, 2 * ctx.grid.side + 1))
    cf = ctx.cf.copy()
    cf[dp.LY.CI] = 30.0
    lab, n_lab, fin, n_fin, _, _ = dp.label_search(*dp.kernel_args(ctx, p.vertical, cf), 0.0, 0, dp.FINISH_DEPTH,
                                                   no_go, np.inf, 0, 0, 0, 0, dp.NO_TOGO, dp.NO_TOGO, dp.NO_TOGO,
                                                   dp.NO_TOGO, np.inf, dp.GO_ON)
    time_to_go(lab, n_lab, fin, n_fin, ctx.grid.n_seg, ctx.grid.side)


def main(jobs: int = 1) -> float:
    import numpy as np

    from flightopt import _kernel_cache, airspace, simulate
    from flightopt.optimize import dp
    from flightopt.optimize import operators as op
    from flightopt.optimize.windows import Windows
    from flightopt.plan import encode
    from flightopt.scenario import load_scenario

    t0 = time.perf_counter()
    _kernel_cache.refresh()             # stale kernels dropped before a second process starts compiling
    helper = None
    if jobs > 1:
        helper = subprocess.Popen([sys.executable, "-m", "flightopt._warm", "--dp-kernel"])
    try:
        ctx = simulate.context(load_scenario("demo"))
        plans = op.random_plans(np.random.default_rng(1), ctx, 4)
        lat, vert = encode(plans)
        simulate.simulate_many(lat, vert, ctx)
        simulate.simulate_from(lat[0], vert[0], vert, ctx.with_policy("ncfp"))     # the local search's batches
        p = op.orthodrome_plan(ctx.grid, ctx.scenario.vertical, 35000, 0.84)
        ft = simulate.simulate(p, ctx, trajectory=True).time_s
        if helper is not None:
            helper.wait()               # its label search is in the cache now (or is compiled below)
        dp.solve(ctx, p.vertical)
        dp.solve(ctx, p.vertical, windows=Windows.contiguous(ft, 3, 60.0))
        area = airspace.parse({"type": "FeatureCollection", "features": [{
            "type": "Feature", "properties": {"name": "warm"},
            "geometry": {"type": "Polygon", "coordinates": [[[-30, 52], [-28, 52], [-28, 55], [-30, 55], [-30, 52]]]}}]})
        airspace.build(area, ctx.grid).repair(np.zeros(ctx.grid.n_seg + 1, dtype=np.int64))
    finally:
        if helper is not None and helper.poll() is None:
            helper.kill()
            helper.wait()
    return time.perf_counter() - t0


if __name__ == "__main__":
    if "--dp-kernel" in sys.argv[1:]:
        _dp_kernel()
    else:
        n = int(sys.argv[sys.argv.index("--jobs") + 1]) if "--jobs" in sys.argv[1:] else 1
        print(f"kernels compiled or loaded in {main(n):.1f} s")
