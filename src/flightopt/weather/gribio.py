"""Forecast readers: GRIB (ecCodes) and NetCDF/zarr (xarray).

Each reader returns a :class:`RawFields`: 2-D fields keyed by
(variable, valid time, level) on one lat-lon geometry, already cut to the
requested area and levels, so memory is proportional to the subset and not to
the file. ``grid.py`` stacks them into a :class:`~flightopt.weather.WeatherGrid`.

Variables are named ``T`` (air temperature, K), ``U`` (eastward wind, m/s),
``V`` (northward wind, m/s); levels are isobaric, in Pa.
"""

from __future__ import annotations

import os
import sys
import tempfile
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

from flightopt.errors import WeatherError
from flightopt.weather.lonlat import Geometry, Selection, select

VARIABLES = ("T", "U", "V")
_GRIB_NAMES = {"t": "T", "u": "U", "v": "V"}


@dataclass
class RawFields:
    """Fields read from one file: {(var, time datetime64[s], level_pa): 2-D array}."""

    source: str
    geometry: Geometry          # the file's own lat/lon axes (before selection)
    selection: Selection        # indices and continuous longitudes kept
    fields: dict = field(default_factory=dict)


def sniff(path: str) -> str:
    """Return 'grib', 'netcdf' or 'zarr' for a path, or raise WeatherError."""
    if not os.path.exists(path):
        raise WeatherError(f"{path}: file not found")
    if os.path.isdir(path):
        names = set(os.listdir(path))
        if names & {".zgroup", ".zmetadata", "zarr.json", ".zattrs"}:
            return "zarr"
        raise WeatherError(f"{path}: is a folder but not a zarr store")
    with open(path, "rb") as fh:
        head = fh.read(4096)
    if not head:
        raise WeatherError(f"{path}: file is empty; need a GRIB2, NetCDF or zarr forecast")
    if head[:3] == b"CDF" or head[:4] == b"\x89HDF":
        return "netcdf"
    if b"GRIB" in head:
        return "grib"
    raise WeatherError(f"{path}: not a GRIB, NetCDF or zarr file (no GRIB/CDF/HDF5 signature)")


def read(path: str, bbox=None, levels_pa=None, time_window=None, member: int | None = None,
         pressure_range=None) -> RawFields:
    """Read the T, U, V fields of one file (see module docstring).
    ``time_window`` = (first, last) datetime64[s]: keep only the valid times
    that bracket it (the last one at or before ``first``, the first one at or
    after ``last``, and those between); values of other times are never decoded.
    ``pressure_range`` = (lowest, highest) [Pa]: likewise only the levels
    bracketing it (:func:`bracket_levels`) are decoded."""
    kind = sniff(path)
    if kind == "grib":
        return read_grib(path, bbox=bbox, levels_pa=levels_pa, time_window=time_window, member=member,
                         pressure_range=pressure_range)
    return read_xarray(path, kind, bbox=bbox, levels_pa=levels_pa, time_window=time_window, member=member,
                       pressure_range=pressure_range)


def members(path: str) -> list[int]:
    """The ensemble members of one file (GRIB ``perturbationNumber`` from the
    headers, or the values of a NetCDF/zarr ``number`` / ``realization`` /
    ``member`` dimension); [] when it is not an ensemble."""
    kind = sniff(path)
    if kind == "grib":
        import eccodes as ec

        with _eccodes_messages():
            try:
                return sorted({int(ec.codes_get(h, "perturbationNumber")) for h in _messages(ec, path)
                               if ec.codes_is_defined(h, "perturbationNumber")})
            except ec.CodesInternalError as e:
                raise WeatherError(f"{path}: unreadable GRIB message ({e})") from None
    import xarray as xr

    try:
        ds = (xr.open_zarr(path, consolidated=os.path.exists(os.path.join(path, ".zmetadata"))) if kind == "zarr"
              else xr.open_dataset(path, engine="netcdf4"))
    except Exception as e:  # xarray raises many types on a corrupt file
        raise WeatherError(f"{path}: cannot open as {kind} ({type(e).__name__})") from None
    with ds:
        for dim in ENSEMBLE_DIMS:
            if dim in ds.dims and ds.sizes[dim] > 1:
                return ([int(x) for x in np.asarray(ds[dim].values)] if dim in ds.coords
                        else list(range(ds.sizes[dim])))
    return []


