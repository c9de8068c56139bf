"""The Atmospheric Data Model (METHOD.md section 2).

On the routing grid every node has a fixed latitude and longitude and, for a
fixed cruise level, the only varying coordinate is time. The 4D multilinear
interpolant is then exactly linear in time inside each forecast interval
[t_m, t_m+1]:

    V(t) = D0[node, level, m] + Dm[node, level, m] * (t - t_m)

Two constructions give the same numbers:

* :func:`build` — the direct formulas. With corner values v_T (T a subset of
  the axes {lat, lon, p, t} set to their upper corner) and cell widths w, the
  multilinear coefficients are C_S = sum_{T in S} (-1)^{|S|-|T|} v_T / prod_{s in S} w_s,
  and D0 = sum_{S in {lat, lon, p}} C_S prod d_s, Dm = sum_S C_{S + t} prod d_s
  (d the node's offsets from the cell's lower corner). The cell is located once
  per (node, level) and reused for every interval and variable.
* :func:`build_via_4d` — two 4D interpolations per interval:
  D0 = V(t_m), Dm = (V(t_m+1) - V(t_m)) / (t_m+1 - t_m). The cross-check.

A lookup is one search in the short sorted list of interval starts (shared by
every node) and one multiply-add per variable. A single-time forecast gives one
interval covering all times, with Dm = 0. Arrays are (node, level, interval, 3)
with the variables T [K], U, V [m/s] last; Dm is per second.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from flightopt import atmosphere
from flightopt.errors import WeatherCoverageError
from flightopt.units import FT
from flightopt.weather.interp import interp_point, locate


@dataclass(frozen=True, eq=False)
class ADM:
    d0: np.ndarray          # (n_nodes, n_levels, n_intervals, 3)
    dm: np.ndarray          # same shape, per second
    t_start: np.ndarray     # (n_intervals,) s since epoch
    t_lo: float             # covered time range (+-inf for a single-time forecast)
    t_hi: float
    levels_pa: np.ndarray   # (n_levels,)
    node_lat: np.ndarray    # (n_nodes,)
    node_lon: np.ndarray

    @property
    def nbytes(self) -> int:
        return int(self.d0.nbytes + self.dm.nbytes)

    @property
    def kernel_args(self):
        """(dd, t_edges, t_lo, t_hi) for :func:`adm_point`: dd (node, level,
        interval, 6) interleaves D0 (T, U, V) and Dm (T, U, V) so one lookup
        reads one cache line; t_edges = interval starts followed by the end of
        the last interval."""
        dd = self.__dict__.get("_dd")
        if dd is None:
            dd = np.ascontiguousarray(np.concatenate([self.d0, self.dm], axis=-1))
            object.__setattr__(self, "_dd", dd)
        return (dd, np.append(self.t_start, self.t_hi), self.t_lo, self.t_hi)

    def lookup(self, node, level, t):
        """T [K], U, V [m/s] at node index(es), level index(es) and time(s) [s since epoch]."""
        node, level, t = np.broadcast_arrays(np.asarray(node), np.asarray(level),
                                             np.asarray(t, dtype=np.float64))
        bad = ~((t >= self.t_lo) & (t <= self.t_hi))
        if np.any(bad):
            fmt = lambda s: str(np.datetime64(int(s), "s")) + "Z"  # noqa: E731
            raise WeatherCoverageError("time", fmt(t[bad].flat[0]), (fmt(self.t_lo), fmt(self.t_hi)), "",
                                       int(bad.sum()), int(t.size))
        m = np.clip(np.searchsorted(self.t_start, t, side="right") - 1, 0, self.t_start.size - 1)
        dt = (t - self.t_start[m])[..., None]
        out = self.d0[node, level, m] + self.dm[node, level, m] * dt
        return out[..., 0], out[..., 1], out[..., 2]


def _intervals(wx, t_window):
    """Global indices of the forecast intervals covering t_window, and the covered range."""
    ts = wx.time_s
    if ts.size == 1:
        return np.array([0]), np.array([ts[0]]), -np.inf, np.inf
    ta, tb = (float(x) for x in t_window)
    wx.check_coverage(np.array([wx.lat[0]]), np.array([wx.lon_axis[0]]), np.array([wx.levels_pa[0]]),
                      np.array([ta, tb]))
    m0 = int(np.clip(np.searchsorted(ts, ta, side="right") - 1, 0, ts.size - 2))
    m1 = int(np.clip(np.searchsorted(ts, tb, side="left") - 1, m0, ts.size - 2))
    idx = np.arange(m0, m1 + 1)
    return idx, ts[idx], float(ts[m0]), float(ts[m1 + 1])


def _check_space(wx, lat, lon, levels_pa):
    wx.check_coverage(np.repeat(lat, levels_pa.size), np.repeat(lon, levels_pa.size),
                      np.tile(levels_pa, lat.size), wx.time_s[0])


def levels_from_alt_ft(alt_ft) -> np.ndarray:
    """ISA pressures [Pa] of pressure altitudes [ft]."""
    return np.atleast_1d(atmosphere.pressure(np.asarray(alt_ft, dtype=np.float64) * FT))


def build(wx, lat, lon, levels_pa, t_window=None, *, direct: bool = True) -> ADM:
    """ADM for nodes (lat, lon) [deg], levels [Pa] and the time window (t0, t1)
    [s since epoch] of the flight (ignored for a single-time forecast), by the
    direct multilinear formulas (default) or via two 4D interpolations per
    interval (``direct=False``, the cross-check). Raises WeatherCoverageError
    if any node, level or time is not covered."""
    lat, lon, levels_pa = (np.ascontiguousarray(np.atleast_1d(x), dtype=np.float64) for x in (lat, lon, levels_pa))
    _check_space(wx, lat, lon, levels_pa)
    idx, t_start, lo, hi = _intervals(wx, t_window if t_window is not None else (wx.time_s[0], wx.time_s[-1]))
    kernel = _build_direct if direct else _build_4d
    d0, dm = kernel(*wx.kernel_args, lat, lon, levels_pa, idx)
    return ADM(d0=d0, dm=dm, t_start=t_start, t_lo=lo, t_hi=hi, levels_pa=levels_pa, node_lat=lat, node_lon=lon)


def build_via_4d(wx, lat, lon, levels_pa, t_window=None) -> ADM:
    """ADM from two 4D interpolations per interval (cross-check of :func:`build`)."""
    return build(wx, lat, lon, levels_pa, t_window, direct=False)


def build_for_grid(wx, grid, alt_ft, t_window=None, direct: bool = True) -> ADM:
    """ADM of every usable node of a routing grid (rows in ``grid.node_id`` order)."""
    la, lo = grid.node_latlon()
    return build(wx, la, lo, levels_from_alt_ft(alt_ft), t_window, direct=direct)


# ---------------------------------------------------------------- kernels
@njit(cache=True, error_model='numpy')
def _build_direct(data, t_ax, p_ax, lat_ax, lon_ax, lat, lon, levels, idx):
    n, nl, ni = lat.size, levels.size, idx.size
    d0 = np.empty((n, nl, ni, 3))
    dm = np.empty((n, nl, ni, 3))
    nt = t_ax.size
    c = np.empty(16)
    inv_w = np.empty(16)     # 1 / prod of the cell widths of the axes in S
    dprod = np.empty(8)      # prod of the node's offsets of the axes in S (spatial S only)
    w = np.empty(4)
    d = np.empty(3)
    for k in range(n):
        x = lon_ax[0] + (lon[k] - lon_ax[0]) % 360.0
        iy, _ = locate(lat_ax, lat[k])
        ix, _ = locate(lon_ax, x)
        d[0] = lat[k] - lat_ax[iy]
        d[1] = x - lon_ax[ix]
        w[0] = lat_ax[iy + 1] - lat_ax[iy]
        w[1] = lon_ax[ix + 1] - lon_ax[ix]
        for lv in range(nl):
            ip, _ = locate(p_ax, levels[lv])
            ip1 = ip + 1 if p_ax.size > 1 else ip
            d[2] = levels[lv] - p_ax[ip]
            w[2] = p_ax[ip1] - p_ax[ip] if p_ax.size > 1 else 1.0
            for s in range(8):
                prod = 1.0
                for b in range(3):
                    if s >> b & 1:
                        prod *= d[b]
                dprod[s] = prod
            for mi in range(ni):
                m = idx[mi]
                m1 = m + 1 if nt > 1 else m
                w[3] = t_ax[m1] - t_ax[m] if nt > 1 else 1.0
                for s in range(16):
                    prod = 1.0
                    for b in range(4):
                        if s >> b & 1:
                            prod *= w[b]
                    inv_w[s] = 1.0 / prod
                for v in range(3):
                    # corner values v_T: bit0 lat, bit1 lon, bit2 p, bit3 t
                    for s in range(16):
                        c[s] = data[m1 if s & 8 else m, ip1 if s & 4 else ip,
                                    iy + (s & 1), ix + (s >> 1 & 1), v]
                    # inclusion-exclusion sum_{T in S} (-1)^{|S|-|T|} v_T, one axis at a time
                    for b in range(4):
                        bit = 1 << b
                        for s in range(16):
                            if s & bit:
                                c[s] -= c[s ^ bit]
                    a0 = 0.0
                    a1 = 0.0
                    for s in range(8):
                        a0 += c[s] * inv_w[s] * dprod[s]
                        a1 += c[s | 8] * inv_w[s | 8] * dprod[s]
                    d0[k, lv, mi, v] = a0
                    dm[k, lv, mi, v] = a1
    return d0, dm


@njit(cache=True, error_model='numpy')
def _build_4d(data, t_ax, p_ax, lat_ax, lon_ax, lat, lon, levels, idx):
    n, nl, ni = lat.size, levels.size, idx.size
    d0 = np.empty((n, nl, ni, 3))
    dm = np.empty((n, nl, ni, 3))
    nt = t_ax.size
    for k in range(n):
        for lv in range(nl):
            for mi in range(ni):
                m = idx[mi]
                a = interp_point(data, t_ax, p_ax, lat_ax, lon_ax, lat[k], lon[k], levels[lv], t_ax[m])
                d0[k, lv, mi, 0] = a[0]
                d0[k, lv, mi, 1] = a[1]
                d0[k, lv, mi, 2] = a[2]
                if nt > 1:
                    dt = t_ax[m + 1] - t_ax[m]
                    b = interp_point(data, t_ax, p_ax, lat_ax, lon_ax, lat[k], lon[k], levels[lv], t_ax[m + 1])
                    dm[k, lv, mi, 0] = (b[0] - a[0]) / dt
                    dm[k, lv, mi, 1] = (b[1] - a[1]) / dt
                    dm[k, lv, mi, 2] = (b[2] - a[2]) / dt
                else:
                    dm[k, lv, mi, 0] = 0.0
                    dm[k, lv, mi, 1] = 0.0
                    dm[k, lv, mi, 2] = 0.0
    return d0, dm


@njit(cache=True, nogil=True, error_model='numpy', _nrt=False)
def adm_point(dd, t_edges, t_lo, t_hi, node, level, t):
    """T, U, V at (node, level, t) from the ADM: one interval search and a
    multiply-add per variable; NaNs outside the covered time range."""
    if t < t_lo or t > t_hi:
        return np.nan, np.nan, np.nan
    lo = 0                                   # a handful of intervals: a scan beats a division
    while lo < t_edges.size - 2 and t_edges[lo + 1] <= t:
        lo += 1
    dt = t - t_edges[lo]
    return (dd[node, level, lo, 0] + dd[node, level, lo, 3] * dt, dd[node, level, lo, 1] + dd[node, level, lo, 4] * dt,
            dd[node, level, lo, 2] + dd[node, level, lo, 5] * dt)


@njit(cache=True, nogil=True, error_model='numpy')
def adm_many(dd, t_edges, t_lo, t_hi, node, level, t, out):
    """Compiled loop of :func:`adm_point` over 1-D arrays into out (3, N)."""
    for k in range(node.size):
        a, b, c = adm_point(dd, t_edges, t_lo, t_hi, node[k], level[k], t[k])
        out[0, k] = a
        out[1, k] = b
        out[2, k] = c
    return out
