"""Flight plans (METHOD.md section 5): lateral, vertical, and both together.

* :class:`LateralPlan` — one integer lateral offset (in lateral steps, + right
  of the direction of flight) per along-track node of a routing grid: 0 at both
  ends, at most Nw steps change per segment, inside the grid's diamond.
* :class:`VerticalPlan` — climb [CAS, Mach]; one (altitude, Mach) per cruise
  segment: the initial cruise (to the first change node), then one per change
  node up to the end of cruise (EOC); the final-segment Mach (EOC -> TOD);
  descent [Mach, CAS]. Values are discrete (CAS 1 kt, Mach 0.001, altitude
  1,000 ft) and cruise altitudes never decrease (no step descents).
* :class:`FlightPlan` — both, with a JSON round trip and route exports
  (waypoints, an ICAO-style lat/lon route string, GeoJSON).

:func:`encode` / :func:`decode` give the compact integer-array form used for
batches of plans (Mach in thousandths, altitude in thousands of ft).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass

import numpy as np
from numba.extending import register_jitable

from flightopt import geo
from flightopt.errors import PlanError

PLAN_FORMAT = "flightopt-plan/1"


@dataclass(frozen=True)
class LateralPlan:
    offsets: tuple[int, ...]

    def __post_init__(self):
        object.__setattr__(self, "offsets", tuple(int(x) for x in self.offsets))

    def validate(self, grid) -> None:
        """Raise PlanError unless the plan is a walk on ``grid``'s diamond."""
        off = np.asarray(self.offsets)
        if off.size != grid.n_seg + 1:
            raise PlanError(f"lateral plan has {off.size} offsets; the grid has {grid.n_seg + 1} nodes")
        if off[0] != 0 or off[-1] != 0:
            raise PlanError(f"lateral plan must start and end at offset 0 (has {off[0]} and {off[-1]})")
        steps = np.abs(np.diff(off))
        if steps.max(initial=0) > grid.nw:
            k = int(np.argmax(steps > grid.nw))
            raise PlanError(f"lateral plan moves {steps[k]} steps between nodes {k} and {k + 1}; "
                            f"at most {grid.nw} allowed")
        lim = grid.max_offset(np.arange(off.size))
        bad = np.abs(off) > lim
        if bad.any():
            k = int(np.argmax(bad))
            raise PlanError(f"lateral plan offset {off[k]} at node {k} is outside the grid (|offset| <= {lim[k]})")

    def latlon(self, grid):
        """(lat, lon) [deg] of the plan's node at every along-track node."""
        i = np.arange(grid.n_seg + 1)
        j = np.asarray(self.offsets) + grid.side
        return grid.lat[i, j], grid.lon[i, j]

    def turning_points(self) -> np.ndarray:
        """Indices of the nodes where the route changes direction (and both ends)."""
        d = np.diff(np.asarray(self.offsets))
        turns = np.nonzero(np.diff(d) != 0)[0] + 1
        return np.unique(np.concatenate([[0], turns, [len(self.offsets) - 1]]))


@dataclass(frozen=True)
class VerticalPlan:
    climb_cas_kt: int
    climb_mach: float
    cruise_alt_ft: tuple[int, ...]      # one per cruise segment (initial + one per change node)
    cruise_mach: tuple[float, ...]
    final_mach: float                   # EOC -> TOD
    descent_mach: float
    descent_cas_kt: int

    def __post_init__(self):
        object.__setattr__(self, "climb_cas_kt", int(round(self.climb_cas_kt)))
        object.__setattr__(self, "descent_cas_kt", int(round(self.descent_cas_kt)))
        for name in ("climb_mach", "final_mach", "descent_mach"):
            object.__setattr__(self, name, round(float(getattr(self, name)), 3))
        object.__setattr__(self, "cruise_alt_ft", tuple(int(round(a)) for a in self.cruise_alt_ft))
        object.__setattr__(self, "cruise_mach", tuple(round(float(m), 3) for m in self.cruise_mach))

    def validate(self, template, limits=None) -> None:
        """Raise PlanError unless the plan belongs to ``template`` (a scenario's
        ``Vertical``). ``limits`` = (vmo_kt, mmo) of the aircraft, for the
        template's default maxima (VMO - 10 kt, MMO - 0.01)."""
        n = 1 + len(template.change_nodes)
        if len(self.cruise_alt_ft) != n or len(self.cruise_mach) != n:
            raise PlanError(f"vertical plan has {len(self.cruise_alt_ft)} cruise altitudes and "
                            f"{len(self.cruise_mach)} Machs; the template has {n} cruise segments")
        lo_alt, hi_alt = template.cruise_alt_ft
        for k, a in enumerate(self.cruise_alt_ft):
            if a % 1000:
                raise PlanError(f"cruise altitude {a} ft (segment {k}) is not a multiple of 1,000 ft")
            if not lo_alt <= a <= hi_alt:
                raise PlanError(f"cruise altitude {a} ft (segment {k}) is outside [{lo_alt:g}, {hi_alt:g}] ft")
        if any(b < a for a, b in zip(self.cruise_alt_ft, self.cruise_alt_ft[1:])):
            raise PlanError(f"cruise altitudes {list(self.cruise_alt_ft)} decrease: step descents are not allowed")
        vmo_kt, mmo = limits if limits is not None else (None, None)
        mach_hi = (mmo - 0.01) if mmo is not None else 0.99
        cas_hi = (vmo_kt - 10.0) if vmo_kt is not None else 400.0

        def check(name, v, lo, hi):
            if lo is not None and v < lo - 1e-9 or hi is not None and v > hi + 1e-9:
                raise PlanError(f"{name} {v:g} is outside [{lo:g}, {hi:g}]")

        check("climb CAS (kt)", self.climb_cas_kt, template.climb_cas_min_kt, template.climb_cas_max_kt or cas_hi)
        check("descent CAS (kt)", self.descent_cas_kt, template.descent_cas_min_kt, template.descent_cas_max_kt or cas_hi)
        check("climb Mach", self.climb_mach, template.climb_mach_min or 0.3, template.climb_mach_max or mach_hi)
        check("descent Mach", self.descent_mach, template.descent_mach_min or 0.3, template.descent_mach_max or mach_hi)
        for k, m in enumerate((*self.cruise_mach, self.final_mach)):
            check(f"cruise Mach (segment {k})", m, template.cruise_mach_min, template.cruise_mach_max or mach_hi)


