"""Airspace constraints (docs/constraints.md): reading and refusing area files,
the simulator's verdict against an independent shapely/geographiclib check,
time and level dependence, avoid costs, the optimisers' route repair and
the DP against brute force with a closure."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
import shapely
from geographiclib.geodesic import Geodesic
from test_dp import TOL_KG, _scenario, all_laterals, brute_force, vplan
from test_dp import jet_grib as jet_grib  # noqa: F401  (the fixture)

from flightopt import airspace, simulate
from flightopt.errors import AirspaceError
from flightopt.optimize import dp
from flightopt.optimize import operators as op
from flightopt.plan import FlightPlan, LateralPlan, encode
from flightopt.units import FT, NM, utc_iso


def box(name, lon0, lat0, lon1, lat1, **props):
    return {"type": "Feature", "properties": {"name": name, **props},
            "geometry": {"type": "Polygon", "coordinates": [[[lon0, lat0], [lon1, lat0], [lon1, lat1], [lon0, lat1],
                                                             [lon0, lat0]]]}}


def fc(*features):
    return {"type": "FeatureCollection", "features": list(features)}


def write(tmp_path, doc, name="areas.geojson"):
    p = tmp_path / name
    p.write_text(json.dumps(doc) if not isinstance(doc, str) else doc)
    return str(p)


def with_areas(sc, tmp_path, *features):
    return sc.with_airspace(write(tmp_path, fc(*features)))


# ------------------------------------------------------------------ reading
BAD = [
    ({"type": "Feature"}, "not a GeoJSON FeatureCollection"),
    (fc({"type": "Feature", "properties": {}, "geometry": box("x", 0, 0, 1, 1)["geometry"]}), "properties.name"),
    (fc({"type": "Feature", "properties": {"name": "bow"},
         "geometry": {"type": "Polygon", "coordinates": [[[0, 0], [2, 2], [2, 0], [0, 2], [0, 0]]]}}),
     "Self-intersection"),
    (fc(box("a", 0, 0, 1, 1, lower_fl="FL300")), "properties.lower_fl"),
    (fc(box("a", 0, 0, 1, 1, lower_fl=350, upper_fl=300)), "above upper_fl"),
    (fc(box("a", 0, 0, 1, 1, active_from="tomorrow")), "properties.active_from"),
    (fc(box("a", 0, 0, 1, 1, active_from="2011-01-15T14:00:00")), "no time zone"),
    (fc(box("a", 0, 0, 1, 1, kind="forbidden")), "properties.kind"),
    (fc(box("a", 0, 0, 1, 1, kind="avoid")), "cost_kg_per_nm"),
    (fc(box("a", 0, 0, 1, 1), box("a", 2, 2, 3, 3)), "appears twice"),
    (fc({"type": "Feature", "properties": {"name": "p"}, "geometry": {"type": "Point", "coordinates": [0, 0]}}),
     "Polygon or MultiPolygon"),
    (fc(box("a", 0, 0, 200, 1)), "outside lon"),
    ("{not json", "not valid JSON"),
]


@pytest.mark.parametrize("doc, words", BAD)
def test_bad_area_files_are_refused_naming_the_field(tmp_path, doc, words):
    with pytest.raises(AirspaceError, match=words) as e:
        airspace.load(write(tmp_path, doc))
    assert "\n" not in str(e.value)


def test_cli_refuses_a_bad_area_file_with_one_line(tmp_path):
    p = write(tmp_path, fc(box("a", 0, 0, 1, 1, upper_fl=1200)))
    r = subprocess.run([sys.executable, "-m", "flightopt", "optimize", "--scenario", "demo", "--airspace", p,
                        "--out", str(tmp_path / "o")], capture_output=True, text=True)
    assert r.returncode == 2, r.stderr
    assert r.stderr.strip().count("\n") == 0 and r.stderr.startswith("error:") and "upper_fl" in r.stderr
    assert not (tmp_path / "o").exists()


def test_run_json_records_the_area_file_absolute(tmp_path, monkeypatch):
    """optimize and rta record a relative --airspace as its absolute path in run.json, so that --resume from
    another folder finds it (their plot workers are forked before the options are read)."""
    from click.testing import CliRunner

    from flightopt.cli import cli

    monkeypatch.chdir(tmp_path)
    write(tmp_path, fc(box("far", 0, 0, 1, 1)))
    for cmd in (["optimize", "--no-closure-cost"], ["rta", "--windows", "1", "--rta0", "2011-01-15T18:53:00Z"]):
        out = tmp_path / cmd[0]
        r = CliRunner().invoke(cli, [*cmd, "--scenario", "demo", "--airspace", "areas.geojson", "--generations", "2",
                                     "--max-wall-s", "0", "--no-plots", "--out", str(out)])
        assert r.exit_code == 0, r.output
        assert json.loads((out / "run.json").read_text())["airspace_file"] == str(tmp_path / "areas.geojson")


def test_an_area_over_the_start_or_closing_the_grid_is_refused(tmp_path, jet_grib):
    sc = _scenario(tmp_path, str(jet_grib), 1)
    with pytest.raises(AirspaceError, match="contains the start"):
        simulate.context(with_areas(sc, tmp_path, box("home", -11, 49, -9, 51)))
    with pytest.raises(AirspaceError, match="leave no route"):
        simulate.context(with_areas(sc, tmp_path, box("wall", -17, 45, -16, 55)))


# ------------------------------------------------------------------ the verdict against an independent check
def _route_samples(ctx, row, step_nm=1.0):
    """(lon, lat, along-track distance m) every step_nm on the route's geodesic legs (geographiclib)."""
    g = ctx.grid
    geod = Geodesic.WGS84
    la, lo = LateralPlan(row).latlon(g)
    xs, ys, ss, s0 = [], [], [], 0.0
    for k in range(la.size - 1):
        line = geod.InverseLine(la[k], lo[k], la[k + 1], lo[k + 1])
        n = max(2, int(np.ceil(line.s13 / (step_nm * NM))) + 1)
        for d in np.linspace(0.0, line.s13, n):
            p = line.Position(d)
            xs.append(p["lon2"])
            ys.append(p["lat2"])
            ss.append(s0 + d)
        s0 += line.s13
    return np.array(xs), np.array(ys), np.array(ss)


