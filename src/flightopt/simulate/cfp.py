"""The corrected flight plan policy (CFP, METHOD.md section 5), compiled with
numba.

The plan is flown as given (:func:`flightopt.simulate.engine.run_from`). When it
leaves the envelope, the offending altitude or speed is replaced by the
nearest valid one and the corrected plan is flown again from the start,
until it is valid, its failure is not an envelope violation (fuel, forecast
coverage, cross-wind, the TOD iteration, airspace), or no correction is
left. The result is therefore always the simulation of the returned,
corrected plan: flying that plan under NCFP gives the same numbers to the
last bit.

Corrections, by where the first violation happens (``R_STAGE``):

* **cruise section** (its first point or any later step): the nearest valid
  (altitude, Mach) at the violation's mass, time and position: the planned
  altitude if any Mach is valid there (the Mach closest to the planned one),
  else the highest valid altitude down to the previous section's with the
  valid Mach closest to the planned one; when none is, the highest valid
  altitude below it, earlier sections lowered with it (altitudes never
  decrease). The section is flown at the corrected values from its start.
* **the section's speed change** (thrust cannot reach the new Mach at the old
  level, or idle cannot slow to it): the section's Mach 0.005 closer to the
  previous one;
* **step climb** (MCMB thrust cannot hold the step-climb rate): the section's
  altitude one level (1,000 ft) lower;
* **climb**: a climb Mach above MMO - 0.01 is set to it; a climb that cannot
  go on at some altitude (thrust, the lift limit, the maximum altitude) ends
  at the highest level below it (the first
  section lowered, earlier than the TOC node if it was late);
* **final cruise** (at the EOC and after): the final Mach as a cruise section's
  (the last section's altitude lowered when no Mach is valid there);
* **descent**: a descent Mach above MMO - 0.01 is set to it; a descent that
  cannot keep 100 ft/min at idle (or meets the lift limit) gets 10 kt more CAS (then 0.01 more Mach);
  a speed change at the TOD that cannot be flown moves the descent Mach 0.005
  towards the final Mach; a TOD before the EOC lowers the last section.

Corrected genes stay inside the template's ranges (``cf[ALT_LO_FT ...]``).
The method corrects "per sub-segment"; a plan of the template has one
altitude and Mach per section, so a correction applies to the whole section
(documented in docs/simulation.md)."""

from __future__ import annotations

import math

import numpy as np

from numba import njit

from flightopt import atmosphere as isa
from flightopt.aircraft.base import MMO_MARGIN
from flightopt.plan import V_CLIMB_MACH, v_alt, v_descent_cas, v_descent_mach, v_final_mach, v_mach
from flightopt.simulate import engine as E
from flightopt.simulate.layout import (
    ALT_LO_FT,
    CLIMB_MACH_HI,
    DESC_CAS_HI,
    DESC_MACH_HI,
    DESC_MACH_LO,
    IC_NCHANGE,
    IC_NW,
    IC_SIDE,
    MACH_HI,
    MACH_LO,
    MMO,
    POLICY,
    R_FAIL_M,
    R_FAIL_T,
    R_REASON,
    R_SEC,
    R_STAGE,
    R_VALID,
    R_WHERE,
    R_FAIL_H,
    ST_CLIMB,
    ST_DESCENT,
    ST_FINAL,
    ST_OTHER,
    ST_SPEED,
    ST_STEP,
    WHY_ABOVE_MAX_ALT,
    WHY_CANNOT_CLIMB,
    WHY_CANNOT_DESCEND,
    WHY_CLIMB_MARGIN,
    WHY_LIFT_LIMIT,
    WHY_SPEED_LIMIT,
    WHY_UNSTABLE_SPEED,
    WHY_TOC_LATE,
    WHY_TOD_EARLY,
)
from flightopt.simulate.steps import FAST, envelope_code, path, position
from flightopt.units import FT
from flightopt.weather.interp import interp_point

