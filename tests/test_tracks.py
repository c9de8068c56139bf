"""Recorded tracks: readers, cleaning, cut points, the reference route (5 NM
rule) and the reference plan vs the optimum (METHOD.md section 8)."""

from __future__ import annotations

import json
from importlib import resources

import numpy as np
import pytest
from geographiclib.geodesic import Geodesic

from flightopt import grid as gridmod
from flightopt import tracks
from flightopt.errors import GridError, TrackError
from flightopt.units import NM, utc_iso

WK24 = str(resources.files("flightopt") / "data" / "fr24_wk24_lszh_mmun_20240406.json")


@pytest.fixture(scope="module")
def raw():
    return tracks.read(WK24)


@pytest.fixture(scope="module")
def wk24(raw):
    return tracks.clean(raw)


def test_reads_the_flightradar24_sample(raw):
    assert raw.n == 1249
    assert raw.meta["aircraft"] == "A343" and raw.meta["origin"] == "LSZH" and raw.meta["destination"] == "MMUN"
    assert raw.meta["registration"] == "HB-JMF"
    assert np.all(np.isfinite(raw.gs_kt)) and raw.alt_ft.max() == 38000


def test_cleaning_reports_what_it_did(wk24):
    rules = {r["rule"]: r for r in wk24.report}
    assert rules["duplicate points"]["count"] == 1
    assert rules["gaps"]["count"] == 9                     # the oceanic gaps of 10-26 min
    assert np.all(np.diff(wk24.time_s) > 0)
    # this copy of the sample has no mid-flight altitude-0 point: none is invented
    assert "mid-flight altitude 0" not in rules and not wk24.estimated.any()


def _with_zero_altitudes(raw, k0=500, n=37):
    alt = raw.alt_ft.copy()
    alt[k0:k0 + n] = 0.0
    from dataclasses import replace
    return replace(raw, alt_ft=alt)


def test_mid_flight_altitude_zero_points_are_filled_from_their_neighbours(raw):
    tr = tracks.clean(_with_zero_altitudes(raw))
    rep = {r["rule"]: r for r in tr.report}["mid-flight altitude 0"]
    assert rep["count"] == 37 and rep["action"] == "altitude filled"
    assert tr.estimated.sum() == 37
    k = np.flatnonzero(tr.estimated)
    assert np.all(tr.alt_ft[k] > 30000)                       # cruise levels from both sides
    # positions are kept
    np.testing.assert_array_equal(tr.lat[k], tracks.clean(raw).lat[k])


def test_time_backwards_and_impossible_points_are_removed(raw):
    from dataclasses import replace
    t = raw.time_s.copy()
    t[400] = t[398]                                  # goes back in time
    lat = raw.lat.copy()
    lat[600] += 3.0                                  # a 180 NM jump in 30 s
    tr = tracks.clean(replace(raw, time_s=t, lat=lat))
    rules = {r["rule"]: r["count"] for r in tr.report}
    assert rules["time going backwards"] >= 1
    assert rules["impossible positions"] >= 1
    assert tr.n <= raw.n - 3


def test_cut_points_at_10000_ft(wk24):
    i0, i1 = tracks.cut_points(wk24)
    assert wk24.alt_ft[i0] <= 10000 and wk24.alt_ft[i1] <= 10000
    assert wk24.alt_ft[i0 + 1] > 10000 and wk24.alt_ft[i1 - 1] > 10000
    assert utc_iso(wk24.time_s[i0]) == "2024-04-06T11:11:32Z"
    assert utc_iso(wk24.time_s[i1]) == "2024-04-06T21:28:27Z"


def test_info_lists_the_recorded_step_climbs(wk24):
    d = tracks.info(wk24)
    fls = [s["fl"] for s in d["altitude_steps"]]
    assert fls[:4] == [340, 350, 360, 380]
    assert d["segment"]["duration_h"] == pytest.approx(10.28, abs=0.01)
    assert len(d["gaps_over_10_min"]) == 9


