"""OpenAP aircraft performance (drag polar, thrust, fuel flow), after the
``openap`` package (``Drag.clean``, ``Thrust.climb/cruise/descent_idle``,
``FuelFlow.at_thrust``), written as array-agnostic functions (numpy arrays
from Python, scalars in numba). OpenAP's own standard atmosphere is used
inside this backend (a temperature is turned into OpenAP's ISA deviation dT),
so the numbers equal OpenAP's.

Ratings: MCMB = ``Thrust.climb`` at ``MCMB_ROC_FPM``; MCRZ = ``Thrust.cruise``
(OpenAP's cruise thrust, roc = 0); IDLE = ``Thrust.descent_idle``.
"""

from __future__ import annotations

import numpy as np
from numba.extending import register_jitable

from flightopt._jit import where
from flightopt.units import FT as _FT
from flightopt.units import G0 as _G0
from flightopt.units import KT_4DP as _KTS

MCMB_ROC_FPM = 1500.0
FUEL_DENSITY = 0.8     # kg/L, to turn OpenAP's maximum fuel capacity (L) into kg

# OpenAP's constants
_FPM = 0.00508
_R = 287.05287
_P0 = 101325.0
_RHO0 = 1.225
_T0 = 288.15
_BETA = -0.0065
_GAMMA = 1.40

(S, CD0, K, CRUISE_ALT_FT, CRUISE_MACH, ENG_CRUISE_THRUST, ENG_MAX_THRUST, ENG_BPR, N_ENG,
 C1, C2, C3, FF_SCALE) = range(13)


def params(ac: str) -> np.ndarray:
    """Parameter vector of an OpenAP type, built from OpenAP's own objects."""
    from openap import FuelFlow, Thrust
    from openap.drag import Drag

    th = Thrust(ac)
    dr = Drag(ac)
    ff = FuelFlow(ac)
    fuel_model = _fuel_coefficients(ff)
    return np.array([dr.aircraft["wing"]["area"], dr.polar["clean"]["cd0"], dr.polar["clean"]["k"],
                     th.cruise_alt, th.cruise_mach, th.eng_cruise_thrust, th.eng_max_thrust, th.eng_bpr,
                     th.eng_number, *fuel_model], dtype=np.float64)


def _fuel_coefficients(ff):
    import os

    import pandas as pd
    from openap import prop

    path = os.path.join(os.path.dirname(prop.__file__), "data", "fuel", "fuel_models.csv")
    models = pd.read_csv(path).assign(typecode=lambda d: d.typecode.str.lower())
    ac = ff.ac if ff.ac in models.typecode.values else "default"
    row = models.query("typecode == @ac").iloc[0].to_dict()
    scale = 1.0
    if ac == "default":
        scale = ff.engine["ff_to"]
    elif ff.engine_type != row["engine_type"].upper():
        scale = ff.engine["ff_to"] / prop.engine(row["engine_type"])["ff_to"]
    return float(row["c1"]), float(row["c2"]), float(row["c3"]), float(scale)


def version() -> str:
    from importlib.metadata import version as v

    return f"openap {v('openap')}"


# ---------------------------------------------------------------- OpenAP's atmosphere
@register_jitable(_nrt=False)
def _t_isa(h):
    return np.maximum(_T0 + _BETA * h, 216.65)


@register_jitable(_nrt=False)
def _atmos(h, dT):
    dT = np.minimum(np.maximum(dT, -25.0), 15.0)
    t0s = _T0 + dT
    temp = np.maximum(t0s + _BETA * h, 216.65 + dT)
    rho = _RHO0 * (temp / t0s) ** 4.256848030018761 * np.exp(-np.maximum(0.0, h - 11000.0) / 6341.552161)
    return rho * _R * temp, rho, temp


@register_jitable(_nrt=False)
def _tas2cas(v, h, dT):
    p, rho, _ = _atmos(h, dT)
    qdyn = p * ((1.0 + rho * v * v / (7.0 * p)) ** 3.5 - 1.0)
    return np.sqrt(7.0 * _P0 / _RHO0 * ((qdyn / _P0 + 1.0) ** (2.0 / 7.0) - 1.0))


@register_jitable(_nrt=False)
def _mach2cas(mach, h, dT):
    _, _, temp = _atmos(h, dT)
    return _tas2cas(mach * np.sqrt(_GAMMA * _R * temp), h, dT)


# ---------------------------------------------------------------- model
@register_jitable(_nrt=False)
def drag(P, mass, h, p, tas, temp, n):
    """Clean drag [N] (OpenAP ``Drag.clean`` with lift n m g)."""
    _, rho, _ = _atmos(h, temp - _t_isa(h))
    qs = np.maximum(0.5 * rho * tas * tas * P[S], 1e-3)
    c_l = n * mass * _G0 / qs
    return (P[CD0] + P[K] * c_l * c_l) * qs


