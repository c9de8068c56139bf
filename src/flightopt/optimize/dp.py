"""Exact lateral optimisation on the routing grid by dynamic programming.

For a fixed vertical plan the cruise is a walk on a directed acyclic graph
(node (i, j) -> (i + 1, j + s), |s| <= Nw): :func:`solve` finds the lateral
plan that minimises the total cost at a cost index, or the minimum-fuel plan
for every arrival window of a row (one pass), among all the grid's lateral
plans, with the simulator's own physics.

Labels. A label is the state of the simulated flight at a grid node: time,
mass (and so the cost so far) and the distance flown. The engine evaluates
every cruise step afresh at its start, so the flight from a node on depends
on that state alone. Labels are propagated segment by segment with the
engine's functions:

* from WPT_init, every lateral prefix is flown through the climb, the TOC and
  the first section's speed change up to the first node after them;
* a plain edge is one cruise step (the climb margin checked at its start);
* at a change node (and at the EOC) the section's speed change and step climb
  are flown along every continuation they reach, then the section's first
  cruise step (with the section-start checks) to the next node;
* labels within ``FINISH_DEPTH`` segments of WPT_final are finished with the
  engine's own TOD loop along every remaining path; if the TOD lies before
  such a label's node the flight is finished again from an earlier label on
  its path (back to the EOC), as the simulator would.

Pruning (the exactness argument). At a node, a label is dropped only when
another label there is no worse in time, mass and cost (earlier or equal,
heavier or equal). It is exact when a flight that reaches a node earlier and
heavier never ends later or lighter along the same continuation, nor fails
where the other succeeds; the second is not guaranteed near the envelope
(a heavier aircraft can lose the climb margin), so a label that pruned
another is marked, the mark is inherited, and if a marked flight fails the
result says it is not certified. The simulator's TOD iteration converges to
1 kg and 1 s, so "exact" means: no lateral plan is better by more than that.

Airspace (docs/constraints.md): segments through areas closed at every
level and always are not expanded; areas to avoid at a cost (every level,
always) add their cost to the labels as a third criterion (a label is pruned
only by one no worse in time, mass and that cost) and to the objective
(total cost, or fuel in the windows objective). Areas with a level band or an
active period are bracketed by a relaxed and a restricted search
(:mod:`flightopt.optimize.dp_bounds`): a lower bound and a valid plan, equal
when the relaxed optimum respects them.

RTA windows: labels are also bucketed by the time at the node
(``bucket_s``): pruning only happens within a bucket, so later (and heavier
burning) flights survive for the later windows. The earlier-and-heavier
front survives any bucketing, so the best plan arriving by a window's end is
exact; a window's plan is certified when it is also that (no plan arriving by
the window's end is better). A label cap (``cap``) bounds the labels per node
for speed; a capped result is never certified.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from flightopt.errors import FlightoptError, PlanError
from flightopt.objective import total_cost
from flightopt.optimize.dp_paths import (
    ERRORS,
    FINISH_DEPTH,
    G_LAB,
    G_LEN,
    G_AV,
    G_M,
    G_PTR,
    G_T,
    K_EOC,
    K_FINAL,
    K_PLAIN,
    K_START,
    L_J,
    L_PAR,
    LATE_MARGIN_S,
    GO_ON,
    NO_TOGO,
    S_CAPPED,
    S_FAIL0,
    S_ERR_NODE,
    S_ERROR,
    S_EXPANSIONS,
    S_FALLBACKS,
    S_FINAL_KILLS,
    S_FINISHES,
    S_LATE,
    S_MARKED_FAILS,
    S_MAX_LABELS,
    S_PRUNED,
    S_SPILL_FAILS,
)
from flightopt.optimize import dp_bounds
from flightopt.optimize.dp_labels import label_search
from flightopt.optimize.dp_prune import time_to_go
from flightopt.plan import (
    V_CLIMB_CAS,
    V_CLIMB_MACH,
    FlightPlan,
    LateralPlan,
    VerticalPlan,
    encode,
    v_alt,
    v_descent_cas,
    v_descent_mach,
    v_final_mach,
    v_mach,
    v_sections,
)
from flightopt.simulate import layout as LY

if TYPE_CHECKING:
    from flightopt.optimize.windows import Windows
    from flightopt.simulate.context import SimContext


@dataclass
class WindowOptimum:
    """The minimum-fuel plan found for one arrival window."""

    lo_s: float
    hi_s: float
    plan: FlightPlan | None
    fuel_kg: float
    time_s: float
    certified: bool
    avoid_kg: float = 0.0                 # the avoid areas' cost [kg] (the window's objective: fuel + this)
    lower_bound_kg: float | None = None   # under level-band / timed areas: the relaxed search's proven bound


@dataclass
class DPResult:
    vertical: VerticalPlan
    ci: float | None                      # the CI objective, or None for windows
    plan: FlightPlan | None               # the CI objective's optimum
    fuel_kg: float
    time_s: float
    total_cost_kg: float
    certified: bool
    reasons: list = field(default_factory=list)     # why not certified
    windows: list = field(default_factory=list)     # WindowOptimum per window (windows objective)
    stats: dict = field(default_factory=dict)
    wall_s: float = 0.0
    lower_bound_kg: float | None = None   # under level-band / timed areas: the relaxed search's proven bound

    def summary(self) -> dict:
        d = {"objective": "total cost" if self.ci is not None else "minimum fuel per arrival window",
             "ci": self.ci, "certified": self.certified, "not_certified_because": self.reasons,
             "wall_s": round(self.wall_s, 3), "stats": self.stats}
        if self.ci is not None:
            d.update(fuel_kg=round(self.fuel_kg, 3), time_s=round(self.time_s, 3),
                     total_cost_kg=round(self.total_cost_kg, 3))
            if self.lower_bound_kg is not None:
                d["lower_bound_kg"] = round(self.lower_bound_kg, 3)
        else:
            d["windows"] = [{"lo_s": w.lo_s, "hi_s": w.hi_s, "filled": w.plan is not None,
                             "fuel_kg": round(w.fuel_kg, 3) if w.plan is not None else None,
                             "time_s": round(w.time_s, 3) if w.plan is not None else None,
                             "certified": w.certified,
                             **({} if w.lower_bound_kg is None else {"lower_bound_kg": round(w.lower_bound_kg, 3)})}
                            for w in self.windows]
        return d


def _node_tables(ctx):
    """Node kinds, the section of each node's outgoing edge, and each
    section's end node."""
    ic = ctx.ic
    n = int(ic[LY.IC_N])
    K = int(ic[LY.IC_NCHANGE]) + 1
    eoc = int(ic[LY.IC_EOC])
    cn = [int(c) for c in ctx.cn[:K - 1]]
    kind = np.full(n + 1, K_PLAIN, dtype=np.int64)
    sec_of = np.zeros(n + 1, dtype=np.int64)
    sec_end = np.array(cn + [eoc], dtype=np.int64)
    sec = 0
    for i in range(n + 1):
        if i in cn:
            sec = cn.index(i) + 1
            kind[i] = K_START
        elif i == eoc:
            kind[i] = K_EOC
            sec = K
        elif i > eoc:
            kind[i] = K_FINAL
        sec_of[i] = min(sec, K - 1) if i <= eoc else K
    return kind, sec_of, sec_end