def _dist_to_polyline_nm(lat, lon, wl, wo):
    """Independent check (geographiclib): distance of a point to the polyline:
    on the two legs at the nearest waypoint, the closest point of each geodesic
    leg by golden-section search along it."""
    g = Geodesic.WGS84
    near = int(np.argmin([g.Inverse(lat, lon, a, o)["s12"] for a, o in zip(wl, wo)]))
    best = np.inf
    for a in (near - 1, near):
        if a < 0 or a >= len(wl) - 1:
            continue
        line = g.InverseLine(wl[a], wo[a], wl[a + 1], wo[a + 1])
        f = lambda s: g.Inverse(lat, lon, *(lambda p: (p["lat2"], p["lon2"]))(line.Position(s)))["s12"]  # noqa: E731
        lo, hi = 0.0, line.s13
        for _ in range(60):
            m1, m2 = lo + (hi - lo) * 0.382, lo + (hi - lo) * 0.618
            if f(m1) < f(m2):
                hi = m2
            else:
                lo = m1
        best = min(best, f(0.5 * (lo + hi)))
    return best / NM


def test_reference_route_keeps_every_point_within_5_nm(wk24):
    i0, i1 = tracks.cut_points(wk24)
    r = tracks.reference_route(wk24, i0, i1)
    assert tracks.max_deviation_nm(wk24, i0, i1, r.lat, r.lon) <= 5.0 + 1e-6
    # spot check of 40 points with an independent geodesic library
    for k in np.linspace(i0, i1, 40).astype(int):
        assert _dist_to_polyline_nm(wk24.lat[k], wk24.lon[k], r.lat, r.lon) <= 5.05
    # the 300 NM waypoints and the recorded step climbs in the template
    d, _, _ = tracks.geo.inverse(r.lat[:-1], r.lon[:-1], r.lat[1:], r.lon[1:])
    cum = np.concatenate([[0.0], np.cumsum(d)]) / NM
    assert cum[r.initial_cruise_node] == pytest.approx(300.0, abs=2.5)
    assert cum[-1] - cum[r.eoc_node] == pytest.approx(300.0, abs=2.5)
    assert r.cruise_alt_ft[:4] == (34000, 35000, 36000, 38000)
    assert all(b >= a for a, b in zip(r.cruise_alt_ft, r.cruise_alt_ft[1:]))     # no step descents
    assert len(r.change_nodes) == len(r.cruise_alt_ft) - 1


def test_route_grid_from_waypoints_and_its_errors():
    g = gridmod.from_waypoints([47.0, 50.0, 52.0, 51.0], [8.0, 0.0, -10.0, -20.0])
    assert g.n_seg == 3 and g.side == 0 and g.nw == 0
    ref = Geodesic.WGS84.Inverse(50.0, 0.0, 52.0, -10.0)["s12"]
    assert g.seg_len_m[1, 0, 0] == pytest.approx(ref, rel=1e-9)
    with pytest.raises(GridError):
        gridmod.from_waypoints([47.0, 50.0], [8.0, 0.0])
    with pytest.raises(GridError):
        gridmod.from_waypoints([47.0, 47.0, 50.0], [8.0, 8.0, 0.0])


def test_bad_track_files_give_clear_errors(tmp_path):
    from pathlib import Path
    text = Path(WK24).read_text()
    trunc = tmp_path / "truncated.json"
    trunc.write_text(text[: len(text) // 2])
    with pytest.raises(TrackError, match="not valid JSON"):
        tracks.read(trunc)
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"a": 1}))
    with pytest.raises(TrackError, match="not a Flightradar24 flight"):
        tracks.read(other)
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    with pytest.raises(TrackError, match="empty"):
        tracks.read(empty)
    cols = tmp_path / "cols.csv"
    cols.write_text("a,b,c\n1,2,3\n")
    with pytest.raises(TrackError, match="match no track format"):
        tracks.read(cols)
    with pytest.raises(TrackError, match="no such file"):
        tracks.read(tmp_path / "missing.json")


