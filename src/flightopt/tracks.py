"""Recorded flight tracks: readers, cleaning, and the reference-plan geometry
(METHOD.md section 8).

Readers (:func:`read`) detect the format from the file:

* Flightradar24 JSON (``result.response.data.flight.track``, as the
  ``traffic`` package's samples);
* CSV with columns ``time`` (ISO-8601 UTC or epoch seconds), ``lat``,
  ``lon``, ``alt_ft`` and optionally ``gs_kt``, ``heading``;
* OpenSky / ``traffic`` style CSV or parquet: ``timestamp``, ``latitude``,
  ``longitude`` and ``altitude`` [ft] (``traffic``), or ``time``, ``lat``,
  ``lon`` and ``baroaltitude`` / ``geoaltitude`` [m] (OpenSky state vectors).

:func:`clean` applies METHOD.md's rules and reports every change:
duplicates and times going backwards are dropped, so are points whose
position implies an impossible ground speed or turn for an airliner;
mid-flight altitude-0 points (positions estimated without receiver coverage)
keep their position and take the altitude of the valid points on both sides
when they agree (else linear in time between them); gaps longer than 10
minutes are reported (the great circle between their ends is the route).

Units: times in s since the Unix epoch, positions in deg, altitudes in ft
(the recorded pressure altitude), ground speed in kt: the track is the
aviation edge; the geometry helpers return metres.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field, replace

import numpy as np

from flightopt import geo
from flightopt.errors import TrackError
from flightopt.units import FT, KT_4DP, NM, utc_iso

GAP_S = 600.0                 # gaps longer than this are reported
MAX_GS_KT = 750.0             # a position implying more is an outlier
MAX_TURN_DEG_S = 6.0          # twice the standard rate turn (3 deg/s)
AIRBORNE_FT = 1000.0          # above this the aircraft is in flight
LEVEL_TOL_FT = 150.0          # a level flight segment stays within this of its level
LEVEL_MIN_S = 300.0           # and lasts at least this long
CUT_FT = 10000.0              # the studied segment starts and ends at 10,000 ft


@dataclass(frozen=True, eq=False)
class Track:
    """A recorded track. Arrays of one value per point."""

    time_s: np.ndarray
    lat: np.ndarray
    lon: np.ndarray
    alt_ft: np.ndarray
    gs_kt: np.ndarray              # NaN where not recorded
    heading: np.ndarray            # NaN where not recorded
    estimated: np.ndarray          # bool: altitude filled in by cleaning
    meta: dict = field(default_factory=dict)
    report: tuple = ()             # cleaning report: dicts with rule, count, action, why

    @property
    def n(self) -> int:
        return int(self.time_s.size)

    def take(self, keep) -> "Track":
        keep = np.asarray(keep)
        return replace(self, time_s=self.time_s[keep], lat=self.lat[keep], lon=self.lon[keep],
                       alt_ft=self.alt_ft[keep], gs_kt=self.gs_kt[keep], heading=self.heading[keep],
                       estimated=self.estimated[keep])

    def along_track_m(self) -> np.ndarray:
        """Cumulative geodesic distance [m] from the first point."""
        d, _, _ = geo.inverse(self.lat[:-1], self.lon[:-1], self.lat[1:], self.lon[1:])
        return np.concatenate([[0.0], np.cumsum(d)])

    def to_csv(self, path) -> None:
        """Write the flightopt CSV format (time ISO UTC, lat, lon, alt_ft, gs_kt, heading)."""
        with open(path, "w") as fh:
            fh.write("time,lat,lon,alt_ft,gs_kt,heading\n")
            for k in range(self.n):
                fh.write(f"{_iso(self.time_s[k])},{self.lat[k]:.6f},{self.lon[k]:.6f},{self.alt_ft[k]:.0f},"
                         f"{_num(self.gs_kt[k])},{_num(self.heading[k])}\n")


def _num(x) -> str:
    return "" if not np.isfinite(x) else f"{x:g}"


def _iso(t: float) -> str:
    return utc_iso(t)


# ---------------------------------------------------------------- readers
def read(path) -> Track:
    """Read a recorded track (format detected from the content). Raises
    :class:`TrackError` naming the file and the problem."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise TrackError(f"{path}: no such file")
    if os.path.getsize(path) == 0:
        raise TrackError(f"{path}: the file is empty")
    with open(path, "rb") as fh:
        head = fh.read(4)
    if head == b"PAR1":
        return _read_table(path, _read_parquet(path))
    with open(path, "rb") as fh:
        raw = fh.read()
    text = raw.decode("utf-8", errors="replace").lstrip()
    if text.startswith("{") or text.startswith("["):
        try:
            doc = json.loads(text)
        except json.JSONDecodeError as e:
            raise TrackError(f"{path}: not valid JSON (truncated or corrupt?): {e.msg} at line {e.lineno} "
                             f"column {e.colno}") from None
        except RecursionError:
            raise TrackError(f"{path}: JSON nested too deeply to be a track") from None
        return _read_fr24(path, doc)
    return _read_table(path, _read_csv(path))


