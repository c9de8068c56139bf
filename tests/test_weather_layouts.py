"""Weather as users hold it (#23): the same field written in the layouts of cfgrib's output, ERA5 from the new
and the legacy CDS and an ensemble gives the same interpolated values (1e-6) as flightopt's own layout; ensemble
members are chosen with `member` (refused, naming the members, without one). The datasets are generated here
with the products' dimension, coordinate and attribute names."""

import numpy as np
import pytest
import xarray as xr

from flightopt import weather
from flightopt.errors import WeatherError


@pytest.fixture(scope="module")
def base():
    wx = weather.load(None, bbox=(35.0, -80.0, 65.0, 10.0))
    return wx


def _vars(wx, dims, extra=None):
    T, U, V = (wx.data[k] for k in range(3))                  # (time, level, lat, lon)
    def arr(a):
        return a if extra is None else extra(a)
    return {"t": (dims, arr(T), {"units": "K", "standardName": "air_temperature"}),
            "u": (dims, arr(U), {"units": "m s**-1"}), "v": (dims, arr(V), {"units": "m s**-1"})}


def _same(wx, other):
    lat = np.array([40.0, 51.3, 58.7, 62.0])
    lon = np.array([-70.0, -30.5, -5.2, 5.0])
    p = np.array([25000.0, 30000.0, 21000.0, 45000.0])
    t = float(wx.times[0].astype("datetime64[s]").astype(np.int64))
    a, b = wx.interp(lat, lon, p, t), other.interp(lat, lon, p, t)
    for x, y in zip(a, b):
        np.testing.assert_allclose(x, y, atol=1e-6, rtol=0)


def _cfgrib(wx, p):
    """``wx`` as cfgrib's output written with to_netcdf (a ``step`` dimension, ``valid_time`` along it)."""
    ref = wx.times[0].astype("datetime64[ns]")
    ds = xr.Dataset(
        {k: (("step",) + v[0][1:], v[1], v[2]) for k, v in _vars(wx, ("time", "isobaricInhPa", "latitude",
                                                                           "longitude")).items()},
        coords={"time": ref, "step": ("step", [np.timedelta64(0, "ns")]),
                "valid_time": ("step", [ref]), "isobaricInhPa": ("isobaricInhPa", wx.levels_pa / 100.0,
                                                                 {"units": "hPa"}),
                "latitude": wx.lat, "longitude": wx.lon_axis})
    ds.to_netcdf(p)
    return p


def test_cfgrib_output_with_a_step_dimension(base, tmp_path):
    _same(base, weather.load(str(_cfgrib(base, tmp_path / "cfgrib.nc"))))


def _era5_new(wx, p):
    """``wx`` written as ERA5 from the new CDS writes it (valid_time, pressure_level, number/expver coordinates)."""
    vt = wx.times.astype("datetime64[ns]")
    ds = xr.Dataset(_vars(wx, ("valid_time", "pressure_level", "latitude", "longitude")),
                    coords={"valid_time": vt, "pressure_level": ("pressure_level", wx.levels_pa / 100.0,
                                                                 {"units": "hPa"}),
                            "latitude": wx.lat, "longitude": wx.lon_axis, "number": 0,
                            "expver": ("valid_time", np.array(["0001"] * vt.size))})
    ds.to_netcdf(p)
    return p


def test_era5_new_cds_netcdf(base, tmp_path):
    _same(base, weather.load(str(_era5_new(base, tmp_path / "era5_new.nc"))))


