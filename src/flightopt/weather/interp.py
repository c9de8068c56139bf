"""4D multilinear interpolation on (time, pressure, latitude, longitude).

``data`` has shape (3, nt, nlev, nlat, nlon) for the variables T, U, V; the
axes are ascending 1-D arrays (time in s since the Unix epoch, pressure in Pa,
latitude and continuous longitude in deg). A single time means a field
constant in time. Longitudes are reduced into [lon[0], lon[0] + 360) before
lookup, so any longitude convention works.

Two forms:

* :func:`interp_numpy` — vectorised numpy (reference; chunked, so memory is
  bounded for millions of points);
* :func:`interp_point` — numba-compiled scalar lookup for the simulator, and
  :func:`interp_many` — a compiled loop over points calling it. These take the
  variables interleaved last, ``(nt, nlev, nlat, nlon, 3)``
  (:attr:`WeatherGrid.kernel_args`), so that one grid corner is one cache line.

Points are located with a search on each axis (a guess from the axis' mean
spacing, corrected by walking: exact for any ascending axis, one step on a
regular one) and weights computed from the axis values themselves, so grid
values are reproduced exactly at nodes.
"""

from __future__ import annotations

import numpy as np
from numba import njit

_CHUNK = 1 << 17


# ---------------------------------------------------------------- numpy
def locate_numpy(axis: np.ndarray, x: np.ndarray):
    """Cell index i (axis[i] <= x <= axis[i+1]) and weight w in [0, 1]."""
    n = axis.size
    if n == 1:
        return np.zeros(x.shape, dtype=np.int64), np.zeros(x.shape)
    i = np.clip(np.searchsorted(axis, x, side="right") - 1, 0, n - 2)
    a = axis[i]
    w = (x - a) / (axis[i + 1] - a)
    return i, w


def reduce_lon(lon, lon0):
    """Longitude(s) [deg] reduced into [lon0, lon0 + 360)."""
    return lon0 + np.mod(np.asarray(lon, dtype=np.float64) - lon0, 360.0)


def interp_numpy(data, t_ax, p_ax, lat_ax, lon_ax, lat, lon, p, t):
    """Interpolate T, U, V at points (arrays broadcast together); returns (3, N).

    The caller checks coverage; values outside the axes are extrapolated
    linearly by this function, so never call it unchecked.
    """
    lat, lon, p, t = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64) for a in (lat, lon, p, t)))
    shape = lat.shape
    lat, lon, p, t = (a.ravel() for a in (lat, lon, p, t))
    out = np.empty((data.shape[0], lat.size))
    for s in range(0, lat.size, _CHUNK):
        sl = slice(s, s + _CHUNK)
        out[:, sl] = _interp_chunk(data, t_ax, p_ax, lat_ax, lon_ax,
                                   lat[sl], reduce_lon(lon[sl], lon_ax[0]), p[sl], t[sl])
    return out.reshape((data.shape[0],) + shape)


def _interp_chunk(data, t_ax, p_ax, lat_ax, lon_ax, lat, lon, p, t):
    it, wt = locate_numpy(t_ax, t)
    ip, wp = locate_numpy(p_ax, p)
    iy, wy = locate_numpy(lat_ax, lat)
    ix, wx = locate_numpy(lon_ax, lon)
    nt = t_ax.size
    acc = np.zeros((data.shape[0], lat.size))
    for dt in (0, 1) if nt > 1 else (0,):
        ft = (wt if dt else 1.0 - wt) if nt > 1 else 1.0
        for dp in (0, 1) if p_ax.size > 1 else (0,):
            fp = (wp if dp else 1.0 - wp) if p_ax.size > 1 else 1.0
            for dy in (0, 1):
                fy = wy if dy else 1.0 - wy
                for dx in (0, 1):
                    fx = wx if dx else 1.0 - wx
                    acc += (ft * fp * fy * fx) * data[:, it + dt, ip + dp, iy + dy, ix + dx]
    return acc


