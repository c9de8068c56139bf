"""Navigation log, ATC route and GeoJSON (flightopt.navlog) against independent recomputation: wind and
temperature against the forecast, distances against geographiclib, fuel against the trajectory; the ATC route
parsed back; RFC 7946 longitudes and the antimeridian."""

import csv
import json
import math

import numpy as np
import pytest
from geographiclib.geodesic import Geodesic

from flightopt import atmosphere as isa
from flightopt import grid as gridmod
from flightopt import navlog, simulate
from flightopt.geo import line_geometry
from flightopt.plan import FlightPlan, LateralPlan, VerticalPlan
from flightopt.scenario import load_scenario
from flightopt.units import FT, NM
from flightopt.weather.grid import to_epoch_s


@pytest.fixture(scope="module")
def flown():
    sc = load_scenario("demo")
    ctx = simulate.context(sc)
    n = ctx.grid.n_seg + 1
    offs = [max(0, min(8, i - 4, n - 1 - i - 4)) for i in range(n)]     # a tent north of the great circle
    K = 1 + len(sc.vertical.change_nodes)
    v = VerticalPlan(climb_cas_kt=310, climb_mach=0.84, cruise_alt_ft=[31000] * 2 + [33000] * (K - 3) + [35000],
                     cruise_mach=[0.84] * (K - 1) + [0.85], final_mach=0.84, descent_mach=0.80, descent_cas_kt=290)
    plan = FlightPlan(LateralPlan(offs), v)
    sim = simulate.simulate(plan, ctx, trajectory=True, ci=30.0)
    assert sim.valid, sim.reason
    return ctx, plan, sim, navlog.navlog(sim, plan, ctx)


def test_navlog_rows_and_order(flown):
    ctx, plan, sim, rows = flown
    assert list(rows[0]) == navlog.COLUMNS
    names = [r["waypoint"] for r in rows]
    for ev in ("-TOC-", "-EOC-", "-TOD-", "-SC1-", "-SC1E-"):
        assert ev in names
    assert names.index("-TOC-") < names.index("-SC1-") < names.index("-SC1E-") < names.index("-EOC-") < \
        names.index("-TOD-")
    eto = [to_epoch_s(r["eto_utc"]) for r in rows]
    assert eto == sorted(eto) and eto[0] == ctx.start_time_s
    assert len([n for n in names if not n.startswith("-")]) == len(navlog.fixes(plan, ctx.grid, ctx.scenario))


def test_wind_and_temperature_are_the_forecasts(flown):
    ctx, plan, sim, rows = flown
    tr = sim.trajectory
    for r in rows:
        t = to_epoch_s(r["eto_utc"])
        # the trajectory's altitude at the waypoint's time (independent of the navlog's distance interpolation)
        alt_ft = float(np.interp(t - ctx.start_time_s, tr["time_s"], tr["alt_ft"]))
        T, u, v = ctx.weather.interp(r["lat"], r["lon"], isa.pressure(alt_ft * FT), t)
        T, u, v = float(T), float(u), float(v)
        assert abs(r["oat_c"] - (T - 273.15)) <= 0.3, r
        assert abs(r["isa_dev_c"] - (T - float(isa.temperature_isa(alt_ft * FT)))) <= 0.3, r
        speed = math.hypot(u, v) / 0.514444
        assert abs(r["wind_kt"] - speed) <= 1.0, r
        if speed > 5:
            from_dir = (math.degrees(math.atan2(u, v)) + 180.0) % 360.0
            assert min(abs(r["wind_dir_deg"] - from_dir), 360 - abs(r["wind_dir_deg"] - from_dir)) <= 2.0, r
        assert abs(r["fl"] - alt_ft / 100.0) <= 1.0


def test_distances_against_geographiclib_and_fuel_against_the_trajectory(flown):
    ctx, plan, sim, rows = flown
    lat, lon = plan.lateral.latlon(ctx.grid)
    total = sum(Geodesic.WGS84.Inverse(lat[k], lon[k], lat[k + 1], lon[k + 1])["s12"] for k in range(len(lat) - 1))
    assert sum(r["leg_nm"] for r in rows) == pytest.approx(total / NM, abs=0.05 * len(rows))
    fixes = [r for r in rows if not r["waypoint"].startswith("-")]
    d_node = navlog.node_distances_nm(plan, ctx.grid)
    idx = navlog.fixes(plan, ctx.grid, ctx.scenario)
    for a, b, ia, ib in zip(fixes, fixes[1:], idx, idx[1:]):
        leg = sum(Geodesic.WGS84.Inverse(lat[k], lon[k], lat[k + 1], lon[k + 1])["s12"] for k in range(ia, ib)) / NM
        legs = sum(r["leg_nm"] for r in rows[rows.index(a) + 1:rows.index(b) + 1])
        assert legs == pytest.approx(leg, abs=0.3), (a["waypoint"], b["waypoint"])
        assert d_node[ib] - d_node[ia] == pytest.approx(leg, abs=0.05)
    last = rows[-1]
    assert last["fuel_used_kg"] == pytest.approx(sim.fuel_kg, abs=0.1)
    assert last["fuel_rem_kg"] == pytest.approx(ctx.fuel_kg - sim.fuel_kg, abs=0.1)
    for r in rows:
        assert r["fuel_used_kg"] + r["fuel_rem_kg"] == pytest.approx(ctx.fuel_kg, abs=0.11)
        assert r["mass_kg"] == pytest.approx(ctx.mass_kg - r["fuel_used_kg"], abs=0.11)


