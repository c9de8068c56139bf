import numpy as np
import pytest

from flightopt import weather
from flightopt.errors import WeatherCoverageError
from flightopt.scenario import load_scenario
from flightopt.weather import adm
from flightopt.weather.interp import interp_many

from conftest import T_START_S


@pytest.fixture(scope="module")
def grid_and_wx(multistep_grib):
    sc = load_scenario("tsc601", check_weather=False)
    g = sc.grid_model(max_dev_nm=250.0, lateral_step_nm=20.0, max_lateral_steps=1)
    return g, weather.load(multistep_grib)


LEVELS_FT = [29000.0, 30000.0, 33000.0, 36000.0]


def check_times(wx):
    ts = wx.time_s
    inner = [ts[m] + (ts[m + 1] - ts[m]) * np.arange(1, 11) / 11.0 for m in range(ts.size - 1)]
    return np.concatenate([ts] + inner)


@pytest.mark.parametrize("direct", [True, False])
def test_adm_equals_4d_interpolation_at_every_node_and_time(grid_and_wx, direct):
    g, wx = grid_and_wx
    a = adm.build_for_grid(wx, g, LEVELS_FT, direct=direct)
    assert a.d0.shape == (g.nodes_total, len(LEVELS_FT), wx.times.size - 1, 3)
    la, lo = g.node_latlon()
    t = check_times(wx)
    node = np.repeat(np.arange(la.size), t.size)
    tt = np.tile(t, la.size)
    levels = adm.levels_from_alt_ft(LEVELS_FT)
    for lv in range(len(LEVELS_FT)):
        got = np.stack(a.lookup(node, lv, tt))
        ref = np.stack(wx.interp(la[node], lo[node], levels[lv], tt))
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-10)


def test_direct_and_via_4d_constructions_agree(grid_and_wx):
    g, wx = grid_and_wx
    a = adm.build_for_grid(wx, g, LEVELS_FT)
    b = adm.build_for_grid(wx, g, LEVELS_FT, direct=False)
    np.testing.assert_allclose(a.d0, b.d0, rtol=0, atol=1e-10)
    np.testing.assert_allclose(a.dm, b.dm, rtol=0, atol=1e-14)
    assert a.nbytes == 2 * g.nodes_total * len(LEVELS_FT) * 3 * (wx.times.size - 1) * 8


def test_compiled_lookup_equals_vectorised(grid_and_wx):
    g, wx = grid_and_wx
    a = adm.build_for_grid(wx, g, LEVELS_FT)
    rng = np.random.default_rng(4)
    n = 5000
    node = rng.integers(0, g.nodes_total, n)
    lev = rng.integers(0, len(LEVELS_FT), n)
    t = rng.uniform(wx.time_s[0], wx.time_s[-1], n)
    out = adm.adm_many(*a.kernel_args, node, lev, t, np.empty((3, n)))
    np.testing.assert_allclose(out, np.stack(a.lookup(node, lev, t)), rtol=1e-15, atol=1e-12)
    # and equals the compiled 4D path
    la, lo = g.node_latlon()
    ref = interp_many(*wx.kernel_args, la[node], lo[node], adm.levels_from_alt_ft(LEVELS_FT)[lev], t, np.empty((3, n)))
    np.testing.assert_allclose(out, ref, rtol=0, atol=1e-10)
    # outside the window the compiled lookup gives NaN
    bad = adm.adm_many(*a.kernel_args, node[:1], lev[:1], np.array([wx.time_s[-1] + 1.0]), np.empty((3, 1)))
    assert np.isnan(bad).all()


def test_time_window_selects_intervals(grid_and_wx):
    g, wx = grid_and_wx
    a = adm.build_for_grid(wx, g, [30000.0], t_window=(T_START_S + 3600.0, T_START_S + 3 * 3600.0 + 60.0))
    assert a.t_start.tolist() == [T_START_S, T_START_S + 3 * 3600.0]
    assert (a.t_lo, a.t_hi) == (T_START_S, T_START_S + 6 * 3600.0)
    with pytest.raises(WeatherCoverageError, match="time"):
        a.lookup(0, 0, T_START_S + 7 * 3600.0)
    with pytest.raises(WeatherCoverageError, match="time"):
        adm.build_for_grid(wx, g, [30000.0], t_window=(T_START_S, T_START_S + 7 * 3600.0))


def test_single_time_forecast_gives_dm_zero():
    sc = load_scenario("demo", check_weather=False)
    g = sc.grid_model()
    wx = sc.load_weather(g)
    a = adm.build_for_grid(wx, g, sc.vertical.cruise_levels_ft())
    assert a.t_start.size == 1 and np.all(a.dm == 0.0) and a.t_lo == -np.inf
    la, lo = g.node_latlon()
    p = adm.levels_from_alt_ft([35000.0])[0]
    lv = 7   # 35,000 ft
    ref = np.stack(wx.interp(la, lo, p, 0.0))
    got = np.stack(a.lookup(np.arange(la.size), lv, 1.0e9))
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-10)


def test_levels_outside_forecast_refused(grid_and_wx):
    g, wx = grid_and_wx
    with pytest.raises(WeatherCoverageError, match="pressure"):
        adm.build_for_grid(wx, g, [45000.0])