def _independent(ctx0, areas, plan, grow_deg=0.0):
    """Does the flown plan enter a closed area (inside the polygon, in the level band, while active)?
    ``grow_deg``: the polygons grown (> 0) or shrunk (< 0) by that much first."""
    sim = simulate.simulate(plan, ctx0, trajectory=True)
    tr = sim.trajectory
    x, y, s = _route_samples(ctx0, plan.lateral.offsets)
    h = np.interp(s, tr["dist_nm"] * NM, tr["alt_ft"] * FT)
    t = np.interp(s, tr["dist_nm"] * NM, tr["time_s"]) + ctx0.start_time_s
    pts = shapely.points(np.stack([x, y], axis=-1))
    hit = False
    for a in areas:
        geom = a.geometry.buffer(grow_deg, join_style="mitre") if grow_deg else a.geometry
        inside = shapely.contains(geom, pts)
        active = inside & (h >= a.lower_m) & (h <= a.upper_m) & (t >= a.t_from) & (t <= a.t_to)
        hit |= a.kind == "closed" and bool(active.any())
    return hit


def test_simulator_verdict_matches_an_independent_check_on_random_plans(tmp_path):
    from flightopt.scenario import load_scenario

    sc = load_scenario("demo")
    ctx0 = simulate.context(sc)
    feats = [box("static", -32, 55, -22, 59),
             box("band", -50, 44, -42, 48, lower_fl=330, upper_fl=370),
             box("timed", -15, 53.3, -8, 56, active_to=utc_iso(ctx0.start_time_s + 3600.0))]
    ctx = simulate.context(with_areas(sc, tmp_path, *feats))
    areas = ctx.airspace.areas
    rng = np.random.default_rng(7)
    plans = op.random_plans(rng, ctx0, 45)
    lat, vert = encode(plans)
    r0 = simulate.simulate_many(lat, vert, ctx0)
    r = simulate.simulate_many(lat, vert, ctx)
    checked = {True: 0, False: 0}
    for k in np.flatnonzero(r0["valid"]):
        verdict = _independent(ctx0, areas, plans[k])
        if _independent(ctx0, areas, plans[k], 0.05) != _independent(ctx0, areas, plans[k], -0.05):
            continue                    # grazing an edge (within ~3 NM): the two samplings may disagree
        assert (not r["valid"][k]) == verdict, (k, r["reason"][k], r["area"][k])
        if verdict:
            assert r["reason"][k] == simulate.L.WHY_AIRSPACE
        else:       # no avoid areas: a plan outside every area keeps its numbers exactly
            assert r["total_cost_kg"][k] == r0["total_cost_kg"][k]
        checked[verdict] += 1
    assert checked[True] >= 5 and checked[False] >= 5, checked