def bracket_levels(levels_pa, pressure_range) -> list[float]:
    """The levels [Pa] needed to interpolate anywhere in ``pressure_range`` =
    (lowest, highest) [Pa]: those inside it and the nearest one beyond each
    end (all of them when the range is None)."""
    lv = np.unique(np.asarray(list(levels_pa), dtype=np.float64))
    if pressure_range is None or lv.size == 0:
        return [float(x) for x in lv]
    lo, hi = sorted(float(x) for x in pressure_range)
    i0 = max(int(np.searchsorted(lv, lo, side="right")) - 1, 0)
    i1 = min(int(np.searchsorted(lv, hi, side="left")), lv.size - 1)
    return [float(x) for x in lv[i0:i1 + 1]]


def bracket(times, window) -> set:
    """The valid times needed to interpolate inside ``window`` = (first, last)."""
    ts = np.unique(np.asarray(list(times), dtype="datetime64[s]"))
    if window is None or ts.size <= 1:
        return set(ts)
    lo, hi = (np.datetime64(w, "s") for w in window)
    i0 = int(np.searchsorted(ts, lo, side="right")) - 1
    i1 = int(np.searchsorted(ts, hi, side="left"))
    i0, i1 = max(i0, 0), min(i1, ts.size - 1)
    if i1 < i0:            # the window lies beyond the file's times: keep the nearest one
        i0 = i1 = (ts.size - 1) if lo > ts[-1] else 0
    return set(ts[i0:i1 + 1])


# ---------------------------------------------------------------- GRIB
def _grib_time(date: int, hhmm: int) -> np.datetime64:
    y, mo, d = date // 10000, (date // 100) % 100, date % 100
    h, mi = hhmm // 100, hhmm % 100
    return np.datetime64(f"{y:04d}-{mo:02d}-{d:02d}T{h:02d}:{mi:02d}:00", "s")


def _grib_geometry(ec, h, path) -> Geometry:
    ni = ec.codes_get(h, "Ni")
    nj = ec.codes_get(h, "Nj")
    lat1 = ec.codes_get(h, "latitudeOfFirstGridPointInDegrees")
    lat2 = ec.codes_get(h, "latitudeOfLastGridPointInDegrees")
    lon1 = ec.codes_get(h, "longitudeOfFirstGridPointInDegrees")
    lon2 = ec.codes_get(h, "longitudeOfLastGridPointInDegrees")
    if ec.codes_get(h, "iScansNegatively"):
        lon1, lon2 = lon2, lon1
    # make longitudes continuous eastwards
    while lon2 < lon1:
        lon2 += 360.0
    lats = np.linspace(lat1, lat2, nj)
    lons = np.linspace(lon1, lon2, ni)
    if ec.codes_get(h, "jPointsAreConsecutive"):
        raise WeatherError(f"{path}: column-major GRIB scanning (jPointsAreConsecutive=1) is not supported")
    return Geometry(lats=lats, lons=lons, lat_flip=bool(lats[0] > lats[-1]),
                    lon_flip=bool(ec.codes_get(h, "iScansNegatively")))


@contextmanager
def _eccodes_messages():
    """Multi-field support on, and ecCodes' own error lines (written to file
    descriptor 2 by the C library) held back: a read that fails raises one
    WeatherError carrying ecCodes' words; one that succeeds passes them on."""
    import eccodes as ec

    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 2)
        ec.codes_grib_multi_support_on()
        failed = None
        try:
            yield
        except WeatherError as e:
            failed = e
        finally:
            ec.codes_grib_multi_support_off()
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            said = " ".join(line.split(":", 1)[-1].strip() for line in tmp.read().decode("utf-8", "replace").splitlines()
                            if line.strip())
        if failed is not None:
            raise WeatherError(f"{failed}" + (f" [ecCodes: {said[:300]}]" if said else "")) from None
        if said:
            print(f"ecCodes: {said[:500]}", file=sys.stderr)


def _indicators(path) -> list[int]:
    """Byte offsets of every GRIB indicator ('GRIB' followed, 3 bytes on, by
    edition 1 or 2) in the file: where messages start."""
    import mmap

    out = []
    with open(path, "rb") as fh:
        if os.fstat(fh.fileno()).st_size == 0:
            return out
        with mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as mm:
            i = mm.find(b"GRIB")
            while i >= 0:
                if i + 8 <= len(mm) and mm[i + 7] in (1, 2):
                    out.append(i)
                i = mm.find(b"GRIB", i + 4)
    return out


