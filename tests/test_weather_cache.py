"""The disk cache of forecast areas (flightopt.weather.cache): the same values
bit for bit, read again when a file or the request changes, never failing a
command."""

from __future__ import annotations

import os
import shutil

import numpy as np
import pytest

from flightopt import scenario as scmod
from flightopt import weather
from flightopt.errors import WeatherError
from flightopt.weather import cache, gribio


@pytest.fixture
def cache_dir(tmp_path, monkeypatch):
    d = tmp_path / "cache"
    monkeypatch.setenv(cache.ENV, str(d))
    scmod._load_weather.cache_clear()           # the in-process cache would hide the disk one
    yield d
    scmod._load_weather.cache_clear()


def _same(a, b):
    for f in ("data", "times", "levels_pa", "lat", "lon_axis"):
        x, y = getattr(a, f), getattr(b, f)
        assert x.dtype == y.dtype and x.shape == y.shape and np.array_equal(x, y), f
        if x.dtype.kind == "f":
            assert x.tobytes() == y.tobytes(), f
    assert a.periodic == b.periodic and a.sources == b.sources
    assert a._interleaved.tobytes() == b._interleaved.tobytes()


def test_a_scenario_forecast_comes_back_bit_for_bit_without_decoding(cache_dir, monkeypatch):
    sc = scmod.load_scenario("demo", check_weather=False)
    first = sc.load_weather()
    assert len(list(cache_dir.glob("*.npz"))) == 1
    scmod._load_weather.cache_clear()

    def no_decoding(*a, **k):
        raise AssertionError("the forecast was decoded again")

    monkeypatch.setattr(gribio, "read", no_decoding)
    again = sc.load_weather()
    _same(first, again)


def test_a_changed_file_or_request_is_read_again(cache_dir, tmp_path):
    src = weather.embedded_forecast_path()
    f = tmp_path / "gfs.grib2"
    shutil.copy(src, f)
    calls = []

    def read(path=str(f)):
        calls.append(path)
        return weather.load(path)

    a = cache.load([str(f)], read, bbox=None)
    cache.load([str(f)], read, bbox=None)
    assert len(calls) == 1
    cache.load([str(f)], read, bbox=[40.0, -30.0, 60.0, 0.0])      # another area: another entry
    assert len(calls) == 2
    st = os.stat(f)
    os.utime(f, ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000))     # the file changed
    b = cache.load([str(f)], read, bbox=None)
    assert len(calls) == 3
    _same(a, b)
    other = tmp_path / "other.grib2"                    # same size, same modification time, other contents
    data = bytearray(f.read_bytes())
    data[-100] ^= 0x01
    other.write_bytes(bytes(data))
    st = os.stat(f)
    os.utime(other, ns=(st.st_atime_ns, st.st_mtime_ns))
    os.replace(other, f)                                # what cp -p / rsync -t of a new forecast do
    cache.load([str(f)], read, bbox=None)
    assert len(calls) == 4


def test_off_unwritable_and_corrupt_caches_only_read_the_files(tmp_path, monkeypatch):
    src = weather.embedded_forecast_path()
    calls = []

    def read():
        calls.append(1)
        return weather.load(src)

    monkeypatch.setenv(cache.ENV, "off")
    assert cache.cache_dir() is None
    cache.load([src], read)
    cache.load([src], read)
    assert len(calls) == 2

    blocker = tmp_path / "a-file"                    # a "folder" that is a file: nothing can be written
    blocker.write_text("x")
    monkeypatch.setenv(cache.ENV, str(blocker / "sub"))
    cache.load([src], read)
    assert len(calls) == 3

    d = tmp_path / "c"
    monkeypatch.setenv(cache.ENV, str(d))
    good = cache.load([src], read)
    entry = next(d.glob("*.npz"))
    entry.write_bytes(entry.read_bytes()[:100])      # truncated
    again = cache.load([src], read)
    assert len(calls) == 5
    _same(good, again)
    assert cache.load([src], read) is not None and len(calls) == 5     # rewritten whole
    assert cache.clear() == 1 and not list(d.glob("*.npz"))


def test_errors_are_not_kept_and_the_cache_stays_bounded(cache_dir, tmp_path, monkeypatch):
    bad = tmp_path / "bad.grib2"
    bad.write_bytes(b"not a forecast")
    with pytest.raises(WeatherError):
        cache.load([str(bad)], lambda: weather.load(str(bad)))
    assert not cache_dir.exists() or not list(cache_dir.glob("*.npz"))
    monkeypatch.setattr(cache, "MAX_ENTRIES", 2)
    src = weather.embedded_forecast_path()
    for k in range(4):
        cache.load([src], lambda: weather.load(src), bbox=[40.0 + k, -30.0, 60.0, 0.0])
    assert len(list(cache_dir.glob("*.npz"))) == 2
    assert cache.key([str(tmp_path / "missing.grib2")]) is None       # the reader reports a missing file
