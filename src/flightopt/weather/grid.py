"""The validated forecast object, :class:`WeatherGrid`, and :func:`load`."""

from __future__ import annotations

import datetime as _dt
import os
from dataclasses import dataclass
from importlib import resources
from typing import TYPE_CHECKING

import numpy as np

from flightopt.errors import WeatherCoverageError, WeatherError
from flightopt.weather import gribio
from flightopt.weather.interp import interp_numpy, reduce_lon

if TYPE_CHECKING:
    import numpy.typing as npt
    import xarray as xr

EMBEDDED_NAME = "gfs_2011011512_uvt_100-750hPa_2p5deg.grib2"


def embedded_forecast_path() -> str:
    """Path of the embedded real GFS forecast (valid 2011-01-15 12 UTC, 100-750 hPa)."""
    return str(resources.files("flightopt") / "data" / EMBEDDED_NAME)


def to_epoch_s(time: object) -> np.ndarray | float:
    """Seconds since 1970-01-01T00:00Z of a time: float(s), numpy datetime64,
    ``datetime`` (naive = UTC) or ISO-8601 string(s)."""
    if isinstance(time, (float, int, np.floating, np.integer)):
        return float(time)
    if isinstance(time, _dt.datetime):
        if time.tzinfo is not None:
            time = time.astimezone(_dt.timezone.utc).replace(tzinfo=None)
        time = np.datetime64(time)
    if isinstance(time, str):
        s = time[:-1] if time.endswith("Z") else time
        try:
            time = np.datetime64(s)
        except ValueError:
            raise WeatherError(f"time {time!r} is not an ISO-8601 UTC time (e.g. 2011-01-15T12:00Z)") from None
    arr = np.asarray(time)
    if np.issubdtype(arr.dtype, np.datetime64):
        out = arr.astype("datetime64[ns]").astype(np.int64) / 1e9
        return float(out) if out.ndim == 0 else out
    if arr.dtype.kind in "US":
        return to_epoch_s(np.array([np.datetime64(str(x).rstrip("Z")) for x in arr.ravel()]).reshape(arr.shape))
    return arr.astype(np.float64)