def test_atc_route_round_trip(flown):
    ctx, plan, sim, rows = flown
    text = navlog.atc_route(plan, ctx.grid, ctx.scenario)
    assert text.startswith("M084F310 ")
    parsed = navlog.parse_atc_route(text)
    idx = navlog.fixes(plan, ctx.grid, ctx.scenario)
    lat, lon = plan.lateral.latlon(ctx.grid)
    v, sv = plan.vertical, ctx.scenario.vertical
    assert len(parsed) == len(idx)
    for p, i in zip(parsed, idx):
        assert abs(p["lat"] - lat[i]) <= 1 / 120 + 1e-9 and abs(p["lon"] - lon[i]) <= 1 / 120 + 1e-9
        k = sum(1 for c in sv.change_nodes if c <= i)             # the section flown from this fix on
        mach = v.final_mach if i >= sv.eoc_node else v.cruise_mach[k]
        assert p["mach"] == pytest.approx(round(mach, 2)) and p["fl"] == v.cruise_alt_ft[k] // 100
    assert "/M085F350" in text and "/M084F350" in text            # the last section and the EOC's final Mach
    with pytest.raises(Exception, match="lat/lon point"):
        navlog.parse_atc_route("M084F350 5530N02000Q")


def test_geojson_longitudes_and_the_antimeridian():
    g = line_geometry([50.0, 51.0, 52.0, 53.0], [170.0, 178.0, -176.0, -170.0], [10000.0] * 4)
    assert g["type"] == "MultiLineString" and len(g["coordinates"]) == 2
    a, b = g["coordinates"]
    assert a[-1][0] == 180.0 and b[0][0] == -180.0 and a[-1][1] == b[0][1] and len(a[-1]) == 3
    for part in g["coordinates"]:
        xs = [c[0] for c in part]
        assert all(-180 <= x <= 180 for x in xs) and max(abs(np.diff(xs))) < 180
    assert line_geometry([0, 1], [10.1234567891, 11])["coordinates"][0][0] == 10.123457
    # westward too
    g = line_geometry([50.0, 51.0], [-175.0, 175.0])
    assert g["type"] == "MultiLineString" and g["coordinates"][0][-1][0] == -180.0
    # a polar route (KJFK -> VHHH): no 360-degree jumps, longitudes in range
    grid = gridmod.build((40.64, -73.78), (22.31, 113.91), step_nm=100.0, max_dev_nm=100.0)
    p = FlightPlan(LateralPlan([0] * (grid.n_seg + 1)),
                   VerticalPlan(300, 0.84, [35000], [0.84], 0.84, 0.8, 290)).to_geojson(grid)
    parts = p["geometry"]["coordinates"] if p["geometry"]["type"] == "MultiLineString" else [p["geometry"]["coordinates"]]
    for part in parts:
        xs = [c[0] for c in part]
        assert all(-180 <= x <= 180 for x in xs) and max(abs(np.diff(xs))) < 90


def test_commands_write_navlog_and_atc_route(tmp_path):
    from flightopt.workflows.optimize import OptimizeSettings, optimize

    s = optimize(load_scenario("demo"), OptimizeSettings(population=10, generations=5, polish=False),
                 out_dir=str(tmp_path)).summary
    parsed = navlog.parse_atc_route(s["atc_route"])
    rows = list(csv.DictReader((tmp_path / "navlog.csv").read_text().splitlines()))
    assert len(parsed) == sum(1 for r in rows if not r["waypoint"].startswith("-"))
    fc = json.loads((tmp_path / "route.geojson").read_text())
    points = [f for f in fc["features"] if f["geometry"]["type"] == "Point"]
    assert len(points) == len(rows) and points[0]["properties"]["waypoint"] == rows[0]["waypoint"]
    line = fc["features"][0]["geometry"]
    assert line["type"] == "LineString" and len(line["coordinates"][0]) == 3


def test_text_table_and_the_api_frame(tmp_path, flown):
    ctx, plan, sim, rows = flown
    text = navlog.text_table(rows).splitlines()
    assert len(text) == len(rows) + 1 and text[0].split()[:3] == ["WAYPOINT", "FL", "WIND"]
    assert text[1].split()[0] == rows[0]["waypoint"] and text[-1].split()[-1] == f"{rows[-1]['mass_kg']:.0f}"
    navlog.write_csv(str(tmp_path / "navlog.csv"), rows)
    assert (tmp_path / "navlog.txt").read_text().splitlines() == text


def test_maps_of_routes_across_the_antimeridian_keep_both_sides_coasts(tmp_path):
    from flightopt import report

    w = report._lon_windows(-251.1, -68.8)
    assert np.allclose(np.array(w, dtype=float), [(108.9, 180.0), (-180.0, -68.8)])
    assert report._lon_windows(-10.0, 20.0) == [(-10.0, 20.0)] and report._lon_windows(-200, 200) == [(-180, 180)]
    feat = report._simplified("physical", "coastline", (-251.1, -68.8, 15.0, 85.0))
    xs = [g.bounds[0] for g in feat.geometries()]
    assert any(x > 100 for x in xs) and any(x < -100 for x in xs)          # Asia and America
    grid = gridmod.build((40.64, -73.78), (22.31, 113.91), step_nm=100.0, max_dev_nm=300.0)
    report.route_map(grid, [("route", grid.lat[:, grid.side], grid.lon[:, grid.side], {})], str(tmp_path / "m.png"))
    assert (tmp_path / "m.png").stat().st_size > 20_000
