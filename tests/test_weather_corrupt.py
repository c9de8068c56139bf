"""A GRIB file is read completely or refused (#23, #24 class 2): a message ecCodes cannot decode anywhere in
the file -- a damaged header in the middle, a cut last message, the second of two joined forecasts damaged --
is one error naming the file, the message number and its byte offset (exit 2), never a shorter forecast."""

import shutil

import eccodes as ec
import pytest
from click.testing import CliRunner

from flightopt import weather
from flightopt.cli import cli
from flightopt.errors import WeatherError
from flightopt.weather.grid import embedded_forecast_path


def _offsets(path):
    """(shortName, level, offset) of every message."""
    out = []
    ec.codes_grib_multi_support_on()
    try:
        with open(path, "rb") as fh:
            while True:
                h = ec.codes_grib_new_from_file(fh)
                if h is None:
                    break
                out.append((ec.codes_get(h, "shortName"), ec.codes_get(h, "level"), int(ec.codes_get(h, "offset"))))
                ec.codes_release(h)
    finally:
        ec.codes_grib_multi_support_off()
    return out


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    p = tmp_path_factory.mktemp("wx") / "gfs.grib2"
    shutil.copy(embedded_forecast_path(), p)
    return p


def _refused(path, what):
    with pytest.raises(WeatherError) as e:
        weather.load(str(path))
    msg = str(e.value)
    assert str(path) in msg and what in msg, msg
    r = CliRunner().invoke(cli, ["weather", "info", str(path)])
    assert r.exit_code == 2 and "Traceback" not in r.output
    return msg


def test_a_damaged_header_in_the_middle_is_refused(good, tmp_path):
    msgs = _offsets(good)
    k = next(i for i, (n, lev, _) in enumerate(msgs) if n == "t" and lev == 250)
    off = msgs[k][2]
    data = bytearray(good.read_bytes())
    for q in range(16, 24):                   # 8 flipped bytes in the message's section 1
        data[off + q] ^= 0xFF
    bad = tmp_path / "bad.grib2"
    bad.write_bytes(bytes(data))
    msg = _refused(bad, f"at byte {off}")
    assert "message" in msg and len(msg.splitlines()) == 1


def test_a_cut_last_message_is_refused(good, tmp_path):
    data = good.read_bytes()
    last = _offsets(good)[-1][2]
    cut = tmp_path / "cut.grib2"
    cut.write_bytes(data[:last + (len(data) - last) // 2])
    _refused(cut, f"at byte {last}")


def test_two_joined_forecasts_with_the_second_damaged(good, tmp_path):
    data = good.read_bytes()
    second = bytearray(data)
    for q in range(16, 24):
        second[q] ^= 0xFF                     # the second file's first header
    joined = tmp_path / "joined.grib2"
    joined.write_bytes(data + bytes(second))
    _refused(joined, f"at byte {len(data)}")


def test_a_good_file_still_reads_whole(good):
    wx = weather.load(str(good))
    assert len(wx.levels_pa) >= 10
    assert len(weather.gribio.valid_times(str(good))) == len(_offsets(good))
