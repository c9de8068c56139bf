"""The RTA-window optimisation as one call: one minimum-fuel plan per
arrival window, the rta_options table and the files ``flightopt rta`` writes."""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from flightopt.optimize import rta
from flightopt.optimize.windows import Windows
from flightopt.units import utc_iso
from flightopt.workflows.common import (
    ProgressFactory,
    build_windows,
    no_progress,
    rta0_setting,
    utc_arg,
    write_csv,
    write_windows,
)

if TYPE_CHECKING:
    from flightopt.plan import FlightPlan
    from flightopt.scenario import Scenario
    from flightopt.weather import WeatherGrid


@dataclass(frozen=True)
class RTARunSettings:
    """Windows and search of an RTA run. windows/window_s/rta0 (UTC or
    'auto')/window_list: None = the scenario's; generations None = the
    variant's; local_search: after the search each window's plan gets a
    vertical local search on its fuel (optimize.polish.polish_windows,
    routes=False; False: the method as published); polish: the same
    alternating with the DP's route for the window (slower); certify: a certificate per window over the space around its
    plan (optimize.certify_rta); ft0: ft_RTA0 [s] when already known (skips rta0 = auto's GA
    run); ensemble: fly each window's plan through every ensemble member
    (workflows.ensemble; rta_options.csv's confidence and spreads, ensemble.csv);
    checkpoint_every/resume/max_wall_s as for the optimisation."""

    windows: int | None = None
    window_s: float | None = None
    rta0: str | None = None
    window_list: str | None = None
    variant: int = 1
    seed: int = 1
    population: int = 62
    generations: int | None = None
    hybrid: bool = False
    polish: bool = False
    local_search: bool = True
    certify: bool = False
    ensemble: bool = False          # each window's plan flown through every member of the ensemble forecast
    operators: str = "tuned"        # "published": the NSGA operators as the method states them
    ft0: float | None = None
    checkpoint_every: int | None = None
    resume: bool = False
    max_wall_s: float | None = None


@dataclass(frozen=True)
class RTARunResult:
    """summary (summary.json), rows (rta_options.csv, one per window), the
    optimiser's result and the simulation context."""

    summary: dict
    rows: list
    result: rta.RTAResult
    ctx: object

    def plan(self, k: int) -> FlightPlan | None:
        """The plan of window ``k`` (None when not filled)."""
        return self.result.plan(k) if self.result.filled[k] else None


def _ensemble_summary(ens: dict) -> dict:
    c = ens["confidence"][np.isfinite(ens["confidence"])]
    return {"members": ens["members"], "windows_flown": int(c.size),
            "confidence_min": round(float(c.min()), 3) if c.size else None,
            "confidence_mean": round(float(c.mean()), 3) if c.size else None,
            "note": "confidence: the share of members whose arrival falls inside the window (invalid: outside)"}


def _status(res) -> list[str]:
    return ["filled" if res.filled[k] else ("unreachable" if not res.reachable[k] else "not found")
            for k in range(res.windows.n)]


def rta_options(scenario: Scenario, settings: RTARunSettings = RTARunSettings(), *, out_dir: str,
                progress: ProgressFactory = no_progress, weather: WeatherGrid | None = None,
                painter=None) -> RTARunResult:
    """Fill the windows of ``scenario`` with minimum-fuel plans and write
    rta_options.csv, plans/, objective_space.png, evolution.png, report.html
    (the interactive page, report.rta_page) and summary.json into
    ``out_dir``. ``painter``: a report.parallel.Painter whose worker 0 draws
    the plots (the caller closes it; one made with ``draw=False``: neither
    the plots nor the page); None: one made here, its worker importing
    matplotlib while the windows are searched."""
    from flightopt.report.parallel import Painter

    pt = painter if painter is not None else Painter(workers=1, maps=(False,))
    try:
        rr = _rta_options(scenario, settings, out_dir, progress, weather, pt)
    except BaseException:
        if painter is None:
            pt.abandon()
        raise
    if painter is None:
        pt.close()
    return rr