#: corrections tried per plan before it is left invalid (each one a new flight of the plan)
MAX_CORRECTIONS = 64
SPEED_STEP = 5            # Mach / 1000 per speed-change correction
SECTION_TRIES = 4         # Mach-only corrections of a section before it comes down a level
CAS_STEP = 10             # kt per descent-CAS correction


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def nearest(b, P, w4, cf, m, lat, lon, t, alt_ft, mach, floor_ft):
    """Nearest valid (altitude ft, Mach) at mass m, time t and (lat, lon): the
    planned altitude if any Mach of [MACH_LO, MACH_HI] is valid there (the
    closest to ``mach``), else the highest valid altitude down to ``floor_ft``
    with the valid Mach closest to ``mach``; (-1, -1) if none."""
    a = alt_ft
    lo = math.ceil(cf[MACH_LO] * 1000.0 - 1e-6)
    hi = math.floor(cf[MACH_HI] * 1000.0 + 1e-6)
    while a >= floor_ft - 1e-6:
        h = a * FT
        p = isa.pressure_s(h)
        T, U, V = interp_point(w4[0], w4[1], w4[2], w4[3], w4[4], lat, lon, p, t)
        if T == T:
            best = -1
            for q in range(lo, hi + 1):
                mq = q / 1000.0
                if envelope_code(b, P, cf, m, h, p, isa.mach_to_tas(mq, T), T, mq) == 0:
                    if best < 0 or abs(mq - mach) < abs(best / 1000.0 - mach):
                        best = q
            if best > 0:
                return a, best / 1000.0
        a -= 1000.0
    return -1.0, -1.0


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def _lower(vert, K, k, level, cf):
    """Section k at ``level`` (1,000 ft) and every earlier section at most
    there; False when that is below the template's lowest altitude."""
    if level * 1000.0 < cf[ALT_LO_FT] - 1e-6:
        return False
    vert[v_alt(K, k)] = level
    for j in range(k):
        vert[v_alt(K, j)] = min(vert[v_alt(K, j)], level)
    return True


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def _cap(vert, g, hi):
    """Gene g at most ``hi`` (a Mach x1000 limit); True when that changed it."""
    if vert[g] > hi:
        vert[g] = hi
        return True
    return False


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def _towards(vert, g, goal, step):
    """Gene g ``step`` closer to ``goal`` (not past it); True when it moved."""
    if vert[g] == goal:
        return False
    vert[g] = max(vert[g] - step, goal) if vert[g] > goal else min(vert[g] + step, goal)
    return True


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def _section(b, P, w4, cf, vert, K, k, gm, res, lat, lon, tries):
    """Section k's altitude and the Mach gene gm (the section's, or the final
    Mach) replaced by the nearest valid pair at the violation's point. After
    ``SECTION_TRIES`` Mach-only corrections of the same section (the valid
    Machs at different points of a section near the envelope's edge can be
    disjoint), the section comes down one level: the loop always ends."""
    g = k if gm == v_mach(K, k) else K
    tries[g] += 1
    if tries[g] > SECTION_TRIES:
        tries[g] = 0
        return _lower(vert, K, k, vert[v_alt(K, k)] - 1, cf)
    alt_ft = vert[v_alt(K, k)] * 1000.0
    mach = vert[gm] / 1000.0
    m, t = res[R_FAIL_M], res[R_FAIL_T]
    floor_ft = vert[v_alt(K, k - 1)] * 1000.0 if k > 0 and gm == v_mach(K, k) else cf[ALT_LO_FT]
    a, q = nearest(b, P, w4, cf, m, lat, lon, t, alt_ft, mach, floor_ft)
    if a < 0 and floor_ft > cf[ALT_LO_FT]:
        a, q = nearest(b, P, w4, cf, m, lat, lon, t, floor_ft - 1000.0, mach, cf[ALT_LO_FT])
    if a < 0:
        return False
    qi = int(round(q * 1000.0))
    level = int(round(a / 1000.0))
    if level == vert[v_alt(K, k)] and qi == vert[gm]:
        # valid at the point by this check (the weather there is interpolated, not the ADM's): one level lower
        return _lower(vert, K, k, level - 1, cf)
    vert[gm] = qi
    return _lower(vert, K, k, level, cf)


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def correct(b, P, w4, cf, K, vert, res, cum, plat, plon, azd, aza, tries):
    """Correct ``vert`` in place for the violation recorded in ``res``; False
    when it is not an envelope violation or nothing is left to correct."""
    code = int(res[R_REASON])
    stage = int(res[R_STAGE])
    sec = int(res[R_SEC])
    lim = int(math.floor((cf[MMO] - MMO_MARGIN) * 1000.0 + 1e-6))
    if stage == ST_CLIMB:
        if code == WHY_SPEED_LIMIT and _cap(vert, V_CLIMB_MACH, min(lim, int(math.floor(cf[CLIMB_MACH_HI] * 1000.0
                                                                                         + 1e-6)))):
            return True
        if code == WHY_SPEED_LIMIT or code == WHY_CANNOT_CLIMB or code == WHY_LIFT_LIMIT or code == WHY_ABOVE_MAX_ALT:
            top = min(int(math.floor(res[R_FAIL_H] / FT / 1000.0 + 1e-6)), vert[v_alt(K, 0)] - 1)
            return _lower(vert, K, 0, top, cf)
        return False
    if stage == ST_OTHER:
        if code == WHY_TOC_LATE:
            return _lower(vert, K, 0, vert[v_alt(K, 0)] - 1, cf)
        if code == WHY_TOD_EARLY:
            return _lower(vert, K, K - 1, vert[v_alt(K, K - 1)] - 1, cf)
        return False
    if stage == ST_STEP:
        return code == WHY_CANNOT_CLIMB and _lower(vert, K, sec, vert[v_alt(K, sec)] - 1, cf)
    if stage == ST_SPEED:
        prev = vert[V_CLIMB_MACH] if sec == 0 else vert[v_mach(K, sec - 1)]
        return _towards(vert, v_mach(K, sec), prev, SPEED_STEP)
    if stage == ST_DESCENT:
        gd, gc = v_descent_mach(K), v_descent_cas(K)
        if code == WHY_SPEED_LIMIT:
            return _cap(vert, gd, min(lim, int(math.floor(cf[DESC_MACH_HI] * 1000.0 + 1e-6))))
        if code == WHY_CANNOT_DESCEND or code == WHY_LIFT_LIMIT:
            hi_cas = int(math.floor(cf[DESC_CAS_HI] + 1e-6))
            if vert[gc] < hi_cas:
                vert[gc] = min(vert[gc] + CAS_STEP, hi_cas)
                return True
            hi_m = min(lim, int(math.floor(cf[DESC_MACH_HI] * 1000.0 + 1e-6)))
            if vert[gd] < hi_m:
                vert[gd] = min(vert[gd] + 2 * SPEED_STEP, hi_m)
                return True
            return False
        if code == WHY_CANNOT_CLIMB:            # the TOD's acceleration to the descent Mach
            goal = max(vert[v_final_mach(K)], int(math.ceil(cf[DESC_MACH_LO] * 1000.0 - 1e-6)))
            return _towards(vert, gd, goal, SPEED_STEP)
        return False
    if stage == ST_FINAL and (code == WHY_CANNOT_CLIMB or code == WHY_CANNOT_DESCEND):     # the EOC's speed change
        return _towards(vert, v_final_mach(K), vert[v_mach(K, K - 1)], SPEED_STEP)
    if not (code == WHY_SPEED_LIMIT or code == WHY_CLIMB_MARGIN or code == WHY_UNSTABLE_SPEED
            or code == WHY_ABOVE_MAX_ALT or code == WHY_LIFT_LIMIT):
        return False            # a cruise failure that is not an envelope violation
    lat, lon, trk, kk, f = position(res[R_WHERE], cum, plat, plon, azd, aza)
    if stage == ST_FINAL:
        return _section(b, P, w4, cf, vert, K, K - 1, v_final_mach(K), res, lat, lon, tries)
    return _section(b, P, w4, cf, vert, K, sec, v_mach(K, sec), res, lat, lon, tries)


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def _correct_plan(b, P, w4, cf, ic, grid, offsets, vert, res, tries):
    L, cum, azd, aza, nid, plat, plon = path(offsets, grid.seg_len_m, grid.az_dep, grid.az_arr, grid.lat, grid.lon,
                                             grid.node_id, ic[IC_SIDE], ic[IC_NW])
    return correct(b, P, w4, cf, ic[IC_NCHANGE] + 1, vert, res, cum, plat, plon, azd, aza, tries)