def _messages(ec, path):
    """Yield the file's GRIB message handles (released after use). A message
    ecCodes cannot split off or decode -- where ecCodes would stop or skip it
    silently -- becomes a one-line WeatherError naming the message number and
    byte offset: a file is read completely or refused."""
    read = []                                   # (offset, length) of the messages read
    with open(path, "rb") as fh:
        try:
            while True:
                try:
                    h = ec.codes_grib_new_from_file(fh)
                except ec.CodesInternalError as e:
                    n, off = _first_unread(path, read)
                    raise WeatherError(f"{path}: GRIB message {n} at byte {off} cannot be decoded ({e}); the file "
                                       f"is refused rather than read in part") from None
                if h is None:
                    break
                try:
                    try:
                        read.append((int(ec.codes_get(h, "offset")), int(ec.codes_get(h, "totalLength"))))
                    except ec.CodesInternalError as e:
                        raise WeatherError(f"{path}: unreadable GRIB message {len(read) + 1} ({e})") from None
                    yield h
                finally:
                    ec.codes_release(h)
        finally:
            # ecCodes keeps multi-field state per file: a read stopped part-way would spoil the next file's first
            # message
            ec.codes_grib_multi_support_reset_file(fh)
    n, off = _first_unread(path, read)
    if n:
        raise WeatherError(f"{path}: GRIB message {n} at byte {off} cannot be decoded (corrupt header or "
                           f"truncated); the file is refused rather than read in part")


def _first_unread(path, read) -> tuple[int, int]:
    """(number, byte offset) of the first message indicator in the file no
    message read so far covers; (0, -1) when every one is covered."""
    starts = sorted(set(read))
    for n, off in enumerate(_indicators(path), start=1):
        if not any(a <= off < a + ln for a, ln in starts):
            return n, off
    return 0, -1


def _grib_levels(ec, path) -> list:
    """Isobaric levels [Pa] of the file's t/u/v messages (headers only)."""
    out = set()
    for h in _messages(ec, path):
        try:
            if ec.codes_get(h, "typeOfLevel") == "isobaricInhPa" and ec.codes_get(h, "shortName") in _GRIB_NAMES:
                out.add(float(ec.codes_get(h, "level")) * 100.0)
        except ec.CodesInternalError as e:
            raise WeatherError(f"{path}: unreadable GRIB message ({e})") from None
    return sorted(out)


def _grib_times(ec, path) -> list:
    """Valid times of the file's messages (headers only: cheap)."""
    out = []
    for h in _messages(ec, path):
        try:
            out.append(_grib_time(ec.codes_get(h, "validityDate"), ec.codes_get(h, "validityTime")))
        except ec.CodesInternalError as e:
            raise WeatherError(f"{path}: unreadable GRIB message ({e})") from None
    return out


def valid_times(path: str) -> list:
    """The valid times in a forecast file, read from headers / coordinates only."""
    kind = sniff(path)
    if kind == "grib":
        import eccodes as ec

        with _eccodes_messages():
            return _grib_times(ec, path)
    import xarray as xr

    try:
        ds = xr.open_zarr(path) if kind == "zarr" else xr.open_dataset(path, engine="netcdf4")
    except Exception as e:  # xarray raises many types on a corrupt file
        raise WeatherError(f"{path}: cannot open as {kind} ({type(e).__name__})") from None
    with ds:
        timen = next((c for c in _NC_TIME if c in ds.variables), None)
        if timen is None:
            raise WeatherError(f"{path}: no valid time (looked for {', '.join(_NC_TIME)})")
        return list(np.atleast_1d(np.asarray(ds[timen].values).astype("datetime64[s]")))


