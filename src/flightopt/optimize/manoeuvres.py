"""Every gene of a plan over its whole range, one at a time: every climb law
(CAS x Mach) and every descent law (Mach x CAS) the optimiser may draw, each
section's Mach and the final Mach over the whole cruise-Mach range, each
section's level over every level its neighbours allow (altitudes never
decreasing), at the template's own step (1 kt, 0.001, 1,000 ft), each flown
with the rest of the plan fixed (route included).

``optimize --certify`` proves the answer over a box around it with the
answer's descent (:mod:`flightopt.optimize.certify_wide`); carrying every
descent through the box's search is too dear (each is flown at every
finish), and the box is a neighbourhood. This check does not cover the box
x the other values, but each gene's whole range: when it finds nothing
cheaper, no single gene changed alone -- however far -- improves the plan.
About 63,000 plans on demo, each flown from the section its gene opens
(``simulate.simulate_from``): 1-3 s.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from flightopt import simulate
from flightopt.plan import V_CLIMB_CAS, V_CLIMB_MACH, v_alt, v_descent_cas, v_descent_mach, v_final_mach, v_mach, \
    v_sections

if TYPE_CHECKING:
    from flightopt.simulate.context import SimContext


def _sweep(ctx, ci: float, lat: np.ndarray, vert: np.ndarray, genes: tuple, values: list, cost: float) -> dict:
    """Rows of ``vert`` with the ``genes`` set to each tuple of ``values``,
    flown with ``lat``: the count, how many are valid, the least total cost,
    its values and whether it is cheaper than ``cost``."""
    rows = np.repeat(vert[None, :], len(values), axis=0)
    rows[:, list(genes)] = np.asarray(values, dtype=np.int64).reshape(len(values), len(genes))
    r = simulate.simulate_from(lat, vert, rows, ctx, ci=ci)       # each flown from the gene's section on: the same bits
    c = np.where(r["valid"], r["total_cost_kg"], np.inf)
    k = int(np.argmin(c))
    return {"plans": int(rows.shape[0]), "valid": int(r["valid"].sum()), "best_kg": round(float(c[k]), 3),
            "best": [int(x) for x in rows[k, list(genes)]], "cheaper": bool(c[k] < cost - 1e-6)}


def _pairs(r0: tuple, r1: tuple) -> list:
    return [(a, b) for a in range(r0[0], r0[1] + 1) for b in range(r1[0], r1[1] + 1)]


def _merge(parts: list) -> dict:
    """One entry for several sweeps of a kind (per section): their counts
    summed, the least cost, which section gave it and its value."""
    k = min(range(len(parts)), key=lambda q: parts[q]["best_kg"])
    return {"plans": sum(p["plans"] for p in parts), "valid": sum(p["valid"] for p in parts),
            "best_kg": parts[k]["best_kg"], "best": [k + 1, *parts[k]["best"]],
            "cheaper": any(p["cheaper"] for p in parts)}


def whole_range(ctx: SimContext, ci: float, lat: np.ndarray, vert: np.ndarray, cost: float) -> dict:
    """The check of the module doc for the plan (encoded ``lat``, ``vert``)
    of total cost ``cost`` [kg] at ``ci``. Per kind its plans, valid plans,
    least total cost, the values giving it (climb: [CAS kt, Mach x1000];
    descent: [Mach x1000, CAS kt]; section_mach: [section, Mach x1000];
    final_mach: [Mach x1000]; section_level: [section, level / 1000 ft])
    and whether it is cheaper; ``proven``: what that shows."""
    from flightopt.optimize import operators as op

    nctx = ctx.with_policy("ncfp")
    lat = np.asarray(lat, dtype=np.int64)
    vert = np.asarray(vert, dtype=np.int64)
    K = v_sections(vert.size)
    bd = op.bounds_for(ctx)
    lo_ft, hi_ft = ctx.scenario.vertical.cruise_alt_ft
    a_lo, a_hi = int(np.ceil(lo_ft / 1000.0)), int(np.floor(hi_ft / 1000.0))
    machs = [(m,) for m in range(bd.cruise_mach[0], bd.cruise_mach[1] + 1)]
    alts = [int(vert[v_alt(K, k)]) for k in range(K)]
    out = {"climb": _sweep(nctx, ci, lat, vert, (V_CLIMB_CAS, V_CLIMB_MACH), _pairs(bd.climb_cas, bd.climb_mach),
                           cost),
           "descent": _sweep(nctx, ci, lat, vert, (v_descent_mach(K), v_descent_cas(K)),
                             _pairs(bd.descent_mach, bd.descent_cas), cost),
           "section_mach": _merge([_sweep(nctx, ci, lat, vert, (v_mach(K, k),), machs, cost) for k in range(K)]),
           "final_mach": _sweep(nctx, ci, lat, vert, (v_final_mach(K),), machs, cost),
           "section_level": _merge([_sweep(nctx, ci, lat, vert, (v_alt(K, k),),
                                           [(a,) for a in range(alts[k - 1] if k else a_lo,
                                                                (alts[k + 1] if k + 1 < K else a_hi) + 1)], cost)
                                    for k in range(K)])}
    cheaper = [k for k, v in out.items() if v["cheaper"]]
    out["proven"] = ("with the rest of the plan fixed, no climb law, descent law, section Mach, final Mach or "
                     "section level of the whole ranges (every 1 kt, 0.001 and 1,000 ft) is cheaper, each changed "
                     "alone" if not cheaper else
                     f"cheaper with one gene changed alone ({', '.join(cheaper)}: best): the plan is not optimal "
                     "over that gene's range")
    return out
