"""Scenario files: TOML, validated on load (pydantic), no unknown keys.

A scenario names the aircraft, the start and end points, the forecast, the
routing grid, the vertical template, the cost index and the RTA windows. See
``docs/scenario.md`` for every field with its unit. Bundled scenarios
(``demo``, ``aal107``, ``swr40``, ``tsc601``, ``wk24``) load by name; any other
argument is a path.

>>> sc = load_scenario("demo")
>>> g = sc.grid()
"""

from __future__ import annotations

import datetime as dt
import difflib
import os
import tomllib
from functools import lru_cache
from importlib import resources
from typing import TYPE_CHECKING, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from flightopt import atmosphere, geo
from flightopt import grid as gridmod
from flightopt.errors import AirspaceError, FlightoptError, ScenarioError, WeatherCoverageError
from flightopt.template import CLIMB_FT_PER_NM, route_template, template_nodes  # noqa: F401  (re-exported)
from flightopt.units import FT, NM

if TYPE_CHECKING:
    from importlib.resources.abc import Traversable

    from flightopt.weather import WeatherGrid

BUNDLED = ("demo", "aal107", "swr40", "tsc601", "wk24", "demo_closed")
EMBEDDED_WEATHER = "embedded"


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


@lru_cache(maxsize=1)
def _airports() -> dict:
    import airportsdata

    return airportsdata.load("ICAO")


def airport(code: str) -> dict:
    """Airport record (icao, name, lat, lon, elevation ft...) for an ICAO code."""
    db = _airports()
    rec = db.get(code.upper())
    if rec is None:
        close = difflib.get_close_matches(code.upper(), db.keys(), n=4, cutoff=0.6)
        hint = f"; close codes: {', '.join(close)}" if close else ""
        raise ValueError(f"airport code {code!r} is not a known ICAO code{hint}")
    return rec


class Aircraft(_Model):
    type: str = Field(description="ICAO type designator, e.g. B77W, A343")
    backend: str | None = Field(None, description="performance backend (flightopt.backends.NAMES)")
    path: str | None = Field(None, description="BADA 4 data folder (backend bada4)")

    @field_validator("backend")
    @classmethod
    def _backend(cls, v):
        from flightopt import backends

        if v is not None and v not in backends.NAMES:
            raise ValueError(f"Input should be {', '.join(repr(n) for n in backends.NAMES[:-1])} or "
                             f"{backends.NAMES[-1]!r}")
        return v

    @model_validator(mode="after")
    def _type(self):
        t = self.type.strip()
        if self.backend == "bada4":      # a BADA 4 aircraft name, e.g. Dummy-TWIN or A320-214
            if not t:
                raise ValueError("aircraft type must name the BADA 4 aircraft")
            object.__setattr__(self, "type", t)
            return self
        t = t.upper()
        if not (2 <= len(t) <= 4 and t.isalnum()):
            raise ValueError(f"aircraft type {t!r} must be a 2-4 character ICAO designator like B77W")
        object.__setattr__(self, "type", t)
        return self


class Point(_Model):
    lat: float | None = Field(None, ge=-90.0, le=90.0)
    lon: float | None = Field(None, ge=-180.0, le=360.0)
    airport: str | None = None
    along_track_nm: float = Field(0.0, ge=0.0, le=500.0,
                                  description="move the point this far along the orthodrome towards the other end")
    alt_ft: float = Field(10000.0, ge=0.0, le=51000.0)
    cas_kt: float = Field(250.0, ge=100.0, le=400.0)

    @model_validator(mode="after")
    def _where(self):
        if self.airport is not None:
            if self.lat is not None or self.lon is not None:
                raise ValueError("give either airport or lat/lon, not both")
            airport(self.airport)
        elif self.lat is None or self.lon is None:
            raise ValueError("give airport, or both lat and lon")
        return self

    def latlon(self) -> tuple[float, float]:
        """(lat, lon) of the point before any along-track displacement."""
        if self.airport is not None:
            rec = airport(self.airport)
            return float(rec["lat"]), float(rec["lon"])
        return float(self.lat), float(self.lon)


