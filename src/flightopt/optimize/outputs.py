"""Write an optimisation's results: summary.json, plan.json, trajectory.csv,
navlog.csv, route.geojson, convergence.csv, map.png, profile.png and
report.html (the interactive page)."""

from __future__ import annotations

import csv
import json
import os
from contextlib import nullcontext
from typing import TYPE_CHECKING

import numpy as np

from flightopt import atmosphere as isa
from flightopt import geo, navlog, simulate
from flightopt.simulate import constraints as AS
from flightopt.units import FT

if TYPE_CHECKING:
    from flightopt.simulate.context import SimContext


def cruise_wind(ctx: SimContext, alt_ft: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(lat2d, lon2d, u, v) of the forecast at ``alt_ft`` over the grid's area."""
    wx = ctx.weather
    lat = wx.lat
    lon = wx.lon_axis
    lon2, lat2 = np.meshgrid(lon, lat)
    _, u, v = wx.interp(lat2, lon2, isa.pressure(alt_ft * FT), ctx.start_time_s)
    return lat2, lon2, u, v


def write_optimum(out_dir: str, ctx: SimContext, result: object, summary: dict, history: list,
                  baseline_plan: object = None, painter=None) -> dict:
    """Simulate the optimum with its trajectory and write every output file.
    ``painter``: a report.parallel.Painter made before the search (its
    workers then have their imports done; the caller closes it, and the
    images are written when it does); None: one made here and closed before
    returning."""
    from flightopt.report import convergence_plot, profile_data, profile_plot, route_map
    from flightopt.report.parallel import Painter
    from flightopt.report.rta_page import plan_page

    os.makedirs(out_dir, exist_ok=True)
    plan = result.plan()
    sim = simulate.simulate(plan, ctx, trajectory=True, ci=summary["ci"])
    g = ctx.grid
    summary = dict(summary, route=plan.route_string(g), atc_route=navlog.atc_route(plan, g, ctx.scenario),
                   toc=sim.toc, eoc=sim.eoc, tod=sim.tod)
    if ctx.airspace is not None:
        summary["airspace"] = AS.plan_summary(ctx, plan, sim)
    rows = navlog.navlog(sim, plan, ctx) if sim.valid else []
    la, lo = plan.lateral.latlon(g)
    alts = plan.vertical.cruise_alt_ft
    main_alt = max(set(alts), key=alts.count)
    draw = painter is None or painter.draw
    wind = cruise_wind(ctx, main_alt) if draw else None      # for the map and the page only
    with nullcontext(painter) if painter is not None else Painter() as pt:     # a caller's painter: it closes it
        # the plots first, so the workers draw while the files below are written
        pt.submit(0, route_map, g, [("optimum", la, lo, {"color": "tab:red", "lw": 2.2})],
                  os.path.join(out_dir, "map.png"), wind=wind, areas=AS.map_areas(ctx.airspace),
                  title=f"{ctx.scenario.name}: optimum route (CI {summary['ci']:g}), wind at FL{main_alt // 100}")
        has_track = sim.trajectory is not None and len(sim.trajectory["time_s"])
        if has_track and draw:
            pt.submit(1, profile_plot, profile_data(sim), os.path.join(out_dir, "profile.png"),
                      f"{ctx.scenario.name}: optimum at CI {summary['ci']:g}")
        pt.submit(1, convergence_plot, history, os.path.join(out_dir, "convergence.png"), "GA convergence")
        with open(os.path.join(out_dir, "summary.json"), "w") as fh:
            json.dump(summary, fh, indent=2, default=float)
        with open(os.path.join(out_dir, "plan.json"), "w") as fh:
            fh.write(plan.to_json())
        props = {"name": "optimum", "total_cost_kg": summary["total_cost_kg"]}
        route = (navlog.route_features(sim, plan, ctx, rows, props) if rows else [plan.to_geojson(g, props)])
        with open(os.path.join(out_dir, "route.geojson"), "w") as fh:
            json.dump({"type": "FeatureCollection", "features": route + [
                {"type": "Feature", "properties": {"name": "orthodrome"},
                 "geometry": geo.line_geometry(g.lat[:, g.side], g.lon[:, g.side])}]
                + ([a.to_feature() for a in ctx.airspace.areas] if ctx.airspace is not None else [])}, fh)
        if rows:
            navlog.write_csv(os.path.join(out_dir, "navlog.csv"), rows,
                             (summary.get("airspace") or {}).get("areas"))
        with open(os.path.join(out_dir, "convergence.csv"), "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["generation", "best_total_cost_kg", "median_total_cost_kg", "valid_share"])
            for row in history:
                w.writerow([int(row[0]), f"{row[1]:.3f}", f"{row[2]:.3f}", f"{row[3]:.3f}"])
        if has_track:
            sim.write_csv(os.path.join(out_dir, "trajectory.csv"), ctx.start_time_s)
        if draw:
            # the interactive page reads the files just written; the map worker has cartopy and the coastlines loaded
            pt.submit(0, plan_page, os.path.join(out_dir, "report.html"), out_dir, g,
                      f"{ctx.scenario.name}: optimum at CI {summary['ci']:g}", (*wind, f"wind at FL{main_alt // 100}"),
                      areas=AS.map_areas(ctx.airspace))
    return summary
