"""Plots. Matplotlib with the non-interactive Agg backend; no network."""

from __future__ import annotations

import numpy as np


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def envelope_plot(ac, mass_kg: float, path: str) -> None:
    """Altitude-Mach envelope of ``ac`` at ``mass_kg`` (ISA): valid Mach range at
    each 1,000 ft, the speed limits and the ceiling at each Mach."""
    from flightopt import atmosphere as isa
    from flightopt.units import FT

    plt = _plt()
    alts_ft = np.arange(20_000.0, np.floor(ac.max_alt_m / FT / 1000.0) * 1000.0 + 1.0, 1000.0)
    lo, hi = [], []
    for a in alts_ft:
        m0, m1 = ac.speed_range(mass_kg, a * FT, isa.temperature_isa(a * FT))
        lo.append(m0)
        hi.append(m1)
    _, mach_lim = ac.mach_limits(alts_ft * FT)
    md = ac.min_drag_mach(mass_kg, alts_ft * FT, isa.temperature_isa(alts_ft * FT))
    machs = np.arange(0.70, ac.mmo - 0.0099, 0.01)
    ceil = np.array([ac.ceiling(mass_kg, m) for m in machs]) / FT
    fig, ax = plt.subplots(figsize=(7, 5), dpi=110)
    ax.fill_betweenx(alts_ft, lo, hi, color="tab:green", alpha=0.3, label="valid speeds")
    ax.plot(mach_lim, alts_ft, "r-", label="MMO - 0.01 / VMO - 10 kt")
    ax.plot(md, alts_ft, "k--", label="minimum-drag Mach")
    ax.plot(machs, ceil, "b.-", label="ceiling (300 ft/min, MCRZ, n = 1.2)")
    ax.set_xlabel("Mach")
    ax.set_ylabel("pressure altitude (ft)")
    ax.set_title(f"{ac.type} ({ac.backend}) envelope at {mass_kg / 1000:.0f} t, ISA")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
