"""Geodesics on the WGS84 ellipsoid (Karney's algorithm, via pyproj.Geod) or on
a sphere of radius 3,440.1 NM; all vectorised over numpy arrays.

Angles in degrees (azimuths clockwise from true north), distances in metres.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from pyproj import Geod

from flightopt.units import NM

R_EARTH_NM = 3440.1
R_EARTH = R_EARTH_NM * NM        # m, radius of the sphere model and of the (R + h) / R correction
EARTHS = ("wgs84", "sphere")


@lru_cache(maxsize=4)
def geod(earth: str = "wgs84") -> Geod:
    """The pyproj geodesic solver for ``earth`` ('wgs84' or 'sphere')."""
    if earth == "wgs84":
        return Geod(ellps="WGS84")
    if earth == "sphere":
        return Geod(a=R_EARTH, b=R_EARTH)
    raise ValueError(f"earth must be one of {EARTHS}, not {earth!r}")


def inverse(lat1, lon1, lat2, lon2, earth: str = "wgs84"):
    """Distance [m], azimuth at point 1 and azimuth at point 2 (direction of
    travel, deg) of the geodesics from (lat1, lon1) to (lat2, lon2)."""
    a = np.broadcast_arrays(*(np.asarray(x, dtype=np.float64) for x in (lon1, lat1, lon2, lat2)))
    az12, az21, dist = geod(earth).inv(*a)
    az2 = np.mod(np.asarray(az21) + 180.0 + 180.0, 360.0) - 180.0
    return np.asarray(dist), np.asarray(az12), az2


def direct(lat, lon, azimuth, dist, earth: str = "wgs84"):
    """End point (lat, lon) and arrival azimuth [deg] after ``dist`` [m] along
    the geodesic leaving (lat, lon) at ``azimuth`` [deg]."""
    a = np.broadcast_arrays(*(np.asarray(x, dtype=np.float64) for x in (lon, lat, azimuth, dist)))
    lon2, lat2, az21 = geod(earth).fwd(*a)
    az2 = np.mod(np.asarray(az21) + 180.0 + 180.0, 360.0) - 180.0
    return np.asarray(lat2), np.asarray(lon2), az2


def altitude_factor(h):
    """Distance flown at geometric altitude h [m] per unit of sea-level distance: (R + h) / R."""
    return (R_EARTH + np.asarray(h, dtype=np.float64)) / R_EARTH


def unwrap_lon(lon):
    """Longitudes made continuous along the last axis (no 360 deg jumps)."""
    return np.unwrap(np.asarray(lon, dtype=np.float64), period=360.0)


def waypoint_code(lat: float, lon: float) -> str:
    """ICAO-style lat/lon waypoint, degrees and minutes: 5130N00101W."""
    la = round(abs(lat) * 60.0)
    lo = round(abs(((lon + 180.0) % 360.0) - 180.0) * 60.0)
    return (f"{la // 60:02d}{la % 60:02d}{'N' if lat >= 0 else 'S'}"
            f"{lo // 60:03d}{lo % 60:02d}{'E' if ((lon + 180.0) % 360.0) - 180.0 >= 0 else 'W'}")


# ---------------------------------------------------------------- GeoJSON geometry (RFC 7946)
def _split_antimeridian(coords: list[list[float]]) -> list[list[list[float]]]:
    """Continuous-longitude points as parts with longitudes in [-180, 180],
    split where the line crosses the antimeridian (the crossing point
    interpolated and put at the end of one part and the start of the next)."""
    parts = [[]]
    for k, c in enumerate(coords):
        if k:
            a, b = coords[k - 1], c
            wa, wb = math.floor((a[0] + 180.0) / 360.0), math.floor((b[0] + 180.0) / 360.0)
            if wa != wb:
                edge = 360.0 * max(wa, wb) - 180.0           # the crossed meridian, continuous
                f = (edge - a[0]) / (b[0] - a[0])
                mid = [a[q] + f * (b[q] - a[q]) for q in range(len(a))]
                s = 1.0 if b[0] > a[0] else -1.0
                parts[-1].append(_norm([edge] + mid[1:], 180.0 * s))
                parts.append([_norm([edge] + mid[1:], -180.0 * s)])
        parts[-1].append(_norm(c))
    return [p for p in parts if len(p) >= 2]


def _norm(c: list[float], lon: float | None = None) -> list[float]:
    """A point [lon, lat(, alt)] for GeoJSON: longitude in [-180, 180] (or
    ``lon`` as given, for a crossing point), lon/lat to 6 decimals, altitude
    [m] to 0.1."""
    if lon is None:
        lon = ((c[0] + 180.0) % 360.0) - 180.0
        if lon == -180.0 and c[0] > 0:
            lon = 180.0
    out = [round(float(lon), 6), round(float(c[1]), 6)]
    return out + [round(float(c[2]), 1)] if len(c) > 2 else out


def line_geometry(lat, lon, alt_m=None) -> dict:
    """An RFC 7946 LineString (or MultiLineString across the antimeridian) of
    points (deg; altitude [m] as the third coordinate when given)."""
    lon_c = np.unwrap(np.asarray(lon, dtype=float), period=360.0)
    pts = [[float(x), float(y)] + ([float(z)] if alt_m is not None else [])
           for x, y, z in zip(lon_c, lat, alt_m if alt_m is not None else np.zeros(len(lon_c)))]
    parts = _split_antimeridian(pts)
    if len(parts) == 1:
        return {"type": "LineString", "coordinates": parts[0]}
    return {"type": "MultiLineString", "coordinates": parts}
