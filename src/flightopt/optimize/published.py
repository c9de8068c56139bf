"""The operators as published (METHOD.md section 10): what ``--operators
published`` runs, for a faithful reproduction of the thesis; ``tuned``
(:mod:`flightopt.optimize.operators`, the default) is the re-engineered set.

* random vertical plans: the initial cruise level among the levels with a
  valid Mach at the estimated mass after the climb, climb CAS uniform over
  its range, climb Mach (= the initial cruise Mach) inside that level's valid
  Mach range; every later section's altitude and Mach, the final Mach and
  the descent speeds uniform over the scenario's ranges with no envelope
  filter (altitudes raised so they never decrease);
* selection: a roulette wheel whose slice is proportional to the member's
  fitness 1 / total cost (our reading of "slice = cost / sum of costs",
  which read literally favours the costlier plans; the text calls it
  fitness-based): no sharpening, invalid members at their penalty cost;
* vertical mutation: a phase, then one of its genes, a new value uniform over
  its range (later altitudes raised);
* random lateral plans segment by segment, each segment's length drawn
  within the steps left before the grid's limit (so no clipping: plans do
  not ride the grid edge);
* the RTA's vertical crossover of Chapter 5: on the speeds, the altitudes or
  both, at a change node; altitudes with the higher parent's swap moved to
  the first later node where the other parent is at or above it.
"""

from __future__ import annotations

import numpy as np

from flightopt.optimize import operators as op
from flightopt import plan as pl

OPERATORS = ("tuned", "published")


def check(name: str) -> str:
    from flightopt.errors import FlightoptError

    if name not in OPERATORS:
        raise FlightoptError(f"operators {name!r}: choose one of {', '.join(OPERATORS)}")
    return name


def random_vertical_row(rng, tab: op.SectionTable, bounds: op.Bounds) -> np.ndarray:
    """A random vertical plan as published (see the module doc)."""
    K, L = tab.valid.shape
    row = np.empty(pl.v_width(K), dtype=np.int64)
    ok0 = tab.ok[0]
    j0 = int(op._pick(rng, ok0)) if ok0.size else int(rng.integers(0, L))
    row[pl.V_CLIMB_CAS] = int(rng.integers(bounds.climb_cas[0], bounds.climb_cas[1] + 1))
    if tab.valid[0, j0]:
        m0 = int(rng.integers(tab.lo[0, j0], tab.hi[0, j0] + 1))
    else:
        m0 = int(rng.integers(bounds.cruise_mach[0], bounds.cruise_mach[1] + 1))
    row[pl.V_CLIMB_MACH] = m0
    row[pl.v_alt(K, 0)] = tab.lv0 + j0
    row[pl.v_mach(K, 0)] = m0
    for k in range(1, K):
        row[pl.v_alt(K, k)] = tab.lv0 + int(rng.integers(0, L))
        row[pl.v_mach(K, k)] = int(rng.integers(bounds.cruise_mach[0], bounds.cruise_mach[1] + 1))
    alts = row[pl.v_alts(K)]
    op._raise_tail(alts, 1)
    row[pl.v_alts(K)] = alts
    row[pl.v_final_mach(K)] = int(rng.integers(bounds.cruise_mach[0], bounds.cruise_mach[1] + 1))
    # the descent speeds, which section 10 leaves unsaid, as the tuned draws: Mach from 0.70 (a descent Mach far
    # below the cruise Mach is no descent law), CAS uniform
    row[pl.v_descent_mach(K)] = int(rng.integers(max(bounds.descent_mach[0], 700), bounds.descent_mach[1] + 1))
    row[pl.v_descent_cas(K)] = int(rng.integers(bounds.descent_cas[0], bounds.descent_cas[1] + 1))
    return row


def vertical_mutation(rng, a: np.ndarray, K: int, tab: op.SectionTable, bounds: op.Bounds) -> np.ndarray:
    """One gene, a new value uniform over its range: the phase (climb,
    cruise, descent), then one of its genes (climb CAS, climb Mach or the
    initial altitude; a section's altitude or Mach, or the final Mach;
    descent CAS or Mach); later altitudes raised, none lowered."""
    child = a.copy()
    L = tab.valid.shape[1]
    phase = int(rng.integers(0, 3))
    if phase == 0:
        g = int(rng.integers(0, 3))
        if g == 0:
            child[pl.V_CLIMB_CAS] = int(rng.integers(bounds.climb_cas[0], bounds.climb_cas[1] + 1))
        elif g == 1:
            child[pl.V_CLIMB_MACH] = int(rng.integers(bounds.climb_mach[0], bounds.climb_mach[1] + 1))
        else:
            child[pl.v_alt(K, 0)] = tab.lv0 + int(rng.integers(0, L))
            _raise(child, K, 1)
    elif phase == 1:
        k = int(rng.integers(0, K + 1))
        if k == K:
            child[pl.v_final_mach(K)] = int(rng.integers(bounds.cruise_mach[0], bounds.cruise_mach[1] + 1))
        elif rng.integers(0, 2):
            lo = int(child[pl.v_alt(K, k - 1)]) - tab.lv0 if k > 0 else 0      # no step descent into this section
            child[pl.v_alt(K, k)] = tab.lv0 + int(rng.integers(lo, L))
            _raise(child, K, k + 1)
        else:
            child[pl.v_mach(K, k)] = int(rng.integers(bounds.cruise_mach[0], bounds.cruise_mach[1] + 1))
    elif rng.integers(0, 2):
        child[pl.v_descent_cas(K)] = int(rng.integers(bounds.descent_cas[0], bounds.descent_cas[1] + 1))
    else:
        child[pl.v_descent_mach(K)] = int(rng.integers(bounds.descent_mach[0], bounds.descent_mach[1] + 1))
    return child