def test_low_track_has_no_cut_points(tmp_path, wk24):
    from dataclasses import replace
    low = replace(wk24, alt_ft=np.minimum(wk24.alt_ft, 9000.0))
    with pytest.raises(TrackError, match="never above 10,000 ft"):
        tracks.cut_points(low)
    p = tmp_path / "low.csv"
    low.to_csv(p)
    with pytest.raises(TrackError, match="never above"):
        tracks.cut_points(tracks.clean(tracks.read(p)))


def test_csv_and_traffic_and_opensky_readers_agree(tmp_path, wk24):
    import pandas as pd

    p = tmp_path / "t.csv"
    wk24.to_csv(p)
    a = tracks.read(p)
    assert a.n == wk24.n and a.meta["source"] == "flightopt CSV"
    np.testing.assert_allclose(a.time_s, wk24.time_s)
    np.testing.assert_allclose(a.alt_ft, wk24.alt_ft)
    df = pd.DataFrame({"timestamp": pd.to_datetime(wk24.time_s, unit="s", utc=True), "latitude": wk24.lat,
                       "longitude": wk24.lon, "altitude": wk24.alt_ft, "groundspeed": wk24.gs_kt,
                       "callsign": "EDW24"})
    q = tmp_path / "t.parquet"
    df.to_parquet(q)
    b = tracks.read(q)
    assert b.meta["source"] == "traffic" and b.meta["callsign"] == "EDW24"
    np.testing.assert_allclose(b.time_s, wk24.time_s)
    os_ = pd.DataFrame({"time": wk24.time_s, "lat": wk24.lat, "lon": wk24.lon, "baroaltitude": wk24.alt_ft * 0.3048})
    r = tmp_path / "os.csv"
    os_.to_csv(r, index=False)
    c = tracks.read(r)
    assert c.meta["source"] == "OpenSky state vectors"
    np.testing.assert_allclose(c.alt_ft, wk24.alt_ft, atol=1e-6)


def test_reference_plan_flies_the_route_and_the_optimum_beats_it(wk24):
    """Short runs (the full ones are `flightopt reference`): the reference
    plan is simulated on its own route with <= 50 NM steps; the optimum on the
    routing grid costs less at CI 30."""
    from flightopt.optimize import reference as R
    from flightopt.scenario import load_scenario

    i0, i1 = tracks.cut_points(wk24)
    route = tracks.reference_route(wk24, i0, i1)
    sc, _ = R.track_scenario(wk24, i0, i1, load_scenario("wk24"))
    ref = R.reference_plan(sc, route, 30.0, seed=1, runs=1, generations=40)
    assert ref.result.valid
    assert ref.ctx.grid.n_seg == len(route.lat) - 1
    tr = ref.result.trajectory
    cruise = np.array(tr["phase"]) == "cruise"
    both = cruise[:-1] & cruise[1:]                  # consecutive cruise rows: one integration step
    steps = np.diff(np.asarray(tr["dist_nm"]))[both]
    assert steps.size > 50 and steps.max() <= 50.0 + 1e-6
    # the altitudes flown are the recorded levels
    assert set(np.asarray(tr["alt_ft"])[cruise].round().astype(int)) <= set(route.cruise_alt_ft)
    ctx, res, opt = R.optimum(sc, 30.0, seed=1, generations=60)
    assert opt.total_cost_kg < ref.result.total_cost_kg
    # same mass and weather on both sides
    assert ctx.mass_kg == ref.ctx.mass_kg and ctx.fuel_kg == ref.ctx.fuel_kg


