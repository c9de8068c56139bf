"""The climb and the descent over their whole ranges, one at a time: every
climb law (CAS x Mach) and every descent law (Mach x CAS) the optimiser may
draw, at the template's own step (1 kt, 0.001), each flown with the rest of
a plan fixed (route, levels and Machs of every section, final Mach).

``optimize --certify`` proves the answer over a box around it with the
answer's descent (:mod:`flightopt.optimize.certify_wide`); carrying every
descent through the box's search is too dear (each is flown at every
finish). This check does not cover the box x the other laws, but it covers
each law's whole range, not a neighbourhood: when it finds nothing cheaper,
no other climb law and no other descent, alone, improves the plan. About
30,000 plans per law on the optimiser's ranges, a few seconds.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from flightopt import simulate
from flightopt.plan import V_CLIMB_CAS, V_CLIMB_MACH, v_descent_cas, v_descent_mach, v_sections

if TYPE_CHECKING:
    from flightopt.simulate.context import SimContext


def _law(ctx, ci: float, lat: np.ndarray, vert: np.ndarray, genes: tuple, ranges: tuple, cost: float) -> dict:
    """Every pair of the two ``genes`` over their ``ranges`` (encoded units,
    both ends in) flown with the rest of (lat, vert): the count, how many are
    valid, the least total cost and its law."""
    a, b = (np.arange(lo, hi + 1) for lo, hi in ranges)
    A, B = np.meshgrid(a, b, indexing="ij")
    rows = np.repeat(vert[None, :], A.size, axis=0)
    rows[:, genes[0]], rows[:, genes[1]] = A.ravel(), B.ravel()
    r = simulate.simulate_many(np.repeat(lat[None, :], rows.shape[0], axis=0), rows, ctx, ci=ci)
    c = np.where(r["valid"], r["total_cost_kg"], np.inf)
    k = int(np.argmin(c))
    return {"laws": int(rows.shape[0]), "valid": int(r["valid"].sum()), "best_kg": round(float(c[k]), 3),
            "best_law": [int(rows[k, genes[0]]), int(rows[k, genes[1]])], "cheaper": bool(c[k] < cost - 1e-6)}


def whole_range(ctx: SimContext, ci: float, lat: np.ndarray, vert: np.ndarray, cost: float) -> dict:
    """The check of the module doc for the plan (encoded ``lat``, ``vert``)
    of total cost ``cost`` [kg] at ``ci``: per law its count, valid count,
    least total cost and law (climb: [CAS kt, Mach x1000]; descent: [Mach
    x1000, CAS kt]) and whether it is cheaper; ``proven``: what that shows."""
    from flightopt.optimize import operators as op

    nctx = ctx.with_policy("ncfp")
    lat = np.asarray(lat, dtype=np.int64)
    vert = np.asarray(vert, dtype=np.int64)
    K = v_sections(vert.size)
    bd = op.bounds_for(ctx)
    out = {"climb": _law(nctx, ci, lat, vert, (V_CLIMB_CAS, V_CLIMB_MACH), (bd.climb_cas, bd.climb_mach), cost),
           "descent": _law(nctx, ci, lat, vert, (v_descent_mach(K), v_descent_cas(K)),
                           (bd.descent_mach, bd.descent_cas), cost)}
    cheaper = [k for k in ("climb", "descent") if out[k]["cheaper"]]
    out["proven"] = ("with the rest of the plan fixed, no climb law and no descent law of the whole ranges "
                     "(every 1 kt and 0.001) is cheaper" if not cheaper else
                     f"a cheaper {' and a cheaper '.join(cheaper)} law exists with the rest of the plan fixed "
                     "(best_law): the plan is not optimal over that law's range")
    return out
