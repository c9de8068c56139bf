"""BADA 4 (jet engines) aircraft performance, after EUROCONTROL's pyBADA
(``pyBADA.bada4.BADA4``: ``CL``, ``CDClean``/``CD``, ``CT``, ``CF``, ``ff``).

BADA 4 data is licensed: the user points ``path`` at their BADA 4 folder
(the folder holding the version folders, as pyBADA expects); without one,
pyBADA's shipped ``DUMMY`` aircraft are used. pyBADA parses the files; the
formulas are written here as array-agnostic functions (numpy arrays from
Python, scalars in numba) because pyBADA 0.1.14's functions are scalar only.

Ratings: MCMB and MCRZ from the BADA 4 rating polynomials (MCRZ falls back to
MCMB when the file has none, as in pyBADA); IDLE = LIDL.
"""

from __future__ import annotations

import os

import numpy as np
from numba.extending import register_jitable

from flightopt._jit import where
from flightopt.units import G0 as _G

_P0 = 101325.0
_T0 = 288.15
_A0 = 340.294
_GAMMA = 1.4
_R = 287.05287

# parameter vector layout
S, WREF, LHV, SCALAR, M_MAX, P_DELTA, P_THETA, BF_MDES, KINK_MCMB, KINK_MCRZ = range(10)
D0 = 10                 # 15 clean drag coefficients
FI0 = D0 + 15           # 9 idle fuel coefficients
F0 = FI0 + 9            # 25 fuel coefficients
TI0 = F0 + 25           # 12 idle thrust coefficients
A0I = TI0 + 12          # 36 thrust coefficients
B_MCMB = A0I + 36       # 36 flat-rated throttle coefficients, MCMB
C_MCMB = B_MCMB + 36    # 45 temperature-rated throttle coefficients, MCMB
B_MCRZ = C_MCMB + 45
C_MCRZ = B_MCRZ + 36
BF0 = C_MCRZ + 45       # 5 buffet-onset (clean CL_max) coefficients
N_PARAMS = BF0 + 5


def _bada4_aircraft(name: str, path: str | None, version: str):
    from pyBADA.bada4 import Bada4Aircraft

    from flightopt.errors import AircraftError

    root = path
    if root is None:
        import pyBADA

        root = os.path.join(os.path.dirname(pyBADA.__file__), "aircraft", "BADA4")
    vdir = os.path.join(root, version)
    if not os.path.isdir(vdir):
        have = sorted(d for d in os.listdir(root) if os.path.isdir(os.path.join(root, d))) if os.path.isdir(root) else []
        raise AircraftError(f"BADA 4 version {version!r} not found in {root}"
                            + (f"; available: {', '.join(have)}" if have else " (missing BADA files)"))
    names = sorted(d for d in os.listdir(vdir) if os.path.isdir(os.path.join(vdir, d)))
    if name not in names:
        raise AircraftError(f"BADA 4 aircraft {name!r} not in {vdir}; available: {', '.join(names) or 'none'}")
    ac = Bada4Aircraft(badaVersion=version, acName=name, filePath=vdir)
    if not getattr(ac, "ACModelAvailable", False):
        raise AircraftError(f"pyBADA could not read BADA 4 aircraft {name!r} ({version}) from {root}")
    if ac.engineType != "JET":
        raise AircraftError(f"BADA 4 aircraft {name!r} has {ac.engineType} engines; flightopt supports JET")
    return ac