def test_cli_track_info_and_reference(tmp_path):
    from click.testing import CliRunner

    from flightopt.cli import cli

    r = CliRunner().invoke(cli, ["track", "info", WK24, "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    assert d["aircraft"] == "A343" and d["cut_points"]["climb"]["time_utc"] == "2024-04-06T11:11:32Z"
    out = tmp_path / "ref"
    r = CliRunner().invoke(cli, ["reference", "--track", WK24, "--aircraft", "A343", "--scenario", "wk24",
                                 "--ci", "30", "--generations", "20", "--out", str(out)])
    assert r.exit_code == 0, r.output
    for f in ("reference_plan.json", "optimized_plan.json", "comparison.json", "comparison.md", "map.png",
              "profile.png", "report.html"):
        assert (out / f).exists(), f
    bare = tmp_path / "bare"              # --no-plots: the same data files, no image, no page
    r = CliRunner().invoke(cli, ["reference", "--track", WK24, "--aircraft", "A343", "--scenario", "wk24",
                                 "--ci", "30", "--generations", "20", "--out", str(bare), "--no-plots"])
    assert r.exit_code == 0, r.output
    data = {"reference_plan.json", "optimized_plan.json", "comparison.md", "reference_navlog.csv",
            "optimized_navlog.csv", "reference_route.geojson", "optimized_route.geojson"}
    assert {p.name for p in bare.iterdir()} == data | {"comparison.json", "reference_navlog.txt",
                                                       "optimized_navlog.txt"}
    for f in data:
        assert (bare / f).read_bytes() == (out / f).read_bytes(), f
    c = json.loads((out / "comparison.json").read_text())
    assert c["reference"]["valid"] and c["optimized"]["valid"]
    assert c["reference_route"]["max_track_deviation_nm"] <= 5.0
    ref = json.loads((out / "reference_plan.json").read_text())
    assert ref["format"] == "flightopt-reference-plan/1" and len(ref["waypoints"]) == c["reference_route"]["waypoints"]
    # bad input: one line, exit code 2
    bad = tmp_path / "bad.json"
    bad.write_text('{"result": {')
    r = CliRunner().invoke(cli, ["track", "info", str(bad)])
    assert r.exit_code == 2 and r.output.startswith("error: ") and "not valid JSON" in r.output


def test_track_scenario_without_a_scenario_estimates_the_mass(wk24):
    """The same bug the fuzzer found in parse_scenario broke `reference` without --scenario."""
    from flightopt.optimize import reference as R

    i0, i1 = tracks.cut_points(wk24)
    sc, mass = R.track_scenario(wk24, i0, i1, None, "A343")
    assert sc.aircraft.type == "A343" and mass["fuel_kg"] == pytest.approx(67_800, rel=0.02)
    assert sc.start.lat == pytest.approx(wk24.lat[i0]) and sc.end.lon == pytest.approx(wk24.lon[i1])
    assert sc.vertical.eoc_node < sc.grid_model().n_seg


def test_cli_experiment_reference_small(tmp_path):
    from click.testing import CliRunner

    from flightopt.cli import cli

    out = tmp_path / "e"
    r = CliRunner().invoke(cli, ["experiment", "reference", "--cis", "30", "--runs", "1", "--generations", "10",
                                 "--out", str(out)])
    assert r.exit_code == 0, r.output
    md = (out / "reference_experiment.md").read_text()
    assert "| 30 |" in md and (out / "runs.jsonl").read_text().count("\n") == 2
    # the published operators with the CFP (Table 4.6 as published): another journal, the optimiser's runs again
    out2 = tmp_path / "p"
    r = CliRunner().invoke(cli, ["experiment", "reference", "--cis", "30", "--runs", "1", "--generations", "10",
                                 "--operators", "published", "--policy", "cfp", "--out", str(out2)])
    assert r.exit_code == 0, r.output
    assert "published operators, cfp" in (out2 / "reference_experiment.md").read_text()
    import csv

    with open(out2 / "reference_experiment.csv") as fh:
        row = next(csv.DictReader(fh))
    assert (row["operators"], row["policy"]) == ("published", "cfp") and float(row["best_tc_kg"]) > 0


def _synthetic_track(length_nm, cruise_ft=28000):
    """A straight recorded-like track east along 50 N: climb through 10,000 ft, cruise, descent."""
    from flightopt.tracks.model import Track
    from flightopt import geo
    from flightopt.units import NM

    n = 400
    d = np.linspace(-40.0, length_nm + 40.0, n) * NM
    lat, lon, _ = geo.direct(50.0, 8.0, 90.0, np.maximum(d, 0.0))
    lat = np.where(d < 0, 50.0, lat)
    lon = np.where(d < 0, 8.0 + d / NM / 38.6, lon)
    x = d / NM
    alt = np.minimum.reduce([3000.0 + 10000.0 * (x + 40.0) / 40.0 * 0.7 + 100.0 * np.maximum(x, 0),
                             np.full(n, float(cruise_ft)),
                             3000.0 + 10000.0 * (length_nm + 40.0 - x) / 40.0 * 0.7
                             + 100.0 * np.maximum(length_nm - x, 0)])
    t = 1_700_000_000.0 + np.arange(n) * (x[1] - x[0]) / 420.0 * 3600.0
    return Track(time_s=t, lat=lat, lon=lon, alt_ft=alt, gs_kt=np.full(n, np.nan), heading=np.full(n, np.nan),
                 estimated=np.zeros(n, dtype=bool))


def test_short_segments_get_waypoints_at_a_third_and_very_short_ones_are_refused():
    from flightopt import geo
    from flightopt.units import NM

    tr = _synthetic_track(400.0)
    i0, i1 = tracks.cut_points(tr)
    r = tracks.reference_route(tr, i0, i1)
    d, _, _ = geo.inverse(r.lat[:-1], r.lon[:-1], r.lat[1:], r.lon[1:])
    cum = np.concatenate([[0.0], np.cumsum(d)]) / NM
    total = cum[-1]
    assert 380 < total < 480
    assert cum[r.initial_cruise_node] == pytest.approx(total / 3, abs=2.5)
    assert total - cum[r.eoc_node] == pytest.approx(total / 3, abs=2.5)
    assert r.cruise_alt_ft == (28000,)
    long = tracks.reference_route(_synthetic_track(1200.0))
    d, _, _ = geo.inverse(long.lat[:-1], long.lon[:-1], long.lat[1:], long.lon[1:])
    assert np.concatenate([[0.0], np.cumsum(d)])[long.initial_cruise_node] / NM == pytest.approx(300.0, abs=2.5)
    with pytest.raises(TrackError, match="too short"):
        tracks.reference_route(_synthetic_track(40.0, cruise_ft=12000))


def test_a_400_nm_domestic_track_gives_a_reference_and_a_comparison(tmp_path):
    import json as _json

    from click.testing import CliRunner

    from flightopt.cli import cli

    tr = _synthetic_track(400.0)
    p = tmp_path / "short.csv"
    rows = ["time,lat,lon,alt_ft"] + [f"{utc_iso(tr.time_s[k] - 1_700_000_000 + 1294999200)},{tr.lat[k]:.5f},"
                                      f"{tr.lon[k]:.5f},{tr.alt_ft[k]:.0f}" for k in range(tr.n)]
    p.write_text("\n".join(rows) + "\n")
    r = CliRunner().invoke(cli, ["reference", "--track", str(p), "--aircraft", "A320", "--generations", 15,
                                 "--out", str(tmp_path / "ref")])
    assert r.exit_code == 0, r.output
    comp = _json.loads((tmp_path / "ref" / "comparison.json").read_text())
    assert comp["reference"]["valid"] and comp["optimized"]["total_cost_kg"] > 0
    assert comp["reference_route"]["max_track_deviation_nm"] <= 5.0
