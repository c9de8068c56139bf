"""Poll-Schumann (PS) aircraft performance, after pycontrails' ``ps_model``.

The equations (Poll & Schumann 2021-2022, as implemented in pycontrails,
Apache-2.0) are written here as array-agnostic functions: called from Python
they work on numpy arrays; called from numba-compiled code they work on
scalars. Type parameters come from pycontrails' own table
(``load_aircraft_engine_params``). Units SI; ``P`` is the float64 parameter
vector built by :func:`params`.

Ratings: MCMB = the maximum available thrust of pycontrails'
``ps_operational_limits.max_available_thrust_coefficient`` (its default 20 %
turbine-entry-temperature buffer, max continuous climb); MCRZ = ``MCRZ_FACTOR``
x MCMB (see docs/aircraft.md); IDLE = the thrust at which the PS fuel flow
equals PS's idle fuel flow ``fuel_flow_idle``.
"""

from __future__ import annotations

import numpy as np
from numba.extending import register_jitable

from flightopt._jit import all_, where
from flightopt.units import FT
from flightopt.units import G0 as G

KAPPA = 1.4
R_D = 287.05            # pycontrails' gas constant (its Mach and Reynolds numbers use it)
T_MSL = 288.15
P_SURFACE = 101325.0
Q_FUEL = 43.13e6        # J/kg, Jet A-1 (pycontrails JetA)
ENGINE_DETERIORATION = 0.025     # pycontrails' default engine deterioration factor
ETA_OVER_ETA_B_MIN = 0.5         # pycontrails' PSFlight default
MCRZ_FACTOR = 0.95

# parameter vector layout
_FIELDS = ("wing_surface_area", "winglets", "delta_2", "cos_sweep", "wing_aspect_ratio", "psi_0", "x_ref",
           "wing_constant", "j_1", "j_2", "j_3", "c_l_do", "ff_max_sls", "ff_idle_sls", "m_des", "c_t_des",
           "eta_1", "eta_2", "tr_ec", "m_ec", "tet_mcc", "max_mach_num", "p_i_max", "p_inf_co", "amass_mtow")
(S, WINGLETS, DELTA_2, COS_SWEEP, AR, PSI_0, X_REF, WING_CONSTANT, J_1, J_2, J_3, C_L_DO, FF_MAX_SLS,
 FF_IDLE_SLS, M_DES, C_T_DES, ETA_1, ETA_2, TR_EC, M_EC, TET_MCC, MAX_MACH, P_I_MAX, P_INF_CO, MTOW) = range(25)


def table():
    """pycontrails' PS parameter table {ICAO type: PSAircraftEngineParams} and synonyms
    (read from the library; :func:`flightopt.aircraft.snapshot.ps_table` is the fast path)."""
    from pycontrails.models.ps_model.ps_aircraft_params import load_aircraft_engine_params
    from pycontrails.models.ps_model.ps_model import get_aircraft_synonym_dict_ps

    return load_aircraft_engine_params(), get_aircraft_synonym_dict_ps()


def params(atyp) -> np.ndarray:
    """Parameter vector of a ``PSAircraftEngineParams``."""
    return np.array([float(getattr(atyp, f)) for f in _FIELDS], dtype=np.float64)


def version() -> str:
    from importlib.metadata import version as v

    return f"pycontrails {v('pycontrails')}"


# ---------------------------------------------------------------- aerodynamics
@register_jitable(_nrt=False)
def mach_of(tas, temp):
    return tas / np.sqrt(KAPPA * R_D * temp)


@register_jitable(_nrt=False)
def lift_coefficient(P, mass, p, mach, n):
    """Lift coefficient for lift = n m g (level flight; climb angle small)."""
    return n * mass * G / (0.5 * KAPPA * p * mach * mach * P[S])


@register_jitable(_nrt=False)
def _profile_drag(P, p, temp, mach):
    """Zero-lift drag coefficient and the induced-drag factor 1 / (pi AR e)."""
    mu = 1.458e-6 * temp ** 1.5 / (110.4 + temp)
    rn = np.sqrt(P[S]) * mach * (p / mu) * np.sqrt(KAPPA / (R_D * temp))
    c_d0 = 0.0269 / rn ** 0.14 * P[PSI_0]
    k_1 = 0.8 * (1.0 - 0.53 * P[COS_SWEEP]) * c_d0
    e_ls = (1.075 if P[WINGLETS] > 0.5 else 1.0) / (1.0 + 0.03 + P[DELTA_2] + k_1 * np.pi * P[AR])
    return c_d0, 1.0 / (np.pi * P[AR] * e_ls)


