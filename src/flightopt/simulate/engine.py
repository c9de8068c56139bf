"""The accelerated flight simulation (METHOD.md section 5), as one kernel.

``run(...)`` flies one plan through the routing grid: climb forward from
WPT_init to the top of climb (TOC), cruise forward to the end of cruise (EOC),
then the top-of-descent (TOD) loop: estimate mass and time at WPT_final,
integrate the descent *backwards* from WPT_final to the cruise altitude (which
fixes the TOD), cruise forward from EOC to the TOD, and correct the estimate by
the mass and time differences at the TOD until they agree to 1 kg and 1 s.

The same Python source is compiled with numba (the fast path, ``run``) and
run as plain Python (the readable reference path, see
``flightopt.simulate.simulate_reference``). The aircraft backend is chosen by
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
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from flightopt import atmosphere as isa
from flightopt.aircraft import kernels as ak
from flightopt.weather.adm import adm_point
from flightopt.weather.interp import cell, interp_point

G = 9.80665
# LLVM fast-math flags for the engine: reassociation and friends, but NOT
# 'nnan'/'ninf' (NaN marks a point outside the forecast; +-inf bounds a
# single-time forecast's time range)
FAST = {"nsz", "arcp", "contract", "afn", "reassoc"}
R_EARTH = 3440.1 * 1852.0
FPM = 0.3048 / 60.0

# float configuration vector
(M0, FUEL0, T0, H0, CAS0, H_END, CAS_END, CI, STEP_ROC, CLIMB_DH, DESC_DH, MAX_DS, ACCEL_ROC, DECEL_ROD, VMO,
 MMO, MAX_ALT, LEVEL0_FT, DV_STEP, TOD_DM, TOD_DT, MAX_ITER, POLICY, MACH_LO, MACH_HI, N_CF) = range(26)
# integer configuration vector
(IC_N, IC_SIDE, IC_NW, IC_INIT_NODE, IC_EOC, IC_NCHANGE, IC_NLEVELS, N_IC) = range(8)
# result vector
(R_VALID, R_REASON, R_FUEL, R_TIME, R_TC, R_MASS, R_S_TOC, R_T_TOC, R_S_EOC, R_T_EOC, R_S_TOD, R_T_TOD, R_ITER,
 R_H_TOC, R_WHERE, R_NREC, R_M_TOC, R_EARLY, N_RESULT) = range(19)
# trajectory columns
(C_T, C_S, C_LAT, C_LON, C_H, C_CAS, C_TAS, C_MACH, C_GS, C_MASS, C_FF, C_PHASE, N_COLS) = range(13)
PH_CLIMB, PH_CRUISE, PH_STEP, PH_ACCEL, PH_DECEL, PH_DESCENT = range(6)
PHASES = ("climb", "cruise", "step_climb", "accel", "decel", "descent")

REASONS = {
    0: "valid",
    1: "speed above MMO - 0.01 or VMO - 10 kt",
    2: "no 300 ft/min climb margin at MCRZ thrust, load factor 1.2 (above the ceiling)",
    3: "cannot climb or accelerate as planned with MCMB thrust",
    4: "needs more fuel than on board",
    5: "top of climb beyond the initial-cruise node",
    6: "top of descent before the end of cruise",
    7: "top-of-descent mass/time iteration did not converge",
    8: "cross-wind exceeds the true airspeed",
    9: "point outside the forecast coverage",
    10: "cannot descend or decelerate at idle as planned",
    11: "speed below the minimum-drag speed (unstable)",
    12: "above the maximum operating altitude",
}


# ---------------------------------------------------------------- compile once
@njit(cache=True, inline='always', error_model='numpy')
def _int(a, x):
    """``x`` as a plain int64 rather than a literal: numba compiles a function
    once per literal argument value, and the engine's phases are called with
    constants from several places (and from the routing-grid DP)."""
    return x + 0 * a.size


@njit(cache=True, inline='always', error_model='numpy')
def _flag(a, x):
    """``x`` as a plain boolean rather than a literal (see :func:`_int`)."""
    return x or a.size < 0


# ---------------------------------------------------------------- geometry
@njit(cache=True, error_model='numpy', fastmath=FAST)
def path(offsets, seg_len, az_dep, az_arr, glat, glon, node_id, side, nw):
    """Sea-level segment lengths, cumulative distance, track directions at the
    start and end of each segment (unit complex numbers cos + i sin of the
    azimuth), node ids and positions of a lateral plan."""
    n = offsets.size - 1
    L = np.empty(n)
    cum = np.zeros(n + 1)
    azd = np.empty(n, dtype=np.complex128)
    aza = np.empty(n, dtype=np.complex128)
    nid = np.empty(n + 1, dtype=np.int64)
    plat = np.empty(n + 1)
    plon = np.empty(n + 1)
    for k in range(n + 1):
        j = offsets[k] + side
        nid[k] = node_id[k, j]
        plat[k] = glat[k, j]
        plon[k] = glon[k, j]
        if k < n:
            s = offsets[k + 1] - offsets[k] + nw
            L[k] = seg_len[k, j, s]
            a = math.radians(az_dep[k, j, s])
            azd[k] = complex(math.cos(a), math.sin(a))
            a = math.radians(az_arr[k, j, s])
            aza[k] = complex(math.cos(a), math.sin(a))
            cum[k + 1] = cum[k] + L[k]
    return L, cum, azd, aza, nid, plat, plon


@njit(cache=True, inline='always', error_model='numpy', fastmath=FAST)
def position(s, cum, plat, plon, azd, aza):
    """(lat, lon, track direction, segment index, fraction) at distance s; the
    direction (cos + i sin of the azimuth) is interpolated between the
    segment's start and end directions and normalised."""
    k = cell(cum, s)
    f = (s - cum[k]) / (cum[k + 1] - cum[k])
    f = min(max(f, 0.0), 1.0)
    d = azd[k] + f * (aza[k] - azd[k])
    return (plat[k] + f * (plat[k + 1] - plat[k]), plon[k] + f * (plon[k + 1] - plon[k]),
            d / abs(d), k, f)


