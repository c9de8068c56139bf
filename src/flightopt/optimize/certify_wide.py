"""The exact optimum over a wide space of whole plans, by branch and bound:
the certificate's label search (:mod:`flightopt.optimize.certify`) with every
label whose cost so far plus a lower bound of its cost to go passes an upper
bound (the optimiser's answer) dropped.

The cost-to-go bounds come from two passes over the space before the search:

1. the relaxation of :mod:`flightopt.optimize.bound` forward: per node,
   column and vertical state (a *group*) the least mass, earliest time and
   least cost so far of any flight of the space there;
2. backward (:mod:`flightopt.optimize.dp_togo`): from the EOC on, one label
   per group at the EOC, its cost so far counted from 0, and the relaxation's
   search on to WPT_final (TOD fallbacks back to the EOC included; flights
   merged only with flights of the same EOC label), each EOC group bounded by
   the least final cost through its label -- twice, the second time from the
   masses the first bounds give; a flight of the zone that fails where a
   heavier one it stands for might not (the descent's failures: a TOD that
   does not converge, ...) bounds its EOC label's group, and the groups of
   its column and cruise state, by 0 instead (true of every flight); then
   node by node towards the start, one label per group, flown from the
   least mass a flight of the group can have and still end below the upper
   bound (its least mass in the
   relaxation, or its cost so far at its earliest time plus its cost to go,
   the bound of a first flight), its bound the least over its steps of what
   the step costs plus the bound of the group it reaches. A step that fails
   for this lighter flight with a reason a heavier one might not meet (fuel,
   the descent's) counts at no cost. A group no plan below the upper bound
   passes (its least cost so far in the relaxation plus a bound of its cost
   to go above it) is not flown: its bound is inf, which prunes exactly what
   no such plan needs.

The bounds are lower bounds when a lighter flight continues at no more cost
(fuel burn grows with mass) -- the physics of the whole-space relaxation
(:mod:`flightopt.optimize.bound`, checked in its tests). Every plan of the
space cheaper than the upper bound keeps all its labels, so the search's best
final, or the upper bound when none is cheaper, is a lower bound of the space
and the best plan of the space is found when it is cheaper: the certificate
is *exact*. When the search is not (a flight that pruned a lighter one
failed later, near the envelope: the climb margin near the ceiling, unstable
speed at slow Machs), it is run again with the bounds already made, a label
pruned only by a no heavier one (no later, of no more cost so far): no
pruning then rests on a heavier flight, and the bounds keep the labels few
(on demo's every level x Mach +-0.002: 0.96 M labels, 5 s, against the
passes' 5 min). When that one is not exact either (or passes the label
limit), the backward pass's bound at the start still bounds every plan of
the space from below (it does not rest on the search's pruning): an arrival
window's certificate then has that bound and a gap. The certificate needs
the forecast of one time (the bounds fly the earliest time) and no areas
with a level band or an active period.
"""

from __future__ import annotations

import dataclasses
import time
from typing import TYPE_CHECKING

import numpy as np

from flightopt.objective import total_cost
from flightopt.optimize import bound, certify
from flightopt.optimize.dp_paths import F_VIRTUAL, L_AV, L_FLAG, L_FM, L_I, L_J, L_M, L_ST, L_T, NO_TOGO
from flightopt.simulate import layout as LY

if TYPE_CHECKING:
    from flightopt.simulate.context import SimContext

UB_TOL_KG = 1.0     # labels up to this above the upper bound are kept (the simulator's TOD loop converges to 1 kg)
# the pruning of the search run again when a heavier pruning flight failed later (solve)
LIGHTER_ONLY = ("only by a flight no heavier, no later and of no more cost so far (searched again: a flight that "
                "had pruned a lighter one failed later)")


