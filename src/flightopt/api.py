"""The one-call Python API: plan a flight without writing a scenario file.

>>> import flightopt
>>> r = flightopt.plan_flight(aircraft="B77W", origin="EGLL", destination="KJFK",
...                           departure="2011-01-15T12:00Z", mass_kg=301800, fuel_kg=100000, ci=30)
>>> r.summary["total_cost_kg"], r.trajectory[["timestamp", "latitude", "longitude", "altitude"]]

The flight is placed on the ``template`` scenario (grid, backend, levels and
speed ranges of the bundled ``demo`` scenario by default), its 10,000 ft
points at the airports, and the vertical template's change points by the
same distance rule batch planning uses (:func:`flightopt.scenario.route_template`).
"""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import pandas as pd

    from flightopt.scenario import Scenario
    from flightopt.simulate import SimResult
    from flightopt.simulate.context import SimContext
    from flightopt.weather import WeatherGrid

if TYPE_CHECKING:
    from flightopt.plan import FlightPlan


def _weather_arg(weather):
    """(files for the scenario, a loaded WeatherGrid or None)."""
    if weather is None:
        return None, None
    if isinstance(weather, (str, os.PathLike)):
        return [os.fspath(weather)], None
    if isinstance(weather, (list, tuple)):
        return [os.fspath(w) for w in weather], None
    from flightopt.weather import WeatherGrid, from_xarray

    if isinstance(weather, WeatherGrid):
        return None, weather
    return None, from_xarray(weather)          # an xarray Dataset


def flight_scenario(aircraft: str, origin: str, destination: str, departure: str, mass_kg: float,
                    fuel_kg: float, ci: float = 30.0, weather: object = None, template: str = "demo",
                    name: str | None = None) -> tuple[Scenario, WeatherGrid | None]:
    """The validated scenario of one flight: ``origin`` / ``destination`` are
    ICAO airport codes or "lat,lon" [deg]; ``departure`` the UTC time at the
    first 10,000 ft point; masses [kg]; ``ci`` [kg/min]; ``weather`` None (the
    template's), forecast paths, a WeatherGrid or an xarray Dataset. Returns
    (scenario, loaded weather or None)."""
    from flightopt.scenario import load_scenario
    from flightopt.workflows.batch import flight_scenario as from_row

    files, grid = _weather_arg(weather)
    row = {"id": name or f"{origin}-{destination}", "aircraft": aircraft, "origin": origin,
           "destination": destination, "departure_utc": departure, "mass_kg": mass_kg, "fuel_kg": fuel_kg,
           "ci": ci, "weather": ";".join(files) if files else ""}
    sc, _ = from_row(row, load_scenario(template, check=False))
    if grid is None:
        sc.check()
    return sc, grid


def trajectory_frame(result: SimResult, ctx: SimContext) -> pd.DataFrame:
    """A simulated trajectory as a pandas DataFrame in the column names
    traffic and pycontrails use: timestamp (UTC), latitude, longitude,
    altitude [ft], plus tas/gs [kt], mach, mass [kg], fuel_flow [kg/s],
    phase, and the forecast's air temperature [K] and wind (u, v) [m/s] at
    each point."""
    import pandas as pd

    from flightopt import atmosphere as isa
    from flightopt.units import FT

    tr = result.trajectory
    t_abs = np.asarray(tr["time_s"], dtype=float) + ctx.start_time_s
    alt_ft = np.asarray(tr["alt_ft"], dtype=float)
    temp, u, v = ctx.weather.interp(np.asarray(tr["lat"]), np.asarray(tr["lon"]), isa.pressure(alt_ft * FT), t_abs)
    return pd.DataFrame({
        "timestamp": pd.to_datetime(np.round(t_abs).astype("int64"), unit="s", utc=True),
        "latitude": tr["lat"], "longitude": tr["lon"], "altitude": alt_ft,
        "tas": tr["tas_kt"], "groundspeed": tr["gs_kt"], "mach": tr["mach"], "mass": tr["mass_kg"],
        "fuel_flow": np.asarray(tr["fuel_flow_kgh"]) / 3600.0, "phase": tr["phase"],
        "air_temperature": temp, "eastward_wind": u, "northward_wind": v,
        "distance_nm": tr["dist_nm"]})