@njit(cache=True, inline='always', error_model='numpy', fastmath=FAST)
def ground_speed(tas, track, u, v):
    """Ground speed [m/s] from the wind triangle (``track``: cos + i sin of the
    track azimuth); -1 when the cross-wind exceeds TAS."""
    c = track.real
    sn = track.imag
    wx = u * c - v * sn
    wa = u * sn + v * c
    if wx * wx >= tas * tas:
        return -1.0
    return wa + math.sqrt(tas * tas - wx * wx)


@njit(cache=True, inline='always', error_model='numpy', fastmath=FAST)
def _wx(w4, adm, s, h, p, t, cum, plat, plon, azd, aza, nid, level):
    """Temperature, wind and track at (s, h, t): ADM at a grid node on a cruise
    level, 4D interpolation elsewhere. At the path's last node the track is the
    arriving one."""
    k = cell(cum, s)
    if level >= 0:
        if abs(s - cum[k]) < 1e-3:                      # at a grid node on a cruise level: ADM
            T, U, V = adm_point(adm[0], adm[1], adm[2], adm[3], nid[k], level, t)
            return T, U, V, plat[k], plon[k], azd[k]
        if abs(s - cum[k + 1]) < 1e-3:                  # the path's last node
            T, U, V = adm_point(adm[0], adm[1], adm[2], adm[3], nid[k + 1], level, t)
            return T, U, V, plat[k + 1], plon[k + 1], aza[k]
    lat, lon, trk, k, f = position(s, cum, plat, plon, azd, aza)
    T, U, V = interp_point(w4[0], w4[1], w4[2], w4[3], w4[4], lat, lon, p, t)
    return T, U, V, lat, lon, trk


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def _rec(buf, n, t, s, lat, lon, h, cas, tas, mach, gs, m, ff, ph):
    if n >= buf.shape[0]:
        return n
    buf[n, C_T] = t
    buf[n, C_S] = s
    buf[n, C_LAT] = lat
    buf[n, C_LON] = lon
    buf[n, C_H] = h
    buf[n, C_CAS] = cas
    buf[n, C_TAS] = tas
    buf[n, C_MACH] = mach
    buf[n, C_GS] = gs
    buf[n, C_MASS] = m
    buf[n, C_FF] = ff
    buf[n, C_PHASE] = ph
    return n + 1


@njit(cache=True, inline='always', error_model='numpy', fastmath=FAST)
def _schedule(mode, cas, mach, h, dh, p, T):
    """TAS, Mach and dTAS/dh over an altitude step [h, h + dh] of a [CAS, Mach]
    schedule: mode 0 constant CAS, mode 1 constant Mach (the temperature
    follows the ISA lapse across the step)."""
    dT = isa.temperature_isa_s(h + dh) - isa.temperature_isa_s(h)
    if mode == 0:
        tas = isa.cas_to_tas(cas, p, T)
        dvdh = (isa.cas_to_tas(cas, isa.pressure_s(h + dh), T + 0.5 * dT)
                - isa.cas_to_tas(cas, isa.pressure_s(h), T - 0.5 * dT)) / dh
        return tas, isa.tas_to_mach(tas, T), dvdh
    tas = isa.mach_to_tas(mach, T)
    return tas, mach, tas / (2.0 * T) * dT / dh


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def limits_code(cf, h, p, mach):
    """Speed and altitude limits: Mach <= MMO - 0.01, CAS <= VMO - 10 kt (CAS of
    a Mach depends on pressure only), altitude <= the maximum."""
    if mach > cf[MMO] - 0.01 + 1e-9 or isa.mach_to_cas(mach, p) > cf[VMO] - 10.0 * 0.514444 + 1e-6:
        return 1
    if h > cf[MAX_ALT] + 1e-6:
        return 12
    return 0


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def margin_code(b, P, m, h, p, tas, T, d12=-1.0):
    """The 300 ft/min climb margin with MCRZ thrust at load factor 1.2 (``d12``:
    the drag at load factor 1.2 if already known)."""
    if d12 < 0.0:
        d12 = ak.drag(b, P, m, h, p, tas, T, 1.2)
    if (ak.thrust(b, P, 1, h, p, tas, T) - d12) * tas / (m * G) < 300.0 * FPM:
        return 2
    return 0


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def stability_code(b, P, m, h, p, tas, T, mach, d1):
    """Speed stability: drag must not fall when Mach drops by 0.005 (above the
    minimum-drag speed); ``d1`` = the drag at ``tas``."""
    if ak.drag(b, P, m, h, p, tas * (mach - 0.005) / mach, T, 1.0) > d1:
        return 11
    return 0


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def envelope_code(b, P, cf, m, h, p, tas, T, mach, d1=-1.0):
    """0 if (m, h, Mach) at (p, T) is inside the envelope, else a reason code
    (``d1``: the drag at load factor 1 if already known)."""
    code = limits_code(cf, h, p, mach)
    if code:
        return code
    code = margin_code(b, P, m, h, p, tas, T)
    if code:
        return code
    if d1 < 0.0:
        d1 = ak.drag(b, P, m, h, p, tas, T, 1.0)
    return stability_code(b, P, m, h, p, tas, T, mach, d1)


