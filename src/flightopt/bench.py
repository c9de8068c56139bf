"""Benchmarks behind ``flightopt bench ...``. Each returns a dict of numbers;
the CLI prints them and a final ``RESULT key=value ...`` line."""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import numpy as np

from flightopt import weather
from flightopt.errors import FlightoptError
from flightopt.weather.interp import interp_many

if TYPE_CHECKING:
    from collections.abc import Callable

    from flightopt.scenario import Scenario


def _best_of(fn, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def bench_weather(paths: str | list[str] | None = None, points: int = 1_000_000, seed: int = 0, repeats: int = 3) -> dict:
    """Interpolate ``points`` random points inside the forecast, two ways.

    * vectorised: :meth:`WeatherGrid.interp` (numpy, coverage checked);
    * compiled scalar: :func:`~flightopt.weather.interp.interp_point` called
      once per point from a compiled loop (the simulator's path), one core.

    Best of ``repeats`` timings after a warm-up (compilation excluded).
    """
    wx = weather.load(paths)
    rng = np.random.default_rng(seed)
    lat = rng.uniform(wx.lat[0], wx.lat[-1], points)
    lon = rng.uniform(wx.lon_axis[0], wx.lon_axis[-1], points)
    p = rng.uniform(wx.levels_pa[0], wx.levels_pa[-1], points)
    t = rng.uniform(wx.time_s[0], wx.time_s[-1], points) if wx.times.size > 1 else np.full(points, wx.time_s[0])
    out = np.empty((3, points))
    args = wx.kernel_args
    interp_many(*args, lat[:10], lon[:10], p[:10], t[:10], out[:, :10])   # compile / load cache
    t_vec = _best_of(lambda: wx.interp(lat, lon, p, t), repeats)
    t_sca = _best_of(lambda: interp_many(*args, lat, lon, p, t, out), repeats)
    ref = np.stack(wx.interp(lat[:1000], lon[:1000], p[:1000], t[:1000]))
    max_diff = float(np.max(np.abs(ref - out[:, :1000])))
    return {"points": points, "interp_points_per_s": points / t_vec,
            "scalar_points_per_s": points / t_sca, "max_abs_diff": max_diff,
            "grid_shape": "x".join(map(str, wx.data.shape))}


TSC601_GRIDS = ((250.0, 10.0, 2), (250.0, 20.0, 1), (500.0, 10.0, 2), (500.0, 20.0, 1))


def tsc601_forecast(path: str, sc: Scenario, margin_deg: float = 1.8, step_deg: float = 0.6) -> str:
    """Write the ADM benchmark's forecast: 5 steps (12-24 UTC, 3-hourly) at
    ``step_deg`` over the area of the widest tsc601 grid, levels 300 and 350 hPa,
    analytic moving-jet fields (see :func:`flightopt.weather.synthetic.moving_jet`)."""
    from flightopt.weather.synthetic import moving_jet, write_grib2

    g = sc.grid_model(max_dev_nm=500.0, lateral_step_nm=10.0, max_lateral_steps=2)
    la, lo = g.node_latlon()
    lats = np.arange(np.floor(la.max() + margin_deg), la.min() - margin_deg, -step_deg)
    lons = np.arange(np.floor(lo.min() - margin_deg), lo.max() + margin_deg, step_deg)
    day = np.datetime64(sc.start.time_utc.strftime("%Y-%m-%d"), "s")
    times = [day + np.timedelta64(12 + 3 * k, "h") for k in range(5)]
    t0 = float(times[0].astype(np.int64))
    return write_grib2(path, times, [300, 350], lats, lons, moving_jet(t0))


def bench_adm(scenario: str = "tsc601", lookups: int = 1_000_000, seed: int = 0, repeats: int = 5) -> dict:
    """The thesis' ADM experiment (Tables 3.7-3.9) on a generated 5-step forecast.

    For each of the four tsc601 grids: node count, ADM build time by the direct
    formulas and via 4D interpolation (compiled kernels, best of ``repeats``),
    memory, the largest |ADM - 4D| over every node at each forecast time and at
    10 equally spaced times inside each interval, and the lookup speed ratio
    (compiled scalar 4D / compiled scalar ADM on the same random node-time points).
    """
    import tempfile

    from flightopt import weather
    from flightopt.scenario import load_scenario
    from flightopt.weather import adm as admmod

    sc = load_scenario(scenario, check_weather=False)
    alt_ft = float(sc.vertical.cruise_alt_ft[0])
    with tempfile.TemporaryDirectory() as tmp:
        wx = weather.load(tsc601_forecast(f"{tmp}/tsc601.grib2", sc))
    levels = admmod.levels_from_alt_ft([alt_ft])
    ts = wx.time_s
    window = (ts[0], ts[-1])
    idx, _, _, _ = admmod._intervals(wx, window)
    # every forecast time and 10 equally spaced times inside each interval
    inner = [ts[m] + (ts[m + 1] - ts[m]) * (np.arange(1, 11) / 11.0) for m in range(ts.size - 1)]
    t_check = np.concatenate([ts] + inner)
    rng = np.random.default_rng(seed)
    rows = []
    for max_dev, lat_step, nw in TSC601_GRIDS:
        g = sc.grid_model(max_dev_nm=max_dev, lateral_step_nm=lat_step, max_lateral_steps=nw)
        la, lo = g.node_latlon()
        la, lo = np.ascontiguousarray(la), np.ascontiguousarray(lo)
        a = admmod.build(wx, la, lo, levels, window)
        b = admmod.build_via_4d(wx, la, lo, levels, window)
        t_direct = _best_of(lambda: admmod._build_direct(*wx.kernel_args, la, lo, levels, idx), repeats)
        t_4d = _best_of(lambda: admmod._build_4d(*wx.kernel_args, la, lo, levels, idx), repeats)
        # ADM vs 4D interpolation at every node and check time
        node = np.repeat(np.arange(la.size), t_check.size)
        tt = np.tile(t_check, la.size)
        va = np.stack(a.lookup(node, 0, tt))
        vb = np.stack(wx.interp(la[node], lo[node], levels[0], tt))
        max_diff = float(np.max(np.abs(va - vb)))
        build_diff = float(max(np.abs(a.d0 - b.d0).max(), np.abs(a.dm - b.dm).max() * 3600.0))
        a_args = a.kernel_args
        # lookup speed, compiled scalar both, same points
        kn = rng.integers(0, la.size, lookups)
        kt = rng.uniform(ts[0], ts[-1], lookups)
        lev = np.zeros(lookups, dtype=np.int64)
        plat, plon, pp = la[kn], lo[kn], np.full(lookups, levels[0])
        out = np.empty((3, lookups))
        t_adm = _best_of(lambda: admmod.adm_many(*a_args, kn, lev, kt, out), repeats)
        t_interp = _best_of(lambda: interp_many(*wx.kernel_args, plat, plon, pp, kt, out), repeats)
        rows.append({"max_dev_nm": max_dev, "lateral_step_nm": lat_step, "max_lateral_steps": nw,
                     "nodes": int(la.size), "build_direct_ms": t_direct * 1e3, "build_4d_ms": t_4d * 1e3,
                     "build_speedup": t_4d / t_direct, "bytes": a.nbytes, "max_abs_diff": max_diff,
                     "direct_vs_4d_build_diff": build_diff, "lookup_adm_ns": t_adm / lookups * 1e9,
                     "lookup_4d_ns": t_interp / lookups * 1e9, "lookup_speedup": t_interp / t_adm})
    return {
        "scenario": scenario, "alt_ft": alt_ft, "pressure_hpa": float(levels[0] / 100.0),
        "forecast": wx.info(), "intervals": int(ts.size - 1), "check_times": int(t_check.size),
        "rows": rows, "grids": len(rows), "nodes": ",".join(str(r["nodes"]) for r in rows),
        "max_abs_diff": max(r["max_abs_diff"] for r in rows),
        "lookup_speedup": float(np.mean([r["lookup_speedup"] for r in rows])),
        "lookup_speedup_min": min(r["lookup_speedup"] for r in rows),
        "build_speedup": float(np.mean([r["build_speedup"] for r in rows])),
    }


_LEVEL_LOOPS: dict = {}


def _level_loop(module):
    """A compiled loop: level-flight fuel flow (thrust = drag) over arrays."""
    from numba import njit

    from flightopt import atmosphere as isa
    from flightopt.aircraft.base import compiled_kernels

    fn = _LEVEL_LOOPS.get(module.__name__)
    if fn is None:
        drag_k, _, ff_k, _ = compiled_kernels(module)

        @njit(cache=False)
        def loop(P, mass, h, mach, temp, out):
            for k in range(mass.size):
                p = isa.pressure_s(h[k])
                tas = isa.mach_to_tas(mach[k], temp[k])
                out[k] = ff_k(P, drag_k(P, mass[k], h[k], p, tas, temp[k], 1.0), h[k], p, tas, temp[k])
            return out

        fn = _LEVEL_LOOPS[module.__name__] = loop
    return fn


def bench_aircraft(type_: str = "B77W", backend: str | None = None, points: int = 1_000_000, seed: int = 0,
                   repeats: int = 3, path: str | None = None, bada_version: str = "DUMMY") -> dict:
    """Level-flight fuel flow for ``points`` random (mass, altitude, Mach,
    temperature) points: numpy (vectorised) and compiled (numba loop, one core)."""
    from flightopt import aircraft
    from flightopt import atmosphere as isa
    from flightopt.units import FT

    ac = aircraft.load(type_, backend, path=path, bada_version=bada_version)
    rng = np.random.default_rng(seed)
    mass = rng.uniform(ac.oew_kg + 0.2 * ac.max_payload_kg, ac.mtow_kg, points)
    h = rng.uniform(10_000.0, min(41_000.0, ac.max_alt_m / FT), points) * FT
    mach = rng.uniform(0.5, ac.mmo - 0.01, points)
    temp = isa.temperature_isa(h) + rng.uniform(-15.0, 15.0, points)
    out = np.empty(points)
    loop = _level_loop(ac.module)
    loop(ac.params, mass[:10], h[:10], mach[:10], temp[:10], out[:10])      # compile
    t_np = _best_of(lambda: ac.level_fuel_flow(mass, h, mach, temp), repeats)
    t_nb = _best_of(lambda: loop(ac.params, mass, h, mach, temp, out), repeats)
    ref = ac.level_fuel_flow(mass[:1000], h[:1000], mach[:1000], temp[:1000])
    return {"type": ac.type, "backend": ac.backend, "backend_version": ac.backend_version, "points": points,
            "points_per_s": points / t_np, "compiled_points_per_s": points / t_nb,
            "max_rel_diff": float(np.max(np.abs(out[:1000] / ref - 1.0)))}


def bench_simulate(scenario: str = "demo", plans: int = 10_000, seed: int = 0, reference_plans: int = 3,
                   repeats: int = 3, draw: str = "envelope", policy: str = "ncfp") -> dict:
    """Simulate ``plans`` random template plans in one compiled batch (one
    core, and all of numba's threads, checking the results are the same bytes;
    after warm-up, best of ``repeats`` timings: the machine's other load only
    ever slows a pass down); time the pure-Python reference on a few of them;
    and the ratio of simulation time via 4D interpolation only to the ADM
    path. ``draw``: 'envelope' (the tuned draws, inside the envelope) or
    'uniform' (the published draws, optimize.published); ``policy``: 'ncfp'
    (invalid plans stay invalid) or 'cfp' (corrected)."""
    from flightopt import simulate
    from flightopt.optimize import operators as op
    from flightopt.optimize import published as pub
    from flightopt.plan import encode
    from flightopt.scenario import load_scenario
    from flightopt.simulate.layout import reason_text

    if draw not in ("envelope", "uniform"):
        raise FlightoptError(f"draw {draw!r}: choose envelope or uniform")
    sc = load_scenario(scenario)
    ctx = simulate.context(sc).with_policy(policy)
    rng = np.random.default_rng(seed)
    env = op.envelope_for(ctx)
    if draw == "envelope":
        lat, vert = encode(op.random_plans(rng, ctx, plans, env))
    else:
        ops, tab, bounds = pub.OperatorSet("published"), op.section_table(ctx, env), op.bounds_for(ctx)
        lat = np.array([ops.random_lateral_row(rng, ctx.grid) for _ in range(plans)], dtype=np.int64)
        vert = np.array([ops.random_vertical_row(rng, tab, bounds) for _ in range(plans)], dtype=np.int64)
    import numba

    from flightopt.simulate import reference

    simulate.simulate_many(lat[:4], vert[:4], ctx)          # compile / load cache
    threads = numba.get_num_threads()
    r = simulate.simulate_many(lat, vert, ctx)
    wall_n = _best_of(lambda: simulate.simulate_many(lat, vert, ctx), repeats)
    numba.set_num_threads(1)                                 # the one-core numbers
    try:
        r1 = simulate.simulate_many(lat, vert, ctx)
        wall = _best_of(lambda: simulate.simulate_many(lat, vert, ctx), repeats)
        ctx4 = simulate.context(sc, use_adm=False).with_policy(policy)
        simulate.simulate_many(lat[:4], vert[:4], ctx4)
        wall4 = _best_of(lambda: simulate.simulate_many(lat, vert, ctx4), repeats)
    finally:
        numba.set_num_threads(threads)
    same = bool(np.array_equal(r["raw"], r1["raw"]))
    ref = reference.run(lat[:reference_plans], vert[:reference_plans], ctx)[1]
    why = np.bincount(r["reason"][~r["valid"]], minlength=1)
    return {"scenario": scenario, "plans": plans, "draw": draw, "policy": policy, "plans_per_s": plans / wall,
            "valid_share": float(r["valid"].mean()), "us_per_plan": wall / plans * 1e6,
            "invalid_reasons": {reason_text(k): int(c) for k, c in enumerate(why) if c},
            "reference_us_per_plan": ref * 1e6, "adm_speedup": wall4 / wall, "threads": threads,
            "plans_per_s_all_cores": plans / wall_n, "speedup_all_cores": wall / wall_n,
            "same_as_one_core": same, "backend": f"{ctx.aircraft.backend} ({ctx.aircraft.backend_version})"}


def bench_dp(scenario_name: str = "demo", plans: int = 10, seed: int = 0) -> dict:
    """The routing-grid DP (total cost at the scenario's CI, after
    compilation) on random template vertical plans drawn inside the envelope,
    and one windows pass (the scenario's RTA windows around the first valid
    plan's optimum, buckets of a quarter window). Times in s."""
    import time

    from flightopt import simulate as sim
    from flightopt.optimize import dp
    from flightopt.optimize import operators as op
    from flightopt.optimize.windows import Windows
    from flightopt.plan import decode
    from flightopt.scenario import load_scenario

    sc = load_scenario(scenario_name)
    ctx = sim.context(sc)
    rng = np.random.default_rng(seed)
    env = op.envelope_for(ctx)
    tab = op.section_table(ctx, env)
    bounds = op.bounds_for(ctx)
    verts = []
    while len(verts) < plans:            # vertical plans that have valid routes
        row = op.random_vertical_row(rng, tab, bounds)
        v = decode(np.zeros((1, ctx.grid.n_seg + 1), dtype=np.int16), row[None, :].astype(np.int32))[0].vertical
        verts.append(v)
    dp.solve(ctx, verts[0], ci=sc.cost.ci)                      # compile
    times, cert, labels, valid = [], 0, [], 0
    first = None
    for v in verts:
        t = time.perf_counter()
        r = dp.solve(ctx, v, ci=sc.cost.ci)
        times.append(time.perf_counter() - t)
        cert += r.certified
        labels.append(r.stats["labels"])
        if r.plan is not None:
            valid += 1
            first = first or r
    d = {"scenario": sc.name, "plans": plans, "dp_s_mean": float(np.mean(times)), "dp_s_max": float(np.max(times)),
         "certified_share": cert / plans, "valid_share": valid / plans, "labels_mean": float(np.mean(labels)),
         "valid": valid, "n_seg": ctx.grid.n_seg, "side": ctx.grid.side, "nw": ctx.grid.nw,
         "windows": sc.rta.windows, "window_s": sc.rta.window_s}
    if first is not None:
        W = Windows.contiguous(first.time_s, sc.rta.windows, sc.rta.window_s)
        t = time.perf_counter()
        rw = dp.solve(ctx, first.vertical, windows=W, bucket_s=sc.rta.window_s / 4.0)
        d["windows_s"] = time.perf_counter() - t
        d["windows_filled"] = rw.stats["windows_filled"]
    return d


def bench_batch(flights: int = 24, generations: int = 200, report: Callable[[str], object] = lambda text: None) -> dict:
    """Flights planned per minute with 1 and 2 Dask workers (LocalCluster) on
    synthetic short A320 flights; ``report(text)`` after each."""
    import tempfile

    from flightopt.workflows import batch

    d = tempfile.mkdtemp(prefix="flightopt-bench-batch-")
    csv = batch.synthetic_flights(f"{d}/flights.csv", flights, bad=0)
    rate = {}
    for w in (1, 2):
        s = batch.run(csv, f"{d}/out{w}", workers=w, generations=generations)
        rate[w] = s["ok"] / s["wall_s"] * 60.0
        report(f"{w} worker(s): {s['ok']} flights in {s['wall_s']:.1f} s = {rate[w]:.1f} flights/min")
    return {"flights_per_min_1": rate[1], "flights_per_min_2": rate[2], "scaling": rate[2] / rate[1]}


def bench_ga(scenario_name: str = "demo", seed: int = 1, repeats: int = 3) -> dict:
    """One total-cost GA (population 30, 500 generations, the scenario's CI)
    after a warm-up run: wall time [s] (best of ``repeats``), plans
    simulated and the share of the time spent in the simulation."""
    from flightopt import simulate
    from flightopt.optimize import ga
    from flightopt.scenario import load_scenario

    sc = load_scenario(scenario_name)
    ctx = simulate.context(sc)
    ga.run(ctx, sc.cost.ci, ga.GASettings(generations=2), seed=seed)          # compile / load the kernels
    best = None
    for _ in range(repeats):
        r = ga.run(ctx, sc.cost.ci, seed=seed)
        if best is None or r.wall_s < best.wall_s:
            best = r
    return {"scenario": sc.name, "ga_s": best.wall_s, "plans": best.evaluations, "sim_share": best.sim_s / best.wall_s,
            "best_cost_kg": best.best_cost}


def bench_rta(scenario_name: str = "demo", seed: int = 1, repeats: int = 3) -> dict:
    """One RTA run (the scenario's windows around its CI-optimal arrival,
    variant 1: population 62, 300 generations) after a warm-up run; ft_RTA0
    and the reachable range are computed before the timing."""
    from flightopt import simulate
    from flightopt.optimize import ga, rta
    from flightopt.scenario import load_scenario

    sc = load_scenario(scenario_name)
    ctx = simulate.context(sc)
    ft0 = simulate.simulate(ga.run(ctx, sc.cost.ci, seed=seed).plan(), ctx).time_s
    W = rta.Windows.contiguous(ft0, sc.rta.windows, sc.rta.window_s)
    reach = rta.reachable_range(ctx, seed)
    st = rta.RTASettings.variant(1)
    rta.run(ctx, W, ft0, rta.RTASettings.variant(1, generations=2), seed=seed, reach=reach)      # warm-up
    best = None
    for _ in range(repeats):
        r = rta.run(ctx, W, ft0, st, seed=seed, reach=reach)
        if best is None or r.wall_s < best.wall_s:
            best = r
    return {"scenario": sc.name, "windows": W.n, "rta_s": best.wall_s, "plans": best.evaluations,
            "sim_share": best.sim_s / best.wall_s, "filled": int(best.filled.sum())}
