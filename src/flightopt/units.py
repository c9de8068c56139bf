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


G0 = 9.80665                # m/s^2, standard gravity
R_EARTH_MEAN = 3440.1 * NM  # m, the mean Earth radius the simulator's altitude factor (R + h) / R uses
KT_4DP = 0.514444           # m/s per knot rounded to 6 digits: the engine's descent CAS and the
                            # aircraft point table use it (kept so that published numbers do not move)


def utc_iso(epoch_s: float) -> str:
    """Epoch seconds -> '2011-01-15T12:00:00Z' (UTC, whole seconds)."""
    import datetime as _dt

    return _dt.datetime.fromtimestamp(float(epoch_s), _dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