def _rta_options(scenario, settings, out_dir, progress, weather, painter) -> RTARunResult:
    from flightopt import checkpoint as ckpt
    from flightopt import simulate as sim
    from flightopt.optimize import ga
    from flightopt.report import rta_plot_data, rta_plots

    s = settings
    t_wall = time.perf_counter()
    sc = scenario
    members = None
    if s.ensemble:                      # refused before any work unless the forecast is an ensemble
        from flightopt.workflows.ensemble import members_of

        members = members_of(sc)
        if sc.weather.member is None:   # the windows are planned in the first member (ECMWF's control: 0)
            sc = sc.derive(weather=sc.weather.model_copy(update={"member": members[0]}))
    ctx = sim.context(sc, weather=weather)
    t0 = sc.start.time_s
    n_win = s.windows or sc.rta.windows
    width = s.window_s or sc.rta.window_s
    rta0_s = rta0_setting(s.rta0, sc)
    ft0 = s.ft0
    stored = None
    if s.resume and ckpt.exists(out_dir):   # RTA0, windows and reachability as the interrupted run computed them
        _, stored = ckpt.load(out_dir, "rta")
        ft0 = stored["ft0"]
    if ft0 is None and rta0_s == "auto":
        opt = ga.run(ctx, sc.cost.ci, seed=s.seed)
        if opt.interrupted:             # Ctrl-C in the RTA0 phase: stop (a resume redoes this phase), never go on
            raise KeyboardInterrupt
        ft0 = sim.simulate(opt.plan(), ctx).time_s
    elif ft0 is None:
        ft0 = (utc_arg(rta0_s, "--rta0") if isinstance(rta0_s, str) else float(rta0_s)) - t0
    W = build_windows(s.window_list, t0, ft0, n_win, width)
    st = rta.RTASettings.variant(s.variant, population=s.population, operators=s.operators,
                                 **({"generations": s.generations} if s.generations else {}))
    if stored is not None:
        W = Windows(np.array(stored["windows_lo"]), np.array(stored["windows_hi"]),
                    np.array(stored["lo_closed"]), np.array(stored["hi_closed"]))
        reach = tuple(stored["reach"])
    else:
        reach = rta.reachable_range(ctx, s.seed)
    with progress("rta", st.generations, filled=0, n=W.n, fuel=float("nan")) as update:
        res = rta.run(ctx, W, ft0, st, seed=s.seed, reach=reach,
                      progress=lambda g, f, m: update(completed=g, filled=f, fuel=m),
                      checkpoint_dir=out_dir if s.checkpoint_every else None,
                      checkpoint_every=s.checkpoint_every or 25, resume=s.resume,
                      deadline=None if s.max_wall_s is None else time.perf_counter() + s.max_wall_s)
    dp_gain = None
    if s.hybrid and not res.interrupted:
        from flightopt.optimize import hybrid_rta as hy

        t_dp = time.perf_counter()
        n_better, saved = hy.refine_windows(ctx, res)
        dp_gain = {"windows_improved": n_better, "fuel_saved_kg": round(saved, 1),
                   "dp_wall_s": round(time.perf_counter() - t_dp, 3)}
    pol = None
    if (s.polish or s.local_search) and not res.interrupted:
        from flightopt.optimize.polish import polish_windows

        with progress("polish-rta", int(res.filled.sum())) as update:
            done = []
            pol = polish_windows(ctx, res, on_window=lambda k: (done.append(k), update(completed=len(done))),
                                 deadline=None if s.max_wall_s is None else t_wall + s.max_wall_s,
                                 routes=s.polish)
        res.interrupted = pol["interrupted"]
    cert = None
    if s.certify and not res.interrupted:
        from flightopt.optimize.certify_rta import certify_windows

        with progress("certify-rta", int(res.filled.sum()), best=float("nan")) as update:
            done = []
            cert = certify_windows(ctx, res, on_window=lambda k: (done.append(k), update(completed=len(done))),
                                   deadline=None if s.max_wall_s is None else t_wall + s.max_wall_s)
        res.interrupted = cert["interrupted"]
    plans = [res.plan(k) if res.filled[k] else None for k in range(W.n)]
    rows = write_windows(out_dir, ctx, W, plans, res.ts_fuel, res.ts_time, _status(res))
    ens = None
    if s.ensemble and not res.interrupted:
        from flightopt.workflows import ensemble

        with progress("ensemble", len(members)) as update:
            ens = ensemble.fly_members(sc, ctx, W, plans, members, progress=lambda i: update(completed=i))
        rows = ensemble.add_columns(rows, ens)
        write_csv(os.path.join(out_dir, "rta_options.csv"), rows)
        write_csv(os.path.join(out_dir, "ensemble.csv"), ens["rows"])
    if painter.draw:
        painter.submit(0, rta_plots, rta_plot_data(res), ft0, os.path.join(out_dir, "objective_space.png"),
                       os.path.join(out_dir, "evolution.png"))
        _page(out_dir, sc, ctx, res, W, t0, ft0)
    summary = {"scenario": sc.name, "windows": W.n, "filled": int(res.filled.sum()),
               "unreachable": int((~res.reachable).sum()), "not_found": int((res.reachable & ~res.filled).sum()),
               "reachable_flight_time_s": [round(res.reach_range[0], 1), round(res.reach_range[1], 1)],
               "ft_rta0_s": round(ft0, 1), "rta0_utc": utc_iso(t0 + ft0),
               "wall_s": round(time.perf_counter() - t_wall, 3),
               "search_wall_s": round(res.wall_s, 3), "evaluations": res.evaluations, "seed": s.seed,
               "variant": s.variant, "interrupted": res.interrupted, "aircraft": ctx.aircraft.type,
               **({"operators": s.operators} if s.operators != "tuned" else {}),
               "backend": ctx.aircraft.backend, "backend_version": ctx.aircraft.backend_version,
               "reachable_utc": [utc_iso(t0 + res.reach_range[0]), utc_iso(t0 + res.reach_range[1])],
               "hybrid": dp_gain, **({"polish": pol} if s.polish or s.local_search else {}),
               **({"certificate": cert} if s.certify else {}),
               **({"airspace": [a.summary() for a in ctx.airspace.areas]} if ctx.airspace is not None else {}),
               **({"ensemble": dict(_ensemble_summary(ens), planned_in_member=sc.weather.member)}
                  if ens is not None else {})}
    with open(os.path.join(out_dir, "summary.json"), "w") as fh:
        json.dump(summary, fh, indent=2)
    if s.checkpoint_every and not res.interrupted:
        ckpt.remove(out_dir)           # finished: nothing to resume
    return RTARunResult(summary, rows, res, ctx)



def _page(out_dir: str, sc, ctx, res, W, t0: float, ft0: float) -> None:
    """report.html: the interactive page of the windows' plans, over the wind at the middle window's main level."""
    from flightopt.optimize.outputs import cruise_wind
    from flightopt.report.rta_page import rta_page
    from flightopt.simulate.constraints import map_areas

    mid = [k for k in range(W.n) if res.filled[k]]
    wind = None
    if mid:
        alts = res.plan(mid[len(mid) // 2]).vertical.cruise_alt_ft
        main_alt = max(set(alts), key=alts.count)
        wind = (*cruise_wind(ctx, main_alt), f"wind at FL{main_alt // 100}")
    rta_page(os.path.join(out_dir, "report.html"), out_dir, ctx.grid,
             f"{sc.name}: RTA options (RTA0 {utc_iso(t0 + ft0)}, {W.n} windows)", wind,
             areas=map_areas(ctx.airspace))