@dataclass(frozen=True, eq=False)
class WeatherGrid:
    """A forecast normalised for interpolation.

    Attributes
    ----------
    data : (3, nt, nlev, nlat, nlon) float64, variables T [K], U, V [m/s]
    times : (nt,) datetime64[s] valid times (UTC); ``time_s`` the same in s since epoch
    levels_pa : (nlev,) ascending isobaric levels [Pa]
    lat : (nlat,) ascending latitudes [deg]
    lon_axis : (nlon,) ascending continuous longitudes [deg]; on a periodic
        (global) grid the last column repeats the first at +360 deg
    periodic : bool, the grid wraps around the globe
    sources : tuple of file paths read
    """

    data: np.ndarray
    times: np.ndarray
    levels_pa: np.ndarray
    lat: np.ndarray
    lon_axis: np.ndarray
    periodic: bool
    sources: tuple

    variables = ("T", "U", "V")

    def __post_init__(self):
        # one copy in memory, interleaved for the compiled kernels; ``data`` is a view of it
        il = np.ascontiguousarray(np.moveaxis(np.asarray(self.data, dtype=np.float64), 0, -1))
        object.__setattr__(self, "_interleaved", il)
        object.__setattr__(self, "data", np.moveaxis(il, -1, 0))

    @property
    def time_s(self) -> np.ndarray:
        return self.times.astype("datetime64[s]").astype(np.int64).astype(np.float64)

    @property
    def lon(self) -> np.ndarray:
        """Distinct longitudes [deg] (without the wrap-around column)."""
        return self.lon_axis[:-1] if self.periodic else self.lon_axis

    @property
    def kernel_args(self) -> tuple:
        """(data (nt, nlev, nlat, nlon, 3), time_s, levels_pa, lat, lon_axis) for
        the compiled kernels."""
        return (self._interleaved, self.time_s, self.levels_pa, self.lat, self.lon_axis)

    # ------------------------------------------------------------ coverage
    def check_coverage(self, lat: npt.ArrayLike, lon: npt.ArrayLike, pressure_pa: npt.ArrayLike, time_s: npt.ArrayLike) -> None:
        """Raise :class:`WeatherCoverageError` naming the first axis a point leaves."""
        total = int(np.size(lat))
        lat = np.asarray(lat, dtype=np.float64)
        checks = [("latitude", lat, self.lat[0], self.lat[-1], "deg", 1.0)]
        if not self.periodic:
            lon_r = reduce_lon(lon, self.lon_axis[0])
            lo = (self.lon_axis[0] + 180.0) % 360.0 - 180.0     # shown in -180..180
            checks.append(("longitude", lon_r - self.lon_axis[0] + lo, lo,
                           lo + self.lon_axis[-1] - self.lon_axis[0], "deg", 1.0))
        checks.append(("pressure", np.asarray(pressure_pa, dtype=np.float64),
                       self.levels_pa[0], self.levels_pa[-1], "hPa", 0.01))
        if self.times.size > 1:
            checks.append(("time", np.asarray(time_s, dtype=np.float64),
                           self.time_s[0], self.time_s[-1], "UTC", None))
        for axis, x, lo, hi, unit, scale in checks:
            bad = ~((x >= lo) & (x <= hi))      # NaN counts as outside
            if np.any(bad):
                first = np.broadcast_to(x, bad.shape)[bad].flat[0]
                if axis == "longitude":
                    first = float(np.broadcast_to(np.asarray(lon, dtype=float), bad.shape)[bad].flat[0])
                if scale is None:
                    fmt = lambda s: str(np.datetime64(int(s), "s")) + "Z"  # noqa: E731
                    val, cov = fmt(first), (fmt(lo), fmt(hi))
                    unit = ""
                else:
                    val, cov = _g(first * scale), (_g(lo * scale), _g(hi * scale))
                raise WeatherCoverageError(axis, val, cov, unit, int(bad.sum()), total)

    # ------------------------------------------------------------ interpolation
    def interp(self, lat: npt.ArrayLike, lon: npt.ArrayLike, pressure_pa: npt.ArrayLike,
               time: object) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """T [K], U [m/s east], V [m/s north] at points (numpy, vectorised).

        ``lat``, ``lon`` [deg], ``pressure_pa`` [Pa] and ``time`` (s since epoch,
        datetime64, datetime or ISO string) broadcast together. Exact 4D
        multilinear interpolation; a point outside the covered latitude,
        longitude, pressure or (for multi-time forecasts) time range raises
        :class:`WeatherCoverageError` — nothing is extrapolated.
        """
        t = to_epoch_s(time)
        self.check_coverage(lat, lon, pressure_pa, t)
        out = interp_numpy(self.data, *self.kernel_args[1:], lat, lon, pressure_pa, t)
        return out[0], out[1], out[2]

    # ------------------------------------------------------------ description
    def info(self) -> dict:
        """Summary: variables, levels_hpa, lat/lon (min, max, step), times (ISO UTC)."""
        lon = self.lon
        return {
            "sources": [os.path.basename(s) for s in self.sources],
            "variables": list(self.variables),
            "levels_hpa": [_g(p / 100.0) for p in self.levels_pa[::-1]],
            "lat": [_g(self.lat[0]), _g(self.lat[-1]), _step(self.lat)],
            "lon": [_g(lon[0]), _g(lon[-1]), _step(lon)],
            "periodic": bool(self.periodic),
            "times": [str(t) + "Z" for t in self.times.astype("datetime64[s]")],
            "shape": list(self.data.shape),
            "bytes": int(self.data.nbytes),
        }

    def to_xarray(self) -> xr.Dataset:
        """An xarray Dataset (t, u, v on valid_time, isobaricInhPa, latitude, longitude)."""
        import xarray as xr

        dims = ("valid_time", "isobaricInhPa", "latitude", "longitude")
        n = self.lon.size
        coords = {"valid_time": self.times.astype("datetime64[ns]"),
                  "isobaricInhPa": ("isobaricInhPa", self.levels_pa / 100.0, {"units": "hPa"}),
                  "latitude": self.lat, "longitude": self.lon}
        attrs = {"T": ("t", "K"), "U": ("u", "m s**-1"), "V": ("v", "m s**-1")}
        ds = xr.Dataset({attrs[v][0]: (dims, self.data[k][..., :n], {"units": attrs[v][1]})
                         for k, v in enumerate(self.variables)}, coords=coords)
        return ds


