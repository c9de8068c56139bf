"""The embedded offline demo: the CI-30 optimisation, the 31 RTA windows,
the exact DP route for the optimum's vertical plan, a map and one
self-contained HTML report."""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass

from flightopt.workflows.common import ProgressFactory, no_progress
from flightopt.workflows.optimize import OptimizeSettings, optimize
from flightopt.workflows.rta import RTARunSettings, rta_options


@dataclass(frozen=True)
class DemoResult:
    """What the demo computed: the optimum's summary, the RTA summary and
    rows, the DP certificate (or None), wall times per stage [s] and the
    report's path."""

    opt: dict
    rta_summary: dict
    rta_rows: list
    dp: object
    wall: dict
    report: str


def demo(out_dir: str = "demo-out", *, progress: ProgressFactory = no_progress,
         say: Callable[[str, bool], None] = lambda text, heading: None) -> DemoResult:
    """Run the demo into ``out_dir``; ``say(text, heading)`` reports each
    stage as it starts (heading=True) and the optimum (the CLI prints them)."""
    from flightopt.report.parallel import Painter

    t_all = time.perf_counter()
    wall = {}
    # one pair of plotting workers for the whole demo, forked first: they import while this process loads the
    # scenario and the optimiser searches, draw its plots, then the RTA's and the demo's map (worker 0 holds
    # cartopy and the grid's coastlines by then)
    with Painter(workers=2, maps=(True, False)) as painter:
        from flightopt.scenario import load_scenario

        sc = load_scenario("demo")
        say(f"flightopt demo: {sc.description}", True)
        t = time.perf_counter()
        opt = optimize(sc, OptimizeSettings(ci=30.0, seed=1, population=30, generations=500, policy="ncfp"),
                       out_dir=os.path.join(out_dir, "optimize"), progress=progress, painter=painter).summary
        wall["optimisation"] = time.perf_counter() - t
        say(f"CI 30 optimum: {opt['total_cost_kg']:,.0f} kg total cost, "
            f"{opt['improvement_pct']:.2f} % below the great circle", False)
        say("31 RTA windows of 20 s around the optimum's arrival", True)
        t = time.perf_counter()
        return _after_optimum(sc, opt, out_dir, progress, painter, wall, t, t_all)


class _Shifted:
    """A painter whose worker 0 is ``painter``'s worker 1: the RTA's plots go to the worker without the
    maps, the one drawing the demo's map being worker 0."""

    def __init__(self, painter):
        self._p = painter
        self.draw = painter.draw

    def submit(self, worker: int, fn, *args, **kwargs) -> None:
        self._p.submit(worker + 1, fn, *args, **kwargs)


def _after_optimum(sc, opt, out_dir, progress, painter, wall, t, t_all) -> DemoResult:
    from flightopt.optimize import dp
    from flightopt.optimize.outputs import cruise_wind
    from flightopt.plan import FlightPlan
    from flightopt.report import route_map
    from flightopt.report.html import demo_report

    rr = rta_options(sc, RTARunSettings(variant=1, seed=1, population=62, ft0=float(opt["time_s"])),
                     out_dir=os.path.join(out_dir, "rta"), progress=progress, painter=_Shifted(painter))
    rta_s, rows, res, ctx = rr.summary, rr.rows, rr.result, rr.ctx
    wall["RTA optimisation"] = time.perf_counter() - t
    t = time.perf_counter()
    g = ctx.grid
    plan = FlightPlan.load(os.path.join(out_dir, "optimize", "plan.json"))
    cert = dp.solve(ctx, plan.vertical, ci=30.0)       # the exact route for the optimum's vertical plan
    wall["DP certificate"] = time.perf_counter() - t
    t = time.perf_counter()
    routes = []
    for r in rows:
        if r["status"] == "filled":
            p = res.plan(r["k"])
            r["route"] = p.route_string(g)
            la, lo = p.lateral.latlon(g)
            routes.append((None, la, lo, {"color": "tab:orange", "lw": 0.8, "alpha": 0.6}))
    if routes:
        routes[0] = ("RTA-window plans",) + routes[0][1:]
    la, lo = plan.lateral.latlon(g)
    routes.append(("CI-30 optimum", la, lo, {"color": "tab:red", "lw": 2.2}))
    alts = plan.vertical.cruise_alt_ft
    main_alt = max(set(alts), key=alts.count)
    map_png = os.path.join(out_dir, "map.png")
    painter.submit(0, route_map, g, routes, map_png, wind=cruise_wind(ctx, main_alt),
                   title=f"demo: CI-30 optimum and the {rta_s['filled']} RTA-window plans, "
                         f"wind at FL{main_alt // 100}")
    painter.close()                 # the report below embeds the images
    forecast = sc.load_weather(g).info()
    images = {f"map: routing grid outline, orthodrome, CI-30 optimum, RTA-window routes, wind at FL{main_alt // 100}":
              map_png,
              "profile: altitude and speeds of the CI-30 optimum (TOC, EOC, TOD marked)":
              os.path.join(out_dir, "optimize", "profile.png"),
              "GA convergence (best and median total cost per generation)":
              os.path.join(out_dir, "optimize", "convergence.png"),
              "RTA: fuel of the tentative solution per window over the generations":
              os.path.join(out_dir, "rta", "evolution.png"),
              "RTA: objective space of the last population with the window bands":
              os.path.join(out_dir, "rta", "objective_space.png")}
    images = {k: v for k, v in images.items() if os.path.exists(v)}
    wall["maps and report"] = time.perf_counter() - t
    wall["total"] = time.perf_counter() - t_all
    report = demo_report(os.path.join(out_dir, "report.html"), scenario=sc, ctx=ctx, opt=opt, rta_summary=rta_s,
                         rta_rows=rows, images=images, forecast=forecast, wall=wall,
                         dp=None if cert.plan is None else {"fuel_kg": cert.fuel_kg, "time_s": cert.time_s,
                                                             "total_cost_kg": cert.total_cost_kg,
                                                             "certified": cert.certified})
    return DemoResult(opt, rta_s, rows, cert, wall, report)
