"""Track cleaning: incomplete points, outliers, turn-rate spikes, gaps, estimated points."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from flightopt import geo
from flightopt.tracks.model import AIRBORNE_FT, GAP_S, LEVEL_TOL_FT, MAX_GS_KT, MAX_TURN_DEG_S, Track, _iso
from flightopt.units import NM


def _course(lat, lon):
    _, az, _ = geo.inverse(lat[:-1], lon[:-1], lat[1:], lon[1:])
    return np.asarray(az)


def clean(track: Track) -> Track:
    """Apply METHOD.md's cleaning rules; the returned track's ``report`` lists
    what was removed or filled and why."""
    report = list(track.report)
    tr = track
    # duplicates: same time (keep the first)
    dup = np.concatenate([[False], np.diff(tr.time_s) == 0.0])
    if dup.any():
        report.append({"rule": "duplicate points", "count": int(dup.sum()), "action": "removed",
                       "why": "same time as the previous point"})
        tr = tr.take(~dup)
    # time going backwards
    keep = np.ones(tr.n, dtype=bool)
    last = -np.inf
    for k in range(tr.n):
        if tr.time_s[k] <= last:
            keep[k] = False
        else:
            last = tr.time_s[k]
    if (~keep).any():
        report.append({"rule": "time going backwards", "count": int((~keep).sum()), "action": "removed",
                       "why": "time earlier than a previous point's"})
        tr = tr.take(keep)
    # impossible positions: implied ground speed, or a turn no airliner makes
    removed = 0
    for _ in range(20):
        if tr.n < 3:
            break
        d, _, _ = geo.inverse(tr.lat[:-1], tr.lon[:-1], tr.lat[1:], tr.lon[1:])
        dt = np.diff(tr.time_s)
        v = d / NM / dt * 3600.0
        crs = _course(tr.lat, tr.lon)
        turn = np.abs((np.diff(crs) + 180.0) % 360.0 - 180.0)
        dt2 = 0.5 * (dt[:-1] + dt[1:])
        air = (tr.alt_ft[1:-1] > AIRBORNE_FT) & (d[:-1] > 2.0 * NM) & (d[1:] > 2.0 * NM)
        bad = np.zeros(tr.n, dtype=bool)
        bad[1:-1] = air & (turn / dt2 > MAX_TURN_DEG_S) & (turn > 90.0)
        fast = v > MAX_GS_KT
        # a too-fast leg: drop the later point unless it is the last one
        idx = np.flatnonzero(fast) + 1
        bad[idx[idx < tr.n - 1]] = True
        if not bad.any():
            break
        removed += int(bad.sum())
        tr = tr.take(~bad)
    if removed:
        report.append({"rule": "impossible positions", "count": removed, "action": "removed",
                       "why": f"implied ground speed > {MAX_GS_KT:.0f} kt or a turn > 90 deg at > "
                              f"{MAX_TURN_DEG_S:g} deg/s"})
    # mid-flight altitude 0: estimated positions
    airborne = np.flatnonzero(tr.alt_ft > AIRBORNE_FT)
    alt = tr.alt_ft.copy()
    est = tr.estimated.copy()
    if airborne.size:
        a, b = airborne[0], airborne[-1]
        zero = np.flatnonzero((tr.alt_ft <= 0.0) & (np.arange(tr.n) > a) & (np.arange(tr.n) < b))
        agree = 0
        if zero.size:
            valid = np.flatnonzero(tr.alt_ft > 0.0)
            for k in zero:
                i = valid[np.searchsorted(valid, k) - 1]
                j = valid[np.searchsorted(valid, k)]
                if abs(tr.alt_ft[i] - tr.alt_ft[j]) <= LEVEL_TOL_FT:
                    alt[k] = tr.alt_ft[i]
                    agree += 1
                else:
                    f = (tr.time_s[k] - tr.time_s[i]) / (tr.time_s[j] - tr.time_s[i])
                    alt[k] = tr.alt_ft[i] + f * (tr.alt_ft[j] - tr.alt_ft[i])
            est[zero] = True
            report.append({"rule": "mid-flight altitude 0", "count": int(zero.size), "action": "altitude filled",
                           "why": f"estimated positions (no receiver coverage): position kept, altitude of the valid "
                                  f"points on both sides ({agree} where they agree, the others linear in time)"})
    tr = replace(tr, alt_ft=alt, estimated=est)
    # gaps
    gaps = gaps_of(tr)
    if gaps:
        report.append({"rule": "gaps", "count": len(gaps), "action": "kept",
                       "why": f"no point for more than {GAP_S / 60:.0f} min: the great circle between the gap's "
                              "ends is taken as the route"})
    return replace(tr, report=tuple(report))


def gaps_of(tr: Track, min_s: float = GAP_S) -> list[dict]:
    dt = np.diff(tr.time_s)
    out = []
    for k in np.flatnonzero(dt > min_s):
        out.append({"from_utc": _iso(tr.time_s[k]), "to_utc": _iso(tr.time_s[k + 1]),
                    "minutes": round(float(dt[k]) / 60.0, 1)})
    return out