def params(ac) -> np.ndarray:
    """Parameter vector of a pyBADA ``Bada4Aircraft``."""
    P = np.zeros(N_PARAMS)
    v42 = ac.BADAVersion == "4.2"
    P[S], P[WREF], P[LHV], P[SCALAR], P[M_MAX] = ac.S, ac.WREF, ac.LHV, ac.scalar, ac.M_max
    P[P_DELTA], P[P_THETA] = (1.0, 0.5) if v42 else (ac.p_delta, ac.p_theta)
    P[BF_MDES] = 1.0 if v42 else 0.0     # flag: BADA 4.2 idle fuel divides by sqrt(theta) too
    P[D0:D0 + 15] = ac.d[0.0]["LGUP"] if 0.0 in ac.d else ac.d[0]["LGUP"]
    P[FI0:FI0 + 9] = ac.fi[:9]
    P[F0:F0 + 25] = ac.f[:25]
    P[TI0:TI0 + 12] = ac.ti[:12]
    P[A0I:A0I + 36] = ac.a[:36]
    cr = "MCRZ" if "MCRZ" in ac.kink else "MCMB"
    P[KINK_MCMB], P[KINK_MCRZ] = ac.kink["MCMB"], ac.kink[cr]
    P[B_MCMB:B_MCMB + 36], P[C_MCMB:C_MCMB + 45] = ac.b["MCMB"][:36], ac.c["MCMB"][:45]
    P[B_MCRZ:B_MCRZ + 36], P[C_MCRZ:C_MCRZ + 45] = ac.b[cr][:36], ac.c[cr][:45]
    P[BF0:BF0 + 5] = ac.bf[:5]
    return P


def version() -> str:
    from importlib.metadata import version as v

    return f"pyBADA {v('pyBADA')}"


# ---------------------------------------------------------------- aerodynamics
@register_jitable(_nrt=False)
def _t_isa(h):
    return where(h <= 11000.0, _T0 - 0.0065 * h, 216.65)


@register_jitable(_nrt=False)
def _cd_clean(P, c_l, mach):
    q = 1.0 - mach * mach
    d = P[D0:D0 + 15]
    c0 = d[0] + d[1] / np.sqrt(q) + d[2] / q + d[3] / q ** 1.5 + d[4] / q ** 2.0
    c2 = d[5] + d[6] / q ** 1.5 + d[7] / q ** 3.0 + d[8] / q ** 4.5 + d[9] / q ** 6.0
    c6 = d[10] + d[11] / q ** 7.0 + d[12] / q ** 7.5 + d[13] / q ** 8.0 + d[14] / q ** 8.5
    return P[SCALAR] * (c0 + c2 * c_l * c_l + c6 * c_l ** 6)


@register_jitable(_nrt=False)
def drag(P, mass, h, p, tas, temp, n):
    """Clean drag [N] (BADA 4 ``CL`` and ``CD`` with HLid 0, LGUP)."""
    mach = tas / np.sqrt(_GAMMA * _R * temp)
    delta = p / _P0
    c_l = 2.0 * mass * _G * n / (delta * _P0 * _GAMMA * mach * mach * P[S])
    m_in = np.minimum(mach, P[M_MAX])
    inside = _cd_clean(P, c_l, m_in)
    lo = _cd_clean(P, c_l, P[M_MAX] - 0.01 + 0.0 * mach)
    hi = _cd_clean(P, c_l, P[M_MAX] + 0.0 * mach)
    over = np.maximum(mach - (P[M_MAX] - 0.01), 0.0) / 0.01
    c_d = where(mach <= P[M_MAX], inside, lo + over ** 1.5 * (hi - lo))
    return 0.5 * delta * _P0 * _GAMMA * mach * mach * P[S] * c_d


# ---------------------------------------------------------------- engines
@register_jitable(_nrt=False)
def _ct_idle(P, delta, mach):
    ct = 0.0 * mach
    for i in range(3):
        for j in range(4):
            ct = ct + P[TI0 + i * 4 + j] * delta ** (j - 1) * mach ** i
    return ct


@register_jitable(_nrt=False)
def _ct_rating(P, b0, c0, kink, delta, theta, mach, dtemp):
    flat = 0.0 * mach
    for i in range(6):
        for j in range(6):
            flat = flat + P[b0 + i * 6 + j] * mach ** j * delta ** i
    theta_t = theta * (1.0 + mach * mach * (_GAMMA - 1.0) / 2.0)
    rated = 0.0 * mach
    for i in range(5):
        for j in range(5):
            rated = rated + P[c0 + i * 5 + j] * mach ** j * theta_t ** i
    for i in range(5, 9):
        for j in range(5):
            rated = rated + P[c0 + i * 5 + j] * mach ** j * delta ** (i - 4)
    dt = where(dtemp <= kink, flat, rated)
    ct = 0.0 * mach
    for i in range(6):
        for j in range(6):
            ct = ct + P[A0I + i * 6 + j] * mach ** j * dt ** i
    return ct


