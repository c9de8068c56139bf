import math

import numpy as np
import pytest
from geographiclib.geodesic import Geodesic

from flightopt import geo, grid
from flightopt.errors import GridError
from flightopt.units import NM

LHR = (51.5144, -1.0188)
JFK = (40.3386, -73.8018)
WGS = Geodesic.WGS84


@pytest.fixture(scope="module")
def demo_grid():
    return grid.build(LHR, JFK)


def test_orthodrome_cut_into_equal_segments(demo_grid):
    g = demo_grid
    ref = WGS.Inverse(*LHR, *JFK)["s12"]
    assert g.ort_m == pytest.approx(ref, abs=1e-6)
    assert g.n_seg == math.ceil(ref / (50 * NM)) == 60
    c = g.side
    for i in range(g.n_seg):
        s = WGS.Inverse(g.lat[i, c], g.lon[i, c], g.lat[i + 1, c], g.lon[i + 1, c])["s12"]
        assert s == pytest.approx(g.step_m, abs=1e-6)
    # the centre nodes lie on the orthodrome: distances add up
    d0 = WGS.Inverse(*LHR, g.lat[17, c], g.lon[17, c])["s12"]
    d1 = WGS.Inverse(g.lat[17, c], g.lon[17, c], *JFK)["s12"]
    assert d0 + d1 == pytest.approx(ref, abs=1e-5)
    assert (g.lat[-1, c], g.lon[-1, c]) == pytest.approx(JFK, abs=1e-9)


def test_lateral_nodes_perpendicular_and_equally_spaced(demo_grid):
    g = demo_grid
    c = g.side
    for i in (0, 13, 30, 59):
        track_az = WGS.Inverse(g.lat[i, c], g.lon[i, c], *JFK)["azi1"] if i < g.n_seg else None
        for j in (1, 7, 50):
            right = WGS.Inverse(g.lat[i, c], g.lon[i, c], g.lat[i, c + j], g.lon[i, c + j])
            left = WGS.Inverse(g.lat[i, c], g.lon[i, c], g.lat[i, c - j], g.lon[i, c - j])
            assert right["s12"] == pytest.approx(j * 10 * NM, abs=1e-6)
            assert left["s12"] == pytest.approx(j * 10 * NM, abs=1e-6)
            assert (right["azi1"] - track_az) % 360 == pytest.approx(90.0, abs=1e-6)
            assert (left["azi1"] - track_az) % 360 == pytest.approx(270.0, abs=1e-6)


def test_diamond_bounds(demo_grid):
    g = demo_grid
    i = np.arange(g.n_seg + 1)
    jmax = np.abs(g.offsets)[None, :]
    expected = jmax <= np.minimum(np.minimum(2 * i, 2 * (g.n_seg - i)), 50)[:, None]
    np.testing.assert_array_equal(g.usable, expected)
    assert g.usable[0].sum() == 1 and g.usable[-1].sum() == 1
    assert g.max_across == 101
    assert g.nodes_total == 3561
    assert (g.node_id[g.usable] == np.arange(g.nodes_total)).all() and (g.node_id[~g.usable] == -1).all()


def test_segment_tables_match_geographiclib(demo_grid):
    g = demo_grid
    rng = np.random.default_rng(0)
    ii, jj, ss = np.nonzero(np.isfinite(g.seg_len_m))
    pick = rng.choice(ii.size, 200, replace=False)
    for k in pick:
        i, j, s = ii[k], jj[k], ss[k]
        jt = j + s - g.nw
        r = WGS.Inverse(g.lat[i, j], g.lon[i, j], g.lat[i + 1, jt], g.lon[i + 1, jt])
        assert g.seg_len_m[i, j, s] == pytest.approx(r["s12"], abs=1e-6)
        assert g.seg_az_dep[i, j, s] == pytest.approx(r["azi1"], abs=1e-8)
        assert g.seg_az_arr[i, j, s] == pytest.approx(r["azi2"], abs=1e-8)
        assert g.usable[i, j] and g.usable[i + 1, jt]
    # every segment between two usable nodes with |step| <= nw is tabulated, no others
    for i in range(g.n_seg):
        for j in range(g.offsets.size):
            for s in range(-g.nw, g.nw + 1):
                jt = j + s
                should = g.usable[i, j] and 0 <= jt < g.offsets.size and g.usable[i + 1, jt]
                assert np.isfinite(g.seg_len_m[i, j, s + g.nw]) == should


def test_sphere_option_matches_haversine():
    g = grid.build(LHR, JFK, earth="sphere")
    la1, lo1, la2, lo2 = map(np.radians, (*LHR, *JFK))
    hav = 2 * np.arcsin(np.sqrt(np.sin((la2 - la1) / 2) ** 2 + np.cos(la1) * np.cos(la2) * np.sin((lo2 - lo1) / 2) ** 2))
    assert g.ort_m == pytest.approx(hav * geo.R_EARTH, rel=1e-12)
    assert g.n_seg == 60


def test_altitude_factor():
    assert geo.altitude_factor(0.0) == 1.0
    assert geo.altitude_factor(11000.0) == pytest.approx((3440.1 * NM + 11000.0) / (3440.1 * NM))


def test_antimeridian_and_high_latitude():
    # Tokyo -> Anchorage crosses 180 deg; longitudes stay continuous
    g = grid.build((35.55, 139.78), (61.17, -149.99), max_dev_nm=300)
    assert np.all(np.abs(np.diff(g.lon, axis=0)) < 20) and np.all(np.abs(np.diff(g.lon, axis=1)) < 20)
    c = g.side
    for i in (0, g.n_seg // 2, g.n_seg):
        s = WGS.Inverse(35.55, 139.78, g.lat[i, c], g.lon[i, c])["s12"]
        assert s == pytest.approx(i * g.step_m, abs=1e-5)
    # a polar route (Helsinki -> Vancouver over the Arctic)
    h = grid.build((60.32, 24.96), (49.19, -123.18), max_dev_nm=200)
    assert h.lat.max() > 75 and np.isfinite(h.seg_len_m[h.usable[:-1]]).any()


def test_short_route_refused():
    with pytest.raises(GridError, match="shorter than two segments"):
        grid.build((51.47, -0.45), (51.9, -0.6))


def test_bad_settings_refused():
    with pytest.raises(GridError, match="grid.step_nm"):
        grid.build(LHR, JFK, step_nm=0)
    with pytest.raises(GridError, match="grid.earth"):
        grid.build(LHR, JFK, earth="flat")


def test_geojson(demo_grid, tmp_path):
    p = tmp_path / "grid.geojson"
    demo_grid.write_geojson(p)
    import json

    gj = json.loads(p.read_text())
    names = [f["properties"]["name"] for f in gj["features"]]
    assert names == ["orthodrome", "grid outline", "nodes"]
    assert len(gj["features"][2]["geometry"]["coordinates"]) == demo_grid.nodes_total
    ring = gj["features"][1]["geometry"]["coordinates"][0]
    assert ring[0] == ring[-1]
