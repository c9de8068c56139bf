"""Benchmarks behind ``flightopt bench ...``. Each returns a dict of numbers;
the CLI prints them and a final ``RESULT key=value ...`` line."""

from __future__ import annotations

import time

import numpy as np

from flightopt import weather
from flightopt.weather.interp import interp_many


def _best_of(fn, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def bench_weather(paths=None, points: int = 1_000_000, seed: int = 0, repeats: int = 3) -> dict:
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