@register_jitable(_nrt=False)
def _lift_dependent(P, c_l, mach, k_i):
    """Induced and wave drag coefficients at lift coefficient c_l."""
    m_cc = P[WING_CONSTANT] - 0.10 * (c_l / P[COS_SWEEP] ** 2)
    x = mach * P[COS_SWEEP] / m_cc
    dx_j2 = np.maximum(x - P[J_2], 0.0)
    dx_ref = np.maximum(x - P[X_REF], 0.0)
    c_dw = P[COS_SWEEP] ** 3 * P[J_1] * dx_j2 * dx_j2 + P[J_3] * (dx_ref * dx_ref) ** 2
    return c_l * c_l * k_i + c_dw


@register_jitable(_nrt=False)
def drag_coefficient(P, c_l, p, temp, mach):
    c_d0, k_i = _profile_drag(P, p, temp, mach)
    return c_d0 + _lift_dependent(P, c_l, mach, k_i)


@register_jitable(_nrt=False)
def drag(P, mass, h, p, tas, temp, n):
    """Clean drag [N] at mass [kg], pressure altitude h [m] (pressure p [Pa]),
    TAS [m/s], temperature [K] and load factor n."""
    mach = mach_of(tas, temp)
    c_l = lift_coefficient(P, mass, p, mach, n)
    return drag_coefficient(P, c_l, p, temp, mach) * 0.5 * KAPPA * p * mach * mach * P[S]


@register_jitable(_nrt=False)
def drag_pair(P, w1, w2, h, p, tas, temp):
    """Drag [N] for two lifts w1 g and w2 g (w = load factor x mass [kg]) at
    one flight condition; the Mach- and Reynolds-number parts computed once."""
    mach = mach_of(tas, temp)
    q_s = 0.5 * KAPPA * p * mach * mach * P[S]
    c_d0, k_i = _profile_drag(P, p, temp, mach)
    return ((c_d0 + _lift_dependent(P, w1 * G / q_s, mach, k_i)) * q_s,
            (c_d0 + _lift_dependent(P, w2 * G / q_s, mach, k_i)) * q_s)


# ---------------------------------------------------------------- one flight condition, several masses
# A level step's end point and the next step's start are the same flight condition (pressure, TAS, temperature)
# when the forecast has one time: the terms of drag, fuel flow and thrust that do not depend on mass or thrust
# (Reynolds number, efficiency at the Mach, the flow limits) are computed once for both. The same expressions in the
# same order as drag / drag_pair / fuel_flow / thrust, so the same bits (tests/test_aircraft.py).
@register_jitable(_nrt=False)
def condition(P, h, p, tas, temp):
    """(h, p, tas, temp, mach, q_s, c_d0, k_i, ct_eta_b, ct_available, eta_b,
    sqrt(kappa R T), idle flow, maximum flow) at one flight condition."""
    mach = mach_of(tas, temp)
    c_d0, k_i = _profile_drag(P, p, temp, mach)
    ct_eta_b = _ct_eta_b(P, mach)
    denom = np.maximum((temp / T_MSL) ** 3.8 / (p / P_SURFACE) * np.exp(0.2 * mach * mach), 1.0)
    return (h, p, tas, temp, mach, _q_s(P, p, mach), c_d0, k_i, ct_eta_b, _ct_available(P, temp, mach, ct_eta_b),
            _eta_b(P, mach), np.sqrt(KAPPA * R_D * temp), idle_fuel_flow(P, h, p, tas, temp), P[FF_MAX_SLS] / denom)


@register_jitable(_nrt=False)
def drag_at(P, c, mass, n):
    """:func:`drag` at the condition ``c`` (:func:`condition`)."""
    p, mach = c[1], c[4]
    c_l = lift_coefficient(P, mass, p, mach, n)
    return (c[6] + _lift_dependent(P, c_l, mach, c[7])) * 0.5 * KAPPA * p * mach * mach * P[S]


@register_jitable(_nrt=False)
def drag_pair_at(P, c, w1, w2):
    """:func:`drag_pair` at the condition ``c``."""
    mach, q_s = c[4], c[5]
    return ((c[6] + _lift_dependent(P, w1 * G / q_s, mach, c[7])) * q_s,
            (c[6] + _lift_dependent(P, w2 * G / q_s, mach, c[7])) * q_s)


