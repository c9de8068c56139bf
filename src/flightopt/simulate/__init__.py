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
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from flightopt.errors import SimulationError
from flightopt.plan import V_CLIMB_CAS, V_CLIMB_MACH, FlightPlan, encode, v_alt, v_mach, v_sections
from flightopt.simulate import constraints as AS
from flightopt.simulate import cfp as CF
from flightopt.simulate import layout as L
from flightopt.simulate.context import DEFAULTS, POLICIES, SimContext, context  # noqa: F401  (the package's API)
from flightopt.simulate.layout import reason_text
from flightopt.units import FT, KT, NM, utc_iso

MAX_ROWS = 4000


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
    airspace_kg: float | None = None        # cost of the avoid areas flown through (None: no airspace given)
    violation: dict | None = None           # an invalid plan's first violation: stage, section, node, point

    def summary(self) -> dict:
        return {"valid": self.valid, "reason": self.reason, "fuel_kg": round(self.fuel_kg, 3),
                "time_s": round(self.time_s, 3), "total_cost_kg": round(self.total_cost_kg, 3), "ci": self.ci,
                "toc": self.toc, "eoc": self.eoc, "tod": self.tod, "tod_iterations": self.iterations,
                **({} if self.airspace_kg is None else {"airspace_kg": round(self.airspace_kg, 3)}),
                **({} if self.violation is None else {"first_violation": self.violation})}

    def where(self) -> str:
        """The first violation in words ('' for a valid plan): stage, section, node, distance, FL."""
        v = self.violation
        if not v:
            return ""
        sec = f" of section {v['section']}" if v.get("section") else ""
        return (f"{v['stage']}{sec}, near node {v['node']} ({v['dist_nm']:.0f} NM from WPT_init, "
                f"FL{v['alt_ft'] / 100:.0f})")

    def write_csv(self, path: str, t0_s: float) -> None:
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


