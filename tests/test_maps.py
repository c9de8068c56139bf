"""The route map's own projection of lines and wind, and its one-draw tight crop."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("cartopy")

from flightopt import grid, report  # noqa: E402


@pytest.fixture(scope="module")
def frame():
    g = grid.build((40.64, -73.78), (51.47, -0.45), step_nm=150, max_dev_nm=300, lateral_step_nm=50)
    return report._map_frame(g)


def test_projected_lines_lie_on_the_coastline_and_follow_parallels(frame):
    import shapely

    ccrs, _ = report._cartopy()
    lines = report._projected_lines("physical", "coastline", frame.features_extent, frame.proj)
    assert len(lines) > 10
    pts = np.concatenate(lines)
    lonlat = ccrs.PlateCarree().transform_points(frame.proj, pts[:, 0], pts[:, 1])[:, :2]
    coast = shapely.union_all(list(report._simplified("physical", "coastline", frame.features_extent).geometries()))
    far = shapely.distance(coast, shapely.points(lonlat))
    assert far.max() < 1e-6                 # every drawn point is on the simplified coastline (added points too)
    # a straight lon/lat segment is cut into pieces of at most MAP_STEP_DEG
    seg = report._densified(np.array([[-120.0, 49.0], [-95.0, 49.0]]), report.MAP_STEP_DEG)
    assert seg.shape[0] == 101 and np.all(seg[:, 1] == 49.0) and np.abs(np.diff(seg[:, 0])).max() <= 0.25


def test_map_wind_takes_a_window_across_the_prime_meridian_in_order(frame):
    lon = np.arange(0.0, 360.0, 2.5)          # a 0..360 global field, the map's window runs over 0 deg
    lat = np.arange(-90.0, 90.1, 2.5)
    lon2, lat2 = np.meshgrid(lon, lat)
    speed = np.cos(np.radians(lon2)) + 1000.0 * lat2
    x, y, spd = report._map_wind(frame, lat2, lon2, speed)
    lon0, lon1, lat0, lat1 = frame.features_extent
    ccrs, _ = report._cartopy()
    back = ccrs.PlateCarree().transform_points(frame.proj, x, y)
    got_lon = (back[..., 0] - lon0) % 360.0 + lon0
    assert np.all(np.diff(got_lon, axis=1) > 0)                      # columns west to east, no jump
    assert got_lon.min() >= lon0 - 1e-6 and got_lon.max() <= lon1 + 1e-6
    assert np.allclose(back[..., 1], lat2[(lat >= lat0) & (lat <= lat1)][:, :x.shape[1]], atol=1e-6)
    assert np.allclose(spd, np.cos(np.radians(got_lon)) + 1000.0 * back[..., 1], atol=1e-6)   # values in place


def test_one_draw_crop_is_savefigs_tight_box(tmp_path):
    from PIL import Image

    plt = report._plt()
    fig = plt.figure(figsize=(6, 4), dpi=100)
    ax = fig.add_subplot(1, 1, 1)
    ax.plot([0, 1], [0, 1])
    ax.set_title("a title")
    fig.colorbar(ax.scatter([0, 1], [0, 1], c=[0, 1]), ax=ax, label="a label")
    fig.savefig(tmp_path / "tight.png", bbox_inches="tight")
    report._save_tight(fig, str(tmp_path / "crop.png"))
    plt.close(fig)
    with Image.open(tmp_path / "tight.png") as ia, Image.open(tmp_path / "crop.png") as ib:
        a, b = ia, ib
    assert abs(a.size[0] - b.size[0]) <= 1 and abs(a.size[1] - b.size[1]) <= 1
    assert b.size[0] < 600 and b.size[1] < 400         # cut: the figure is 600 x 400 px
