"""The simulator's segments (METHOD.md section 5), compiled with numba: the
climb to the TOC, level cruise at constant Mach (with the per-step envelope
check and a cache of its evaluations for the TOD loop), the level speed
change, the step climb and the backward descent from WPT_final (the CFP's
corrections: :mod:`flightopt.simulate.cfp`). Each returns the state at its
end and a failure code (:class:`flightopt.simulate.layout.Reason`).

Internal API of :mod:`flightopt.simulate.engine` and :mod:`flightopt.optimize.dp`.
"""

from __future__ import annotations

import math

from numba import njit

from flightopt import atmosphere as isa
from flightopt.aircraft import kernels as ak
from flightopt.aircraft.base import MARGIN_LOAD_FACTOR
from flightopt.plan import V_CLIMB_CAS, V_CLIMB_MACH, v_alt
from flightopt.simulate.layout import (
    ACCEL_ROC,
    CAS0,
    CAS_END,
    CLIMB_DH,
    DECEL_ROD,
    DESC_DH,
    DV_STEP,
    H0,
    H_END,
    IC_NLEVELS,
    LEVEL0_FT,
    M0,
    MAX_DS,
    PH_ACCEL,
    PH_CLIMB,
    PH_CRUISE,
    PH_DECEL,
    PH_DESCENT,
    PH_STEP,
    STEP_ROC,
    T0,
    WHY_CANNOT_CLIMB,
    WHY_CANNOT_DESCEND,
    WHY_CROSSWIND,
    WHY_OUTSIDE_FORECAST,
)
from flightopt.simulate.steps import (
    FAST,
    FPM,
    R_EARTH,
    G,
    advance,
    as_flag,
    as_int,
    ground_speed,
    lift_code,
    limits_code,
    margin_code_at,
    position,
    record_row,
    schedule,
    speed_step,
    stability_code,
    step_end,
    weather_at,
)
from flightopt.units import FT, KT_4DP


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def level_index(cf, ic, alt_ft):
    """Index of a cruise altitude among the ADM's levels (-1: not one of them)."""
    level = int(round((alt_ft - cf[LEVEL0_FT]) / 1000.0))
    if level < 0 or level >= ic[IC_NLEVELS]:
        return -1
    return level


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def climb_to_toc(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, vert, buf, nrec, record):
    """Climb from WPT_init (10,000 ft, 250 kt): accelerating at a fixed rate to
    the climb CAS, constant CAS to the crossover altitude, constant Mach to the
    initial cruise altitude (the TOC). Returns (m, t, s, h, nrec, code)."""
    kt = KT_4DP
    climb_cas = vert[V_CLIMB_CAS] * kt
    climb_mach = vert[V_CLIMB_MACH] / 1000.0
    h_toc = vert[v_alt(0, 0)] * 1000.0 * FT
    m = cf[M0]
    t = cf[T0]
    s = 0.0
    h = cf[H0]
    p = isa.pressure_s(h)
    T, U, V, lat, lon, trk = weather_at(w4, adm, s, h, p, t, cum, plat, plon, azd, aza, nid, -1)
    if T != T:
        return m, t, s, h, nrec, WHY_OUTSIDE_FORECAST
    cas = cf[CAS0]
    roc = cf[ACCEL_ROC]
    # accelerating climb at a fixed rate, CAS steps of at most DV_STEP; forces at
    # each step's middle (CAS and altitude, the latter predicted from the step's
    # duration: twice on the first step, then from the previous step)
    n_acc = max(math.ceil((climb_cas - cas) / cf[DV_STEP] - 1e-9), 0)
    dcas = (climb_cas - cas) / max(n_acc, 1)
    dt = -1.0
    for i in range(n_acc):
        dt, tas, tas_a, hm, T, lat, lon, gs, ff, code = speed_step(
            b, P, w4, adm, cum, plat, plon, azd, aza, nid, m, t, s, h, cas, dcas, roc, dt, True)
        if code:
            return m, t, s, h, nrec, code
        if record:
            nrec = record_row(buf, nrec, t, s, lat, lon, h, cas, tas_a, isa.tas_to_mach(tas_a, T), gs, m, ff, PH_CLIMB)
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
            T, U, V, lat, lon, trk = weather_at(w4, adm, s, hm, p, t, cum, plat, plon, azd, aza, nid, -1)
            if T != T:
                return m, t, s, h, nrec, WHY_OUTSIDE_FORECAST
            tas, mach, dvdh = schedule(mode, climb_cas, climb_mach, h, dh, p, T)
            code = limits_code(cf, hm, p, mach)         # every step: speed and altitude limits, lift limit
            if code == 0:
                code = lift_code(b, P, m, p, mach)
            if code:
                return m, t, s, h, nrec, code
            F = ak.thrust(b, P, 0, hm, p, tas, T)
            D = ak.drag(b, P, m, hm, p, tas, T, 1.0)
            rate = (F - D) * tas / (m * G * (1.0 + tas * dvdh / G))
            if rate < 100.0 * FPM:
                return m, t, s, h, nrec, WHY_CANNOT_CLIMB
            dt = dh / rate
            gs = ground_speed(tas, trk, U, V)
            if gs <= 0.0:
                return m, t, s, h, nrec, WHY_CROSSWIND
            ff = ak.fuel_flow(b, P, F, hm, p, tas, T)
            if record:
                nrec = record_row(buf, nrec, t, s, lat, lon, h, isa.tas_to_cas(tas, p, T), tas, mach, gs, m, ff, PH_CLIMB)
            s += gs * dt * R_EARTH / (R_EARTH + hm)
            m -= ff * dt
            t += dt
            h += dh
    return m, t, s, h, nrec, 0


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def cruise_to(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s, end_s, h, mach, level,
            buf, nrec, record, check, cache):
    """Level flight at constant Mach from s to end_s; steps end at waypoints
    (and split legs longer than MAX_DS), integrated by :func:`advance`. Every
    step starts with a fresh evaluation at its actual state (weather, drag at
    load factors 1 and 1.2, fuel flow, ground speed), so the flight from a
    waypoint on depends only on the time and mass there. When the start's
    flight condition is the previous step's end's (the same temperature and
    TAS: a forecast of one time), the terms of drag, fuel flow and thrust that
    do not depend on mass are taken from that evaluation
    (aircraft.kernels.condition: the same bits, fewer powers and roots).

    Envelope (``check``: 0 none, 1 the checks at every step start, 2 also the
    section-start checks): the speed and altitude limits are constant along a
    level, constant-Mach section (Mach, pressure and so CAS are) and are
    checked once; speed stability (above the minimum-drag speed) and the climb
    margin, which depend on the mass and, through the temperature (thrust,
    Reynolds number), on the air met, at the start of every step.

    ``cache`` (rows s, m, t; or a 0-row array): the state at the start of every
    step is stored there, for :func:`cruise_from_cache`; the row count is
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
    c = ak.no_condition(h, p)                    # the flight condition evaluated last (none yet)
    while True:
        T, U, V, lat, lon, trk = weather_at(w4, adm, s, h, p, t, cum, plat, plon, azd, aza, nid, level)
        if T != T:
            return m, t, s, nc if cache.shape[0] > 0 else nrec, 9, gs1, ff1
        tas = isa.mach_to_tas(mach, T)
        if not (T == c[3] and tas == c[2]):
            # the previous step's end evaluated another condition (a forecast of several times: another time)
            c = ak.condition(b, P, h, p, tas, T)
        d1, d12 = ak.drag_pair_at(b, P, c, m, MARGIN_LOAD_FACTOR * m)
        if check >= 1:
            code = stability_code(b, P, m, h, p, tas, T, mach, d1)
            if code == 0:
                code = lift_code(b, P, m, p, mach)
            if code:
                return m, t, s, nc if cache.shape[0] > 0 else nrec, code, gs1, ff1
        ff = ak.fuel_flow_at(b, P, c, d1)
        gs = ground_speed(tas, trk, U, V)
        if gs <= 0.0:
            return m, t, s, nc if cache.shape[0] > 0 else nrec, 8, gs1, ff1
        if check >= 1:
            code = margin_code_at(b, P, c, m, tas, d12)
            if code:
                return m, t, s, nc if cache.shape[0] > 0 else nrec, code, gs1, ff1
        if nc < cache.shape[0]:
            cache[nc, 0] = s
            cache[nc, 1] = m
            cache[nc, 2] = t
            nc += 1
        if record:
            nrec = record_row(buf, nrec, t, s, lat, lon, h, isa.mach_to_cas(mach, p), tas, mach, gs, m, ff, PH_CRUISE)
        s1 = step_end(cum, s, end_s, cf[MAX_DS])
        m, t, ff1, gs1, code, c = advance(b, P, w4, adm, cum, plat, plon, azd, aza, nid, m, t, s, ff, gs, s1, h, p,
                                           mach, level, c)
        if code:
            return m, t, s1, nc if cache.shape[0] > 0 else nrec, code, gs1, ff1
        s = s1
        if s >= end_s - 1e-3:
            break
    return m, t, s, nc if cache.shape[0] > 0 else nrec, 0, gs1, ff1


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def cruise_from_cache(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, cache, nc, fail_s, h, mach, level,
                       end_s, buf, nocache):
    """The state a :func:`cruise_to` from the cache's first row to end_s would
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
    m, t, s, n, code, gs, ff = cruise_to(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, cache[k, 1],
                                       cache[k, 2], cache[k, 0], end_s, h, mach, level, buf, as_int(cf, 0),
                                       as_flag(cf, False), as_int(cf, 0), nocache)
    return m, t, code


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def speed_change(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s, h, mach0, mach1, buf, nrec,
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
    T, U, V, lat, lon, trk = weather_at(w4, adm, s, h, p, t, cum, plat, plon, azd, aza, nid, -1)
    if T != T:
        return m, t, s, nrec, WHY_OUTSIDE_FORECAST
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
            return m, t, s, nrec, WHY_CROSSWIND
        if record and nrec < buf.shape[0]:
            lat, lon, trk_, k, f = position(s, cum, plat, plon, azd, aza)
            nrec = record_row(buf, nrec, t, s, lat, lon, h, isa.tas_to_cas(v, p, T), v, isa.tas_to_mach(v, T), gs, m, ff,
                        PH_ACCEL if up else PH_DECEL)
        s += sign * gs * dt * R_EARTH / (R_EARTH + h)
        m -= sign * ff * dt
        t += sign * dt
        v = v + dv
    return m, t, s, nrec, 0


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def step_climb(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s, h0, h1, mach, buf,
                nrec, record):
    """Step climb at constant Mach and a fixed rate (MCMB thrust available)."""
    h = h0
    roc = cf[STEP_ROC]
    while h < h1 - 1e-6:
        dh = min(cf[CLIMB_DH], h1 - h)
        hm = h + 0.5 * dh
        p = isa.pressure_s(hm)
        T, U, V, lat, lon, trk = weather_at(w4, adm, s, hm, p, t, cum, plat, plon, azd, aza, nid, -1)
        if T != T:
            return m, t, s, nrec, WHY_OUTSIDE_FORECAST
        tas = isa.mach_to_tas(mach, T)
        dvdh = tas / (2.0 * T) * (isa.temperature_isa_s(h + dh) - isa.temperature_isa_s(h)) / dh
        D = ak.drag(b, P, m, hm, p, tas, T, 1.0)
        F = D + m * G * roc / tas * (1.0 + tas * dvdh / G)
        if F > ak.thrust(b, P, 0, hm, p, tas, T):
            return m, t, s, nrec, WHY_CANNOT_CLIMB
        ff = ak.fuel_flow(b, P, F, hm, p, tas, T)
        dt = dh / roc
        gs = ground_speed(tas, trk, U, V)
        if gs <= 0.0:
            return m, t, s, nrec, WHY_CROSSWIND
        if record:
            nrec = record_row(buf, nrec, t, s, lat, lon, h, isa.tas_to_cas(tas, p, T), tas, mach, gs, m, ff, PH_STEP)
        s += gs * dt * R_EARTH / (R_EARTH + hm)
        m -= ff * dt
        t += dt
        h += dh
    return m, t, s, nrec, 0


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def descent_back(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, s, t, m, h_c,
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
        dt, tas, tas_a, hm, T, lat, lon, gs, ff, code = speed_step(
            b, P, w4, adm, cum, plat, plon, azd, aza, nid, m, t, s, h, cas, dcas, rod, dt, False)
        if code:
            return s, t, m, nd, code
        if record and nd < dbuf.shape[0]:
            nd = record_row(dbuf, nd, t, s, lat, lon, h, cas, tas_a, isa.tas_to_mach(tas_a, T), gs, m, ff, PH_DESCENT)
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
            T, U, V, lat, lon, trk = weather_at(w4, adm, s, hm, p, t, cum, plat, plon, azd, aza, nid, -1)
            if T != T:
                return s, t, m, nd, WHY_OUTSIDE_FORECAST
            tas, mach, dvdh = schedule(mode, desc_cas, desc_mach, h, dh, p, T)
            code = limits_code(cf, hm, p, mach)         # every step: speed and altitude limits, lift limit
            if code == 0:
                code = lift_code(b, P, m, p, mach)
            if code:
                return s, t, m, nd, code
            F = ak.thrust(b, P, 2, hm, p, tas, T)
            D = ak.drag(b, P, m, hm, p, tas, T, 1.0)
            rate = (F - D) * tas / (m * G * (1.0 + tas * dvdh / G))    # forward dh/dt, < 0
            if rate > -100.0 * FPM:
                return s, t, m, nd, WHY_CANNOT_DESCEND
            dt = dh / -rate
            gs = ground_speed(tas, trk, U, V)
            if gs <= 0.0:
                return s, t, m, nd, WHY_CROSSWIND
            ff = ak.idle_fuel_flow(b, P, hm, p, tas, T)
            if record and nd < dbuf.shape[0]:
                nd = record_row(dbuf, nd, t, s, lat, lon, h, isa.tas_to_cas(tas, p, T), tas, mach, gs, m, ff, PH_DESCENT)
            s -= gs * dt * R_EARTH / (R_EARTH + hm)
            m += ff * dt
            t -= dt
            h += dh
    # level speed change at the TOD (forward: final cruise Mach -> descent Mach), integrated backwards
    m, t, s, nd, code = speed_change(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s, h_c, final_mach,
                                      desc_mach, dbuf, nd, record, as_flag(cf, True))
    if code:
        return s, t, m, nd, code
    if record and nd < dbuf.shape[0]:           # the TOD itself: where the descent (or its speed change) starts
        p = isa.pressure_s(h_c)
        T, U, V, lat, lon, trk = weather_at(w4, adm, s, h_c, p, t, cum, plat, plon, azd, aza, nid, -1)
        tas = isa.mach_to_tas(final_mach, T)
        up = desc_mach > final_mach
        if up:
            ff = ak.fuel_flow(b, P, ak.thrust(b, P, 1, h_c, p, tas, T), h_c, p, tas, T)
        else:
            ff = ak.idle_fuel_flow(b, P, h_c, p, tas, T)
        ph = PH_DESCENT if abs(desc_mach - final_mach) < 1e-9 else (PH_ACCEL if up else PH_DECEL)
        nd = record_row(dbuf, nd, t, s, lat, lon, h_c, isa.mach_to_cas(final_mach, p), tas, final_mach,
                  ground_speed(tas, trk, U, V), m, ff, ph)
    return s, t, m, nd, 0
