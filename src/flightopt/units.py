"""Aviation units <-> SI. Multiply an aviation value by the constant to get SI.

>>> 35000 * FT      # m
10668.0
"""

from __future__ import annotations

FT = 0.3048                 # m per foot
KT = 1852.0 / 3600.0        # m/s per knot
NM = 1852.0                 # m per nautical mile
FPM = FT / 60.0             # m/s per ft/min
HPA = 100.0                 # Pa per hPa
MINUTE = 60.0               # s
HOUR = 3600.0               # s


def fl_to_m(fl):
    """Flight level (hundreds of ft) -> pressure altitude in m."""
    return fl * 100.0 * FT


def m_to_fl(alt_m):
    """Pressure altitude in m -> flight level (hundreds of ft)."""
    return alt_m / (100.0 * FT)


def hours_minutes(seconds: float) -> str:
    """A duration for people: '6 h 58.5 min'."""
    s = float(seconds)
    return f"{int(s // 3600)} h {s % 3600 / 60:04.1f} min"