def read_grib(path: str, bbox=None, levels_pa=None, time_window=None, member: int | None = None,
              pressure_range=None) -> RawFields:
    """Read T/U/V on isobaric levels from a GRIB (edition 1 or 2) file with ecCodes.

    NCEP packs u and v in one multi-field message: multi-field support is
    switched on so that both are seen.
    """
    import eccodes as ec

    out = None
    seen_grid_types = set()
    seen_other = set()
    seen_members = set()
    want_levels = None if levels_pa is None else {float(p) for p in levels_pa}
    with _eccodes_messages():
        want_times = None if time_window is None else bracket(_grib_times(ec, path), time_window)
        if want_levels is None and pressure_range is not None:
            want_levels = set(bracket_levels(_grib_levels(ec, path), pressure_range)) or None
        for h in _messages(ec, path):
            try:
                if not _wanted_member(ec, h, member, seen_members):
                    continue
                if member is None and len(seen_members) > 1:
                    break                   # an ensemble read without a member: refused below
                out = _grib_message(ec, h, path, bbox, want_levels, out, seen_grid_types, seen_other, want_times)
            except ec.CodesInternalError as e:
                raise WeatherError(f"{path}: unreadable GRIB message ({e})") from None
    if member is None and len(seen_members) > 1:
        with _eccodes_messages():               # every member of the file, from the headers
            ms = sorted({int(ec.codes_get(h, "perturbationNumber")) for h in _messages(ec, path)
                         if ec.codes_is_defined(h, "perturbationNumber")})
        raise WeatherError(f"{path}: an ensemble of {len(ms)} members (number {ms[0]} .. {ms[-1]}); choose one with "
                           "--member N (weather.member in a scenario)")
    if member is not None and member not in seen_members:
        raise WeatherError(f"{path}: no ensemble member {member}"
                           + (f"; the file holds number {min(seen_members)} .. {max(seen_members)}" if seen_members
                              else ": the file is not an ensemble"))
    if (out is None or not out.fields) and levels_pa is not None and seen_grid_types:
        with _eccodes_messages():
            have = _grib_levels(ec, path)
        if have:
            raise WeatherError(f"{path}: none of the levels {', '.join(f'{p / 100:g}' for p in sorted(want_levels))} "
                               f"hPa are in the file (it has {', '.join(f'{p / 100:g}' for p in have)} hPa)")
    if out is None or not out.fields:
        bad = sorted(g for g in seen_grid_types if g != "regular_ll")
        if bad:
            raise WeatherError(f"{path}: grid type {bad[0]} is not supported; need regular_ll")
        if not seen_grid_types and not seen_other:
            raise WeatherError(f"{path}: no GRIB message could be read (truncated or not GRIB)")
        found = ", ".join(sorted(seen_other)[:8]) or "nothing"
        raise WeatherError(
            f"{path}: no u/v/t on isobaric levels (found: {found}); need temperature and wind "
            f"components on pressure levels"
        )
    return out


def _wanted_member(ec, h, member, seen) -> bool:
    """Whether message ``h`` belongs to the ensemble member asked for (every
    message when none is asked; ``seen`` collects the members met)."""
    if not ec.codes_is_defined(h, "perturbationNumber"):
        return member is None
    n = int(ec.codes_get(h, "perturbationNumber"))
    seen.add(n)
    return member is None or n == member


def _grib_message(ec, h, path, bbox, want_levels, out, seen_grid_types, seen_other, want_times=None):
    short = ec.codes_get(h, "shortName")
    tol = ec.codes_get(h, "typeOfLevel")
    grid_type = ec.codes_get(h, "gridType")
    seen_grid_types.add(grid_type)
    var = _GRIB_NAMES.get(short)
    if var is None or tol != "isobaricInhPa":
        seen_other.add(f"{short}@{tol}")
        return out
    if grid_type != "regular_ll":
        raise WeatherError(f"{path}: grid type {grid_type} is not supported; need regular_ll")
    level_pa = float(ec.codes_get(h, "level")) * 100.0
    if want_levels is not None and level_pa not in want_levels:
        return out
    t = _grib_time(ec.codes_get(h, "validityDate"), ec.codes_get(h, "validityTime"))
    if want_times is not None and t not in want_times:
        return out
    geom = _grib_geometry(ec, h, path)
    if out is None:
        out = RawFields(source=path, geometry=geom, selection=select(geom, bbox, path))
    elif not out.geometry.same_as(geom):
        raise WeatherError(f"{path}: messages on different lat-lon grids; need one grid per file")
    values = np.asarray(ec.codes_get_values(h), dtype=np.float64)
    if values.size != geom.lats.size * geom.lons.size:
        raise WeatherError(f"{path}: {short} at {level_pa / 100:g} hPa has {values.size} values, "
                           f"expected {geom.lats.size} x {geom.lons.size}")
    if ec.codes_get(h, "bitmapPresent"):
        values[values == ec.codes_get(h, "missingValue")] = np.nan
    grid2d = values.reshape(geom.lats.size, geom.lons.size)
    key = (var, t, level_pa)
    if key in out.fields:
        raise WeatherError(f"{path}: {short} at {level_pa / 100:g} hPa valid {t} appears twice")
    out.fields[key] = out.selection.apply(grid2d)
    return out