def _g(x) -> float:
    return float(f"{float(x):.6g}")


def _step(x):
    if x.size < 2:
        return None
    d = np.diff(x)
    return _g(d[0]) if np.allclose(d, d[0], atol=1e-6) else None


def members(paths) -> list[int]:
    """The ensemble members common to ``paths`` (None: the embedded forecast,
    which is not an ensemble: []); files of different members are refused."""
    from flightopt.weather import gribio

    if paths is None:
        return []
    paths = [os.fspath(p) for p in ([paths] if isinstance(paths, (str, os.PathLike)) else paths)]
    sets = [gribio.members(p) for p in paths]
    if any(m != sets[0] for m in sets[1:]):
        raise WeatherError(f"{paths[0]} and the other forecast files hold different ensemble members")
    return sets[0]


def load(paths: str | os.PathLike | list | None = None, *, bbox: tuple[float, float, float, float] | None = None,
         levels_hpa: list[float] | None = None, time_window: tuple | None = None,
         member: int | None = None, pressure_range: tuple | None = None) -> WeatherGrid:
    """Read one or several forecast files into one :class:`WeatherGrid`.

    Parameters
    ----------
    paths : path or list of paths (GRIB1/2, NetCDF, zarr); None = the embedded
        GFS forecast. Files with different valid times stack along time.
    bbox : (lat_min, lon_min, lat_max, lon_max) [deg] area to keep (cells
        covering it); ``lon_max < lon_min`` crosses the longitude seam.
    levels_hpa : isobaric levels [hPa] to keep (default: all with T, U and V).
    time_window : (first, last) times (anything :func:`to_epoch_s` takes) the
        forecast must cover: only the valid times bracketing it are read
        (files entirely outside are skipped; others' values are not decoded).
    pressure_range : (lowest, highest) pressure [Pa] the flight meets: only
        the levels bracketing it are decoded (the interpolation is linear
        between neighbouring levels, so the values are the same).
    member : the ensemble member to read (GRIB ``perturbationNumber``, a
        NetCDF/zarr ``number``/``realization``/``member`` dimension); a file
        of several members without one is refused.

    Layouts: GRIB (one or many parameters, levels and steps per file), cfgrib
    output, ERA5 from the new and the legacy CDS, flightopt's own NetCDF/zarr
    (see :func:`flightopt.weather.gribio.normalise`).

    Raises :class:`~flightopt.errors.WeatherError` with a one-line message on
    any unusable input.
    """
    if paths is None:
        paths = [embedded_forecast_path()]
    elif isinstance(paths, (str, os.PathLike)):
        paths = [paths]
    paths = [os.fspath(p) for p in paths]
    if not paths:
        raise WeatherError("no forecast file given")
    levels_pa = None if levels_hpa is None else [float(x) * 100.0 for x in levels_hpa]
    win = None
    if time_window is not None:
        win = tuple(np.datetime64(int(round(float(to_epoch_s(t)))), "s") for t in time_window)
        if len(paths) > 1:                 # skip whole files outside the bracket
            per = [gribio.valid_times(p) for p in paths]
            keep = gribio.bracket([t for ts in per for t in ts], win)
            paths = [p for p, ts in zip(paths, per) if any(t in keep for t in ts)] or paths[:1]
    raws = [gribio.read(p, bbox=bbox, levels_pa=levels_pa, time_window=win, member=member,
                        pressure_range=pressure_range) for p in paths]
    return _stack(raws, levels_pa)


