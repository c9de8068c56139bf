"""``rta --certify``: a certificate per arrival window, over the space
around that window's plan (:func:`flightopt.optimize.certify.default_space`,
with the climb laws around the plan's: :data:`CLIMB_STEPS`).

For window k the label search over space_k gives every (arrival, fuel)
final no plan of space_k beats in both; the least fuel arriving by the
window's end is a lower bound for every plan of space_k inside the window
(a plan arriving earlier than the window's start is still a plan arriving
by its end, so the bound is a relaxation, never too high). The best plan of
space_k inside the window replaces the window's plan when it burns less.
The gap is (best - lower bound) / best: 0 when the least-fuel plan arriving
by the window's end arrives inside it, which is the rule on the fast side of
the minimum-fuel flight time; later windows (slower than the least-fuel
speed) get a gap, the certificate saying by how much it could be off. The
search runs by branch and bound below the window's plan where that applies
(:func:`flightopt.optimize.certify_wide.solve_window`), else -- or when that
is not certified -- as the plain label search.
"""

from __future__ import annotations

import dataclasses
import time
from typing import TYPE_CHECKING, Callable

import numpy as np

from flightopt.optimize import certify, certify_wide

if TYPE_CHECKING:
    from flightopt.optimize.rta import RTAResult
    from flightopt.simulate.context import SimContext

CLIMB_STEPS = 4     # the climb laws of each window's space: CAS and Mach +- this many kt / thousandths (they cost little)


def _window(ctx: SimContext, space, one, lat, vert, fuel_kg: float, max_labels: int) -> tuple:
    """One window's certificate: by branch and bound below its plan where it
    applies; when that is not exact (e.g. a flight that had pruned another
    failed later; its lower bound then, if any, the backward pass's, with a
    gap), also by the plain label search, whose result is kept when it is
    exact or finds the cheaper plan."""
    if not certify_wide.applies(ctx):
        (b,), stats, reasons = certify.solve_windows(ctx, space, one, max_labels=max_labels, candidates=[(lat, vert)])
        return b, stats, reasons
    b, stats, reasons = certify_wide.solve_window(ctx, space, one, fuel_kg, max_labels=max_labels)
    if not reasons and "lower_bound_from" not in stats:
        return b, stats, reasons
    (p,), pstats, preasons = certify.solve_windows(ctx, space, one, max_labels=max_labels, candidates=[(lat, vert)])
    tried = {"branch_and_bound": {"labels": stats["labels"],
                                  "not_certified_because": reasons or stats["search_not_exact_because"]}}
    if not preasons:
        return p, {**pstats, "method": "label search", **tried}, preasons
    searched = {"label_search": {"labels": pstats["labels"], "not_certified_because": preasons}}
    if not reasons:                     # the backward pass's bound, and the better of the two plans
        if p.best_kg is not None and (b.best_kg is None or p.best_kg < b.best_kg):
            b = dataclasses.replace(b, best_kg=p.best_kg, lat=p.lat, vert=p.vert, time_s=p.time_s)
        return b, {**stats, **searched}, reasons
    if b.best_kg is None or (p.best_kg is not None and p.best_kg <= b.best_kg):
        return p, {**pstats, "method": "label search", **tried}, preasons
    return b, {**stats, **searched}, reasons + preasons


def certify_windows(ctx: SimContext, res: RTAResult, *, max_labels: int = certify.MAX_LABELS,
                    deadline: float | None = None, on_window: Callable[[int], None] | None = None) -> dict:
    """Certify every filled window of ``res`` (in place: a window whose space
    holds a plan inside it with less fuel takes that plan). Returns the
    ``certificate`` part of summary.json: per window the lower bound, best,
    gap, the incumbent (the search's fuel) and the search's size; windows not
    reached before ``deadline`` (perf_counter) are listed as not attempted."""
    t0 = time.perf_counter()
    W = res.windows
    rows = []
    interrupted = False
    describe = None
    for k in range(W.n):
        row = {"k": k, "incumbent_kg": None, "lower_bound_kg": None, "best_kg": None, "gap_pct": None,
               "certified": False}
        if not res.filled[k]:
            row["not_certified_because"] = ["window not filled"]
            rows.append(row)
            continue
        interrupted = interrupted or (deadline is not None and time.perf_counter() > deadline)
        b = None
        if not interrupted:
            tk = time.perf_counter()
            vert = res.ts_vert[k].astype(np.int64)
            space = certify.default_space(ctx, vert, climb_steps=CLIMB_STEPS)
            one = W.one(int(k))
            try:
                b, stats, reasons = _window(ctx, space, one, res.ts_lat[k], vert, float(res.ts_fuel[k]), max_labels)
            except KeyboardInterrupt:          # Ctrl-C: the windows certified so far are kept
                interrupted = True
        if b is None:
            row["not_certified_because"] = ["not attempted: interrupted"]
            row["incumbent_kg"] = round(float(res.ts_fuel[k]), 3)
            rows.append(row)
            continue
        incumbent = float(res.ts_fuel[k])
        row.update(b.summary(), incumbent_kg=round(incumbent, 3), incumbent_in_space=space.contains(vert),
                   not_certified_because=reasons, labels=stats["labels"], vertical_plans=space.vertical_plans(),
                   wall_s=round(time.perf_counter() - tk, 3),
                   **{k: stats[k] for k in ("lower_bound_from", "search_not_exact_because") if k in stats})
        if b.best_kg is not None and b.best_kg < incumbent - 1e-9:
            res.ts_fuel[k] = b.best_kg
            res.ts_lat[k] = b.lat.astype(res.ts_lat.dtype)
            res.ts_vert[k] = b.vert.astype(res.ts_vert.dtype)
            res.ts_time[k] = b.time_s
            row["improved_kg"] = round(incumbent - b.best_kg, 3)
        describe = describe or space.describe(ctx.grid)
        rows.append(row)
        if on_window is not None:
            on_window(k)
    gaps = [r["gap_pct"] for r in rows if r["certified"] and r["gap_pct"] is not None]
    return {"objective": "minimum fuel per arrival window",
            "space": "per window: every route x the window's plan with each section's altitude +-1,000 ft and Mach "
                     f"+-0.002, the final Mach +-0.002, every climb law within +-{CLIMB_STEPS} kt and "
                     f"+-0.{CLIMB_STEPS:03d} of its (every 1 kt and 0.001; its descent); e.g. window "
                     f"{next((r['k'] for r in rows if 'labels' in r), '-')}: {describe}",
            "bound": "lower_bound_kg = least fuel of any plan of the window's space arriving by the window's end",
            "windows_certified": len(gaps), "max_gap_pct": max(gaps) if gaps else None,
            "windows_improved": sum(1 for r in rows if "improved_kg" in r), "interrupted": interrupted,
            "wall_s": round(time.perf_counter() - t0, 3), "windows": rows}

