import numpy as np
import pytest

from flightopt.errors import ScenarioError
from flightopt.scenario import BUNDLED, bundled_path, load_scenario, parse_scenario
from flightopt.units import NM

DEMO = bundled_path("demo").read_text()


def write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


@pytest.mark.parametrize("name", BUNDLED)
def test_bundled_scenarios_load_and_check(name):
    sc = load_scenario(name)
    g = sc.grid_model()
    assert g.n_seg >= 50 and sc.vertical.eoc_node < g.n_seg


def test_bundled_geometry_matches_the_thesis():
    assert load_scenario("demo").grid_model().n_seg == 60
    swr = load_scenario("swr40").grid_model()
    assert swr.ort_m / NM == pytest.approx(5130.3, abs=0.1) and swr.n_seg + 1 == 104 and swr.max_across == 101
    tsc = load_scenario("tsc601").grid_model()
    assert tsc.n_seg == 55 and tsc.nodes_total == 3056
    assert load_scenario("aal107").grid.earth == "sphere"


def test_demo_fields():
    sc = load_scenario("demo")
    assert sc.aircraft.type == "B77W" and sc.aircraft.backend is None
    assert sc.start.mass_kg == 301800 and sc.start.fuel_kg == 100000
    assert sc.start.time_utc.isoformat() == "2011-01-15T12:00:00+00:00"
    assert sc.vertical.change_nodes == (8, 13, 18, 23, 28, 33, 38, 43, 48) and sc.vertical.eoc_node == 53
    assert sc.vertical.cruise_levels_ft()[[0, -1]].tolist() == [28000, 43000]
    assert sc.cost.ci == 30 and sc.rta.windows == 31 and sc.rta.rta0 == "auto"


def test_mass_from_fractions():
    sc = load_scenario("aal107", check=False)
    mass, fuel = sc.start.masses(oew_kg=167800, max_payload_kg=68000, max_fuel_kg=145000, mtow_kg=351500)
    assert fuel == pytest.approx(0.7 * 145000) and mass == pytest.approx(167800 + 34000 + fuel)
    with pytest.raises(ScenarioError, match="exceeds MTOW"):
        sc.start.masses(oew_kg=167800, max_payload_kg=68000, max_fuel_kg=145000, mtow_kg=250000)


def test_airport_codes(tmp_path):
    text = DEMO.replace("lat = 51.5144\nlon = -1.0188", 'airport = "EGLL"')
    sc = load_scenario(write(tmp_path, text))
    import airportsdata

    rec = airportsdata.load("ICAO")["EGLL"]
    assert sc.endpoints()[0] == pytest.approx((rec["lat"], rec["lon"]), abs=1e-9)
    bad = DEMO.replace("lat = 51.5144\nlon = -1.0188", 'airport = "EGLX"')
    with pytest.raises(ScenarioError, match=r"start: airport code 'EGLX' is not a known ICAO code; close codes: .*EGL"):
        load_scenario(write(tmp_path, bad))


@pytest.mark.parametrize("old, new, match", [
    ("step_nm = 50", "step_nm = 50\nstepnm = 3", r"unknown key 'grid.stepnm'; valid keys here: earth, lateral_step_nm, "
                                                r"max_dev_nm, max_lateral_steps, step_nm"),
    ("ci = 30", "ci = 1200", r"cost.ci: Input should be less than or equal to 999"),
    ("lat = 40.3386", "lat = 95.0", r"end.lat: Input should be less than or equal to 90"),
    ('earth = "wgs84"', 'earth = "flat"', r"grid.earth: Input should be 'wgs84' or 'sphere'"),
    ("cruise_alt_ft = [28000, 43000]", "cruise_alt_ft = [28500, 43000]", r"multiple of 1,000 ft"),
    ("eoc_node = 53", "eoc_node = 45", r"the last change node 48 must be before eoc_node 45"),
    ("eoc_node = 53", "eoc_node = 70", r"vertical.eoc_node = 70 must be < 60"),
    ("time_utc = 2011-01-15T12:00:00Z", "time_utc = 2011-01-15T12:00:00", r"time_utc needs a time zone"),
    ("fuel_kg = 100000", "fuel_kg = 400000", r"fuel_kg 400000 must be less than mass_kg 301800"),
    ("windows = 31", "windows = 30", r"windows = 30 must be odd"),
    ('[aircraft]\ntype = "B77W"', '[aircraft]\ntype = "B77W"\nbackend = "bada3"', r"aircraft.backend"),
])
def test_wrong_fields_name_field_and_allowed_values(tmp_path, old, new, match):
    assert old in DEMO
    with pytest.raises(ScenarioError, match=match) as ei:
        load_scenario(write(tmp_path, DEMO.replace(old, new)))
    assert "\n" not in str(ei.value)


def test_end_equals_start(tmp_path):
    text = DEMO.replace("lat = 40.3386\nlon = -73.8018", "lat = 51.5144\nlon = -1.0188")
    with pytest.raises(ScenarioError, match="end point equals the start point|shorter than two segments"):
        load_scenario(write(tmp_path, text))


def test_weather_that_does_not_cover_the_grid(tmp_path):
    from flightopt.weather.synthetic import moving_jet, write_grib2

    t0 = np.datetime64("2011-01-15T12:00", "s")
    write_grib2(str(tmp_path / "small.grib2"), [t0], [150, 250, 300, 700], np.arange(70.0, 19.0, -1.0),
                np.arange(-40.0, 6.0, 1.0), moving_jet(float(t0.astype(np.int64))))
    text = DEMO.replace('files = ["embedded"]', 'files = ["small.grib2"]')
    with pytest.raises(ScenarioError, match=r"weather.files: the forecast does not cover the flight: longitude -\d+\.\d+ deg is outside the forecast coverage \[-40.0, "):
        load_scenario(write(tmp_path, text))
    # pressure: the template's 43,000 ft is above the 200 hPa top level
    write_grib2(str(tmp_path / "low.grib2"), [t0], [200, 250, 300, 700], np.arange(70.0, 19.0, -1.0),
                np.arange(-90.0, 11.0, 1.0), moving_jet(float(t0.astype(np.int64))))
    text = DEMO.replace('files = ["embedded"]', 'files = ["low.grib2"]')
    with pytest.raises(ScenarioError, match=r"pressure 16\d\.\d+ hPa is outside the forecast coverage \[200.0, 700.0\]"):
        load_scenario(write(tmp_path, text))


def test_missing_weather_file(tmp_path):
    text = DEMO.replace('files = ["embedded"]', 'files = ["nope.grib2"]')
    with pytest.raises(Exception, match="nope.grib2: file not found"):
        load_scenario(write(tmp_path, text))


def test_not_toml_and_missing_file(tmp_path):
    with pytest.raises(ScenarioError, match="not valid TOML"):
        parse_scenario("this is = = not toml", "x.toml")
    with pytest.raises(ScenarioError, match="no such scenario file, and not a bundled scenario"):
        load_scenario(str(tmp_path / "none.toml"))


def test_lateral_plans_checked(tmp_path):
    sc = load_scenario("tsc601")
    assert [p.name for p in sc.lateral_plans] == ["track1", "track2"]
    assert all(len(p.offsets) == 56 for p in sc.lateral_plans)
    text = bundled_path("tsc601").read_text().replace("offsets = [0, 2, 4, 6, 6,", "offsets = [0, 2, 5, 6, 6,")
    with pytest.raises(ScenarioError, match="lateral_plans.track1: offsets must"):
        load_scenario(write(tmp_path, text))