def ecmwf_open_data(path, first_lon=180.0, steps=(0,)):
    """The embedded field as ECMWF open data holds it: centre ecmf, CCSDS packing (32 bits: the values of the
    file), longitudes from ``first_lon`` (GRIB2 stores -180 as 180), and a parameter flightopt does not read
    (relative humidity) beside each temperature."""
    import eccodes as ec

    from flightopt.weather.grid import embedded_forecast_path

    ec.codes_grib_multi_support_on()
    try:
        with open(embedded_forecast_path(), "rb") as fh, open(path, "wb") as out:
            while (h := ec.codes_grib_new_from_file(fh)) is not None:
                ni = ec.codes_get(h, "Ni")
                vals = ec.codes_get_values(h).reshape(-1, ni)
                c = ec.codes_clone(h)
                ec.codes_set(c, "centre", "ecmf")
                ec.codes_set(c, "packingType", "grid_ccsds")
                ec.codes_set(c, "bitsPerValue", 32)
                ec.codes_set(c, "longitudeOfFirstGridPointInDegrees", first_lon % 360.0)
                ec.codes_set(c, "longitudeOfLastGridPointInDegrees", (first_lon - 360.0 / ni) % 360.0)
                ec.codes_set_values(c, np.roll(vals, -int(round(first_lon / 360.0 * ni)) % ni, axis=1).ravel())
                step0 = ec.codes_get(h, "forecastTime")
                for st in steps:                    # later forecast steps [h], the same field at each
                    ec.codes_set(c, "forecastTime", int(step0 + st))
                    ec.codes_write(c, out)
                if ec.codes_get(h, "shortName") == "t":
                    g = ec.codes_clone(c)
                    ec.codes_set(g, "paramId", 157)
                    ec.codes_write(g, out)
                    ec.codes_release(g)
                ec.codes_release(c)
                ec.codes_release(h)
    finally:
        ec.codes_grib_multi_support_off()
    return path


@pytest.mark.parametrize("first_lon", [180.0, -180.0])
def test_ecmwf_open_data_ccsds_from_180(tmp_path, first_lon):
    import eccodes as ec

    from flightopt.weather import gribio

    p = ecmwf_open_data(tmp_path / "ecmwf.grib2", first_lon, steps=(0, 6, 12))
    t0 = weather.load(None).times[0].astype("datetime64[s]")
    assert sorted(set(gribio.valid_times(str(p)))) == [t0 + np.timedelta64(h, "h") for h in (0, 6, 12)]
    assert weather.load(str(p)).times.size == 3
    with open(p, "rb") as fh:
        h = ec.codes_grib_new_from_file(fh)
        assert ec.codes_get(h, "packingType") == "grid_ccsds" and ec.codes_get(h, "centre") == "ecmf"
        ec.codes_release(h)
    wx, emb = weather.load(str(p)), weather.load(None)
    assert wx.levels_pa.size == emb.levels_pa.size
    _same(emb, wx)
    t = emb.time_s[0]
    for lat, lon in ((-33.9, 151.2), (21.3, -157.9), (64.0, 179.9), (0.0, -180.0)):    # both sides of 180
        for a, b in zip(emb.interp(lat, lon, 25000.0, t), wx.interp(lat, lon, 25000.0, t)):
            assert abs(float(a) - float(b)) < 1e-6


def test_the_same_optimum_in_every_layout(tmp_path):
    """The demo flight optimised (GA, seed 1) in the embedded GRIB and the same field as ECMWF open data (CCSDS,
    from 180 E), ERA5 NetCDF from the new and the legacy CDS and cfgrib's output: the same plan and total cost
    (the legacy file holds the field twice, 12 h apart, as ERA5 and ERA5T: the flight sees the same values)."""
    from pathlib import Path

    from flightopt import simulate
    from flightopt.optimize import ga
    from flightopt.scenario import load_scenario

    emb = weather.load(None)
    files = {"ecmwf": ecmwf_open_data(tmp_path / "ecmwf.grib2"), "era5": _era5_new(emb, tmp_path / "era5.nc"),
             "cfgrib": _cfgrib(emb, tmp_path / "cfgrib.nc"), "era5_legacy": _era5_legacy(emb, tmp_path / "legacy.nc")}
    text = Path(load_scenario("demo").source).read_text()
    out = {}
    for name, f in [("embedded", None), *files.items()]:
        toml = text if f is None else text.replace('files = ["embedded"]', f'files = ["{f}"]')
        (tmp_path / f"{name}.toml").write_text(toml)
        ctx = simulate.context(load_scenario(str(tmp_path / f"{name}.toml")))
        r = ga.run(ctx, 30.0, ga.GASettings(generations=40), seed=1)
        out[name] = (r.best_cost, tuple(r.best_lat), tuple(r.best_vert))
    for name in ("era5", "cfgrib", "era5_legacy"):                          # the same values: the same bits
        assert out[name] == out["embedded"], name
    assert out["ecmwf"][1:] == out["embedded"][1:]                             # the same plan
    assert abs(out["ecmwf"][0] - out["embedded"][0]) < 1e-6                    # values equal to 5e-14