@dataclasses.dataclass
class WideCertificate:
    """The result: ``lower_bound_kg`` (None: nothing proven) -- the search's
    when it is exact (``exact``), else the backward bound's when that is
    proven; the best plan of the space found below the upper bound (``lat``,
    ``vert``, ``best_kg``; None: none cheaper); the backward bound
    (``root_bound_kg``), why the backward bound (``reasons``) or the search
    (``search_reasons``) proves nothing, and statistics per pass."""

    space: certify.Space
    ci: float
    upper_bound_kg: float
    lower_bound_kg: float | None = None
    exact: bool = False
    root_bound_kg: float | None = None
    best_kg: float | None = None
    lat: np.ndarray | None = None
    vert: np.ndarray | None = None
    reasons: list = dataclasses.field(default_factory=list)
    search_reasons: list = dataclasses.field(default_factory=list)
    stats: dict = dataclasses.field(default_factory=dict)
    wall_s: float = 0.0

    def summary(self, grid) -> dict:
        lb = self.lower_bound_kg
        best = self.upper_bound_kg if self.best_kg is None else min(self.best_kg, self.upper_bound_kg)
        return {"lower_bound_kg": None if lb is None else round(lb, 3), "proven": lb is not None,
                "exact": self.exact, "not_proven_because": self.reasons,
                "not_exact_because": self.search_reasons, "upper_bound_kg": round(self.upper_bound_kg, 3),
                "best_kg": round(best, 3), "found_better": self.best_kg is not None
                and self.best_kg < self.upper_bound_kg - UB_TOL_KG,
                "gap_pct": None if lb is None else round(max(0.0, (best - lb) / best * 100.0), 5),
                "backward_bound_kg": None if self.root_bound_kg is None else round(self.root_bound_kg, 3),
                "space": self.space.describe(grid),
                "pruning": (f"the search {LIGHTER_ONLY}" if "first_search" in self.stats else certify.PRUNING),
                "bounds": "cost to go bounded from below by flights no heavier than any flight of their group that "
                          "can end below the upper bound (a lighter flight continues at no more cost)",
                "wall_s": round(self.wall_s, 3), "stats": self.stats}


def _groups(ctx: SimContext, space: certify.Space, f) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per (node, column, vertical state) the least mass, earliest time and
    least cost so far of the relaxation's labels (inf where it has none)."""
    g = ctx.grid
    n_fm = len(space.finals)
    n_vs = f.arrays[1].shape[0] * (n_fm + 1)
    lab = f.lab[:f.stats["labels"]]
    lab = lab[(lab[:, L_FLAG].astype(np.int64) & F_VIRTUAL) == 0]
    idx = (lab[:, L_I].astype(np.int64), lab[:, L_J].astype(np.int64),
           lab[:, L_ST].astype(np.int64) * (n_fm + 1) + lab[:, L_FM].astype(np.int64) + 1)
    mlo = np.full((g.n_seg + 1, 2 * g.side + 1, n_vs), np.inf)
    tlo = np.full_like(mlo, np.inf)
    np.minimum.at(mlo, idx, lab[:, L_M])
    np.minimum.at(tlo, idx, lab[:, L_T])
    glo = np.full_like(mlo, np.inf)
    np.minimum.at(glo, idx, total_cost(ctx.cf[LY.M0] - lab[:, L_M], lab[:, L_T] - ctx.cf[LY.T0], f.cf[LY.CI])
                  + lab[:, L_AV])
    return mlo, tlo, glo


