"""Compiled dispatch over the performance backends.

The simulator calls ``drag(b, P, ...)``, ``thrust(b, P, ...)``, ... with the
backend id ``b`` (from the registry :mod:`flightopt.backends`) of an
:class:`~flightopt.aircraft.base.AircraftModel` and its parameter vector. One
compiled engine then serves every backend and is cached on disk by numba
(functions passed as arguments would force a recompilation in every process).
"""

from __future__ import annotations

import math

from numba.extending import register_jitable

from flightopt.aircraft import bada4 as _b4
from flightopt.aircraft import openap as _oa
from flightopt.aircraft import ps as _ps
from flightopt.backends import REGISTRY

BACKEND_IDS = {name: b.id for name, b in REGISTRY.items()}
PS, OPENAP, BADA4 = BACKEND_IDS["ps"], BACKEND_IDS["openap"], BACKEND_IDS["bada4"]
DISPATCHED = {PS: _ps, OPENAP: _oa, BADA4: _b4}
# a registered backend without a branch below would run no physics: refuse to import
if set(DISPATCHED) != set(BACKEND_IDS.values()) or any(
        DISPATCHED[b.id].__name__ != b.kernels for b in REGISTRY.values()):
    raise ImportError("flightopt.aircraft.kernels: the dispatch branches do not match flightopt.backends.REGISTRY")
NAN = math.nan


@register_jitable(_nrt=False)
def drag(b, P, mass, h, p, tas, temp, n):
    if b == PS:
        return _ps.drag(P, mass, h, p, tas, temp, n)
    if b == OPENAP:
        return _oa.drag(P, mass, h, p, tas, temp, n)
    if b == BADA4:
        return _b4.drag(P, mass, h, p, tas, temp, n)
    return NAN                      # unregistered id (never reached: backend_id raises)


@register_jitable(_nrt=False)
def drag_pair(b, P, w1, w2, h, p, tas, temp):
    """Drag for two lifts w1 g, w2 g (w = load factor x mass) at one condition."""
    if b == PS:
        return _ps.drag_pair(P, w1, w2, h, p, tas, temp)
    return drag(b, P, w1, h, p, tas, temp, 1.0), drag(b, P, w2, h, p, tas, temp, 1.0)


@register_jitable(_nrt=False)
def lift_ok(b, P, mass, p, mach):
    """The backend's lift limit (buffet onset) at load factor 1: BADA 4 has one;
    Poll-Schumann and OpenAP do not (always True)."""
    if b == BADA4:
        return _b4.lift_ok(P, mass, p, mach)
    return True


@register_jitable(_nrt=False)
def thrust(b, P, rating, h, p, tas, temp):
    if b == PS:
        return _ps.thrust(P, rating, h, p, tas, temp)
    if b == OPENAP:
        return _oa.thrust(P, rating, h, p, tas, temp)
    if b == BADA4:
        return _b4.thrust(P, rating, h, p, tas, temp)
    return NAN


@register_jitable(_nrt=False)
def fuel_flow(b, P, thrust_n, h, p, tas, temp):
    if b == PS:
        return _ps.fuel_flow(P, thrust_n, h, p, tas, temp)
    if b == OPENAP:
        return _oa.fuel_flow(P, thrust_n, h, p, tas, temp)
    if b == BADA4:
        return _b4.fuel_flow(P, thrust_n, h, p, tas, temp)
    return NAN


@register_jitable(_nrt=False)
def idle_fuel_flow(b, P, h, p, tas, temp):
    if b == PS:
        return _ps.idle_fuel_flow(P, h, p, tas, temp)
    if b == OPENAP:
        return _oa.idle_fuel_flow(P, h, p, tas, temp)
    if b == BADA4:
        return _b4.idle_fuel_flow(P, h, p, tas, temp)
    return NAN


# ---------------------------------------------------------------- one flight condition, several masses
# (Poll-Schumann computes its mass-free terms once, aircraft.ps.condition; the other backends keep the condition's
# arguments and evaluate as above)
@register_jitable(_nrt=False)
def condition(b, P, h, p, tas, temp):
    """The flight condition (pressure altitude [m], pressure [Pa], TAS [m/s], temperature [K]) with the backend's
    mass-free terms: 14 floats, the first four the arguments."""
    if b == PS:
        return _ps.condition(P, h, p, tas, temp)
    z = 0.0 * h
    return (h, p, tas, temp, z, z, z, z, z, z, z, z, z, z)


@register_jitable(_nrt=False)
def no_condition(h, p):
    """A condition no evaluation matches (TAS and temperature NaN)."""
    z = 0.0 * h
    return (h, p, NAN, NAN, z, z, z, z, z, z, z, z, z, z)


@register_jitable(_nrt=False)
def drag_at(b, P, c, mass, n):
    """Drag [N] at mass [kg] and load factor n at the condition ``c``."""
    if b == PS:
        return _ps.drag_at(P, c, mass, n)
    return drag(b, P, mass, c[0], c[1], c[2], c[3], n)


@register_jitable(_nrt=False)
def drag_pair_at(b, P, c, w1, w2):
    """Drag [N] for two lifts w1 g, w2 g at the condition ``c``."""
    if b == PS:
        return _ps.drag_pair_at(P, c, w1, w2)
    return drag_pair(b, P, w1, w2, c[0], c[1], c[2], c[3])


@register_jitable(_nrt=False)
def fuel_flow_at(b, P, c, thrust_n):
    """Fuel flow [kg/s] for a thrust [N] at the condition ``c``."""
    if b == PS:
        return _ps.fuel_flow_at(P, c, thrust_n)
    return fuel_flow(b, P, thrust_n, c[0], c[1], c[2], c[3])


@register_jitable(_nrt=False)
def cruise_thrust_at(b, P, c):
    """MCRZ thrust at the condition ``c``."""
    if b == PS:
        return _ps.cruise_thrust_at(P, c)
    return thrust(b, P, 1, c[0], c[1], c[2], c[3])
