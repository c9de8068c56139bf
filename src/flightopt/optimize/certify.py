"""The exact optimum over a stated space of whole plans (route AND profile),
by the routing-grid DP's label search (:mod:`flightopt.optimize.dp_labels`)
with the vertical state in the labels.

A :class:`Space` is every lateral plan of the grid combined with, per cruise
section, a set of (altitude, Mach) states (altitudes never decreasing from
section to section, step climbs flown as the simulator flies them), a set of
climb laws, final Machs and descents. Labels (time, mass) live per node,
column and vertical state; a label is pruned only by one at the same node,
column and state that is no later and no lighter, as in the lateral DP (same
exactness argument and the same reasons a result is not certified), or --
for total cost, by default -- by one no later and of no more cost so far
though lighter (a lighter flight continues at no more cost: fuel burn grows
with mass; :data:`PRUNING`). So the best plan found is the optimum of the
space, and its total cost is a lower bound for every plan in it:
``lower_bound_kg`` = ``best_kg``, gap 0.

What the certificate does not cover, it says: the space is listed in full
(``space``), plans whose speed change or step climb at a change node reaches
the next change node are outside it (``excluded_manoeuvres`` counts those
met), and nothing is claimed about plans outside it (a finer Mach, another
level). :func:`around` builds the default space: every route and, per
section, the plan's own altitude +-1,000 ft and Mach +-0.002 (9 states per
section, 9^K vertical combinations), the final Mach +-0.002, the plan's climb
and descent.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from flightopt.errors import FlightoptError, PlanError
from flightopt.objective import total_cost
from flightopt.optimize import dp, dp_bounds
from flightopt.optimize.dp_labels import label_search
from flightopt.optimize.dp_paths import (
    ERRORS,
    G_DESC,
    G_FM,
    G_LAB,
    G_AV,
    G_M,
    G_T,
    L_CL,
    L_I,
    L_PAR,
    L_ST,
    NO_TOGO,
    S_ABORTED,
    S_ERR_NODE,
    S_ERROR,
    S_EXPANSIONS,
    S_FALLBACKS,
    S_FINISHES,
    S_MARKED_FAILS,
    S_OVER_UB,
    S_PRUNED,
    S_ROOT_H,
    S_SPILL_EXCLUDED,
    S_ZONE_FAILS,
    S_ZONE_HANDLED,
    S_FAIL_FLOOR,
    S_SPILL_FAILS,
)
from flightopt.plan import V_CLIMB_CAS, V_CLIMB_MACH, decode, v_alt, v_descent_cas, v_descent_mach, v_final_mach, \
    v_mach, v_sections, v_width
from flightopt.simulate import layout as LY

if TYPE_CHECKING:
    from flightopt.simulate.context import SimContext

MAX_LABELS = 40_000_000          # about 4 GB of labels; more aborts the search (not certified)
PRUNING = ("a label is pruned only by one at the same node, column and vertical state that is no later and "
           "either no lighter or no costlier so far (fuel + CI x time + avoid cost); exact when a heavier flight "
           "ends no lighter along the same continuation (fuel burn grows with mass by less than the mass "
           "difference), a lighter one continues at no more cost (fuel burn grows with mass), and a pruning "
           "flight never fails where the pruned one flies (checked: a pruning flight that fails anywhere makes "
           "the result not certified)")


@dataclass(frozen=True)
class Space:
    """A space of whole plans in encoded units: climbs (CAS kt, Mach x1000);
    per section a tuple of (altitude / 1000 ft, Mach x1000) states; final
    Machs (x1000); descents (Mach x1000, CAS kt)."""

    climbs: tuple
    sections: tuple
    finals: tuple
    descents: tuple

    def arrays(self) -> tuple:
        states = sorted({s for sec in self.sections for s in sec})
        index = {s: q for q, s in enumerate(states)}
        allowed = np.zeros((len(self.sections), len(states)), dtype=np.bool_)
        for k, sec in enumerate(self.sections):
            for s in sec:
                allowed[k, index[s]] = True
        return (np.array(self.climbs, dtype=np.int64).reshape(-1, 2), np.array(states, dtype=np.int64).reshape(-1, 2),
                allowed, np.array(self.finals, dtype=np.int64), np.array(self.descents, dtype=np.int64).reshape(-1, 2))

    def vertical_plans(self) -> int:
        """How many vertical plans the space holds (altitudes never decreasing)."""
        counts = {}
        for s in self.sections[0]:
            counts[s[0]] = counts.get(s[0], 0) + 1
        for sec in self.sections[1:]:
            new = {}
            for a, m in sec:
                new[a] = new.get(a, 0) + sum(c for a0, c in counts.items() if a0 <= a)
            counts = new
        return sum(counts.values()) * len(self.climbs) * len(self.finals) * len(self.descents)

    def contains(self, row: np.ndarray) -> bool:
        K = v_sections(row.size)
        return ((int(row[V_CLIMB_CAS]), int(row[V_CLIMB_MACH])) in self.climbs
                and all((int(row[v_alt(K, k)]), int(row[v_mach(K, k)])) in self.sections[k] for k in range(K))
                and int(row[v_final_mach(K)]) in self.finals
                and (int(row[v_descent_mach(K)]), int(row[v_descent_cas(K)])) in self.descents)

    def headline(self) -> str:
        """The space in one line: per section its levels and Machs, the final
        Machs, the climb laws and descents (ranges and counts)."""
        per = "; ".join(f"{k + 1}: {_span([a * 10 for a, _ in sec], 'FL{}')} x {_span([m for _, m in sec], 'M{}')} "
                        f"({len(sec)})" for k, sec in enumerate(self.sections))
        return (f"per section (levels x Machs, states): {per}; final Mach {_span(self.finals, 'M{}')} "
                f"({len(self.finals)}); climb laws {_span([c for c, _ in self.climbs], '{} kt')} x "
                f"{_span([m for _, m in self.climbs], 'M{}')} ({len(self.climbs)}); descents "
                f"{_span([m for m, _ in self.descents], 'M{}')} x {_span([c for _, c in self.descents], '{} kt')} "
                f"({len(self.descents)})")

    def not_covered(self) -> str:
        """What the space leaves out, in one sentence (nothing is claimed there)."""
        return ("not proven outside the space: any level or Mach of a section, final Mach, climb law or descent "
                "other than the ones listed (the template allows every level of its range and every 0.001 of "
                "Mach, 1 kt of CAS), and plans whose speed change or step climb at a change node reaches the next "
                "change node (excluded_manoeuvres)")

    def describe(self, grid) -> dict:
        return {"lateral": f"every lateral plan of the grid ({grid.n_seg + 1} nodes, {grid.side} lateral steps "
                           f"either side, at most {grid.nw} per segment)",
                "climbs_cas_kt_mach": [[c, m / 1000] for c, m in self.climbs],
                "sections_alt_ft_mach": [sorted([a * 1000, m / 1000] for a, m in sec) for sec in self.sections],
                "final_mach": [m / 1000 for m in self.finals],
                "descents_mach_cas_kt": [[m / 1000, c] for m, c in self.descents],
                "altitudes": "never decreasing from section to section",
                "vertical_plans": self.vertical_plans(), "summary": self.headline(),
                "not_covered": self.not_covered()}


def _span(vals, fmt: str) -> str:
    """'lo-hi' (or one value) of encoded values in ``fmt`` ('M{}': Mach from
    thousandths; 'FL{}', '{} kt': as they are)."""
    lo, hi = min(vals), max(vals)
    f = (lambda v: f"{v / 1000:.3f}") if fmt.startswith("M") else str
    return fmt.format(f(lo) if lo == hi else f"{f(lo)}-{f(hi)}")


def _speeds(c0: int, m0: int, steps: int, step: int, c_range, m_range, mach_first: bool) -> tuple:
    """(CAS kt, Mach x1000) laws around (c0, m0): each +-``steps`` x ``step``,
    clipped to the ranges (None: none), (c0, m0) itself always in; as
    (Mach, CAS) pairs when ``mach_first`` (the descent's order)."""
    c_lo, c_hi = c_range or (-10**9, 10**9)
    m_lo, m_hi = m_range or (-10**9, 10**9)
    d = [q * step for q in range(-steps, steps + 1)]
    laws = {(c0 + dc, m0 + dm) for dc in d for dm in d if c_lo <= c0 + dc <= c_hi and m_lo <= m0 + dm <= m_hi}
    laws.add((c0, m0))
    return tuple(sorted((m, c) for c, m in laws)) if mach_first else tuple(sorted(laws))


def around(row: np.ndarray, alt_levels: int = 1, mach_step: int = 2, mach_steps: int = 1,
           alt_range: tuple[int, int] | None = None, mach_range: tuple[int, int] | None = None,
           climb_steps: int = 0, descent_steps: int = 0, speed_step: int = 1, speed_ranges=None) -> Space:
    """The space around an encoded vertical row: per section its altitude
    +-``alt_levels`` levels and Mach +-``mach_steps`` x ``mach_step``
    (thousandths), the final Mach likewise; the row's climb law with its CAS
    and Mach each +-``climb_steps`` x ``speed_step`` (kt, thousandths), its
    descent likewise with ``descent_steps``; clipped to ``alt_range``
    (levels), ``mach_range`` (thousandths) and ``speed_ranges`` = (climb
    CAS, climb Mach, descent CAS, descent Mach) ranges (None: unclipped)."""
    row = np.asarray(row, dtype=np.int64)
    K = v_sections(row.size)
    a_lo, a_hi = alt_range or (-10**9, 10**9)
    m_lo, m_hi = mach_range or (-10**9, 10**9)
    dm = [q * mach_step for q in range(-mach_steps, mach_steps + 1)]
    sections = []
    for k in range(K):
        a0, m0 = int(row[v_alt(K, k)]), int(row[v_mach(K, k)])
        sections.append(tuple(sorted((a0 + da, m0 + d) for da in range(-alt_levels, alt_levels + 1) for d in dm
                                     if a_lo <= a0 + da <= a_hi and m_lo <= m0 + d <= m_hi)))
    f0 = int(row[v_final_mach(K)])
    cc, cm, dc, dmr = speed_ranges or (None,) * 4
    climbs = _speeds(int(row[V_CLIMB_CAS]), int(row[V_CLIMB_MACH]), climb_steps, speed_step, cc, cm, False)
    descents = _speeds(int(row[v_descent_cas(K)]), int(row[v_descent_mach(K)]), descent_steps, speed_step, dc, dmr,
                       True)
    return Space(climbs=climbs, sections=tuple(sections), finals=tuple(f0 + d for d in dm if m_lo <= f0 + d <= m_hi),
                 descents=descents)


def default_space(ctx: SimContext, row: np.ndarray, alt_levels: int = 1, mach_step: int = 2,
                  mach_steps: int = 1, climb_steps: int = 0, descent_steps: int = 0) -> Space:
    """The space ``--certify`` searches around an encoded vertical row:
    :func:`around` clipped to the scenario's cruise altitudes and the
    optimiser's Mach and speed bounds (climb and descent laws at the
    template's step, 1 kt and 0.001)."""
    from flightopt.optimize import operators as op

    lo_ft, hi_ft = ctx.scenario.vertical.cruise_alt_ft
    b = op.bounds_for(ctx)
    return around(row, alt_levels=alt_levels, mach_step=mach_step, mach_steps=mach_steps,
                  alt_range=(int(lo_ft // 1000), int(hi_ft // 1000)), mach_range=b.cruise_mach,
                  climb_steps=climb_steps, descent_steps=descent_steps,
                  speed_ranges=(b.climb_cas, b.climb_mach, b.descent_cas, b.descent_mach))


@dataclass
class Certificate:
    space: Space
    ci: float
    lat: np.ndarray | None = None
    vert: np.ndarray | None = None
    best_kg: float = float("nan")
    certified: bool = False
    reasons: list = field(default_factory=list)
    stats: dict = field(default_factory=dict)
    wall_s: float = 0.0
    aborted: bool = False              # the label limit stopped the search
    lower_bound_kg: float | None = None    # under level-band / timed areas: the relaxed search's proven bound

    @property
    def bound_kg(self) -> float | None:
        """The proven lower bound over the space, or None."""
        return self.lower_bound_kg if self.lower_bound_kg is not None else self.best_kg if self.certified else None

    def summary(self, grid, incumbent_kg: float | None = None, incumbent_in_space: bool | None = None) -> dict:
        lb = self.bound_kg
        gap = None if lb is None or self.lat is None else max(0.0, (self.best_kg - lb) / self.best_kg * 100.0)
        d = {"lower_bound_kg": None if lb is None else round(lb, 3),
             "best_kg": None if self.lat is None else round(self.best_kg, 3),
             "gap_pct": None if gap is None else round(gap, 5), "certified": self.certified,
             "not_certified_because": self.reasons, "space": self.space.describe(grid),
             "excluded_manoeuvres": self.stats.get("excluded_manoeuvres", 0), "pruning": PRUNING,
             "labels": self.stats.get("labels", 0), "wall_s": round(self.wall_s, 3), "stats": self.stats}
        if incumbent_kg is not None:
            d["incumbent_kg"] = round(incumbent_kg, 3)
            d["incumbent_in_space"] = incumbent_in_space
            d["proven"] = ("no plan of the space costs less than lower_bound_kg; the space holds the optimiser's "
                           "plan, so the plan returned is within gap_pct of the space's optimum"
                           if self.certified and incumbent_in_space else
                           "no plan of the space costs less than lower_bound_kg" if lb is not None else "nothing")
        return d


@dataclass
class _Front:
    """What one label search over a space leaves: every final (arrival time
    [s from the start], fuel [kg]) and how to rebuild its plan."""

    ctx: object
    cf: np.ndarray
    arrays: tuple
    lab: np.ndarray
    fin: np.ndarray
    n_fin: int
    fpath: np.ndarray
    sec_end: np.ndarray
    K: int
    stats: dict
    reasons: list
    aborted: bool

    @property
    def time_s(self) -> np.ndarray:
        return self.fin[:self.n_fin, G_T] - self.cf[LY.T0]

    @property
    def fuel_kg(self) -> np.ndarray:
        return self.cf[LY.M0] - self.fin[:self.n_fin, G_M]

    @property
    def avoid_kg(self) -> np.ndarray:
        """The avoid areas' cost [kg] of each final (part of both objectives)."""
        return self.fin[:self.n_fin, G_AV]

    def plan(self, gi: int, ci: float) -> tuple:
        """(lat row, vert row, the simulator's result) of final ``gi``,
        checked against the search's numbers."""
        from flightopt import simulate

        climbs, states, _, finals, descents = self.arrays
        lat_row, vert_row = _plan_of(self.lab, self.fin, self.fpath, gi, self.ctx.grid.side, self.K, self.sec_end,
                                     climbs, states, finals, descents)
        r = simulate.simulate_many(lat_row[None, :], vert_row[None, :], self.ctx, ci=float(ci))
        dev = max(abs(float(r["fuel_kg"][0]) - float(self.fuel_kg[gi])),
                  abs(float(r["airspace_kg"][0]) - float(self.avoid_kg[gi])))
        self.stats["resimulation_diff_kg"] = max(self.stats.get("resimulation_diff_kg", 0.0), dev)
        if not r["valid"][0] or dev > 1e-6:
            raise FlightoptError(f"certify: internal error: the simulator disagrees with the search on its best plan "
                                 f"({dev:.3g} kg); please report it")
        return lat_row, vert_row, r


def _search(ctx: SimContext, ci: float, space: Space, max_labels: int, merge: bool = False,
            mass_bin_kg: float = 0.0, cost_dom: bool | int = False, togo=None) -> _Front:
    """The label search over ``space``: every (time, mass) final no other
    plan of the space beats in both (see the module doc; ``cost_dom`` 2:
    pruning only by cost so far, dp_labels.label_search); ``merge``: the
    relaxed search of :mod:`flightopt.optimize.bound` (finals that bound,
    not plans), merging within mass bins of ``mass_bin_kg`` (0: one bin)."""
    ctx = ctx.with_policy("ncfp")
    if ctx.cf[LY.LEVEL0_FT] < -1e8:
        raise PlanError("certify needs the ADM (a context built with use_adm=True)")
    K = 1 + len(ctx.scenario.vertical.change_nodes)
    if len(space.sections) != K or not all(space.sections) or not (space.climbs and space.finals and space.descents):
        raise PlanError(f"certify: the space needs {K} non-empty sections, climbs, final Machs and descents")
    ac = ctx.aircraft
    cf = ctx.cf.copy()
    cf[LY.CI] = float(ci)
    kind, sec_of, sec_end = dp._node_tables(ctx)
    g = ctx.grid
    edge_ok = dp.edge_table(ctx)
    arrays = space.arrays()
    from flightopt import resources

    asked = int(max_labels)
    if max_labels > 0:
        max_labels = resources.labels_fitting(max_labels)      # never more labels than the machine holds
    from flightopt.optimize import stoppable

    stop = stoppable.flag()                    # Ctrl-C stops the search at its next stage (KeyboardInterrupt)
    lab, n_lab, fin, n_fin, fpath, st = stoppable.call(
        label_search,
        ac.backend_id, ac.params, ctx.w4, ctx.adm_args, ctx.grid_args, edge_ok, kind, sec_of, sec_end, *arrays, cf,
        ctx.ic, ctx.cn, float(mass_bin_kg) if merge else 0.0, 0, dp.FINISH_DEPTH, np.zeros((g.n_seg + 1, 2 * g.side + 1)),
        np.inf, int(max_labels), int(bool(merge)), int(cost_dom),
        *((0, NO_TOGO, NO_TOGO, NO_TOGO, NO_TOGO, np.inf) if togo is None else togo), stop, stop=stop)
    if st[S_ERROR]:
        raise PlanError(f"certify: space not supported: {ERRORS[int(st[S_ERROR])]} (from node {int(st[S_ERR_NODE])})")
    stats = {"labels": int(n_lab), "expansions": int(st[S_EXPANSIONS]), "pruned": int(st[S_PRUNED]),
             "finals": int(n_fin), "finishes": int(st[S_FINISHES]),
             "excluded_manoeuvres": int(st[S_SPILL_EXCLUDED]), "states": int(arrays[1].shape[0]),
             "marked_fails": int(st[S_MARKED_FAILS]), "tod_fallbacks": int(st[S_FALLBACKS]),
             "over_ub": int(st[S_OVER_UB]), "root_bound_kg": float(st[S_ROOT_H]), "zone_fails": int(st[S_ZONE_FAILS]),
             "zone_fails_at_no_cost": int(st[S_ZONE_HANDLED]), "spill_fails": int(st[S_SPILL_FAILS]),
             "fail_floor_kg": float(st[S_FAIL_FLOOR]) if np.isfinite(st[S_FAIL_FLOOR]) else None}
    reasons = dp.uncertified_because(st)
    if max_labels < asked:
        stats["label_limit_lowered_to"] = int(max_labels)
    if st[S_ABORTED]:
        reasons.append(f"more than {max_labels:,} labels: the search stopped (a smaller space would finish)"
                       + (f"; the limit {asked:,} lowered to fit this machine's memory" if max_labels < asked else ""))
    return _Front(ctx, cf, arrays, lab, fin, int(n_fin), fpath, sec_end, K, stats, reasons, bool(st[S_ABORTED]))


def solve(ctx: SimContext, ci: float, space: Space, max_labels: int = MAX_LABELS, candidates=(),
          cost_dom: bool = True) -> Certificate:
    """The optimum over ``space`` at cost index ``ci`` (see the module doc);
    the best plan re-simulated and checked against the search's numbers.
    Under areas with a level band or an active period: the best valid plan
    of the relaxed search, the restricted search and ``candidates`` (encoded
    (lat row, vert row) plans of the space, e.g. the optimiser's answer),
    with the relaxed optimum as ``lower_bound_kg``
    (:mod:`flightopt.optimize.dp_bounds`). ``cost_dom``: a label is also
    pruned by an earlier one of no more cost so far, lighter or not
    (:data:`PRUNING`); False: only by one no later and no lighter."""
    pair = dp_bounds.split(ctx)
    if pair is None:
        return _solve(ctx, ci, space, max_labels, cost_dom)
    t0 = time.perf_counter()
    lo, hi = (_solve(c, ci, space, max_labels, cost_dom) for c in pair)
    rows = [None if c.lat is None else (c.lat, c.vert) for c in (lo, hi)] + _in(space, candidates)
    k, best, _ = dp_bounds.fly(ctx, rows, ci)
    lower = lo.best_kg if lo.certified else None
    out = Certificate(space, float(ci), aborted=lo.aborted, lower_bound_kg=lower,
                      stats={**lo.stats, "labels": lo.stats.get("labels", 0) + hi.stats.get("labels", 0),
                             "relaxed": lo.stats, "restricted": hi.stats})
    if k is not None:
        (out.lat, out.vert), out.best_kg = rows[k], best
    out.certified = dp_bounds.meets(lower, best)
    out.reasons = [] if out.certified else list(lo.reasons) + [dp_bounds.gap_reason(ctx, lower, best)]
    out.wall_s = time.perf_counter() - t0
    return out


def _solve(ctx: SimContext, ci: float, space: Space, max_labels: int, cost_dom: bool = False) -> Certificate:
    """:func:`solve` under areas that apply at every level and always."""
    t0 = time.perf_counter()
    f = _search(ctx, ci, space, max_labels, cost_dom=cost_dom)
    out = Certificate(space, float(ci))
    out.stats, out.reasons, out.aborted = f.stats, f.reasons, f.aborted
    if f.n_fin == 0 or f.aborted:
        if f.n_fin == 0 and not f.aborted:
            out.reasons.append("no valid plan in the space")
        out.wall_s = time.perf_counter() - t0
        return out
    cost = total_cost(f.fuel_kg, f.time_s, float(ci)) + f.avoid_kg
    gbest = int(np.argmin(cost))
    out.lat, out.vert, r = f.plan(gbest, ci)
    out.best_kg = float(r["total_cost_kg"][0])
    out.certified = not out.reasons
    out.wall_s = time.perf_counter() - t0
    return out


@dataclass
class WindowBound:
    """One arrival window's certificate over a space: ``lower_bound_kg`` =
    the least fuel of any plan of the space arriving by the window's end (so
    no plan of the space inside the window burns less), ``best_kg`` the
    least fuel of the plans the search kept inside the window (lat, vert, its
    flight time time_s [s]; None when it kept none there). The window's
    optimum over the space lies in [lower_bound_kg, best_kg]; equal (gap 0)
    when the least-fuel plan arriving by the window's end arrives inside it."""

    lo_s: float
    hi_s: float
    lower_bound_kg: float | None
    best_kg: float | None
    lat: np.ndarray | None
    vert: np.ndarray | None
    certified: bool
    time_s: float | None = None

    @property
    def gap_pct(self) -> float | None:
        if self.lower_bound_kg is None or self.best_kg is None:
            return None
        return max(0.0, (self.best_kg - self.lower_bound_kg) / self.best_kg * 100.0)

    def summary(self) -> dict:
        return {"lower_bound_kg": None if self.lower_bound_kg is None else round(self.lower_bound_kg, 3),
                "best_kg": None if self.best_kg is None else round(self.best_kg, 3),
                "gap_pct": None if self.gap_pct is None else round(self.gap_pct, 5), "certified": self.certified}


def _in(space: Space, candidates) -> list:
    """The candidate (lat row, vert row) plans that belong to ``space``."""
    return [(np.asarray(la, dtype=np.int64), np.asarray(ve, dtype=np.int64)) for la, ve in candidates
            if space.contains(np.asarray(ve, dtype=np.int64))]


def solve_windows(ctx: SimContext, space: Space, windows, max_labels: int = MAX_LABELS,
                  candidates=()) -> tuple[list, dict, list]:
    """Minimum fuel per arrival window (``windows``: a Windows) over
    ``space`` from one label search: per window a :class:`WindowBound`, the
    search's statistics and the reasons nothing is certified (empty when
    the bounds are proofs). Bounds: the finals hold, for every plan of the
    space, one no later and burning no more fuel, so the least fuel arriving
    by the window's end bounds every plan inside the window; a plan inside
    the window can be pruned by one arriving before it, so the best kept
    inside is an upper bound only.
    Under areas with a level band or an active period: the bounds of the
    relaxed search, the best valid plan of the relaxed search, the
    restricted one and ``candidates`` as in :func:`solve`
    (:mod:`flightopt.optimize.dp_bounds`)."""
    pair = dp_bounds.split(ctx)
    if pair is None:
        return _solve_windows(ctx, space, windows, max_labels)
    (blo, slo, rlo), (bhi, shi, _) = (_solve_windows(c, space, windows, max_labels) for c in pair)
    out = []
    for q, (a, b) in enumerate(zip(blo, bhi)):
        rows = [None if w.lat is None else (w.lat, w.vert) for w in (a, b)] + _in(space, candidates)
        k, best, r = dp_bounds.fly(ctx, rows, 0.0, window=windows.one(q))
        if k is None:
            out.append(WindowBound(a.lo_s, a.hi_s, a.lower_bound_kg, None, None, None, a.certified))
        else:
            out.append(WindowBound(a.lo_s, a.hi_s, a.lower_bound_kg, best, *rows[k], a.certified,
                                   float(r["time_s"])))
    return out, {**slo, "labels": slo["labels"] + shi["labels"], "restricted": shi}, rlo


def _solve_windows(ctx: SimContext, space: Space, windows, max_labels: int) -> tuple[list, dict, list]:
    """:func:`solve_windows` under areas that apply at every level and always."""
    f = _search(ctx, 0.0, space, max_labels)
    return windows_of(f, windows, not f.reasons), f.stats, f.reasons


def windows_of(f: _Front, windows, ok: bool, cap_kg: float = np.inf) -> list:
    """Per window of ``windows`` its WindowBound from the finals of a
    minimum-fuel search ``f`` (lower bounds only when ``ok``). ``cap_kg``:
    the search dropped every plan costing more (branch and bound below a
    plan inside the window), so no lower bound exceeds it."""
    out = []
    t, fuel = f.time_s, f.fuel_kg + f.avoid_kg         # the windows' objective: fuel + the avoid areas' cost
    inside = windows.index(t) if f.n_fin else np.zeros(0, dtype=int)
    for k in range(windows.n):
        hi = windows.hi[k]
        by = (t <= hi) if windows.hi_closed[k] else (t < hi)
        lb = min(float(fuel[by].min()) if by.any() else np.inf, float(cap_kg)) if ok else None
        lb = None if lb is not None and not np.isfinite(lb) else lb
        inw = np.nonzero(inside == k)[0]
        if inw.size == 0:
            out.append(WindowBound(float(windows.lo[k]), float(hi), lb, None, None, None, ok))
            continue
        g = int(inw[np.argmin(fuel[inw])])
        lat, vert, r = f.plan(g, 0.0)
        out.append(WindowBound(float(windows.lo[k]), float(hi), lb, float(r["fuel_kg"][0] + r["airspace_kg"][0]),
                               lat, vert, ok,
                               float(r["time_s"][0])))
    return out


def _plan_of(lab, fin, fpath, gi, side, K, sec_end, climbs, states, finals, descents):
    """The encoded (lat row, vert row) of final ``gi``: the route from the
    label chain and the final's path, each section's state from the chain's
    label at the section's end node."""
    offsets = np.array(dp._offsets(lab, fin, fpath, gi, side), dtype=np.int64)
    state_at = {}
    q = int(fin[gi, G_LAB])
    cl = -1
    while q >= 0:
        state_at.setdefault(int(lab[q, L_I]), int(lab[q, L_ST]))
        if lab[q, L_CL] >= 0:
            cl = int(lab[q, L_CL])
        q = int(lab[q, L_PAR])
    vert = np.zeros(v_width(K), dtype=np.int64)
    vert[V_CLIMB_CAS], vert[V_CLIMB_MACH] = climbs[cl]
    for k in range(K):
        node = int(sec_end[k])
        # the label at the section's end node (or, when the final was finished from an earlier label, the latest
        # label of the chain before it)
        nodes = [i for i in state_at if i <= node]
        vert[v_alt(K, k)], vert[v_mach(K, k)] = states[state_at[max(nodes)]]
    vert[v_final_mach(K)] = finals[int(fin[gi, G_FM])]
    vert[v_descent_mach(K)], vert[v_descent_cas(K)] = descents[int(fin[gi, G_DESC])]
    return offsets, vert


def plan_rows(cert: Certificate):
    """The certificate's best plan as a FlightPlan (None without one)."""
    if cert.lat is None:
        return None
    return decode(cert.lat[None, :].astype(np.int16), cert.vert[None, :].astype(np.int32))[0]