def _era5_legacy(wx, p):
    """``wx`` (held for two times 12 h apart) as the legacy CDS's grib_to_netcdf writes it: level units millibars,
    an expver dimension with ERA5 (1) for the first time and ERA5T (5) for the recent one."""
    t0 = wx.times[0].astype("datetime64[ns]")
    times = np.array([t0, t0 + np.timedelta64(12, "h")])

    def two_expvers(a):
        full = np.concatenate([a, a])                          # (time, level, lat, lon)
        out = np.full((2, 2) + a.shape[1:], np.nan)
        out[0, 0] = full[0]                                    # ERA5 (expver 1): the first time
        out[1, 1] = full[1]                                    # ERA5T (expver 5): the recent one
        return out

    ds = xr.Dataset(_vars(wx, ("time", "expver", "level", "latitude", "longitude"), two_expvers),
                    coords={"time": times, "expver": [1, 5],
                            "level": ("level", (wx.levels_pa / 100.0).astype(np.int32), {"units": "millibars"}),
                            "latitude": wx.lat, "longitude": wx.lon_axis})
    ds.to_netcdf(p)
    return p


def test_era5_legacy_netcdf_with_expver_and_millibars(base, tmp_path):
    wx = weather.load(str(_era5_legacy(base, tmp_path / "era5_legacy.nc")))
    assert wx.times.size == 2 and np.isfinite(wx.data).all()
    _same(base, wx)


def test_ensembles_need_a_member(base, tmp_path):
    def members(a):
        return np.stack([a + 0.0, a + 1.0, a + 2.0])            # member k: every value + k
    ds = xr.Dataset(_vars(base, ("number", "time", "level", "latitude", "longitude"), members),
                    coords={"number": [0, 1, 2], "time": base.times.astype("datetime64[ns]"),
                            "level": ("level", base.levels_pa / 100.0, {"units": "hPa"}),
                            "latitude": base.lat, "longitude": base.lon_axis})
    p = tmp_path / "ens.nc"
    ds.to_netcdf(p)
    with pytest.raises(WeatherError, match="ensemble of 3 members .*--member"):
        weather.load(str(p))
    m0, m2 = weather.load(str(p), member=0), weather.load(str(p), member=2)
    _same(base, m0)
    np.testing.assert_allclose(m2.data - m0.data, 2.0, atol=1e-9)
    with pytest.raises(WeatherError, match="no ensemble member 7"):
        weather.load(str(p), member=7)
    with pytest.raises(WeatherError, match="not an ensemble"):
        weather.load(None, member=1)