# ---------------------------------------------------------------- NetCDF / zarr
_NC_VARS = {
    "T": ("t", "T", "air_temperature", "ta", "temperature"),
    "U": ("u", "U", "eastward_wind", "ua", "u_component_of_wind"),
    "V": ("v", "V", "northward_wind", "va", "v_component_of_wind"),
}
_NC_UNITS = {"T": {"K", "kelvin", "Kelvin"},
             "U": {"m s**-1", "m/s", "m s-1", "m.s-1", "meter/second", "meters/second"},
             "V": {"m s**-1", "m/s", "m s-1", "m.s-1", "meter/second", "meters/second"}}
_NC_LAT = ("latitude", "lat")
_NC_LON = ("longitude", "lon")
_NC_LEV = ("isobaricInhPa", "pressure_level", "level", "plev", "lev", "isobaric", "pressure")
_NC_TIME = ("valid_time", "time")


def _pick(names, candidates, what, path):
    for c in candidates:
        if c in names:
            return c
    raise WeatherError(f"{path}: no {what} found (looked for {', '.join(candidates)}; "
                       f"file has {', '.join(sorted(map(str, names))) or 'nothing'})")


def read_xarray(path: str, kind: str, bbox=None, levels_pa=None, time_window=None,
                member: int | None = None, pressure_range=None) -> RawFields:
    """Read T/U/V on pressure levels from a NetCDF file or zarr store with xarray."""
    import xarray as xr

    try:
        if kind == "zarr":
            ds = xr.open_zarr(path, consolidated=os.path.exists(os.path.join(path, ".zmetadata")))
        else:
            ds = xr.open_dataset(path, engine="netcdf4")
    except Exception as e:  # xarray raises many types on a corrupt file
        first = str(e).strip().splitlines()[0] if str(e).strip() else ""
        raise WeatherError(f"{path}: cannot open as {kind} ({type(e).__name__}: {first})") from None
    with ds:
        return read_dataset(ds, path, bbox, levels_pa, time_window, member, pressure_range)


ENSEMBLE_DIMS = ("number", "realization", "member")


def normalise(ds, path: str, member: int | None = None):
    """The layouts users hold, as one: (valid time, level, lat, lon).

    * cfgrib's output (``step`` dimension, ``valid_time`` along it, the
      reference ``time`` a scalar): ``step`` becomes ``valid_time``;
    * ERA5 from the legacy CDS (``grib_to_netcdf``): an ``expver`` dimension
      (1 = ERA5, 5 = ERA5T in recent months) is folded, per time the first
      expver with data; level units ``millibars`` are read as hPa;
    * ERA5 from the new CDS (``valid_time``, ``pressure_level``, ``number``
      and ``expver`` as non-dimension coordinates) needs nothing;
    * ensembles (a ``number``/``realization``/``member`` dimension): member
      ``member`` is selected; without one, a file of several members is
      refused naming them.
    """
    if "step" in ds.dims:
        vt = ds.coords.get("valid_time")
        if vt is not None and vt.dims == ("step",):
            ds = ds.swap_dims({"step": "valid_time"})
        elif ds.sizes["step"] == 1:
            ds = ds.isel(step=0)
        else:
            raise WeatherError(f"{path}: forecast steps of several reference times (valid_time over "
                               f"{list(vt.dims) if vt is not None else 'nothing'}); keep one reference time")
    if "expver" in ds.dims:
        parts = [ds.isel(expver=i, drop=True) for i in range(ds.sizes["expver"])]
        out = parts[0]
        for part in parts[1:]:
            out = out.combine_first(part)
        ds = out
    found = False
    for dim in ENSEMBLE_DIMS:
        if dim not in ds.dims:
            continue
        found = True
        members = [int(x) for x in np.asarray(ds[dim].values)] if dim in ds.coords else list(range(ds.sizes[dim]))
        if member is None:
            if len(members) == 1:
                ds = ds.isel({dim: 0}, drop=True)
                continue
            raise WeatherError(f"{path}: an ensemble of {len(members)} members ({dim} {members[0]} .. "
                               f"{members[-1]}); choose one with --member N (weather.member in a scenario)")
        if member not in members:
            raise WeatherError(f"{path}: no ensemble member {member}; the file holds {dim} {members[0]} .. "
                               f"{members[-1]}")
        ds = ds.isel({dim: members.index(member)}, drop=True)
    if member is not None and not found:
        scalar = next((ds[d] for d in ENSEMBLE_DIMS if d in ds.coords), None)
        if scalar is None or int(np.asarray(scalar.values).ravel()[0]) != member:
            raise WeatherError(f"{path}: --member {member} given, but the file is not an ensemble")
    return ds


