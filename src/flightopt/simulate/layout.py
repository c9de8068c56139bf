"""The simulator's array layouts: the float and integer configuration
vectors (``cf``, ``ic``), the result vector, the trajectory columns, the
flight phases and the failure reasons. Plain integers, so the compiled
kernels read them as constants; :class:`Reason` is the one list of failure
reasons, produced by the kernels (through the ``WHY_*`` aliases) and printed
by :func:`reason_text`."""

from __future__ import annotations

from enum import IntEnum

# LLVM fast-math flags of the simulator's and the DP's kernels. Only flags whose
# effect is local to one instruction: 'nsz', 'arcp', 'afn'. NOT 'reassoc' and
# 'contract' (FMA fusion): with them the last bits of a result depended on how
# LLVM inlined callees, which differs between a function compiled in this process
# and one loaded from numba's cache, so the first run after a compilation and the
# later runs disagreed in the last bits (measured: 6 of the demo's RTA plans'
# fuel values, about 3e-11 kg) and a seed did not reproduce a run byte for byte.
# No measurable cost in speed (bench simulate 2.73-2.76e+04 plans/s, as before).
# NOT 'nnan'/'ninf' either (NaN marks a point outside the forecast;
# +-inf bounds a single-time forecast's time range).
FAST = {"nsz", "arcp", "afn"}

# float configuration vector
(M0, FUEL0, T0, H0, CAS0, H_END, CAS_END, CI, STEP_ROC, CLIMB_DH, DESC_DH, MAX_DS, ACCEL_ROC, DECEL_ROD, VMO,
 MMO, MAX_ALT, LEVEL0_FT, DV_STEP, TOD_DM, TOD_DT, MAX_ITER, POLICY, MACH_LO, MACH_HI,
 # the template's allowed gene ranges (plan units: ft, kt, Mach), which the CFP keeps corrected plans inside
 ALT_LO_FT, ALT_HI_FT, CLIMB_CAS_LO, CLIMB_CAS_HI, CLIMB_MACH_LO, CLIMB_MACH_HI, DESC_CAS_LO, DESC_CAS_HI,
 DESC_MACH_LO, DESC_MACH_HI, N_CF) = range(36)
# integer configuration vector
(IC_N, IC_SIDE, IC_NW, IC_INIT_NODE, IC_EOC, IC_NCHANGE, IC_NLEVELS, N_IC) = range(8)
# result vector
(R_VALID, R_REASON, R_FUEL, R_TIME, R_TC, R_MASS, R_S_TOC, R_T_TOC, R_S_EOC, R_T_EOC, R_S_TOD, R_T_TOD, R_ITER,
 R_H_TOC, R_WHERE, R_NREC, R_M_TOC, R_EARLY,
 # the first violation of an invalid plan: its stage (ST_*), section (-1 climb, K the final cruise and descent),
 # and the mass, time and altitude there (for the CFP's correction)
 R_STAGE, R_SEC, R_FAIL_M, R_FAIL_T, R_FAIL_H, N_RESULT) = range(24)
# stages of a flight where a plan can fail
ST_NONE, ST_CLIMB, ST_SPEED, ST_STEP, ST_CRUISE, ST_FINAL, ST_DESCENT, ST_OTHER = range(8)
SEC_FINISH = -2          # R_SEC of a failure after the end of cruise (final cruise, descent, totals)
STAGES = ("", "climb", "speed change", "step climb", "cruise", "final cruise", "descent", "flight")
# trajectory columns
(C_T, C_S, C_LAT, C_LON, C_H, C_CAS, C_TAS, C_MACH, C_GS, C_MASS, C_FF, C_PHASE, N_COLS) = range(13)
PH_CLIMB, PH_CRUISE, PH_STEP, PH_ACCEL, PH_DECEL, PH_DESCENT = range(6)
PHASES = ("climb", "cruise", "step_climb", "accel", "decel", "descent")


class Reason(IntEnum):
    """Why a simulated plan is invalid (0: it is valid)."""

    VALID = 0
    SPEED_LIMIT = 1
    CLIMB_MARGIN = 2
    CANNOT_CLIMB = 3
    FUEL = 4
    TOC_LATE = 5
    TOD_EARLY = 6
    TOD_NOT_CONVERGED = 7
    CROSSWIND = 8
    OUTSIDE_FORECAST = 9
    CANNOT_DESCEND = 10
    UNSTABLE_SPEED = 11
    ABOVE_MAX_ALT = 12
    AIRSPACE = 13
    LIFT_LIMIT = 14

    @property
    def text(self) -> str:
        """The reason in words."""
        return _TEXT[self]


_TEXT = {
    Reason.VALID: 'valid',
    Reason.SPEED_LIMIT: 'speed above MMO - 0.01 or VMO - 10 kt',
    Reason.CLIMB_MARGIN: 'no 300 ft/min climb margin at MCRZ thrust, load factor 1.2 (above the ceiling)',
    Reason.CANNOT_CLIMB: 'cannot climb or accelerate as planned with MCMB thrust',
    Reason.FUEL: 'needs more fuel than on board',
    Reason.TOC_LATE: 'top of climb beyond the initial-cruise node',
    Reason.TOD_EARLY: 'top of descent before the end of cruise',
    Reason.TOD_NOT_CONVERGED: 'top-of-descent mass/time iteration did not converge',
    Reason.CROSSWIND: 'cross-wind exceeds the true airspeed',
    Reason.OUTSIDE_FORECAST: 'point outside the forecast coverage',
    Reason.CANNOT_DESCEND: 'cannot descend or decelerate at idle as planned',
    Reason.UNSTABLE_SPEED: 'speed below the minimum-drag speed (unstable)',
    Reason.ABOVE_MAX_ALT: 'above the maximum operating altitude',
    Reason.AIRSPACE: 'enters a closed airspace area',
    Reason.LIFT_LIMIT: "above the wing's lift limit (buffet onset, load factor 1)",
}
#: {code: text}, the same table as a plain dict (kept for callers that index by int)
REASONS = {int(r): r.text for r in Reason}


def reason_text(code: int) -> str:
    """The text of a reason code; 'unknown' for a code that is not one."""
    try:
        return Reason(int(code)).text
    except ValueError:
        return "unknown"


# the kernels' spelling of the reasons (module-level ints: numba freezes them as constants)
WHY_SPEED_LIMIT = int(Reason.SPEED_LIMIT)
WHY_CLIMB_MARGIN = int(Reason.CLIMB_MARGIN)
WHY_CANNOT_CLIMB = int(Reason.CANNOT_CLIMB)
WHY_FUEL = int(Reason.FUEL)
WHY_TOC_LATE = int(Reason.TOC_LATE)
WHY_TOD_EARLY = int(Reason.TOD_EARLY)
WHY_TOD_NOT_CONVERGED = int(Reason.TOD_NOT_CONVERGED)
WHY_CROSSWIND = int(Reason.CROSSWIND)
WHY_OUTSIDE_FORECAST = int(Reason.OUTSIDE_FORECAST)
WHY_CANNOT_DESCEND = int(Reason.CANNOT_DESCEND)
WHY_UNSTABLE_SPEED = int(Reason.UNSTABLE_SPEED)
WHY_ABOVE_MAX_ALT = int(Reason.ABOVE_MAX_ALT)
WHY_AIRSPACE = int(Reason.AIRSPACE)
WHY_LIFT_LIMIT = int(Reason.LIFT_LIMIT)
