"""Airspace areas: closed and avoid areas read from a GeoJSON FeatureCollection
(RFC 7946, lon/lat), validated with shapely (docs/constraints.md).

Each feature is one :class:`Area`: a Polygon or MultiPolygon with properties
``name`` (required), ``kind`` (``closed``: never enter, the default;
``avoid``: allowed at ``cost_kg_per_nm`` kg per NM flown inside), optional
``lower_fl`` / ``upper_fl`` (flight levels, the band is closed: a plan at
exactly ``lower_fl`` is inside; default all levels) and optional
``active_from`` / ``active_to`` (ISO 8601 UTC; default always).
"""

from __future__ import annotations

import datetime as dt
import json
import math
from dataclasses import dataclass

import numpy as np

from flightopt.errors import AirspaceError
from flightopt.units import FT

KINDS = ("closed", "avoid")
MAX_FL = 999


@dataclass(frozen=True, eq=False)
class Area:
    """One area, SI inside: levels as altitudes [m], times as epoch [s]."""

    name: str
    kind: str
    geometry: object            # shapely Polygon / MultiPolygon, lon/lat deg
    lower_m: float = -math.inf
    upper_m: float = math.inf
    t_from: float = -math.inf
    t_to: float = math.inf
    cost_kg_per_nm: float = 0.0
    lower_fl: int | None = None
    upper_fl: int | None = None
    active_from: str | None = None
    active_to: str | None = None

    @property
    def static(self) -> bool:
        """At every level and always: a matter of the route alone."""
        return (self.lower_m == -math.inf and self.upper_m == math.inf and self.t_from == -math.inf
                and self.t_to == math.inf)

    def label(self) -> str:
        """'name (kind, FL a-b, from .. to ..)': what maps and reports print."""
        parts = [self.kind]
        if self.lower_fl is not None or self.upper_fl is not None:
            parts.append(f"FL{self.lower_fl or 0:03d}-{self.upper_fl if self.upper_fl is not None else MAX_FL:03d}")
        if self.active_from or self.active_to:
            parts.append(f"{self.active_from or '...'} to {self.active_to or '...'}")
        return f"{self.name} ({', '.join(parts)})"

    def rings(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """The polygons' outer rings as (lon, lat) arrays [deg] (for maps)."""
        import shapely

        out = []
        for poly in shapely.get_parts(self.geometry):
            xy = shapely.get_coordinates(poly.exterior)
            out.append((xy[:, 0].copy(), xy[:, 1].copy()))
        return out

    def summary(self) -> dict:
        return {"name": self.name, "kind": self.kind, "lower_fl": self.lower_fl, "upper_fl": self.upper_fl,
                "active_from": self.active_from, "active_to": self.active_to,
                "cost_kg_per_nm": self.cost_kg_per_nm if self.kind == "avoid" else None}

    def to_feature(self) -> dict:
        import shapely

        return {"type": "Feature", "properties": {k: v for k, v in self.summary().items() if v is not None},
                "geometry": json.loads(shapely.to_geojson(self.geometry))}


def load(path: str) -> tuple[Area, ...]:
    """The areas of a GeoJSON file; :class:`AirspaceError` naming the file,
    feature and field for anything that is not a valid area."""
    from flightopt.jsonio import read_json

    doc = read_json(path, AirspaceError, "an area file")
    return parse(doc, path)


def parse(doc, source: str = "airspace") -> tuple[Area, ...]:
    """The areas of a GeoJSON FeatureCollection already decoded from JSON."""
    if not isinstance(doc, dict) or doc.get("type") != "FeatureCollection" or not isinstance(doc.get("features"), list):
        raise AirspaceError(f"{source}: not a GeoJSON FeatureCollection (need "
                            f"{{\"type\": \"FeatureCollection\", \"features\": [...]}})")
    areas, names = [], set()
    for k, feat in enumerate(doc["features"]):
        a = _area(feat, f"{source}: feature {k}")
        if a.name in names:
            raise AirspaceError(f"{source}: feature {k}: name {a.name!r} appears twice; names must be unique")
        names.add(a.name)
        areas.append(a)
    return tuple(areas)


def _area(feat, where: str) -> Area:
    import shapely
    from shapely.validation import explain_validity

    if not isinstance(feat, dict) or feat.get("type") != "Feature":
        raise AirspaceError(f"{where}: not a GeoJSON Feature")
    props = feat.get("properties") or {}
    if not isinstance(props, dict):
        raise AirspaceError(f"{where}: properties must be an object")
    name = props.get("name")
    if not isinstance(name, str) or not name.strip():
        raise AirspaceError(f"{where}: properties.name is required (a non-empty string)")
    where = f"{where} ({name!r})"
    geom = feat.get("geometry")
    if not isinstance(geom, dict) or geom.get("type") not in ("Polygon", "MultiPolygon"):
        got = geom.get("type") if isinstance(geom, dict) else type(geom).__name__
        raise AirspaceError(f"{where}: geometry must be a Polygon or MultiPolygon, not {got}")
    try:
        shape = shapely.from_geojson(json.dumps(geom))
    except (shapely.errors.GEOSException, ValueError, TypeError) as e:
        raise AirspaceError(f"{where}: geometry: {str(e).splitlines()[0]}") from None
    xy = shapely.get_coordinates(shape)
    if xy.size == 0 or not np.all(np.isfinite(xy)):
        raise AirspaceError(f"{where}: geometry: coordinates must be finite numbers")
    if np.any(np.abs(xy[:, 1]) > 90.0) or np.any(np.abs(xy[:, 0]) > 180.0):
        raise AirspaceError(f"{where}: geometry: a position is outside lon [-180, 180], lat [-90, 90]")
    if not shape.is_valid:
        raise AirspaceError(f"{where}: geometry is not a valid polygon: {explain_validity(shape)}")
    if shape.area <= 0.0:
        raise AirspaceError(f"{where}: geometry has no area")
    kind = props.get("kind", "closed")
    if kind not in KINDS:
        raise AirspaceError(f"{where}: properties.kind = {kind!r}; allowed: {', '.join(KINDS)}")
    cost = props.get("cost_kg_per_nm")
    if kind == "avoid":
        if not _number(cost) or not 0.0 < float(cost) <= 1e6:
            raise AirspaceError(f"{where}: properties.cost_kg_per_nm = {cost!r}: an avoid area needs a number in "
                                f"(0, 1e6] kg/NM")
    elif cost is not None:
        raise AirspaceError(f"{where}: properties.cost_kg_per_nm is only for kind 'avoid' (this area is closed)")
    lo_fl, hi_fl = _fl(props, "lower_fl", where), _fl(props, "upper_fl", where)
    if lo_fl is not None and hi_fl is not None and lo_fl > hi_fl:
        raise AirspaceError(f"{where}: properties.lower_fl {lo_fl} is above upper_fl {hi_fl}")
    (t0, s0), (t1, s1) = _time(props, "active_from", where), _time(props, "active_to", where)
    if t0 >= t1:
        raise AirspaceError(f"{where}: properties.active_from {s0} is not before active_to {s1}")
    return Area(name=name.strip(), kind=kind, geometry=shape,
                lower_m=-math.inf if lo_fl is None else lo_fl * 100.0 * FT,
                upper_m=math.inf if hi_fl is None else hi_fl * 100.0 * FT,
                t_from=t0, t_to=t1, cost_kg_per_nm=float(cost) if kind == "avoid" else 0.0,
                lower_fl=lo_fl, upper_fl=hi_fl, active_from=s0, active_to=s1)


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _fl(props: dict, key: str, where: str) -> int | None:
    v = props.get(key)
    if v is None:
        return None
    if not _number(v) or v != int(v) or not 0 <= v <= MAX_FL:
        raise AirspaceError(f"{where}: properties.{key} = {v!r}: need a whole flight level in [0, {MAX_FL}]")
    return int(v)


def _time(props: dict, key: str, where: str) -> tuple[float, str | None]:
    v = props.get(key)
    if v is None:
        return (-math.inf if key == "active_from" else math.inf), None
    try:
        if not isinstance(v, str):
            raise ValueError
        t = dt.datetime.fromisoformat(v.replace("Z", "+00:00"))
    except ValueError:
        raise AirspaceError(f"{where}: properties.{key} = {v!r}: need an ISO 8601 UTC time such as "
                            f"2011-01-15T14:00:00Z") from None
    if t.tzinfo is None:
        raise AirspaceError(f"{where}: properties.{key} = {v!r} has no time zone; write it in UTC (...Z)")
    t = t.astimezone(dt.timezone.utc)
    return t.timestamp(), t.strftime("%Y-%m-%dT%H:%M:%SZ")
