"""The one-call API (flightopt.plan_flight / rta_options), the TOML-free CLI,
weather.from_xarray, the workflows layer and the layouts it relies on."""

import json

import numpy as np
import pytest
from click.testing import CliRunner

import flightopt
from flightopt.cli import cli
from flightopt.errors import ScenarioError

FLIGHT = dict(aircraft="B77W", origin="EGLL", destination="KJFK", departure="2011-01-15T12:00Z",
              mass_kg=301800, fuel_kg=100000, ci=30)


@pytest.fixture(scope="module")
def result():
    return flightopt.plan_flight(**FLIGHT, generations=30)


def test_plan_flight_returns_plan_summary_and_trajectory(result, tmp_path):
    s = result.summary
    assert s["valid"] and s["total_cost_kg"] == pytest.approx(s["fuel_kg"] + 30 * s["time_s"] / 60)
    tr = result.trajectory
    for col in ("timestamp", "latitude", "longitude", "altitude", "tas", "groundspeed", "mach", "mass",
                "fuel_flow", "air_temperature", "eastward_wind", "northward_wind"):
        assert col in tr.columns
    assert str(tr["timestamp"].dt.tz) == "UTC" and tr["timestamp"].iloc[0].isoformat() == "2011-01-15T12:00:00+00:00"
    assert tr["altitude"].iloc[0] == pytest.approx(10000.0) and tr["altitude"].max() >= 30000
    assert (np.diff(tr["mass"]) <= 0).all() and 200 < tr["air_temperature"].min() < tr["air_temperature"].max() < 300
    gj = result.to_geojson()
    assert gj["geometry"]["type"] == "LineString" and gj["properties"]["total_cost_kg"] == s["total_cost_kg"]
    nav = result.navlog
    assert list(nav.columns)[:4] == ["waypoint", "lat", "lon", "fl"] and nav["fuel_used_kg"].iloc[-1] > 0
    assert s["atc_route"].split()[1] == nav["waypoint"].iloc[0]
    result.write(str(tmp_path))
    assert json.loads((tmp_path / "summary.json").read_text())["total_cost_kg"] == pytest.approx(s["total_cost_kg"])


def test_plan_flight_same_seed_same_result(result):
    again = flightopt.plan_flight(**FLIGHT, generations=30)
    assert again.summary["total_cost_kg"] == result.summary["total_cost_kg"]
    assert again.plan == result.plan


def test_xarray_weather_gives_the_same_optimum(result):
    """The embedded forecast handed over as an xarray Dataset: same interpolated values, same optimum."""
    import xarray as xr

    from flightopt import weather

    wx = weather.load()
    ds = xr.Dataset({v: (("time", "level", "latitude", "longitude"), wx.data[k][:, :, :, :wx.lon.size])
                     for k, v in enumerate(("t", "u", "v"))},
                    coords={"time": wx.times, "level": ("level", wx.levels_pa / 100.0, {"units": "hPa"}),
                            "latitude": wx.lat, "longitude": wx.lon})
    for k, v in enumerate(("t", "u", "v")):
        ds[v].attrs["units"] = "K" if v == "t" else "m s**-1"
    wx2 = weather.from_xarray(ds)
    pts = (np.array([51.5, 45.0]), np.array([-1.0, -40.0]), np.array([25000.0, 30000.0]), wx.time_s[0])
    np.testing.assert_allclose(np.array(wx2.interp(*pts)), np.array(wx.interp(*pts)), atol=1e-6)
    r = flightopt.plan_flight(**FLIGHT, weather=ds, generations=30)
    assert r.summary["total_cost_kg"] == pytest.approx(result.summary["total_cost_kg"], abs=1e-6)


def test_rta_options_one_row_per_window():
    r = flightopt.rta_options(**FLIGHT, windows=3, generations=20)
    assert list(r.table["k"]) == [0, 1, 2] and len(r.plans) == 3
    assert r.summary["windows"] == 3 and set(r.table["status"]) <= {"filled", "unreachable", "not found"}