def from_xarray(ds: xr.Dataset, *, bbox: tuple[float, float, float, float] | None = None,
                levels_hpa: list[float] | None = None, name: str = "<xarray.Dataset>") -> WeatherGrid:
    """A :class:`WeatherGrid` from an xarray Dataset holding temperature [K]
    and wind components [m/s] on pressure levels (the names and units
    :func:`load` accepts in NetCDF files), e.g. one a user opened with
    cfgrib or built in memory. ``bbox`` and ``levels_hpa`` as in :func:`load`."""
    levels_pa = None if levels_hpa is None else [float(x) * 100.0 for x in levels_hpa]
    return _stack([gribio.read_dataset(ds, name, bbox=bbox, levels_pa=levels_pa)], levels_pa)


def _stack(raws, levels_pa) -> WeatherGrid:
    sel = raws[0].selection
    fields = {}
    origin = {}
    for raw in raws:
        if not raw.selection.same_as(sel):
            raise WeatherError(f"{raw.source}: lat-lon grid differs from {raws[0].source}; "
                               f"all files must share one grid")
        for key, arr in raw.fields.items():
            if key in fields:
                v, t, p = key
                raise WeatherError(f"{raw.source}: {v} at {p / 100:g} hPa valid {t}Z is also in "
                                   f"{origin[key]}; each field must come from one file")
            fields[key] = arr
            origin[key] = raw.source
    times = sorted({k[1] for k in fields})
    levels = None
    for v in WeatherGrid.variables:
        for t in times:
            lv = {k[2] for k in fields if k[0] == v and k[1] == t}
            if not lv:
                raise WeatherError(f"{', '.join(r.source for r in raws)}: variable {v} missing at "
                                   f"valid time {t}Z; need T, U and V at every time")
            levels = lv if levels is None else levels & lv
    if not levels:
        raise WeatherError(f"{raws[0].source}: no pressure level has T, U and V at every valid time")
    if levels_pa is not None:
        missing = sorted(set(levels_pa) - levels)
        if missing:
            raise WeatherError(f"levels_hpa: {', '.join(f'{p / 100:g}' for p in missing)} hPa not in the "
                               f"forecast (has {', '.join(f'{p / 100:g}' for p in sorted(levels))} hPa)")
    levels = np.array(sorted(levels))
    nlat, nlon = sel.lats.size, sel.lons.size
    data = np.empty((3, len(times), levels.size, nlat, nlon))
    for iv, v in enumerate(WeatherGrid.variables):
        for it, t in enumerate(times):
            for ip, p in enumerate(levels):
                arr = fields[(v, t, p)]
                if np.isnan(arr).any():
                    raise WeatherError(f"{origin[(v, t, p)]}: {v} at {p / 100:g} hPa valid {t}Z has "
                                       f"{int(np.isnan(arr).sum())} missing (NaN) values in the area")
                data[iv, it, ip] = arr
    if sel.lats.size < 2 or sel.lons.size < 2:
        raise WeatherError(f"{raws[0].source}: the area kept has {nlat} x {nlon} points; "
                           f"need at least 2 x 2 (widen bbox)")
    _sanity(data, raws[0].source)
    return WeatherGrid(data=data, times=np.array(times, dtype="datetime64[s]"), levels_pa=levels,
                       lat=np.ascontiguousarray(sel.lats, dtype=np.float64),
                       lon_axis=np.ascontiguousarray(sel.lons, dtype=np.float64),
                       periodic=bool(sel.periodic), sources=tuple(r.source for r in raws))


def _sanity(data, source):
    t = data[0]
    if t.min() < 150.0 or t.max() > 350.0:
        raise WeatherError(f"{source}: temperature range {t.min():.1f}..{t.max():.1f} K is not "
                           f"physical (need K, 150..350)")
    w = np.abs(data[1:]).max()
    if w > 200.0:
        raise WeatherError(f"{source}: wind component {w:.1f} m/s exceeds 200 m/s (need m/s)")
