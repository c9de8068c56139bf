import json
import shutil
import subprocess
import sys

import pytest
from click.testing import CliRunner

from flightopt.cli import cli

from conftest import shared_file


def run(*args):
    return CliRunner().invoke(cli, list(map(str, args)))


def test_weather_info_json_on_both_gfs_files():
    for name in ("gfs_2011011012_f120_2p5deg.grib2", "gfs_2011100800_f072_2p5deg.grib2"):
        r = run("weather", "info", shared_file(name), "--json")
        assert r.exit_code == 0, r.output
        info = json.loads(r.output)
        assert set(info) >= {"variables", "levels_hpa", "lat", "lon", "times"}
        assert info["variables"] == ["T", "U", "V"] and len(info["levels_hpa"]) == 26
        assert info["lat"] == [-90.0, 90.0, 2.5] and info["lon"] == [0.0, 357.5, 2.5]


def test_weather_info_table_embedded():
    r = run("weather", "info")
    assert r.exit_code == 0
    assert "levels (hPa)" in r.output and "2011-01-15T12:00:00Z" in r.output


def test_cmc_file_refused_with_one_line_and_exit_2():
    r = run("weather", "info", shared_file("cmc_reg_wind_300hPa_ps60km_2010052400_p012.grib1"))
    assert r.exit_code == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1
    assert "grid type polar_stereographic is not supported; need regular_ll" in lines[0]
    assert "Traceback" not in r.output


def test_missing_file_exit_2():
    r = run("weather", "info", "/no/such/file.grib2")
    assert r.exit_code == 2
    assert r.stderr.strip() == "error: /no/such/file.grib2: file not found"


def test_bench_weather_prints_result_line():
    r = run("bench", "weather", "--points", "20000")
    assert r.exit_code == 0, r.output
    last = r.output.strip().splitlines()[-1]
    assert last.startswith("RESULT interp_points_per_s=") and "scalar_points_per_s=" in last


@pytest.mark.parametrize("cmd", [[], ["weather"], ["weather", "info"], ["bench"], ["bench", "weather"], ["demo"]])
def test_every_command_has_help(cmd):
    r = run(*cmd, "--help")
    assert r.exit_code == 0
    if cmd and cmd[-1] not in ("weather", "bench") or cmd == ["bench", "weather"]:
        assert "Example:" in r.output


def test_console_script_installed():
    exe = shutil.which("flightopt") or str(__import__("pathlib").Path(sys.executable).with_name("flightopt"))
    out = subprocess.run([exe, "weather", "info", "--json"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["times"] == ["2011-01-15T12:00:00Z"]
