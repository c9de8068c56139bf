"""Compiled dispatch over the performance backends.

The simulator calls ``drag(b, P, ...)``, ``thrust(b, P, ...)``, ... with the
backend id ``b`` (0 Poll-Schumann, 1 OpenAP, 2 BADA 4) of an
:class:`~flightopt.aircraft.base.AircraftModel` and its parameter vector. One
compiled engine then serves every backend and is cached on disk by numba
(functions passed as arguments would force a recompilation in every process).
"""

from __future__ import annotations

from numba.extending import register_jitable

from flightopt.aircraft import bada4 as _b4
from flightopt.aircraft import openap as _oa
from flightopt.aircraft import ps as _ps

BACKEND_IDS = {"ps": 0, "openap": 1, "bada4": 2}


@register_jitable(_nrt=False)
def drag(b, P, mass, h, p, tas, temp, n):
    if b == 0:
        return _ps.drag(P, mass, h, p, tas, temp, n)
    if b == 1:
        return _oa.drag(P, mass, h, p, tas, temp, n)
    return _b4.drag(P, mass, h, p, tas, temp, n)


@register_jitable(_nrt=False)
def drag_pair(b, P, w1, w2, h, p, tas, temp):
    """Drag for two lifts w1 g, w2 g (w = load factor x mass) at one condition."""
    if b == 0:
        return _ps.drag_pair(P, w1, w2, h, p, tas, temp)
    return drag(b, P, w1, h, p, tas, temp, 1.0), drag(b, P, w2, h, p, tas, temp, 1.0)


@register_jitable(_nrt=False)
def thrust(b, P, rating, h, p, tas, temp):
    if b == 0:
        return _ps.thrust(P, rating, h, p, tas, temp)
    if b == 1:
        return _oa.thrust(P, rating, h, p, tas, temp)
    return _b4.thrust(P, rating, h, p, tas, temp)


@register_jitable(_nrt=False)
def fuel_flow(b, P, thrust_n, h, p, tas, temp):
    if b == 0:
        return _ps.fuel_flow(P, thrust_n, h, p, tas, temp)
    if b == 1:
        return _oa.fuel_flow(P, thrust_n, h, p, tas, temp)
    return _b4.fuel_flow(P, thrust_n, h, p, tas, temp)


@register_jitable(_nrt=False)
def idle_fuel_flow(b, P, h, p, tas, temp):
    if b == 0:
        return _ps.idle_fuel_flow(P, h, p, tas, temp)
    if b == 1:
        return _oa.idle_fuel_flow(P, h, p, tas, temp)
    return _b4.idle_fuel_flow(P, h, p, tas, temp)