def _read_fr24(path, doc) -> Track:
    try:
        flight = doc["result"]["response"]["data"]["flight"]
        pts = flight["track"]
    except (KeyError, TypeError):
        raise TrackError(f"{path}: JSON but not a Flightradar24 flight (no result.response.data.flight.track); "
                         "supported: Flightradar24 JSON, CSV (time, lat, lon, alt_ft), OpenSky/traffic CSV or "
                         "parquet") from None
    if not isinstance(pts, list) or not pts:
        raise TrackError(f"{path}: the Flightradar24 track holds no points")
    cols = {k: [] for k in ("t", "lat", "lon", "alt", "gs", "hdg")}
    for k, p in enumerate(pts):
        try:
            cols["t"].append(float(p["timestamp"]))
            cols["lat"].append(float(p["latitude"]))
            cols["lon"].append(float(p["longitude"]))
            alt = p["altitude"]
            cols["alt"].append(float(alt["feet"] if isinstance(alt, dict) else alt))
            sp = p.get("speed")
            cols["gs"].append(float(sp["kts"]) if isinstance(sp, dict) and sp.get("kts") is not None else np.nan)
            h = p.get("heading")
            cols["hdg"].append(float(h) if h is not None else np.nan)
        except (KeyError, TypeError, ValueError):
            raise TrackError(f"{path}: track point {k} lacks timestamp, latitude, longitude or altitude") from None

    def g(*keys):
        d = flight
        for k in keys:
            if not isinstance(d, dict) or d.get(k) is None:
                return None
            d = d[k]
        return d

    meta = {"source": "Flightradar24 JSON", "file": os.path.basename(path),
            "flight": g("identification", "number", "default"), "callsign": g("identification", "callsign"),
            "aircraft": g("aircraft", "model", "code"), "aircraft_name": g("aircraft", "model", "text"),
            "registration": g("aircraft", "identification", "registration"),
            "origin": g("airport", "origin", "code", "icao"), "destination": g("airport", "destination", "code", "icao")}
    return _make(path, cols, meta)


def _read_csv(path):
    import pandas as pd

    try:
        return pd.read_csv(path)
    except Exception as e:       # pandas raises many kinds for unreadable text
        raise TrackError(f"{path}: not a readable CSV track: {e}") from None


def _read_parquet(path):
    import pandas as pd

    try:
        return pd.read_parquet(path)
    except ImportError:
        raise TrackError(f"{path}: reading parquet needs pyarrow (pip install pyarrow)") from None
    except Exception as e:
        raise TrackError(f"{path}: not a readable parquet file: {e}") from None


TABLE_FORMATS = (
    # (name, time, lat, lon, altitude column, altitude unit factor to ft, gs column, heading column)
    ("flightopt CSV", "time", "lat", "lon", "alt_ft", 1.0, "gs_kt", "heading"),
    ("traffic", "timestamp", "latitude", "longitude", "altitude", 1.0, "groundspeed", "track"),
    ("OpenSky state vectors", "time", "lat", "lon", "baroaltitude", 1.0 / FT, "velocity", "heading"),
    ("OpenSky state vectors", "time", "lat", "lon", "geoaltitude", 1.0 / FT, "velocity", "heading"),
)


