from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import RegularGridInterpolator

from flightopt import weather
from flightopt.errors import WeatherCoverageError, WeatherError
from flightopt.weather.interp import interp_many
from flightopt.weather.synthetic import write_grib2

from conftest import T_START, T_START_S, analytic_field, shared_file

GFS1 = "gfs_2011011012_f120_2p5deg.grib2"
GFS2 = "gfs_2011100800_f072_2p5deg.grib2"
CMC = "cmc_reg_wind_300hPa_ps60km_2010052400_p012.grib1"


@pytest.fixture(scope="module")
def embedded():
    return weather.load()


# ---------------------------------------------------------------- loading real files
@pytest.mark.parametrize("name", [GFS1, GFS2])
def test_real_gfs_has_uvt_on_26_levels(name):
    wx = weather.load(shared_file(name))
    info = wx.info()
    assert info["variables"] == ["T", "U", "V"]
    assert len(info["levels_hpa"]) == 26
    assert info["levels_hpa"][0] == 1000 and info["levels_hpa"][-1] == 10
    assert info["lat"] == [-90.0, 90.0, 2.5]
    assert info["lon"] == [0.0, 357.5, 2.5]
    assert info["periodic"] and len(info["times"]) == 1


def test_multifield_v_is_read(embedded):
    # v must not be silently missing or a copy of u (NCEP multi-field messages)
    u, v = embedded.data[1], embedded.data[2]
    assert np.abs(v).max() > 20.0
    assert not np.allclose(u, v)
    # the North-Atlantic jet at 250 hPa: strong westerlies near 35-50 N
    _, uu, _ = embedded.interp(np.arange(35.0, 50.1, 2.5), -40.0, 25000.0, embedded.time_s[0])
    assert uu.max() > 60.0


def test_embedded_forecast_matches_the_full_file(embedded):
    full = weather.load(shared_file(GFS1), levels_hpa=[250, 300, 750])
    sub = weather.load(levels_hpa=[250, 300, 750])
    np.testing.assert_array_equal(full.data, sub.data)
    assert embedded.times[0] == np.datetime64("2011-01-15T12:00:00")
    assert embedded.levels_pa[0] == 10000.0 and embedded.levels_pa[-1] == 75000.0


def test_levels_and_bbox_subset(embedded):
    wx = weather.load(bbox=(35.0, -80.0, 60.0, 5.0), levels_hpa=[200, 250, 300])
    assert wx.levels_pa.tolist() == [20000.0, 25000.0, 30000.0]
    assert wx.data.nbytes < embedded.data.nbytes / 20
    assert not wx.periodic
    rng = np.random.default_rng(1)
    lat = rng.uniform(35, 60, 500)
    lon = rng.uniform(-80, 5, 500)
    p = rng.uniform(20000, 30000, 500)
    a = np.stack(wx.interp(lat, lon, p, 0.0))
    b = np.stack(embedded.interp(lat, lon, p, 0.0))
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
    with pytest.raises(WeatherCoverageError, match="longitude"):
        wx.interp(50.0, -100.0, 25000.0, 0.0)


def test_bbox_across_the_antimeridian(embedded):
    wx = weather.load(bbox=(20.0, 170.0, 50.0, -160.0))
    assert wx.lon_axis[0] <= 170.0 and wx.lon_axis[-1] >= 200.0
    lons = np.array([171.0, 179.9, -179.9, 180.0, -161.0])
    a = np.stack(wx.interp(35.0, lons, 25000.0, 0.0))
    b = np.stack(embedded.interp(35.0, lons, 25000.0, 0.0))
    np.testing.assert_allclose(a, b, atol=1e-12)


def test_longitude_is_continuous_across_zero(embedded):
    for lon in (-0.0001, 0.0, 0.0001, 357.5, 359.99, 360.0, -2.5):
        a = np.stack(embedded.interp(51.5, lon, 30000.0, 0.0))
        b = np.stack(embedded.interp(51.5, lon + 360.0, 30000.0, 0.0))
        np.testing.assert_allclose(a, b, atol=1e-12)
    # continuity: values just either side of 0 deg are close
    a = np.stack(embedded.interp(51.5, -1e-7, 30000.0, 0.0))
    b = np.stack(embedded.interp(51.5, 1e-7, 30000.0, 0.0))
    np.testing.assert_allclose(a, b, atol=1e-5)