def test_a_closure_ending_before_the_passage_lets_the_plan_through(tmp_path):
    from flightopt.scenario import load_scenario

    sc = load_scenario("demo")
    ctx0 = simulate.context(sc)
    plan = op.orthodrome_plan(ctx0.grid, sc.vertical, 35000, 0.84)
    tr = simulate.simulate(plan, ctx0, trajectory=True).trajectory
    # the plan passes 30 W at time t30
    k = int(np.argmin(np.abs(tr["lon"] + 30.0)))
    t30 = ctx0.start_time_s + float(tr["time_s"][k])
    for end, valid in ((t30 - 900.0, True), (t30 + 900.0, False)):
        ctx = simulate.context(with_areas(sc, tmp_path, box("exercise", -31, 45, -29, 60, active_to=utc_iso(end))))
        res = simulate.simulate(plan, ctx)
        assert res.valid == valid, res.reason
        if not valid:
            assert "exercise" in res.reason and "FL350" in res.reason
    # a level band below the plan is overflown; one around it is not
    for lo, hi, valid in ((0, 340, True), (340, 360, False), (350, 350, False)):
        ctx = simulate.context(with_areas(sc, tmp_path, box("band", -31, 45, -29, 60, lower_fl=lo, upper_fl=hi)))
        assert simulate.simulate(plan, ctx).valid == valid, (lo, hi)


def test_avoid_area_cost_is_the_nm_flown_inside_times_its_rate(tmp_path):
    from flightopt.scenario import load_scenario

    sc = load_scenario("demo")
    ctx0 = simulate.context(sc)
    ctx = simulate.context(with_areas(sc, tmp_path, box("soft", -31, 45, -29, 60, kind="avoid", cost_kg_per_nm=2.0),
                                      box("soft-band", -41, 45, -39, 60, kind="avoid", cost_kg_per_nm=1.0,
                                          lower_fl=300, upper_fl=400)))
    plan = op.orthodrome_plan(ctx0.grid, sc.vertical, 35000, 0.84)
    r0, r = simulate.simulate(plan, ctx0), simulate.simulate(plan, ctx)
    x, y, s = _route_samples(ctx0, plan.lateral.offsets, 0.25)
    expect = 0.0
    for a in ctx.airspace.areas:
        inside = shapely.contains(a.geometry, shapely.points(np.stack([x, y], axis=-1)))
        expect += a.cost_kg_per_nm * np.diff(s)[inside[:-1]].sum() / NM
    assert r.valid and r.airspace_kg == pytest.approx(expect, rel=0.01)
    assert r.total_cost_kg == pytest.approx(r0.total_cost_kg + r.airspace_kg, abs=1e-6)
    assert r.fuel_kg == r0.fuel_kg


# ------------------------------------------------------------------ optimisers
def test_routes_are_repaired_off_static_closures_and_kept_otherwise(tmp_path, jet_grib):
    sc = _scenario(tmp_path, str(jet_grib), 1)
    ctx = simulate.context(with_areas(sc, tmp_path, box("c", -16.6, 49.8, -15.4, 50.25)))
    lat = all_laterals(ctx.grid).astype(np.int64)
    blocked = ctx.airspace.blocked_rows(lat)[0]
    assert 0 < blocked.sum() < lat.shape[0]
    fixed = op.legal_routes(ctx, lat)
    assert not ctx.airspace.blocked_rows(fixed)[0].any()
    assert np.array_equal(fixed[~blocked], lat[~blocked])
    for k in np.flatnonzero(blocked)[:20]:       # the nearest open route: no open route is closer
        d = np.abs(lat[~blocked] - lat[k]).sum(axis=1).min()
        assert np.abs(fixed[k] - lat[k]).sum() == d