# ---------------------------------------------------------------- compiled
@njit(cache=True, nogil=True, error_model='numpy', _nrt=False, inline='always')
def cell(axis, x):
    """Largest i < n - 1 with axis[i] <= x (0 if x < axis[0]): a guess from the
    mean spacing, then walking to the right cell."""
    n = axis.size
    if n < 3:
        return 0
    a0 = axis[0]
    span = axis[n - 1] - a0
    i = int((x - a0) / span * (n - 1)) if x > a0 else 0
    if i > n - 2:
        i = n - 2
    while i > 0 and axis[i] > x:
        i -= 1
    while i < n - 2 and axis[i + 1] <= x:
        i += 1
    return i


@njit(cache=True, nogil=True, error_model='numpy', _nrt=False, inline='always')
def locate(axis, x):
    """Compiled scalar form of :func:`locate_numpy`: cell index and weight."""
    if axis.size == 1:
        return 0, 0.0
    i = cell(axis, x)
    a = axis[i]
    return i, (x - a) / (axis[i + 1] - a)


@njit(cache=True, nogil=True, error_model='numpy', _nrt=False)
def inside(t_ax, p_ax, lat_ax, lon_ax, lat, lon, p, t):
    """True if the point is inside the forecast's coverage (lon already reduced)."""
    if t_ax.size > 1 and (t < t_ax[0] or t > t_ax[-1]):
        return False
    if p < p_ax[0] or p > p_ax[-1]:
        return False
    if lat < lat_ax[0] or lat > lat_ax[-1]:
        return False
    return lon_ax[0] <= lon <= lon_ax[-1]


@njit(cache=True, nogil=True, error_model='numpy', _nrt=False)
def interp_point(data, t_ax, p_ax, lat_ax, lon_ax, lat, lon, p, t):
    """T [K], U, V [m/s] at one point; NaNs if the point is outside coverage.
    ``data``: (nt, nlev, nlat, nlon, 3), the variables interleaved last."""
    if lon < lon_ax[0] or lon >= lon_ax[0] + 360.0:
        lon = lon_ax[0] + (lon - lon_ax[0]) % 360.0
    if not inside(t_ax, p_ax, lat_ax, lon_ax, lat, lon, p, t):
        return np.nan, np.nan, np.nan
    it, wt = locate(t_ax, t)
    ip, wp = locate(p_ax, p)
    iy, wy = locate(lat_ax, lat)
    ix, wx = locate(lon_ax, lon)
    nt = 2 if t_ax.size > 1 else 1
    nz = 2 if p_ax.size > 1 else 1
    r0 = 0.0
    r1 = 0.0
    r2 = 0.0
    for dt in range(nt):
        ft = 1.0 if nt == 1 else (wt if dt else 1.0 - wt)
        for dp in range(nz):
            fp = ft * (1.0 if nz == 1 else (wp if dp else 1.0 - wp))
            for dy in range(2):
                fy = fp * (wy if dy else 1.0 - wy)
                f0 = fy * (1.0 - wx)
                f1 = fy * wx
                row = data[it + dt, ip + dp, iy + dy]
                r0 += f0 * row[ix, 0] + f1 * row[ix + 1, 0]
                r1 += f0 * row[ix, 1] + f1 * row[ix + 1, 1]
                r2 += f0 * row[ix, 2] + f1 * row[ix + 1, 2]
    return r0, r1, r2


@njit(cache=True, nogil=True)
def interp_many(data, t_ax, p_ax, lat_ax, lon_ax, lat, lon, p, t, out):
    """Compiled loop of :func:`interp_point` over 1-D point arrays into out (3, N)."""
    for k in range(lat.size):
        a, b, c = interp_point(data, t_ax, p_ax, lat_ax, lon_ax, lat[k], lon[k], p[k], t[k])
        out[0, k] = a
        out[1, k] = b
        out[2, k] = c
    return out