def _bounds(ctx: SimContext, ci: float, space: certify.Space, ub: float, max_labels: int,
            out: WideCertificate) -> np.ndarray | None:
    """The two passes before the search (the module doc): the cost-to-go
    bounds ``hc`` below ``ub``, their statistics, reasons and backward bound
    written into ``out``; None when the relaxation passed ``max_labels``."""
    bound.check_modelled(ctx, "certify: the branch-and-bound certificate")
    cf = ctx.cf.copy()
    cf[LY.FUEL0] = np.inf                       # the bounds drop the fuel on board (more plans, lower bounds)
    relaxed = dataclasses.replace(ctx, cf=cf)
    t = time.perf_counter()
    f = certify._search(relaxed, ci, space, max_labels, merge=True)
    out.stats["relaxation"] = {**f.stats, "wall_s": round(time.perf_counter() - t, 3)}
    if f.aborted:
        out.reasons.append(f"the relaxation passed {max_labels:,} labels")
        out.search_reasons.append("not run")
        return None
    # the least masses, earliest times and least costs so far are the relaxation's: proven only when it is
    out.reasons += [f"the relaxation the bounds start from: {r}" for r in bound.unproven(f)]
    mlo, tlo, glo = _groups(ctx, space, f)
    del f
    hc = np.zeros_like(mlo)
    t = time.perf_counter()
    b = certify._search(relaxed, ci, space, 0, merge=True, togo=(1, hc, mlo, tlo, glo, ub))
    out.stats["backward"] = {"expansions": b.stats["expansions"], "zone_labels": b.stats["labels"],
                             "failed_steps_at_no_cost": b.stats["marked_fails"] - b.stats["zone_fails"],
                             "zone_fails": b.stats["zone_fails"], "finishes": b.stats["finishes"],
                             "zone_fails_at_no_cost": b.stats["zone_fails_at_no_cost"],
                             "wall_s": round(time.perf_counter() - t, 3)}
    out.root_bound_kg = min(b.stats["root_bound_kg"], out.upper_bound_kg)
    if b.stats["zone_fails"]:
        out.reasons.append(f"{b.stats['zone_fails']} flights standing for others failed in the search from the "
                           f"EOC (its bounds are not proven)")
    return hc


def solve_window(ctx: SimContext, space: certify.Space, window, incumbent_kg: float,
                 max_labels: int = certify.MAX_LABELS) -> tuple:
    """``rta --certify``'s certificate of one arrival window (``window``: a
    one-window Windows) by branch and bound below ``incumbent_kg``, the
    fuel (+ avoid cost) of a plan of ``space`` inside the window: the bounds
    of minimum fuel to go (CI 0; they hold for every plan, whenever it
    arrives), then the windows' label search (pruning by time and mass only)
    dropping every label whose fuel so far plus its bound passes the
    incumbent (+1 kg). As :func:`flightopt.optimize.certify.solve_windows`:
    (its WindowBound, the search's statistics with every pass's, the reasons
    nothing is certified). When the bounds are proven but the search is not
    exact, the window's lower bound is the backward pass's (the least fuel of
    any plan of the space): certified, with the gap to the best plan kept."""
    ub = float(incumbent_kg) + UB_TOL_KG
    out = WideCertificate(space, 0.0, float(incumbent_kg))
    hc = _bounds(ctx, 0.0, space, ub, max_labels, out)
    if hc is None:
        return (certify.WindowBound(float(window.lo[0]), float(window.hi[0]), None, None, None, None, False),
                {"labels": 0, "passes": out.stats}, out.reasons)
    t = time.perf_counter()
    e = certify._search(ctx, 0.0, space, max_labels, togo=(0, hc, NO_TOGO, NO_TOGO, NO_TOGO, ub))
    out.stats["search"] = {**e.stats, "wall_s": round(time.perf_counter() - t, 3)}
    reasons = out.reasons + list(e.reasons)
    (b,) = certify.windows_of(e, window, not reasons, cap_kg=ub)
    stats = {**e.stats, "method": "branch and bound below the window's plan", "passes": out.stats}
    if reasons and not out.reasons and out.root_bound_kg is not None and np.isfinite(out.root_bound_kg):
        # the search is not exact (a flight that had pruned another failed later: near a TOD that jumps with the
        # mass), but the backward pass's bound is proven and does not rest on the search's pruning: no plan of the
        # space burns less than it, whenever it arrives -- a lower bound for the window too, with a gap
        b = dataclasses.replace(b, lower_bound_kg=float(out.root_bound_kg), certified=True)
        stats.update(lower_bound_from="the backward pass's bound: the least fuel of any plan of the space, "
                                      "whenever it arrives", search_not_exact_because=reasons)
        reasons = []
    return b, stats, reasons


