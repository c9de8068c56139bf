"""The accelerated flight simulation (METHOD.md section 5), as one kernel.

``run_from(...)`` flies one plan through the routing grid: climb forward from
WPT_init to the top of climb (TOC), cruise forward to the end of cruise (EOC),
then the top-of-descent (TOD) loop: estimate mass and time at WPT_final,
integrate the descent *backwards* from WPT_final to the cruise altitude (which
fixes the TOD), cruise forward from EOC to the TOD, and correct the estimate by
the mass and time differences at the TOD until they agree to 1 kg and 1 s.

The same Python source is compiled with numba (the fast path, ``run``) and
run as plain Python with ``NUMBA_DISABLE_JIT=1`` (the readable reference
path, see ``flightopt.simulate.simulate_reference``). The aircraft backend is chosen by
its id ``b`` (:mod:`flightopt.aircraft.kernels`), so one compiled, disk-cached
engine serves every backend.

Units: SI. Distances along the route are sea-level distances [m] from
WPT_init; the distance flown at altitude is (R + h) / R times longer.
Integration: one evaluation point per step (weather, speeds, forces, fuel
flow), rates multiplied by the step. Cruise steps end at every grid node and
are at most ``MAX_DS`` long, evaluated at their start point (ADM weather at a
node, 4D interpolation elsewhere); climbs and descents use altitude steps of
at most ``CLIMB_DH`` / ``DESC_DH`` evaluated at the step's middle altitude;
speed changes use TAS steps of ``DV_STEP``.

The simulator is split by concern: :mod:`~flightopt.simulate.layout` (array
layouts, failure reasons), :mod:`~flightopt.simulate.steps` (elementary
steps), :mod:`~flightopt.simulate.segments` (climb, cruise, speed change,
step climb, descent, CFP) and this module (a whole plan: ``run``, the
section openings and the TOD loop in ``finish``). The phases are public to
each other and to the routing-grid DP through these modules; this module
re-exports the layout constants for its callers.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from flightopt.objective import total_cost
from flightopt.plan import V_CLIMB_MACH, v_alt, v_descent_cas, v_descent_mach, v_final_mach, v_mach
from flightopt.simulate.layout import (
    CI,
    FUEL0,
    H_END,
    IC_EOC,
    IC_INIT_NODE,
    IC_NCHANGE,
    IC_NW,
    IC_SIDE,
    M0,
    MAX_ITER,
    R_EARLY,
    R_FUEL,
    R_H_TOC,
    R_ITER,
    R_M_TOC,
    R_MASS,
    R_NREC,
    R_REASON,
    R_S_EOC,
    R_S_TOC,
    R_S_TOD,
    R_T_EOC,
    R_T_TOC,
    R_T_TOD,
    R_TC,
    R_TIME,
    R_VALID,
    R_WHERE,
    R_STAGE,
    R_SEC,
    R_FAIL_M,
    R_FAIL_T,
    R_FAIL_H,
    SEC_FINISH,
    ST_CLIMB,
    ST_CRUISE,
    ST_DESCENT,
    ST_FINAL,
    ST_OTHER,
    ST_SPEED,
    ST_STEP,
    T0,
    TOD_DM,
    TOD_DT,
    WHY_FUEL,
    WHY_TOC_LATE,
    WHY_TOD_EARLY,
    WHY_TOD_NOT_CONVERGED,
)
from flightopt.simulate.segments import (
    climb_to_toc,
    cruise_from_cache,
    cruise_to,
    descent_back,
    level_index,
    speed_change,
    step_climb,
)
from flightopt.simulate.steps import (
    FAST,
    as_flag,
    as_int,
    path,
)
from flightopt.units import FT, KT_4DP


@njit(cache=True, inline='always', error_model='numpy', fastmath=FAST, _nrt=False)
def fail(res, code, stage, sec, s, m, t, h):
    """Record the first violation: reason ``code`` at distance s [m] in
    ``stage`` (ST_*) of section ``sec``, with the mass, time and altitude there."""
    res[R_REASON] = code
    res[R_WHERE] = s
    res[R_STAGE] = stage
    res[R_SEC] = sec
    res[R_FAIL_M] = m
    res[R_FAIL_T] = t
    res[R_FAIL_H] = h


@njit(cache=True, error_model='numpy', fastmath=FAST, inline='always')
def run_from(b, P, w4, adm, grid, offsets, vert, cf, ic, cn, res, buf, dbuf, record, sec0, st, keep):
    """Simulate one plan as given (the CFP, :mod:`flightopt.simulate.cfp`,
    corrects ``vert`` and calls this again), from the start (``sec0`` < 0) or
    from the start of cruise section ``sec0`` (``K``: from the finish).
    Writes the result vector ``res`` (an invalid plan: its first violation,
    :func:`fail`) and, if ``record``, trajectory rows into ``buf`` (``dbuf``
    is scratch for the descent). ``st`` (K + 2 rows, written by ``keep`` of
    an earlier flight of the same route) holds that flight's TOC (row 0:
    distance, time, altitude, mass) and its (mass, time, distance) at the
    start of each section and of the finish (rows 1 + k): a plan whose genes
    before section ``sec0`` (the climb and the first section's level
    included) are that flight's flies on from there to the same bits as from
    the start, because nothing before a section reads a later gene. ``keep``
    (K + 2 rows, or none): this flight's states, written as it reaches them
    (rows not reached: untouched). Not with ``record`` (the climb's rows)."""
    for q in range(res.size):
        res[q] = 0.0
    nocache = np.empty((0, 3))
    L, cum, azd, aza, nid, plat, plon = path(offsets, grid.seg_len_m, grid.az_dep, grid.az_arr, grid.lat, grid.lon, grid.node_id,
                                             ic[IC_SIDE], ic[IC_NW])
    K = ic[IC_NCHANGE] + 1
    climb_mach = vert[V_CLIMB_MACH] / 1000.0
    nrec = as_int(cf, 0)
    if sec0 < 0:
        m, t, s, h, nrec, code = climb_to_toc(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, vert, buf, as_int(cf, 0),
                                              record)
        first = 0
    else:
        s, t, h, m = st[0, 0], st[0, 1], st[0, 2], st[0, 3]
        code = 0
        first = sec0
    res[R_S_TOC] = s
    res[R_T_TOC] = t
    res[R_H_TOC] = h
    res[R_M_TOC] = m
    if keep.shape[0] > 0:
        keep[0, 0], keep[0, 1], keep[0, 2], keep[0, 3] = s, t, h, m
    if code:
        fail(res, code, ST_CLIMB, -1, s, m, t, h)
        return
    if s >= cum[ic[IC_INIT_NODE]]:
        fail(res, WHY_TOC_LATE, ST_OTHER, -1, s, m, t, h)
        return
    if first > 0:
        m, t, s = st[1 + first, 0], st[1 + first, 1], st[1 + first, 2]

    # ------------------------------------------------ cruise sections up to EOC
    cur_mach = climb_mach if first == 0 else vert[v_mach(K, first - 1)] / 1000.0
    cur_alt_ft = vert[v_alt(K, max(first - 1, 0))] * 1000.0
    level = as_int(cf, -1) if first == 0 else level_index(cf, ic, cur_alt_ft)      # a typed int, not a literal
    for sec in range(first, K):
        if keep.shape[0] > 0:
            keep[1 + sec, 0], keep[1 + sec, 1], keep[1 + sec, 2] = m, t, s
        alt_ft = vert[v_alt(K, sec)] * 1000.0
        mach = vert[v_mach(K, sec)] / 1000.0
        end_s = cum[ic[IC_EOC]] if sec == K - 1 else cum[cn[sec]]
        m1, t1, s1, nrec, code = speed_change(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s,
                                              cur_alt_ft * FT, cur_mach, mach, buf, nrec, record, as_flag(cf, False))
        if code:
            fail(res, code, ST_SPEED, sec, s, m, t, cur_alt_ft * FT)
            return
        m, t, s = m1, t1, s1
        if alt_ft > cur_alt_ft:
            m1, t1, s1, nrec, code = step_climb(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s,
                                                cur_alt_ft * FT, alt_ft * FT, mach, buf, nrec, record)
            if code:
                fail(res, code, ST_STEP, sec, s, m, t, cur_alt_ft * FT)
                return
            m, t, s = m1, t1, s1
        cur_mach = mach
        cur_alt_ft = alt_ft
        h = alt_ft * FT
        level = level_index(cf, ic, alt_ft)
        m1, t1, s1, nrec, code, gs_l, ff_l = cruise_to(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s,
                                                       end_s, h, mach, level, buf, nrec, record, as_int(cf, 2),
                                                       nocache)
        if code:
            fail(res, code, ST_CRUISE, sec, s1, m1, t1, h)
            return
        m, t, s = m1, t1, s1
    if keep.shape[0] > 0:
        keep[1 + K, 0], keep[1 + K, 1], keep[1 + K, 2] = m, t, s
    finish(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s, cur_alt_ft * FT, level, cur_mach,
            vert[v_final_mach(K)] / 1000.0, vert[v_descent_mach(K)] / 1000.0, vert[v_descent_cas(K)] * KT_4DP, res, buf, dbuf, nrec,
            record)


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def section_start(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s, cur_alt_ft, cur_mach, alt_ft,
                   mach, buf, nrec, record):
    """The manoeuvres that open a cruise section: the level speed change from
    ``cur_mach`` to ``mach``, then the step climb from ``cur_alt_ft`` to
    ``alt_ft`` (if higher). Returns (m, t, s, nrec, code)."""
    m, t, s, nrec, code = speed_change(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s,
                                        cur_alt_ft * FT, cur_mach, mach, buf, nrec, record,
                                        as_flag(cf, False))
    if code or alt_ft <= cur_alt_ft:
        return m, t, s, nrec, code
    return step_climb(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s, cur_alt_ft * FT,
                       alt_ft * FT, mach, buf, nrec, record)


@njit(cache=True, error_model="numpy", fastmath=FAST)
def finish(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s, h_c, level, cur_mach, final_mach,
            desc_mach, desc_cas, res, buf, dbuf, nrec, record):
    """From the end of the last section (state m, t, s at the EOC): the speed
    change to the final Mach, then the top-of-descent loop and the totals,
    written to ``res``. Everything here depends only on that state and the
    route from it on (the routing-grid DP finishes its labels with it).
    ``res[R_EARLY]`` = 1 marks a failure at or before the EOC point (the TOD
    before it, or the final cruise failing at its very start)."""
    m, t, s, nrec, code = speed_change(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s, h_c,
                                        cur_mach, final_mach, buf, nrec, record, as_flag(cf, False))
    if code:
        fail(res, code, ST_FINAL, SEC_FINISH, s, m, t, h_c)
        return
    s_total = cum[cum.size - 1]
    s_eoc, t_eoc, m_eoc = s, t, m
    res[R_S_EOC] = s_eoc
    res[R_T_EOC] = t_eoc

    # the final cruise is flown once from EOC to WPT_final, its step starts
    # cached: each iteration then costs one descent and one partial step
    cache = np.empty((cum.size * 4 + 8, 3))
    nocache = np.empty((0, 3))
    m_x, t_x, fail_s, nc, fcode, gs_l, ff_l = cruise_to(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m_eoc,
                                                      t_eoc, s_eoc, s_total, h_c, final_mach, level, buf,
                                                      as_int(cf, 0), as_flag(cf, False), as_int(cf, 2), cache)
    if fcode == 0:
        fail_s = np.inf
    elif nc == 0:
        fail(res, fcode, ST_FINAL, SEC_FINISH, s_eoc, m_eoc, t_eoc, h_c)
        res[R_EARLY] = 1.0
        return
    # first estimate at WPT_final: the state there had the cruise gone on, plus
    # the fuel a descent saves and the time it loses (empirical: for a descent
    # of (h_c - h_end) the cruise fuel and time of 18 and 9 times that
    # distance; a better first estimate only saves iterations). If the cruise
    # failed on the way: from its last step start at the average ground speed
    # and fuel flow since WPT_init (a function of that state alone).
    if fcode == 0:
        tau = (h_c - cf[H_END]) / max(gs_l, 50.0)
        t_f = t_x + 9.0 * tau
        m_f = m_x + 18.0 * ff_l * tau
    else:
        s_l = cache[nc - 1, 0]
        m_l = cache[nc - 1, 1]
        t_l = cache[nc - 1, 2]
        el = max(t_l - cf[T0], 1.0)
        t_f = t_l + (s_total - s_l) / max(s_l / el, 50.0)
        m_f = m_l - 0.6 * (cf[M0] - m_l) / el * (t_f - t_l)
    converged = False
    nd = 0
    it = 0
    s_tod = s_eoc
    t_tod = t_eoc
    for it in range(int(cf[MAX_ITER])):
        s_b, t_b, m_b, nd, code = descent_back(b, P, w4, adm, cf, cum, plat, plon, azd,
                                                aza, nid, s_total, t_f, m_f, h_c, final_mach, desc_mach, desc_cas,
                                                dbuf, record)
        if code:
            fail(res, code, ST_DESCENT, SEC_FINISH, s_b, m_b, t_b, h_c)
            return
        if s_b < s_eoc:
            fail(res, WHY_TOD_EARLY, ST_OTHER, SEC_FINISH, s_b, m_b, t_b, h_c)
            res[R_EARLY] = 1.0
            return
        m_c, t_c, code = cruise_from_cache(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, cache, nc, fail_s,
                                            h_c, final_mach, level, s_b, buf, nocache)
        if code:
            k = max(nc - 1, 0)          # the final cruise's last step start before the failure
            fail(res, fcode if code < 0 else code, ST_FINAL, SEC_FINISH, fail_s if code < 0 else s_b, cache[k, 1],
                 cache[k, 2], h_c)
            return
        dm = m_c - m_b
        dtt = t_c - t_b
        s_tod = s_b
        t_tod = t_c
        if abs(dm) <= cf[TOD_DM] and abs(dtt) <= cf[TOD_DT]:
            converged = True
            break
        m_f += dm
        t_f += dtt
    res[R_ITER] = it + 1
    if not converged:
        fail(res, WHY_TOD_NOT_CONVERGED, ST_OTHER, SEC_FINISH, s_tod, m_f, t_f, h_c)
        return
    if record:
        m_c, t_c, s_c, nrec, code, gs_l, ff_l = cruise_to(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m_eoc,
                                                        t_eoc, s_eoc, s_tod, h_c, final_mach, level, buf, nrec,
                                                        record, as_int(cf, 0), nocache)
        for q in range(nd - 1, -1, -1):
            if nrec < buf.shape[0]:
                for c in range(buf.shape[1]):       # one by one: no shape check (and its error message) to compile
                    buf[nrec, c] = dbuf[q, c]
                nrec += 1
    res[R_S_TOD] = s_tod
    res[R_T_TOD] = t_tod
    fuel = cf[M0] - m_f
    res[R_FUEL] = fuel
    res[R_TIME] = t_f - cf[T0]
    res[R_MASS] = m_f
    res[R_TC] = total_cost(fuel, t_f - cf[T0], cf[CI])
    res[R_NREC] = nrec
    res[R_WHERE] = s_total
    if fuel > cf[FUEL0]:
        fail(res, WHY_FUEL, ST_OTHER, SEC_FINISH, s_total, m_f, t_f, cf[H_END])
        return
    res[R_VALID] = 1.0