# the reasons of :func:`uncertified_because` for failures a search meets (after their count)
MARKED_FAILS_REASON = "flights that had pruned another failed later (the pruned one might not have):"
SPILL_FAILS_REASON = "flights had their TOD inside the manoeuvre that passed the EOC (not represented by the DP)"


def uncertified_because(st: np.ndarray, cap: int = 0) -> list[str]:
    """Why a label search's result is not exact, from its statistics (none: exact)."""
    reasons = []
    if st[S_CAPPED]:
        reasons.append(f"the label cap ({cap} per node) dropped labels")
    if st[S_MARKED_FAILS]:
        codes = [(int(st[S_FAIL0 + c]), LY.Reason(c).name.lower().replace("_", " ")) for c in range(len(LY.Reason))
                 if st[S_FAIL0 + c]]
        reasons.append(f"{int(st[S_MARKED_FAILS])} {MARKED_FAILS_REASON} "
                       + ", ".join(f"{name} {k:,}" for k, name in sorted(codes, reverse=True)))
    if st[S_SPILL_FAILS]:
        reasons.append(f"{int(st[S_SPILL_FAILS])} {SPILL_FAILS_REASON}")
    if st[S_FINAL_KILLS]:
        reasons.append(f"{int(st[S_FINAL_KILLS])} final-level cruises failed before WPT_final (a plan whose "
                       "TOD comes first would still be valid)")
    return reasons


