"""Lat-lon geometry of a forecast file and the part of it that is kept.

Latitudes are made ascending. Longitudes are made continuous and ascending;
a global grid (n * step == 360 deg) is *periodic* and gets one wrap-around
column (lon0 + 360) so that interpolation across the seam needs no special
case. An area ``bbox = (lat_min, lon_min, lat_max, lon_max)`` [deg] keeps the
cells that cover it; ``lon_max < lon_min`` means the area crosses the seam at
which longitudes are counted (e.g. (30, 170, 60, -170) crosses 180 deg).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flightopt.errors import WeatherCoverageError, WeatherError

_EPS = 1e-9


@dataclass(frozen=True)
class Geometry:
    """Lat/lon axes as stored in a file (deg)."""

    lats: np.ndarray
    lons: np.ndarray
    lat_flip: bool = False
    lon_flip: bool = False

    def same_as(self, other: "Geometry") -> bool:
        return (self.lats.shape == other.lats.shape and self.lons.shape == other.lons.shape
                and np.allclose(self.lats, other.lats, atol=1e-9)
                and np.allclose(np.mod(self.lons, 360.0), np.mod(other.lons, 360.0), atol=1e-9))


@dataclass(frozen=True)
class Selection:
    """Indices into a file's axes, and the kept axes (ascending, continuous)."""

    lat_idx: np.ndarray
    lon_idx: np.ndarray
    lats: np.ndarray
    lons: np.ndarray
    periodic: bool

    def apply(self, grid2d: np.ndarray) -> np.ndarray:
        """Cut a (lat, lon) field of the file to the kept area, in kept order."""
        return np.ascontiguousarray(grid2d[np.ix_(self.lat_idx, self.lon_idx)])

    def same_as(self, other: "Selection") -> bool:
        return (self.lats.shape == other.lats.shape and self.lons.shape == other.lons.shape
                and np.allclose(self.lats, other.lats, atol=1e-9)
                and np.allclose(self.lons, other.lons, atol=1e-9))


def _uniform_step(x: np.ndarray):
    if x.size < 2:
        return None
    d = np.diff(x)
    if np.allclose(d, d[0], rtol=0, atol=1e-6):
        return float(d[0])
    return None


def select(geom: Geometry, bbox, path: str = "") -> Selection:
    """Choose the rows/columns of ``geom`` covering ``bbox`` (None: everything)."""
    lat_order = np.argsort(geom.lats, kind="stable")
    lat_sorted = geom.lats[lat_order]
    lon_order = np.argsort(geom.lons, kind="stable")
    lon_sorted = geom.lons[lon_order]
    n = lon_sorted.size
    step = _uniform_step(lon_sorted)
    periodic = False
    if step is not None and step > 0:
        if abs(n * step - 360.0) < 1e-6:
            periodic = True
        elif abs((n - 1) * step - 360.0) < 1e-6:      # first column repeated at +360
            periodic = True
            lon_order, lon_sorted, n = lon_order[:-1], lon_sorted[:-1], n - 1
    if np.any(np.diff(lat_sorted) <= 0) or np.any(np.diff(lon_sorted) <= 0):
        raise WeatherError(f"{path}: latitude or longitude values repeat; need a regular lat-lon grid")

    if bbox is None:
        lat_idx = lat_order
        if periodic:
            ks = np.arange(n + 1)
        else:
            ks = np.arange(n)
    else:
        lat_min, lon_min, lat_max, lon_max = (float(b) for b in bbox)
        if not (-90.0 <= lat_min < lat_max <= 90.0):
            raise WeatherError(f"bbox latitudes ({lat_min}, {lat_max}) must satisfy -90 <= lat_min < lat_max <= 90")
        if lat_max < lat_sorted[0] or lat_min > lat_sorted[-1]:
            raise WeatherCoverageError("latitude", f"{lat_min:g}..{lat_max:g}",
                                       (f"{lat_sorted[0]:g}", f"{lat_sorted[-1]:g}"), "deg")
        i0 = max(int(np.searchsorted(lat_sorted, lat_min, side="right")) - 1, 0)
        i1 = min(int(np.searchsorted(lat_sorted, lat_max, side="left")), lat_sorted.size - 1)
        lat_idx = lat_order[i0:i1 + 1]
        while lon_max <= lon_min:
            lon_max += 360.0
        width = lon_max - lon_min
        lon0 = lon_sorted[0]
        start = lon0 + (lon_min - lon0) % 360.0
        end = start + width
        if periodic:
            if width >= 360.0 - step:
                ks = np.arange(n + 1)
            else:
                k0 = int(np.floor((start - lon0) / step + _EPS))
                k1 = int(np.ceil((end - lon0) / step - _EPS))
                ks = np.arange(k0, k1 + 1)
        else:
            if start > lon_sorted[-1]:          # the area starts west of the grid: look one turn back
                start, end = start - 360.0, end - 360.0
            if end < lon0:
                west = (lon0 + 180.0) % 360.0 - 180.0
                raise WeatherCoverageError("longitude", f"{(lon_min + 180) % 360 - 180:g}..{(lon_max + 180) % 360 - 180:g}",
                                           (f"{west:g}", f"{west + lon_sorted[-1] - lon0:g}"), "deg")
            j0 = max(int(np.searchsorted(lon_sorted, start, side="right")) - 1, 0)
            j1 = min(int(np.searchsorted(lon_sorted, end, side="left")), n - 1)
            ks = np.arange(j0, j1 + 1)
        periodic = periodic and ks.size == n + 1
    lon_idx = lon_order[ks % n]
    lons = lon_sorted[ks % n] + 360.0 * (ks // n)
    return Selection(lat_idx=np.asarray(lat_idx), lon_idx=np.asarray(lon_idx),
                     lats=geom.lats[lat_idx], lons=lons, periodic=periodic)
