"""The simulation context: everything a scenario needs to fly plans, built
once (grid, aircraft model, forecast, ADM on the template's cruise levels,
the kernels' configuration vectors) — :func:`context` and :class:`SimContext`."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from flightopt import aircraft as acmod
from flightopt.aircraft.base import MMO_MARGIN
from flightopt.errors import SimulationError
from flightopt.grid import GridArrays
from flightopt.simulate import layout as L
from flightopt.units import FPM, FT, KT, NM
from flightopt.weather import adm as admmod

if TYPE_CHECKING:
    from flightopt.grid import RoutingGrid
    from flightopt.scenario import Scenario
    from flightopt.weather import WeatherGrid

POLICIES = ("ncfp", "cfp")

# integration settings (see docs/simulation.md)
DEFAULTS = {
    "climb_dh_ft": 2000.0,      # altitude step in climb and step climb
    "descent_dh_ft": 2000.0,    # altitude step in descent
    "max_ds_nm": 80.0,          # one cruise step per grid segment; legs longer than this (off-grid plans) split equally
    "dv_step_kt": 20.0,         # speed step of speed changes (TAS level, CAS in climb/descent)
    "accel_roc_fpm": 1000.0,    # rate of climb while accelerating from 250 kt after WPT_init
    "decel_rod_fpm": 500.0,     # rate of descent while decelerating to 250 kt before WPT_final
    "tod_dm_kg": 1.0,
    "tod_dt_s": 1.0,
    "max_iter": 12,
}


@dataclass(frozen=True, eq=False)
class SimContext:
    scenario: object
    grid: object
    aircraft: object
    weather: object
    adm: object
    cf: np.ndarray
    ic: np.ndarray
    cn: np.ndarray
    settings: dict
    mass_kg: float
    fuel_kg: float
    notes: tuple = ()
    airspace: object = None     # flightopt.airspace.Airspace on this grid, or None
    _arrays: dict = field(default_factory=dict, repr=False)

    @property
    def start_time_s(self) -> float:
        """The start time at WPT_init [epoch s]."""
        return float(self.cf[L.T0])

    @property
    def w4(self) -> tuple:
        return self.weather.kernel_args

    @property
    def adm_args(self) -> tuple:
        return self.adm.kernel_args

    @property
    def grid_args(self) -> GridArrays:
        """The grid as the kernels read it (NaN-free), built once per context."""
        ga = self._arrays.get("grid")
        if ga is None:
            g = self.grid
            ga = GridArrays(g.lat, g.lon, np.nan_to_num(g.seg_len_m, nan=1.0), np.nan_to_num(g.seg_az_dep),
                            np.nan_to_num(g.seg_az_arr), g.node_id)
            self._arrays["grid"] = ga
        return ga

    def with_policy(self, policy: str) -> "SimContext":
        cf = self.cf.copy()
        cf[L.POLICY] = POLICIES.index(_policy(policy))
        return SimContext(self.scenario, self.grid, self.aircraft, self.weather, self.adm, cf, self.ic, self.cn,
                          self.settings, self.mass_kg, self.fuel_kg, self.notes, self.airspace, self._arrays)


def _policy(policy: str) -> str:
    if policy not in POLICIES:
        raise SimulationError(f"policy {policy!r}: choose one of {', '.join(POLICIES)}")
    return policy


def context(scenario: Scenario, *, policy: str = "ncfp", ci: float | None = None, use_adm: bool = True,
            grid_overrides: dict | None = None, grid: RoutingGrid | None = None, weather: WeatherGrid | None = None,
            **settings) -> SimContext:
    """Everything needed to simulate plans of ``scenario`` (a validated Scenario).
    ``grid``: a prebuilt grid (e.g. :func:`flightopt.grid.from_waypoints` for a
    route off the routing grid) instead of the scenario's; ``weather``: an
    already loaded forecast covering it (batch workers load each file once)."""
    from flightopt import _kernel_cache

    _kernel_cache.refresh()                    # cached kernels compiled from other sources are dropped first
    unknown = set(settings) - set(DEFAULTS)
    if unknown:
        raise SimulationError(f"unknown simulation settings {sorted(unknown)}; valid: {sorted(DEFAULTS)}")
    st = dict(DEFAULTS, **settings)
    sc = scenario
    g = grid if grid is not None else sc.grid_model(**(grid_overrides or {}))
    ac = acmod.load(sc.aircraft.type, sc.aircraft.backend, path=sc.aircraft.path)
    mass, fuel = sc.start.masses(ac.oew_kg, ac.max_payload_kg, ac.max_fuel_kg, ac.mtow_kg)
    wx = weather if weather is not None else sc.load_weather(g)
    levels_ft = sc.vertical.cruise_levels_ft()
    t0 = sc.start.time_s
    t_window = None
    if wx.times.size > 1:
        t_window = (max(t0, wx.time_s[0]), wx.time_s[-1])
    from flightopt import resources

    n_int = 1 if wx.times.size < 2 else int(wx.times.size - 1)
    resources.check(f"ADM of {g.nodes_total:,} grid nodes x {levels_ft.size} levels x {n_int} forecast intervals",
                    g.nodes_total, resources.adm_bytes(g.nodes_total, levels_ft.size, n_int)
                    + resources.grid_bytes(g.n_seg, g.side, g.nw)[1],
                    "use a coarser grid or fewer cruise levels (vertical.cruise_alt_ft)")
    adm = admmod.build_for_grid(wx, g, levels_ft, t_window)
    v = sc.vertical
    cf = np.zeros(L.N_CF)
    cf[L.M0], cf[L.FUEL0], cf[L.T0] = mass, fuel, t0
    cf[L.H0], cf[L.CAS0] = sc.start.alt_ft * FT, sc.start.cas_kt * KT
    cf[L.H_END], cf[L.CAS_END] = sc.end.alt_ft * FT, sc.end.cas_kt * KT
    cf[L.CI] = sc.cost.ci if ci is None else ci
    cf[L.STEP_ROC] = v.step_climb_fpm * FPM
    cf[L.CLIMB_DH], cf[L.DESC_DH] = st["climb_dh_ft"] * FT, st["descent_dh_ft"] * FT
    cf[L.MAX_DS] = st["max_ds_nm"] * NM
    cf[L.ACCEL_ROC], cf[L.DECEL_ROD] = st["accel_roc_fpm"] * FPM, st["decel_rod_fpm"] * FPM
    cf[L.VMO], cf[L.MMO], cf[L.MAX_ALT] = ac.vmo_ms, ac.mmo, ac.max_alt_m
    cf[L.LEVEL0_FT] = levels_ft[0] if use_adm else -1e9
    cf[L.DV_STEP] = st["dv_step_kt"] * KT
    cf[L.TOD_DM], cf[L.TOD_DT], cf[L.MAX_ITER] = st["tod_dm_kg"], st["tod_dt_s"], st["max_iter"]
    cf[L.POLICY] = POLICIES.index(_policy(policy))
    cf[L.MACH_LO] = v.cruise_mach_min
    cf[L.MACH_HI] = v.cruise_mach_max or ac.mmo - MMO_MARGIN
    # the ranges VerticalPlan.validate allows (the CFP keeps its corrections inside them)
    mach_hi, cas_hi = ac.mmo - MMO_MARGIN, ac.vmo_ms / KT - 10.0
    cf[L.ALT_LO_FT], cf[L.ALT_HI_FT] = v.cruise_alt_ft
    cf[L.CLIMB_CAS_LO], cf[L.CLIMB_CAS_HI] = v.climb_cas_min_kt, v.climb_cas_max_kt or cas_hi
    cf[L.CLIMB_MACH_LO], cf[L.CLIMB_MACH_HI] = v.climb_mach_min or 0.3, v.climb_mach_max or mach_hi
    cf[L.DESC_CAS_LO], cf[L.DESC_CAS_HI] = v.descent_cas_min_kt, v.descent_cas_max_kt or cas_hi
    cf[L.DESC_MACH_LO], cf[L.DESC_MACH_HI] = v.descent_mach_min or 0.3, v.descent_mach_max or mach_hi
    ic = np.zeros(L.N_IC, dtype=np.int64)
    ic[L.IC_N], ic[L.IC_SIDE], ic[L.IC_NW] = g.n_seg, g.side, g.nw
    ic[L.IC_INIT_NODE], ic[L.IC_EOC], ic[L.IC_NCHANGE] = v.initial_cruise_node, v.eoc_node, len(v.change_nodes)
    ic[L.IC_NLEVELS] = levels_ft.size if use_adm else 0
    cn = np.array(v.change_nodes if v.change_nodes else [v.eoc_node], dtype=np.int64)
    notes = (f"aircraft {ac.type}, backend {ac.backend} ({ac.backend_version})",
             f"start mass {mass:.0f} kg, fuel {fuel:.0f} kg")
    return SimContext(sc, g, ac, wx, adm, cf, ic, cn, st, mass, fuel, notes, sc.airspace_model(g))
