"""Flight simulation: a plan through the routing grid in the forecast weather.

>>> from flightopt.scenario import load_scenario
>>> from flightopt import simulate
>>> ctx = simulate.context(load_scenario("demo"))
>>> res = simulate.simulate(plan, ctx, trajectory=True)

:func:`context` builds everything a scenario needs once (grid, aircraft model,
forecast, ADM on the template's cruise levels, configuration vectors);
:func:`simulate` flies one plan, :func:`simulate_many` a batch (compiled loop,
same numbers), :func:`simulate_reference` the same algorithm interpreted as
plain Python (the readable reference the fast path is tested against).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from flightopt import aircraft as acmod
from flightopt.aircraft.base import MMO_MARGIN
from flightopt.errors import SimulationError
from flightopt.grid import GridArrays
from flightopt.plan import FlightPlan, encode
from flightopt.simulate import engine as E
from flightopt.simulate import layout as L
from flightopt.simulate.layout import reason_text
from flightopt.units import FPM, FT, KT, NM, utc_iso
from flightopt.weather import adm as admmod

POLICIES = ("ncfp", "cfp")
MAX_ROWS = 4000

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
    _arrays: dict = field(default_factory=dict, repr=False)

    @property
    def start_time_s(self) -> float:
        """The start time at WPT_init [epoch s]."""
        return float(self.cf[L.T0])

    @property
    def w4(self):
        return self.weather.kernel_args

    @property
    def adm_args(self):
        return self.adm.kernel_args

    @property
    def grid_args(self) -> GridArrays:
        g = self.grid
        return GridArrays(g.lat, g.lon, np.nan_to_num(g.seg_len_m, nan=1.0), np.nan_to_num(g.seg_az_dep),
                          np.nan_to_num(g.seg_az_arr), g.node_id)

    def with_policy(self, policy: str) -> "SimContext":
        cf = self.cf.copy()
        cf[L.POLICY] = POLICIES.index(_policy(policy))
        return SimContext(self.scenario, self.grid, self.aircraft, self.weather, self.adm, cf, self.ic, self.cn,
                          self.settings, self.mass_kg, self.fuel_kg, self.notes)


def _policy(policy: str) -> str:
    if policy not in POLICIES:
        raise SimulationError(f"policy {policy!r}: choose one of {', '.join(POLICIES)}")
    return policy


def context(scenario, *, policy: str = "ncfp", ci: float | None = None, use_adm: bool = True,
            grid_overrides: dict | None = None, grid=None, weather=None, **settings) -> SimContext:
    """Everything needed to simulate plans of ``scenario`` (a validated Scenario).
    ``grid``: a prebuilt grid (e.g. :func:`flightopt.grid.from_waypoints` for a
    route off the routing grid) instead of the scenario's; ``weather``: an
    already loaded forecast covering it (batch workers load each file once)."""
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
    ic = np.zeros(L.N_IC, dtype=np.int64)
    ic[L.IC_N], ic[L.IC_SIDE], ic[L.IC_NW] = g.n_seg, g.side, g.nw
    ic[L.IC_INIT_NODE], ic[L.IC_EOC], ic[L.IC_NCHANGE] = v.initial_cruise_node, v.eoc_node, len(v.change_nodes)
    ic[L.IC_NLEVELS] = levels_ft.size if use_adm else 0
    cn = np.array(v.change_nodes if v.change_nodes else [v.eoc_node], dtype=np.int64)
    notes = (f"aircraft {ac.type}, backend {ac.backend} ({ac.backend_version})",
             f"start mass {mass:.0f} kg, fuel {fuel:.0f} kg")
    return SimContext(sc, g, ac, wx, adm, cf, ic, cn, st, mass, fuel, notes)


@dataclass(frozen=True)
class SimResult:
    """Totals of one simulated plan (SI inside; aviation units in ``summary()``)."""

    valid: bool
    reason: str
    fuel_kg: float
    time_s: float
    total_cost_kg: float
    ci: float
    toc: dict
    eoc: dict
    tod: dict
    iterations: int
    plan: FlightPlan
    trajectory: dict | None = None

    def summary(self) -> dict:
        return {"valid": self.valid, "reason": self.reason, "fuel_kg": round(self.fuel_kg, 3),
                "time_s": round(self.time_s, 3), "total_cost_kg": round(self.total_cost_kg, 3), "ci": self.ci,
                "toc": self.toc, "eoc": self.eoc, "tod": self.tod, "tod_iterations": self.iterations}

    def write_csv(self, path, t0_s: float) -> None:
        """trajectory.csv: one row per integration point."""
        if self.trajectory is None:
            raise SimulationError("no trajectory recorded: simulate with trajectory=True")
        tr = self.trajectory
        cols = ["time_utc", "time_s", "dist_nm", "lat", "lon", "alt_ft", "cas_kt", "tas_kt", "mach", "gs_kt",
                "mass_kg", "fuel_flow_kgh", "phase"]
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(cols)
            for k in range(len(tr["time_s"])):
                w.writerow([tr["time_utc"][k], f"{tr['time_s'][k]:.1f}", f"{tr['dist_nm'][k]:.3f}",
                            f"{tr['lat'][k]:.5f}", f"{tr['lon'][k]:.5f}", f"{tr['alt_ft'][k]:.0f}",
                            f"{tr['cas_kt'][k]:.1f}", f"{tr['tas_kt'][k]:.1f}", f"{tr['mach'][k]:.4f}",
                            f"{tr['gs_kt'][k]:.1f}", f"{tr['mass_kg'][k]:.1f}", f"{tr['fuel_flow_kgh'][k]:.1f}",
                            tr["phase"][k]])


def _point(ctx, s_m, t_s, lat_lon=None, h_m=None):
    t_utc = utc_iso(t_s) if t_s else None
    d = {"dist_nm": round(s_m / NM, 3), "time_utc": t_utc}
    if h_m is not None:
        d["alt_ft"] = round(h_m / FT)
    return d


def _result(ctx, plan, res, buf=None) -> SimResult:
    code = int(res[L.R_REASON])
    valid = bool(res[L.R_VALID] > 0.5)
    sc_ci = float(ctx.cf[L.CI])
    if valid:
        fuel, time_s, tc = float(res[L.R_FUEL]), float(res[L.R_TIME]), float(res[L.R_TC])
    else:
        fuel, time_s = float("nan"), float("nan")
        tc = float("nan")
    traj = None
    if buf is not None:
        n = int(res[L.R_NREC])
        b = buf[:n]
        traj = {"time_s": b[:, L.C_T] - ctx.cf[L.T0],
                "time_utc": [utc_iso(x) for x in b[:, L.C_T]],
                "dist_nm": b[:, L.C_S] / NM, "lat": b[:, L.C_LAT], "lon": b[:, L.C_LON], "alt_ft": b[:, L.C_H] / FT,
                "cas_kt": b[:, L.C_CAS] / KT, "tas_kt": b[:, L.C_TAS] / KT, "mach": b[:, L.C_MACH],
                "gs_kt": b[:, L.C_GS] / KT, "mass_kg": b[:, L.C_MASS], "fuel_flow_kgh": b[:, L.C_FF] * 3600.0,
                "phase": [L.PHASES[int(x)] for x in b[:, L.C_PHASE]]}
    return SimResult(valid=valid, reason=reason_text(code) if not valid else "valid", fuel_kg=fuel,
                     time_s=time_s, total_cost_kg=tc, ci=sc_ci,
                     toc=dict(_point(ctx, res[L.R_S_TOC], res[L.R_T_TOC], h_m=res[L.R_H_TOC]), mass_kg=round(float(res[L.R_M_TOC]), 1)),
                     eoc=_point(ctx, res[L.R_S_EOC], res[L.R_T_EOC]),
                     tod=_point(ctx, res[L.R_S_TOD], res[L.R_T_TOD]), iterations=int(res[L.R_ITER]), plan=plan,
                     trajectory=traj)


def _check(plan: FlightPlan, ctx: SimContext) -> None:
    ac = ctx.aircraft
    plan.validate(ctx.grid, ctx.scenario.vertical, limits=(ac.vmo_ms / KT, ac.mmo))


def simulate(plan: FlightPlan, ctx: SimContext, *, policy: str | None = None, trajectory: bool = False,
             ci: float | None = None) -> SimResult:
    """Simulate one plan; ``policy`` 'ncfp' (invalid + reason) or 'cfp'
    (corrected plan returned in ``result.plan``)."""
    if policy is not None:
        ctx = ctx.with_policy(policy)
    _check(plan, ctx)
    cf = ctx.cf if ci is None else _with_ci(ctx.cf, ci)
    lat, vert = encode([plan])
    res = np.zeros(L.N_RESULT)
    buf = np.zeros((MAX_ROWS if trajectory else 1, L.N_COLS))
    dbuf = np.zeros((MAX_ROWS // 2 if trajectory else 1, L.N_COLS))
    v = vert[0].astype(np.int64)
    vv = v[None, :].copy()
    out = np.zeros((1, L.N_RESULT))
    _batch(ctx.aircraft.backend_id, ctx.aircraft.params, ctx.w4, ctx.adm_args, ctx.grid_args,
           lat[:1].astype(np.int64), vv, cf, ctx.ic, ctx.cn, out, buf, dbuf, trajectory)
    res[:] = out[0]
    v = vv[0]
    from flightopt.plan import decode

    out_plan = decode(lat[:1], v[None, :].astype(np.int32))[0] if not np.array_equal(v, vert[0]) else plan
    r = _result(ctx if ci is None else ctx, out_plan, res, buf if trajectory else None)
    if ci is not None:
        r = SimResult(**{**r.__dict__, "ci": float(ci)})
    return r


def _with_ci(cf, ci):
    cf = cf.copy()
    cf[L.CI] = ci
    return cf


@njit(cache=True, error_model='numpy', fastmath=L.FAST)
def _batch(b, P, w4, adm, grid, lat, vert, cf, ic, cn, out, buf, dbuf, record):
    """The one compiled entry point: simulate every plan (``record``: the
    trajectory of a single plan into buf/dbuf)."""
    res = np.zeros(L.N_RESULT)
    for k in range(lat.shape[0]):
        E.run(b, P, w4, adm, grid, lat[k], vert[k], cf, ic, cn, res, buf, dbuf, record)
        out[k, :] = res
    return out


def simulate_many(lat: np.ndarray, vert: np.ndarray, ctx: SimContext, *, ci: float | None = None) -> dict:
    """Simulate a batch given in the compact encoding (``plan.encode``);
    returns arrays valid, reason (code), fuel_kg, time_s, total_cost_kg and the
    (possibly CFP-corrected) vertical rows. Plans are assumed template members
    (the optimisers only make such plans); use :func:`simulate` to validate."""
    lat = np.ascontiguousarray(lat, dtype=np.int64)
    vert = np.array(vert, dtype=np.int64)
    cf = ctx.cf if ci is None else _with_ci(ctx.cf, ci)
    out = np.zeros((lat.shape[0], L.N_RESULT))
    scratch = np.zeros((1, L.N_COLS))
    _batch(ctx.aircraft.backend_id, ctx.aircraft.params, ctx.w4, ctx.adm_args, ctx.grid_args, lat, vert, cf, ctx.ic,
           ctx.cn, out, scratch, scratch, False)
    valid = out[:, L.R_VALID] > 0.5
    return {"valid": valid, "reason": out[:, L.R_REASON].astype(int), "fuel_kg": out[:, L.R_FUEL],
            "time_s": out[:, L.R_TIME], "total_cost_kg": out[:, L.R_TC], "vert": vert, "raw": out}


def simulate_reference(lat: np.ndarray, vert: np.ndarray, ctx: SimContext) -> np.ndarray:
    """The same algorithm run as plain Python (the backends' physics functions
    interpreted too; :mod:`flightopt.simulate.reference`): the slow, readable
    reference. Returns the raw result rows."""
    from flightopt.simulate import reference

    return reference.run(lat, vert, ctx)[0]