@pytest.mark.parametrize("nw", [1, 2])
def test_dp_with_a_closure_equals_brute_force(tmp_path, jet_grib, nw):
    sc = _scenario(tmp_path, str(jet_grib), nw)
    ctx = simulate.context(with_areas(sc, tmp_path, box("c", -16.6, 49.8, -15.4, 50.25)))
    v = vplan([33000, 35000], [0.84, 0.85])
    lat, r = brute_force(ctx, v, 30.0)
    assert (r["reason"] == simulate.L.WHY_AIRSPACE).sum() > 10
    best = np.nanmin(np.where(r["valid"], r["total_cost_kg"], np.nan))
    res = dp.solve(ctx, v, ci=30.0)
    assert res.certified
    assert best - 1e-9 <= res.total_cost_kg <= best + TOL_KG
    assert not ctx.airspace.blocked_rows(np.array([res.plan.lateral.offsets]))[0][0]
    # the unconstrained DP flies through the area: the closure costs something
    free = dp.solve(simulate.context(sc), v, ci=30.0)
    assert free.total_cost_kg < res.total_cost_kg
    assert ctx.airspace.blocked_rows(np.array([free.plan.lateral.offsets]))[0][0]


@pytest.mark.parametrize("nw", [1, 2])
def test_dp_with_an_avoid_area_equals_brute_force(tmp_path, jet_grib, nw):
    """An area to avoid at a cost: the DP's labels carry its cost as a third
    criterion; its optimum equals the best of every route flown (total cost
    with the area's cost), and the area changes the answer."""
    from flightopt.optimize.windows import Windows

    sc = _scenario(tmp_path, str(jet_grib), nw)
    v = vplan([33000, 35000], [0.84, 0.85])
    free = dp.solve(simulate.context(sc), v, ci=30.0)
    ctx = simulate.context(with_areas(sc, tmp_path, box("soft", -16.6, 49.8, -15.4, 50.25, kind="avoid",
                                                        cost_kg_per_nm=3.0),
                                      box("soft2", -22.0, 48.0, -20.5, 49.6, kind="avoid", cost_kg_per_nm=0.4)))
    lat, r = brute_force(ctx, v, 30.0)
    assert (r["airspace_kg"] > 0).sum() > 10 and r["valid"].all()
    best = np.nanmin(np.where(r["valid"], r["total_cost_kg"], np.nan))
    res = dp.solve(ctx, v, ci=30.0)
    assert res.certified, res.reasons
    assert best - 1e-9 <= res.total_cost_kg <= best + TOL_KG
    assert free.total_cost_kg < res.total_cost_kg
    # windows: minimum fuel + the areas' cost per window
    r0 = simulate.simulate_many(lat, np.repeat(encode([FlightPlan(LateralPlan(lat[0]), v)])[1], lat.shape[0], 0),
                                ctx.with_policy("ncfp"), ci=0.0)
    ft, obj = r0["time_s"], r0["fuel_kg"] + r0["airspace_kg"]
    win = Windows.contiguous(0.5 * (ft.min() + ft.max()), n=5, width_s=(ft.max() - ft.min()) / 4.0)
    k_of = win.index(ft)
    rw = dp.solve(ctx, v, windows=win, bucket_s=1.0)
    for k, w in enumerate(rw.windows):
        inw = k_of == k
        if not inw.any():
            continue
        assert w.plan is not None and w.fuel_kg + w.avoid_kg >= obj[inw].min() - 1e-9
        if w.certified:
            assert w.fuel_kg + w.avoid_kg <= obj[inw].min() + 1.0


def test_ga_optimum_avoids_a_closure_and_overflies_a_band(tmp_path, jet_grib):
    from flightopt.optimize import ga

    sc = _scenario(tmp_path, str(jet_grib), 2)
    ctx0 = simulate.context(sc)
    free = ga.run(ctx0, 30.0, ga.GASettings(generations=40), seed=1)
    row = free.best_lat
    la, lo = LateralPlan(row).latlon(ctx0.grid)
    mid = row.size // 2
    feats = [box("shut", lo[mid] - 0.6, la[mid] - 0.1, lo[mid] + 0.6, la[mid] + 0.1),
             box("low", -14.0, 45.0, -12.0, 55.0, upper_fl=300)]
    ctx = simulate.context(with_areas(sc, tmp_path, *feats))
    res = ga.run(ctx, 30.0, ga.GASettings(generations=40), seed=1)
    assert res.best_valid
    p = res.plan()
    assert not ctx.airspace.blocked_rows(np.array([p.lateral.offsets]))[0][0]
    sim = simulate.simulate(p, ctx, trajectory=True)
    assert sim.valid
    assert not _independent(ctx0, ctx.airspace.areas, p)