@dataclass(frozen=True)
class FlightPlan:
    lateral: LateralPlan
    vertical: VerticalPlan

    def validate(self, grid, template, limits=None) -> None:
        self.lateral.validate(grid)
        self.vertical.validate(template, limits)
        if template.eoc_node >= grid.n_seg:
            raise PlanError(f"EOC node {template.eoc_node} is beyond the grid's {grid.n_seg} segments")

    # ------------------------------------------------------------ JSON
    def to_dict(self) -> dict:
        v = asdict(self.vertical)
        v["cruise_alt_ft"], v["cruise_mach"] = list(v["cruise_alt_ft"]), list(v["cruise_mach"])
        return {"format": PLAN_FORMAT, "lateral": {"offsets": list(self.lateral.offsets)}, "vertical": v}

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=1)

    @classmethod
    def from_dict(cls, d: dict, source: str = "plan") -> "FlightPlan":
        if not isinstance(d, dict) or d.get("format") != PLAN_FORMAT:
            raise PlanError(f"{source}: not a flightopt plan (need 'format': '{PLAN_FORMAT}')")
        try:
            lat = d["lateral"]
            v = d["vertical"]
            if set(lat) != {"offsets"}:
                raise PlanError(f"{source}: lateral: keys must be ['offsets'], got {sorted(lat)}")
            fields = set(VerticalPlan.__dataclass_fields__)
            if set(v) != fields:
                raise PlanError(f"{source}: vertical: keys must be {sorted(fields)}, got {sorted(v)}")
            if not all(isinstance(x, int) and not isinstance(x, bool) for x in lat["offsets"]):
                raise PlanError(f"{source}: lateral.offsets must be whole numbers")
            vals = {k: v[k] for k in fields}
            for k in ("cruise_alt_ft", "cruise_mach"):
                if not isinstance(vals[k], list) or not all(
                        isinstance(x, (int, float)) and not isinstance(x, bool) and np.isfinite(x) for x in vals[k]):
                    raise PlanError(f"{source}: vertical.{k} must be a list of finite numbers (got {vals[k]!r})")
            for k in fields - {"cruise_alt_ft", "cruise_mach"}:
                if not isinstance(vals[k], (int, float)) or isinstance(vals[k], bool) or not np.isfinite(vals[k]):
                    raise PlanError(f"{source}: vertical.{k} must be a number (got {vals[k]!r})")
            return cls(LateralPlan(tuple(lat["offsets"])), VerticalPlan(**vals))
        except (KeyError, TypeError) as e:
            raise PlanError(f"{source}: missing or malformed field {e}") from None

    @classmethod
    def from_json(cls, text: str, source: str = "plan") -> "FlightPlan":
        try:
            d = json.loads(text)
        except json.JSONDecodeError as e:
            raise PlanError(f"{source}: not valid JSON ({e.msg} at line {e.lineno})") from None
        except RecursionError:
            raise PlanError(f"{source}: JSON nested too deeply to be a plan") from None
        return cls.from_dict(d, source)

    @classmethod
    def load(cls, path) -> "FlightPlan":
        try:
            with open(path, encoding="utf-8") as fh:
                return cls.from_json(fh.read(), str(path))
        except UnicodeDecodeError as e:
            raise PlanError(f"{path}: not UTF-8 text (byte {e.start}: {e.reason})") from None
        except OSError as e:
            raise PlanError(f"{path}: cannot read ({e.strerror})") from None

    # ------------------------------------------------------------ route exports
    def waypoints(self, grid):
        """(lat, lon) [deg] of the turning points of the route (both ends included)."""
        lat, lon = self.lateral.latlon(grid)
        k = self.lateral.turning_points()
        return lat[k], lon[k]

    def route_string(self, grid) -> str:
        """ICAO-style route of lat/lon waypoints (degrees and minutes), e.g. '5131N00101W 5430N02000W ...'."""
        lat, lon = self.waypoints(grid)
        return " ".join(geo.waypoint_code(a, b) for a, b in zip(lat, lon))

    def to_geojson(self, grid, properties: dict | None = None) -> dict:
        """GeoJSON Feature (RFC 7946): the route through every along-track node
        as a LineString, longitudes in [-180, 180], split into a
        MultiLineString where it crosses the antimeridian."""
        lat, lon = self.lateral.latlon(grid)
        return {"type": "Feature", "properties": dict(properties or {}, route=self.route_string(grid)),
                "geometry": geo.line_geometry(lat, lon)}


