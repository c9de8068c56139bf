"""Geodesics on the WGS84 ellipsoid (Karney's algorithm, via pyproj.Geod) or on
a sphere of radius 3,440.1 NM; all vectorised over numpy arrays.

Angles in degrees (azimuths clockwise from true north), distances in metres.
"""

from __future__ import annotations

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