class Start(Point):
    time_utc: dt.datetime
    mass_kg: float | None = Field(None, gt=0.0, le=1.0e6)
    fuel_kg: float | None = Field(None, gt=0.0, le=5.0e5)
    payload_fraction: float | None = Field(None, ge=0.0, le=1.0)
    fuel_fraction: float | None = Field(None, gt=0.0, le=1.0)

    @field_validator("time_utc")
    @classmethod
    def _utc(cls, v: dt.datetime) -> dt.datetime:
        if v.tzinfo is None:
            raise ValueError("time_utc needs a time zone: write it in UTC with a Z, e.g. 2011-01-15T12:00:00Z")
        return v.astimezone(dt.timezone.utc)

    @model_validator(mode="after")
    def _mass(self):
        if self.fuel_kg is not None and self.fuel_fraction is not None:
            raise ValueError("give fuel_kg or fuel_fraction, not both")
        if self.fuel_kg is None and self.fuel_fraction is None:
            raise ValueError("give fuel_kg (kg) or fuel_fraction (of the maximum fuel)")
        if self.mass_kg is not None and self.payload_fraction is not None:
            raise ValueError("give mass_kg or payload_fraction, not both")
        if self.mass_kg is None and self.payload_fraction is None:
            raise ValueError("give mass_kg (gross mass at the start) or payload_fraction (of the maximum payload)")
        if self.mass_kg is not None and self.fuel_kg is not None and self.fuel_kg >= self.mass_kg:
            raise ValueError(f"fuel_kg {self.fuel_kg:g} must be less than mass_kg {self.mass_kg:g}")
        return self

    @property
    def time_s(self) -> float:
        return self.time_utc.timestamp()

    def masses(self, oew_kg: float, max_payload_kg: float, max_fuel_kg: float, mtow_kg: float) -> tuple[float, float]:
        """(gross mass, fuel on board) [kg] at the start, from the aircraft's masses.

        Gross mass = mass_kg, or OEW + payload_fraction x max payload + fuel.
        Raises ScenarioError when above MTOW or the fuel above its maximum.
        """
        fuel = self.fuel_kg if self.fuel_kg is not None else self.fuel_fraction * max_fuel_kg
        mass = self.mass_kg if self.mass_kg is not None else oew_kg + self.payload_fraction * max_payload_kg + fuel
        if fuel > max_fuel_kg:
            raise ScenarioError(f"start.fuel_kg = {fuel:.0f} exceeds the aircraft's maximum fuel {max_fuel_kg:.0f} kg")
        if mass > mtow_kg:
            raise ScenarioError(f"start mass {mass:.0f} kg exceeds MTOW {mtow_kg:.0f} kg")
        if mass - fuel < oew_kg:
            raise ScenarioError(f"start mass {mass:.0f} kg minus fuel {fuel:.0f} kg is below OEW {oew_kg:.0f} kg")
        return float(mass), float(fuel)


class Weather(_Model):
    files: list[str] = Field(default_factory=lambda: [EMBEDDED_WEATHER], min_length=1,
                             description="forecast files (GRIB2/NetCDF/zarr), relative to the scenario file; "
                                         "'embedded' = the bundled GFS forecast")
    member: int | None = Field(None, ge=0, le=10000,
                               description="ensemble member to read (ECMWF ENS / GEFS 'number'); needed for a file "
                                           "of several members")


class Grid(_Model):
    step_nm: float = Field(50.0, ge=1.0, le=500.0)
    max_dev_nm: float = Field(500.0, ge=0.0, le=1500.0)
    lateral_step_nm: float = Field(10.0, ge=0.1, le=200.0)
    max_lateral_steps: int = Field(2, ge=0, le=10)
    earth: Literal["wgs84", "sphere"] = "wgs84"