def one_plan_space(row: np.ndarray) -> tuple:
    """The label search's space of one encoded vertical row: its climb law,
    section k's (altitude, Mach) as the one state section k allows, its final
    Mach and its descent."""
    K = v_sections(row.size)
    row = np.asarray(row, dtype=np.int64)
    climbs = np.array([[row[V_CLIMB_CAS], row[V_CLIMB_MACH]]], dtype=np.int64)
    states = np.array([[row[v_alt(K, k)], row[v_mach(K, k)]] for k in range(K)], dtype=np.int64)
    allowed = np.eye(K, dtype=np.bool_)
    finals = np.array([row[v_final_mach(K)]], dtype=np.int64)
    descents = np.array([[row[v_descent_mach(K)], row[v_descent_cas(K)]]], dtype=np.int64)
    return climbs, states, allowed, finals, descents


def _offsets(lab, fin, fpath, g, side):
    a = int(fin[g, G_LAB])
    ptr, ln = int(fin[g, G_PTR]), int(fin[g, G_LEN])
    tail = list(fpath[ptr:ptr + ln])
    head = []
    q = int(lab[a, L_PAR])
    while q >= 0:
        head.append(int(lab[q, L_J]))
        q = int(lab[q, L_PAR])
    return [c - side for c in head[::-1] + tail]


def edge_table(ctx: SimContext) -> np.ndarray:
    """(n, 2 side + 1, 2 nw + 1) float: the segments the label search may
    expand (>= 0: the cost [kg] of the avoid areas the segment passes, a
    third criterion of the labels' dominance) and those it may not (-1: not
    in the grid, or through an area closed at every level and always;
    docs/constraints.md). Areas with a level band or an active period depend
    on the flown profile: the callers search their relaxed and restricted
    problems instead (:mod:`flightopt.optimize.dp_bounds`)."""
    sp = ctx.airspace
    if sp is None:
        return np.where(np.isfinite(ctx.grid.seg_len_m), 0.0, -1.0)
    if sp.dynamic.size:
        raise FlightoptError("dp: internal error: a label search with areas depending on level or time")
    return sp.edge_costs()


def _rows(plan: FlightPlan | None):
    """The encoded (lat row, vert row) of a plan, or None."""
    if plan is None:
        return None
    la, ve = encode([plan])
    return la[0], ve[0]


def solve(ctx: SimContext, vertical: VerticalPlan, *, ci: float | None = None, windows: Windows | None = None,
          bucket_s: float | None = None, cap: int = 0, finish_depth: int = FINISH_DEPTH) -> DPResult:
    """The optimal lateral plan for ``vertical``: minimum total cost at ``ci``
    (default: the scenario's), or with ``windows`` (``rta.Windows``) the
    minimum-fuel plan per arrival window. ``bucket_s``: time bucket of the
    windows objective [s] (default a quarter of the narrowest window); ``cap``:
    at most this many labels per node (0: no cap; a capped result is not
    certified). The returned plans' numbers are the simulator's. Under areas
    with a level band or an active period: the better valid plan of the
    relaxed and the restricted search, certified when it meets the relaxed
    search's bound (:mod:`flightopt.optimize.dp_bounds`)."""
    kw = {"ci": ci, "windows": windows, "bucket_s": bucket_s, "cap": cap, "finish_depth": finish_depth}
    pair = dp_bounds.split(ctx)
    if pair is None:
        return _solve(ctx, vertical, **kw)
    t0 = time.perf_counter()
    lo, hi = (_solve(c, vertical, **kw) for c in pair)
    stats = {"relaxed": lo.stats, "restricted": hi.stats}
    if windows is None:
        k, best, r = dp_bounds.fly(ctx, [_rows(lo.plan), _rows(hi.plan)], lo.ci)
        lower = lo.total_cost_kg if lo.certified else None
        ok = dp_bounds.meets(lower, best)
        res = DPResult(vertical, lo.ci, None, float("nan"), float("nan"), float("nan"), ok,
                       ([] if ok else list(lo.reasons) + [dp_bounds.gap_reason(ctx, lower, best)]), [], stats,
                       lower_bound_kg=lower)
        if k is not None:
            res.plan = (lo.plan, hi.plan)[k]
            res.fuel_kg, res.time_s, res.total_cost_kg = float(r["fuel_kg"]), float(r["time_s"]), best
    else:
        res = DPResult(vertical, None, None, float("nan"), float("nan"), float("nan"), lo.certified,
                       list(lo.reasons), [], stats)
        for q, (lw, hw) in enumerate(zip(lo.windows, hi.windows)):
            k, best, r = dp_bounds.fly(ctx, [_rows(lw.plan), _rows(hw.plan)], 0.0, window=windows.one(q))
            lower = lw.fuel_kg + lw.avoid_kg if lw.certified else None
            w = WindowOptimum(lw.lo_s, lw.hi_s, None, float("nan"), float("nan"), dp_bounds.meets(lower, best),
                              lower_bound_kg=lower)
            if k is not None:
                w.plan = (lw.plan, hw.plan)[k]
                w.fuel_kg, w.time_s, w.avoid_kg = float(r["fuel_kg"]), float(r["time_s"]), float(r["airspace_kg"])
            res.windows.append(w)
        gaps = sum(w.plan is not None and not w.certified for w in res.windows)
        if gaps:
            res.reasons.append(f"{gaps} window(s) not certified: the window's optimum without the areas with a "
                               f"level band or an active period ({dp_bounds.dynamic_names(ctx)}) does not respect "
                               f"them (each window's lower_bound_kg bounds it)")
        stats["windows_certified"] = sum(w.certified for w in res.windows)
        stats["windows_filled"] = sum(w.plan is not None for w in res.windows)
    res.wall_s = time.perf_counter() - t0
    return res