@register_jitable(_nrt=False)
def fuel_flow_at(P, c, thrust):
    """:func:`fuel_flow` at the condition ``c``."""
    p, mach, ct_eta_b = c[1], c[4], c[8]
    c_t = np.minimum(np.maximum(thrust / c[5], 0.0), c[9])
    eta = _eta_ratio(mach, c_t / ct_eta_b) * c[10]
    ff = (KAPPA / 2.0) * (c_t * mach * mach * mach / eta) * c[11] * p * P[S] / Q_FUEL
    return np.minimum(np.maximum(ff, c[12]), c[13])


@register_jitable(_nrt=False)
def cruise_thrust_at(P, c):
    """:func:`thrust` at MCRZ at the condition ``c``."""
    return MCRZ_FACTOR * (c[9] * c[5])


# ---------------------------------------------------------------- engines
@register_jitable(_nrt=False)
def _ct_eta_b(P, mach):
    m_over = mach / P[M_DES]
    return ((1.0 + 0.55 * mach) / (1.0 + 0.55 * P[M_DES])) / (m_over * m_over) * P[C_T_DES]


@register_jitable(_nrt=False)
def _ct_available(P, temp, mach, ct_eta_b):
    tr_max = (P[TET_MCC] / temp) / (P[TR_EC] * (1.0 - 0.53 * (mach - P[M_EC]) ** 2)
                                    * (1.0 + 0.2 * mach * mach)) * 1.2
    return (1.0 + 2.5 * (tr_max - 1.0)) * ct_eta_b


@register_jitable(_nrt=False)
def _eta_ratio(mach, x):
    """Overall propulsion efficiency over its maximum, at thrust ratio x = c_t / c_t_eta_b."""
    s = -0.43
    low = x * (10.0 * (1.0 + 0.8 * s) + x * (33.3333 * (-1.0 - 0.97 * s) + x * 37.037 * (1.0 + s)))
    high = (1.0 + s) + x * (-2.0 * s + s * x)
    r = where(x < 0.3, low, high)
    sig = 1.3 * (0.4 - mach)
    s2 = sig - 0.43
    q = sig * 0.43
    low2 = x * (10.0 * (1.0 + 0.8 * s2 - 0.6027 * q) + x * (33.3333 * (-1.0 - 0.97 * s2 + 0.8281 * q)
                                                               + x * 37.037 * (1.0 + s2 - 0.9163 * q)))
    high2 = (1.0 + s2 - q) + x * ((4.0 * q - 2.0 * s2) + x * ((s2 - 6.0 * q) + x * (4.0 * q + x * -q)))
    r2 = where(x < 0.3, low2, high2)
    return np.maximum(where(mach < 0.4, r2, r), ETA_OVER_ETA_B_MIN)


@register_jitable(_nrt=False)
def _eta_b(P, mach):
    return P[ETA_1] / (1.0 + ENGINE_DETERIORATION) * mach ** P[ETA_2]


@register_jitable(_nrt=False)
def _q_s(P, p, mach):
    return 0.5 * KAPPA * p * mach * mach * P[S]


@register_jitable(_nrt=False)
def idle_fuel_flow(P, h, p, tas, temp):
    """Idle fuel flow [kg/s] (PS ``fuel_flow_idle``: sea-level idle flow reduced with altitude)."""
    x = h / FT / 10000.0
    return P[FF_IDLE_SLS] * (1.0 - 0.178 * x + 0.0085 * x * x)


@register_jitable(_nrt=False)
def _ff_raw(P, c_t, p, temp, mach, ct_eta_b):
    eta = _eta_ratio(mach, c_t / ct_eta_b) * _eta_b(P, mach)
    return (KAPPA / 2.0) * (c_t * mach * mach * mach / eta) * np.sqrt(KAPPA * R_D * temp) * p * P[S] / Q_FUEL


