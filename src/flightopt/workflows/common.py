"""What every workflow shares: progress reporting, the options of a
resumable run (run.json), UTC arguments, arrival windows and the RTA options
table (rta_options.csv + plans/)."""

from __future__ import annotations

import csv
import json
import os
from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager, contextmanager
from typing import TYPE_CHECKING, Any

import numpy as np

from flightopt.errors import CheckpointError, ScenarioError
from flightopt.objective import total_cost
from flightopt.optimize.windows import Windows
from flightopt.units import utc_iso

if TYPE_CHECKING:
    import numpy.typing as npt

    from flightopt.scenario import Scenario
    from flightopt.simulate.context import SimContext

#: ``progress(kind, total)`` -> a context manager yielding ``update(**fields)``
#: (``completed=``, ``advance=`` and the kind's own fields). Kinds: "ga"
#: (best, valid), "rta" (filled, n, fuel), "count" (description), "batch"
#: (failed, running, total). The CLI renders them with rich; the API default
#: reports nothing.
ProgressFactory = Callable[..., AbstractContextManager[Callable[..., None]]]


@contextmanager
def no_progress(kind: str, total: int | None = None, **fields: Any) -> Iterator[Callable[..., None]]:
    """The silent progress reporter."""
    yield lambda **kw: None


def utc_arg(s: str, what: str) -> float:
    """A UTC time argument -> epoch seconds; ``what`` names it in the error."""
    from flightopt.weather import to_epoch_s

    try:
        return float(to_epoch_s(s))
    except Exception:
        raise ScenarioError(f"{what} {s!r} is not a UTC time like 2011-01-15T19:05:00Z") from None


def parse_window_list(window_list: str) -> list[tuple[float, float]]:
    """'START/END,START/END' (UTC) -> [(start, end)] epoch seconds, each start before its end."""
    pairs = []
    for item in window_list.split(","):
        a, _, b = item.strip().partition("/")
        lo, hi = utc_arg(a, "--window-list start"), utc_arg(b, "--window-list end")
        if hi <= lo:
            raise ScenarioError(f"--window-list {item.strip()!r}: the end must be after the start")
        pairs.append((lo, hi))
    return pairs


def build_windows(window_list: str | None, t0: float, ft0: float, n_win: int, width: float) -> Windows:
    """Arrival windows (flight-time bounds [s]): the explicit START/END UTC
    pairs of ``window_list``, or ``n_win`` contiguous windows of ``width`` s
    centred on the flight time ``ft0``."""
    if window_list:
        return Windows.explicit([(a - t0, b - t0) for a, b in parse_window_list(window_list)])
    return Windows.contiguous(ft0, n_win, width)


def rta0_setting(rta0: str | None, scenario: Scenario) -> str | float:
    """The centre arrival time: the argument, else the scenario's ('auto' or epoch seconds)."""
    if rta0 is not None:
        return rta0
    return "auto" if scenario.rta.rta0 == "auto" else scenario.rta.rta0.timestamp()


def write_csv(path: str, rows: list[dict]) -> None:
    """Rows (dicts with the same keys) as a CSV file with a header."""
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def write_json(path: str, data: Any) -> None:
    with open(path, "w") as fh:
        json.dump(data, fh, indent=2, default=float)


def write_windows(out_dir: str, ctx: SimContext, W: Windows, plans: list, fuel: npt.ArrayLike, time_s: npt.ArrayLike,
                  status: list[str]) -> list[dict]:
    """rta_options.csv (with each plan's ATC route) and plans/ (plan JSON,
    route GeoJSON with the navlog's waypoints, navlog.csv per filled window)
    for windows ``W`` (flight-time bounds [s]); returns the rows."""
    from flightopt import navlog, simulate
    from flightopt.simulate import constraints as AS

    os.makedirs(os.path.join(out_dir, "plans"), exist_ok=True)
    t0 = ctx.scenario.start.time_s
    ci = ctx.scenario.cost.ci
    rows = []
    for k in range(W.n):
        row = {"k": k, "window_start_utc": utc_iso(t0 + W.lo[k]), "window_end_utc": utc_iso(t0 + W.hi[k])}
        if plans[k] is not None:
            name = f"plans/window_{k:03d}"
            with open(os.path.join(out_dir, name + ".plan.json"), "w") as fh:
                fh.write(plans[k].to_json())
            props = {"window": k, "fuel_kg": float(fuel[k])}
            sim = simulate.simulate(plans[k], ctx, trajectory=True)
            nav = navlog.navlog(sim, plans[k], ctx) if sim.valid else []
            feats = navlog.route_features(sim, plans[k], ctx, nav, props) if nav else [plans[k].to_geojson(ctx.grid,
                                                                                                           props)]
            with open(os.path.join(out_dir, name + ".route.geojson"), "w") as fh:
                json.dump({"type": "FeatureCollection", "features": feats}, fh)
            if nav:
                navlog.write_csv(os.path.join(out_dir, name + ".navlog.csv"), nav)
            row.update(status=status[k], fuel_kg=round(float(fuel[k]), 1),
                       flight_time_s=round(float(time_s[k]), 1), arrival_utc=utc_iso(t0 + time_s[k]),
                       total_cost_kg=round(float(total_cost(fuel[k], time_s[k], ci)), 1),
                       plan_file=name + ".plan.json", atc_route=navlog.atc_route(plans[k], ctx.grid, ctx.scenario))
            if ctx.airspace is not None:        # the least margin to any area and the avoid areas' cost
                la, lo = plans[k].lateral.latlon(ctx.grid)
                m = AS.margins(ctx.airspace, np.asarray(plans[k].lateral.offsets), la, lo, ctx.grid.earth)
                row.update(airspace_margin_nm=min((a["margin_nm"] for a in m), default=""),
                           airspace_kg=round(float(sim.airspace_kg or 0.0), 1))
        else:
            row.update(status=status[k], fuel_kg="", flight_time_s="", arrival_utc="", total_cost_kg="",
                       plan_file="", atc_route="")
            if ctx.airspace is not None:
                row.update(airspace_margin_nm="", airspace_kg="")
        rows.append(row)
    write_csv(os.path.join(out_dir, "rta_options.csv"), rows)
    return rows