def _read_table(path, df) -> Track:
    cols = {c.strip().lower(): c for c in df.columns}
    for name, tc, la, lo, al, f_alt, gs, hd in TABLE_FORMATS:
        if all(c in cols for c in (tc, la, lo, al)):
            break
    else:
        raise TrackError(f"{path}: columns {list(df.columns)[:8]} match no track format; need time, lat, lon, "
                         "alt_ft (flightopt CSV), timestamp, latitude, longitude, altitude (traffic) or time, "
                         "lat, lon, baroaltitude (OpenSky)")
    if len(df) == 0:
        raise TrackError(f"{path}: the track holds no points")
    t = _times(path, df[cols[tc]])
    out = {"t": t}
    for key, c in (("lat", la), ("lon", lo), ("alt", al)):
        v = np.asarray(df[cols[c]], dtype=float) if c in cols else None
        out[key] = v
    out["alt"] = out["alt"] * f_alt
    f_gs = (1.0 / KT_4DP) if name.startswith("OpenSky") else 1.0
    out["gs"] = np.asarray(df[cols[gs]], dtype=float) * f_gs if gs in cols else np.full(len(df), np.nan)
    out["hdg"] = np.asarray(df[cols[hd]], dtype=float) if hd in cols else np.full(len(df), np.nan)
    meta = {"source": name, "file": os.path.basename(path)}
    for key in ("callsign", "icao24", "typecode", "aircraft", "origin", "destination", "registration"):
        if key in cols and df[cols[key]].notna().any():
            meta["aircraft" if key == "typecode" else key] = str(df[cols[key]].dropna().iloc[0])
    return _make(path, out, meta)


def from_dataframe(df, name: str = "<DataFrame>") -> Track:
    """A track from a pandas DataFrame in traffic's columns (timestamp,
    latitude, longitude, altitude [ft], groundspeed [kt], track), OpenSky's
    (time, lat, lon, baroaltitude [m], velocity [m/s], heading) or
    flightopt's CSV columns (time, lat, lon, alt_ft, gs_kt, heading) — e.g.
    ``traffic.core.Flight.data`` or a trajectory of :func:`flightopt.plan_flight`.
    ``name`` names it in errors. Clean it with :func:`clean` as any read track."""
    tr = _read_table(name, df)
    return replace(tr, meta={**tr.meta, "file": name})


def _times(path, s) -> np.ndarray:
    import pandas as pd

    if np.issubdtype(np.asarray(s).dtype, np.number):
        return np.asarray(s, dtype=float)
    try:
        ts = pd.to_datetime(s, utc=True, format="ISO8601")
    except (ValueError, TypeError):
        raise TrackError(f"{path}: time column: not ISO-8601 UTC times or epoch seconds "
                         f"(first value {str(s.iloc[0])!r})") from None
    return (ts - pd.Timestamp("1970-01-01", tz="UTC")).dt.total_seconds().to_numpy(dtype=float)


def _make(path, cols, meta) -> Track:
    arr = {k: np.asarray(v, dtype=float) for k, v in cols.items()}
    n = arr["t"].size
    for k in ("t", "lat", "lon", "alt"):
        bad = ~np.isfinite(arr[k])
        if bad.all():
            raise TrackError(f"{path}: no valid {k} values")
    if np.any(np.abs(arr["lat"][np.isfinite(arr["lat"])]) > 90.0):
        raise TrackError(f"{path}: latitude outside [-90, 90]")
    ok = np.isfinite(arr["t"]) & np.isfinite(arr["lat"]) & np.isfinite(arr["lon"]) & np.isfinite(arr["alt"])
    report = []
    if (~ok).any():
        report.append({"rule": "incomplete points", "count": int((~ok).sum()), "action": "removed",
                       "why": "time, position or altitude missing"})
    tr = Track(time_s=arr["t"], lat=arr["lat"], lon=arr["lon"], alt_ft=arr["alt"], gs_kt=arr["gs"],
               heading=arr["hdg"], estimated=np.zeros(n, dtype=bool), meta=meta, report=tuple(report))
    tr = tr.take(ok)
    if tr.n < 2:
        raise TrackError(f"{path}: fewer than 2 valid track points")
    return tr