def read_dataset(ds, path: str, bbox=None, levels_pa=None, time_window=None, member: int | None = None,
                 pressure_range=None) -> RawFields:
    """T/U/V on pressure levels from an open xarray Dataset (``path`` names it
    in errors) in any layout :func:`normalise` knows; ``member``: the
    ensemble member to read."""
    ds = normalise(ds, path, member)
    names = set(ds.variables)
    vnames = {v: _pick(names, _NC_VARS[v], f"variable {v}", path) for v in VARIABLES}
    latn = _pick(names, _NC_LAT, "latitude coordinate", path)
    lonn = _pick(names, _NC_LON, "longitude coordinate", path)
    levn = _pick(names, _NC_LEV, "pressure-level coordinate", path)
    lev = np.atleast_1d(np.asarray(ds[levn].values, dtype=np.float64))
    lev_units = str(ds[levn].attrs.get("units", "hPa"))
    if lev_units in ("Pa", "pascal", "Pascal"):
        lev_pa = lev
    elif lev_units in ("hPa", "millibar", "millibars", "mbar", "mb", "hectopascal"):
        lev_pa = lev * 100.0
    else:
        raise WeatherError(f"{path}: pressure levels in unit {lev_units!r}; need hPa or Pa")
    timen = next((c for c in _NC_TIME if c in names), None)
    if timen is None:
        raise WeatherError(f"{path}: no valid time (looked for {', '.join(_NC_TIME)})")
    times = np.atleast_1d(np.asarray(ds[timen].values).astype("datetime64[s]"))
    lats = np.asarray(ds[latn].values, dtype=np.float64)
    lons = np.asarray(ds[lonn].values, dtype=np.float64)
    if lats.ndim != 1 or lons.ndim != 1:
        raise WeatherError(f"{path}: latitude/longitude are not 1-D; need a regular lat-lon grid")
    lons = np.unwrap(lons, period=360.0) if lons.size > 1 else lons
    geom = Geometry(lats=lats, lons=lons, lat_flip=bool(lats.size > 1 and lats[0] > lats[-1]),
                    lon_flip=bool(lons.size > 1 and lons[0] > lons[-1]))
    out = RawFields(source=path, geometry=geom, selection=select(geom, bbox, path))
    want = None if levels_pa is None else {float(p) for p in levels_pa}
    if want is None and pressure_range is not None:
        want = set(bracket_levels(lev_pa, pressure_range)) or None
    keep_t = bracket(times, time_window) if time_window is not None else None
    for v in VARIABLES:
        da = ds[vnames[v]]
        units = str(da.attrs.get("units", ""))
        if units and units not in _NC_UNITS[v]:
            raise WeatherError(f"{path}: variable {vnames[v]} has unit {units!r}; "
                               f"need {sorted(_NC_UNITS[v])[0]}")
        dims = set(da.dims)
        order = [d for d in (timen, levn, latn, lonn) if d in dims]
        extra = dims - set(order)
        if extra:
            raise WeatherError(f"{path}: variable {vnames[v]} has unexpected dimensions {sorted(extra)}")
        if latn not in dims or lonn not in dims:
            raise WeatherError(f"{path}: variable {vnames[v]} is not on the latitude/longitude grid")
        da = da.transpose(*order)
        for it, t in enumerate(times):
            if keep_t is not None and t not in keep_t:
                continue
            for il, p in enumerate(lev_pa):
                if want is not None and p not in want:
                    continue
                sel = {}
                if timen in dims:
                    sel[timen] = it
                if levn in dims:
                    sel[levn] = il
                arr = np.asarray(da.isel(sel).values, dtype=np.float64)
                out.fields[(v, t, float(p))] = out.selection.apply(arr)
    if not out.fields:
        raise WeatherError(f"{path}: none of the requested levels are in the file")
    return out