@dataclass(frozen=True)
class FlightResult:
    """The optimum of one flight: ``plan``, ``summary`` (dict, as summary.json,
    with ``atc_route``), ``trajectory`` (DataFrame, see
    :func:`trajectory_frame`) and ``navlog`` (DataFrame, one row per
    waypoint, the columns of navlog.csv)."""

    plan: FlightPlan
    summary: dict
    trajectory: object
    _opt: object
    navlog: object = None

    def to_geojson(self) -> dict:
        """The route as an RFC 7946 Feature (LineString, lon/lat) with the totals."""
        return self.plan.to_geojson(self._opt.ctx.grid, {"name": "optimum",
                                                         "total_cost_kg": self.summary["total_cost_kg"]})

    def write(self, out_dir: str) -> None:
        """The files `flightopt optimize` writes (summary.json, plan.json, ...)."""
        self._opt.write(out_dir)


def plan_flight(aircraft: str, origin: str, destination: str, departure: str, mass_kg: float, fuel_kg: float,
                ci: float = 30.0, weather: object = None, seed: int = 1, *, template: str = "demo", **options) -> FlightResult:
    """The minimum-total-cost plan (fuel [kg] + ``ci`` [kg/min] x time [min])
    of one flight; see :func:`flight_scenario` for the arguments.
    ``options``: population, generations, policy, hybrid (as `optimize`)."""
    from flightopt import simulate as sim
    from flightopt.workflows.optimize import OptimizeSettings, optimize

    sc, wx = flight_scenario(aircraft, origin, destination, departure, mass_kg, fuel_kg, ci, weather, template)
    opt = optimize(sc, OptimizeSettings(ci=ci, seed=seed, **options), weather=wx)
    import pandas as pd

    from flightopt import navlog

    r = sim.simulate(opt.plan, opt.ctx, trajectory=True, ci=ci)
    summary = dict(opt.summary, route=opt.plan.route_string(opt.ctx.grid),
                   atc_route=navlog.atc_route(opt.plan, opt.ctx.grid, opt.ctx.scenario), toc=r.toc, eoc=r.eoc,
                   tod=r.tod)
    nav = pd.DataFrame(navlog.navlog(r, opt.plan, opt.ctx) if r.valid else [], columns=navlog.COLUMNS)
    return FlightResult(opt.plan, summary, trajectory_frame(r, opt.ctx), opt, nav)


@dataclass(frozen=True)
class RTAOptions:
    """One minimum-fuel plan per arrival window: ``table`` (DataFrame, one row
    per window as rta_options.csv), ``summary`` (dict) and ``plans`` (per
    window, None when not filled)."""

    table: object
    summary: dict
    plans: list


def rta_options(aircraft: str, origin: str, destination: str, departure: str, mass_kg: float, fuel_kg: float,
                ci: float = 30.0, weather: object = None, seed: int = 1, *, template: str = "demo", out_dir: str | None = None,
                **options) -> RTAOptions:
    """The RTA-window optimisation of one flight (windows around its
    CI-optimal arrival unless ``rta0`` / ``window_list`` are given);
    ``options``: windows, window_s, rta0, window_list, variant, population,
    generations, hybrid (as `rta`). The files are written to ``out_dir``
    (default: a temporary folder)."""
    import pandas as pd

    from flightopt.workflows.rta import RTARunSettings
    from flightopt.workflows.rta import rta_options as run

    sc, wx = flight_scenario(aircraft, origin, destination, departure, mass_kg, fuel_kg, ci, weather, template)
    st = RTARunSettings(seed=seed, **options)
    with tempfile.TemporaryDirectory(prefix="flightopt-rta-") as tmp:
        rr = run(sc, st, out_dir=out_dir or tmp, weather=wx)
    return RTAOptions(pd.DataFrame(rr.rows), json.loads(json.dumps(rr.summary)),
                      [rr.plan(k) for k in range(len(rr.rows))])
