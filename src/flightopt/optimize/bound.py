"""A lower bound on the total cost over a wide space of whole plans: every
route x every cruise level of the template per section x Machs on a grid x
climb laws, final Machs and descents on grids (docs/optimality.md).

The exact label search (:mod:`flightopt.optimize.certify`) keeps, per node,
column and vertical state, the Pareto front of (time, mass); over a wide
space those fronts explode. This search keeps one label per group instead,
an optimistic one: the least cost so far of the group's flights, flown on
with the group's least mass (and earliest time). It is a relaxation, not a
flight, and its least final cost is a lower bound on every plan of the space
when

* the fuel a continuation burns does not decrease with the mass it starts
  with (fuel flow grows with mass at a given level, Mach and temperature, and
  a lighter aircraft's envelope holds a heavier one's: a lighter flight never
  fails where a heavier one flies; checked by the tests on the backends'
  own functions), and
* the fuel on board is not a constraint of the search (dropped: only more
  plans), and the forecast has one time (so the earliest time changes no wind or
  temperature: the bound refuses a multi-time forecast);

and the search saw none of the events that break the argument: a flight
standing for others (marked) that failed (for instance out of fuel: a
lighter flight has less fuel left), a TOD that fell back before a label's
node (the fallback flies one label's own past), the label limit. Each is a
reason the result is not proven, never ignored -- except failures in a
finish (the descent's: a TOD loop that does not converge, no room to
descend): when every failure was one, each counts at a floor of what the
flights it stood for cost (the same finish flown 50 kg lighter when its TOD
loop then settles -- a lighter flight continues at no more cost --, else its
cost so far with no cost to go), and the bound is the least of the finals
and those floors, proven. The monotonicity is the
model's physics, checked on random plans by the tests, not proven. What the
space does not hold (Machs between the grid's, a speed change or step climb
at a change node that reaches the next change node or the EOC: long step
climbs, which good plans use) it says, and nothing is claimed there; so on
long flights this bound is not yet a certificate of the optimiser's answer
(docs/optimality.md).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from flightopt.errors import PlanError
from flightopt.objective import total_cost
from flightopt.optimize import certify

if TYPE_CHECKING:
    from flightopt.simulate.context import SimContext

MACH_STEP = 10          # thousandths: the cruise and final Mach grid
CLIMB = (20, 20)        # CAS kt and Mach thousandths between climb laws
DESCENT = (20, 20)      # Mach thousandths and CAS kt between descents
MAX_LABELS = 20_000_000
MASS_BIN_KG = 0.0       # labels of a group merge within bins this wide [kg] (0: the whole group)


def _grid(lo: int, hi: int, step: int) -> list[int]:
    """lo, lo + step, ... and hi itself (the range's ends always in)."""
    out = list(range(int(lo), int(hi) + 1, int(step)))
    if out[-1] != int(hi):
        out.append(int(hi))
    return out


def wide_space(ctx: SimContext, mach_step: int = MACH_STEP, climb: tuple = CLIMB, descent: tuple = DESCENT,
               levels: tuple[int, int] | None = None, machs: tuple[int, int] | None = None) -> certify.Space:
    """Every cruise level of the template (``levels``: a sub-range, thousands
    of ft) x cruise Machs from the optimiser's lower to upper bound (``machs``:
    a sub-range, thousandths) every ``mach_step`` thousandths, in every
    section; final Machs on the same grid; climb laws every ``climb`` = (kt,
    thousandths) and descents every ``descent`` = (thousandths, kt) over the
    ranges the optimiser draws them from (climb and descent Machs from
    0.70)."""
    from flightopt.optimize import operators as op

    b = op.bounds_for(ctx)
    lo_ft, hi_ft = ctx.scenario.vertical.cruise_alt_ft
    a_lo, a_hi = levels or (int(np.ceil(lo_ft / 1000.0)), int(np.floor(hi_ft / 1000.0)))
    m_lo, m_hi = b.cruise_mach
    if machs is not None:
        if machs[1] < m_lo or machs[0] > m_hi:
            raise PlanError(f"bound: cruise Machs {machs[0] / 1000:.3f}-{machs[1] / 1000:.3f} lie outside the "
                            f"template's {m_lo / 1000:.3f}-{m_hi / 1000:.3f}")
        m_lo, m_hi = max(m_lo, int(machs[0])), min(m_hi, int(machs[1]))
    machs = _grid(m_lo, m_hi, mach_step)
    sec = tuple((a, m) for a in range(a_lo, a_hi + 1) for m in machs)
    K = 1 + len(ctx.scenario.vertical.change_nodes)
    climbs = tuple((c, m) for c in _grid(*b.climb_cas, climb[0])
                   for m in _grid(max(b.climb_mach[0], 700), b.climb_mach[1], climb[1]))
    descents = tuple((m, c) for m in _grid(max(b.descent_mach[0], 700), b.descent_mach[1], descent[0])
                     for c in _grid(*b.descent_cas, descent[1]))
    return certify.Space(climbs=climbs, sections=(sec,) * K, finals=tuple(machs), descents=descents)


@dataclass
class Bound:
    space: certify.Space
    ci: float
    lower_bound_kg: float | None = None     # None: not proven (reasons)
    relaxed_kg: float | None = None         # the search's least final cost, proven or not
    reasons: list = field(default_factory=list)
    stats: dict = field(default_factory=dict)
    wall_s: float = 0.0

    def summary(self, grid, best_kg: float | None = None) -> dict:
        d = {"lower_bound_kg": None if self.lower_bound_kg is None else round(self.lower_bound_kg, 3),
             "proven": self.lower_bound_kg is not None, "not_proven_because": self.reasons,
             "relaxed_kg": None if self.relaxed_kg is None else round(self.relaxed_kg, 3),
             "space": self.space.describe(grid),
             "not_covered": "cruise levels and Machs outside the space's (listed under space); "
                            "Machs between the grid's; climb laws, final Machs and descents between the grids'; "
                            "plans whose manoeuvre at a change node reaches the next change node or more than "
                            "6 segments "
                            f"({self.stats.get('excluded_manoeuvres', 0)} met)",
             "labels": self.stats.get("labels", 0), "wall_s": round(self.wall_s, 3), "stats": self.stats}
        if best_kg is not None and self.lower_bound_kg is not None:
            d["best_kg"] = round(best_kg, 3)
            d["gap_pct"] = round(max(0.0, (best_kg - self.lower_bound_kg) / best_kg * 100.0), 5)
        return d


def unproven(f) -> list[str]:
    """Why the relaxed search ``f`` (a ``certify._search(..., merge=True)``
    result) proves nothing: the events of the module doc it met (empty: none)."""
    reasons = list(f.reasons)
    if f.stats["tod_fallbacks"]:
        reasons.append(f"{f.stats['tod_fallbacks']} finishes fell back to a label's past (its TOD lay before "
                       f"its node): the fallback flies that label's own past, not the flights it stands for")
    return reasons


def unmodelled(ctx: SimContext) -> str | None:
    """What the relaxation does not model in ``ctx`` (None: nothing): a
    forecast of several times, areas with a level band or an active period."""
    if ctx.weather.time_s.size != 1:
        return "needs a forecast of one time (a later flight meets other winds; the relaxation flies the earliest time)"
    if ctx.airspace is not None and ctx.airspace.dynamic.size:
        return "areas with a level band or an active period are not modelled"
    return None


def check_modelled(ctx: SimContext, what: str) -> None:
    """Refuse (PlanError) what the relaxation does not model (:func:`unmodelled`)."""
    why = unmodelled(ctx)
    if why is not None:
        raise PlanError(f"{what}{' ' if why.startswith('needs') else ': '}{why}")


def _failures_at_no_cost(f, out: Bound) -> float:
    """When every failure of a flight standing for others that the search met
    was in a finish (its descent: TOD not converged, ...), each is counted at
    a floor of what every flight it stood for costs: the final cost of the
    same finish flown ``dp_paths.RETRY_DM_KG`` lighter from the same label
    when its TOD loop settles then (a lighter flight continues at no more
    cost: the relaxation's own premise), else the label's cost so far with no
    cost to go (cost only grows along a flight). Those reasons leave
    ``out.reasons`` and the least floor is returned (inf when there were
    none, or when some failure was elsewhere)."""
    from flightopt.optimize import dp

    st = f.stats
    fails = st["marked_fails"] + st["spill_fails"]
    if not fails or fails != st["zone_fails_at_no_cost"] or st["fail_floor_kg"] is None:
        return np.inf
    out.reasons = [r for r in out.reasons if dp.MARKED_FAILS_REASON not in r and dp.SPILL_FAILS_REASON not in r]
    out.stats["failures_at_no_cost"] = {"finishes": int(fails), "floor_kg": round(st["fail_floor_kg"], 3)}
    return float(st["fail_floor_kg"])


def solve(ctx: SimContext, ci: float, space: certify.Space, max_labels: int = MAX_LABELS,
          mass_bin_kg: float = MASS_BIN_KG) -> Bound:
    """The relaxed label search over ``space`` at cost index ``ci``: its least
    final total cost, proven a lower bound or not (see the module doc).
    ``mass_bin_kg``: labels merge only within mass bins this wide (0: all of
    a group), a lighter bin's label pruning a heavier one that costs no less;
    narrower bins, tighter bound, more labels."""
    t0 = time.perf_counter()
    check_modelled(ctx, "bound: the whole-space bound")
    import dataclasses

    from flightopt.simulate import layout as LY

    cf = ctx.cf.copy()
    cf[LY.FUEL0] = np.inf           # the fuel on board dropped: a relaxation (a lighter flight has less left)
    f = certify._search(dataclasses.replace(ctx, cf=cf), ci, space, max_labels, merge=True,
                        mass_bin_kg=mass_bin_kg)
    out = Bound(space, float(ci), stats={**f.stats, "mass_bin_kg": float(mass_bin_kg)}, reasons=unproven(f))
    if f.n_fin:
        out.relaxed_kg = float(np.min(total_cost(f.fuel_kg, f.time_s, float(ci)) + f.avoid_kg))
    elif not f.aborted:
        out.reasons.append("no final: no plan of the space reaches WPT_final")
    floor = _failures_at_no_cost(f, out)
    if not out.reasons and out.relaxed_kg is not None:
        out.lower_bound_kg = min(out.relaxed_kg, floor)
    out.wall_s = time.perf_counter() - t0
    return out