@njit(cache=True, inline='always', error_model='numpy', fastmath=FAST)
def _speed_step(b, P, w4, adm, cum, plat, plon, azd, aza, nid, m, t, s, h, cas, dcas, rate, dt, climb):
    """One CAS step [cas, cas + dcas] of the accelerating climb (``climb``: MCMB
    thrust, climbing at ``rate``) or, integrated backwards, of the decelerating
    descent (idle thrust, descending at ``rate``): the altitude grows by
    ``rate`` x dt in both. Forces at the step's middle CAS and altitude, the
    altitude predicted from the step's duration: from ``dt`` (the previous
    step's), or from a first evaluation when ``dt`` < 0. Returns the step's
    duration and its middle-point evaluation, and a code."""
    code = 0
    tas = tas_a = hm = p = T = U = V = lat = lon = F = 0.0
    trk = azd[0]
    for rep in range(2 if dt < 0.0 else 1):
        dh_step = rate * max(dt, 0.0)
        hm = h + 0.5 * dh_step
        he = h + dh_step
        p = isa.pressure_s(hm)
        T, U, V, lat, lon, trk = _wx(w4, adm, s, hm, p, t, cum, plat, plon, azd, aza, nid, -1)
        if T != T:
            return dt, tas, tas_a, hm, T, lat, lon, 0.0, 0.0, 9
        t_isa_m = isa.temperature_isa_s(hm)
        tas_a = isa.cas_to_tas(cas, isa.pressure_s(h), T + isa.temperature_isa_s(h) - t_isa_m)
        tas_b = isa.cas_to_tas(cas + dcas, isa.pressure_s(he), T + isa.temperature_isa_s(he) - t_isa_m)
        tas = isa.cas_to_tas(cas + 0.5 * dcas, p, T)
        F = ak.thrust(b, P, 0 if climb else 2, hm, p, tas, T)
        D = ak.drag(b, P, m, hm, p, tas, T, 1.0)
        if climb:
            acc = (F - D - m * G * rate / tas) / m
            if acc <= 1e-3:
                return dt, tas, tas_a, hm, T, lat, lon, 0.0, 0.0, 3
        else:
            acc = -(F - D + m * G * rate / tas) / m       # minus the forward dV/dt, must be > 0
            if acc <= 1e-3:
                return dt, tas, tas_a, hm, T, lat, lon, 0.0, 0.0, 10
        dt = (tas_b - tas_a) / acc
    gs = ground_speed(tas, trk, U, V)
    if gs <= 0.0:
        return dt, tas, tas_a, hm, T, lat, lon, gs, 0.0, 8
    ff = ak.fuel_flow(b, P, F, hm, p, tas, T) if climb else ak.idle_fuel_flow(b, P, hm, p, tas, T)
    return dt, tas, tas_a, hm, T, lat, lon, gs, ff, code


