"""Track readers: Flightradar24 JSON, CSV (flightopt, traffic, OpenSky), parquet, a pandas DataFrame."""

from __future__ import annotations

import json
import os
from dataclasses import replace

import numpy as np

from flightopt.errors import TrackError
from flightopt.tracks.model import Track
from flightopt.units import FT, KT_4DP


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