def test_grib_ensembles_by_perturbation_number(tmp_path):
    """ECMWF ENS / GEFS style GRIB2 (product definition template 1, perturbationNumber): one member is read."""
    import eccodes as ec

    from flightopt.weather.grid import embedded_forecast_path

    p = tmp_path / "ens.grib2"
    ec.codes_grib_multi_support_on()
    try:
        with open(embedded_forecast_path(), "rb") as fh, open(p, "wb") as out:
            while True:
                h = ec.codes_grib_new_from_file(fh)
                if h is None:
                    break
                for m in (0, 1, 2):
                    c = ec.codes_clone(h)
                    ec.codes_set(c, "productDefinitionTemplateNumber", 1)
                    ec.codes_set(c, "perturbationNumber", m)
                    ec.codes_set(c, "numberOfForecastsInEnsemble", 3)
                    ec.codes_write(c, out)
                    ec.codes_release(c)
                ec.codes_release(h)
    finally:
        ec.codes_grib_multi_support_off()
    with pytest.raises(WeatherError, match=r"ensemble of 3 members \(number 0 \.\. 2\)"):
        weather.load(str(p))
    one = weather.load(str(p), member=1)
    np.testing.assert_array_equal(one.data, weather.load(None).data)
    with pytest.raises(WeatherError, match="no ensemble member 5"):
        weather.load(str(p), member=5)


def test_member_on_the_command_line_and_in_a_scenario(base, tmp_path):
    from click.testing import CliRunner

    from flightopt.cli import cli
    from flightopt.scenario import load_scenario

    r = CliRunner().invoke(cli, ["optimize", "--scenario", "demo", "--member", "1", "--generations", "2",
                                 "--out", str(tmp_path / "o")])
    assert r.exit_code == 2 and "not an ensemble" in r.output
    ds = xr.Dataset(_vars(base, ("number", "time", "level", "latitude", "longitude"),
                          lambda a: np.stack([a, a + 1.0])),
                    coords={"number": [0, 1], "time": base.times.astype("datetime64[ns]"),
                            "level": ("level", base.levels_pa / 100.0, {"units": "hPa"}),
                            "latitude": base.lat, "longitude": base.lon_axis})
    ds.to_netcdf(tmp_path / "ens.nc")
    from pathlib import Path

    text = Path(load_scenario("demo").source).read_text()
    toml = text.replace('files = ["embedded"]', 'files = ["ens.nc"]\nmember = 1')
    assert "member = 1" in toml
    (tmp_path / "s.toml").write_text(toml)
    sc = load_scenario(str(tmp_path / "s.toml"))
    wx = sc.load_weather(sc.grid_model())
    t = float(base.times[0].astype("datetime64[s]").astype(np.int64))
    T1 = wx.interp(50.0, -30.0, 25000.0, t)[0]
    T0 = base.interp(50.0, -30.0, 25000.0, t)[0]
    assert sc.weather.member == 1 and float(T1 - T0) == pytest.approx(1.0, abs=1e-9)     # member 1 = base + 1
    from flightopt.cli._helpers import scenario_of

    sc0 = scenario_of({"scenario_name": str(tmp_path / "s.toml"), "member": 0})      # --member on the command line
    T = sc0.load_weather(sc0.grid_model()).interp(50.0, -30.0, 25000.0, t)[0]
    assert sc0.weather.member == 0 and float(T - T0) == pytest.approx(0.0, abs=1e-9)


def test_only_the_levels_a_flight_needs_are_decoded(tmp_path):
    """A scenario decodes the levels bracketing its pressures only, with the same values as a full read."""
    from flightopt.scenario import load_scenario
    from flightopt.weather.gribio import bracket_levels

    assert bracket_levels([10000, 15000, 20000, 70000, 75000], (16000, 69000)) == [15000, 20000, 70000]
    assert bracket_levels([20000, 30000], (10000, 90000)) == [20000, 30000]
    assert bracket_levels([20000, 30000], None) == [20000, 30000]
    sc = load_scenario("demo")
    g = sc.grid_model()
    part = sc.load_weather(g)
    full = weather.load(None)
    lo, hi = sc.pressure_range_pa()
    assert part.levels_pa.size < full.levels_pa.size and part.levels_pa.min() <= lo and part.levels_pa.max() >= hi
    la, lo_, _ = 50.0, -30.0, None
    t = float(full.times[0].astype("datetime64[s]").astype(np.int64))
    for p in (lo, 25000.0, 41000.0, hi):
        for a, b in zip(part.interp(la, lo_, p, t), full.interp(la, lo_, p, t)):
            assert float(a) == float(b)