# ---------------------------------------------------------------- cleaning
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


# ---------------------------------------------------------------- analysis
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


# ---------------------------------------------------------------- reference geometry
def _cross_track_m(lat1, lon1, lat2, lon2, plat, plon) -> np.ndarray:
    """Distance [m] of points from the great-circle segment 1 -> 2 (the
    cross-track distance, or the distance to the nearer end beyond them), on
    the sphere of radius R_EARTH (5 NM tolerances make its error negligible)."""
    R = geo.R_EARTH
    d13, a13, _ = geo.inverse(lat1, lon1, plat, plon, "sphere")
    d12, a12, _ = geo.inverse(lat1, lon1, lat2, lon2, "sphere")
    dxt = np.arcsin(np.clip(np.sin(d13 / R) * np.sin(np.radians(a13 - a12)), -1.0, 1.0)) * R
    along = np.arccos(np.clip(np.cos(d13 / R) / np.maximum(np.cos(dxt / R), 1e-12), -1.0, 1.0)) * R
    behind = np.cos(np.radians(a13 - a12)) < 0.0
    d23, _, _ = geo.inverse(lat2, lon2, plat, plon, "sphere")
    out = np.abs(dxt)
    out = np.where(behind, d13, out)
    out = np.where(~behind & (along > d12), d23, out)
    return out


def five_nm_waypoints(tr: Track, i0: int, i1: int, tol_nm: float = 5.0, lookahead: int = 20) -> list[int]:
    """METHOD.md section 8, step 3: from the first point, the next waypoint is
    the farthest track point such that every point between lies within
    ``tol_nm`` of the great-circle segment. Returns track indices. The search
    scans forward and stops ``lookahead`` points after the last feasible one
    (a track that strays and comes back could make a later point feasible
    again; this bounds the work)."""
    tol = tol_nm * NM
    wps = [i0]
    a = i0
    while a < i1:
        best = a + 1
        b = a + 2
        while b <= i1 and b - best <= lookahead:
            if _feasible(tr, a, b, tol):
                best = b
            b += 1
        wps.append(best)
        a = best
    return wps


def _feasible(tr, a, b, tol) -> bool:
    if b - a < 2:
        return True
    k = np.arange(a + 1, b)
    d = _cross_track_m(tr.lat[a], tr.lon[a], tr.lat[b], tr.lon[b], tr.lat[k], tr.lon[k])
    return bool(np.all(d <= tol))


def point_along(lat, lon, dist_m: float):
    """(lat, lon) at ``dist_m`` along the polyline of waypoints (geodesic legs)
    and the leg index it falls in."""
    d, az, _ = geo.inverse(lat[:-1], lon[:-1], lat[1:], lon[1:])
    cum = np.concatenate([[0.0], np.cumsum(d)])
    k = int(np.clip(np.searchsorted(cum, dist_m, side="right") - 1, 0, d.size - 1))
    la, lo, _ = geo.direct(lat[k], lon[k], az[k], dist_m - cum[k])
    return float(la), float(lo), k


@dataclass(frozen=True)
class ReferenceRoute:
    """The reference lateral route and its vertical template."""

    lat: np.ndarray                  # waypoints, deg
    lon: np.ndarray
    initial_cruise_node: int         # the waypoint 300 NM from the start
    eoc_node: int                    # the waypoint 300 NM before the end
    change_nodes: tuple              # waypoints where a recorded step climb starts
    cruise_alt_ft: tuple             # altitude of each cruise section (1,000 ft multiples)
    steps: tuple                     # the recorded steps (altitude_steps)
    track_index: tuple               # track point of each waypoint (-1 if inserted)


