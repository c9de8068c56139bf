"""The reference route of a recorded track: waypoints keeping every track point within 5 NM."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flightopt import geo
from flightopt.errors import TrackError
from flightopt.tracks.model import Track
from flightopt.tracks.analysis import altitude_steps, cut_points
from flightopt.units import NM


MIN_SEGMENT_NM = 90.0         # shortest 10,000 ft segment with climb, cruise and descent waypoints 30 NM apart


def _cross_track_m(lat1, lon1, lat2, lon2, plat, plon) -> np.ndarray:
    """Distance [m] of points from the great-circle segment 1 -> 2 (the
    cross-track distance, or the distance to the nearer end beyond them), on
    the sphere of radius R_EARTH (5 NM tolerances make its error negligible)."""
    R = geo.R_EARTH
    d13, a13, _ = geo.inverse(lat1, lon1, plat, plon, "sphere")
    d12, a12, _ = geo.inverse(lat1, lon1, lat2, lon2, "sphere")
    dxt = np.arcsin(np.clip(np.sin(d13 / R) * np.sin(np.radians(a13 - a12)), -1.0, 1.0)) * R
    along = np.arccos(np.clip(np.cos(d13 / R) / np.maximum(np.cos(dxt / R), 1e-12), -1.0, 1.0)) * R
    behind = np.cos(np.radians(a13 - a12)) < 0.0
    d23, _, _ = geo.inverse(lat2, lon2, plat, plon, "sphere")
    out = np.abs(dxt)
    out = np.where(behind, d13, out)
    out = np.where(~behind & (along > d12), d23, out)
    return out


def five_nm_waypoints(tr: Track, i0: int, i1: int, tol_nm: float = 5.0, lookahead: int = 20) -> list[int]:
    """METHOD.md section 8, step 3: from the first point, the next waypoint is
    the farthest track point such that every point between lies within
    ``tol_nm`` of the great-circle segment. Returns track indices. The search
    scans forward and stops ``lookahead`` points after the last feasible one
    (a track that strays and comes back could make a later point feasible
    again; this bounds the work)."""
    tol = tol_nm * NM
    wps = [i0]
    a = i0
    while a < i1:
        best = a + 1
        b = a + 2
        while b <= i1 and b - best <= lookahead:
            if _feasible(tr, a, b, tol):
                best = b
            b += 1
        wps.append(best)
        a = best
    return wps


def _feasible(tr, a, b, tol) -> bool:
    if b - a < 2:
        return True
    k = np.arange(a + 1, b)
    d = _cross_track_m(tr.lat[a], tr.lon[a], tr.lat[b], tr.lon[b], tr.lat[k], tr.lon[k])
    return bool(np.all(d <= tol))


def point_along(lat, lon, dist_m: float):
    """(lat, lon) at ``dist_m`` along the polyline of waypoints (geodesic legs)
    and the leg index it falls in."""
    d, az, _ = geo.inverse(lat[:-1], lon[:-1], lat[1:], lon[1:])
    cum = np.concatenate([[0.0], np.cumsum(d)])
    k = int(np.clip(np.searchsorted(cum, dist_m, side="right") - 1, 0, d.size - 1))
    la, lo, _ = geo.direct(lat[k], lon[k], az[k], dist_m - cum[k])
    return float(la), float(lo), k


@dataclass(frozen=True)
class ReferenceRoute:
    """The reference lateral route and its vertical template."""

    lat: np.ndarray                  # waypoints, deg
    lon: np.ndarray
    initial_cruise_node: int         # the waypoint 300 NM (short segments: a third of it) from the start
    eoc_node: int                    # the waypoint as far before the end
    change_nodes: tuple              # waypoints where a recorded step climb starts
    cruise_alt_ft: tuple             # altitude of each cruise section (1,000 ft multiples)
    steps: tuple                     # the recorded steps (altitude_steps)
    track_index: tuple               # track point of each waypoint (-1 if inserted)


def reference_route(tr: Track, i0: int | None = None, i1: int | None = None, tol_nm: float = 5.0,
                    extra_nm: float = 300.0) -> ReferenceRoute:
    """The lateral reference plan (5 NM rule, waypoints at ``extra_nm``
    (300 NM) from both ends -- on a segment shorter than three times that,
    at a third of its length, so a 400 NM domestic flight gets them 133 NM
    from each end -- and at the start of every recorded step climb) and the
    cruise sections' altitudes (recorded levels rounded to 1,000 ft, never
    decreasing). A segment under MIN_SEGMENT_NM is refused."""
    if i0 is None or i1 is None:
        i0, i1 = cut_points(tr)
    idx = five_nm_waypoints(tr, i0, i1, tol_nm)
    lat = [float(tr.lat[i]) for i in idx]
    lon = [float(tr.lon[i]) for i in idx]
    tix = list(idx)
    lat_a, lon_a = np.array(lat), np.array(geo.unwrap_lon(lon))
    d, _, _ = geo.inverse(lat_a[:-1], lon_a[:-1], lat_a[1:], lon_a[1:])
    total = float(d.sum())
    steps = altitude_steps(tr, i0, i1)
    dist_tr = tr.along_track_m()
    # positions to hold a waypoint: 300 NM from both ends, and the steps (by the
    # track's distance, scaled onto the waypoint path)
    scale = total / max(dist_tr[i1] - dist_tr[i0], 1.0)
    if total < MIN_SEGMENT_NM * NM:
        raise TrackError(f"the track's 10,000 ft segment is {total / NM:.0f} NM long: too short for a climb, a "
                         f"cruise and a descent (need at least {MIN_SEGMENT_NM:.0f} NM)")
    extra = min(extra_nm * NM, total / 3.0)
    marks = [("init", extra), ("eoc", total - extra)]
    for s in steps[1:]:
        marks.append(("step", (dist_tr[s["i"]] - dist_tr[i0]) * scale))
    nodes = {}
    for kind, dm in sorted(marks, key=lambda x: x[1]):
        lat_a, lon_a = np.array(lat), np.array(lon)
        d, _, _ = geo.inverse(lat_a[:-1], lon_a[:-1], lat_a[1:], lon_a[1:])
        cum = np.concatenate([[0.0], np.cumsum(d)])
        near = int(np.argmin(np.abs(cum - dm)))
        if abs(cum[near] - dm) <= 2.0 * NM and 0 < near < len(lat) - 1:
            k = near
        else:
            la, lo, leg = point_along(lat_a, lon_a, dm)
            k = leg + 1
            lat.insert(k, la)
            lon.insert(k, lo)
            tix.insert(k, -1)
            for key in nodes:
                nodes[key] = [n + 1 if n >= k else n for n in nodes[key]]
        nodes.setdefault(kind, []).append(k)
    init, eoc = nodes["init"][0], nodes["eoc"][0]
    levels = [int(round(s["alt_ft"] / 1000.0)) * 1000 for s in steps] or \
        [int(round(tr.alt_ft[i0:i1].max() / 1000.0)) * 1000]
    # the altitude of each section: the level flown at the initial-cruise node
    # (steps before it are folded into the climb), then the level after each step
    step_nodes = nodes.get("step", [])
    first = levels[0]
    for lv, n in zip(levels[1:], step_nodes):
        if n <= init:
            first = lv
    by_node = {}
    for lv, n in zip(levels[1:], step_nodes):
        if init < n < eoc:
            by_node[n] = lv                 # two steps at one waypoint: the later level
    change = sorted(by_node)
    alts = [first] + [by_node[n] for n in change]
    for k in range(1, len(alts)):
        alts[k] = max(alts[k], alts[k - 1])
    return ReferenceRoute(lat=np.array(lat), lon=np.array(geo.unwrap_lon(lon)), initial_cruise_node=init,
                          eoc_node=eoc, change_nodes=tuple(change), cruise_alt_ft=tuple(int(a) for a in alts),
                          steps=tuple(steps), track_index=tuple(tix))


def max_deviation_nm(tr: Track, i0: int, i1: int, lat, lon) -> float:
    """Largest distance [NM] of the track points i0..i1 from the waypoint polyline."""
    best = np.full(i1 - i0 + 1, np.inf)
    k = np.arange(i0, i1 + 1)
    for a in range(len(lat) - 1):
        d = _cross_track_m(lat[a], lon[a], lat[a + 1], lon[a + 1], tr.lat[k], tr.lon[k])
        best = np.minimum(best, d)
    return float(best.max() / NM)