@register_jitable(_nrt=False)
def fuel_flow(P, thrust, h, p, tas, temp):
    """Fuel flow [kg/s] for a thrust [N] (climb/cruise), with PS's fuel-flow
    correction: thrust coefficient clipped to the maximum available, flow
    clipped between idle and the maximum equivalent flow at altitude."""
    mach = mach_of(tas, temp)
    ct_eta_b = _ct_eta_b(P, mach)
    c_t = np.minimum(np.maximum(thrust / _q_s(P, p, mach), 0.0), _ct_available(P, temp, mach, ct_eta_b))
    ff = _ff_raw(P, c_t, p, temp, mach, ct_eta_b)
    ff_min = idle_fuel_flow(P, h, p, tas, temp)
    denom = np.maximum((temp / T_MSL) ** 3.8 / (p / P_SURFACE) * np.exp(0.2 * mach * mach), 1.0)
    return np.minimum(np.maximum(ff, ff_min), P[FF_MAX_SLS] / denom)


@register_jitable(_nrt=False)
def _idle_thrust(P, h, p, tas, temp):
    mach = mach_of(tas, temp)
    ct_eta_b = _ct_eta_b(P, mach)
    ff_idle = idle_fuel_flow(P, h, p, tas, temp)
    k = (KAPPA / 2.0) * mach * mach * mach * np.sqrt(KAPPA * R_D * temp) * p * P[S] / Q_FUEL
    # in the clipped-efficiency region (eta = 0.5 eta_b) the flow is linear in c_t
    c_t = ff_idle * ETA_OVER_ETA_B_MIN * _eta_b(P, mach) / k
    # otherwise (rare: very low idle flow) solve ff(c_t) = ff_idle by bisection
    clipped = _eta_ratio(mach, c_t / ct_eta_b) <= ETA_OVER_ETA_B_MIN
    if all_(clipped):
        return c_t * _q_s(P, p, mach)
    lo = 0.0 * c_t
    hi = _ct_available(P, temp, mach, ct_eta_b) + 0.0 * c_t
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        above = _ff_raw(P, mid, p, temp, mach, ct_eta_b) > ff_idle
        hi = where(above, mid, hi)
        lo = where(above, lo, mid)
    return where(clipped, c_t, 0.5 * (lo + hi)) * _q_s(P, p, mach)


@register_jitable(_nrt=False)
def thrust(P, rating, h, p, tas, temp):
    """Thrust [N] at a rating: 0 MCMB (max climb), 1 MCRZ (max cruise), 2 IDLE."""
    if rating == 2:
        return _idle_thrust(P, h, p, tas, temp)
    mach = mach_of(tas, temp)
    f = _ct_available(P, temp, mach, _ct_eta_b(P, mach)) * _q_s(P, p, mach)
    if rating == 1:
        return MCRZ_FACTOR * f
    return f


@register_jitable(_nrt=False)
def max_mach_by_pressure(P, p):
    """PS operational Mach limit at pressure p: MMO above the crossover, the
    VMO-equivalent (max impact pressure) below it."""
    return where(p > P[P_INF_CO],
                    np.sqrt(2.0) * np.sqrt(np.sqrt(1.0 + (2.0 / KAPPA) * (P[P_I_MAX] / p)) - 1.0),
                    P[MAX_MACH])


@register_jitable(_nrt=False)
def _lift_capacity(P, m, p):
    """Largest mass [kg] the wing carries at Mach m and pressure p (PS max usable lift)."""
    r = m / P[M_DES]
    cl_max = where(r < 0.70, 1.8 + 0.160 * r - 1.085 * r * r,
                   13.272 - 42.262 * r + 49.883 * r * r - 19.683 * r * r * r) * P[C_L_DO]
    return cl_max * 0.5 * KAPPA * p * m * m * P[S] / G


@register_jitable(_nrt=False)
def min_mach_by_lift(P, mass, p):
    """Smallest Mach at which the wing can still carry the mass (PS maximum usable
    lift coefficient, as ``ps_operational_limits.minimum_mach_num``); 1.0 when no
    Mach up to 1 can. A 0.01 scan finds the first feasible Mach (the capacity is
    not monotonic at high Mach), then bisection refines it."""
    hi = 1.0 + 0.0 * p
    found = (0.0 * p) > 1.0
    for k in range(80):
        m = 0.2 + 0.01 * (k + 1)
        ok = (_lift_capacity(P, m, p) >= mass) & ~found
        hi = where(ok, m, hi)
        found = found | ok
        if all_(found):
            break
    lo = hi - 0.01
    for _ in range(30):
        m = 0.5 * (lo + hi)
        ok = _lift_capacity(P, m, p) >= mass
        hi = where(ok & found, m, hi)
        lo = where(ok & found, lo, m)
    return hi
