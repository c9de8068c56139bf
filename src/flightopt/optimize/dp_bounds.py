"""Areas with a level band or an active period in the routing-grid DP and the
certificates (docs/constraints.md, docs/optimality.md).

Whether such an area binds a plan depends on the flown profile (the level
and the time at which the plan is inside the polygon), which the label
search's dominance does not see (an earlier label can meet an area that a
later one misses). Rather than model them approximately, the search is run on
two problems that bracket the constrained one:

* the *relaxed* problem drops them: every plan that respects the areas is a
  plan of it, at no more cost (avoid costs are >= 0), so its optimum is a
  **lower bound** on the constrained optimum;
* the *restricted* problem applies them at every level and always (closed:
  their footprint is never entered; avoid: their cost always paid): every
  plan of it respects the areas, at no less cost there, so its optimum, flown
  with the real areas, is a valid plan.

Both optima are flown with the real areas; the better valid one is the
answer and an **upper bound**. When the relaxed optimum itself respects the
areas at no extra cost (a band the optimum overflies, a closure that ends
before it passes), lower and upper bound meet: the answer is certified
optimal. Otherwise the gap between them is reported, not hidden.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from flightopt.simulate.context import SimContext

EQUAL_KG = 1e-6          # bounds this close are equal (the re-simulation agrees to 1e-6 kg)


def split(ctx: SimContext) -> tuple[SimContext, SimContext] | None:
    """(relaxed context, restricted context) when ``ctx``'s airspace has an
    area with a level band or an active period, else None."""
    sp = ctx.airspace
    if sp is None or sp.dynamic.size == 0:
        return None
    return dataclasses.replace(ctx, airspace=sp.relaxed()), dataclasses.replace(ctx, airspace=sp.restricted())


def dynamic_names(ctx: SimContext) -> str:
    """The areas with a level band or an active period, as labels."""
    sp = ctx.airspace
    return ", ".join(sp.areas[int(a)].label() for a in sp.dynamic)


def fly(ctx: SimContext, rows: list, ci: float, window=None) -> tuple[int | None, float, dict | None]:
    """Fly candidate plans (encoded (lat row, vert row) pairs, None skipped)
    with ``ctx``'s real areas: (index of the best valid one or None, its
    objective, the simulator's results). Objective: total cost at ``ci``, or
    with ``window`` (a Windows of one window) fuel + avoid cost of a plan
    arriving inside it."""
    from flightopt import simulate

    idx = [k for k, r in enumerate(rows) if r is not None]
    if not idx:
        return None, float("inf"), None
    lat = np.array([rows[k][0] for k in idx], dtype=np.int64)
    vert = np.array([rows[k][1] for k in idx], dtype=np.int64)
    r = simulate.simulate_many(lat, vert, ctx.with_policy("ncfp"), ci=float(ci))
    if window is None:
        obj = np.where(r["valid"], r["total_cost_kg"], np.inf)
    else:
        obj = np.where(r["valid"] & (window.index(r["time_s"]) == 0), r["fuel_kg"] + r["airspace_kg"], np.inf)
    q = int(np.argmin(obj))
    if not np.isfinite(obj[q]):
        return None, float("inf"), r
    return idx[q], float(obj[q]), {k: (v[q] if isinstance(v, np.ndarray) else v) for k, v in r.items()}


def meets(lower: float | None, best: float) -> bool:
    """Do a proven lower bound and a found plan's value meet?"""
    return lower is not None and np.isfinite(best) and best <= lower + EQUAL_KG


def gap_reason(ctx: SimContext, lower: float | None, best: float) -> str:
    """Why a result under level-band / timed areas is not certified."""
    names = dynamic_names(ctx)
    if not np.isfinite(best):
        return (f"areas with a level band or an active period ({names}): neither the optimum without them nor the "
                f"optimum avoiding their footprint at every level and always respects them")
    if lower is None:
        return f"areas with a level band or an active period ({names}): the search without them is not certified"
    return (f"areas with a level band or an active period ({names}): the optimum without them "
            f"({lower:,.3f} kg, a lower bound) does not respect them; the best plan that does costs {best:,.3f} kg "
            f"(gap {(best - lower) / best * 100.0:.4f} %)")