def kernel_args(ctx: SimContext, vertical: VerticalPlan, cf: np.ndarray) -> tuple:
    """The label search's arguments before its search settings, for one
    vertical plan with the flight constants ``cf`` (the context's, with the
    objective's CI)."""
    ac = ctx.aircraft
    _, vert = encode([FlightPlan(LateralPlan([0] * (ctx.grid.n_seg + 1)), vertical)])
    kind, sec_of, sec_end = _node_tables(ctx)
    return (ac.backend_id, ac.params, ctx.w4, ctx.adm_args, ctx.grid_args, edge_table(ctx), kind, sec_of, sec_end,
            *one_plan_space(vert[0]), cf, ctx.ic, ctx.cn)


def _solve(ctx: SimContext, vertical: VerticalPlan, *, ci: float | None, windows: Windows | None,
           bucket_s: float | None, cap: int, finish_depth: int) -> DPResult:
    """:func:`solve` under areas that apply at every level and always."""
    from flightopt import simulate

    t_start = time.perf_counter()
    ctx = ctx.with_policy("ncfp")
    if ctx.cf[LY.LEVEL0_FT] < -1e8:
        raise PlanError("dp needs the ADM (a context built with use_adm=True)")
    ac = ctx.aircraft
    FlightPlan(LateralPlan([0] * (ctx.grid.n_seg + 1)), vertical).validate(
        ctx.grid, ctx.scenario.vertical, limits=(ac.vmo_ms / 0.514444, ac.mmo))
    if windows is None:
        ci = float(ctx.cf[LY.CI]) if ci is None else float(ci)
        if ci < 0:
            raise PlanError(f"dp: CI {ci:g} must be >= 0 (a negative CI rewards arriving late; use --rta)")
        bucket = 0.0
    else:
        widths = windows.hi - windows.lo
        bucket = float(bucket_s) if bucket_s is not None else float(widths.min()) / 4.0
        if not bucket > 0:
            raise PlanError(f"dp: time bucket {bucket:g} s must be > 0")
    if finish_depth < 1:
        raise PlanError(f"dp: finish depth {finish_depth} must be >= 1")
    if cap < 0:
        raise PlanError(f"dp: label cap {cap} must be >= 0 (0: no cap)")
    cf = ctx.cf.copy()
    cf[LY.CI] = ci if ci is not None else 0.0
    args = kernel_args(ctx, vertical, cf)
    n1 = ctx.grid.n_seg + 1
    no_go = np.zeros((n1, 2 * ctx.grid.side + 1))
    lab, n_lab, fin, n_fin, fpath, st = label_search(*args, 0.0, int(cap) if windows is None else 0, int(finish_depth),
                                            no_go, np.inf, 0, 0, 0, 0, NO_TOGO, NO_TOGO, NO_TOGO, NO_TOGO, np.inf,
                                            GO_ON)
    late = 0
    if windows is not None and not st[S_ERROR]:
        # windows: a total-cost pass gives every node's time to go; the bucketed pass then drops labels that
        # would arrive after the last window even by the quickest way on (plus a margin)
        r_node = time_to_go(lab, n_lab, fin, n_fin, n1 - 1, ctx.grid.side)
        deadline = ctx.cf[LY.T0] + float(windows.hi.max()) + LATE_MARGIN_S
        lab, n_lab, fin, n_fin, fpath, st = label_search(*args, bucket, int(cap), int(finish_depth), r_node, deadline,
                                                         0, 0, 0, 0, NO_TOGO, NO_TOGO, NO_TOGO, NO_TOGO, np.inf,
                                                         GO_ON)
        late = int(st[S_LATE])
    if st[S_ERROR]:
        raise PlanError(f"dp: vertical plan not supported: {ERRORS[int(st[S_ERROR])]} (from node "
                        f"{int(st[S_ERR_NODE])}); the simulator handles it, the DP does not")
    lab, fin = lab[:n_lab], fin[:n_fin]
    stats = {"labels": int(n_lab), "expansions": int(st[S_EXPANSIONS]), "pruned": int(st[S_PRUNED]),
             "max_labels_per_node": int(st[S_MAX_LABELS]), "finishes": int(st[S_FINISHES]),
             "tod_fallbacks": int(st[S_FALLBACKS]), "finals": int(n_fin), "time_bucket_s": bucket or None,
             "label_cap": int(cap) or None}
    if windows is not None:
        stats["dropped_as_late"] = late
    reasons = uncertified_because(st, cap)
    certified = not reasons
    side = ctx.grid.side
    t_f = fin[:, G_T] - ctx.cf[LY.T0]
    m_f = fin[:, G_M]
    fuel = ctx.cf[LY.M0] - m_f
    avoid = fin[:, G_AV]                    # the avoid areas' cost [kg]: part of either objective
    res = DPResult(vertical, ci, None, float("nan"), float("nan"), float("nan"), certified, reasons, [], stats)

    def resim(idx: np.ndarray) -> dict:
        plans = [FlightPlan(LateralPlan(_offsets(lab, fin, fpath, g, side)), vertical) for g in idx]
        if not plans:
            return plans, None
        la, ve = encode(plans)
        r = simulate.simulate_many(la, ve, ctx, ci=cf[LY.CI])
        dev = max(np.abs(r["fuel_kg"] - fuel[idx]).max(initial=0.0),
                  np.abs(r["airspace_kg"] - avoid[idx]).max(initial=0.0))
        stats["max_resimulation_diff_kg"] = max(stats.get("max_resimulation_diff_kg", 0.0), float(dev))
        if not r["valid"].all() or dev > 1e-6:
            raise FlightoptError(f"dp: internal error: the simulator disagrees with the DP on a plan "
                                 f"({dev:.3g} kg); please report it")
        return plans, r

    if windows is None:
        if n_fin:
            cost = total_cost(fuel, t_f, ci) + avoid
            g = int(np.argmin(cost))
            plans, r = resim([g])
            res.plan = plans[0]
            res.fuel_kg, res.time_s = float(r["fuel_kg"][0]), float(r["time_s"][0])
            res.total_cost_kg = float(r["total_cost_kg"][0])
        else:
            res.certified = False
            res.reasons.append("no valid lateral plan for this vertical plan")
    else:
        win = windows.index(t_f) if n_fin else np.zeros(0, dtype=int)
        order = np.argsort(t_f, kind="stable")
        obj = fuel + avoid
        best_by = np.minimum.accumulate(obj[order]) if n_fin else np.zeros(0)
        picks = []
        for k in range(windows.n):
            inw = np.nonzero(win == k)[0]
            if inw.size == 0:
                picks.append(None)
                continue
            g = int(inw[np.argmin(obj[inw])])
            hi = windows.hi[k]
            n_by = np.searchsorted(t_f[order], hi, side="right" if windows.hi_closed[k] else "left")
            exact = n_by > 0 and obj[g] <= best_by[n_by - 1] + 1e-9
            picks.append((g, bool(exact)))
        idx = [p[0] for p in picks if p is not None]
        plans, r = resim(idx)
        q = 0
        for k, p in enumerate(picks):
            if p is None:
                res.windows.append(WindowOptimum(float(windows.lo[k]), float(windows.hi[k]), None, float("nan"),
                                                 float("nan"), False))
                continue
            res.windows.append(WindowOptimum(float(windows.lo[k]), float(windows.hi[k]), plans[q],
                                             float(r["fuel_kg"][q]), float(r["time_s"][q]), certified and p[1],
                                             float(r["airspace_kg"][q])))
            q += 1
        stats["windows_certified"] = sum(w.certified for w in res.windows)
        stats["windows_filled"] = sum(w.plan is not None for w in res.windows)
    res.wall_s = time.perf_counter() - t_start
    return res