def reference_route(tr: Track, i0: int | None = None, i1: int | None = None, tol_nm: float = 5.0,
                    extra_nm: float = 300.0) -> ReferenceRoute:
    """The lateral reference plan (5 NM rule, waypoints at 300 NM from both
    ends, and at the start of every recorded step climb) and the cruise
    sections' altitudes (recorded levels rounded to 1,000 ft, never
    decreasing)."""
    if i0 is None or i1 is None:
        i0, i1 = cut_points(tr)
    idx = five_nm_waypoints(tr, i0, i1, tol_nm)
    lat = [float(tr.lat[i]) for i in idx]
    lon = [float(tr.lon[i]) for i in idx]
    tix = list(idx)
    lat_a, lon_a = np.array(lat), np.array(geo.unwrap_lon(lon))
    d, _, _ = geo.inverse(lat_a[:-1], lon_a[:-1], lat_a[1:], lon_a[1:])
    total = float(d.sum())
    steps = altitude_steps(tr, i0, i1)
    dist_tr = tr.along_track_m()
    # positions to hold a waypoint: 300 NM from both ends, and the steps (by the
    # track's distance, scaled onto the waypoint path)
    scale = total / max(dist_tr[i1] - dist_tr[i0], 1.0)
    marks = [("init", extra_nm * NM), ("eoc", total - extra_nm * NM)]
    for s in steps[1:]:
        marks.append(("step", (dist_tr[s["i"]] - dist_tr[i0]) * scale))
    if total < 2.0 * extra_nm * NM + 50.0 * NM:
        raise TrackError(f"the track's 10,000 ft segment is {total / NM:.0f} NM long: too short for the "
                         f"{extra_nm:.0f} NM climb and descent waypoints")
    nodes = {}
    for kind, dm in sorted(marks, key=lambda x: x[1]):
        lat_a, lon_a = np.array(lat), np.array(lon)
        d, _, _ = geo.inverse(lat_a[:-1], lon_a[:-1], lat_a[1:], lon_a[1:])
        cum = np.concatenate([[0.0], np.cumsum(d)])
        near = int(np.argmin(np.abs(cum - dm)))
        if abs(cum[near] - dm) <= 2.0 * NM and 0 < near < len(lat) - 1:
            k = near
        else:
            la, lo, leg = point_along(lat_a, lon_a, dm)
            k = leg + 1
            lat.insert(k, la)
            lon.insert(k, lo)
            tix.insert(k, -1)
            for key in nodes:
                nodes[key] = [n + 1 if n >= k else n for n in nodes[key]]
        nodes.setdefault(kind, []).append(k)
    init, eoc = nodes["init"][0], nodes["eoc"][0]
    levels = [int(round(s["alt_ft"] / 1000.0)) * 1000 for s in steps] or \
        [int(round(tr.alt_ft[i0:i1].max() / 1000.0)) * 1000]
    # the altitude of each section: the level flown at the initial-cruise node
    # (steps before it are folded into the climb), then the level after each step
    step_nodes = nodes.get("step", [])
    first = levels[0]
    for lv, n in zip(levels[1:], step_nodes):
        if n <= init:
            first = lv
    by_node = {}
    for lv, n in zip(levels[1:], step_nodes):
        if init < n < eoc:
            by_node[n] = lv                 # two steps at one waypoint: the later level
    change = sorted(by_node)
    alts = [first] + [by_node[n] for n in change]
    for k in range(1, len(alts)):
        alts[k] = max(alts[k], alts[k - 1])
    return ReferenceRoute(lat=np.array(lat), lon=np.array(geo.unwrap_lon(lon)), initial_cruise_node=init,
                          eoc_node=eoc, change_nodes=tuple(change), cruise_alt_ft=tuple(int(a) for a in alts),
                          steps=tuple(steps), track_index=tuple(tix))


def max_deviation_nm(tr: Track, i0: int, i1: int, lat, lon) -> float:
    """Largest distance [NM] of the track points i0..i1 from the waypoint polyline."""
    best = np.full(i1 - i0 + 1, np.inf)
    k = np.arange(i0, i1 + 1)
    for a in range(len(lat) - 1):
        d = _cross_track_m(lat[a], lon[a], lat[a + 1], lon[a + 1], tr.lat[k], tr.lon[k])
        best = np.minimum(best, d)
    return float(best.max() / NM)


