"""A disk cache of the forecast areas scenarios read.

Decoding a GRIB file's area costs ecCodes' import and the decoding itself
(about 0.5 s for the embedded forecast on the project's 2-core machine), in
every command. The normalised result (a :class:`WeatherGrid`) is kept as an
uncompressed ``.npz`` keyed by everything that decides it: each file's real
path, size, modification and change times (ns) and inode, the area, times, member and pressure
range asked for, and the source text of the readers (a changed reader reads
again). The values come back bit for bit, so every output is the same with or
without the cache.

Where: ``$FLIGHTOPT_CACHE_DIR`` (``off`` turns the cache off), else
``$XDG_CACHE_HOME/flightopt/weather`` or ``~/.cache/flightopt/weather``.
At most :data:`MAX_ENTRIES` entries and :data:`MAX_BYTES` in all are kept
(oldest dropped first); an area larger than :data:`MAX_ENTRY_BYTES` is not
kept. A folder that cannot be written, or an entry that cannot be read, only
means the forecast is read from its files: the cache never fails a command.
Only successful reads are kept (a bad file is refused every time).
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from functools import lru_cache
from typing import Callable

import numpy as np

from flightopt.weather.grid import WeatherGrid

ENV = "FLIGHTOPT_CACHE_DIR"
FORMAT = 1
MAX_ENTRIES = 32
MAX_BYTES = 2 * 1024 ** 3
MAX_ENTRY_BYTES = 512 * 1024 ** 2
_OFF = ("off", "0", "none", "no", "false")


def cache_dir() -> str | None:
    """The cache folder, or None when the cache is off."""
    v = os.environ.get(ENV)
    if v is not None:
        return None if v.strip().lower() in _OFF or not v.strip() else v
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "flightopt", "weather")


@lru_cache(maxsize=1)
def _readers_digest() -> str:
    """Hash of the source text of the modules that read and normalise forecasts."""
    from flightopt.weather import grid, gribio, lonlat

    h = hashlib.sha256()
    for mod in (gribio, grid, lonlat):
        with open(mod.__file__, "rb") as fh:
            h.update(fh.read())
    return h.hexdigest()


def key(files: list[str], **request) -> str | None:
    """The cache key of reading ``files`` with ``request`` (JSON-able values);
    None when a file is missing or a folder (a zarr store: its modification
    time does not follow its contents), so the reader reports or reads it."""
    stamps = []
    for f in files:
        try:
            st = os.stat(f)
        except OSError:
            return None
        if not os.path.isfile(f):
            return None
        # the inode and the change time too: a file replaced by another of the same size and modification
        # time (cp -p, rsync -t) is another file (a new inode, or a new change time that no tool can set back)
        stamps.append([os.path.realpath(f), st.st_size, st.st_mtime_ns, st.st_ino, st.st_ctime_ns])
    text = json.dumps([FORMAT, _readers_digest(), stamps, request], sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()


def load(files: list[str], read: Callable[[], WeatherGrid], **request) -> WeatherGrid:
    """``read()``'s forecast, from the cache when an entry for ``files`` and
    ``request`` is there; otherwise read and kept."""
    folder = cache_dir()
    k = None if folder is None else key(files, **request)
    if k is None:
        return read()
    path = os.path.join(folder, k + ".npz")
    wx = _get(path)
    if wx is not None:
        return wx
    wx = read()
    _put(folder, path, wx)
    return wx


def _get(path: str) -> WeatherGrid | None:
    try:
        with open(path, "rb") as fh, np.load(fh, allow_pickle=False) as z:
            wx = WeatherGrid(data=z["data"], times=z["times"], levels_pa=z["levels_pa"], lat=z["lat"],
                             lon_axis=z["lon_axis"], periodic=bool(z["periodic"]),
                             sources=tuple(str(s) for s in z["sources"]))
    except FileNotFoundError:
        return None
    except Exception:                   # noqa: BLE001 - a truncated or foreign entry: read the files again
        return None
    try:
        os.utime(path)                  # recently used: kept longest
    except OSError:
        pass
    return wx


def _put(folder: str, path: str, wx: WeatherGrid) -> None:
    if wx.data.nbytes > MAX_ENTRY_BYTES:
        return
    tmp = None
    try:
        os.makedirs(folder, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp")
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, data=wx.data, times=wx.times, levels_pa=wx.levels_pa, lat=wx.lat, lon_axis=wx.lon_axis,
                     periodic=np.bool_(wx.periodic), sources=np.array(wx.sources, dtype=str))
        os.replace(tmp, path)           # atomic: a concurrent reader sees the whole entry or none
        tmp = None
        _prune(folder)
    except OSError:                     # read-only or full disk: no cache
        pass
    finally:
        if tmp is not None:
            try:
                os.remove(tmp)
            except OSError:
                pass


def _prune(folder: str) -> None:
    entries = []
    for name in os.listdir(folder):
        if name.endswith(".npz"):
            try:
                st = os.stat(os.path.join(folder, name))
            except OSError:
                continue
            entries.append((st.st_mtime_ns, st.st_size, name))
    entries.sort(reverse=True)
    total = 0
    for n, (_, size, name) in enumerate(entries):
        total += size
        if n >= MAX_ENTRIES or total > MAX_BYTES:
            try:
                os.remove(os.path.join(folder, name))
            except OSError:
                pass


def clear() -> int:
    """Remove every entry; returns how many were removed."""
    folder = cache_dir()
    if folder is None or not os.path.isdir(folder):
        return 0
    n = 0
    for name in os.listdir(folder):
        if name.endswith(".npz") or name.endswith(".tmp"):
            try:
                os.remove(os.path.join(folder, name))
                n += 1
            except OSError:
                pass
    return n
