"""International Standard Atmosphere and airspeed conversions (SI units).

All functions take and return SI values: altitude h [m] (geopotential
pressure altitude), pressure p [Pa], temperature T [K], speeds [m/s].

Two forms of each function exist:

* ``name(...)``: numpy, vectorised over arrays (the readable reference);
* ``name_s(...)``: scalar, usable as-is from Python *and* from numba-compiled
  code (``numba.extending.register_jitable``); tests check both agree.

The airspeed relations are the compressible (isentropic) ones with
gamma = 1.4; CAS is referenced to sea-level ISA (p0, rho0). Non-ISA days are
handled by passing the real temperature: TAS = M * a(T); CAS <-> Mach depends
on pressure only.
"""

from __future__ import annotations

import math

import numpy as np
from numba.extending import register_jitable

from flightopt.units import G0

T0 = 288.15            # K, sea-level ISA temperature
P0 = 101325.0          # Pa, sea-level ISA pressure
RHO0 = 1.225           # kg/m3, sea-level ISA density
R_AIR = 287.05287      # J/(kg K), specific gas constant of dry air
GAMMA = 1.4            # ratio of specific heats
A0 = math.sqrt(GAMMA * R_AIR * T0)   # m/s, sea-level speed of sound (340.294)

H11 = 11000.0          # m, tropopause
H20 = 20000.0          # m, top of the isothermal layer
H32 = 32000.0          # m, top of the model used here
L0 = -0.0065           # K/m, troposphere lapse rate
L20 = 0.001            # K/m, lapse rate 20-32 km
T11 = T0 + L0 * H11    # 216.65 K
P11 = P0 * (T11 / T0) ** (-G0 / (L0 * R_AIR))        # 22632.06 Pa
P20 = P11 * math.exp(-G0 * (H20 - H11) / (R_AIR * T11))  # 5474.89 Pa
P32 = P20 * ((T11 + L20 * (H32 - H20)) / T11) ** (-G0 / (L20 * R_AIR))

_EXP0 = -G0 / (L0 * R_AIR)
_EXP20 = -G0 / (L20 * R_AIR)
_K = (GAMMA - 1.0) / GAMMA   # 2/7


# ---------------------------------------------------------------- layers
@register_jitable
def _p_trop(h):
    return P0 * (1.0 + L0 * h / T0) ** _EXP0


@register_jitable
def _p_strat(h):
    return P11 * np.exp(-G0 * (h - H11) / (R_AIR * T11))


@register_jitable
def _p_upper(h):
    return P20 * (1.0 + L20 * (h - H20) / T11) ** _EXP20


@register_jitable
def _h_trop(p):
    return (T0 / L0) * ((p / P0) ** (1.0 / _EXP0) - 1.0)


@register_jitable
def _h_strat(p):
    return H11 - (R_AIR * T11 / G0) * np.log(p / P11)


@register_jitable
def _h_upper(p):
    return H20 + (T11 / L20) * ((p / P20) ** (1.0 / _EXP20) - 1.0)


# ---------------------------------------------------------------- scalar forms
@register_jitable
def pressure_s(h):
    """ISA pressure [Pa] at pressure altitude h [m] (scalar)."""
    if h <= H11:
        return _p_trop(h)
    if h <= H20:
        return _p_strat(h)
    return _p_upper(h)


@register_jitable
def altitude_s(p):
    """Pressure altitude [m] of pressure p [Pa] (scalar)."""
    if p >= P11:
        return _h_trop(p)
    if p >= P20:
        return _h_strat(p)
    return _h_upper(p)


@register_jitable
def temperature_isa_s(h):
    """ISA temperature [K] at pressure altitude h [m] (scalar)."""
    if h <= H11:
        return T0 + L0 * h
    if h <= H20:
        return T11
    return T11 + L20 * (h - H20)


@register_jitable
def speed_of_sound(temp):
    """Speed of sound [m/s] at temperature temp [K] (arrays or scalars)."""
    return np.sqrt(GAMMA * R_AIR * temp)