def _violation(ctx, plan, res) -> dict:
    """Where an invalid plan first failed (sections numbered from 1; the node is the
    along-track grid node at or before the point)."""
    stage, sec = int(res[L.R_STAGE]), int(res[L.R_SEC])
    g, off = ctx.grid, np.asarray(plan.lateral.offsets)
    i = np.arange(off.size - 1)
    cum = np.concatenate([[0.0], np.cumsum(g.seg_len_m[i, off[:-1] + g.side, off[1:] - off[:-1] + g.nw])])
    s = float(res[L.R_WHERE])
    node = int(min(max(np.searchsorted(cum, s + 1e-3, side="right") - 1, 0), off.size - 1))
    return {"stage": L.STAGES[stage] or "flight", "section": sec + 1 if sec >= 0 else None, "node": node,
            "dist_nm": round(s / NM, 3), "alt_ft": round(float(res[L.R_FAIL_H]) / FT),
            "time_utc": utc_iso(float(res[L.R_FAIL_T])) if res[L.R_FAIL_T] else None}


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
                     violation=None if valid else _violation(ctx, plan, res),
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
    (corrected plan returned in ``result.plan``). Airspace constraints of the
    context apply (reason 'enters closed area ...'; avoid costs in the total)."""
    if policy is not None:
        ctx = ctx.with_policy(policy)
    _check(plan, ctx)
    cf = ctx.cf if ci is None else _with_ci(ctx.cf, ci)
    lat, vert = encode([plan])
    lat = lat[:1].astype(np.int64)
    vv = vert[:1].astype(np.int64)
    out = np.zeros((1, L.N_RESULT))
    bufs = []

    def run(la, ve, o):
        buf, dbuf = _buffers(trajectory)
        _batch(ctx.aircraft.backend_id, ctx.aircraft.params, ctx.w4, ctx.adm_args, ctx.grid_args, la, ve, cf,
               ctx.ic, ctx.cn, o, buf, dbuf, trajectory, _whole(la.shape[0]), NO_STATES, NO_STATES)
        bufs.append(buf)

    sp = ctx.airspace
    cost, area = None, -1
    if sp is None:
        run(lat, vv, out)
    else:
        c, a = AS.evaluate(sp, lat, vv, out, run, lambda la, ve: _record(ctx, la, ve, cf)[1])
        cost, area = float(c[0]), int(a[0])
    res = out[0]
    v = vv[0]
    from flightopt.plan import decode

    out_plan = decode(lat, v[None, :].astype(np.int32))[0] if not np.array_equal(v, vert[0]) else plan
    buf = bufs[0] if trajectory and bufs else None
    if trajectory and buf is None:          # not flown (a blocked route): nothing to record
        buf = np.zeros((0, L.N_COLS))
    r = _result(ctx, out_plan, res, buf)
    if area >= 0:
        tr = None
        if not sp.blocked_rows(lat)[0][0]:          # flown: the point of entry on its trajectory
            rec = buf[:int(res[L.R_NREC])] if trajectory else _record(ctx, lat[0], v, cf)[1]
            tr = (rec[:, L.C_S], rec[:, L.C_T], rec[:, L.C_H])
        r = SimResult(**{**r.__dict__, "reason": AS.describe(sp, area, float(res[L.R_WHERE]), tr)})
    if cost is not None:
        r = SimResult(**{**r.__dict__, "airspace_kg": cost})
    if ci is not None:
        r = SimResult(**{**r.__dict__, "ci": float(ci)})
    return r


def _buffers(record: bool):
    return np.zeros((MAX_ROWS if record else 1, L.N_COLS)), np.zeros((MAX_ROWS // 2 if record else 1, L.N_COLS))


def _record(ctx, lat_row, vert_row, cf):
    """Fly one encoded plan as given (no CFP) recording its trajectory:
    (result row, trajectory rows)."""
    buf, dbuf = np.empty((MAX_ROWS, L.N_COLS)), np.empty((MAX_ROWS // 2, L.N_COLS))     # rows written before read
    out = np.zeros((1, L.N_RESULT))
    ncf = cf.copy()
    ncf[L.POLICY] = 0.0
    _batch(ctx.aircraft.backend_id, ctx.aircraft.params, ctx.w4, ctx.adm_args, ctx.grid_args,
           np.ascontiguousarray(lat_row[None, :], dtype=np.int64), np.array(vert_row[None, :], dtype=np.int64), ncf,
           ctx.ic, ctx.cn, out, buf, dbuf, True, _whole(1), NO_STATES, NO_STATES)
    return out[0], buf[:int(out[0, L.R_NREC])]


def _with_ci(cf, ci):
    cf = cf.copy()
    cf[L.CI] = ci
    return cf


@njit(cache=True, error_model='numpy', fastmath=L.FAST, parallel=True)
def _batch(b, P, w4, adm, grid, lat, vert, cf, ic, cn, out, buf, dbuf, record, sec0, st, keep):
    """The one compiled entry point: simulate every plan, in parallel over
    plans (``record``: the trajectory of a single plan into buf/dbuf), plan k
    from its section ``sec0[k]`` on the states ``st`` (-1: the whole plan;
    ``keep``: where a single plan writes its states; cfp.fly)."""
    for k in prange(lat.shape[0]):
        res = np.zeros(L.N_RESULT)
        tries = np.zeros(ic[L.IC_NCHANGE] + 2, dtype=np.int64)      # the CFP's scratch
        CF.fly(b, P, w4, adm, grid, lat[k], vert[k], cf, ic, cn, res, buf, dbuf, record, tries, sec0[k], st, keep)
        out[k, :] = res
    return out


NO_STATES = np.empty((0, 4))


def _whole(n: int) -> np.ndarray:
    """``sec0`` for ``n`` plans flown from the start."""
    return np.full(n, -1, dtype=np.int64)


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

    def run(la, ve, o):
        _batch(ctx.aircraft.backend_id, ctx.aircraft.params, ctx.w4, ctx.adm_args, ctx.grid_args, la, ve, cf,
               ctx.ic, ctx.cn, o, scratch, scratch, False, _whole(la.shape[0]), NO_STATES, NO_STATES)

    if ctx.airspace is None:
        run(lat, vert, out)
        cost, area = np.zeros(lat.shape[0]), np.full(lat.shape[0], -1)
    else:
        cost, area = AS.evaluate(ctx.airspace, lat, vert, out, run, lambda la, ve: _record(ctx, la, ve, cf)[1])
    return _fields(out, vert, cost, area)


def _fields(out: np.ndarray, vert: np.ndarray, cost: np.ndarray, area: np.ndarray) -> dict:
    valid = out[:, L.R_VALID] > 0.5
    return {"valid": valid, "reason": out[:, L.R_REASON].astype(int), "fuel_kg": out[:, L.R_FUEL],
            "time_s": out[:, L.R_TIME], "total_cost_kg": out[:, L.R_TC], "vert": vert, "raw": out,
            "airspace_kg": cost, "area": area}


def first_sections(base: np.ndarray, vert: np.ndarray) -> np.ndarray:
    """Per encoded vertical row, the first part of the flight its genes change
    against ``base``'s: -1 the climb (its CAS, Mach or the first section's
    level), k the cruise section k (its Mach or level), K the finish (final
    Mach, descent); K as well for a row equal to ``base``."""
    base = np.asarray(base, dtype=np.int64)
    K = v_sections(base.size)
    sec = np.full(base.size, K, dtype=np.int64)
    sec[[V_CLIMB_CAS, V_CLIMB_MACH, v_alt(K, 0)]] = -1
    for k in range(K):
        sec[v_mach(K, k)] = k
        if k:
            sec[v_alt(K, k)] = k
    diff = np.asarray(vert, dtype=np.int64) != base[None, :]
    return np.where(diff, sec[None, :], K).min(axis=1)


def simulate_from(lat_row: np.ndarray, base: np.ndarray, vert: np.ndarray, ctx: SimContext, *,
                  ci: float | None = None) -> dict:
    """:func:`simulate_many` of the plans (route ``lat_row`` x each vertical row
    of ``vert``) to the same bits, each flown only from the first section
    whose genes differ from ``base``'s (:func:`first_sections`), on from
    ``base``'s own state there: a local search's neighbours share most of
    their flight with the plan they are neighbours of. ``base`` is flown
    once more for its states. Under the CFP or airspace: :func:`simulate_many`
    (a corrected or rerouted plan's states are not the base's)."""
    vert = np.array(vert, dtype=np.int64)
    lat_row = np.ascontiguousarray(lat_row, dtype=np.int64)
    n = vert.shape[0]
    if ctx.airspace is not None or ctx.cf[L.POLICY] > 0.5 or n < 2:
        return simulate_many(np.repeat(lat_row[None, :], n, axis=0), vert, ctx, ci=ci)
    cf = ctx.cf if ci is None else _with_ci(ctx.cf, ci)
    base = np.ascontiguousarray(base, dtype=np.int64)
    st = np.full((v_sections(base.size) + 2, 4), np.nan)
    scratch = np.zeros((1, L.N_COLS))
    args = (ctx.aircraft.backend_id, ctx.aircraft.params, ctx.w4, ctx.adm_args, ctx.grid_args)
    _batch(*args, lat_row[None, :], base[None, :], cf, ctx.ic, ctx.cn, np.zeros((1, L.N_RESULT)), scratch, scratch,
           False, _whole(1), NO_STATES, st)
    sec0 = first_sections(base, vert)
    sec0[np.isnan(st[1 + np.maximum(sec0, 0), 0])] = -1      # the base failed before there: from the start
    out = np.zeros((n, L.N_RESULT))
    _batch(*args, np.repeat(lat_row[None, :], n, axis=0), vert, cf, ctx.ic, ctx.cn, out, scratch, scratch, False, sec0,
           st, NO_STATES)
    return _fields(out, vert, np.zeros(n), np.full(n, -1))


def simulate_reference(lat: np.ndarray, vert: np.ndarray, ctx: SimContext) -> np.ndarray:
    """The same algorithm run as plain Python (the backends' physics functions
    interpreted too; :mod:`flightopt.simulate.reference`): the slow, readable
    reference. Returns the raw result rows."""
    from flightopt.simulate import reference

    return reference.run(lat, vert, ctx)[0]