@register_jitable(_nrt=False)
def _climb_thrust(P, h, tas, temp, roc_fpm):
    dT = temp - _t_isa(h)
    alt_ft = h / _FT
    v = np.maximum(10.0, tas / _KTS) * _KTS
    _, _, t_amb = _atmos(h, dT)
    mach = v / np.sqrt(_GAMMA * _R * t_amb)
    vcas = _tas2cas(v, h, dT)
    pr, _, _ = _atmos(h, dT)
    p10, _, _ = _atmos(10000.0 * _FT, dT)
    pcr, _, _ = _atmos(P[CRUISE_ALT_FT] * _FT, dT)
    fcr = P[ENG_CRUISE_THRUST] * P[N_ENG]
    vcas_ref = _mach2cas(P[CRUISE_MACH], P[CRUISE_ALT_FT] * _FT, dT)
    roc = np.abs(roc_fpm)
    d = -0.4204 * (mach / P[CRUISE_MACH]) + 1.0824
    ratio3 = d * np.log(pr / pcr) + (mach / P[CRUISE_MACH]) ** (-0.11)
    a = (vcas / vcas_ref) ** (-0.1)
    nn = 2.667e-05 * roc + 0.8633
    ratio2 = a * (pr / pcr) ** (-0.355 * (vcas / vcas_ref) + nn)
    f10 = fcr * a * (p10 / pcr) ** (-0.355 * (vcas / vcas_ref) + nn)
    m = -1.2043e-1 * (vcas / vcas_ref) - 8.8889e-9 * roc * roc + 2.4444e-5 * roc + 4.7379e-1
    ratio1 = m * (pr / pcr) + (f10 / fcr - m * (p10 / pcr))
    return where(alt_ft > 30000.0, ratio3, where(alt_ft > 10000.0, ratio2, ratio1)) * fcr


@register_jitable(_nrt=False)
def _takeoff_thrust(P, h, tas, temp):
    dT = temp - _t_isa(h)
    _, _, t0 = _atmos(0.0 * h, dT)
    mach = tas / np.sqrt(_GAMMA * _R * t0)
    bpr = P[ENG_BPR]
    g0 = 0.0606 * bpr + 0.6337
    pr, _, _ = _atmos(h, dT)
    dp = pr / _P0
    a = -0.4327 * dp * dp + 1.3855 * dp + 0.0472
    z = 0.9106 * dp ** 3 - 1.7736 * dp * dp + 1.8697 * dp
    x = 0.1377 * dp ** 3 - 0.4374 * dp * dp + 1.3003 * dp
    ratio = (a - 0.377 * (1.0 + bpr) / np.sqrt((1.0 + 0.82 * bpr) * g0) * z * mach
             + (0.23 + 0.19 * np.sqrt(bpr)) * x * mach * mach)
    return ratio * P[ENG_MAX_THRUST] * P[N_ENG]


@register_jitable(_nrt=False)
def thrust(P, rating, h, p, tas, temp):
    """Thrust [N] at a rating: 0 MCMB, 1 MCRZ, 2 IDLE."""
    if rating == 2:
        return 0.07 * _takeoff_thrust(P, h, tas, temp)
    if rating == 1:
        return _climb_thrust(P, h, tas, temp, 0.0)
    return _climb_thrust(P, h, tas, temp, MCMB_ROC_FPM)


@register_jitable(_nrt=False)
def fuel_flow(P, thrust_n, h, p, tas, temp):
    """Fuel flow [kg/s] at a total thrust [N] (OpenAP ``FuelFlow.at_thrust``)."""
    ratio = (thrust_n / P[N_ENG]) / P[ENG_MAX_THRUST]
    ratio = (np.log(1.0 + np.exp(50.0 * (ratio - 0.03))) - np.log(1.0 + np.exp(45.0 * (ratio - 1.2)))) \
        / np.log(1.0 + np.exp(50.0)) + 0.03
    c1, c2, c3 = P[C1], P[C2], P[C3]
    return P[FF_SCALE] * (c1 - np.exp(-c2 * (ratio * np.exp(c3 * ratio) - np.log(c1) / c2))) * P[N_ENG]


@register_jitable(_nrt=False)
def idle_fuel_flow(P, h, p, tas, temp):
    """Fuel flow [kg/s] at idle thrust."""
    return fuel_flow(P, thrust(P, 2, h, p, tas, temp), h, p, tas, temp)
