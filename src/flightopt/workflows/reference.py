"""A recorded flight against the optimum: its reference plan (recorded
route and levels, speeds optimised) and the optimum on the routing grid with
the same mass, weather and cost index; and the thesis' Table 4.6 over CIs."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from importlib import resources
from typing import TYPE_CHECKING

import numpy as np

from flightopt.units import hours_minutes, utc_iso
from flightopt.workflows.common import ProgressFactory, no_progress, write_csv, write_json

if TYPE_CHECKING:
    from flightopt.scenario import Scenario

WK24_TRACK = "fr24_wk24_lszh_mmun_20240406.json"


def shipped_track() -> str:
    """The WK24 Flightradar24 track shipped with flightopt."""
    return str(resources.files("flightopt") / "data" / WK24_TRACK)


@dataclass(frozen=True)
class ReferenceSettings:
    """aircraft: ICAO type (None: the track's); scenario: mass, weather, grid
    and CI (None: the embedded forecast and a mass from the recorded time);
    ci [kg/min] (None: the scenario's); runs/generations: None = 5 reference
    runs, 300 / 500 generations."""

    aircraft: str | None = None
    scenario: object | None = None
    ci: float | None = None
    seed: int = 1
    runs: int | None = None
    generations: int | None = None
    airspace: str | None = None         # GeoJSON areas both plans must respect (docs/constraints.md)
    via: tuple = ()                     # (lat, lon, within_nm) points the optimum's route must pass
    plots: bool = True                  # False: the data files only (no map.png, profile.png, report.html)


def compare(track_file: str, settings: ReferenceSettings = ReferenceSettings(), *, out_dir: str,
            progress: ProgressFactory = no_progress) -> dict:
    """Reference plan of a recorded track vs the optimum; writes
    reference_plan.json, optimized_plan.json, reference_/optimized_navlog.csv
    (and .txt), reference_/optimized_route.geojson, comparison.json/.md and,
    unless ``settings.plots`` is False, report.html (the optimum's page),
    map.png and profile.png into ``out_dir`` and returns the comparison.
    The plots are drawn by forked workers that import matplotlib and
    cartopy while the searches run (report.parallel)."""
    from flightopt.report.parallel import Painter

    painter = Painter(draw=settings.plots)
    try:
        comp = _compare(track_file, settings, out_dir, progress, painter)
    except BaseException:
        painter.abandon()
        raise
    painter.close()
    return comp


def _compare(track_file: str, s: ReferenceSettings, out_dir: str, progress: ProgressFactory, painter) -> dict:
    from flightopt import geo, tracks
    from flightopt.optimize import reference as R
    from flightopt.optimize.outputs import cruise_wind
    from flightopt.report import comparison_profile, prepare_route_map, profile_data, route_map
    from flightopt.units import NM

    seed, generations = s.seed, s.generations
    tr = tracks.clean(tracks.read(track_file))
    i0, i1 = tracks.cut_points(tr)
    route = tracks.reference_route(tr, i0, i1)
    sc, mass = R.track_scenario(tr, i0, i1, s.scenario, s.aircraft)
    if s.airspace:
        sc = sc.with_airspace(s.airspace)
    if s.via:
        sc = sc.with_vias(list(s.via))
    ci = sc.cost.ci if s.ci is None else s.ci
    os.makedirs(out_dir, exist_ok=True)
    painter.prepare(0, prepare_route_map, sc.grid_model())      # map.png's worker, while the searches run
    with progress("count", R.REFERENCE_RUNS * ((generations or R.REFERENCE_GA["generations"]) + 1),
                  description="reference plan (speed-only GA, 5 runs)") as update:
        ref = R.reference_plan(sc, route, ci, seed=seed, runs=s.runs or R.REFERENCE_RUNS, generations=generations,
                               progress=lambda r, g, c: update(advance=1))
    with progress("count", (generations or 500) + 1, description="optimum (GA on the routing grid)") as update:
        ctx, res, opt = R.optimum(sc, ci, seed=seed, generations=generations,
                                  progress=lambda g, c, v: update(advance=1))
    dev = tracks.max_deviation_nm(tr, i0, i1, route.lat, route.lon)
    rec_time = float(tr.time_s[i1] - tr.time_s[i0])
    comp = {"track": os.path.basename(track_file), "scenario": sc.name, "aircraft": sc.aircraft.type,
            "backend": ctx.aircraft.backend, "ci": ci, "seed": seed,
            "reference": R.summary(ref.result), "optimized": R.summary(opt),
            "reduction_pct": round(R.reduction_pct(ref.result.total_cost_kg, opt.total_cost_kg), 3),
            "fuel_reduction_pct": round(R.reduction_pct(ref.result.fuel_kg, opt.fuel_kg), 3),
            "recorded_flight_time_s": round(rec_time, 1),
            "mass": {"start_mass_kg": round(ctx.mass_kg), "fuel_on_board_kg": round(ctx.fuel_kg), **mass},
            "reference_runs_total_cost_kg": [round(c, 1) for c in ref.runs],
            "reference_route": {"waypoints": len(route.lat), "max_track_deviation_nm": round(dev, 3),
                                "cruise_alt_ft": list(route.cruise_alt_ft),
                                "recorded_steps": [{"fl": st["fl"], "time_utc": st["time_utc"]} for st in route.steps]},
            "cut_points": {"climb": {"index": i0, "time_utc": utc_iso(tr.time_s[i0])},
                           "descent": {"index": i1, "time_utc": utc_iso(tr.time_s[i1])}},
            "cleaning": list(tr.report),
            "weather_note": "the scenario's forecast (wk24: the stand-in GFS field of 2011-01-15, not the weather of "
                            "the recorded day): reference and optimum fly the same weather, the recorded flight did "
                            "not, so the simulated times differ from the recorded one",
            "wall_s": round(ref.wall_s, 1)}
    write_json(os.path.join(out_dir, "reference_plan.json"), R.route_json(route, ref.plan, sc, ref.result, ci))
    with open(os.path.join(out_dir, "optimized_plan.json"), "w") as fh:
        fh.write(res.plan().to_json())
    from flightopt import navlog, simulate

    flown = simulate.simulate(res.plan(), ctx, trajectory=True, ci=ci)
    comp["optimized"]["atc_route"] = navlog.atc_route(res.plan(), ctx.grid, sc)
    write_json(os.path.join(out_dir, "comparison.json"), comp)
    ref_flown = simulate.simulate(ref.plan, ref.ctx, trajectory=True, ci=ci)
    if ref_flown.valid:                 # the reference plan's own log and route (on the recorded route's waypoints)
        ref_rows = navlog.navlog(ref_flown, ref.plan, ref.ctx)
        navlog.write_csv(os.path.join(out_dir, "reference_navlog.csv"), ref_rows)
        with open(os.path.join(out_dir, "reference_route.geojson"), "w") as fh:
            json.dump({"type": "FeatureCollection", "features": navlog.route_features(
                ref_flown, ref.plan, ref.ctx, ref_rows, {"name": "reference",
                                                         "total_cost_kg": ref.result.total_cost_kg})}, fh)
    if flown.valid:
        rows = navlog.navlog(flown, res.plan(), ctx)
        navlog.write_csv(os.path.join(out_dir, "optimized_navlog.csv"), rows)
        with open(os.path.join(out_dir, "optimized_route.geojson"), "w") as fh:
            json.dump({"type": "FeatureCollection", "features": navlog.route_features(
                flown, res.plan(), ctx, rows, {"name": "optimum", "total_cost_kg": opt.total_cost_kg})}, fh)
        from flightopt.report.rta_page import plan_page

        if painter.draw:
            alt0 = max(set(res.plan().vertical.cruise_alt_ft), key=res.plan().vertical.cruise_alt_ft.count)
            painter.submit(0, plan_page, os.path.join(out_dir, "report.html"), out_dir, ctx.grid,
                           f"{comp['track']}: the optimum (CI {ci:g}) of the recorded flight",
                           (*cruise_wind(ctx, alt0), f"wind at FL{alt0 // 100}"),
                           names=("", "optimized_route.geojson", "optimized_navlog.csv"), summary=comp["optimized"])
    fmt_t = hours_minutes
    md = [f"# {comp['track']}: reference plan vs optimum (CI {ci:g})", "",
          f"Scenario `{sc.name}`, aircraft {sc.aircraft.type} ({ctx.aircraft.backend}), seed {seed}; start mass "
          f"{ctx.mass_kg:,.0f} kg with {ctx.fuel_kg:,.0f} kg fuel ({mass['rule']}).", "",
          "| plan | fuel (kg) | time | total cost (kg) |", "| --- | ---: | ---: | ---: |",
          f"| reference (recorded route and levels, speeds optimised) | {ref.result.fuel_kg:,.0f} | "
          f"{fmt_t(ref.result.time_s)} | {ref.result.total_cost_kg:,.0f} |",
          f"| optimum (routing grid, GA) | {opt.fuel_kg:,.0f} | {fmt_t(opt.time_s)} | {opt.total_cost_kg:,.0f} |", "",
          f"Total-cost reduction: **{comp['reduction_pct']:.2f} %** (fuel {comp['fuel_reduction_pct']:.2f} %). "
          f"Recorded flight time 10,000 ft -> 10,000 ft: {fmt_t(rec_time)}.", "",
          f"Reference route: {len(route.lat)} waypoints, every cleaned track point within {dev:.2f} NM; cruise "
          f"levels {', '.join(f'FL{a // 100}' for a in route.cruise_alt_ft)} (recorded steps "
          f"{' -> '.join('FL' + str(st['fl']) for st in route.steps)}).", "",
          "Cleaning: " + "; ".join(f"{r['rule']}: {r['count']} {r['action']}" for r in tr.report) + ".", "",
          comp["weather_note"] + "."]
    with open(os.path.join(out_dir, "comparison.md"), "w") as fh:
        fh.write("\n".join(md) + "\n")
    if not painter.draw:
        return comp
    g = ctx.grid
    la_o, lo_o = res.plan().lateral.latlon(g)
    routes = [("recorded track", tr.lat[i0:i1 + 1], np.asarray(geo.unwrap_lon(tr.lon[i0:i1 + 1])),
               {"color": "0.5", "lw": 1.0}),
              ("reference plan", route.lat, route.lon, {"color": "tab:blue", "lw": 1.6}),
              ("optimum", la_o, lo_o, {"color": "tab:red", "lw": 2.0})]
    alt = max(set(res.plan().vertical.cruise_alt_ft), key=res.plan().vertical.cruise_alt_ft.count)
    painter.submit(0, route_map, g, routes, os.path.join(out_dir, "map.png"), wind=cruise_wind(ctx, alt),
                   title=f"{comp['track']}: recorded, reference and optimum (CI {ci:g}), wind at FL{alt // 100}")
    d = tr.along_track_m()
    painter.submit(1, comparison_profile, ((d[i0:i1 + 1] - d[i0]) / NM, tr.alt_ft[i0:i1 + 1]),
                   profile_data(ref.result), profile_data(opt), os.path.join(out_dir, "profile.png"),
                   f"{comp['track']}: vertical profiles (CI {ci:g})")
    return comp


def reference_experiment(track_file: str | None, scenario: Scenario | None, cis: list[float], runs: int = 10,
                         generations: int | None = None, *, out_dir: str, operators: str = "tuned",
                         policy: str = "ncfp", progress: ProgressFactory = no_progress) -> list[dict]:
    """The thesis' Table 4.6: per CI the best reference plan and the best and
    worst of ``runs`` optimiser runs (the GA with ``operators`` and
    ``policy``) with their total-cost reductions [%]. Writes
    reference_experiment.csv and .md; returns the rows."""
    from flightopt import checkpoint as ckpt
    from flightopt import tracks
    from flightopt.optimize import reference as R

    track_file = track_file or shipped_track()
    tr = tracks.clean(tracks.read(track_file))
    i0, i1 = tracks.cut_points(tr)
    route = tracks.reference_route(tr, i0, i1)
    sc, _ = R.track_scenario(tr, i0, i1, scenario)
    os.makedirs(out_dir, exist_ok=True)
    journal = ckpt.Journal(out_dir, ckpt.fingerprint(kind="experiment reference", track=os.path.basename(track_file),
                                                     scenario=sc.model_dump(mode="json"), generations=generations,
                                                     operators=operators, policy=policy))
    rows = []
    with progress("count", len(cis) * (1 + runs), description="experiment") as update:
        for ci in cis:
            rec = journal.get(f"ref|{ci:g}")
            if rec is None:
                ref = R.reference_plan(sc, route, ci, seed=1, generations=generations)
                rec = {"total_cost_kg": ref.result.total_cost_kg}
                journal.add(f"ref|{ci:g}", rec)
            ref_tc = rec["total_cost_kg"]
            update(advance=1)
            tcs = []
            for seed in range(1, runs + 1):
                o = journal.get(f"opt|{ci:g}|{seed}")
                if o is None:
                    _, res, opt = R.optimum(sc, ci, seed=seed, generations=generations, operators=operators,
                                            policy=policy)
                    o = {"total_cost_kg": opt.total_cost_kg}
                    journal.add(f"opt|{ci:g}|{seed}", o)
                tcs.append(o["total_cost_kg"])
                update(advance=1)
            rows.append({"ci": ci, "reference_tc_kg": round(ref_tc, 1), "best_tc_kg": round(min(tcs), 1),
                         "worst_tc_kg": round(max(tcs), 1),
                         "best_reduction_pct": round(R.reduction_pct(ref_tc, min(tcs)), 3),
                         "worst_reduction_pct": round(R.reduction_pct(ref_tc, max(tcs)), 3), "runs": runs,
                         "operators": operators, "policy": policy})
    write_csv(os.path.join(out_dir, "reference_experiment.csv"), rows)
    md = [f"# Reference experiment: {os.path.basename(track_file)}, scenario {scenario.name}, "
          f"{operators} operators, {policy}", "",
          "| CI | reference TC (kg) | best optimum TC (kg) | worst optimum TC (kg) | best reduction % | "
          "worst reduction % |", "| ---: | ---: | ---: | ---: | ---: | ---: |"]
    md += [f"| {r['ci']:g} | {r['reference_tc_kg']:,.0f} | {r['best_tc_kg']:,.0f} | {r['worst_tc_kg']:,.0f} | "
           f"{r['best_reduction_pct']:.2f} | {r['worst_reduction_pct']:.2f} |" for r in rows]
    with open(os.path.join(out_dir, "reference_experiment.md"), "w") as fh:
        fh.write("\n".join(md) + "\n")
    return rows