# ---------------------------------------------------------------- the kernel
@njit(cache=True, error_model='numpy', fastmath=FAST, inline='always')
def run(b, P, w4, adm, grid, offsets, vert, cf, ic, cn, res, buf, dbuf, record):
    """Simulate one plan. ``vert`` (encode() row, int) may be corrected in place
    under the CFP policy. Writes the result vector ``res`` and, if ``record``,
    trajectory rows into ``buf`` (``dbuf`` is scratch for the descent)."""
    for q in range(res.size):
        res[q] = 0.0
    nocache = np.empty((0, 3))
    L, cum, azd, aza, nid, plat, plon = path(offsets, grid[2], grid[3], grid[4], grid[0], grid[1], grid[5],
                                             ic[IC_SIDE], ic[IC_NW])
    K = ic[IC_NCHANGE] + 1
    climb_mach = vert[1] / 1000.0
    m, t, s, h, nrec, code = _climb(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, vert, buf, _int(cf, 0), record)
    res[R_S_TOC] = s
    res[R_T_TOC] = t
    res[R_H_TOC] = h
    res[R_M_TOC] = m
    if code:
        res[R_REASON] = code
        return
    if s >= cum[ic[IC_INIT_NODE]]:
        res[R_REASON] = 5
        return

    # ------------------------------------------------ cruise sections up to EOC
    cur_mach = climb_mach
    cur_alt_ft = vert[2] * 1000.0
    level = -1
    for sec in range(K):
        alt_ft = vert[2 + sec] * 1000.0
        mach = vert[2 + K + sec] / 1000.0
        end_s = cum[ic[IC_EOC]] if sec == K - 1 else cum[cn[sec]]
        m, t, s, nrec, code = _section_start(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s,
                                             cur_alt_ft, cur_mach, alt_ft, mach, buf, nrec, record)
        if code:
            res[R_REASON] = code
            return
        cur_mach = mach
        cur_alt_ft = alt_ft
        h = alt_ft * 0.3048
        level = level_index(cf, ic, alt_ft)
        # CFP: correct the section's level/speed at its start
        if cf[POLICY] > 0.5 and s < end_s:
            p = isa.pressure_s(h)
            T, U, V, lat, lon, trk = _wx(w4, adm, s, h, p, t, cum, plat, plon, azd, aza, nid, level)
            code = envelope_code(b, P, cf, m, h, p, isa.mach_to_tas(mach, T), T, mach)
            if code:
                floor_ft = vert[2 + sec - 1] * 1000.0 if sec > 0 else cf[LEVEL0_FT]
                best_alt, best_mach = _cfp(b, P, w4, cf, m, lat, lon, t, alt_ft, mach, floor_ft)
                if best_alt < 0:
                    res[R_REASON] = code
                    res[R_WHERE] = s
                    return
                mach = best_mach
                vert[2 + K + sec] = int(round(mach * 1000.0))
                if best_alt != alt_ft:
                    vert[2 + sec] = int(round(best_alt / 1000.0))
                    alt_ft = best_alt
                    h = alt_ft * 0.3048
                    cur_alt_ft = alt_ft
                    level = level_index(cf, ic, alt_ft)
                cur_mach = mach
        m, t, s, nrec, code, gs_l, ff_l = _cruise(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s,
                                                  end_s, h, mach, level, buf, nrec, record, _int(cf, 2),
                                                  nocache)
        if code:
            res[R_REASON] = code
            res[R_WHERE] = s
            return
    _finish(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s, cur_alt_ft * 0.3048, level, cur_mach,
            vert[2 + 2 * K] / 1000.0, vert[3 + 2 * K] / 1000.0, vert[4 + 2 * K] * 0.514444, res, buf, dbuf, nrec,
            record)


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def level_index(cf, ic, alt_ft):
    """Index of a cruise altitude among the ADM's levels (-1: not one of them)."""
    level = int(round((alt_ft - cf[LEVEL0_FT]) / 1000.0))
    if level < 0 or level >= ic[IC_NLEVELS]:
        return -1
    return level


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def _climb(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, vert, buf, nrec, record):
    """Climb from WPT_init (10,000 ft, 250 kt): accelerating at a fixed rate to
    the climb CAS, constant CAS to the crossover altitude, constant Mach to the
    initial cruise altitude (the TOC). Returns (m, t, s, h, nrec, code)."""
    kt = 0.514444
    climb_cas = vert[0] * kt
    climb_mach = vert[1] / 1000.0
    h_toc = vert[2] * 1000.0 * 0.3048
    m = cf[M0]
    t = cf[T0]
    s = 0.0
    h = cf[H0]
    p = isa.pressure_s(h)
    T, U, V, lat, lon, trk = _wx(w4, adm, s, h, p, t, cum, plat, plon, azd, aza, nid, -1)
    if T != T:
        return m, t, s, h, nrec, 9
    cas = cf[CAS0]
    roc = cf[ACCEL_ROC]
    # accelerating climb at a fixed rate, CAS steps of at most DV_STEP; forces at
    # each step's middle (CAS and altitude, the latter predicted from the step's
    # duration: twice on the first step, then from the previous step)
    n_acc = max(math.ceil((climb_cas - cas) / cf[DV_STEP] - 1e-9), 0)
    dcas = (climb_cas - cas) / max(n_acc, 1)
    dt = -1.0
    for i in range(n_acc):
        dt, tas, tas_a, hm, T, lat, lon, gs, ff, code = _speed_step(
            b, P, w4, adm, cum, plat, plon, azd, aza, nid, m, t, s, h, cas, dcas, roc, dt, True)
        if code:
            return m, t, s, h, nrec, code
        if record:
            nrec = _rec(buf, nrec, t, s, lat, lon, h, cas, tas_a, isa.tas_to_mach(tas_a, T), gs, m, ff, PH_CLIMB)
        s += gs * dt * R_EARTH / (R_EARTH + hm)
        m -= ff * dt
        t += dt
        h += roc * dt
        cas += dcas
        if h >= h_toc:
            break
    h_x = min(isa.crossover_altitude_s(climb_cas, climb_mach), h_toc)
    for mode in range(2):                   # 0: constant CAS to the crossover, 1: constant Mach to TOC
        top = h_x if mode == 0 else h_toc
        while h < top - 1e-6:
            dh = min(cf[CLIMB_DH], top - h)
            hm = h + 0.5 * dh
            p = isa.pressure_s(hm)
            T, U, V, lat, lon, trk = _wx(w4, adm, s, hm, p, t, cum, plat, plon, azd, aza, nid, -1)
            if T != T:
                return m, t, s, h, nrec, 9
            tas, mach, dvdh = _schedule(mode, climb_cas, climb_mach, h, dh, p, T)
            if mach > cf[MMO] - 0.01 + 1e-9:
                return m, t, s, h, nrec, 1
            F = ak.thrust(b, P, 0, hm, p, tas, T)
            D = ak.drag(b, P, m, hm, p, tas, T, 1.0)
            rate = (F - D) * tas / (m * G * (1.0 + tas * dvdh / G))
            if rate < 100.0 * FPM:
                return m, t, s, h, nrec, 3
            dt = dh / rate
            gs = ground_speed(tas, trk, U, V)
            if gs <= 0.0:
                return m, t, s, h, nrec, 8
            ff = ak.fuel_flow(b, P, F, hm, p, tas, T)
            if record:
                nrec = _rec(buf, nrec, t, s, lat, lon, h, isa.tas_to_cas(tas, p, T), tas, mach, gs, m, ff, PH_CLIMB)
            s += gs * dt * R_EARTH / (R_EARTH + hm)
            m -= ff * dt
            t += dt
            h += dh
    return m, t, s, h, nrec, 0


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def _section_start(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s, cur_alt_ft, cur_mach, alt_ft,
                   mach, buf, nrec, record):
    """The manoeuvres that open a cruise section: the level speed change from
    ``cur_mach`` to ``mach``, then the step climb from ``cur_alt_ft`` to
    ``alt_ft`` (if higher). Returns (m, t, s, nrec, code)."""
    m, t, s, nrec, code = _speed_change(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s,
                                        cur_alt_ft * 0.3048, cur_mach, mach, buf, nrec, record,
                                        _flag(cf, False))
    if code or alt_ft <= cur_alt_ft:
        return m, t, s, nrec, code
    return _step_climb(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s, cur_alt_ft * 0.3048,
                       alt_ft * 0.3048, mach, buf, nrec, record)


