"""Pure plan operators: random template plans drawn inside the envelope.

Every function takes an explicit ``numpy.random.Generator``; nothing uses
global random state, so a seed reproduces a run.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flightopt import atmosphere as isa
from flightopt.plan import FlightPlan, LateralPlan, VerticalPlan
from flightopt.simulate import engine as E
from flightopt.units import FT, KT, NM


@dataclass(frozen=True, eq=False)
class Envelope:
    """Valid cruise Mach range per template level and mass bin, for a scenario."""

    levels_ft: np.ndarray       # (L,)
    masses_kg: np.ndarray       # (B,) ascending
    mach_lo: np.ndarray         # (L, B), NaN = no valid speed
    mach_hi: np.ndarray
    mass_at_node: np.ndarray    # (N + 1,) estimated mass along the route

    def mach_range(self, level_idx: int, mass_kg: float):
        b = int(np.clip(np.searchsorted(self.masses_kg, mass_kg), 0, self.masses_kg.size - 1))
        return self.mach_lo[level_idx, b], self.mach_hi[level_idx, b]


def envelope_for(ctx) -> Envelope:
    """Envelope table of a simulation context: the template's cruise levels,
    masses from the landing estimate to the start mass, temperature = the
    forecast's mean along the orthodrome at each level."""
    sc, ac, g, wx = ctx.scenario, ctx.aircraft, ctx.grid, ctx.weather
    v = sc.vertical
    levels = v.cruise_levels_ft()
    c = g.side
    la, lo = g.lat[:, c], g.lon[:, c]
    temps = np.array([float(np.mean(wx.interp(la, lo, isa.pressure(a * FT), ctx.cf[E.T0])[0])) for a in levels])
    m0 = ctx.mass_kg
    # trip-fuel estimate: level flight at mid-range conditions over the orthodrome, no wind
    h = 35_000 * FT
    t = float(isa.temperature_isa(h))
    ff = float(ac.level_fuel_flow(m0, h, 0.82, t))
    trip = ff * g.ort_m / float(isa.mach_to_tas(0.82, t)) * 0.85
    mass_at_node = m0 - min(trip, ctx.fuel_kg) * np.linspace(0.0, 1.0, g.n_seg + 1)
    masses = np.arange(np.floor((mass_at_node[-1] - 5_000.0) / 2_000.0) * 2_000.0, m0 + 2_001.0, 2_000.0)
    mach_hi = v.cruise_mach_max or ac.mmo - 0.01
    lo_, hi_ = ac.envelope_table(levels * FT, masses, temps, mach_lo=v.cruise_mach_min, mach_hi=mach_hi)
    return Envelope(levels, masses, lo_, hi_, mass_at_node)


def random_lateral(rng: np.random.Generator, grid) -> LateralPlan:
    """A random lateral plan built segment by segment (METHOD.md section 6):
    pick a lateral step in [-Nw, Nw] that stays on the grid, keep it for a random
    number of along-track steps (up to the grid edge), repeat; the diamond is
    respected so the plan returns to 0 at the end."""
    n, nw = grid.n_seg, grid.nw
    off = np.zeros(n + 1, dtype=np.int64)
    i = 0
    while i < n:
        step = int(rng.integers(-nw, nw + 1)) if nw > 0 else 0
        keep = int(rng.integers(1, n - i + 1))
        for _ in range(keep):
            if i >= n:
                break
            nxt = off[i] + step
            lim = int(grid.max_offset(i + 1))
            nxt = int(np.clip(nxt, -lim, lim))
            nxt = int(np.clip(nxt, off[i] - nw, off[i] + nw))
            off[i + 1] = nxt
            i += 1
    off[-1] = 0
    return LateralPlan(tuple(int(x) for x in off))


def _node_of_section(template, k: int) -> int:
    """Along-track node at which cruise section k starts (0: the initial cruise)."""
    return 0 if k == 0 else template.change_nodes[k - 1]


def random_vertical(rng: np.random.Generator, ctx, env: Envelope) -> VerticalPlan:
    """A random vertical plan of the template, drawn inside the envelope at the
    estimated mass of each cruise section (altitudes never decrease)."""
    sc, ac = ctx.scenario, ctx.aircraft
    v = sc.vertical
    vmo10 = ac.vmo_ms / KT - 10.0
    mmo01 = ac.mmo - 0.01
    K = 1 + len(v.change_nodes)
    alts, machs = [], []
    li = None
    for k in range(K):
        m = env.mass_at_node[_node_of_section(v, k)]
        cand = [j for j in range(env.levels_ft.size) if (li is None or j >= li)
                and np.isfinite(env.mach_range(j, m)[0])]
        if not cand:
            cand = [li if li is not None else 0]
        if li is None:
            j = int(rng.choice(cand))
        else:
            # mostly stay, sometimes climb 1-2 levels
            up = [c for c in cand if c <= li + 2]
            j = li if (li in cand and rng.random() < 0.6) or not up else int(rng.choice(up))
        lo, hi = env.mach_range(j, m)
        if not np.isfinite(lo):
            lo, hi = v.cruise_mach_min, mmo01
        machs.append(round(float(rng.uniform(lo, hi)), 3))
        alts.append(int(env.levels_ft[j]))
        li = j
    c_lo = v.climb_cas_min_kt
    c_hi = min(v.climb_cas_max_kt or vmo10, vmo10)
    climb_cas = int(rng.integers(int(np.ceil(c_lo)), int(np.floor(c_hi)) + 1))
    mach_min_climb = v.climb_mach_min or float(isa.cas_to_mach(sc.start.cas_kt * KT, isa.pressure(sc.start.alt_ft * FT)))
    climb_mach = round(float(rng.uniform(max(mach_min_climb, 0.70), v.climb_mach_max or mmo01)), 3)
    d_lo = v.descent_cas_min_kt
    d_hi = min(v.descent_cas_max_kt or vmo10, vmo10)
    descent_cas = int(rng.integers(int(np.ceil(d_lo)), int(np.floor(d_hi)) + 1))
    descent_mach = round(float(rng.uniform(max(v.descent_mach_min or 0.70, 0.70), v.descent_mach_max or mmo01)), 3)
    final_mach = machs[-1]
    return VerticalPlan(climb_cas_kt=climb_cas, climb_mach=climb_mach, cruise_alt_ft=tuple(alts),
                        cruise_mach=tuple(machs), final_mach=final_mach, descent_mach=descent_mach,
                        descent_cas_kt=descent_cas)


def random_plans(rng: np.random.Generator, ctx, n: int, env: Envelope | None = None) -> list[FlightPlan]:
    env = env or envelope_for(ctx)
    return [FlightPlan(random_lateral(rng, ctx.grid), random_vertical(rng, ctx, env)) for _ in range(n)]


def orthodrome_plan(grid, template, alt_ft: float, mach: float, climb_cas_kt=None, descent_cas_kt=None,
                    climb_mach=None, descent_mach=None) -> FlightPlan:
    """The great-circle plan at one level and Mach (a baseline)."""
    K = 1 + len(template.change_nodes)
    return FlightPlan(LateralPlan((0,) * (grid.n_seg + 1)), VerticalPlan(
        climb_cas_kt=climb_cas_kt or 300, climb_mach=climb_mach or mach, cruise_alt_ft=(int(alt_ft),) * K,
        cruise_mach=(mach,) * K, final_mach=mach, descent_mach=descent_mach or mach,
        descent_cas_kt=descent_cas_kt or 290))


__all__ = ["Envelope", "envelope_for", "random_lateral", "random_vertical", "random_plans", "orthodrome_plan", "NM"]