# ---------------------------------------------------------------- interpolation
def test_grid_values_reproduced_exactly_at_nodes(embedded):
    wx = embedded
    rng = np.random.default_rng(0)
    it = 0
    ip = rng.integers(0, wx.levels_pa.size, 300)
    iy = rng.integers(0, wx.lat.size, 300)
    ix = rng.integers(0, wx.lon_axis.size, 300)
    got = np.stack(wx.interp(wx.lat[iy], wx.lon_axis[ix], wx.levels_pa[ip], wx.time_s[it]))
    want = wx.data[:, it, ip, iy, ix]
    np.testing.assert_array_equal(got, want)


def test_matches_scipy_between_nodes(multistep_grib):
    wx = weather.load(multistep_grib)
    assert wx.times.size == 3
    rng = np.random.default_rng(2)
    n = 20000
    pts = np.column_stack([
        rng.uniform(wx.time_s[0], wx.time_s[-1], n),
        rng.uniform(wx.levels_pa[0], wx.levels_pa[-1], n),
        rng.uniform(wx.lat[0], wx.lat[-1], n),
        rng.uniform(wx.lon_axis[0], wx.lon_axis[-1], n),
    ])
    got = np.stack(wx.interp(pts[:, 2], pts[:, 3], pts[:, 1], pts[:, 0]))
    # scipy on an offset time axis (keeps its arithmetic well conditioned)
    axes = (wx.time_s - wx.time_s[0], wx.levels_pa, wx.lat, wx.lon_axis)
    q = pts.copy()
    q[:, 0] -= wx.time_s[0]
    for k in range(3):
        ref = RegularGridInterpolator(axes, wx.data[k], method="linear")(q)
        np.testing.assert_allclose(got[k], ref, rtol=0, atol=1e-12 * np.abs(ref).max())


def test_time_axis_on_real_grib(multistep_grib):
    wx = weather.load(multistep_grib)
    assert [str(t) for t in wx.times] == ["2011-01-15T12:00:00", "2011-01-15T15:00:00", "2011-01-15T18:00:00"]
    # at a node in space, the value is linear in time between the steps
    lat, lon, p = wx.lat[5], wx.lon_axis[7], wx.levels_pa[2]
    t = T_START_S + np.array([0.0, 1800.0, 5400.0, 10800.0])
    T, _, _ = wx.interp(lat, lon, p, t)
    f0 = analytic_field("T", T_START_S, p, lat, lon)
    f1 = analytic_field("T", T_START_S + 10800.0, p, lat, lon)
    np.testing.assert_allclose(T, f0 + (f1 - f0) * (t - T_START_S) / 10800.0, atol=1e-12)
    # datetime64 and ISO strings are accepted for time
    a = wx.interp(lat, lon, p, "2011-01-15T13:30Z")[0]
    b = wx.interp(lat, lon, p, np.datetime64("2011-01-15T13:30"))[0]
    assert a == pytest.approx(float(T[2]), abs=1e-12) and a == b


def test_files_with_different_times_stack(tmp_path, multistep_grib):
    paths = []
    for k in range(3):
        p = tmp_path / f"step{k}.grib2"
        write_grib2(str(p), [T_START + np.timedelta64(3 * k, "h")], [200, 250, 300, 350, 400],
                    np.arange(70.0, 19.0, -1.5), np.arange(-90.0, 10.1, 2.0), analytic_field,
                    run_time=T_START)
        paths.append(p)
    stacked = weather.load(paths[::-1])
    whole = weather.load(multistep_grib)
    np.testing.assert_array_equal(stacked.data, whole.data)
    np.testing.assert_array_equal(stacked.times, whole.times)
    with pytest.raises(WeatherError, match="also in"):
        weather.load([paths[0], paths[0]])


def test_compiled_scalar_equals_numpy(multistep_grib, embedded):
    for wx in (weather.load(multistep_grib), embedded):
        rng = np.random.default_rng(3)
        n = 5000
        lat = rng.uniform(wx.lat[0], wx.lat[-1], n)
        lon = rng.uniform(-180, 180, n) if wx.periodic else rng.uniform(wx.lon_axis[0], wx.lon_axis[-1], n)
        p = rng.uniform(wx.levels_pa[0], wx.levels_pa[-1], n)
        t = rng.uniform(wx.time_s[0], wx.time_s[-1], n)
        out = interp_many(*wx.kernel_args, lat, lon, p, t, np.empty((3, n)))
        np.testing.assert_allclose(out, np.stack(wx.interp(lat, lon, p, t)), rtol=1e-14, atol=1e-12)
        # outside coverage the compiled path gives NaN, never an extrapolated number
        bad = interp_many(*wx.kernel_args, np.array([wx.lat[0] - 1.0]), lon[:1],
                          np.array([wx.levels_pa[-1] * 1.5]), t[:1], np.empty((3, 1)))
        assert np.isnan(bad).all()


