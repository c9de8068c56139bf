"""Track analysis: the 10,000 ft cut points, level segments, altitude steps, a description."""

from __future__ import annotations

import numpy as np

from flightopt.errors import TrackError
from flightopt.tracks.model import CUT_FT, LEVEL_MIN_S, LEVEL_TOL_FT, Track, _iso
from flightopt.tracks.cleaning import gaps_of
from flightopt.units import NM


def cut_points(tr: Track) -> tuple[int, int]:
    """Indices of the climb point and the descent point with the highest
    altitude <= 10,000 ft (METHOD.md section 8, step 2). Raises TrackError
    when the track never climbs above 10,000 ft."""
    above = np.flatnonzero(tr.alt_ft > CUT_FT)
    if above.size == 0:
        raise TrackError(f"track {tr.meta.get('file', '')}: never above {CUT_FT:,.0f} ft "
                         f"(highest {tr.alt_ft.max():,.0f} ft): no climb/descent cut points")
    first, last = above[0], above[-1]
    climb = np.flatnonzero(tr.alt_ft[:first] <= CUT_FT)
    desc = np.flatnonzero(tr.alt_ft[last + 1:] <= CUT_FT) + last + 1
    if climb.size == 0 or desc.size == 0:
        raise TrackError(f"track {tr.meta.get('file', '')}: starts or ends above {CUT_FT:,.0f} ft: the climb or "
                         "descent through 10,000 ft is not recorded")
    i0 = int(climb[np.argmax(tr.alt_ft[climb] + 1e-6 * climb)])     # the highest; the latest on ties
    i1 = int(desc[np.argmax(tr.alt_ft[desc] - 1e-6 * desc)])        # the highest; the earliest on ties
    return i0, i1


def level_segments(tr: Track, i0: int = 0, i1: int | None = None) -> list[dict]:
    """Level flight segments between i0 and i1: runs of points within
    LEVEL_TOL_FT of a level (rounded to 100 ft) for at least LEVEL_MIN_S."""
    i1 = tr.n - 1 if i1 is None else i1
    segs = []
    k = i0
    while k <= i1:
        lvl = tr.alt_ft[k]
        j = k
        while j + 1 <= i1 and abs(tr.alt_ft[j + 1] - lvl) <= LEVEL_TOL_FT:
            j += 1
        if tr.time_s[j] - tr.time_s[k] >= LEVEL_MIN_S and lvl > CUT_FT:
            level = float(np.median(tr.alt_ft[k:j + 1]))
            segs.append({"i0": int(k), "i1": int(j), "alt_ft": level})
        k = j + 1
    return segs


def altitude_steps(tr: Track, i0: int, i1: int) -> list[dict]:
    """The cruise altitude steps: the first cruise level, then each change of
    level by 1,000 ft or more (FL to the nearest 100 ft; where the step starts:
    point index, position, distance from i0 and time)."""
    segs = level_segments(tr, i0, i1)
    if not segs:
        return []
    top = max(s["alt_ft"] for s in segs)
    cruise = [s for s in segs if s["alt_ft"] >= min(top - 12000.0, 0.8 * top)]
    dist = tr.along_track_m()
    out = []
    for s in cruise:
        if out and abs(s["alt_ft"] - out[-1]["alt_ft"]) < 1000.0 - LEVEL_TOL_FT:
            continue
        k = s["i0"] if not out else _step_start(tr, out[-1]["i_end"], s["i0"])
        out.append({"i": int(k), "i_end": int(s["i1"]), "alt_ft": s["alt_ft"], "fl": int(round(s["alt_ft"] / 100.0)),
                    "lat": float(tr.lat[k]), "lon": float(tr.lon[k]),
                    "dist_nm": float((dist[k] - dist[i0]) / NM), "time_utc": _iso(tr.time_s[k])})
    for o in out:
        o.pop("i_end")
    return out


def _step_start(tr, a, b) -> int:
    """Last point of the previous level before the climb to the next (between a and b)."""
    lvl = tr.alt_ft[a]
    k = a
    while k + 1 < b and abs(tr.alt_ft[k + 1] - lvl) <= LEVEL_TOL_FT:
        k += 1
    return k


def info(tr: Track) -> dict:
    """Summary for ``flightopt track info``."""
    out = {k: v for k, v in tr.meta.items() if v is not None}
    out.update({"points": tr.n, "start_utc": _iso(tr.time_s[0]), "end_utc": _iso(tr.time_s[-1]),
                "duration_h": round(float(tr.time_s[-1] - tr.time_s[0]) / 3600.0, 3),
                "max_alt_ft": float(tr.alt_ft.max()), "gaps_over_10_min": gaps_of(tr),
                "estimated_points": int(tr.estimated.sum()), "cleaning": list(tr.report)})
    try:
        i0, i1 = cut_points(tr)
    except TrackError as e:
        out["cut_points"] = {"error": str(e)}
        out["altitude_steps"] = []
        return out
    dist = tr.along_track_m()
    out["cut_points"] = {
        name: {"index": int(i), "time_utc": _iso(tr.time_s[i]), "lat": float(tr.lat[i]), "lon": float(tr.lon[i]),
               "alt_ft": float(tr.alt_ft[i])} for name, i in (("climb", i0), ("descent", i1))}
    out["segment"] = {"duration_h": round(float(tr.time_s[i1] - tr.time_s[i0]) / 3600.0, 3),
                      "track_nm": round(float((dist[i1] - dist[i0]) / NM), 1)}
    out["altitude_steps"] = altitude_steps(tr, i0, i1)
    return out