def _raise(row, K, start):
    alts = row[pl.v_alts(K)]
    op._raise_tail(alts, start)
    row[pl.v_alts(K)] = alts


def roulette(rng, cost, k, penalty):
    """``k`` indices, each drawn with probability proportional to 1 / total
    cost (invalid members at their penalty cost)."""
    return op.spin(rng, roulette_wheel(cost, penalty), k)


def roulette_wheel(cost, penalty) -> np.ndarray:
    """The wheel of :func:`roulette` for one population (:func:`operators.wheel`)."""
    c = np.asarray(cost, dtype=float)
    return op.wheel(1.0 / np.maximum(c, 1e-9))


def random_lateral_row(rng, grid) -> np.ndarray:
    """A random route segment by segment: a lateral step among those that
    can be held at least one segment, held for a number of segments drawn
    within the steps left before the grid's limit (the diamond)."""
    n, nw = grid.n_seg, grid.nw
    lim = op.diamond(grid)
    off = np.zeros(n + 1, dtype=np.int64)
    i = 0
    while i < n:
        room = [(s, _room(off[i], s, i, lim, n)) for s in range(-nw, nw + 1)]
        room = [(s, r) for s, r in room if r >= 1]
        s, r = room[int(rng.integers(0, len(room)))]
        keep = int(rng.integers(1, r + 1))
        for t in range(1, keep + 1):
            off[i + t] = off[i] + s * t
        i += keep
    return off


def _room(o: int, s: int, i: int, lim, n: int) -> int:
    """How many segments step ``s`` can be held from offset ``o`` at node i
    while every node stays inside the diamond."""
    t = 0
    while i + t < n and abs(o + s * (t + 1)) <= lim[i + t + 1]:
        t += 1
    return t


def vertical_crossover(rng, a: np.ndarray, b: np.ndarray, K: int) -> np.ndarray:
    """Chapter 5's vertical crossover (child of ``a`` with ``b``'s tail): at a
    change node c, on the speeds (``b``'s Machs from c, final Mach and descent),
    the altitudes, or both. Altitudes: equal at c, ``b``'s from c; ``a``
    higher at c, ``b``'s from the first later section where ``b`` is at or
    above ``a``'s altitude at c (none: ``a`` keeps its own); ``a`` lower, ``b``'s
    from c (no descent)."""
    child = a.copy()
    if K < 2:
        return child
    c = int(rng.integers(1, K))
    what = int(rng.integers(0, 3))          # 0 speeds, 1 altitudes, 2 both
    if what in (0, 2):
        child[pl.v_machs(K, c)] = b[pl.v_machs(K, c)]
        child[pl.v_final_mach(K):] = b[pl.v_final_mach(K):]
    if what in (1, 2):
        ha, hb = int(a[pl.v_alt(K, c)]), int(b[pl.v_alt(K, c)])
        at = c
        if ha > hb:
            later = [k for k in range(c + 1, K) if int(b[pl.v_alt(K, k)]) >= ha]
            at = later[0] if later else K
        if at < K:
            child[pl.v_alts(K, at)] = b[pl.v_alts(K, at)]
        _raise(child, K, 1)
    return child


class OperatorSet:
    """The operators one run uses: ``tuned`` (operators.py) or ``published`` (this module)."""

    def __init__(self, name: str = "tuned"):
        self.name = check(name)
        self.published = name == "published"

    def random_lateral_row(self, rng, grid) -> np.ndarray:
        return random_lateral_row(rng, grid) if self.published else op.random_lateral_row(rng, grid)

    def random_vertical_row(self, rng, tab, bounds) -> np.ndarray:
        return random_vertical_row(rng, tab, bounds) if self.published else op.random_vertical_row(rng, tab, bounds)

    def vertical_mutation(self, rng, row, K, env, bounds, template, tab, uniform_share=None) -> np.ndarray:
        if self.published:
            return vertical_mutation(rng, row, K, tab, bounds)
        return op.vertical_mutation(rng, row, K, env, bounds, template, uniform_share=uniform_share)

    def rta_vertical_crossover(self, rng, a, b, K) -> np.ndarray:
        return vertical_crossover(rng, a, b, K) if self.published else op.vertical_crossover(rng, a, b, K)

    @property
    def seeds_fastest(self) -> bool:
        """Whether a third of the GA's initial members fly at the fastest valid speeds (tuned only)."""
        return not self.published