def test_weather_info_shows_what_a_read_of_an_area_and_levels_decodes():
    import json as _json

    from click.testing import CliRunner

    from flightopt.cli import cli

    r = CliRunner().invoke(cli, ["weather", "info", "--bbox", "40,-75,60,0", "--levels", "200,250,300", "--json"])
    assert r.exit_code == 0, r.output
    info = _json.loads(r.output)
    assert sorted(info["levels_hpa"]) == [200, 250, 300]
    assert info["lat"][0] == 40 and info["lat"][1] == 60
    for args, msg in ((["--levels", "333"], "none of the levels 333 hPa"), (["--bbox", "1,2"], "need 4 finite"),
                      (["--bbox", "60,0,40,10"], "LAT_MIN < LAT_MAX"), (["--levels", "x"], "comma-separated")):
        r = CliRunner().invoke(cli, ["weather", "info", *args])
        assert r.exit_code == 2 and msg in r.output, (args, r.output)


ECMWF = __import__("pathlib").Path(__file__).resolve().parent / "data" / "ecmwf"


@pytest.mark.parametrize("name, times, missing, first", [
    ("multi_param_on_multi_dims.grib", ["2018-04-04T12", "2018-04-05T00", "2018-04-05T12", "2018-04-06T00"], "V",
     "2018-04-04T12:00:00Z"),
    ("uv_on_different_levels.grib", ["2017-10-18T18", "2017-10-19T00"], "T", "2017-10-18T18:00:00Z"),
])
def test_real_ecmwf_multi_step_grib1(name, times, missing, first):
    """The real ECMWF samples (GRIB1, 5 deg, runs at 12 UTC with steps 0-36 h / 6-12 h): their step axes decode
    to the valid times run + step, and the variable each lacks is named with the first valid time."""
    from flightopt.weather import gribio

    vt = sorted(set(gribio.valid_times(str(ECMWF / name))))
    assert vt == [np.datetime64(t, "s") for t in times]
    with pytest.raises(WeatherError, match=f"variable {missing} missing at valid time {first}"):
        weather.load(str(ECMWF / name))


def test_netcdf_and_zarr_times_stack_within_and_across_files(base, tmp_path):
    """Several valid times from the xarray readers: two ERA5 NetCDF files 6 h apart (the second +1 everywhere)
    stack into one forecast, and the same two times in one zarr store read the same."""
    t0 = base.times[0].astype("datetime64[ns]")

    def era5(times, add):
        return xr.Dataset(_vars(base, ("valid_time", "pressure_level", "latitude", "longitude"),
                                lambda a: np.concatenate([a + add] * len(times))),
                          coords={"valid_time": np.array(times), "latitude": base.lat, "longitude": base.lon_axis,
                                  "pressure_level": ("pressure_level", base.levels_pa / 100.0, {"units": "hPa"})})

    a, b = tmp_path / "a.nc", tmp_path / "b.nc"
    era5([t0], 0.0).to_netcdf(a)
    era5([t0 + np.timedelta64(6, "h")], 1.0).to_netcdf(b)
    both = weather.load([str(a), str(b)])
    assert both.times.size == 2
    z = tmp_path / "both.zarr"
    both_ds = xr.concat([era5([t0], 0.0), era5([t0 + np.timedelta64(6, "h")], 1.0)], dim="valid_time")
    both_ds.to_zarr(z, mode="w", consolidated=False)
    store = weather.load(str(z))
    t_mid = float(base.times[0].astype("datetime64[s]").astype(np.int64)) + 3 * 3600.0
    want = base.interp(50.0, -30.0, 25000.0, float(base.times[0].astype("datetime64[s]").astype(np.int64)))[0] + 0.5
    for wx in (both, store):
        assert float(wx.interp(50.0, -30.0, 25000.0, t_mid)[0]) == pytest.approx(float(want), abs=1e-6)