class Vertical(_Model):
    cruise_alt_ft: tuple[float, float] = (28000.0, 43000.0)
    cruise_mach_min: float = Field(0.68, ge=0.3, le=0.99)
    cruise_mach_max: float | None = Field(None, ge=0.3, le=0.99, description="default: MMO - 0.01")
    climb_cas_min_kt: float = Field(250.0, ge=150.0, le=400.0)
    climb_cas_max_kt: float | None = Field(None, ge=150.0, le=400.0, description="default: VMO - 10 kt")
    climb_mach_min: float | None = Field(None, ge=0.3, le=0.99,
                                         description="default: Mach of the start CAS at the start altitude")
    climb_mach_max: float | None = Field(None, ge=0.3, le=0.99, description="default: MMO - 0.01")
    descent_cas_min_kt: float = Field(250.0, ge=150.0, le=400.0)
    descent_cas_max_kt: float | None = Field(None, ge=150.0, le=400.0)
    descent_mach_min: float | None = Field(None, ge=0.3, le=0.99)
    descent_mach_max: float | None = Field(None, ge=0.3, le=0.99)
    initial_cruise_node: int = Field(8, ge=1)
    change_nodes: tuple[int, ...] = (8, 13, 18, 23, 28, 33, 38, 43, 48)
    eoc_node: int = Field(53, ge=2)
    step_climb_fpm: float = Field(500.0, gt=0.0, le=6000.0)

    @field_validator("cruise_alt_ft")
    @classmethod
    def _alts(cls, v):
        lo, hi = v
        if lo > hi:
            raise ValueError(f"cruise_alt_ft [{lo:g}, {hi:g}]: the minimum must not exceed the maximum")
        for a in v:
            if a % 1000 or not 10000 <= a <= 51000:
                raise ValueError(f"cruise altitude {a:g} ft must be a multiple of 1,000 ft in [10,000, 51,000]")
        return v

    @model_validator(mode="after")
    def _nodes(self):
        cn = self.change_nodes
        if any(b <= a for a, b in zip(cn, cn[1:])):
            raise ValueError(f"change_nodes {list(cn)} must be strictly increasing")
        if cn and cn[0] < self.initial_cruise_node:
            raise ValueError(f"change_nodes start at {cn[0]}, before initial_cruise_node {self.initial_cruise_node}")
        if cn and cn[-1] >= self.eoc_node:
            raise ValueError(f"the last change node {cn[-1]} must be before eoc_node {self.eoc_node}")
        if self.initial_cruise_node >= self.eoc_node:
            raise ValueError(f"initial_cruise_node {self.initial_cruise_node} must be before eoc_node {self.eoc_node}")
        for a, b, name in ((self.cruise_mach_min, self.cruise_mach_max, "cruise_mach"),
                           (self.climb_cas_min_kt, self.climb_cas_max_kt, "climb_cas_kt"),
                           (self.descent_cas_min_kt, self.descent_cas_max_kt, "descent_cas_kt"),
                           (self.climb_mach_min, self.climb_mach_max, "climb_mach"),
                           (self.descent_mach_min, self.descent_mach_max, "descent_mach")):
            if a is not None and b is not None and a > b:
                raise ValueError(f"{name}: minimum {a:g} exceeds maximum {b:g}")
        return self

    def cruise_levels_ft(self) -> np.ndarray:
        """Every cruise altitude of the template [ft], 1,000 ft apart."""
        lo, hi = self.cruise_alt_ft
        return np.arange(lo, hi + 1.0, 1000.0)


class Cost(_Model):
    ci: float = Field(30.0, ge=0.0, le=999.0, description="cost index, kg/min")


class Rta(_Model):
    windows: int = Field(31, ge=1, le=1001)
    window_s: float = Field(20.0, gt=0.0, le=3600.0)
    rta0: Literal["auto"] | dt.datetime = "auto"

    @field_validator("windows")
    @classmethod
    def _odd(cls, v):
        if v % 2 == 0:
            raise ValueError(f"windows = {v} must be odd (centred on rta0)")
        return v


