"""Ensembles (#23): `rta --ensemble` flies each window's plan through every
member; confidence = the share of members arriving inside the window, checked
here against each member flown on its own. The ensemble is generated from the
embedded GFS field, ECMWF ENS style (GRIB2 product definition template 1,
perturbationNumber), member k with the u wind shifted by a known amount."""

from __future__ import annotations

import csv
import json

import eccodes as ec
import numpy as np
import pytest
from click.testing import CliRunner

from flightopt import simulate, weather
from flightopt.cli import cli
from flightopt.errors import WeatherError
from flightopt.plan import FlightPlan
from flightopt.scenario import bundled_path, load_scenario
from flightopt.weather.grid import embedded_forecast_path


def ensemble_grib(path, du=(0.0, 0.1, -0.1, 6.0)):
    ec.codes_grib_multi_support_on()
    try:
        with open(embedded_forecast_path(), "rb") as fh, open(path, "wb") as out:
            while (h := ec.codes_grib_new_from_file(fh)) is not None:
                for m, d in enumerate(du):
                    c = ec.codes_clone(h)
                    ec.codes_set(c, "productDefinitionTemplateNumber", 1)
                    ec.codes_set(c, "perturbationNumber", m)
                    ec.codes_set(c, "numberOfForecastsInEnsemble", len(du))
                    if d and ec.codes_get(c, "shortName") == "u":
                        ec.codes_set_values(c, ec.codes_get_values(c) + d)
                    ec.codes_write(c, out)
                    ec.codes_release(c)
                ec.codes_release(h)
    finally:
        ec.codes_grib_multi_support_off()
    return path


@pytest.fixture(scope="module")
def ens_scenario(tmp_path_factory):
    d = tmp_path_factory.mktemp("ens")
    ensemble_grib(d / "ens.grib2")
    toml = bundled_path("demo").read_text().replace('files = ["embedded"]', 'files = ["ens.grib2"]')
    (d / "s.toml").write_text(toml)
    return d / "s.toml"


def test_members_are_listed_and_the_embedded_field_is_not_an_ensemble(ens_scenario):
    assert weather.members(str(ens_scenario.parent / "ens.grib2")) == [0, 1, 2, 3]
    assert weather.members(None) == []


def test_rta_ensemble_confidence_matches_each_member_flown_alone(ens_scenario, tmp_path):
    out = tmp_path / "r"
    # without the local search: it moves arrivals to within a fraction of a second of a window's edge, and the
    # windows below are rebuilt from rta_options.csv's whole-second UTC times
    r = CliRunner().invoke(cli, ["rta", "--scenario", str(ens_scenario), "--windows", "5", "--window-s", "60",
                                 "--generations", "40", "--ensemble", "--no-polish", "--out", str(out)])
    assert r.exit_code == 0, r.output
    s = json.loads((out / "summary.json").read_text())["ensemble"]
    assert s["members"] == [0, 1, 2, 3] and s["planned_in_member"] == 0
    rows = list(csv.DictReader((out / "rta_options.csv").read_text().splitlines()))
    per_member = list(csv.DictReader((out / "ensemble.csv").read_text().splitlines()))
    assert len(per_member) == 4 * sum(1 for x in rows if x["status"] == "filled")
    sc = load_scenario(str(ens_scenario), check=False)
    t0 = sc.start.time_s
    ctxs = [simulate.context(sc.derive(weather=sc.weather.model_copy(update={"member": m}))) for m in range(4)]
    confs = []
    for row in rows:
        if row["status"] != "filled":
            continue
        plan = FlightPlan.load(str(out / row["plan_file"]))
        lo = np.datetime64(row["window_start_utc"].rstrip("Z")).astype("datetime64[s]").astype(float) - t0
        hi = np.datetime64(row["window_end_utc"].rstrip("Z")).astype("datetime64[s]").astype(float) - t0
        ft = [simulate.simulate(plan, c, ci=0.0).time_s for c in ctxs]
        inside = [lo <= t <= hi for t in ft]
        assert float(row["confidence"]) == pytest.approx(np.mean(inside), abs=1e-3)
        assert float(row["arrival_spread_s"]) == pytest.approx(np.ptp(ft), abs=0.1)
        assert ft[3] - ft[0] > 60.0             # member 3: 6 m/s more eastward wind, a headwind westbound
        confs.append(float(row["confidence"]))
    # members 1 and 2 (0.1 m/s: about 10 s) stay inside a 60 s window most of the time, member 3 (6 m/s) never does
    assert max(confs) == pytest.approx(0.75) and min(confs) >= 0.25
    page = (out / "report.html").read_text()
    assert "of members inside" in page


def test_ensemble_needs_an_ensemble(tmp_path):
    r = CliRunner().invoke(cli, ["rta", "--scenario", "demo", "--windows", "3", "--ensemble", "--generations", "2",
                                 "--out", str(tmp_path / "o")])
    assert r.exit_code == 2 and "several ensemble members" in r.output
    with pytest.raises(WeatherError):
        from flightopt.workflows.ensemble import members_of

        members_of(load_scenario("demo"))


def test_member_on_simulate_dp_and_batch(ens_scenario, tmp_path):
    from flightopt.workflows import batch

    r = CliRunner().invoke(cli, ["plan", "ort", "--scenario", "demo", "--alt-ft", "35000", "--mach", "0.84",
                                 "--out", str(tmp_path / "p.json")])
    assert r.exit_code == 0, r.output
    times = []
    for m in (0, 3):
        r = CliRunner().invoke(cli, ["simulate", "--scenario", str(ens_scenario), "--plan", str(tmp_path / "p.json"),
                                     "--member", str(m), "--no-plots", "--out", str(tmp_path / f"s{m}")])
        assert r.exit_code == 0, r.output
        times.append(json.loads((tmp_path / f"s{m}" / "summary.json").read_text())["time_s"])
    assert times[1] - times[0] > 60.0                      # member 3 flies against 6 m/s more headwind
    r = CliRunner().invoke(cli, ["dp", "--scenario", str(ens_scenario), "--plan", str(tmp_path / "p.json"),
                                 "--member", "3", "--no-plots", "--out", str(tmp_path / "d")])
    assert r.exit_code == 0, r.output
    r = CliRunner().invoke(cli, ["simulate", "--scenario", str(ens_scenario), "--plan", str(tmp_path / "p.json"),
                                 "--out", str(tmp_path / "none")])
    assert r.exit_code == 2 and "choose one with --member" in r.output
    f = tmp_path / "f.csv"
    grib = ens_scenario.parent / "ens.grib2"
    f.write_text("id,aircraft,origin,destination,departure_utc,mass_kg,fuel_kg,ci,weather,member\n"
                 f"M0,A320,EGLL,LEMD,2011-01-15T12:00:00Z,66000,9000,20,{grib},0\n"
                 f"M9,A320,EGLL,LEMD,2011-01-15T12:00:00Z,66000,9000,20,{grib},9\n")
    s = batch.run(str(f), str(tmp_path / "b"), workers=0, generations=20)
    rows = {r["id"]: r for r in batch.load_results(str(tmp_path / "b"))}
    assert s["ok"] == 1 and rows["M0"]["status"] == "ok"
    assert rows["M9"]["status"] == "error" and "no ensemble member 9" in rows["M9"]["error"]
