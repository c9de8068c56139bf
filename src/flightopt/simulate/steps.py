"""The simulator's elementary steps (METHOD.md section 5), compiled with
numba: the geometry of a lateral plan, the weather at a point (ADM at grid
nodes, 4D interpolation elsewhere), the wind triangle, the envelope checks,
one accelerating/decelerating CAS step, one level cruise step, and the
trajectory recorder. Units: SI; distances along the route are sea-level
distances [m] from WPT_init (the distance flown at altitude is (R + h) / R
times longer).

These functions are the internal API of :mod:`flightopt.simulate.segments`,
:mod:`flightopt.simulate.engine` and the routing-grid DP
(:mod:`flightopt.optimize.dp`); ``as_int`` / ``as_flag`` pass constants as
plain (non-literal) values so numba compiles each phase once.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from flightopt import atmosphere as isa
from flightopt.aircraft import kernels as ak
from flightopt.aircraft.base import CLIMB_MARGIN_FPM, MARGIN_LOAD_FACTOR, MMO_MARGIN, STABILITY_DMACH, VMO_MARGIN_KT
from flightopt.simulate.layout import (
    C_CAS,
    C_FF,
    C_GS,
    C_H,
    C_LAT,
    C_LON,
    C_MACH,
    C_MASS,
    C_PHASE,
    C_S,
    C_T,
    C_TAS,
    FAST,
    MAX_ALT,
    MMO,
    VMO,
    WHY_ABOVE_MAX_ALT,
    WHY_CANNOT_CLIMB,
    WHY_CANNOT_DESCEND,
    WHY_CLIMB_MARGIN,
    WHY_CROSSWIND,
    WHY_LIFT_LIMIT,
    WHY_OUTSIDE_FORECAST,
    WHY_SPEED_LIMIT,
    WHY_UNSTABLE_SPEED,
)
from flightopt.units import FPM, G0, KT_4DP, R_EARTH_MEAN
from flightopt.weather.adm import adm_point
from flightopt.weather.interp import cell, interp_point

G = G0
R_EARTH = R_EARTH_MEAN


@njit(cache=True, inline='always', error_model='numpy')
def as_int(a, x):
    """``x`` as a plain int64 rather than a literal: numba compiles a function
    once per literal argument value, and the engine's phases are called with
    constants from several places (and from the routing-grid DP)."""
    return x + 0 * a.size


@njit(cache=True, inline='always', error_model='numpy')
def as_flag(a, x):
    """``x`` as a plain boolean rather than a literal (see :func:`as_int`; a
    comparison, which numba does not fold as it folds ``True or ...``)."""
    return x == (a.size >= 0)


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


@njit(cache=True, error_model='numpy', fastmath=FAST)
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
def weather_at(w4, adm, s, h, p, t, cum, plat, plon, azd, aza, nid, level):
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


@njit(cache=True, inline='always', error_model='numpy', fastmath=FAST, _nrt=False)
def record_row(buf, n, t, s, lat, lon, h, cas, tas, mach, gs, m, ff, ph):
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
def schedule(mode, cas, mach, h, dh, p, T):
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
    if mach > cf[MMO] - MMO_MARGIN + 1e-9 or isa.mach_to_cas(mach, p) > cf[VMO] - VMO_MARGIN_KT * KT_4DP + 1e-6:
        return WHY_SPEED_LIMIT
    if h > cf[MAX_ALT] + 1e-6:
        return WHY_ABOVE_MAX_ALT
    return 0


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def lift_code(b, P, m, p, mach):
    """The backend's lift limit (buffet onset; only BADA 4 has one)."""
    if not ak.lift_ok(b, P, m, p, mach):
        return WHY_LIFT_LIMIT
    return 0


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def margin_code(b, P, m, h, p, tas, T, d12=-1.0):
    """The 300 ft/min climb margin with MCRZ thrust at load factor 1.2 (``d12``:
    the drag at load factor 1.2 if already known)."""
    if d12 < 0.0:
        d12 = ak.drag(b, P, m, h, p, tas, T, MARGIN_LOAD_FACTOR)
    return _margin(ak.thrust(b, P, 1, h, p, tas, T), d12, tas, m)


@njit(cache=True, inline='always', error_model='numpy', fastmath=FAST, _nrt=False)
def _margin(f_mcrz, d12, tas, m):
    if (f_mcrz - d12) * tas / (m * G) < CLIMB_MARGIN_FPM * FPM:
        return WHY_CLIMB_MARGIN
    return 0


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def margin_code_at(b, P, c, m, tas, d12):
    """:func:`margin_code` at the flight condition ``c`` (aircraft.kernels.condition) with the drag at load
    factor 1.2 known."""
    return _margin(ak.cruise_thrust_at(b, P, c), d12, tas, m)


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def stability_code(b, P, m, h, p, tas, T, mach, d1):
    """Speed stability: drag must not fall when Mach drops by 0.005 (above the
    minimum-drag speed); ``d1`` = the drag at ``tas``."""
    if ak.drag(b, P, m, h, p, tas * (mach - STABILITY_DMACH) / mach, T, 1.0) > d1:
        return WHY_UNSTABLE_SPEED
    return 0


