"""Plots drawn on figures made beforehand (report.prepare_plot) are the same PNG bytes as plots made at once."""

from __future__ import annotations

import numpy as np

from flightopt import report


def _profile():
    d = np.linspace(0.0, 2990.0, 160)
    alt = np.minimum(np.minimum(d * 200.0, 35_000.0), (2990.0 - d) * 300.0 + 10_000.0)
    traj = {"dist_nm": d, "alt_ft": alt, "cas_kt": 250 + 0.02 * alt / 10, "tas_kt": 250 + alt / 100,
            "gs_kt": 230 + alt / 110, "mach": 0.4 + alt / 80_000}
    return report.ProfileData(traj, {"dist_nm": 175.0}, {"dist_nm": 2500.0}, {"dist_nm": 2870.0})


def test_prepared_profile_and_convergence_plots_are_the_same_bytes(tmp_path):
    data = _profile()
    hist = [(g, 67_000.0 - 30 * np.log1p(g), 68_000.0 - 50 * np.log1p(g), 0.95) for g in range(300)]
    report.profile_plot(data, str(tmp_path / "p0.png"), "demo: valid")
    report.convergence_plot(hist, str(tmp_path / "c0.png"), "GA convergence")
    report.prepare_plot("profile")
    report.prepare_plot("convergence")
    report.prepare_plot("profile")                      # a second preparation replaces the first (closed)
    assert set(report._READY) == {"profile", "convergence"}
    report.profile_plot(data, str(tmp_path / "p1.png"), "demo: valid")
    report.convergence_plot(hist, str(tmp_path / "c1.png"), "GA convergence")
    assert not report._READY                            # taken by the plots
    report.profile_plot(data, str(tmp_path / "p2.png"), "demo: valid")     # and made at once again
    p0 = (tmp_path / "p0.png").read_bytes()
    assert p0 == (tmp_path / "p1.png").read_bytes() == (tmp_path / "p2.png").read_bytes()
    assert (tmp_path / "c0.png").read_bytes() == (tmp_path / "c1.png").read_bytes()
    assert len(report._plt().get_fignums()) == 0        # no figure left open