def solve(ctx: SimContext, ci: float, space: certify.Space, upper_bound_kg: float,
          max_labels: int = certify.MAX_LABELS) -> WideCertificate:
    """The branch-and-bound certificate over ``space`` at cost index ``ci``
    below ``upper_bound_kg`` (the total cost of a valid plan, e.g. the
    optimiser's answer); see the module doc."""
    t0 = time.perf_counter()
    ub = float(upper_bound_kg) + UB_TOL_KG
    out = WideCertificate(space, float(ci), float(upper_bound_kg))
    hc = _bounds(ctx, ci, space, ub, max_labels, out)
    if hc is None:
        out.wall_s = time.perf_counter() - t0
        return out
    t = time.perf_counter()
    e = certify._search(ctx, ci, space, max_labels, cost_dom=True, togo=(0, hc, NO_TOGO, NO_TOGO, NO_TOGO, ub))
    out.stats["search"] = {**e.stats, "wall_s": round(time.perf_counter() - t, 3)}
    if e.reasons and not e.aborted and not out.reasons:       # (with unproven bounds nothing would be exact)
        # a flight that had pruned a lighter one failed later (the climb margin near the ceiling): the search
        # again with the bounds already made, pruning only by lighter-or-equal flights of no more cost so far
        t = time.perf_counter()
        e2 = certify._search(ctx, ci, space, max_labels, cost_dom=2, togo=(0, hc, NO_TOGO, NO_TOGO, NO_TOGO, ub))
        again = {**e2.stats, "wall_s": round(time.perf_counter() - t, 3), "pruning": LIGHTER_ONLY}
        if not e2.reasons:
            out.stats["first_search"] = {**out.stats["search"], "reasons": list(e.reasons)}
            out.stats["search"] = again
            e = e2
        else:
            out.stats["search_by_lighter_only"] = {**again, "reasons": list(e2.reasons)}
    out.search_reasons = list(e.reasons)
    if e.n_fin:
        cost = total_cost(e.fuel_kg, e.time_s, float(ci)) + e.avoid_kg
        k = int(np.argmin(cost))
        if cost[k] < ub:
            out.lat, out.vert, r = e.plan(k, ci)
            out.best_kg = float(r["total_cost_kg"][0])
    if not out.reasons and not out.search_reasons:
        out.exact = True
        out.lower_bound_kg = min(out.upper_bound_kg, out.best_kg if out.best_kg is not None else np.inf)
    elif not out.reasons:
        out.lower_bound_kg = out.root_bound_kg
    out.wall_s = time.perf_counter() - t0
    return out


# optimize --certify's spaces around the answer, smallest first: levels fixed, +-1,000 ft, +-2,000 ft (Mach
# +-0.002), then +-2,000 ft and Mach +-0.004 (every 0.002)
LADDER = ({"alt_levels": 0}, {"alt_levels": 1}, {"alt_levels": 2}, {"alt_levels": 2, "mach_steps": 2})
# by branch and bound, one more: every level within +-2,000 ft x every Mach within +-0.004 (every 0.001: a box of
# the template's own steps with no holes), in every section and the final Mach, x every climb law within +-4 kt
# and +-0.004 of the answer's (every 1 kt and 0.001; the climbs merge at the first node after the TOC, so they
# cost little: the descents, searched at every finish, would multiply the backward pass's zone)
LADDER_BB = LADDER + ({"alt_levels": 2, "mach_steps": 4, "mach_step": 1, "climb_steps": 4},)


def applies(ctx: SimContext) -> bool:
    """Does the branch-and-bound certificate model the scenario (a forecast
    of one time, no areas with a level band or an active period)?"""
    return bound.unmodelled(ctx) is None


