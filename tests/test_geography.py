"""#24's geographic pass: routes near a pole and across the antimeridian plan
and draw; (near-)antipodal endpoints are refused with one line."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from flightopt import grid
from flightopt.errors import GridError


@pytest.mark.parametrize("a, b", [((51.5, -0.5), (-51.5, 179.5)), ((10.0, 20.0), (-10.0, -160.0)),
                                  ((1.36, 103.99), (-8.0, -80.0))])
def test_near_antipodal_routes_are_refused(a, b):
    with pytest.raises(GridError, match="longer than any airliner flies") as e:
        grid.build(a, b)
    assert "\n" not in str(e.value)


def test_polar_and_antimeridian_grids_draw(tmp_path):
    from flightopt.report import POLAR_LAT, route_map

    polar = grid.build((40.64, -73.78), (22.31, 113.91), step_nm=100, max_dev_nm=300, lateral_step_nm=30)
    assert np.abs(polar.lat).max() >= POLAR_LAT                      # KJFK -> VHHH passes near the pole
    pacific = grid.build((35.55, 139.78), (37.62, -122.38), step_nm=100, max_dev_nm=300, lateral_step_nm=30)
    assert pacific.lon.max() - pacific.lon.min() < 180.0            # continuous across the antimeridian
    for name, g in (("polar", polar), ("pacific", pacific)):
        c = g.side
        route_map(g, [("orthodrome copy", g.lat[:, c], g.lon[:, c], {})], str(tmp_path / f"{name}.png"), title=name)
        assert (tmp_path / f"{name}.png").stat().st_size > 10_000


def test_the_page_of_a_polar_route_is_polar_and_turned(tmp_path):
    import json
    import re

    from flightopt.report.rta_page import W_PX, options_page

    g = grid.build((40.64, -73.78), (22.31, 113.91), step_nm=100, max_dev_nm=300, lateral_step_nm=30)
    c = g.side
    route = tmp_path / "route.geojson"
    route.write_text(json.dumps({"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {},
        "geometry": {"type": "LineString", "coordinates": [[float(a), float(b)] for a, b in
                                                            zip(g.lon[:, c], g.lat[:, c])]}}]}))
    entry = {"k": 0, "window": "optimum", "status": "valid", "arrival": "", "fuel": "1", "tc": "1", "delta": "",
             "atc": "", "files": (str(route), str(tmp_path / "none.csv"))}
    page = options_page(str(tmp_path / "p.html"), g, "polar", [entry], None)
    pts = re.search(r'class="route"[^>]*points="([^"]+)"', Path(page).read_text()).group(1)
    xy = np.array([[float(v) for v in p.split(",")] for p in pts.split()])
    assert xy[:, 0].min() >= 0 and xy[:, 0].max() <= W_PX          # inside the map
    assert xy[-1, 0] - xy[0, 0] > 0.8 * W_PX * 0.8                  # turned: start at the left, end at the right
    assert abs(xy[-1, 1] - xy[0, 1]) < 5.0
