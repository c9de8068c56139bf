"""Airspace on a routing grid: which grid segments pass through which area,
and where (docs/constraints.md).

Every grid segment is the geodesic between its two nodes; it is sampled every
``SAMPLE_NM`` and the sampled line intersected with each area (shapely, in
lon/lat, as RFC 7946 draws polygon edges). The result, per area and segment,
is the set of fractions of the segment inside the area. From it:

* a segment through a *static closed* area (all levels, always active) is
  blocked: a route using it is invalid whatever its vertical plan
  (:meth:`Airspace.blocked_rows`), the optimisers' lateral moves are repaired
  onto the nearest route that avoids such segments (:meth:`Airspace.repair`) and
  the DP does not expand them (:meth:`Airspace.edge_ok`);
* a static avoid area costs ``cost_kg_per_nm`` x the NM flown inside
  (:meth:`Airspace.static_cost`);
* an area with a level band or an active period is checked on the simulated
  trajectory (:meth:`Airspace.check_trajectory`): the altitude and time between
  two integration points are linear in the distance flown, as the simulator
  integrates them, and the plan violates the area if inside it, for any
  distance > 0, it is inside the band during the active period.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from flightopt import geo
from flightopt.errors import AirspaceError
from flightopt.units import NM

SAMPLE_NM = 2.0


@dataclass(frozen=True, eq=False)
class Airspace:
    areas: tuple                # Area
    inside: np.ndarray          # (A, n, 2 side + 1, 2 nw + 1) fraction of each segment inside each area
    pieces: tuple               # per area {(i, j, s): ((f0, f1), ...)} fractions of the segment inside
    blocked: np.ndarray         # (n, 2 side + 1, 2 nw + 1) bool: through a static closed area
    exists: np.ndarray          # (n, 2 side + 1, 2 nw + 1) bool: a segment of the grid
    seg_len_m: np.ndarray       # the grid's segment lengths (NaN: no segment)
    side: int
    nw: int
    vias: tuple = ()            # Via, in along-track order
    via_blocked: np.ndarray | None = None   # (n, 2 side + 1, 2 nw + 1) bool: abreast of a via point, too far from it

    @property
    def digest(self) -> str:
        """SHA-256 of the areas as GeoJSON (what a checkpoint's fingerprint records)."""
        import hashlib
        import json

        feats = [a.to_feature() for a in self.areas] + [v.summary() for v in self.vias]
        return hashlib.sha256(json.dumps(feats, sort_keys=True).encode()).hexdigest()

    @property
    def dynamic(self) -> np.ndarray:
        """Indices of the areas checked on the trajectory (level band or active period)."""
        return np.array([k for k, a in enumerate(self.areas) if not a.static], dtype=np.int64)

    def relaxed(self) -> "Airspace":
        """This airspace without its areas with a level band or an active
        period: every plan valid here is valid here too, at no more cost
        (the lower-bound problem of the routing-grid DP)."""
        keep = [a for a, ar in enumerate(self.areas) if ar.static]
        return dataclasses.replace(self, areas=tuple(self.areas[a] for a in keep), inside=self.inside[keep],
                                   pieces=tuple(self.pieces[a] for a in keep))

    def restricted(self) -> "Airspace":
        """This airspace with every area made to apply at every level and
        always: a plan valid there is valid here, at no less cost there (the
        upper-bound problem of the routing-grid DP)."""
        whole = {"lower_m": -math.inf, "upper_m": math.inf, "t_from": -math.inf, "t_to": math.inf,
                 "lower_fl": None, "upper_fl": None, "active_from": None, "active_to": None}
        areas = tuple(ar if ar.static else dataclasses.replace(ar, **whole) for ar in self.areas)
        blocked = self.blocked.copy()
        for a, ar in enumerate(areas):
            if ar.kind == "closed":
                blocked |= self.inside[a] > 0
        return dataclasses.replace(self, areas=areas, blocked=blocked)

    def edge_ok(self) -> np.ndarray:
        """(n, 2 side + 1, 2 nw + 1) uint8: the segment exists and is not blocked."""
        return (self.exists & ~self.blocked).astype(np.uint8)

    def edge_costs(self) -> np.ndarray:
        """(n, 2 side + 1, 2 nw + 1) float: -1 for a segment that does not
        exist or is blocked, else the cost [kg] of the static avoid areas it
        passes (cost_kg_per_nm x NM inside; the routing-grid DP's edge table)."""
        out = np.where(self.exists & ~self.blocked, 0.0, -1.0)
        length = np.nan_to_num(self.seg_len_m) / NM
        for a, ar in enumerate(self.areas):
            if ar.static and ar.kind == "avoid":
                out += np.where(out >= 0.0, ar.cost_kg_per_nm * (self.inside[a] * length), 0.0)   # in float64
        return out

    def repair(self, row: np.ndarray) -> np.ndarray | None:
        """The route nearest to ``row`` (least sum of |offset differences|)
        that uses no blocked segment: ``row`` itself when it uses none; None
        when no route avoids them. Deterministic (ties: the first found)."""
        row = np.asarray(row, dtype=np.int64)
        if not self.blocked.any():
            return row
        out = np.empty_like(row)
        return out if _nearest(row, self.edge_ok(), self.side, self.nw, out) else None

    def repair_rows(self, lat: np.ndarray) -> np.ndarray:
        """:meth:`repair` of every row that uses a blocked segment (the others unchanged)."""
        lat = np.array(lat, dtype=np.int64)
        hit = self.blocked_rows(lat)[0] if self.blocked.any() else np.zeros(lat.shape[0], dtype=bool)
        for r in np.flatnonzero(hit):
            lat[r] = self.repair(lat[r])
        return lat

    def _edges(self, lat: np.ndarray):
        lat = np.atleast_2d(np.asarray(lat, dtype=np.int64))
        n = lat.shape[1] - 1
        i = np.broadcast_to(np.arange(n), (lat.shape[0], n))
        return i, lat[:, :-1] + self.side, np.diff(lat, axis=1) + self.nw

    def blocked_rows(self, lat: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per route row: blocked?, the first static closed area it enters (-1)
        and the node index of the segment where it does."""
        i, j, s = self._edges(lat)
        b = self.blocked[i, j, s]
        hit = b.any(axis=1)
        first = np.where(hit, np.argmax(b, axis=1), -1)
        area = np.full(hit.size, -1, dtype=np.int64)
        for r in np.flatnonzero(hit):
            k = int(first[r])
            for a, ar in enumerate(self.areas):
                if ar.static and ar.kind == "closed" and self.inside[a, k, j[r, k], s[r, k]] > 0:
                    area[r] = a
                    break
            else:
                for q, v in enumerate(self.vias):
                    if v.segment == k:
                        area[r] = len(self.areas) + q
                        break
        return hit, area, first

    def static_cost(self, lat: np.ndarray) -> np.ndarray:
        """Per route row: the cost [kg] of the static avoid areas it passes."""
        if not any(a.static and a.kind == "avoid" for a in self.areas):     # nothing to add: skip the lookups
            return np.zeros(np.atleast_2d(lat).shape[0])
        i, j, s = self._edges(lat)
        cost = np.zeros(i.shape[0])
        length = np.nan_to_num(self.seg_len_m[i, j, s]) / NM
        for a, ar in enumerate(self.areas):
            if ar.static and ar.kind == "avoid":
                cost += ar.cost_kg_per_nm * (self.inside[a][i, j, s] * length).sum(axis=1)
        return cost

    def touches_dynamic(self, lat: np.ndarray) -> np.ndarray:
        """Per route row: does it pass through the footprint of an area with a
        level band or an active period (checked on the trajectory)?"""
        if self.dynamic.size == 0:
            return np.zeros(np.atleast_2d(lat).shape[0], dtype=bool)
        i, j, s = self._edges(lat)
        out = np.zeros(i.shape[0], dtype=bool)
        for a in self.dynamic:
            out |= (self.inside[a][i, j, s] > 0).any(axis=1)
        return out

    def intervals(self, a: int, row: np.ndarray) -> np.ndarray:
        """(k, 2) distances along the route [m] from WPT_init where route
        ``row`` is inside area ``a``'s polygon."""
        row = np.asarray(row, dtype=np.int64)
        i, j, s = (x[0] for x in self._edges(row))
        length = self.seg_len_m[i, j, s]
        cum = np.concatenate([[0.0], np.cumsum(length)])
        out = []
        for k in np.flatnonzero(self.inside[a][i, j, s] > 0):
            for f0, f1 in self.pieces[a][(int(k), int(j[k]), int(s[k]))]:
                out.append((cum[k] + f0 * length[k], cum[k] + f1 * length[k]))
        return np.array(out, dtype=np.float64).reshape(-1, 2)

    def check_trajectory(self, row, s_m, t_s, h_m) -> tuple[int, float, float]:
        """The areas with a level band or active period along one flown plan
        (route ``row``; trajectory distances [m], epoch times [s], altitudes
        [m] at its integration points): (first closed area entered or -1, the
        distance [m] where, the avoid cost [kg])."""
        s_m, t_s, h_m = (np.asarray(x, dtype=np.float64) for x in (s_m, t_s, h_m))
        order = np.argsort(s_m, kind="stable")
        s_m, t_s, h_m = s_m[order], t_s[order], h_m[order]
        first, where, cost = -1, math.inf, 0.0
        for a in self.dynamic:
            ar = self.areas[a]
            iv = self.intervals(int(a), row)
            if iv.shape[0] == 0:
                continue
            length, entry = _band_total(iv, s_m, t_s, h_m, ar.lower_m, ar.upper_m, ar.t_from, ar.t_to)
            if length <= 0.0:
                continue
            if ar.kind == "closed":
                if entry < where:
                    first, where = int(a), entry
            else:
                cost += ar.cost_kg_per_nm * length / NM
        return first, where, cost


@njit(cache=True)
def _band_total(iv, s_m, t_s, h_m, h_lo, h_hi, t_lo, t_hi):
    """:func:`band_length` summed over the intervals ``iv`` (k, 2), compiled:
    (total length [m], first distance inside or inf). The same pieces and
    formulas as the reference, one interval and one piece at a time."""
    total = 0.0
    first = np.inf
    for q in range(iv.shape[0]):
        sa, sb = iv[q, 0], iv[q, 1]
        k0 = np.searchsorted(s_m, sa, side="right")
        k1 = np.searchsorted(s_m, sb, side="left")
        p0 = sa
        for k in range(k0, k1 + 1):
            p1 = s_m[k] if k < k1 else sb
            if k < k1 and not (p1 > sa and p1 < sb):
                continue
            u0, u1 = 0.0, 1.0
            for which in range(2):
                lo, hi = (h_lo, h_hi) if which == 0 else (t_lo, t_hi)
                f = h_m if which == 0 else t_s
                f0 = np.interp(p0, s_m, f)
                df = np.interp(p1, s_m, f) - f0
                if abs(df) < 1e-9:
                    if f0 >= lo and f0 <= hi:
                        a, b = 0.0, 1.0
                    else:
                        a, b = np.inf, -np.inf
                else:
                    a, b = (lo - f0) / df, (hi - f0) / df
                    if a > b:
                        a, b = b, a
                u0, u1 = max(u0, a), min(u1, b)
            span = p1 - p0
            inside = max(u1 - u0, 0.0) * span
            if inside > 0.0:
                total += inside
                first = min(first, p0 + u0 * span)
            p0 = p1
    return total, first


def band_length(sa, sb, s_m, t_s, h_m, h_lo, h_hi, t_lo, t_hi) -> tuple[float, float]:
    """Length [m] of the part of [sa, sb] where the piecewise-linear altitude
    and time (through the points s_m, h_m, t_s) are inside [h_lo, h_hi] and
    [t_lo, t_hi], and the first distance where that holds (inf if nowhere).
    The readable reference of the compiled :func:`_band_total`."""
    inner = s_m[(s_m > sa) & (s_m < sb)]
    p = np.concatenate([[sa], inner, [sb]])
    h = np.interp(p, s_m, h_m)
    t = np.interp(p, s_m, t_s)
    u0 = np.zeros(p.size - 1)
    u1 = np.ones(p.size - 1)
    for f, lo, hi in ((h, h_lo, h_hi), (t, t_lo, t_hi)):
        f0, df = f[:-1], np.diff(f)
        flat = np.abs(df) < 1e-9
        with np.errstate(divide="ignore", invalid="ignore"):
            a, b = (lo - f0) / df, (hi - f0) / df
        flat_in = (f0 >= lo) & (f0 <= hi)
        lo_u = np.where(flat, np.where(flat_in, 0.0, np.inf), np.minimum(a, b))
        hi_u = np.where(flat, np.where(flat_in, 1.0, -np.inf), np.maximum(a, b))
        u0, u1 = np.maximum(u0, lo_u), np.minimum(u1, hi_u)
    span = np.diff(p)
    inside = np.clip(u1 - u0, 0.0, None) * span
    total = float(inside.sum())
    if total <= 0.0:
        return 0.0, math.inf
    k = int(np.argmax(inside > 0))
    return total, float(p[k] + u0[k] * span[k])


@dataclass(frozen=True)
class Via:
    """A point the route must pass within ``within_nm`` of, measured on the
    route's segment abreast of it (the grid segment whose along-track span
    holds the point's projection on the orthodrome)."""

    name: str
    lat: float
    lon: float
    within_nm: float
    segment: int = -1           # the abreast grid segment (set by build)

    def summary(self) -> dict:
        return {"name": self.name, "lat": self.lat, "lon": self.lon, "within_nm": self.within_nm,
                "segment": self.segment}


def build(areas, grid, vias=()) -> Airspace:
    """The airspace table of ``areas`` and via points ``vias`` (Via) on
    ``grid``; :class:`AirspaceError` if a static closed area contains the
    start or the end, a via point is off the grid or out of order, or they
    leave no route."""
    import shapely

    n, W, S = grid.seg_len_m.shape
    exists = np.isfinite(grid.seg_len_m)
    ii, jj, ss = np.nonzero(exists)
    lat0, lon0 = grid.lat[ii, jj], grid.lon[ii, jj]
    length = grid.seg_len_m[ii, jj, ss]
    m = max(2, int(math.ceil(np.nanmax(length, initial=0.0) / (SAMPLE_NM * NM))) + 1)
    frac = np.linspace(0.0, 1.0, m)
    la, lo, _ = geo.direct(lat0[:, None], lon0[:, None], grid.seg_az_dep[ii, jj, ss][:, None],
                           length[:, None] * frac[None, :], grid.earth)
    lo = lon0[:, None] + (np.mod(lo - lon0[:, None] + 180.0, 360.0) - 180.0)     # continuous with the grid
    lines = shapely.linestrings(np.stack([lo, la], axis=-1))
    inside = np.zeros((len(areas), n, W, S), dtype=np.float32)
    pieces = []
    for a, ar in enumerate(areas):
        got: dict = {}
        for shift in _shifts(ar.geometry, lo):
            g = shapely.transform(ar.geometry, lambda xy, d=shift: xy + np.array([d, 0.0]))
            shapely.prepare(g)
            hits = np.flatnonzero(shapely.intersects(lines, g))
            whole = shapely.contains_properly(g, lines[hits])
            for e, w in zip(hits, whole):
                spans = [(0.0, 1.0)] if w else _spans(lines[e], g, m)
                if spans:
                    got.setdefault((int(ii[e]), int(jj[e]), int(ss[e])), []).extend(spans)
        for key, spans in got.items():
            spans = _merge(spans)
            got[key] = tuple(spans)
            inside[(a, *key)] = sum(f1 - f0 for f0, f1 in spans)
        pieces.append(got)
    blocked = np.zeros(exists.shape, dtype=bool)
    for a, ar in enumerate(areas):
        if ar.static and ar.kind == "closed":
            blocked |= inside[a] > 0
            for what, (plat, plon) in (("start", grid.start), ("end", grid.end)):
                if _contains(ar.geometry, plat, plon):
                    raise AirspaceError(f"closed area {ar.name!r} contains the {what} ({plat:.4f}, {plon:.4f}): "
                                        f"no plan can avoid it")
    vias, via_blocked = _vias(vias, grid, ii, jj, ss, la, lo)
    blocked |= via_blocked
    sp = Airspace(tuple(areas), inside, tuple(pieces), blocked, exists, grid.seg_len_m, grid.side, grid.nw, vias,
                  via_blocked)
    if blocked.any() and sp.repair(np.zeros(n + 1, dtype=np.int64)) is None:
        names = [repr(ar.name) for ar in areas if ar.static and ar.kind == "closed"] + [repr(v.name) for v in vias]
        raise AirspaceError(f"the closed areas and via points {', '.join(names)} leave no route through the "
                            f"routing grid; widen grid.max_dev_nm or max_lateral_steps")
    return sp


def _vias(vias, grid, ii, jj, ss, la, lo):
    """The vias with their abreast segment, and the segments they rule out."""
    blocked = np.zeros(grid.seg_len_m.shape, dtype=bool)
    if not vias:
        return (), blocked
    c = grid.side
    out, last = [], -1
    for v in vias:
        # the along-track position: the nearest orthodrome node, then the side of it the point lies on
        d_node = geo.inverse(grid.lat[:, c], grid.lon[:, c], v.lat, v.lon, grid.earth)[0]
        k = int(np.argmin(d_node))
        if k == grid.n_seg or (k > 0 and d_node[k - 1] < d_node[min(k + 1, grid.n_seg)]):
            k -= 1
        if k < 1 or k > grid.n_seg - 2:
            raise AirspaceError(f"via point {v.name!r} ({v.lat:.4f}, {v.lon:.4f}) is abreast of the route's first "
                                f"or last segment; a via point must lie along the route between them")
        if k < last:
            raise AirspaceError(f"via point {v.name!r} comes before the previous via point along the route; list "
                                f"them in the order flown")
        last = k
        sel = ii == k
        d = geo.inverse(la[sel], lo[sel], v.lat, v.lon, grid.earth)[0].min(axis=1)
        far = d > v.within_nm * NM
        if far.all():
            raise AirspaceError(f"via point {v.name!r} ({v.lat:.4f}, {v.lon:.4f}): no route of the grid passes "
                                f"within {v.within_nm:g} NM of it (nearest {d.min() / NM:.1f} NM); it is off the grid")
        blocked[k, jj[sel][far], ss[sel][far]] = True
        out.append(Via(v.name, v.lat, v.lon, v.within_nm, k))
    return tuple(out), blocked


def _shifts(geom, lon_samples) -> list[float]:
    """The multiples of 360 deg that bring the area over the grid's longitudes."""
    x0, _, x1, _ = geom.bounds
    glo, ghi = float(np.min(lon_samples)), float(np.max(lon_samples))
    return [360.0 * k for k in range(-2, 3) if x0 + 360.0 * k <= ghi and x1 + 360.0 * k >= glo]


def _contains(geom, lat, lon) -> bool:
    import shapely

    return any(shapely.intersects(geom, shapely.Point(lon + 360.0 * k, lat)) for k in (-1, 0, 1))


def _spans(line, geom, m: int) -> list[tuple[float, float]]:
    """Fractions of the sampled segment ``line`` (m points equally spaced
    along the geodesic) inside ``geom``."""
    import shapely

    cut = shapely.intersection(line, geom)
    parts = [p for p in shapely.get_parts(cut) if p.geom_type == "LineString" and p.length > 0]
    if not parts:
        return []
    xy = shapely.get_coordinates(line)
    seg = np.hypot(*np.diff(xy, axis=0).T)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    out = []
    for p in parts:
        c = shapely.get_coordinates(p)
        d = shapely.line_locate_point(line, shapely.points(c[[0, -1]]))
        u = np.interp(d, cum, np.linspace(0.0, 1.0, m))
        out.append((float(min(u)), float(max(u))))
    return out


def _merge(spans):
    spans = sorted(spans)
    out = [list(spans[0])]
    for f0, f1 in spans[1:]:
        if f0 <= out[-1][1] + 1e-12:
            out[-1][1] = max(out[-1][1], f1)
        else:
            out.append([f0, f1])
    return [(a, b) for a, b in out if b > a]


@njit(cache=True)
def _nearest(row, ok, side, nw, out):
    n = row.size - 1
    W = 2 * side + 1
    big = 1 << 60
    cost = np.full((n + 1, W), big, dtype=np.int64)
    back = np.full((n + 1, W), -1, dtype=np.int64)
    cost[0, side] = 0
    for i in range(n):
        for j in range(W):
            c = cost[i, j]
            if c >= big:
                continue
            for s in range(2 * nw + 1):
                if not ok[i, j, s]:
                    continue
                jt = j + s - nw
                v = c + abs(jt - side - row[i + 1])
                if v < cost[i + 1, jt]:
                    cost[i + 1, jt] = v
                    back[i + 1, jt] = j
    if cost[n, side] >= big:
        return False
    j = side
    for i in range(n, -1, -1):
        out[i] = j - side
        j = back[i, j]
    return True
