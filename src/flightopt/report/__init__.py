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


def profile_plot(result, path: str, title: str = "") -> None:
    """Altitude and speeds along the route (distance NM), TOC/EOC/TOD marked."""
    plt = _plt()
    tr = result.trajectory
    d = np.asarray(tr["dist_nm"])
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 6), dpi=110, sharex=True)
    ax1.plot(d, tr["alt_ft"], "k-", lw=1.5)
    ax1.set_ylabel("altitude (ft)")
    for name, pt, col in (("TOC", result.toc, "tab:green"), ("EOC", result.eoc, "tab:orange"),
                          ("TOD", result.tod, "tab:red")):
        if pt.get("dist_nm"):
            for ax in (ax1, ax2):
                ax.axvline(pt["dist_nm"], color=col, ls="--", lw=1)
            ax1.text(pt["dist_nm"], ax1.get_ylim()[1], name, color=col, ha="center", va="bottom", fontsize=8)
    ax2.plot(d, tr["cas_kt"], label="CAS (kt)")
    ax2.plot(d, tr["tas_kt"], label="TAS (kt)")
    ax2.plot(d, tr["gs_kt"], label="ground speed (kt)", alpha=0.7)
    ax2.set_ylabel("speed (kt)")
    ax2.set_xlabel("distance from WPT_init (NM)")
    ax3 = ax2.twinx()
    ax3.plot(d, tr["mach"], "m:", label="Mach")
    ax3.set_ylabel("Mach")
    ax2.legend(loc="lower center", fontsize=8, ncol=3)
    ax1.grid(alpha=0.3)
    ax2.grid(alpha=0.3)
    if title:
        ax1.set_title(title)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