@njit(cache=True, error_model="numpy", fastmath=FAST)
def _finish(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s, h_c, level, cur_mach, final_mach,
            desc_mach, desc_cas, res, buf, dbuf, nrec, record):
    """From the end of the last section (state m, t, s at the EOC): the speed
    change to the final Mach, then the top-of-descent loop and the totals,
    written to ``res``. Everything here depends only on that state and the
    route from it on (the routing-grid DP finishes its labels with it).
    ``res[R_EARLY]`` = 1 marks a failure at or before the EOC point (the TOD
    before it, or the final cruise failing at its very start)."""
    m, t, s, nrec, code = _speed_change(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s, h_c,
                                        cur_mach, final_mach, buf, nrec, record, _flag(cf, False))
    if code:
        res[R_REASON] = code
        res[R_WHERE] = s
        return
    s_total = cum[cum.size - 1]
    s_eoc, t_eoc, m_eoc = s, t, m
    res[R_S_EOC] = s_eoc
    res[R_T_EOC] = t_eoc

    # the final cruise is flown once from EOC to WPT_final, its step starts
    # cached: each iteration then costs one descent and one partial step
    cache = np.empty((cum.size * 4 + 8, 3))
    nocache = np.empty((0, 3))
    m_x, t_x, fail_s, nc, fcode, gs_l, ff_l = _cruise(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m_eoc,
                                                      t_eoc, s_eoc, s_total, h_c, final_mach, level, buf,
                                                      _int(cf, 0), _flag(cf, False), _int(cf, 2), cache)
    if fcode == 0:
        fail_s = np.inf
    elif nc == 0:
        res[R_REASON] = fcode
        res[R_WHERE] = s_eoc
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
        s_b, t_b, m_b, nd, code = _descent_back(b, P, w4, adm, cf, cum, plat, plon, azd,
                                                aza, nid, s_total, t_f, m_f, h_c, final_mach, desc_mach, desc_cas,
                                                dbuf, record)
        if code:
            res[R_REASON] = code
            res[R_WHERE] = s_b
            return
        if s_b < s_eoc:
            res[R_REASON] = 6
            res[R_WHERE] = s_b
            res[R_EARLY] = 1.0
            return
        m_c, t_c, code = _cruise_from_cache(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, cache, nc, fail_s,
                                            h_c, final_mach, level, s_b, buf, nocache)
        if code:
            res[R_REASON] = fcode if code < 0 else code
            res[R_WHERE] = fail_s if code < 0 else s_b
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
        res[R_REASON] = 7
        res[R_WHERE] = s_tod
        return
    if record:
        m_c, t_c, s_c, nrec, code, gs_l, ff_l = _cruise(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m_eoc,
                                                        t_eoc, s_eoc, s_tod, h_c, final_mach, level, buf, nrec,
                                                        record, _int(cf, 0), nocache)
        for q in range(nd - 1, -1, -1):
            if nrec < buf.shape[0]:
                buf[nrec, :] = dbuf[q, :]
                nrec += 1
    res[R_S_TOD] = s_tod
    res[R_T_TOD] = t_tod
    fuel = cf[M0] - m_f
    res[R_FUEL] = fuel
    res[R_TIME] = t_f - cf[T0]
    res[R_MASS] = m_f
    res[R_TC] = fuel + cf[CI] * (t_f - cf[T0]) / 60.0
    res[R_NREC] = nrec
    res[R_WHERE] = s_total
    if fuel > cf[FUEL0]:
        res[R_REASON] = 4
        return
    res[R_VALID] = 1.0


@njit(cache=True, inline='always', error_model='numpy', fastmath=FAST)
def _step_end(cum, s, end_s, max_ds):
    """End of the cruise step starting at s: the next waypoint, or the next of
    equal sub-steps of a leg longer than ``max_ds``; never beyond end_s."""
    k = cell(cum, s)
    if cum[k + 1] <= s + 1e-3 and k + 2 < cum.size:
        k += 1
    a = cum[k]
    leg = cum[k + 1] - a
    nxt = cum[k + 1]
    n = math.ceil(leg / max_ds - 1e-9)
    if n > 1:
        d = leg / n
        q = math.floor((s - a) / d + 1e-9) + 1.0
        nxt = a + q * d
        if nxt <= s + 1e-3:
            nxt = a + (q + 1.0) * d
        nxt = min(nxt, cum[k + 1])
    return min(nxt, end_s)


