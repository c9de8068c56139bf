"""Plan many flights on Dask (dask.distributed): one task per flight,
failure-isolated, resumable.

``FLIGHTS.csv`` columns: id, aircraft, origin, destination (ICAO codes or
"lat,lon"), departure_utc, mass_kg, fuel_kg, ci, and optionally weather
(forecast path(s), ";"-separated; default the embedded forecast), member
(the ensemble member of those files to fly in), rta0_utc,
windows, window_s (mode rta). The grid, aircraft backend and vertical
template come from a template scenario; the template's special places are
given in distance and mapped onto each route's nodes (:func:`flightopt.scenario.route_template`),
so short routes get fewer or no change points.

Each worker process loads a forecast once (a per-process cache keyed by the
file paths) and loads the compiled kernels once (:func:`warm`). Results
stream into ``OUT/results.parquet`` (rewritten atomically, sorted by id, after
every finished flight) and ``OUT/plans/ID/`` (written into a temporary folder
and renamed); a rerun with the same OUT skips the flights already there.
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import tempfile
import time
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np

from flightopt.errors import FlightoptError, ScenarioError
from flightopt.units import NM

if TYPE_CHECKING:
    from collections.abc import Callable

    from flightopt.grid import RoutingGrid
    from flightopt.scenario import Scenario

REQUIRED = ("id", "aircraft", "origin", "destination", "departure_utc", "mass_kg", "fuel_kg", "ci")
OPTIONAL = ("weather", "member", "rta0_utc", "windows", "window_s")
RESULT_COLUMNS = ("id", "status", "error", "fuel_kg", "time_s", "total_cost_kg", "route", "backend", "seed",
                  "wall_s", "windows_filled", "fingerprint")
SAFE_ID = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$")


def read_flights(path: str) -> list[dict]:
    """The flights of a CSV file; errors name the file, row and column."""
    import pandas as pd

    if not os.path.exists(path):
        raise ScenarioError(f"{path}: no such flights file")
    try:
        df = pd.read_csv(path, dtype=str, keep_default_na=False)
    except Exception as e:        # pandas raises many kinds on unreadable text
        raise ScenarioError(f"{path}: not a readable CSV ({e})") from None
    cols = [c.strip() for c in df.columns]
    unknown = [c for c in cols if c not in REQUIRED + OPTIONAL]
    if unknown:
        raise ScenarioError(f"{path}: unknown column(s) {', '.join(unknown)}; allowed: "
                            f"{', '.join(REQUIRED + OPTIONAL)}")
    missing = [c for c in REQUIRED if c not in cols]
    if missing:
        raise ScenarioError(f"{path}: missing column(s) {', '.join(missing)}")
    df.columns = cols
    rows = [{k: str(v).strip() for k, v in r.items()} for r in df.to_dict("records")]
    seen = set()
    for k, r in enumerate(rows, start=2):
        if not SAFE_ID.match(r["id"]):
            raise ScenarioError(f"{path}: row {k}: id {r['id']!r} must be 1-64 letters, digits, '_', '-', '.' "
                                "(it names the flight's output folder)")
        if r["id"] in seen:
            raise ScenarioError(f"{path}: row {k}: id {r['id']!r} appears twice")
        seen.add(r["id"])
    if not rows:
        raise ScenarioError(f"{path}: no flights")
    return rows


def _point(text: str) -> dict:
    if "," in text:
        a, b = text.split(",", 1)
        try:
            return {"lat": float(a), "lon": float(b)}
        except ValueError:
            raise ScenarioError(f"point {text!r}: need an ICAO code or 'lat,lon' in degrees") from None
    return {"airport": text.upper()}


def flight_scenario(row: dict, template: Scenario, **places) -> tuple[Scenario, RoutingGrid]:
    """The scenario of one flight row on a template scenario."""
    import datetime as dt

    from flightopt.weather import to_epoch_s

    try:
        t = float(to_epoch_s(row["departure_utc"]))
        mass, fuel, ci = float(row["mass_kg"]), float(row["fuel_kg"]), float(row["ci"])
    except (FlightoptError, ValueError) as e:
        raise ScenarioError(f"flight {row['id']}: departure_utc, mass_kg, fuel_kg or ci unreadable ({e})") from None
    start = template.start.model_copy(update={"airport": None, "lat": None, "lon": None, "along_track_nm": 0.0,
                                              **_point(row["origin"]), "mass_kg": mass, "fuel_kg": fuel,
                                              "payload_fraction": None, "fuel_fraction": None,
                                              "time_utc": dt.datetime.fromtimestamp(t, dt.timezone.utc)})
    end = template.end.model_copy(update={"airport": None, "lat": None, "lon": None, "along_track_nm": 0.0,
                                          **_point(row["destination"])})
    upd = {"name": row["id"], "description": f"batch flight {row['id']}", "start": start, "end": end,
           "aircraft": template.aircraft.model_copy(update={"type": row["aircraft"]}),
           "cost": template.cost.model_copy(update={"ci": ci})}
    wx = {}
    if row.get("weather"):
        wx["files"] = [w for w in row["weather"].split(";") if w]
    if row.get("member", "") != "":
        try:
            wx["member"] = int(row["member"])
        except ValueError:
            raise ScenarioError(f"flight {row['id']}: member {row['member']!r} must be a whole number") from None
    if wx:
        upd["weather"] = template.weather.model_copy(update=wx)
    from flightopt.scenario import route_template

    sc = template.derive(f"flight {row['id']}", **upd)
    g = sc.grid_model()
    v = sc.vertical.model_copy(update=route_template(sc.vertical, g.n_seg, g.step_m / NM, **places))
    return sc.derive(f"flight {row['id']}", vertical=v), g


@lru_cache(maxsize=4)
def _weather(paths: tuple, member: int | None = None):
    """A forecast (one ensemble member of it), loaded once per worker process
    (whole files: every flight cuts its own view)."""
    from flightopt import weather

    return weather.load(list(paths) if paths else None, member=member)


def warm() -> bool:
    """Load the compiled kernels and the embedded forecast in this process
    (a one-generation GA on the demo scenario)."""
    from flightopt import simulate
    from flightopt.optimize import ga
    from flightopt.scenario import load_scenario

    sc = load_scenario("demo", check=False)
    ctx = simulate.context(sc, weather=_weather(()))
    ga.run(ctx, 30.0, ga.GASettings(generations=1), seed=1)
    return True


def _atomic_dir(final: str, files: dict) -> None:
    """Write ``files`` {name: text} into a temporary folder next to ``final``, then rename it."""
    parent = os.path.dirname(final)
    os.makedirs(parent, exist_ok=True)
    tmp = tempfile.mkdtemp(dir=parent, prefix=".tmp-")
    for name, text in files.items():
        with open(os.path.join(tmp, name), "w") as fh:
            fh.write(text)
    if os.path.exists(final):
        shutil.rmtree(final)
    os.replace(tmp, final)


SEARCH = {"policy": "ncfp", "operators": "tuned", "polish": True}     # what `optimize` does by default


def plan_row(row: dict, template_name: str, mode: str, seed: int, out_dir: str, generations: int,
             places: dict, search: dict | None = None) -> dict:
    """One task: plan one flight, write OUT/plans/ID/, return its result row.
    ``search``: the GA's policy and operators and whether the local search
    follows it (:data:`SEARCH`, as ``optimize``; in rta mode each window's
    vertical local search, as ``rta``). Any failure becomes an
    error row: the batch goes on."""
    import numba

    from flightopt import simulate
    from flightopt.optimize import ga, polish, rta
    from flightopt.scenario import load_scenario

    st = {**SEARCH, **(search or {})}
    numba.set_num_threads(1)                 # one flight per worker process and core: no nested threads
    t0 = time.perf_counter()
    out = {"id": row["id"], "status": "error", "error": "", "fuel_kg": math.nan, "time_s": math.nan,
           "total_cost_kg": math.nan, "route": "", "backend": "", "seed": int(seed), "wall_s": 0.0,
           "windows_filled": -1}
    try:
        sc, g = flight_scenario(row, load_scenario(template_name, check=False), **places)
        wx = _weather(tuple(sc.weather_paths() or ()), sc.weather.member)
        la, lo = g.node_latlon()                 # the forecast must cover the flight: a clear error row if not
        for p in sc.pressure_range_pa():
            wx.check_coverage(la, lo, np.full(la.size, p), np.full(la.size, sc.start.time_s))
        ctx = simulate.context(sc, grid=g, weather=wx)
        out["backend"] = f"{ctx.aircraft.backend} ({ctx.aircraft.backend_version})"
        gs = ga.GASettings(generations=generations, policy=st["policy"], operators=st["operators"])
        res = ga.run(ctx, sc.cost.ci, gs, seed=seed)
        if not res.best_valid:
            raise FlightoptError("no valid plan found (mass, fuel or levels outside the aircraft's envelope?)")
        if st["polish"] and gs.operators == "tuned":        # as optimize: the local search after the GA
            pol = polish.polish(ctx, sc.cost.ci, res.best_lat, res.best_vert, res.best_cost)
            if pol.cost < res.best_cost:
                res.best_lat, res.best_vert, res.best_cost = pol.lat, pol.vert, pol.cost
        plan = res.plan()
        sim = simulate.simulate(plan, ctx, ci=sc.cost.ci)
        files = {"plan.json": plan.to_json(),
                 "route.geojson": json.dumps(plan.to_geojson(g, {"id": row["id"]}))}
        out.update(fuel_kg=sim.fuel_kg, time_s=sim.time_s, total_cost_kg=sim.total_cost_kg,
                   route=plan.route_string(g))
        if mode == "rta":
            from flightopt.weather import to_epoch_s

            ft0 = (float(to_epoch_s(row["rta0_utc"])) - sc.start.time_s) if row.get("rta0_utc") else sim.time_s
            W = rta.Windows.contiguous(ft0, int(row.get("windows") or 31), float(row.get("window_s") or 20.0))
            r = rta.run(ctx, W, ft0, rta.RTASettings(generations=max(generations * 3 // 5, 1),
                                                         operators=st["operators"]), seed=seed)
            if st["polish"] and gs.operators == "tuned":    # as rta: each window's vertical local search
                polish.polish_windows(ctx, r, routes=False)
            out["windows_filled"] = int(r.filled.sum())
            files["rta_options.json"] = json.dumps(
                [{"k": k, "flight_time_s": float(r.ts_time[k]), "fuel_kg": float(r.ts_fuel[k])}
                 for k in range(W.n) if r.filled[k]])
        files["summary.json"] = json.dumps({k: v for k, v in out.items() if k != "wall_s"} | {"status": "ok"},
                                           default=float, indent=2)
        _atomic_dir(os.path.join(out_dir, "plans", row["id"]), files)
        out["status"] = "ok"
    except FlightoptError as e:
        out["error"] = str(e)
    except Exception as e:       # a bug must not stop the other flights: reported as an error row
        out["error"] = f"internal error {type(e).__name__}: {e}"
    out["wall_s"] = round(time.perf_counter() - t0, 3)
    return out


def flight_fingerprint(row: dict, template, mode: str, seed: int, generations: int, places: dict,
                       search: dict | None = None) -> str:
    """What determines a flight's result: its row, the template scenario, the
    mode, seed, generations, search settings and change-point rule, the
    forecast files (size and modification time) and flightopt's version. A
    finished flight is reused only while this is unchanged."""
    from flightopt import checkpoint as ckpt
    from flightopt.scenario import _file_stamps

    files = [w for w in str(row.get("weather") or "").split(";") if w]
    return ckpt.fingerprint(kind="batch flight", row={k: str(v) for k, v in row.items()},
                            template=template.model_dump(mode="json"), mode=mode, seed=int(seed),
                            generations=int(generations), places=places or {}, search={**SEARCH, **(search or {})},
                            weather=list(zip(files, _file_stamps(files))),
                            template_weather=_file_stamps(template.weather_paths()),
                            **({"airspace": _file_stamps([template.airspace_path()])} if template.airspace_path()
                               else {}))


def load_results(out_dir: str) -> list[dict]:
    import pandas as pd

    path = os.path.join(out_dir, "results.parquet")
    if not os.path.exists(path):
        return []
    return pd.read_parquet(path).to_dict("records")


def write_results(out_dir: str, rows: list[dict]) -> None:
    """results.parquet, sorted by id, written to a temporary file and renamed."""
    import pandas as pd

    df = pd.DataFrame(sorted(rows, key=lambda r: r["id"]), columns=list(RESULT_COLUMNS))
    fd, tmp = tempfile.mkstemp(dir=out_dir, prefix=".results-", suffix=".parquet")
    os.close(fd)
    df.to_parquet(tmp, index=False)
    os.replace(tmp, os.path.join(out_dir, "results.parquet"))


def security(scheduler: str | None, tls: dict | None):
    """The Dask security of a connection to ``scheduler``: None for a local
    cluster or a tcp:// scheduler; for tls://, mutual TLS with ``tls`` =
    {"ca_file", "cert", "key"} (PEM paths) or, without them, Dask's own
    ``distributed.comm.tls`` configuration."""
    from distributed.security import Security

    tls = {k: v for k, v in (tls or {}).items() if v}
    if not scheduler:
        if tls:
            raise FlightoptError("--tls-ca-file / --tls-cert / --tls-key are for a --scheduler tls://... address")
        return None
    if not scheduler.startswith("tls://"):
        if tls:
            raise FlightoptError(f"--scheduler {scheduler}: certificates given for an unencrypted address; use "
                                 f"tls://HOST:PORT")
        return None
    for k, v in tls.items():
        if not os.path.isfile(v):
            raise FlightoptError(f"--tls-{k.replace('_', '-')} {v}: no such file")
    if tls and set(tls) != {"ca_file", "cert", "key"}:
        raise FlightoptError("a tls:// scheduler needs all of --tls-ca-file, --tls-cert and --tls-key")
    sec = (Security(tls_ca_file=tls["ca_file"], tls_client_cert=tls["cert"], tls_client_key=tls["key"],
                    require_encryption=True) if tls else Security())
    if not sec.tls_ca_file or not sec.tls_client_cert:
        raise FlightoptError(f"--scheduler {scheduler}: a tls:// scheduler needs --tls-ca-file, --tls-cert and "
                             f"--tls-key (or Dask's distributed.comm.tls configuration)")
    return sec


def run(flights_csv: str, out_dir: str, *, mode: str = "optimize", workers: int = 2, scheduler: str | None = None,
        seed: int = 1, template: str = "demo", generations: int = 500, places: dict | None = None,
        search: dict | None = None, progress: Callable[[int, int, int, int], None] | None = None, tls: dict | None = None) -> dict:
    """Plan every flight not yet in OUT/results.parquet on a Dask cluster
    (a LocalCluster of ``workers`` processes, or the scheduler at ``scheduler``,
    over mutual TLS for a tls:// address: :func:`security`); ``workers`` 0
    without a scheduler: in this process, one flight after another (the same
    results, no cluster to start).
    ``search``: policy, operators and local search of every flight
    (:func:`plan_row`). ``progress(done, failed, running, total)`` after
    every finished flight."""
    from flightopt.scenario import load_scenario

    if mode not in ("optimize", "rta"):
        raise ScenarioError(f"--mode {mode!r}: one of optimize, rta")
    sec = security(scheduler, tls)
    tpl = load_scenario(template, check=False)    # a bad template fails before any cluster starts
    tpl.airspace_areas()                           # so does a bad airspace file of its [constraints]
    rows = read_flights(flights_csv)
    os.makedirs(out_dir, exist_ok=True)
    results = {r["id"]: r for r in load_results(out_dir)}
    search = {**SEARCH, **(search or {})}
    unknown = set(search) - set(SEARCH)
    if unknown or search["policy"] not in ("ncfp", "cfp") or search["operators"] not in ("tuned", "published"):
        raise ScenarioError(f"batch: search settings {search}: policy ncfp|cfp, operators tuned|published, polish "
                            f"true|false")
    fps = {r["id"]: flight_fingerprint(r, tpl, mode, seed, generations, places or {}, search) for r in rows}
    todo = [r for r in rows if results.get(r["id"], {}).get("fingerprint") != fps[r["id"]]]
    changed = sum(r["id"] in results for r in todo)          # done before, with other inputs: planned again
    skipped = len(rows) - len(todo)
    t0 = time.perf_counter()
    done = failed = 0

    def record(res: dict) -> None:
        nonlocal done, failed
        res["fingerprint"] = fps[res["id"]]
        results[res["id"]] = res
        write_results(out_dir, list(results.values()))
        done += 1
        failed += res["status"] != "ok"
        if progress is not None:
            progress(done, failed, len(todo) - done, len(todo))

    if todo and workers == 0 and not scheduler:
        for r in todo:                  # in this process, one flight after another: no cluster
            record(plan_row(r, template, mode, seed, out_dir, generations, places or {}, search))
    elif todo:
        from dask.distributed import Client, LocalCluster, as_completed

        cluster = None
        if scheduler:
            try:
                client = Client(scheduler, timeout=15, **({"security": sec} if sec is not None else {}))
            except (OSError, TimeoutError, ValueError) as e:
                raise FlightoptError(f"--scheduler {scheduler}: cannot connect to a Dask scheduler there "
                                     f"({type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''})") from None
        else:
            # no dashboard; the scheduler's HTTP endpoint on a free port (its default 8787 is taken when two
            # batches run at once on one machine, and dask then starts with a warning)
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                                   scheduler_kwargs={"dashboard": False, "dashboard_address": ":0"})
            client = Client(cluster)
        try:
            client.run(warm)
            futures = [client.submit(plan_row, r, template, mode, seed, out_dir, generations, places or {}, search,
                                     key=f"flight-{r['id']}-{seed}", pure=False) for r in todo]
            for fut in as_completed(futures):
                record(fut.result())
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    ok = sum(r["status"] == "ok" for r in results.values())
    return {"flights": len(rows), "ok": ok, "errors": len(results) - ok, "skipped": skipped, "changed": changed,
            "planned": len(todo), "wall_s": time.perf_counter() - t0, "out": out_dir}


# an ICAO-shaped code no airport has: the destination of the synthetic set's bad rows
UNKNOWN_AIRPORT = "QZZZ"


def synthetic_flights(path: str, n: int = 12, bad: int = 1, seed: int = 0) -> str:
    """A CSV of ``n`` short A320 flights between European airports on the
    embedded forecast, ``bad`` of them with an unknown airport (for tests and
    the benchmark): those rows fly to :data:`UNKNOWN_AIRPORT`."""
    pairs = [("EGLL", "LEMD"), ("EGLL", "LIRF"), ("LFPG", "LPPT"), ("EDDF", "LEBL"), ("EHAM", "LIRF"),
             ("EGLL", "LGAV"), ("LFPG", "EKCH"), ("EDDM", "EGLL"), ("LSZH", "EGLL"), ("EIDW", "LFPG"),
             ("EGLL", "ENGM"), ("LEMD", "EDDF"), ("LIRF", "EGLL"), ("EHAM", "LEMD"), ("EKCH", "LFPG"),
             ("LPPT", "EDDF")]
    rng = np.random.default_rng(seed)
    lines = [",".join(REQUIRED)]
    for k in range(n):
        o, d = pairs[k % len(pairs)]
        if k < bad:
            d = UNKNOWN_AIRPORT
        mass = 64000 + int(rng.integers(0, 6)) * 1000
        lines.append(f"F{k:03d},A320,{o},{d},2011-01-15T{8 + k % 8:02d}:00:00Z,{mass},9000,{10 + 5 * (k % 4)}")
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    return path
