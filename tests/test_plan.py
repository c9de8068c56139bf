import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flightopt.errors import PlanError
from flightopt.plan import FlightPlan, LateralPlan, VerticalPlan, decode, encode
from flightopt.scenario import load_scenario


@pytest.fixture(scope="module")
def demo():
    sc = load_scenario("demo", check_weather=False)
    return sc, sc.grid_model()


def vplan(n=10, alts=None, **kw):
    alts = alts or [35000] * n
    d = dict(climb_cas_kt=300, climb_mach=0.82, cruise_alt_ft=alts, cruise_mach=[0.84] * n, final_mach=0.83,
             descent_mach=0.82, descent_cas_kt=290)
    d.update(kw)
    return VerticalPlan(**d)


def test_tsc601_tracks_are_valid_lateral_plans():
    sc = load_scenario("tsc601", check_weather=False)
    g = sc.grid_model()
    for spec in sc.lateral_plans:
        LateralPlan(spec.offsets).validate(g)


def test_lateral_validation(demo):
    _, g = demo
    LateralPlan([0] * 61).validate(g)
    with pytest.raises(PlanError, match="has 60 offsets; the grid has 61 nodes"):
        LateralPlan([0] * 60).validate(g)
    bad = [0, 2, 5] + [0] * 58
    with pytest.raises(PlanError, match="moves 3 steps between nodes 1 and 2; at most 2"):
        LateralPlan(bad).validate(g)
    with pytest.raises(PlanError, match="start and end at offset 0"):
        LateralPlan([0] * 60 + [2]).validate(g)
    wide = list(range(0, 53, 2)) + [52] * 8 + list(range(50, -1, -2))     # beyond the 50 nodes per side
    assert len(wide) == 61
    with pytest.raises(PlanError, match=r"offset 52 at node 26 is outside the grid \(\|offset\| <= 50\)"):
        LateralPlan(wide).validate(g)


def test_vertical_validation(demo):
    sc, _ = demo
    t = sc.vertical
    vplan().validate(t, limits=(330, 0.89))
    with pytest.raises(PlanError, match="step descents are not allowed"):
        vplan(alts=[35000, 37000, 36000] + [37000] * 7).validate(t)
    with pytest.raises(PlanError, match="not a multiple of 1,000 ft"):
        vplan(alts=[35500] * 10).validate(t)
    with pytest.raises(PlanError, match=r"cruise altitude 45000 ft \(segment 0\) is outside \[28000, 43000\]"):
        vplan(alts=[45000] * 10).validate(t)
    with pytest.raises(PlanError, match=r"climb CAS \(kt\) 325 is outside \[250, 320\]"):
        vplan(climb_cas_kt=325).validate(t, limits=(330, 0.89))
    with pytest.raises(PlanError, match=r"cruise Mach \(segment 10\) 0.885 is outside \[0.68, 0.88\]"):
        vplan(final_mach=0.885).validate(t, limits=(330, 0.89))
    with pytest.raises(PlanError, match="the template has 10 cruise segments"):
        vplan(n=9).validate(t)


def test_discrete_values():
    v = vplan(climb_mach=0.82049, climb_cas_kt=300.4)
    assert v.climb_mach == 0.82 and v.climb_cas_kt == 300


def test_json_round_trip_and_errors(demo, tmp_path):
    p = FlightPlan(LateralPlan([0, 1, 2] + [3] * 56 + [2, 0]), vplan())
    q = FlightPlan.from_json(p.to_json())
    assert q == p
    f = tmp_path / "p.json"
    f.write_text(p.to_json())
    assert FlightPlan.load(f) == p
    with pytest.raises(PlanError, match="not valid JSON"):
        FlightPlan.from_json("{", "x.json")
    with pytest.raises(PlanError, match="not a flightopt plan"):
        FlightPlan.from_json("[1, 2]", "x.json")
    d = p.to_dict()
    d["vertical"]["climb_mach"] = "fast"
    with pytest.raises(PlanError, match="vertical.climb_mach must be a number"):
        FlightPlan.from_dict(d, "x.json")
    d = p.to_dict()
    del d["vertical"]["final_mach"]
    with pytest.raises(PlanError, match="vertical: keys must be"):
        FlightPlan.from_dict(d, "x.json")
    with pytest.raises(PlanError, match="cannot read"):
        FlightPlan.load(tmp_path / "none.json")


def test_route_exports(demo):
    _, g = demo
    off = [0, 2, 4, 6, 8] + [10] * 51 + [8, 6, 4, 2, 0]
    p = FlightPlan(LateralPlan(off), vplan())
    p.lateral.validate(g)
    assert p.lateral.turning_points().tolist() == [0, 5, 55, 60]
    route = p.route_string(g).split()
    assert len(route) == 4 and route[0] == "5131N00101W" and route[-1] == "4020N07348W"
    gj = p.to_geojson(g, {"name": "test"})
    assert gj["geometry"]["type"] == "LineString" and len(gj["geometry"]["coordinates"]) == 61
    assert gj["properties"]["route"] == p.route_string(g)
    json.dumps(gj)


@settings(max_examples=50, deadline=None)
@given(st.lists(st.integers(-2, 2), min_size=60, max_size=60), st.lists(st.integers(28, 43), min_size=10,
                                                                          max_size=10))
def test_encode_decode_round_trip(steps, alts):
    off = np.cumsum([0] + steps)
    off[-1] = 0
    p = FlightPlan(LateralPlan(off.tolist()), vplan(alts=sorted(a * 1000 for a in alts)))
    lat, vert = encode([p, p])
    assert lat.shape == (2, 61) and vert.shape == (2, 25)
    assert decode(lat, vert) == [p, p]