def test_summary_lists_areas_with_margins(tmp_path):
    from flightopt.scenario import load_scenario
    from flightopt.simulate import constraints as AS

    sc = load_scenario("demo")
    ctx = simulate.context(with_areas(sc, tmp_path, box("far", 5, 40, 6, 41), box("on", -31, 45, -29, 60)))
    plan = FlightPlan(op.orthodrome_plan(ctx.grid, sc.vertical, 35000, 0.84).lateral,
                      op.orthodrome_plan(ctx.grid, sc.vertical, 35000, 0.84).vertical)
    s = AS.plan_summary(ctx, plan, simulate.simulate(plan, ctx))
    far, on = s["areas"]
    assert on["margin_nm"] == 0.0 and on["inside_route_nm"] > 60
    # geographiclib: the distance from the start (the route's nearest point to an area SE of London) to its corner
    d = Geodesic.WGS84.Inverse(sc.start.lat, sc.start.lon, 41.0, 5.0)["s12"] / NM
    assert 0 < far["margin_nm"] <= d + 1 and far["inside_route_nm"] == 0.0
    assert not s["valid"] and "on" in s["reason"]


def test_band_length_on_level_climbing_and_timed_pieces():
    s = np.array([0.0, 100.0, 200.0])
    t = np.array([0.0, 10.0, 20.0])
    level = np.array([9000.0, 9000.0, 9000.0])
    assert airspace.band_length(0, 200, s, t, level, 10000, 11000, -np.inf, np.inf)[0] == 0.0   # below the band
    assert airspace.band_length(0, 200, s, t, level, 9000, 11000, -np.inf, np.inf) == (200.0, 0.0)  # at its floor
    climb = np.array([9000.0, 11000.0, 13000.0])
    assert airspace.band_length(0, 200, s, t, climb, 10000, 12000, -np.inf, np.inf) == pytest.approx((100.0, 50.0))
    assert airspace.band_length(0, 200, s, t, level, -np.inf, np.inf, 15.0, 30.0) == pytest.approx((50.0, 150.0))


# ------------------------------------------------------------------ via points
def test_via_points_bind_every_optimiser_and_the_dp_stays_exact(tmp_path, jet_grib):
    sc = _scenario(tmp_path, str(jet_grib), 1)
    g = sc.grid_model()
    # a point 25 NM north of the orthodrome's node 4 (abreast of segment 3 or 4)
    la, lo, _ = __import__("flightopt.geo", fromlist=["direct"]).direct(g.lat[4, g.side], g.lon[4, g.side],
                                                                          float(g.ort_az[4]) - 90.0, 25 * NM)
    sv = sc.with_vias([(float(la), float(lo), 8.0)])
    ctx = simulate.context(sv)
    v = ctx.airspace.vias[0]
    lat, r = brute_force(ctx, vplan([33000, 35000], [0.84, 0.85]), 30.0)
    # semantics, checked independently (geographiclib): a route is refused iff its segment abreast of the point
    # passes farther than within_nm from it
    for k in range(0, lat.shape[0], 7):
        x, y, s = _route_samples(ctx, lat[k].tolist(), 0.5)
        seg = ctx.airspace.seg_len_m
        cum = np.concatenate([[0.0], np.cumsum([seg[i, lat[k][i] + g.side, lat[k][i + 1] - lat[k][i] + g.nw]
                                                for i in range(g.n_seg)])])
        on = (s >= cum[v.segment] - 1e-6) & (s <= cum[v.segment + 1] + 1e-6)
        d = min(Geodesic.WGS84.Inverse(yy, xx, v.lat, v.lon)["s12"] for xx, yy in zip(x[on], y[on])) / NM
        if abs(d - v.within_nm) > 0.3:
            assert (r["reason"][k] == simulate.L.WHY_AIRSPACE) == (d > v.within_nm), (k, d)
    assert (r["reason"] == simulate.L.WHY_AIRSPACE).sum() > 10 and r["valid"].sum() > 10
    best = np.nanmin(np.where(r["valid"], r["total_cost_kg"], np.nan))
    res = dp.solve(ctx, vplan([33000, 35000], [0.84, 0.85]), ci=30.0)
    assert res.certified and best - 1e-9 <= res.total_cost_kg <= best + TOL_KG
    bad = simulate.simulate(FlightPlan(LateralPlan([0] * (g.n_seg + 1)), vplan([33000, 35000], [0.84, 0.85])), ctx)
    assert not bad.valid and "via point" in bad.reason