@njit(cache=True, error_model='numpy', fastmath=FAST, _nrt=False)
def envelope_code(b, P, cf, m, h, p, tas, T, mach, d1=-1.0):
    """0 if (m, h, Mach) at (p, T) is inside the envelope, else a reason code
    (``d1``: the drag at load factor 1 if already known)."""
    code = limits_code(cf, h, p, mach)
    if code:
        return code
    code = lift_code(b, P, m, p, mach)
    if code:
        return code
    code = margin_code(b, P, m, h, p, tas, T, -1.0)     # the default given: one compiled version
    if code:
        return code
    if d1 < 0.0:
        d1 = ak.drag(b, P, m, h, p, tas, T, 1.0)
    return stability_code(b, P, m, h, p, tas, T, mach, d1)


@njit(cache=True, inline='always', error_model='numpy', fastmath=FAST)
def speed_step(b, P, w4, adm, cum, plat, plon, azd, aza, nid, m, t, s, h, cas, dcas, rate, dt, climb):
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
        T, U, V, lat, lon, trk = weather_at(w4, adm, s, hm, p, t, cum, plat, plon, azd, aza, nid, -1)
        if T != T:
            return dt, tas, tas_a, hm, T, lat, lon, 0.0, 0.0, WHY_OUTSIDE_FORECAST
        t_isa_m = isa.temperature_isa_s(hm)
        tas_a = isa.cas_to_tas(cas, isa.pressure_s(h), T + isa.temperature_isa_s(h) - t_isa_m)
        tas_b = isa.cas_to_tas(cas + dcas, isa.pressure_s(he), T + isa.temperature_isa_s(he) - t_isa_m)
        tas = isa.cas_to_tas(cas + 0.5 * dcas, p, T)
        F = ak.thrust(b, P, 0 if climb else 2, hm, p, tas, T)
        D = ak.drag(b, P, m, hm, p, tas, T, 1.0)
        if climb:
            acc = (F - D - m * G * rate / tas) / m
            if acc <= 1e-3:
                return dt, tas, tas_a, hm, T, lat, lon, 0.0, 0.0, WHY_CANNOT_CLIMB
        else:
            acc = -(F - D + m * G * rate / tas) / m       # minus the forward dV/dt, must be > 0
            if acc <= 1e-3:
                return dt, tas, tas_a, hm, T, lat, lon, 0.0, 0.0, WHY_CANNOT_DESCEND
        dt = (tas_b - tas_a) / acc
    gs = ground_speed(tas, trk, U, V)
    if gs <= 0.0:
        return dt, tas, tas_a, hm, T, lat, lon, gs, 0.0, WHY_CROSSWIND
    ff = ak.fuel_flow(b, P, F, hm, p, tas, T) if climb else ak.idle_fuel_flow(b, P, hm, p, tas, T)
    return dt, tas, tas_a, hm, T, lat, lon, gs, ff, code


@njit(cache=True, inline='always', error_model='numpy', fastmath=FAST)
def step_end(cum, s, end_s, max_ds):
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
def advance(b, P, w4, adm, cum, plat, plon, azd, aza, nid, m, t, s, ff, gs, s1, h, p, mach, level, c0):
    """One level constant-Mach step from s (fuel flow ``ff`` and ground speed
    ``gs`` evaluated there, at the flight condition ``c0``) to s1, trapezoidal
    in time and fuel: predict the mass and time at s1, evaluate weather, drag,
    fuel flow and ground speed there, then average the rates. Returns the
    state at s1, the end point's fuel flow and ground speed (at the predicted
    mass; the next step evaluates its start afresh), a code and the end
    point's flight condition (``c0`` when it was not reached)."""
    dsa = (s1 - s) * (R_EARTH + h) / R_EARTH
    dt0 = dsa / gs
    m_p = m - ff * dt0
    T, U, V, lat, lon, trk = weather_at(w4, adm, s1, h, p, t + dt0, cum, plat, plon, azd, aza, nid, level)
    if T != T:
        return m, t, ff, gs, WHY_OUTSIDE_FORECAST, c0
    tas = isa.mach_to_tas(mach, T)
    c1 = ak.condition(b, P, h, p, tas, T)
    ff1 = ak.fuel_flow_at(b, P, c1, ak.drag_at(b, P, c1, m_p, 1.0))
    k = cell(cum, s)
    gs1 = ground_speed(tas, trk, U, V)
    gs_end = gs1
    if abs(s1 - cum[k + 1]) < 1e-3:              # s1 is a waypoint: arrive on this leg's track
        gs_end = ground_speed(tas, aza[k], U, V)
    if gs_end <= 0.0:
        return m, t, ff, gs, WHY_CROSSWIND, c0
    dt = 0.5 * dsa * (1.0 / gs + 1.0 / gs_end)
    return m - 0.5 * (ff + ff1) * dt, t + dt, ff1, gs1, 0, c1