def solve_space(ctx: SimContext, ci: float, space: certify.Space, row: np.ndarray, lat: np.ndarray | None,
                incumbent_kg: float | None, max_labels: int = certify.MAX_LABELS) -> certify.Certificate:
    """The certificate of ``space`` (which holds the answer ``lat``, ``row``
    of total cost ``incumbent_kg``): by branch and bound below the answer
    where it applies, else by the plain label search; as a
    :class:`~flightopt.optimize.certify.Certificate`."""
    if lat is None or incumbent_kg is None or not applies(ctx):
        c = certify.solve(ctx, ci, space, max_labels=max_labels, candidates=() if lat is None else [(lat, row)])
        c.stats["method"] = "label search"
        return c
    w = solve(ctx, ci, space, incumbent_kg, max_labels=max_labels)
    c = certify.Certificate(space, float(ci))
    if w.best_kg is not None and w.best_kg < incumbent_kg:
        c.lat, c.vert, c.best_kg = w.lat, w.vert, w.best_kg
    else:
        c.lat, c.vert, c.best_kg = np.asarray(lat, dtype=np.int64), np.asarray(row, dtype=np.int64), incumbent_kg
    c.certified = w.exact
    c.reasons = w.reasons + [r for r in w.search_reasons if r != "not run"]
    if not w.exact and w.lower_bound_kg is not None:
        c.lower_bound_kg = w.lower_bound_kg         # the backward bound: proven, with a gap
    search = w.stats.get("search", {})
    c.aborted = any("labels" in r for r in c.reasons)
    c.stats = {"method": "branch and bound below the answer", "labels": search.get("labels", 0),
               "excluded_manoeuvres": search.get("excluded_manoeuvres", 0),
               "backward_bound_kg": w.root_bound_kg, "passes": w.stats}
    c.wall_s = w.wall_s
    return c


def solve_ladder(ctx: SimContext, ci: float, row: np.ndarray, max_labels: int = certify.MAX_LABELS,
                 lat: np.ndarray | None = None, incumbent_kg: float | None = None) -> tuple:
    """``optimize --certify``: spaces around the encoded vertical row, each
    holding the next smaller one. With the answer's route and total cost
    (``lat``, ``incumbent_kg``) where branch and bound applies: the spaces of
    :data:`LADDER_BB`, largest first, until one is certified (it certifies
    every smaller one too). Else by the plain label search: those of
    :data:`LADDER`, smallest first, until one is not certified (the label
    limit, a marked failure). Returns (the largest certified space's
    Certificate, that space, every space tried as a summary dict: vertical
    plans, certified, reasons, the lower bound proven and its gap, labels,
    method, wall_s); when none is certified, the smallest space's
    certificate."""
    bb = lat is not None and incumbent_kg is not None and applies(ctx)
    done = last = None
    tried = []
    for kw in (tuple(reversed(LADDER_BB)) if bb else LADDER):
        space = certify.default_space(ctx, row, **kw)
        if last is not None and space == last[1]:
            continue                            # clipped to the same space (narrow altitude or Mach range)
        c = solve_space(ctx, ci, space, row, lat, incumbent_kg, max_labels=max_labels)
        lb = c.bound_kg
        tried.append({"vertical_plans": space.vertical_plans(), "certified": c.certified,
                      "not_certified_because": c.reasons, "lower_bound_kg": None if lb is None else round(lb, 3),
                      "gap_pct": None if lb is None else round(max(0.0, (c.best_kg - lb) / c.best_kg * 100.0), 5),
                      "labels": c.stats.get("labels", 0), "method": c.stats["method"], "wall_s": round(c.wall_s, 3)})
        last = (c, space)
        if bb:
            if c.certified:
                return (c, space, tried)
        elif not c.certified:
            return (c, space, tried) if done is None else (*done, tried)
        else:
            done = last
    return (*(last if bb else done), tried)