#: what optimize, rta, dp, simulate and reference write into their output folder (``--force`` replaces these,
#: and only these)
OUTPUT_NAMES = frozenset({"run.json", "checkpoint.npz", "summary.json", "plan.json", "trajectory.csv", "route.geojson",
                          "convergence.csv", "convergence.png", "map.png", "profile.png", "rta_options.csv",
                          "navlog.csv", "navlog.txt", "report.html", "objective_space.png", "evolution.png", "dp.json",
                          "plans", "reference_plan.json", "optimized_plan.json", "optimized_navlog.csv",
                          "optimized_navlog.txt", "optimized_route.geojson", "reference_navlog.csv", "reference_navlog.txt",
                          "reference_route.geojson", "comparison.json", "comparison.md", "ensemble.csv"})


def prepare_out_dir(out_dir: str, force: bool = False) -> None:
    """An output folder for a new run: created if missing; one that holds
    files is refused (never a mix of two runs' files, never a stopped run's
    checkpoint lost) unless ``force``, which removes flightopt's own outputs
    there first and still refuses a folder holding anything else."""
    import shutil

    if os.path.isdir(out_dir) and os.listdir(out_dir):
        names = sorted(os.listdir(out_dir))
        if not force:
            raise CheckpointError(f"{out_dir}: holds files of another run ({', '.join(names[:4])}"
                                  f"{', ...' if len(names) > 4 else ''}); choose an empty folder, --resume {out_dir} "
                                  "to continue a stopped run, or --force to replace its flightopt outputs")
        foreign = [n for n in names if n not in OUTPUT_NAMES and not n.startswith(".")]
        if foreign:
            raise CheckpointError(f"{out_dir}: --force replaces flightopt's outputs only, and the folder also holds "
                                  f"{', '.join(foreign[:4])}")
        for n in names:
            path = os.path.join(out_dir, n)
            if os.path.isdir(path) and not os.path.islink(path):
                shutil.rmtree(path)
            else:
                os.remove(path)
    os.makedirs(out_dir, exist_ok=True)


def run_options(out_dir: str | None, resume: str | None, given: dict, defaults: dict, command: str,
                force: bool = False, check=None) -> dict:
    """The options of a resumable run: those given (written to OUT/run.json,
    into a folder :func:`prepare_out_dir` accepts), or with ``resume`` (a
    folder) those stored in its run.json (options given again must agree).
    ``check(options)`` validates them (the scenario, its files and
    constraints) before anything is written: a refused run leaves no trace."""
    if not resume:
        missing = [k for k in ("scenario_name", "out_dir") if given.get(k) is None
                   and not (k == "scenario_name" and given.get("origin") is not None)]
        if missing:
            raise CheckpointError(f"{command}: missing option {'--scenario' if 'scenario_name' in missing else '--out'}"
                                  " (or --from/--to ..., or --resume DIR)")
        opts = {k: (given[k] if given.get(k) is not None else defaults.get(k)) for k in set(given) | set(defaults)}
        if check is not None:
            check(opts)
        prepare_out_dir(opts["out_dir"], force)
        with open(os.path.join(opts["out_dir"], "run.json"), "w") as fh:
            json.dump({"command": command, **opts}, fh, indent=2)
        return opts
    path = os.path.join(resume, "run.json")
    try:
        with open(path) as fh:
            stored = json.load(fh)
    except (OSError, ValueError):
        raise CheckpointError(f"{path}: no run to resume here (run.json missing or unreadable)") from None
    if stored.get("command") != command:
        raise CheckpointError(f"{path}: a `{stored.get('command')}` run, not `{command}`")
    for k, v in given.items():
        if v is not None and k != "out_dir" and stored.get(k) != v:
            raise CheckpointError(f"--resume {resume}: --{k.replace('_name', '').replace('_', '-')} {v} differs from "
                                  f"the interrupted run's {stored.get(k)}")
    from flightopt import checkpoint as ckpt

    if not ckpt.exists(resume):
        # no checkpoint: a run killed before its first one starts again from run.json's options (the same result);
        # a finished run has nothing to resume
        try:
            with open(os.path.join(resume, "summary.json")) as fh:
                done = json.load(fh).get("interrupted") is False
        except (OSError, ValueError, AttributeError):
            done = False
        if done:
            raise CheckpointError(f"--resume {resume}: that run finished (summary.json); nothing to resume")
    stored.pop("command")
    stored["out_dir"] = resume
    return stored