@register_jitable
def density(p, temp):
    """Air density [kg/m3] from pressure [Pa] and temperature [K]."""
    return p / (R_AIR * temp)


@register_jitable
def mach_to_tas(mach, temp):
    """True airspeed [m/s] of Mach number at temperature temp [K]."""
    return mach * np.sqrt(GAMMA * R_AIR * temp)


@register_jitable
def tas_to_mach(tas, temp):
    """Mach number of true airspeed tas [m/s] at temperature temp [K]."""
    return tas / np.sqrt(GAMMA * R_AIR * temp)


@register_jitable
def impact_pressure_cas(cas):
    """Impact pressure qc [Pa] of calibrated airspeed cas [m/s]."""
    return P0 * ((1.0 + 0.2 * (cas / A0) ** 2) ** 3.5 - 1.0)


@register_jitable
def cas_to_mach(cas, p):
    """Mach number of calibrated airspeed cas [m/s] at pressure p [Pa]."""
    qc = P0 * ((1.0 + 0.2 * (cas / A0) ** 2) ** 3.5 - 1.0)
    return np.sqrt(5.0 * ((qc / p + 1.0) ** _K - 1.0))


@register_jitable
def mach_to_cas(mach, p):
    """Calibrated airspeed [m/s] of Mach number at pressure p [Pa]."""
    qc = p * ((1.0 + 0.2 * mach * mach) ** 3.5 - 1.0)
    return A0 * np.sqrt(5.0 * ((qc / P0 + 1.0) ** _K - 1.0))


@register_jitable
def cas_to_tas(cas, p, temp):
    """True airspeed [m/s] of calibrated airspeed cas [m/s] at (p [Pa], T [K])."""
    return mach_to_tas(cas_to_mach(cas, p), temp)


@register_jitable
def tas_to_cas(tas, p, temp):
    """Calibrated airspeed [m/s] of true airspeed tas [m/s] at (p [Pa], T [K])."""
    return mach_to_cas(tas_to_mach(tas, temp), p)


@register_jitable
def crossover_pressure(cas, mach):
    """Pressure [Pa] at which calibrated airspeed cas [m/s] equals Mach ``mach``.

    Below this pressure (above the crossover altitude) the Mach number of a
    constant CAS exceeds ``mach``: a [CAS, Mach] schedule flies CAS below the
    crossover altitude and Mach above it.
    """
    return impact_pressure_cas(cas) / ((1.0 + 0.2 * mach * mach) ** 3.5 - 1.0)


@register_jitable
def crossover_altitude_s(cas, mach):
    """Crossover pressure altitude [m] of a [CAS m/s, Mach] schedule (scalar)."""
    return altitude_s(crossover_pressure(cas, mach))


# ---------------------------------------------------------------- numpy forms
def _f(x):
    return np.asarray(x, dtype=np.float64)


def pressure(h):
    """ISA pressure [Pa] at pressure altitude h [m] (valid -1 km .. 32 km)."""
    h = _f(h)
    with np.errstate(invalid="ignore", over="ignore"):
        return np.where(h <= H11, _p_trop(h), np.where(h <= H20, _p_strat(h), _p_upper(h)))


def altitude(p):
    """Pressure altitude [m] of pressure p [Pa] (valid 870 Pa .. 113 kPa)."""
    p = _f(p)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(p >= P11, _h_trop(p), np.where(p >= P20, _h_strat(p), _h_upper(p)))


def temperature_isa(h):
    """ISA temperature [K] at pressure altitude h [m]."""
    h = _f(h)
    return np.where(h <= H11, T0 + L0 * h, np.where(h <= H20, T11, T11 + L20 * (h - H20)))


def density_isa(h):
    """ISA density [kg/m3] at pressure altitude h [m]."""
    return density(pressure(h), temperature_isa(h))


def crossover_altitude(cas, mach):
    """Crossover pressure altitude [m] of a [CAS m/s, Mach] schedule."""
    return altitude(crossover_pressure(_f(cas), _f(mach)))
