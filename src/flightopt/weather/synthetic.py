"""Write small GRIB2 forecasts with ecCodes from analytic fields.

Used by the tests (the time axis is tested on real GRIB files) and by the
ADM benchmark. Values are stored as IEEE 64-bit floats, so what is read
back is exactly what the function produced.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

_SHORT = {"T": "t", "U": "u", "V": "v"}


def write_grib2(path: str, times: Sequence, levels_hpa: Sequence[float], lats: np.ndarray,
                lons: np.ndarray, field: Callable, *, variables=("T", "U", "V"),
                run_time=None) -> str:
    """Write one GRIB2 message per (time, level, variable).

    ``field(var, t_s, p_pa, lat2d, lon2d) -> 2-D array`` gives the values
    (var in "T", "U", "V"; t_s seconds since epoch; lat2d/lon2d in deg, shaped
    (len(lats), len(lons))). ``lats`` must be evenly spaced (either order),
    ``lons`` evenly spaced ascending. ``times`` are valid times
    (datetime64 or ISO strings); they are encoded as steps in whole hours
    from ``run_time`` (default: the first time).
    """
    import eccodes as ec

    times = [np.datetime64(t, "s") for t in times]
    run = np.datetime64(run_time, "s") if run_time is not None else times[0]
    lats = np.asarray(lats, dtype=float)
    lons = np.asarray(lons, dtype=float)
    lon2d, lat2d = np.meshgrid(lons, lats)
    run_date = int(str(run)[:10].replace("-", ""))
    run_hhmm = int(str(run)[11:13]) * 100 + int(str(run)[14:16])
    with open(path, "wb") as fo:
        for t in times:
            step_s = int((t - run).astype(np.int64))
            if step_s % 3600:
                raise ValueError("valid times must be whole hours after run_time")
            t_s = float(t.astype(np.int64))
            for lev in levels_hpa:
                for var in variables:
                    vals = np.asarray(field(var, t_s, float(lev) * 100.0, lat2d, lon2d), dtype=float)
                    h = ec.codes_grib_new_from_samples("regular_ll_pl_grib2")
                    try:
                        for k, v in (("Ni", lons.size), ("Nj", lats.size),
                                     ("latitudeOfFirstGridPointInDegrees", float(lats[0])),
                                     ("latitudeOfLastGridPointInDegrees", float(lats[-1])),
                                     ("longitudeOfFirstGridPointInDegrees", float(lons[0] % 360.0)),
                                     ("longitudeOfLastGridPointInDegrees", float(lons[-1] % 360.0)),
                                     ("iDirectionIncrementInDegrees", abs(float(lons[1] - lons[0]))),
                                     ("jDirectionIncrementInDegrees", abs(float(lats[1] - lats[0]))),
                                     ("jScansPositively", int(lats[-1] > lats[0])),
                                     ("dataDate", run_date), ("dataTime", run_hhmm),
                                     ("typeOfLevel", "isobaricInhPa"), ("level", int(lev)),
                                     ("shortName", _SHORT[var]),
                                     ("stepUnits", "h"), ("forecastTime", step_s // 3600)):
                            ec.codes_set(h, k, v)
                        ec.codes_set(h, "packingType", "grid_ieee")
                        ec.codes_set(h, "precision", 2)
                        ec.codes_set_values(h, vals.ravel())
                        ec.codes_write(h, fo)
                    finally:
                        ec.codes_release(h)
    return path


def moving_jet(t0_s: float, lat0: float = 45.0, drift_deg_per_h: float = 0.5):
    """An analytic forecast field (for ``write_grib2``) that changes with time:
    a westerly jet centred at ``lat0`` drifting north at ``drift_deg_per_h``,
    temperature falling with latitude and height, a wavy meridional wind."""

    def field(var, t_s, p_pa, lat, lon):
        h = (t_s - t0_s) / 3600.0
        jet = np.exp(-((lat - lat0 - drift_deg_per_h * h) / 8.0) ** 2)
        if var == "T":
            return (220.0 + 0.3 * (60.0 - lat) + 2e-4 * (p_pa - 25000.0) + 0.2 * h
                    + 3.0 * np.sin(np.radians(3 * lon)))
        if var == "U":
            return 10.0 + 60.0 * jet * (1.0 + 1e-5 * (p_pa - 30000.0)) + 0.5 * h
        return 5.0 * np.cos(np.radians(2 * lon + 10 * h)) - 2e-5 * p_pa

    return field