@register_jitable(_nrt=False)
def thrust(P, rating, h, p, tas, temp):
    """Thrust [N] at a rating: 0 MCMB, 1 MCRZ, 2 IDLE (LIDL)."""
    mach = tas / np.sqrt(_GAMMA * _R * temp)
    delta = p / _P0
    if rating == 2:
        ct = _ct_idle(P, delta, mach)
    elif rating == 1:
        ct = _ct_rating(P, B_MCRZ, C_MCRZ, P[KINK_MCRZ], delta, temp / _T0, mach, temp - _t_isa(h))
    else:
        ct = _ct_rating(P, B_MCMB, C_MCMB, P[KINK_MCMB], delta, temp / _T0, mach, temp - _t_isa(h))
    return delta * P[WREF] * ct


@register_jitable(_nrt=False)
def _cf_idle(P, delta, theta, mach):
    cf = 0.0 * mach
    for i in range(3):
        for j in range(3):
            cf = cf + P[FI0 + i * 3 + j] * delta ** j * mach ** i
    return where(P[BF_MDES] > 0.5, cf / delta / np.sqrt(theta), cf / delta)


@register_jitable(_nrt=False)
def _ff_of_cf(P, cf, delta, theta):
    return delta ** P[P_DELTA] * theta ** P[P_THETA] * P[WREF] * _A0 * cf / P[LHV]


@register_jitable(_nrt=False)
def fuel_flow(P, thrust_n, h, p, tas, temp):
    """Fuel flow [kg/s] at a thrust [N] (BADA 4 ``CF`` from ``CT``, not below idle)."""
    mach = tas / np.sqrt(_GAMMA * _R * temp)
    delta = p / _P0
    theta = temp / _T0
    ct = thrust_n / (delta * P[WREF])
    cf = 0.0 * mach
    for i in range(5):
        for j in range(5):
            cf = cf + P[F0 + i * 5 + j] * ct ** j * mach ** i
    return _ff_of_cf(P, np.maximum(cf, _cf_idle(P, delta, theta, mach)), delta, theta)


@register_jitable(_nrt=False)
def idle_fuel_flow(P, h, p, tas, temp):
    """Idle (LIDL) fuel flow [kg/s]."""
    mach = tas / np.sqrt(_GAMMA * _R * temp)
    delta = p / _P0
    theta = temp / _T0
    return _ff_of_cf(P, _cf_idle(P, delta, theta, mach), delta, theta)


@register_jitable(_nrt=False)
def lift_ok(P, mass, p, mach):
    """Is the clean lift coefficient at Mach (load factor 1) at most the BADA 4
    buffet-onset CL_max(M)? (The scalar test :func:`min_mach_by_lift` scans.)"""
    c_l = 2.0 * mass * _G / (p * _GAMMA * mach * mach * P[S])
    return c_l <= (P[BF0] + P[BF0 + 1] * mach + P[BF0 + 2] * mach * mach + P[BF0 + 3] * mach ** 3
                   + P[BF0 + 4] * mach ** 4)


@register_jitable(_nrt=False)
def min_mach_by_lift(P, mass, p):
    """Smallest Mach whose clean-configuration lift coefficient stays below the
    BADA 4 buffet-onset CL_max(M) polynomial (load factor 1); 1.0 if none."""
    hi = 1.0 + 0.0 * p
    found = (0.0 * p) > 1.0
    for k in range(80):
        m = 0.2 + 0.01 * (k + 1)
        c_l = 2.0 * mass * _G / (p * _GAMMA * m * m * P[S])
        cl_max = P[BF0] + P[BF0 + 1] * m + P[BF0 + 2] * m * m + P[BF0 + 3] * m ** 3 + P[BF0 + 4] * m ** 4
        ok = (c_l <= cl_max) & ~found
        hi = where(ok, m, hi)
        found = found | ok
    return hi
