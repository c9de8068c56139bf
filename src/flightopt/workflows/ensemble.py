"""How sure is an RTA window? Each window's plan flown through every member
of an ensemble forecast (ECMWF ENS, GEFS: docs/weather.md): per window the
spread of the arrival time and the fuel over the members and ``confidence``,
the share of members whose arrival falls inside the window (a member in which
the plan is invalid counts as outside)."""

from __future__ import annotations

import numpy as np

from flightopt.errors import WeatherError
from flightopt.units import utc_iso


def members_of(sc) -> list[int]:
    """The ensemble members of ``sc``'s forecast; WeatherError unless there are several."""
    from flightopt import weather as wxmod

    members = wxmod.members(sc.weather_paths())
    if len(members) < 2:
        raise WeatherError(f"--ensemble needs a forecast of several ensemble members; "
                           f"{', '.join(sc.weather_paths() or ['the embedded forecast'])} holds "
                           f"{len(members) or 'no'} member{'s' if len(members) != 1 else ''}")
    return members


def fly_members(sc, ctx, windows, plans: list, members: list[int] | None = None, progress=None) -> dict:
    """``plans``: one plan or None per window of ``windows`` (flight-time
    bounds [s]), flown in every ensemble member of ``sc``'s forecast (or
    ``members``) on ``ctx``'s grid, with its airspace. Returns per window
    ``confidence`` (0-1), ``arrival_spread_s`` and ``fuel_spread_kg`` (max -
    min over the members where the plan is valid), ``members_valid``, and the
    per-member table ``rows``."""
    from flightopt import simulate
    from flightopt.plan import encode

    if members is None:
        members = members_of(sc)
    filled = [k for k, p in enumerate(plans) if p is not None]
    n = windows.n
    ft = np.full((len(members), len(filled)), np.nan)
    fuel = np.full_like(ft, np.nan)
    if filled:
        lat, vert = encode([plans[k] for k in filled])
        for i, m in enumerate(members):
            scm = sc.derive(weather=sc.weather.model_copy(update={"member": int(m)}))
            r = simulate.simulate_many(lat, vert, simulate.context(scm, grid=ctx.grid), ci=0.0)
            ft[i] = np.where(r["valid"], r["time_s"], np.nan)
            fuel[i] = np.where(r["valid"], r["fuel_kg"], np.nan)
            if progress is not None:
                progress(i + 1)
    idx = np.where(np.isfinite(ft), windows.index(np.nan_to_num(ft).ravel()).reshape(ft.shape), -1)
    inside = idx == np.array(filled, dtype=np.int64)[None, :]
    conf = np.full(n, np.nan)
    a_spread = np.full(n, np.nan)
    f_spread = np.full(n, np.nan)
    valid_n = np.zeros(n, dtype=np.int64)
    rows = []
    t0 = sc.start.time_s
    for q, k in enumerate(filled):
        ok = np.isfinite(ft[:, q])
        valid_n[k] = int(ok.sum())
        conf[k] = float(inside[:, q].mean())
        if ok.any():
            a_spread[k] = float(np.ptp(ft[ok, q]))
            f_spread[k] = float(np.ptp(fuel[ok, q]))
        for i, m in enumerate(members):
            rows.append({"k": k, "member": int(m), "valid": bool(ok[i]),
                         "arrival_utc": utc_iso(t0 + ft[i, q]) if ok[i] else "",
                         "flight_time_s": round(float(ft[i, q]), 1) if ok[i] else "",
                         "fuel_kg": round(float(fuel[i, q]), 1) if ok[i] else "", "inside": bool(inside[i, q])})
    return {"members": [int(m) for m in members], "confidence": conf, "arrival_spread_s": a_spread,
            "fuel_spread_kg": f_spread, "members_valid": valid_n, "rows": rows}


def add_columns(rows: list[dict], ens: dict) -> list[dict]:
    """rta_options.csv's rows with the ensemble columns (empty for windows without a plan)."""
    out = []
    for r in rows:
        k = int(r["k"])
        c = ens["confidence"][k]
        r = dict(r, confidence="" if not np.isfinite(c) else round(float(c), 3),
                 arrival_spread_s="" if not np.isfinite(ens["arrival_spread_s"][k])
                 else round(float(ens["arrival_spread_s"][k]), 1),
                 fuel_spread_kg="" if not np.isfinite(ens["fuel_spread_kg"][k])
                 else round(float(ens["fuel_spread_kg"][k]), 1),
                 members_valid=int(ens["members_valid"][k]) if np.isfinite(c) else "")
        out.append(r)
    return out
