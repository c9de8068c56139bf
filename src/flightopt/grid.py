"""The routing grid (METHOD.md section 3).

The orthodrome (geodesic) from start to end is cut into N = ceil(L / step)
equal segments; at each of the N + 1 along-track nodes a geodesic
perpendicular to the orthodrome carries ``side = ceil(max_dev / lateral_step)``
nodes every ``lateral_step`` on each side. Lateral offset j > 0 is to the
right of the direction of flight, j < 0 to the left.

A flight moves one node along track per segment and at most ``nw`` lateral
steps sideways, so the usable nodes form a diamond
|j| <= min(nw i, nw (N - i), side). For every usable node and each of its
<= 2 nw + 1 usable successors, the sea-level length and the departure and
arrival azimuths of the (geodesic) segment are precomputed in arrays indexed
(i, j + side, s + nw).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from flightopt import geo
from flightopt.errors import GridError
from flightopt.units import NM


MAX_ROUTE_NM = 10_000.0     # longer routes are refused: beyond any airliner, and the antipode is 10,800 NM away


class GridArrays(NamedTuple):
    """The routing grid as the compiled kernels read it (NaN-free): node
    positions [deg] and ids (n + 1, 2 side + 1), and per segment start node
    and sideways move s (n, 2 side + 1, 2 Nw + 1) the sea-level length [m]
    and the azimuths at departure and arrival [deg]."""

    lat: np.ndarray
    lon: np.ndarray
    seg_len_m: np.ndarray
    az_dep: np.ndarray
    az_arr: np.ndarray
    node_id: np.ndarray


@dataclass(frozen=True, eq=False)
class RoutingGrid:
    """A routing grid. Arrays: nodes (N + 1, 2 side + 1); segments (N, 2 side + 1, 2 nw + 1)."""

    start: tuple            # (lat, lon) deg
    end: tuple
    earth: str
    ort_m: float            # orthodrome length, m
    n_seg: int              # N
    side: int               # nodes per side
    nw: int                 # max lateral steps per segment
    step_m: float           # along-track segment length on the orthodrome, m
    lateral_step_m: float
    lat: np.ndarray         # (N + 1, 2 side + 1) deg
    lon: np.ndarray         # (N + 1, 2 side + 1) deg, continuous along track
    usable: np.ndarray      # (N + 1, 2 side + 1) bool: inside the diamond
    node_id: np.ndarray     # (N + 1, 2 side + 1) int: row of the node in node tables, -1 if unusable
    seg_len_m: np.ndarray   # (N, 2 side + 1, 2 nw + 1) sea-level length, NaN if no such segment
    seg_az_dep: np.ndarray  # departure azimuth (deg)
    seg_az_arr: np.ndarray  # arrival azimuth (deg)
    ort_az: np.ndarray      # (N + 1,) azimuth of the orthodrome at each along-track node

    # ------------------------------------------------------------ sizes
    @property
    def offsets(self) -> np.ndarray:
        return np.arange(-self.side, self.side + 1)

    @property
    def nodes_total(self) -> int:
        return int(self.usable.sum())

    @property
    def max_across(self) -> int:
        return int(self.usable.sum(axis=1).max())

    def max_offset(self, i):
        """Largest usable |j| at along-track node(s) i."""
        i = np.asarray(i)
        return np.minimum(np.minimum(self.nw * i, self.nw * (self.n_seg - i)), self.side)

    def node_latlon(self):
        """(lat, lon) [deg] of the usable nodes, in node_id order."""
        m = self.usable
        return self.lat[m], self.lon[m]

    def summary(self) -> dict:
        return {
            "ort_nm": round(self.ort_m / NM, 3),
            "segments": self.n_seg,
            "segment_nm": round(self.step_m / NM, 4),
            "nodes_along": self.n_seg + 1,
            "nodes_total": self.nodes_total,
            "max_across": self.max_across,
            "lateral_step_nm": round(self.lateral_step_m / NM, 4),
            "nodes_per_side": self.side,
            "max_lateral_steps": self.nw,
            "earth": self.earth,
        }

    # ------------------------------------------------------------ export
    def to_geojson(self) -> dict:
        """GeoJSON FeatureCollection: the orthodrome, the diamond outline and the usable nodes."""
        c = self.side
        ort = [[float(lo), float(la)] for la, lo in zip(self.lat[:, c], self.lon[:, c])]
        i = np.arange(self.n_seg + 1)
        jmax = self.max_offset(i)
        right = [[float(self.lon[k, c + jmax[k]]), float(self.lat[k, c + jmax[k]])] for k in i]
        left = [[float(self.lon[k, c - jmax[k]]), float(self.lat[k, c - jmax[k]])] for k in i[::-1]]
        la, lo = self.node_latlon()
        ii, jj = np.nonzero(self.usable)
        feats = [
            {"type": "Feature", "properties": {"name": "orthodrome", "length_nm": self.ort_m / NM},
             "geometry": {"type": "LineString", "coordinates": ort}},
            {"type": "Feature", "properties": {"name": "grid outline"},
             "geometry": {"type": "Polygon", "coordinates": [right + left + [right[0]]]}},
            {"type": "Feature", "properties": {"name": "nodes", "i": ii.tolist(), "j": (jj - c).tolist()},
             "geometry": {"type": "MultiPoint",
                          "coordinates": [[float(x), float(y)] for x, y in zip(lo, la)]}},
        ]
        return {"type": "FeatureCollection", "features": feats}

    def write_geojson(self, path) -> None:
        with open(path, "w") as fh:
            json.dump(self.to_geojson(), fh)


def build(start, end, *, step_nm: float = 50.0, max_dev_nm: float = 500.0,
          lateral_step_nm: float = 10.0, max_lateral_steps: int = 2,
          earth: str = "wgs84") -> RoutingGrid:
    """Build the routing grid between ``start`` and ``end`` = (lat, lon) [deg].

    Distances in NM (the aviation edge); everything stored in SI.
    Raises :class:`GridError` for settings outside their ranges or a route
    shorter than two segments.
    """
    for name, v, lo in (("step_nm", step_nm, 1.0), ("max_dev_nm", max_dev_nm, 0.0),
                        ("lateral_step_nm", lateral_step_nm, 0.1)):
        if not (np.isfinite(v) and v >= lo):
            raise GridError(f"grid.{name} = {v} must be >= {lo:g}")
    if int(max_lateral_steps) != max_lateral_steps or max_lateral_steps < 0:
        raise GridError(f"grid.max_lateral_steps = {max_lateral_steps} must be a whole number >= 0")
    if earth not in geo.EARTHS:
        raise GridError(f"grid.earth = {earth!r}; allowed: {', '.join(geo.EARTHS)}")
    (lat0, lon0), (lat1, lon1) = (tuple(map(float, start)), tuple(map(float, end)))
    for name, la in (("start", lat0), ("end", lat1)):
        if not -90.0 <= la <= 90.0:
            raise GridError(f"{name} latitude {la} must be in [-90, 90]")
    nw = int(max_lateral_steps)
    length, az0, _ = geo.inverse(lat0, lon0, lat1, lon1, earth)
    length = float(length)
    if length > MAX_ROUTE_NM * NM:
        raise GridError(f"route of {length / NM:,.0f} NM: longer than any airliner flies (the longest scheduled "
                        f"flights are under 9,600 NM), and near the antipode the great circle is not defined; "
                        f"plan it in two legs (at most {MAX_ROUTE_NM:,.0f} NM)")
    n = math.ceil(length / (step_nm * NM) - 1e-9)
    if n < 2:
        raise GridError(f"route of {length / NM:.1f} NM is shorter than two segments of "
                        f"grid.step_nm = {step_nm:g} NM; use a smaller step_nm or a longer route")
    step = length / n
    side = math.ceil(max_dev_nm / lateral_step_nm - 1e-9)
    lstep = lateral_step_nm * NM
    from flightopt import resources

    nodes, need = resources.grid_bytes(n, side, nw)
    resources.check(f"routing grid of {n:,} segments x {2 * side + 1} columns", nodes, need,
                    "use a larger grid.step_nm or lateral_step_nm, or a smaller max_dev_nm")

    # along-track nodes and the orthodrome's azimuth there
    d = step * np.arange(n + 1)
    clat, clon, caz = geo.direct(lat0, lon0, float(az0), d, earth)
    clat[0], clon[0], caz[0] = lat0, lon0, float(az0)
    # lateral nodes on the perpendicular geodesics (j > 0: right of track)
    j = np.arange(-side, side + 1)
    az = caz[:, None] + np.where(j >= 0, 90.0, -90.0)[None, :]
    lat, lon, _ = geo.direct(clat[:, None], clon[:, None], az, (np.abs(j) * lstep)[None, :], earth)
    lat = np.array(lat)
    lon = np.array(lon)
    lat[:, side], lon[:, side] = clat, clon
    lon = geo.unwrap_lon(geo.unwrap_lon(lon).T).T     # continuous along and across track
    lon -= 360.0 * np.round((lon[0, side] - lon0) / 360.0)
    if np.any(np.abs(lat) > 89.999):
        raise GridError("the routing grid reaches a pole; reduce grid.max_dev_nm")

    ii = np.arange(n + 1)[:, None]
    jmax = np.minimum(np.minimum(nw * ii, nw * (n - ii)), side)
    usable = np.abs(j)[None, :] <= jmax
    node_id = np.full(usable.shape, -1, dtype=np.int64)
    node_id[usable] = np.arange(int(usable.sum()))

    # successor segments of every usable node
    s = np.arange(-nw, nw + 1)
    jt = j[None, :, None] + s[None, None, :]                      # target column offsets
    ok = usable[:-1, :, None] & (np.abs(jt) <= side)
    jt_c = np.clip(jt + side, 0, 2 * side)
    ok &= usable[np.arange(1, n + 1)[:, None, None], jt_c]
    la1 = np.broadcast_to(lat[:-1, :, None], ok.shape)
    lo1 = np.broadcast_to(lon[:-1, :, None], ok.shape)
    la2 = lat[np.arange(1, n + 1)[:, None, None], jt_c]
    lo2 = lon[np.arange(1, n + 1)[:, None, None], jt_c]
    seg_len = np.full(ok.shape, np.nan)
    az_dep = np.full(ok.shape, np.nan)
    az_arr = np.full(ok.shape, np.nan)
    dist, a1, a2 = geo.inverse(la1[ok], lo1[ok], la2[ok], lo2[ok], earth)
    seg_len[ok], az_dep[ok], az_arr[ok] = dist, a1, a2
    return RoutingGrid(start=(lat0, lon0), end=(lat1, lon1), earth=earth, ort_m=length, n_seg=n,
                       side=side, nw=nw, step_m=step, lateral_step_m=lstep, lat=lat, lon=lon,
                       usable=usable, node_id=node_id, seg_len_m=seg_len, seg_az_dep=az_dep,
                       seg_az_arr=az_arr, ort_az=caz)


def from_waypoints(lat, lon, earth: str = "wgs84") -> RoutingGrid:
    """A one-column "grid" through a list of waypoints (an arbitrary route, e.g.
    a reference plan from a recorded track): N = waypoints - 1 segments,
    side = nw = 0, so the only lateral plan is all zeros and the simulator flies
    the geodesic legs between the waypoints."""
    lat = np.asarray(lat, dtype=np.float64)
    lon = geo.unwrap_lon(np.asarray(lon, dtype=np.float64))
    if lat.ndim != 1 or lat.size < 3 or lat.shape != lon.shape:
        raise GridError(f"a route needs at least 3 waypoints (lat, lon arrays of one shape), got {lat.size}")
    if np.any(np.abs(lat) > 90.0):
        raise GridError("waypoint latitude outside [-90, 90]")
    d, a1, a2 = geo.inverse(lat[:-1], lon[:-1], lat[1:], lon[1:], earth)
    if np.any(d < 1.0):
        raise GridError("two consecutive waypoints coincide")
    n = lat.size - 1
    length, _, _ = geo.inverse(lat[0], lon[0], lat[-1], lon[-1], earth)
    caz = np.concatenate([a1, [a2[-1]]])
    return RoutingGrid(start=(float(lat[0]), float(lon[0])), end=(float(lat[-1]), float(lon[-1])), earth=earth,
                       ort_m=float(length), n_seg=n, side=0, nw=0, step_m=float(d.mean()), lateral_step_m=0.0,
                       lat=lat[:, None].copy(), lon=lon[:, None].copy(), usable=np.ones((n + 1, 1), dtype=bool),
                       node_id=np.arange(n + 1, dtype=np.int64)[:, None], seg_len_m=d[:, None, None].copy(),
                       seg_az_dep=a1[:, None, None].copy(), seg_az_arr=a2[:, None, None].copy(), ort_az=caz)
