"""Pure plan operators: random template plans drawn inside the envelope.

Every function takes an explicit ``numpy.random.Generator``; nothing uses
global random state, so a seed reproduces a run.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numba import njit

from flightopt import atmosphere as isa
from flightopt.aircraft.base import MMO_MARGIN
from flightopt.plan import (
    V_CLIMB_CAS,
    V_CLIMB_MACH,
    FlightPlan,
    LateralPlan,
    VerticalPlan,
    v_alt,
    v_alts,
    v_descent_cas,
    v_descent_mach,
    v_final_mach,
    v_mach,
    v_machs,
)
from flightopt.units import FT, KT


@dataclass(frozen=True, eq=False)
class Envelope:
    """Valid cruise Mach range per template level and mass bin, for a scenario."""

    levels_ft: np.ndarray       # (L,)
    masses_kg: np.ndarray       # (B,) ascending
    mach_lo: np.ndarray         # (L, B), NaN = no valid speed
    mach_hi: np.ndarray
    mass_at_node: np.ndarray    # (N + 1,) estimated mass along the route

    @cached_property
    def _masses(self) -> list:
        return self.masses_kg.tolist()

    def mass_bin(self, mass_kg: float) -> int:
        """The table's column for ``mass_kg``: the first mass at or above it,
        the heaviest beyond the table (``np.searchsorted`` then ``np.clip``, in
        plain Python: the GA's mutations ask thousands of times per run)."""
        b = bisect.bisect_left(self._masses, mass_kg) if mass_kg == mass_kg else len(self._masses)
        return min(b, len(self._masses) - 1)

    def mach_range(self, level_idx: int, mass_kg: float):
        b = self.mass_bin(mass_kg)
        return self.mach_lo[level_idx, b], self.mach_hi[level_idx, b]


def envelope_for(ctx) -> Envelope:
    """Envelope table of a simulation context: the template's cruise levels,
    masses from the landing estimate to the mass after a 250 kt climb from the
    start to the lowest cruise level (the initial cruise is drawn valid for
    that mass), temperature = the forecast's mean along the orthodrome at each level."""
    sc, ac, g, wx = ctx.scenario, ctx.aircraft, ctx.grid, ctx.weather
    v = sc.vertical
    levels = v.cruise_levels_ft()
    c = g.side
    la, lo = g.lat[:, c], g.lon[:, c]
    temps = np.array([float(np.mean(wx.interp(la, lo, isa.pressure(a * FT), ctx.start_time_s)[0])) for a in levels])
    m0 = _mass_after_climb(ctx, float(levels[0]))
    # trip-fuel estimate: level flight at mid-range conditions over the orthodrome, no wind
    h = 35_000 * FT
    t = float(isa.temperature_isa(h))
    ff = float(ac.level_fuel_flow(m0, h, 0.82, t))
    trip = ff * g.ort_m / float(isa.mach_to_tas(0.82, t)) * 0.85
    mass_at_node = m0 - min(trip, ctx.fuel_kg) * np.linspace(0.0, 1.0, g.n_seg + 1)
    masses = np.arange(np.floor((mass_at_node[-1] - 5_000.0) / 2_000.0) * 2_000.0, m0 + 2_001.0, 2_000.0)
    mach_hi = v.cruise_mach_max or ac.mmo - MMO_MARGIN
    lo_, hi_ = ac.envelope_table(levels * FT, masses, temps, mach_lo=v.cruise_mach_min, mach_hi=mach_hi)
    return Envelope(levels, masses, lo_, hi_, mass_at_node)


def _mass_after_climb(ctx, alt_ft: float) -> float:
    """Mass [kg] at the top of a 250 kt climb from the start to ``alt_ft`` along
    the orthodrome (the simulator's climb), or the start mass if that fails."""
    from flightopt import simulate

    v = ctx.scenario.vertical
    cas = max(int(np.ceil(v.climb_cas_min_kt)), int(round(ctx.scenario.start.cas_kt)))
    top = ctx.aircraft.mmo - MMO_MARGIN                # MMO - 0.01: an A320's is 0.81
    p = orthodrome_plan(ctx.grid, v, alt_ft, min(max(0.70, v.cruise_mach_min), top), climb_cas_kt=cas,
                        climb_mach=min(0.84, top), descent_cas_kt=290)
    r = simulate.simulate(p, ctx.with_policy("ncfp"))
    m = r.toc.get("mass_kg") or 0.0
    return float(m) if r.toc.get("alt_ft") == int(alt_ft) and 0.0 < m <= ctx.mass_kg else ctx.mass_kg


def random_lateral(rng: np.random.Generator, grid) -> LateralPlan:
    """A random lateral plan built segment by segment (METHOD.md section 6):
    pick a lateral step in [-Nw, Nw] that stays on the grid, keep it for a random
    number of along-track steps (up to the grid edge), repeat; the diamond is
    respected so the plan returns to 0 at the end."""
    return LateralPlan(tuple(_random_offsets(rng, grid).tolist()))


def _random_offsets(rng: np.random.Generator, grid) -> list:
    n, nw = grid.n_seg, grid.nw
    lim = diamond(grid)
    off = np.zeros(n + 1, dtype=np.int64)
    i = 0
    while i < n:
        step = int(rng.integers(-nw, nw + 1)) if nw > 0 else 0
        keep = int(rng.integers(1, n - i + 1))          # i + keep <= n
        i = _walk(off, i, keep, step, lim, nw)
    off[-1] = 0
    return off


@njit(cache=True)
def _walk(off, i, keep, step, lim, nw):
    """``keep`` nodes of a random route from node ``i``: move ``step`` lateral
    steps per segment, held inside the diamond ``lim`` and within ``nw`` of the
    previous node. Integers only: the same offsets as the loop in Python."""
    for _ in range(keep):
        cur = off[i]
        nxt = max(-lim[i + 1], min(lim[i + 1], cur + step))
        off[i + 1] = max(cur - nw, min(cur + nw, nxt))
        i += 1
    return i


def _pick(rng: np.random.Generator, seq):
    """One element of ``seq``, uniformly: the draw ``rng.choice(seq)`` makes
    (the same random stream), without its overhead."""
    return seq[int(rng.integers(0, len(seq)))]


def wheel(weights: np.ndarray) -> np.ndarray:
    """The cumulative shares of ``weights`` (> 0) as ``rng.choice(n, p=p)``
    with ``p = weights / weights.sum()`` builds them: once per population
    instead of once per draw (:func:`spin`)."""
    cdf = (weights / weights.sum()).cumsum()
    cdf /= cdf[-1]
    return cdf


def spin(rng: np.random.Generator, cdf: np.ndarray, k: int) -> np.ndarray:
    """``k`` indices drawn on the wheel ``cdf`` (:func:`wheel`): the indices
    and the random stream of ``rng.choice(cdf.size, size=k, p=p)``, which
    draws ``rng.random(k)`` and looks them up in the same cumulative shares
    (tests/test_ga.py checks both against numpy's)."""
    return cdf.searchsorted(rng.random(k), side="right").astype(np.int64, copy=False)


def _node_of_section(template, k: int) -> int:
    """Along-track node at which cruise section k starts (0: the initial cruise)."""
    return 0 if k == 0 else template.change_nodes[k - 1]


def random_plans(rng: np.random.Generator, ctx, n: int, env: Envelope | None = None) -> list[FlightPlan]:
    """``n`` random template plans: lateral segment by segment, vertical drawn
    inside the envelope (see :func:`random_vertical_row`)."""
    from flightopt.plan import decode

    env = env or envelope_for(ctx)
    tab = section_table(ctx, env)
    bounds = bounds_for(ctx)
    lat = np.array([random_lateral_row(rng, ctx.grid) for _ in range(n)], dtype=np.int64)
    vert = np.array([random_vertical_row(rng, tab, bounds) for _ in range(n)], dtype=np.int32)
    return decode(lat, vert)


def orthodrome_plan(grid, template, alt_ft: float, mach: float, climb_cas_kt=None, descent_cas_kt=None,
                    climb_mach=None, descent_mach=None) -> FlightPlan:
    """The great-circle plan at one level and Mach (a baseline)."""
    K = 1 + len(template.change_nodes)
    return FlightPlan(LateralPlan((0,) * (grid.n_seg + 1)), VerticalPlan(
        climb_cas_kt=climb_cas_kt or 300, climb_mach=climb_mach or mach, cruise_alt_ft=(int(alt_ft),) * K,
        cruise_mach=(mach,) * K, final_mach=mach, descent_mach=descent_mach or mach,
        descent_cas_kt=descent_cas_kt or 290))




# ---------------------------------------------------------------- encoded-array operators (GA)
def diamond(grid) -> np.ndarray:
    """Largest |offset| at every along-track node (computed once per grid; do not modify)."""
    lim = grid.__dict__.get("_diamond")
    if lim is None:
        lim = np.asarray(grid.max_offset(np.arange(grid.n_seg + 1)), dtype=np.int64)
        lim.setflags(write=False)
        object.__setattr__(grid, "_diamond", lim)
    return lim


def _diamond_list(grid) -> list:
    lim = grid.__dict__.get("_diamond_list")
    if lim is None:
        lim = diamond(grid).tolist()
        object.__setattr__(grid, "_diamond_list", lim)
    return lim


def parallel_lateral(grid, offset: int) -> np.ndarray:
    """A route parallel to the orthodrome at ``offset`` lateral steps, following
    the diamond near both ends."""
    lim = diamond(grid)
    return np.clip(np.full(grid.n_seg + 1, offset, dtype=np.int64), -lim, lim)


def lateral_crossover(rng, a: np.ndarray, b: np.ndarray, grid) -> np.ndarray:
    """Child = ``a`` up to a random inner node, then a transition that moves each
    step as far as allowed (Nw) towards ``b``'s offset at the next node, then ``b``."""
    n = a.size - 1
    c = int(rng.integers(1, n))
    lim = _diamond_list(grid)
    nw = grid.nw
    child = a.copy()
    bl = b.tolist()
    prev = int(a[c])
    for i in range(c + 1, n + 1):
        if prev == bl[i - 1]:                    # on b's route: b's own moves are valid, the rest is b
            child[i:] = b[i:]
            break
        step = min(max(bl[i] - prev, -nw), nw)
        prev = min(max(prev + step, -lim[i]), lim[i])
        child[i] = prev
    return child


def lateral_mutation(rng, a: np.ndarray, grid, uniform_share: float = 1.0) -> np.ndarray:
    """At a random inner node, change the offset by a step within Nw of the
    previous node's and shift all later offsets by the same amount, clipped to
    the grid. The new offset is drawn uniformly from the allowed ones with
    probability ``uniform_share``, else it is the current offset +- 1 lateral
    step (a creep move, for the RTA local search)."""
    n = a.size - 1
    k = int(rng.integers(1, n))
    lim = diamond(grid)
    lo = max(a[k - 1] - grid.nw, -lim[k])
    hi = min(a[k - 1] + grid.nw, lim[k])
    if uniform_share >= 1.0 or rng.random() < uniform_share:
        new = int(rng.integers(lo, hi + 1))
    else:
        new = int(min(max(a[k] + (1 if rng.random() < 0.5 else -1), lo), hi))
    child = a.copy()
    child[k:] = np.clip(a[k:] + (new - a[k]), -lim[k:], lim[k:])
    child[-1] = 0
    return child


def _raise_tail(alts: np.ndarray, start: int) -> None:
    """No step descents: later altitudes below the one at ``start`` - 1 are raised."""
    for j in range(max(start, 1), alts.size):
        if alts[j] < alts[j - 1]:
            alts[j] = alts[j - 1]


def vertical_crossover(rng, a: np.ndarray, b: np.ndarray, K: int) -> np.ndarray:
    """Swap the tails at a random cruise change node (sections c..K-1 of the
    cruise, the final Mach and the descent from ``b``), then raise any later
    altitude below the altitude at the crossover node."""
    c = int(rng.integers(1, K)) if K > 1 else 1
    child = a.copy()
    child[v_alts(K, c)] = b[v_alts(K, c)]               # altitudes (thousands of ft)
    child[v_machs(K, c)] = b[v_machs(K, c)]             # Machs
    child[v_final_mach(K):] = b[v_final_mach(K):]        # final Mach, descent Mach, descent CAS
    alts = child[v_alts(K)]
    _raise_tail(alts, c)
    child[v_alts(K)] = alts
    return child


@dataclass(frozen=True, eq=False)
class Bounds:
    """Ranges of the vertical genes for a scenario and aircraft (encoded units)."""

    climb_cas: tuple      # kt
    climb_mach: tuple     # thousandths
    descent_cas: tuple
    descent_mach: tuple
    cruise_mach: tuple


def bounds_for(ctx) -> Bounds:
    sc, ac = ctx.scenario, ctx.aircraft
    v = sc.vertical
    vmo10 = int(np.floor(ac.vmo_ms / KT - 10.0))
    mmo01 = int(round((ac.mmo - MMO_MARGIN) * 1000))
    m_start = float(isa.cas_to_mach(sc.start.cas_kt * KT, isa.pressure(sc.start.alt_ft * FT)))
    c_mach_lo = int(round((v.climb_mach_min or m_start) * 1000))
    d_mach_lo = int(round((v.descent_mach_min or m_start) * 1000))
    return Bounds(climb_cas=(int(np.ceil(v.climb_cas_min_kt)), min(int(v.climb_cas_max_kt or vmo10), vmo10)),
                  climb_mach=(c_mach_lo, int(round((v.climb_mach_max or ac.mmo - MMO_MARGIN) * 1000))),
                  descent_cas=(int(np.ceil(v.descent_cas_min_kt)), min(int(v.descent_cas_max_kt or vmo10), vmo10)),
                  descent_mach=(d_mach_lo, int(round((v.descent_mach_max or ac.mmo - MMO_MARGIN) * 1000))),
                  cruise_mach=(int(round(v.cruise_mach_min * 1000)), int(round((v.cruise_mach_max or ac.mmo - MMO_MARGIN)
                                                                                * 1000)) if True else mmo01))


UNIFORM_SHARE = 0.5
CREEP_MAX = 10


def _draw(rng, old: int, lo: int, hi: int, uniform_share: float | None = None) -> int:
    """A new value for a speed gene in [lo, hi]: half the time uniform over the
    range, half the time a small creep step (1-10 units: kt or Mach / 1000)
    from the old value, so that the search both explores and refines."""
    if hi <= lo:
        return int(lo)
    if rng.random() < (UNIFORM_SHARE if uniform_share is None else uniform_share):
        return int(rng.integers(lo, hi + 1))
    step = int(rng.integers(1, CREEP_MAX + 1)) * (1 if rng.random() < 0.5 else -1)
    return int(min(max(old + step, lo), hi))


def vertical_mutation(rng, a: np.ndarray, K: int, env: Envelope, bounds: Bounds, template,
                      uniform_share: float | None = None) -> np.ndarray:
    """Pick a phase (climb, cruise, descent), then one of its parameters, and
    draw a new value in its range (cruise values inside the envelope at the
    section's estimated mass); later altitudes are raised if needed.
    ``uniform_share`` overrides the share of uniform (vs creep) value draws."""
    u = uniform_share
    child = a.copy()
    phase = int(rng.integers(0, 3))
    lv0 = int(env.levels_ft[0] // 1000)
    if phase == 0:
        which = int(rng.integers(0, 3))
        if which == 0:
            child[V_CLIMB_CAS] = _draw(rng, child[V_CLIMB_CAS], *bounds.climb_cas, uniform_share=u)
        elif which == 1:
            child[V_CLIMB_MACH] = _draw(rng, child[V_CLIMB_MACH], *bounds.climb_mach, uniform_share=u)
        else:
            _mutate_section(rng, child, 0, K, env, bounds, template, lv0, alt=True, u=u)
    elif phase == 1:
        k = int(rng.integers(0, K + 1))              # K = the final (EOC -> TOD) Mach
        if k == K:
            child[v_final_mach(K)] = _draw(rng, child[v_final_mach(K)], *bounds.cruise_mach, uniform_share=u)
        else:
            _mutate_section(rng, child, k, K, env, bounds, template, lv0, alt=bool(rng.integers(0, 2)), u=u)
    else:
        if rng.integers(0, 2):
            child[v_descent_cas(K)] = _draw(rng, child[v_descent_cas(K)], *bounds.descent_cas, uniform_share=u)
        else:
            child[v_descent_mach(K)] = _draw(rng, child[v_descent_mach(K)], *bounds.descent_mach, uniform_share=u)
    return child


def _mutate_section(rng, child, k, K, env, bounds, template, lv0, alt: bool, u=None):
    m = env.mass_at_node[_node_of_section(template, k)]
    if alt:
        lo_level = 0 if k == 0 else int(child[v_alt(K, k - 1)]) - lv0
        ok = np.isfinite(env.mach_lo[:, env.mass_bin(m)]).tolist()
        cand = [j for j in range(max(lo_level, 0), env.levels_ft.size) if ok[j]]
        if not cand:
            cand = list(range(max(lo_level, 0), env.levels_ft.size))
        j = int(_pick(rng, cand))
        j_old = int(child[v_alt(K, k)]) - lv0
        delta = lv0 + j - int(child[v_alt(K, k)])
        if rng.random() < 0.5:      # shift the whole tail by the same amount (like the lateral mutation)
            child[v_alts(K, k)] = np.clip(child[v_alts(K, k)] + delta, lv0, lv0 + env.levels_ft.size - 1)
        child[v_alt(K, k)] = lv0 + j
        alts = child[v_alts(K)]
        _raise_tail(alts, k + 1)
        child[v_alts(K)] = alts
        lo, hi = env.mach_range(j, m)
        if np.isfinite(lo):
            mach = int(round(child[v_mach(K, k)]))
            lo0, hi0 = env.mach_range(j_old, m) if 0 <= j_old < env.levels_ft.size else (np.nan, np.nan)
            if np.isfinite(lo0) and hi0 > lo0:
                # keep the Mach's place in the valid range (a speed at the top stays at the top)
                f = min(max((mach / 1000.0 - lo0) / (hi0 - lo0), 0.0), 1.0)
                child[v_mach(K, k)] = int(round((lo + f * (hi - lo)) * 1000))
            elif not lo * 1000 - 1e-9 <= mach <= hi * 1000 + 1e-9:
                child[v_mach(K, k)] = int(rng.integers(int(np.ceil(lo * 1000 - 1e-9)), int(np.floor(hi * 1000 + 1e-9)) + 1))
    else:
        j = int(child[v_alt(K, k)]) - lv0
        lo, hi = env.mach_range(j, m) if 0 <= j < env.levels_ft.size else (np.nan, np.nan)
        if np.isfinite(lo):
            a, b = int(np.ceil(lo * 1000 - 1e-9)), int(np.floor(hi * 1000 + 1e-9))
        else:
            a, b = bounds.cruise_mach
        old = int(child[v_mach(K, k)])
        child[v_mach(K, k)] = _draw(rng, old, a, max(a, b), uniform_share=u)
        if rng.random() < 0.5:      # the same speed change for every later section (and the final Mach)
            delta = int(child[v_mach(K, k)]) - old
            lo_m, hi_m = bounds.cruise_mach
            tail = slice(v_mach(K, k + 1), v_final_mach(K) + 1)        # later Machs and the final Mach
            child[tail] = np.clip(child[tail] + delta, lo_m, hi_m)


@dataclass(frozen=True, eq=False)
class SectionTable:
    """Per cruise section: which template levels have a valid speed at the
    section's estimated mass, and the valid Mach range (thousandths)."""

    lv0: int                # lowest level, thousands of ft
    valid: np.ndarray       # (K, L) bool
    lo: np.ndarray          # (K, L) int, Mach x 1000
    hi: np.ndarray
    ok: tuple = ()          # per section: the indices of its valid levels
    draws: tuple = ()       # per section, per previous level index li (-1: none): (levels >= li, those <= li + 2,
    #                         valid[k, li], lo[k, li], hi[k, li]) as plain Python values (random_vertical_row)


def _draw_table(valid: np.ndarray, lo: np.ndarray, hi: np.ndarray, ok: tuple) -> tuple:
    K, L = valid.shape
    out = []
    for k in range(K):
        row = []
        for li in range(-1, L):
            kept = ok[k][ok[k] >= li] if li > 0 else ok[k]
            up = kept[kept <= li + 2]
            q = max(li, 0)
            row.append((tuple(int(x) for x in kept), tuple(int(x) for x in up), bool(valid[k, q]) and li >= 0,
                        int(lo[k, q]), int(hi[k, q])))
        out.append(tuple(row))
    return tuple(out)


def section_table(ctx, env: Envelope) -> SectionTable:
    v = ctx.scenario.vertical
    K = 1 + len(v.change_nodes)
    L = env.levels_ft.size
    lo = np.zeros((K, L), dtype=np.int64)
    hi = np.zeros((K, L), dtype=np.int64)
    valid = np.zeros((K, L), dtype=bool)
    for k in range(K):
        m = env.mass_at_node[_node_of_section(v, k)]
        for j in range(L):
            a, b = env.mach_range(j, m)
            if np.isfinite(a):
                valid[k, j] = True
                lo[k, j] = int(np.ceil(a * 1000 - 1e-9))
                hi[k, j] = int(np.floor(b * 1000 + 1e-9))
    ok = tuple(np.flatnonzero(row) for row in valid)
    return SectionTable(int(env.levels_ft[0] // 1000), valid, lo, hi, ok, _draw_table(valid, lo, hi, ok))


def random_vertical_row(rng, tab: SectionTable, bounds: Bounds) -> np.ndarray:
    """Encoded random vertical plan (see :func:`flightopt.plan.encode`) drawn
    inside the envelope: the initial level among those valid for the mass after
    the climb, then per section stay or climb one or two levels where valid.
    The genes are gathered in a list in the row's order (altitudes, Machs at
    :func:`v_alt` and :func:`v_mach`), drawn in the order of the plan."""
    K = len(tab.draws)
    alts, machs = [], []
    cm_lo, cm_hi = bounds.cruise_mach
    li = -1
    for k in range(K):
        ok, up, stay, _, _ = tab.draws[k][li + 1]
        if li < 0:
            j = ok[int(rng.integers(0, len(ok)))] if ok else 0
        elif (stay and rng.random() < 0.6) or not up:
            j = li
        else:
            j = up[int(rng.integers(0, len(up)))]
        li = j
        alts.append(tab.lv0 + j)
        _, _, here, lo, hi = tab.draws[k][j + 1]
        machs.append(int(rng.integers(lo, hi + 1)) if here else int(rng.integers(cm_lo, cm_hi + 1)))
    climb_cas = int(rng.integers(bounds.climb_cas[0], bounds.climb_cas[1] + 1))
    climb_mach = int(rng.integers(max(bounds.climb_mach[0], 700), bounds.climb_mach[1] + 1))
    descent_mach = int(rng.integers(max(bounds.descent_mach[0], 700), bounds.descent_mach[1] + 1))
    descent_cas = int(rng.integers(bounds.descent_cas[0], bounds.descent_cas[1] + 1))
    # final Mach = last section's
    return np.array([climb_cas, climb_mach, *alts, *machs, machs[-1], descent_mach, descent_cas], dtype=np.int64)


def random_speeds_row(rng, tab: SectionTable, bounds: Bounds, alts) -> np.ndarray:
    """Encoded random vertical plan at the given cruise altitudes (thousands of
    ft, one per section): every speed drawn in its range, cruise Machs inside
    the envelope at their section's level where it has a valid speed."""
    K = tab.valid.shape[0]
    row = random_vertical_row(rng, tab, bounds)
    row[v_alts(K)] = np.asarray(alts, dtype=np.int64)
    for k in range(K):
        j = int(row[v_alt(K, k)]) - tab.lv0
        if 0 <= j < tab.valid.shape[1] and tab.valid[k, j]:
            row[v_mach(K, k)] = int(rng.integers(tab.lo[k, j], tab.hi[k, j] + 1))
        else:
            row[v_mach(K, k)] = int(rng.integers(bounds.cruise_mach[0], bounds.cruise_mach[1] + 1))
    row[v_final_mach(K)] = row[v_mach(K, K - 1)]
    return row


def speed_mutation(rng, a: np.ndarray, K: int, tab: SectionTable, bounds: Bounds,
                   uniform_share: float | None = None) -> np.ndarray:
    """Mutate one speed gene (climb CAS or Mach, a section's Mach, the final
    Mach, descent Mach or CAS), altitudes untouched: the reference plan's
    speed-only search (METHOD.md section 8)."""
    child = a.copy()
    g = int(rng.integers(0, K + 5))
    if g == 0:
        child[V_CLIMB_CAS] = _draw(rng, child[V_CLIMB_CAS], *bounds.climb_cas, uniform_share=uniform_share)
    elif g == 1:
        child[V_CLIMB_MACH] = _draw(rng, child[V_CLIMB_MACH], *bounds.climb_mach, uniform_share=uniform_share)
    elif g < K + 3:
        q = v_mach(K, g - 2)                      # section Machs, then the final Mach
        k = min(g - 2, K - 1)
        j = int(child[v_alt(K, k)]) - tab.lv0
        if 0 <= j < tab.valid.shape[1] and tab.valid[k, j]:
            lo, hi = int(tab.lo[k, j]), int(tab.hi[k, j])
        else:
            lo, hi = bounds.cruise_mach
        child[q] = _draw(rng, child[q], lo, max(lo, hi), uniform_share=uniform_share)
    elif g == K + 3:
        child[v_descent_mach(K)] = _draw(rng, child[v_descent_mach(K)], *bounds.descent_mach, uniform_share=uniform_share)
    else:
        child[v_descent_cas(K)] = _draw(rng, child[v_descent_cas(K)], *bounds.descent_cas, uniform_share=uniform_share)
    return child


def legal_routes(ctx, lat: np.ndarray) -> np.ndarray:
    """Route rows moved off the segments through static closed airspace (to
    the nearest route that avoids them, see ``Airspace.repair``); unchanged
    without airspace. The optimisers pass every new route through it, so no
    evaluation is spent on a route that is closed at every level."""
    sp = ctx.airspace
    return lat if sp is None or not sp.blocked.any() else sp.repair_rows(lat)


def random_lateral_row(rng, grid) -> np.ndarray:
    """:func:`random_lateral` as an encoded row."""
    return _random_offsets(rng, grid)


def fastest_row(row: np.ndarray, tab: SectionTable, bounds: Bounds) -> np.ndarray:
    """The same levels at the fastest valid speeds: every cruise Mach at the top
    of its valid range, climb and descent at the highest CAS and Mach allowed."""
    K = tab.valid.shape[0]
    out = row.copy()
    for k in range(K):
        j = int(out[v_alt(K, k)]) - tab.lv0
        out[v_mach(K, k)] = tab.hi[k, j] if tab.valid[k, j] else bounds.cruise_mach[1]
    out[v_final_mach(K)] = out[v_mach(K, K - 1)]
    out[0], out[1] = bounds.climb_cas[1], bounds.climb_mach[1]
    out[v_descent_mach(K)], out[v_descent_cas(K)] = bounds.descent_mach[1], bounds.descent_cas[1]
    return out