# ---------------------------------------------------------------- batch encoding
# ---------------------------------------------------------------- the encoded vertical row
# A vertical plan of K cruise sections is one int row of v_width(K) = 5 + 2 K values:
#   [climb CAS kt, climb Mach x1000, K altitudes / 1000 ft, K Machs x1000,
#    final Mach x1000, descent Mach x1000, descent CAS kt].
# These helpers are the one place that knows the positions; they work from
# Python and inside the compiled kernels (register_jitable).
V_CLIMB_CAS = 0
V_CLIMB_MACH = 1


@register_jitable
def v_alt(K: int, k: int) -> int:
    """Position of section k's cruise altitude (thousands of ft)."""
    return 2 + k


@register_jitable
def v_mach(K: int, k: int) -> int:
    """Position of section k's cruise Mach (x1000)."""
    return 2 + K + k


@register_jitable
def v_final_mach(K: int) -> int:
    """Position of the final-segment Mach (EOC -> TOD, x1000)."""
    return 2 + 2 * K


@register_jitable
def v_descent_mach(K: int) -> int:
    """Position of the descent Mach (x1000)."""
    return 3 + 2 * K


@register_jitable
def v_descent_cas(K: int) -> int:
    """Position of the descent CAS (kt)."""
    return 4 + 2 * K


@register_jitable
def v_width(K: int) -> int:
    """Length of the row."""
    return 5 + 2 * K


def v_sections(width: int) -> int:
    """K, the number of cruise sections, of a row of ``width`` values."""
    return (width - 5) // 2


def v_alts(K: int, first: int = 0) -> slice:
    """The cruise altitudes of sections first..K-1."""
    return slice(v_alt(K, first), v_alt(K, K))


def v_machs(K: int, first: int = 0) -> slice:
    """The cruise Machs of sections first..K-1."""
    return slice(v_mach(K, first), v_mach(K, K))


def encode(plans) -> tuple[np.ndarray, np.ndarray]:
    """Plans -> (lateral int16 (N, nodes), vertical int32 (N, 5 + 2 K)).

    Vertical row: climb CAS kt, climb Mach x1000, K cruise altitudes / 1000 ft,
    K cruise Machs x1000, final Mach x1000, descent Mach x1000, descent CAS kt.
    """
    plans = list(plans)
    lat = np.array([p.lateral.offsets for p in plans], dtype=np.int16)
    rows = []
    for p in plans:
        v = p.vertical
        rows.append([v.climb_cas_kt, round(v.climb_mach * 1000), *(a // 1000 for a in v.cruise_alt_ft),
                     *(round(m * 1000) for m in v.cruise_mach), round(v.final_mach * 1000),
                     round(v.descent_mach * 1000), v.descent_cas_kt])
    return lat, np.array(rows, dtype=np.int32)


def decode(lat: np.ndarray, vert: np.ndarray) -> list[FlightPlan]:
    """Inverse of :func:`encode`."""
    k = v_sections(vert.shape[1])
    out = []
    for row_l, row_v in zip(lat, vert):
        out.append(FlightPlan(LateralPlan(tuple(int(x) for x in row_l)), VerticalPlan(
            climb_cas_kt=int(row_v[V_CLIMB_CAS]), climb_mach=row_v[V_CLIMB_MACH] / 1000.0,
            cruise_alt_ft=tuple(int(a) * 1000 for a in row_v[v_alts(k)]),
            cruise_mach=tuple(m / 1000.0 for m in row_v[v_machs(k)]),
            final_mach=row_v[v_final_mach(k)] / 1000.0, descent_mach=row_v[v_descent_mach(k)] / 1000.0,
            descent_cas_kt=int(row_v[v_descent_cas(k)]))))
    return out