def test_bad_flight_is_a_typed_error():
    with pytest.raises(ScenarioError, match="ZZZZ"):
        flightopt.plan_flight(**dict(FLIGHT, destination="ZZZZ"), generations=1)


def test_toml_free_cli_matches_the_api(result, tmp_path):
    args = ["optimize", "--from", "EGLL", "--to", "KJFK", "--aircraft", "B77W", "--departure", "2011-01-15T12:00Z",
            "--mass-kg", "301800", "--fuel-kg", "100000", "--ci", "30", "--generations", "30", "--no-plots",
            "--out", tmp_path / "o"]
    r = CliRunner().invoke(cli, list(map(str, args)))
    assert r.exit_code == 0, r.output
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["total_cost_kg"] == pytest.approx(result.summary["total_cost_kg"], abs=1e-6)
    r = CliRunner().invoke(cli, ["optimize", "--from", "EGLL", "--out", str(tmp_path / "p")])
    assert r.exit_code == 2 and r.stderr.strip() == ("error: --from needs --to, --aircraft, --departure, --mass-kg, "
                                                     "--fuel-kg too")


def test_reasons_are_one_enum():
    from flightopt.simulate.layout import REASONS, Reason, reason_text

    assert reason_text(int(Reason.FUEL)) == "needs more fuel than on board" == REASONS[4]
    assert reason_text(99) == "unknown" and len(Reason) == len(REASONS)


def test_population_split_rule():
    from flightopt.workflows.optimize import ga_settings, population_split

    assert population_split(30) == {"children": 16, "mutants": 6, "randoms": 6}
    for n in (6, 7, 30, 61, 1000):
        st = ga_settings(n)
        assert st.elites + st.children + st.mutants + st.randoms == n and st.children % 2 == 0


def test_tracks_from_dataframe_reads_a_trajectory(result):
    from flightopt import tracks

    tr = tracks.from_dataframe(result.trajectory, name="optimum")
    assert tr.meta["source"] == "traffic" and tr.n == len(result.trajectory)
    np.testing.assert_allclose(tr.alt_ft, result.trajectory["altitude"])
    assert tr.time_s[0] == pytest.approx(result.trajectory["timestamp"].iloc[0].timestamp())
    import pandas as pd

    from flightopt.errors import TrackError
    with pytest.raises(TrackError, match="optimum: columns .* match no track format"):
        tracks.from_dataframe(pd.DataFrame({"x": [1, 2]}), name="optimum")


def test_backend_registry_feeds_validation_choices_and_dispatch():
    from flightopt import aircraft, backends
    from flightopt.aircraft import kernels
    from flightopt.cli.aircraft_cmds import aircraft_info
    from flightopt.errors import AircraftError

    assert aircraft.BACKENDS == backends.NAMES == ("ps", "openap", "bada4")
    assert kernels.BACKEND_IDS == {n: b.id for n, b in backends.REGISTRY.items()}
    with pytest.raises(AircraftError, match="backend 'xx' is not available; choose one of ps, openap, bada4"):
        backends.get("xx")
    with pytest.raises(AircraftError, match="backend id 7 is not registered"):
        backends.by_id(7)
    ac = aircraft.load("B77W")
    assert ac.backend_id == backends.get("ps").id
    import dataclasses
    with pytest.raises(AircraftError, match="backend 'nosuch'"):
        dataclasses.replace(ac, backend="nosuch").backend_id       # no silent run of another backend's physics
    choice = next(p for p in aircraft_info.params if p.name == "backend").type
    assert tuple(choice.choices) == backends.NAMES


def test_objective_is_one_function():
    from flightopt.objective import ga_penalty, rta_penalty, total_cost

    assert total_cost(50_000.0, 3600.0, 30.0) == 50_000.0 + 30.0 * 60.0
    np.testing.assert_allclose(total_cost(np.array([1.0, 2.0]), np.array([60.0, 120.0]), 10.0), [11.0, 22.0])
    assert ga_penalty(100_000.0, -30.0) == 2.0 * 100_000.0 + 30.0 * 48.0 * 60.0
    assert rta_penalty(100_000.0, 25_000.0) == (150_000.0, 75_000.0)