@njit(cache=True, inline='always', error_model='numpy', fastmath=FAST)
def _advance(b, P, w4, adm, cum, plat, plon, azd, aza, nid, m, t, s, ff, gs, s1, h, p, mach, level):
    """One level constant-Mach step from s (fuel flow ``ff`` and ground speed
    ``gs`` evaluated there) to s1, trapezoidal in time and fuel: predict the
    mass and time at s1, evaluate weather, drag, fuel flow and ground speed
    there, then average the rates. Returns the state at s1, the end point's
    fuel flow and ground speed (at the predicted mass; the next step evaluates
    its start afresh) and a code."""
    dsa = (s1 - s) * (R_EARTH + h) / R_EARTH
    dt0 = dsa / gs
    m_p = m - ff * dt0
    T, U, V, lat, lon, trk = _wx(w4, adm, s1, h, p, t + dt0, cum, plat, plon, azd, aza, nid, level)
    if T != T:
        return m, t, ff, gs, 9
    tas = isa.mach_to_tas(mach, T)
    ff1 = ak.fuel_flow(b, P, ak.drag(b, P, m_p, h, p, tas, T, 1.0), h, p, tas, T)
    k = cell(cum, s)
    gs1 = ground_speed(tas, trk, U, V)
    gs_end = gs1
    if abs(s1 - cum[k + 1]) < 1e-3:              # s1 is a waypoint: arrive on this leg's track
        gs_end = ground_speed(tas, aza[k], U, V)
    if gs_end <= 0.0:
        return m, t, ff, gs, 8
    dt = 0.5 * dsa * (1.0 / gs + 1.0 / gs_end)
    return m - 0.5 * (ff + ff1) * dt, t + dt, ff1, gs1, 0


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def _cruise(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s, end_s, h, mach, level,
            buf, nrec, record, check, cache):
    """Level flight at constant Mach from s to end_s; steps end at waypoints
    (and split legs longer than MAX_DS), integrated by :func:`_advance`. Every
    step starts with a fresh evaluation at its actual state (weather, drag at
    load factors 1 and 1.2, fuel flow, ground speed), so the flight from a
    waypoint on depends only on the time and mass there.

    Envelope (``check``: 0 none, 1 the climb margin at every step start, 2 also
    the section-start checks): the speed and altitude limits are constant along
    a level, constant-Mach section and are checked once; speed stability is
    checked at the section's first point (the minimum-drag Mach only falls as
    the mass falls); the climb margin, which depends on the temperature met,
    at the start of every step.

    ``cache`` (rows s, m, t; or a 0-row array): the state at the start of every
    step is stored there, for :func:`_cruise_from_cache`; the row count is
    returned in place of ``nrec``. Returns (m, t, s, nrec, code, gs, ff), the
    last two at the last step's end."""
    p = isa.pressure_s(h)
    gs1 = 200.0
    ff1 = 0.0
    if s >= end_s - 1e-3:
        return m, t, s, nrec, 0, gs1, ff1
    if check >= 2:
        code = limits_code(cf, h, p, mach)
        if code:
            return m, t, s, nrec, code, gs1, ff1
    nc = 0
    first = check >= 2
    while True:
        T, U, V, lat, lon, trk = _wx(w4, adm, s, h, p, t, cum, plat, plon, azd, aza, nid, level)
        if T != T:
            return m, t, s, nc if cache.shape[0] > 0 else nrec, 9, gs1, ff1
        tas = isa.mach_to_tas(mach, T)
        d1, d12 = ak.drag_pair(b, P, m, 1.2 * m, h, p, tas, T)
        if first:
            first = False
            code = stability_code(b, P, m, h, p, tas, T, mach, d1)
            if code:
                return m, t, s, nc if cache.shape[0] > 0 else nrec, code, gs1, ff1
        ff = ak.fuel_flow(b, P, d1, h, p, tas, T)
        gs = ground_speed(tas, trk, U, V)
        if gs <= 0.0:
            return m, t, s, nc if cache.shape[0] > 0 else nrec, 8, gs1, ff1
        if check >= 1:
            code = margin_code(b, P, m, h, p, tas, T, d12)
            if code:
                return m, t, s, nc if cache.shape[0] > 0 else nrec, code, gs1, ff1
        if nc < cache.shape[0]:
            cache[nc, 0] = s
            cache[nc, 1] = m
            cache[nc, 2] = t
            nc += 1
        if record:
            nrec = _rec(buf, nrec, t, s, lat, lon, h, isa.mach_to_cas(mach, p), tas, mach, gs, m, ff, PH_CRUISE)
        s1 = _step_end(cum, s, end_s, cf[MAX_DS])
        m, t, ff1, gs1, code = _advance(b, P, w4, adm, cum, plat, plon, azd, aza, nid, m, t, s, ff, gs, s1, h, p,
                                        mach, level)
        if code:
            return m, t, s1, nc if cache.shape[0] > 0 else nrec, code, gs1, ff1
        s = s1
        if s >= end_s - 1e-3:
            break
    return m, t, s, nc if cache.shape[0] > 0 else nrec, 0, gs1, ff1


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def _cruise_from_cache(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, cache, nc, fail_s, h, mach, level,
                       end_s, buf, nocache):
    """The state a :func:`_cruise` from the cache's first row to end_s would
    reach, from the stored step starts: the last stored step start before
    end_s, then one step to end_s. ``fail_s``: where the stored run stopped
    with an error (its step-start checks, or the evaluation at a step's end);
    the error applies when the cruise to end_s would meet it."""
    if end_s <= cache[0, 0] + 1e-3:
        return cache[0, 1], cache[0, 2], 0
    k = 0
    while k + 1 < nc and cache[k + 1, 0] < end_s - 1e-3:
        k += 1
    if fail_s < end_s - 1e-3 and k + 1 >= nc:
        return cache[k, 1], cache[k, 2], -1
    if k + 1 < nc and cache[k + 1, 0] <= end_s + 1e-3:
        return cache[k + 1, 1], cache[k + 1, 2], 0
    m, t, s, n, code, gs, ff = _cruise(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, cache[k, 1],
                                       cache[k, 2], cache[k, 0], end_s, h, mach, level, buf, _int(cf, 0),
                                       _flag(cf, False), _int(cf, 0), nocache)
    return m, t, code


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def _speed_change(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s, h, mach0, mach1, buf, nrec,
                  record, backward=False):
    """Level acceleration (MCRZ) or deceleration (idle) from mach0 to mach1.

    Forward: the state (m, t, s) is at the start of the manoeuvre. Backward
    (the descent pass): the state is at its end and is integrated back in time
    to its start; the physics is the same forward manoeuvre. The weather is
    taken at the point where the integration starts (the manoeuvre lasts a
    minute or two); TAS steps of at most DV_STEP, forces and fuel flow at each
    step's middle speed."""
    if abs(mach1 - mach0) < 1e-9:
        return m, t, s, nrec, 0
    p = isa.pressure_s(h)
    T, U, V, lat, lon, trk = _wx(w4, adm, s, h, p, t, cum, plat, plon, azd, aza, nid, -1)
    if T != T:
        return m, t, s, nrec, 9
    v0 = isa.mach_to_tas(mach0, T)
    v1 = isa.mach_to_tas(mach1, T)
    up = v1 > v0                      # the forward manoeuvre accelerates
    v = v1 if backward else v0
    goal = v0 if backward else v1
    sign = -1.0 if backward else 1.0
    n = max(math.ceil(abs(v1 - v0) / cf[DV_STEP] - 1e-9), 1)
    dv = (goal - v) / n
    for q in range(n):
        vm = v + 0.5 * dv
        D = ak.drag(b, P, m, h, p, vm, T, 1.0)
        if up:
            F = ak.thrust(b, P, 1, h, p, vm, T)
            ff = ak.fuel_flow(b, P, F, h, p, vm, T)
        else:
            F = ak.thrust(b, P, 2, h, p, vm, T)
            ff = ak.idle_fuel_flow(b, P, h, p, vm, T)
        acc = (F - D) / m
        if (up and acc <= 1e-4) or (not up and acc >= -1e-4):
            return m, t, s, nrec, 3 if up else 10
        dt = abs(dv) / abs(acc)
        gs = ground_speed(vm, trk, U, V)
        if gs <= 0.0:
            return m, t, s, nrec, 8
        if record and nrec < buf.shape[0]:
            lat, lon, trk_, k, f = position(s, cum, plat, plon, azd, aza)
            nrec = _rec(buf, nrec, t, s, lat, lon, h, isa.tas_to_cas(v, p, T), v, isa.tas_to_mach(v, T), gs, m, ff,
                        PH_ACCEL if up else PH_DECEL)
        s += sign * gs * dt * R_EARTH / (R_EARTH + h)
        m -= sign * ff * dt
        t += sign * dt
        v = v + dv
    return m, t, s, nrec, 0


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def _step_climb(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s, h0, h1, mach, buf,
                nrec, record):
    """Step climb at constant Mach and a fixed rate (MCMB thrust available)."""
    h = h0
    roc = cf[STEP_ROC]
    while h < h1 - 1e-6:
        dh = min(cf[CLIMB_DH], h1 - h)
        hm = h + 0.5 * dh
        p = isa.pressure_s(hm)
        T, U, V, lat, lon, trk = _wx(w4, adm, s, hm, p, t, cum, plat, plon, azd, aza, nid, -1)
        if T != T:
            return m, t, s, nrec, 9
        tas = isa.mach_to_tas(mach, T)
        dvdh = tas / (2.0 * T) * (isa.temperature_isa_s(h + dh) - isa.temperature_isa_s(h)) / dh
        D = ak.drag(b, P, m, hm, p, tas, T, 1.0)
        F = D + m * G * roc / tas * (1.0 + tas * dvdh / G)
        if F > ak.thrust(b, P, 0, hm, p, tas, T):
            return m, t, s, nrec, 3
        ff = ak.fuel_flow(b, P, F, hm, p, tas, T)
        dt = dh / roc
        gs = ground_speed(tas, trk, U, V)
        if gs <= 0.0:
            return m, t, s, nrec, 8
        if record:
            nrec = _rec(buf, nrec, t, s, lat, lon, h, isa.tas_to_cas(tas, p, T), tas, mach, gs, m, ff, PH_STEP)
        s += gs * dt * R_EARTH / (R_EARTH + hm)
        m -= ff * dt
        t += dt
        h += dh
    return m, t, s, nrec, 0


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def _descent_back(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, s, t, m, h_c,
                  final_mach, desc_mach, desc_cas, dbuf, record):
    """Integrate the descent backwards from WPT_final (s, t, m at 10,000 ft /
    250 kt) up to the TOD at cruise altitude h_c and the final cruise Mach.
    Returns the TOD's distance, time and mass (and descent rows, reversed)."""
    nd = 0
    h = cf[H_END]
    cas = cf[CAS_END]
    rod = cf[DECEL_ROD]
    # decelerating descent at a fixed rate (backwards: the speed grows back to
    # the descent CAS), CAS steps as in the accelerating climb
    n_dec = max(math.ceil((desc_cas - cas) / cf[DV_STEP] - 1e-9), 0)
    dcas = (desc_cas - cas) / max(n_dec, 1)
    dt = -1.0
    for i in range(n_dec):
        dt, tas, tas_a, hm, T, lat, lon, gs, ff, code = _speed_step(
            b, P, w4, adm, cum, plat, plon, azd, aza, nid, m, t, s, h, cas, dcas, rod, dt, False)
        if code:
            return s, t, m, nd, code
        if record and nd < dbuf.shape[0]:
            nd = _rec(dbuf, nd, t, s, lat, lon, h, cas, tas_a, isa.tas_to_mach(tas_a, T), gs, m, ff, PH_DESCENT)
        s -= gs * dt * R_EARTH / (R_EARTH + hm)
        m += ff * dt
        t -= dt
        h += rod * dt
        cas += dcas
        if h >= h_c:
            break
    h_x = min(isa.crossover_altitude_s(desc_cas, desc_mach), h_c)
    for mode in range(2):             # 0: constant CAS up to the crossover, 1: constant Mach up to cruise
        top = h_x if mode == 0 else h_c
        while h < top - 1e-6:
            dh = min(cf[DESC_DH], top - h)
            hm = h + 0.5 * dh
            p = isa.pressure_s(hm)
            T, U, V, lat, lon, trk = _wx(w4, adm, s, hm, p, t, cum, plat, plon, azd, aza, nid, -1)
            if T != T:
                return s, t, m, nd, 9
            tas, mach, dvdh = _schedule(mode, desc_cas, desc_mach, h, dh, p, T)
            if mach > cf[MMO] - 0.01 + 1e-9:
                return s, t, m, nd, 1
            F = ak.thrust(b, P, 2, hm, p, tas, T)
            D = ak.drag(b, P, m, hm, p, tas, T, 1.0)
            rate = (F - D) * tas / (m * G * (1.0 + tas * dvdh / G))    # forward dh/dt, < 0
            if rate > -100.0 * FPM:
                return s, t, m, nd, 10
            dt = dh / -rate
            gs = ground_speed(tas, trk, U, V)
            if gs <= 0.0:
                return s, t, m, nd, 8
            ff = ak.idle_fuel_flow(b, P, hm, p, tas, T)
            if record and nd < dbuf.shape[0]:
                nd = _rec(dbuf, nd, t, s, lat, lon, h, isa.tas_to_cas(tas, p, T), tas, mach, gs, m, ff, PH_DESCENT)
            s -= gs * dt * R_EARTH / (R_EARTH + hm)
            m += ff * dt
            t -= dt
            h += dh
    # level speed change at the TOD (forward: final cruise Mach -> descent Mach), integrated backwards
    m, t, s, nd, code = _speed_change(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s, h_c, final_mach,
                                      desc_mach, dbuf, nd, record, _flag(cf, True))
    if code:
        return s, t, m, nd, code
    if record and nd < dbuf.shape[0]:           # the TOD itself: where the descent (or its speed change) starts
        p = isa.pressure_s(h_c)
        T, U, V, lat, lon, trk = _wx(w4, adm, s, h_c, p, t, cum, plat, plon, azd, aza, nid, -1)
        tas = isa.mach_to_tas(final_mach, T)
        up = desc_mach > final_mach
        if up:
            ff = ak.fuel_flow(b, P, ak.thrust(b, P, 1, h_c, p, tas, T), h_c, p, tas, T)
        else:
            ff = ak.idle_fuel_flow(b, P, h_c, p, tas, T)
        ph = PH_DESCENT if abs(desc_mach - final_mach) < 1e-9 else (PH_ACCEL if up else PH_DECEL)
        nd = _rec(dbuf, nd, t, s, lat, lon, h_c, isa.mach_to_cas(final_mach, p), tas, final_mach,
                  ground_speed(tas, trk, U, V), m, ff, ph)
    return s, t, m, nd, 0


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def _cfp(b, P, w4, cf, m, lat, lon, t, alt_ft, mach, floor_ft):
    """Nearest valid (altitude ft, Mach): the planned altitude if any Mach is
    valid there (closest Mach), else the highest valid altitude down to
    ``floor_ft`` with the valid Mach closest to the planned one."""
    a = alt_ft
    while a >= floor_ft - 1e-6:
        h = a * 0.3048
        p = isa.pressure_s(h)
        T, U, V = interp_point(w4[0], w4[1], w4[2], w4[3], w4[4], lat, lon, p, t)
        if T == T:
            best = -1.0
            n = int(round((cf[MACH_HI] - cf[MACH_LO]) * 1000.0))
            for q in range(n + 1):
                mq = cf[MACH_LO] + q / 1000.0
                if envelope_code(b, P, cf, m, h, p, isa.mach_to_tas(mq, T), T, mq) == 0:
                    if best < 0 or abs(mq - mach) < abs(best - mach):
                        best = mq
            if best > 0:
                return a, round(best * 1000.0) / 1000.0
        a -= 1000.0
    return -1.0, -1.0
