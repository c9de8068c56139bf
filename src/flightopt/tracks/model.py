"""The recorded-track type and the thresholds of its cleaning and analysis."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from flightopt import geo
from flightopt.units import utc_iso


GAP_S = 600.0                 # gaps longer than this are reported
MAX_GS_KT = 750.0             # a position implying more is an outlier
MAX_TURN_DEG_S = 6.0          # twice the standard rate turn (3 deg/s)
AIRBORNE_FT = 1000.0          # above this the aircraft is in flight
LEVEL_TOL_FT = 150.0          # a level flight segment stays within this of its level
LEVEL_MIN_S = 300.0           # and lasts at least this long
CUT_FT = 10000.0              # the studied segment starts and ends at 10,000 ft


@dataclass(frozen=True, eq=False)
class Track:
    """A recorded track. Arrays of one value per point."""

    time_s: np.ndarray
    lat: np.ndarray
    lon: np.ndarray
    alt_ft: np.ndarray
    gs_kt: np.ndarray              # NaN where not recorded
    heading: np.ndarray            # NaN where not recorded
    estimated: np.ndarray          # bool: altitude filled in by cleaning
    meta: dict = field(default_factory=dict)
    report: tuple = ()             # cleaning report: dicts with rule, count, action, why

    @property
    def n(self) -> int:
        return int(self.time_s.size)

    def take(self, keep) -> "Track":
        keep = np.asarray(keep)
        return replace(self, time_s=self.time_s[keep], lat=self.lat[keep], lon=self.lon[keep],
                       alt_ft=self.alt_ft[keep], gs_kt=self.gs_kt[keep], heading=self.heading[keep],
                       estimated=self.estimated[keep])

    def along_track_m(self) -> np.ndarray:
        """Cumulative geodesic distance [m] from the first point."""
        d, _, _ = geo.inverse(self.lat[:-1], self.lon[:-1], self.lat[1:], self.lon[1:])
        return np.concatenate([[0.0], np.cumsum(d)])

    def to_csv(self, path) -> None:
        """Write the flightopt CSV format (time ISO UTC, lat, lon, alt_ft, gs_kt, heading)."""
        with open(path, "w") as fh:
            fh.write("time,lat,lon,alt_ft,gs_kt,heading\n")
            for k in range(self.n):
                fh.write(f"{_iso(self.time_s[k])},{self.lat[k]:.6f},{self.lon[k]:.6f},{self.alt_ft[k]:.0f},"
                         f"{_num(self.gs_kt[k])},{_num(self.heading[k])}\n")


def _num(x) -> str:
    return "" if not np.isfinite(x) else f"{x:g}"


def _iso(t: float) -> str:
    return utc_iso(t)