@njit(cache=True, error_model='numpy', fastmath=FAST, inline='always')
def fly(b, P, w4, adm, grid, offsets, vert, cf, ic, cn, res, buf, dbuf, record, tries, sec0, st, keep):
    """Simulate one plan under the context's policy: as given (NCFP), or with
    the CFP's corrections written into ``vert`` (then ``res`` is the flight of
    the corrected plan). ``tries``: int64 scratch of at least K + 1 zeros.
    ``sec0``, ``st``, ``keep``: the first flight from section ``sec0`` on the
    states ``st`` of an earlier flight, and this flight's states into
    ``keep`` (:func:`flightopt.simulate.engine.run_from`; -1 and empty
    arrays: the whole plan); a corrected plan is flown again from the start."""
    none = np.empty((0, 4))
    first = sec0
    kept = keep
    for it in range(MAX_CORRECTIONS + 1):
        E.run_from(b, P, w4, adm, grid, offsets, vert, cf, ic, cn, res, buf, dbuf, record, first, st, kept)
        if cf[POLICY] < 0.5 or res[R_VALID] > 0.5 or it == MAX_CORRECTIONS:
            return
        if not _correct_plan(b, P, w4, cf, ic, grid, offsets, vert, res, tries):
            return
        first = -1 + 0 * first          # the corrected plan from the start (a typed int, not a literal)
        kept = none