@pytest.mark.parametrize("via, words", [("50,-30:abc", "LAT,LON"), ("95,0", "latitude"), ("50,-30:0", "(0, 500]")])
def test_bad_via_is_one_line(tmp_path, via, words):
    r = subprocess.run([sys.executable, "-m", "flightopt", "optimize", "--scenario", "demo", "--via", via,
                        "--out", str(tmp_path / "o")], capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.startswith("error:") and words in r.stderr, r.stderr
    assert r.stderr.strip().count("\n") == 0


def test_via_off_the_grid_or_out_of_order_is_refused(tmp_path, jet_grib):
    sc = _scenario(tmp_path, str(jet_grib), 1)
    with pytest.raises(AirspaceError, match="off the grid"):
        simulate.context(sc.with_vias([(55.0, -16.0, 10.0)]))
    with pytest.raises(AirspaceError, match="order flown"):
        simulate.context(sc.with_vias([(50.0, -18.0, 10.0), (50.0, -14.0, 10.0)]))


def test_batch_flights_follow_the_template_constraints(tmp_path):
    from flightopt.scenario import bundled_path
    from flightopt.workflows import batch

    write(tmp_path, fc(box("Biscay", -4.5, 44.5, -1.0, 47.5)))
    tpl = tmp_path / "tpl.toml"
    tpl.write_text(bundled_path("demo").read_text() + '\n[constraints]\nairspace = "areas.geojson"\n')
    flights = tmp_path / "f.csv"
    flights.write_text("id,aircraft,origin,destination,departure_utc,mass_kg,fuel_kg,ci\n"
                       "B1,A320,EGLL,LEMD,2011-01-15T10:00:00Z,66000,9000,20\n")
    poly = shapely.box(-4.5, 44.5, -1.0, 47.5)
    crossed = {}
    for name, template in (("free", "demo"), ("closed", str(tpl))):
        s = batch.run(str(flights), str(tmp_path / name), workers=0, generations=40, template=template)
        assert s["ok"] == 1
        route = json.loads((tmp_path / name / "plans" / "B1" / "route.geojson").read_text())
        # the file draws the legs straight in lon/lat, the plan flies geodesics: 3 NM of slack at the edges
        crossed[name] = bool(shapely.intersects(poly.buffer(-0.05), shapely.geometry.shape(route["geometry"])))
    assert crossed == {"free": True, "closed": False}


def test_optimize_outputs_show_the_areas(tmp_path):
    """demo_closed through the workflow: summary, route.geojson and the page carry the area."""
    from flightopt.scenario import load_scenario
    from flightopt.workflows.optimize import OptimizeSettings, optimize

    s = optimize(load_scenario("demo_closed"), OptimizeSettings(generations=30, polish=False, closure_cost=False),
                 out_dir=str(tmp_path)).summary
    assert s["valid"] and s["airspace"]["areas"][0]["name"] == "NAT exercise area"
    assert s["airspace"]["areas"][0]["inside_route_nm"] == 0.0
    feats = json.loads((tmp_path / "route.geojson").read_text())["features"]
    assert any(f["geometry"]["type"] == "Polygon" and f["properties"]["name"] == "NAT exercise area" for f in feats)
    page = (tmp_path / "report.html").read_text()
    assert page.count('class="area closed"') == 1 and "NAT exercise area (closed)" in page
    assert "AIRSPACE\nNAT exercise area (closed): clear by" in (tmp_path / "navlog.txt").read_text()


def test_compiled_band_check_equals_the_reference():
    from flightopt.airspace.model import _band_total

    rng = np.random.default_rng(11)
    for _ in range(300):
        s = np.sort(rng.uniform(0, 1000, 40))
        h = np.cumsum(rng.choice([0.0, 0.0, 50.0, -20.0], 40)) + 9000.0
        t = np.sort(rng.uniform(0, 500, 40))
        a = np.sort(rng.uniform(-50, 1050, 6)).reshape(3, 2)
        band = sorted(rng.uniform(8800, 9800, 2))
        tw = sorted(rng.uniform(-100, 600, 2)) if rng.random() < 0.5 else (-np.inf, np.inf)
        ref = [airspace.band_length(x, y, s, t, h, *band, *tw) for x, y in a]
        total, first = _band_total(a, s, t, h, *band, *tw)
        assert total == pytest.approx(sum(r[0] for r in ref), rel=1e-12, abs=1e-9)
        assert first == min(r[1] for r in ref) or (np.isinf(first) and all(np.isinf(r[1]) for r in ref))