class ViaPoint(_Model):
    name: str | None = Field(None, description="default: the position as a waypoint code (5130N02000W)")
    lat: float = Field(ge=-90.0, le=90.0)
    lon: float = Field(ge=-180.0, le=180.0)
    within_nm: float = Field(10.0, gt=0.0, le=500.0, description="on the route's segment abreast of the point")


class Constraints(_Model):
    airspace: str | None = Field(None, description="GeoJSON FeatureCollection of closed / avoid areas, relative to "
                                                   "the scenario file (docs/constraints.md)")
    via: tuple[ViaPoint, ...] = Field((), description="points the route passes within within_nm of, in order")


class LateralPlanSpec(_Model):
    name: str
    offsets: tuple[int, ...] = Field(description="lateral offset (in lateral steps, + right of track) at every node")


class Scenario(_Model):
    name: str
    description: str = ""
    notes: str = ""
    aircraft: Aircraft
    start: Start
    end: Point
    weather: Weather = Weather()
    grid: Grid = Grid()
    vertical: Vertical = Vertical()
    cost: Cost = Cost()
    rta: Rta = Rta()
    constraints: Constraints = Constraints()
    lateral_plans: tuple[LateralPlanSpec, ...] = ()
    source: str = Field("", description="the file this scenario was read from (set by the loader)")

    def derive(self, where: str | None = None, **updates) -> "Scenario":
        """A copy with ``updates`` (top-level fields; sections as models or
        dicts), validated again as a whole: a derived scenario obeys every
        rule a loaded one does. ``where`` names it in errors."""
        data = self.model_dump()
        for k, v in updates.items():
            data[k] = v.model_dump() if isinstance(v, BaseModel) else v
        try:
            return Scenario.model_validate(data)
        except ValidationError as e:
            raise ScenarioError(_format(e, where or self.name)) from None

    # ------------------------------------------------------------ geometry
    def endpoints(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """(start, end) (lat, lon) [deg] after the along-track displacements."""
        a, b = self.start.latlon(), self.end.latlon()
        earth = self.grid.earth
        if self.start.along_track_nm or self.end.along_track_nm:
            dist, az_a, az_b = geo.inverse(a[0], a[1], b[0], b[1], earth)
            if (self.start.along_track_nm + self.end.along_track_nm) * NM >= float(dist):
                raise ScenarioError("start.along_track_nm + end.along_track_nm is longer than the route")
            la, lo, _ = geo.direct(a[0], a[1], float(az_a), self.start.along_track_nm * NM, earth)
            lb, lob, _ = geo.direct(b[0], b[1], float(az_b) + 180.0, self.end.along_track_nm * NM, earth)
            a, b = (float(la), float(lo)), (float(lb), float(lob))
        return a, b

    def grid_model(self, **overrides) -> gridmod.RoutingGrid:
        """Build the routing grid (``overrides``: step_nm, max_dev_nm, ...)."""
        a, b = self.endpoints()
        settings = self.grid.model_dump()
        settings.update({k: v for k, v in overrides.items() if v is not None})
        self._check_memory(a, b, settings)
        try:
            return gridmod.build(a, b, **settings)
        except FlightoptError as e:
            raise ScenarioError(f"{self._where()}grid: {e}") from None

    def _check_memory(self, a, b, settings) -> None:
        """Refuse a grid whose arrays and ADM (the template's cruise levels)
        would exceed the memory budget, before building anything."""
        import math

        from flightopt import resources

        try:
            length = float(geo.inverse(a[0], a[1], b[0], b[1], settings.get("earth", "wgs84"))[0])
            n = math.ceil(length / (float(settings["step_nm"]) * NM) - 1e-9)
            side = math.ceil(float(settings["max_dev_nm"]) / float(settings["lateral_step_nm"]) - 1e-9)
            nw = int(settings["max_lateral_steps"])
        except (ValueError, ZeroDivisionError, KeyError, TypeError):
            return                       # bad settings: gridmod.build reports them
        nodes, g_bytes = resources.grid_bytes(n, side, nw)
        usable = sum(min(min(nw * i, nw * (n - i)), side) * 2 + 1 for i in range(n + 1)) if n < 10 ** 6 else nodes
        need = g_bytes + resources.adm_bytes(usable, self.vertical.cruise_levels_ft().size, 1)
        resources.check(f"{self._where()}grid of {n:,} segments (step {settings['step_nm']:g} NM) and its ADM "
                        f"({self.vertical.cruise_levels_ft().size} levels)", usable, need,
                        "use a larger grid.step_nm or lateral_step_nm, a smaller max_dev_nm or fewer cruise levels")

    def airspace_path(self) -> str | None:
        """The airspace file's path (None: no airspace constraints)."""
        f = self.constraints.airspace
        if not f:
            return None
        base = os.path.dirname(self.source) if self.source else os.getcwd()
        return f if os.path.isabs(f) else os.path.join(base, f)

    def with_airspace(self, path: str) -> "Scenario":
        """A copy whose ``constraints.airspace`` is ``path``; the areas are read
        and checked now, so a bad file fails before any work."""
        sc = self.derive(constraints=self.constraints.model_copy(update={"airspace": os.path.abspath(path)}))
        sc.airspace_areas()
        return sc

    def with_vias(self, points: list[tuple[float, float, float]]) -> "Scenario":
        """A copy whose route must pass the (lat, lon, within_nm) ``points`` in order."""
        via = tuple(ViaPoint(lat=la, lon=lo, within_nm=d) for la, lo, d in points)
        return self.derive(constraints=self.constraints.model_copy(update={"via": via}))

    def airspace_areas(self) -> tuple:
        """The areas of ``constraints.airspace`` (empty: none)."""
        from flightopt import airspace

        p = self.airspace_path()
        if p is None:
            return ()
        try:
            return airspace.load(p)
        except FlightoptError as e:
            raise AirspaceError(f"{self._where()}constraints.airspace: {e}") from None

    def airspace_model(self, g: gridmod.RoutingGrid):
        """The airspace table of ``constraints.airspace`` on grid ``g`` (None: no areas)."""
        from flightopt import airspace

        areas = self.airspace_areas()
        vias = [airspace.Via(v.name or geo.waypoint_code(v.lat, v.lon), v.lat, v.lon, v.within_nm)
                for v in self.constraints.via]
        if not areas and not vias:
            return None
        try:
            return airspace.build(areas, g, vias)
        except FlightoptError as e:
            raise AirspaceError(f"{self._where()}constraints: {e}") from None

    def weather_paths(self) -> list[str] | None:
        """Forecast file paths (None = the embedded forecast)."""
        base = os.path.dirname(self.source) if self.source else os.getcwd()
        files = [f for f in self.weather.files if f != EMBEDDED_WEATHER]
        if not files:
            return None
        if len(files) != len(self.weather.files):
            raise ScenarioError(f"{self._where()}weather.files: 'embedded' cannot be mixed with files")
        return [f if os.path.isabs(f) else os.path.join(base, f) for f in files]

    def load_weather(self, g: gridmod.RoutingGrid | None = None, margin_deg: float = 3.0) -> WeatherGrid:
        """Load the scenario's forecast, cut to the grid's area (+ margin), the
        times the flight can meet and the levels bracketing its pressures."""
        g = g or self.grid_model()
        la, lo = g.node_latlon()
        lon_c = float(lo.mean())
        lo_rel = (lo - lon_c + 180.0) % 360.0 - 180.0
        bbox = (max(float(la.min()) - margin_deg, -90.0), lon_c + float(lo_rel.min()) - margin_deg,
                min(float(la.max()) + margin_deg, 90.0), lon_c + float(lo_rel.max()) + margin_deg)
        if bbox[3] - bbox[1] >= 360.0:
            bbox = (bbox[0], -180.0, bbox[2], 180.0)
        # only the forecast times a flight can meet: the start to MAX_FLIGHT_H later
        t0 = self.start.time_s
        paths = self.weather_paths()
        return _load_weather(None if paths is None else tuple(paths), _file_stamps(paths), bbox,
                             (t0, t0 + MAX_FLIGHT_H * 3600.0), self.weather.member, self.pressure_range_pa())

    def pressure_range_pa(self) -> tuple[float, float]:
        """(lowest, highest) pressure [Pa] the flight can reach: top of the cruise range, lowest end point."""
        top = max(self.vertical.cruise_alt_ft[1], self.start.alt_ft, self.end.alt_ft) * FT
        bottom = min(self.vertical.cruise_alt_ft[0], self.start.alt_ft, self.end.alt_ft) * FT
        return float(atmosphere.pressure(top)), float(atmosphere.pressure(bottom))

    def check(self, check_weather: bool = True) -> None:
        """Cross-field checks that need the aircraft model (known type, start
        mass and fuel against its MTOW, OEW and fuel capacity), the grid and,
        optionally, the forecast: all before any work starts."""
        from flightopt import aircraft as acmod
        from flightopt.errors import AircraftError

        where = self._where()
        try:
            ac = acmod.load(self.aircraft.type, self.aircraft.backend, path=self.aircraft.path)
            self.start.masses(ac.oew_kg, ac.max_payload_kg, ac.max_fuel_kg, ac.mtow_kg)
        except AircraftError as e:
            raise ScenarioError(f"{where}aircraft: {e}") from None
        except ScenarioError as e:
            raise ScenarioError(f"{where}{e}") from None
        a, b = self.endpoints()
        if geo.inverse(a[0], a[1], b[0], b[1], self.grid.earth)[0] < 1.0:
            raise ScenarioError(f"{where}end: the end point equals the start point")
        g = self.grid_model()
        v = self.vertical
        if v.eoc_node >= g.n_seg:
            raise ScenarioError(f"{where}vertical.eoc_node = {v.eoc_node} must be < {g.n_seg} "
                                f"(the grid has {g.n_seg} segments)")
        for spec in self.lateral_plans:
            off = np.asarray(spec.offsets)
            if off.size != g.n_seg + 1:
                raise ScenarioError(f"{where}lateral_plans.{spec.name}: {off.size} offsets, the grid has "
                                    f"{g.n_seg + 1} nodes")
            if off[0] or off[-1] or np.any(np.abs(np.diff(off)) > g.nw) or np.any(
                    np.abs(off) > g.max_offset(np.arange(g.n_seg + 1))):
                raise ScenarioError(f"{where}lateral_plans.{spec.name}: offsets must start and end at 0, move "
                                    f"at most {g.nw} steps per segment and stay inside the grid")
        self.airspace_model(g)                  # a bad area file or via point fails here, before any work
        if check_weather:
            la, lo = g.node_latlon()
            p_lo, p_hi = self.pressure_range_pa()
            try:
                wx = self.load_weather(g)
                wx.check_coverage(la, lo, np.full(la.shape, p_lo), self.start.time_s)
                wx.check_coverage(la, lo, np.full(la.shape, p_hi), self.start.time_s)
            except WeatherCoverageError as e:
                raise ScenarioError(f"{where}weather.files: the forecast does not cover the flight: {e}") from None

    def _where(self) -> str:
        return f"{self.source}: " if self.source else ""


def _file_stamps(paths: list[str] | None) -> tuple:
    """(size, mtime) of each forecast file: a changed file is read again."""
    out = []
    for p in paths or ():
        try:
            st = os.stat(p)
            out.append((st.st_size, st.st_mtime_ns))
        except OSError:
            out.append(None)                     # weather.load reports the missing file
    return tuple(out)


@lru_cache(maxsize=4)
def _load_weather(paths: tuple | None, stamps: tuple, bbox: tuple, time_window: tuple,
                  member: int | None = None, pressure_range: tuple | None = None) -> WeatherGrid:
    """The forecast of a scenario, read once per process for the same files,
    area and times (the scenario check and the simulation context both need
    it; WeatherGrid is not modified after loading), and kept on disk between
    commands (:mod:`flightopt.weather.cache`: the same values, bit for bit)."""
    from flightopt import weather
    from flightopt.weather import cache

    request = {"bbox": bbox, "time_window": time_window, "member": member, "pressure_range": pressure_range}
    files = [weather.embedded_forecast_path()] if paths is None else list(paths)
    return cache.load(files, lambda: weather.load(None if paths is None else list(paths), **request), **request)


def _loc(loc) -> str:
    return ".".join(str(x) for x in loc)


def _fields_at(loc) -> list[str]:
    model = Scenario
    for part in loc[:-1]:
        f = model.model_fields.get(str(part)) if isinstance(part, str) else None
        if f is None:
            break
        ann = f.annotation
        sub = next((a for a in getattr(ann, "__args__", (ann,)) if isinstance(a, type) and issubclass(a, BaseModel)),
                   ann if isinstance(ann, type) and issubclass(ann, BaseModel) else None)
        if sub is None:
            break
        model = sub
    return sorted(n for n in model.model_fields if n != "source")


def _format(e: ValidationError, source: str) -> str:
    err = e.errors(include_url=False)[0]
    loc = _loc(err["loc"]) or "(top level)"
    if err["type"] == "extra_forbidden":
        return (f"{source}: unknown key {loc!r}; valid keys here: {', '.join(_fields_at(err['loc']))}")
    msg = err["msg"].removeprefix("Value error, ")
    got = err.get("input")
    got_s = "" if isinstance(got, dict) else f" (got {got!r})"
    more = f" [+{len(e.errors()) - 1} more]" if len(e.errors()) > 1 else ""
    return f"{source}: {loc}: {msg}{got_s}{more}"


MAX_FLIGHT_H = 20.0       # forecast times read: the start time to this many hours later


def parse_scenario(text: str, source: str = "<string>") -> Scenario:
    """Validate a scenario from TOML text (no grid or weather checks)."""
    source = source or "<string>"
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ScenarioError(f"{source}: not valid TOML ({e})") from None
    if not isinstance(raw, dict) or not raw:
        raise ScenarioError(f"{source}: empty scenario; needs at least [aircraft], [start], [end]")
    raw.setdefault("name", os.path.splitext(os.path.basename(source))[0])
    raw["source"] = source
    try:
        return Scenario.model_validate(raw)
    except ValidationError as e:
        raise ScenarioError(_format(e, source)) from None


def bundled_path(name: str) -> Traversable:
    return resources.files("flightopt") / "scenarios" / f"{name}.toml"


def load_scenario(name_or_path: str, *, check: bool = True, check_weather: bool = True) -> Scenario:
    """Load a bundled scenario by name or a TOML file by path, validated.

    ``check`` also builds the grid and checks the vertical nodes and the
    lateral plans against it; ``check_weather`` checks that the forecast covers
    every usable node at the template's pressures and the start time.
    """
    if name_or_path in BUNDLED:
        p = bundled_path(name_or_path)
        text, source = p.read_text(), str(p)
    else:
        if not os.path.exists(name_or_path):
            raise ScenarioError(f"{name_or_path}: no such scenario file, and not a bundled scenario "
                                f"(bundled: {', '.join(BUNDLED)})")
        try:
            with open(name_or_path, encoding="utf-8") as fh:
                text, source = fh.read(), name_or_path
        except UnicodeDecodeError as e:
            raise ScenarioError(f"{name_or_path}: not UTF-8 text (byte {e.start}: {e.reason})") from None
        except OSError as e:
            raise ScenarioError(f"{name_or_path}: cannot read ({e.strerror})") from None
    sc = parse_scenario(text, source)
    if check:
        sc.check(check_weather=check_weather)
    return sc