def test_netcdf_and_zarr_round_trip(tmp_path, multistep_grib):
    wx = weather.load(multistep_grib)
    ds = wx.to_xarray()
    nc = tmp_path / "wx.nc"
    ds.to_netcdf(nc)
    zr = tmp_path / "wx.zarr"
    ds.to_zarr(zr, mode="w", consolidated=False)
    for path in (nc, zr):
        other = weather.load(path)
        np.testing.assert_array_equal(other.data, wx.data)
        np.testing.assert_array_equal(other.times, wx.times)
        np.testing.assert_array_equal(other.levels_pa, wx.levels_pa)


# ---------------------------------------------------------------- bad input
def test_missing_file():
    with pytest.raises(WeatherError, match="file not found"):
        weather.load("/nonexistent/forecast.grib2")


def test_not_grib(tmp_path):
    p = tmp_path / "notes.grib2"
    p.write_text("this is not a forecast\n" * 10)
    with pytest.raises(WeatherError, match="not a GRIB, NetCDF or zarr file"):
        weather.load(p)
    empty = tmp_path / "empty.grib2"
    empty.write_bytes(b"")
    with pytest.raises(WeatherError, match="empty"):
        weather.load(empty)


def test_truncated_grib(tmp_path):
    src = weather.embedded_forecast_path()
    data = Path(src).read_bytes()
    p = tmp_path / "cut.grib2"
    p.write_bytes(data[: len(data) // 3 + 17])
    with pytest.raises(WeatherError, match="truncated|corrupt|unreadable"):
        weather.load(p)
    head = tmp_path / "head.grib2"
    head.write_bytes(data[:200])
    with pytest.raises(WeatherError):
        weather.load(head)


def test_file_without_uvt(tmp_path):
    import eccodes as ec

    p = tmp_path / "gh.grib2"
    with open(shared_file(GFS1), "rb") as fh, open(p, "wb") as fo:
        for _ in range(400):
            h = ec.codes_grib_new_from_file(fh)
            if h is None:
                break
            if ec.codes_get(h, "shortName") == "gh":
                ec.codes_write(h, fo)
            ec.codes_release(h)
    with pytest.raises(WeatherError, match="no u/v/t on isobaric levels"):
        weather.load(p)


def test_polar_stereographic_refused_by_name():
    with pytest.raises(WeatherError, match="grid type polar_stereographic is not supported; need regular_ll"):
        weather.load(shared_file(CMC))


def test_nan_in_field_refused(tmp_path, multistep_grib):
    ds = weather.load(multistep_grib).to_xarray()
    ds["u"][1, 2, 3, 4] = np.nan
    p = tmp_path / "nan.nc"
    ds.to_netcdf(p)
    with pytest.raises(WeatherError, match=r"U at 300 hPa valid 2011-01-15T15:00:00Z has 1 missing \(NaN\)"):
        weather.load(p)


def test_missing_level_named(embedded):
    with pytest.raises(WeatherError, match="levels_hpa: 275 hPa not in the forecast"):
        weather.load(levels_hpa=[250, 275])


@pytest.mark.parametrize("point, axis", [
    ((91.0, 0.0, 25000.0), "latitude"),
    ((50.0, 0.0, 5000.0), "pressure"),
    ((50.0, 0.0, 80000.0), "pressure"),
    ((50.0, 0.0, np.nan), "pressure"),
])
def test_coverage_errors_name_axis_value_and_range(embedded, point, axis):
    with pytest.raises(WeatherCoverageError) as ei:
        embedded.interp(*point, 0.0)
    assert ei.value.axis == axis
    msg = str(ei.value)
    assert msg.startswith(axis) and "outside the forecast coverage" in msg
    if axis == "pressure" and not np.isnan(point[2]):
        assert "[100.0, 750.0] hPa" in msg


def test_time_coverage_error(multistep_grib):
    wx = weather.load(multistep_grib)
    with pytest.raises(WeatherCoverageError, match=r"time 2011-01-15T18:00:01Z is outside .*"
                       r"\[2011-01-15T12:00:00Z, 2011-01-15T18:00:00Z\]"):
        wx.interp(45.0, -30.0, 25000.0, T_START_S + 6 * 3600 + 1)
    with pytest.raises(WeatherCoverageError, match=r"longitude -120.0 deg is outside .*\[-90.0, 10.0\]"):
        wx.interp(45.0, -120.0, 25000.0, T_START_S)


def test_single_time_is_constant_in_time(embedded):
    a = embedded.interp(45.0, -30.0, 25000.0, 0.0)
    b = embedded.interp(45.0, -30.0, 25000.0, "2030-01-01T00:00Z")
    assert a == b
