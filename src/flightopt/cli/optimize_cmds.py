"""``flightopt optimize``, ``flightopt rta`` and ``flightopt dp``: the optimisers."""

from __future__ import annotations

import json
import os

import click
from rich.table import Table

from flightopt.cli._helpers import (
    FLIGHT_KEYS,
    NO_PLOTS_OPTION,
    OPERATORS_OPTION,
    SCENARIO_HELP,
    FiniteFloatRange,
    console,
    flight_options,
    load,
    parse_via,
    resumable,
    rich_progress,
    constraint_options,
    scenario_of,
    member_option,
    scenario_named,
)
from flightopt.units import hours_minutes




def _areas_first(path: str | None, via=()) -> str | None:
    """An --airspace file and --via points read and checked before anything
    is written; the file's absolute path (run.json records it, for --resume
    from elsewhere)."""
    for v in via or ():
        parse_via(v)
    if not path:
        return None
    from flightopt import airspace

    airspace.load(path)
    return os.path.abspath(path)


class _Built:
    """The run's scenario, built (and so checked) from its options before
    run.json is written, and reused by the run: ``args(options)`` gives
    scenario_of's arguments."""

    def __init__(self, args):
        self.args, self.key, self.sc = args, None, None

    def check(self, o: dict) -> None:
        self.scenario(*self.args(o))

    def scenario(self, o: dict, *rest):
        key = json.dumps([o, *rest], sort_keys=True, default=str)
        if key != self.key:
            self.key, self.sc = key, scenario_of(o, *rest)
        return self.sc


def _flight(given: dict) -> dict:
    """The --from/--to flight options given on the command line (run.json records only those)."""
    out = {k: (list(given[k] or ()) or None) if k in ("weather_files", "via") else given[k] for k in FLIGHT_KEYS}
    return {k: v for k, v in out.items() if v is not None}


@click.command("optimize")
@click.option("--scenario", "scenario_name", default=None, help=SCENARIO_HELP)
@click.option("--ci", type=FiniteFloatRange(0, 999), default=None, help="Cost index [kg/min] (default: the scenario's).")
@click.option("--seed", type=int, default=None, help="Random seed (same seed, same result) [default: 1].")
@click.option("--population", type=click.IntRange(6, 1000), default=None, help="GA population [default: 30].")
@click.option("--generations", type=click.IntRange(0, 100_000), default=None, help="GA generations [default: 500].")
@click.option("--policy", type=click.Choice(["ncfp", "cfp"]), default=None,
              help="Envelope violations: ncfp = penalty; cfp = corrected plans [default: ncfp].")
@click.option("--hybrid", is_flag=True, default=None,
              help="GA + DP: every 25 generations the best member's route becomes the exact DP route for its "
                   "vertical plan, and the 5 best vertical plans at the end get theirs (never worse than the GA).")
@click.option("--no-polish", "no_polish", is_flag=True, default=None,
              help="The GA's own answer: leave out the local search that follows it by default (steepest descent "
                   "on the vertical plan alternating with the exact DP route; about 1-5 s, never worse).")
@click.option("--certify", is_flag=True, default=None,
              help="Then prove the answer: the exact optimum (label-search DP over routes and profiles) of every "
                   "route x each section's altitude and Mach around the answer x the final Mach. On a forecast of "
                   "one time by branch and bound below the answer, largest space first: every level within +-2,000 "
                   "ft x every Mach within +-0.004 (every 0.001) x every climb law within +-4 kt / +-0.004 "
                   "(every 1 kt / 0.001; the answer's descent), then smaller spaces only if that is not "
                   "certified; else by the plain label search, smallest first (level fixed, +-1,000 ft, +-2,000 "
                   "ft with Mach +-0.002, then Mach +-0.004 every 0.002). summary.json 'certificate' gives "
                   "lower_bound_kg, gap_pct, the space, what it leaves out and every space tried; then every gene "
                   "(climb and descent laws, section and final Machs, levels) over its whole range, one at a time "
                   "with the rest of the plan fixed ('whole_range_laws'). About 90 s and 2.1 GB on demo, 3 min "
                   "and 4.7 GB on swr40.")
@OPERATORS_OPTION
@click.option("--no-closure-cost", "no_closure_cost", is_flag=True, default=None,
              help="With airspace constraints: skip the second, unconstrained search that gives the constraints' "
                   "cost (summary.json 'closure_cost': kg and % over the unconstrained optimum).")
@flight_options
@resumable
@NO_PLOTS_OPTION
def optimize_cmd(scenario_name, ci, seed, population, generations, policy, hybrid, no_polish, certify,
                 operators, no_closure_cost, origin, destination, aircraft_type,
                 departure, mass_kg, fuel_kg, weather_files, member, airspace_file, via, out_dir, checkpoint_every, resume,
                 max_wall_s, force, no_plots):
    """Find the flight plan (route through the grid and altitude/speed profile)
    of minimum total cost = fuel [kg] + CI [kg/min] x time [min] with the
    genetic algorithm followed by a deterministic local search (vertical moves
    and the exact DP route for the vertical plan, until neither improves), and
    compare it with the best great-circle plan at one level and Mach. Writes summary.json, plan.json, trajectory.csv,
    route.geojson, convergence.csv, navlog.csv and (unless --no-plots) map.png, profile.png, convergence.png
    and report.html. Ctrl-C, --max-wall-s
    or a kill stop it; the first two still write the best plan found so far,
    and --resume DIR continues from the last checkpoint to the same result as
    an uninterrupted run.

    Without a scenario file: --from/--to/--aircraft/--departure/--mass-kg/
    --fuel-kg [--weather F...] place the flight on the demo template (change
    points by the batch rule: initial cruise 400 NM, every 250 NM, EOC 400 NM
    before the end).

    Example: flightopt optimize --scenario demo --ci 30 --seed 1 --out opt/

    Example: flightopt optimize --from EGLL --to KJFK --aircraft B77W --departure 2011-01-15T12:00Z
    --mass-kg 301800 --fuel-kg 100000 --ci 30 --out opt/
    """
    from flightopt.report.parallel import Painter

    # forked first: the plot workers import matplotlib/cartopy while this one starts
    with Painter(draw=not no_plots) as painter:
        airspace_file = _areas_first(airspace_file, via)
        s, out_dir = _optimize_run(scenario_name, ci, seed, population, generations, policy, hybrid, no_polish,
                                   certify, operators, no_closure_cost, out_dir, checkpoint_every, resume,
                                   max_wall_s, force, _flight(locals()), painter)
    _print_optimize(s, out_dir)


def _optimize_run(scenario_name, ci, seed, population, generations, policy, hybrid, no_polish, certify, operators,
                  no_closure_cost, out_dir, checkpoint_every, resume, max_wall_s, force, flight, painter):
    """optimize_cmd's run (``flight``: the --from/--to options, the area file's absolute path): (summary, output
    folder)."""
    from flightopt.workflows.common import run_options
    from flightopt.workflows.optimize import OptimizeSettings, optimize

    built = _Built(lambda o: (o, o["ci"]))
    o = run_options(out_dir, resume, {"scenario_name": scenario_name, "ci": ci, "seed": seed,
                                       "population": population, "generations": generations, "policy": policy,
                                       "hybrid": hybrid, "no_polish": no_polish, "certify": certify,
                                       "no_closure_cost": no_closure_cost, "operators": operators,
                                       "out_dir": out_dir,
                                       **flight},
                     {"seed": 1, "population": 30, "generations": 500, "policy": "ncfp", "hybrid": False,
                      "no_polish": False, "certify": False, "no_closure_cost": False, "operators": "tuned"},
                     "optimize",
                     force=force, check=built.check)
    st = OptimizeSettings(ci=o["ci"], seed=o["seed"], population=o["population"], generations=o["generations"],
                          policy=o["policy"], hybrid=o.get("hybrid", False), polish=not o.get("no_polish", False),
                          certify=bool(o.get("certify", False)), closure_cost=not o.get("no_closure_cost", False),
                          operators=o.get("operators") or "tuned",
                          checkpoint_every=checkpoint_every,
                          resume=resume is not None, max_wall_s=max_wall_s)
    s = optimize(built.scenario(o, o["ci"]), st, out_dir=o["out_dir"], progress=rich_progress(),
                 painter=painter).summary
    return s, o["out_dir"]


def _print_optimize(s: dict, out_dir: str) -> None:
    table = Table(title=f"{s['scenario']}: CI {s['ci']:g}, seed {s['seed']}, {s['policy']}"
                  + (", GA + DP" if s["hybrid"] else ""), show_header=True)
    for col in ("plan", "fuel kg", "time", "total cost kg"):
        table.add_column(col, justify="right")
    fmt_t = hours_minutes
    if s["valid"]:
        table.add_row("optimum", f"{s['fuel_kg']:,.0f}", fmt_t(s["time_s"]), f"{s['total_cost_kg']:,.0f}")
    else:
        table.add_row("no valid plan found", "-", "-", "-")
    if s["baseline"]:
        b = s["baseline"]
        table.add_row(f"great circle FL{b['alt_ft'] // 100} M{b['mach']:.2f}", f"{b['fuel_kg']:,.0f}",
                      fmt_t(b["time_s"]), f"{b['total_cost_kg']:,.0f}")
    console.print(table)
    if s["improvement_pct"] is not None:
        console.print(f"improvement over the great-circle baseline: {s['improvement_pct']:.2f} %")
    console.print(f"route: {s['route']}")
    if s["polish"]:
        console.print(f"local search after the GA: {s['polish']['start_total_cost_kg']:,.1f} -> "
                      f"{s['polish']['total_cost_kg']:,.1f} kg ({s['polish']['vertical_steps']} vertical steps, "
                      f"{s['polish']['dp_routes']} DP routes)")
    if s.get("certificate"):
        c = s["certificate"]
        for a in c.get("spaces_tried", []):
            if a["vertical_plans"] > c["space"]["vertical_plans"]:
                lb = ("" if a.get("lower_bound_kg") is None else
                      f"; proven over it: no plan costs less than {a['lower_bound_kg']:,.1f} kg (gap "
                      f"{a['gap_pct']:.3f} %)")
                console.print(f"not certified over a larger space ({a['vertical_plans']:,} vertical plans x every "
                              f"route): {'; '.join(a['not_certified_because'])}{lb}")
        if c["certified"]:
            console.print(f"certified: no plan of the space ({c['space']['vertical_plans']:,} vertical plans x every "
                          f"route) costs less than {c['lower_bound_kg']:,.1f} kg; gap {c['gap_pct']:.3f} %")
        else:
            console.print(f"not certified: {'; '.join(c['not_certified_because'])}")
        if "space" in c:                            # none when Ctrl-C stopped the certificate's first search
            console.print(f"the space: {c['space']['summary']}; {c['space']['not_covered']}")
        if c.get("whole_range_laws"):
            w = c["whole_range_laws"]
            n = sum(v["plans"] for v in w.values() if isinstance(v, dict))
            console.print(f"every gene over its whole range, one at a time ({n:,} plans): {w['proven']}")
    for a in (s.get("airspace") or {}).get("areas", []):
        console.print(f"airspace {a['label']}: " + (f"{a['inside_route_nm']:,.1f} NM inside" if a["inside_route_nm"]
                                                    else f"passed {a['margin_nm']:,.1f} NM away"))
    if s.get("closure_cost"):
        c = s["closure_cost"]
        console.print(f"cost of the airspace constraints: {c['cost_kg']:,.1f} kg ({c['cost_pct']:.2f} %) over the "
                      f"unconstrained optimum {c['unconstrained_total_cost_kg']:,.1f} kg")
    console.print(f"{s['evaluations']:,} plans evaluated in {s['wall_s']:.1f} s"
                  + (" (interrupted: best so far written)" if s["interrupted"] else ""))
    console.print(f"wrote {out_dir}/")


@click.command("rta")
@click.option("--scenario", "scenario_name", default=None, help=SCENARIO_HELP)
@click.option("--windows", type=click.IntRange(1, 1001), default=None, help="Number of windows (odd; default: the scenario's).")
@click.option("--window-s", type=FiniteFloatRange(1, 3600), default=None, help="Window width [s] (default: the scenario's).")
@click.option("--rta0", default=None, help="Centre arrival time (UTC, e.g. 2011-01-15T19:05:00Z) or 'auto' = the "
              "arrival of the scenario's CI-optimal plan (default: the scenario's).")
@click.option("--window-list", default=None, help="Explicit windows instead: START/END pairs in UTC, comma-separated.")
@click.option("--variant", type=click.IntRange(1, 7), default=None, help="Thesis variant 1..7 [default: 1].")
@click.option("--seed", type=int, default=None, help="Random seed (same seed, same result) [default: 1].")
@click.option("--population", type=click.IntRange(8, 2000), default=None, help="Population [default: 62].")
@click.option("--generations", type=click.IntRange(1, 100_000), default=None, help="Generations (default 300; variant 7: 1000).")
@click.option("--hybrid", is_flag=True, default=None,
              help="GA + DP: each filled window's vertical plan then gets the DP's minimum-fuel route for that "
                   "window; the window keeps the better plan.")
@click.option("--polish", is_flag=True, default=None,
              help="The local search per window alternates with the DP's route for the window (default: vertical "
                   "moves only); about 0.6 s more per window on demo.")
@click.option("--no-polish", "no_polish", is_flag=True, default=None,
              help="No local search after the search (the method as published). By default each window's plan "
                   "gets a steepest descent on its fuel [kg]: speed, level and block moves, arrivals kept inside "
                   "the window, never worse; about 0.15 s per window on demo.")
@click.option("--certify", is_flag=True, default=None,
              help="Then prove each window's plan: the label-search DP over every route x the window's plan with "
                   "each section's altitude +-1,000 ft and Mach +-0.002 x the final Mach +-0.002 x every climb law "
                   "within +-4 kt / +-0.004 of its (by branch and "
                   "bound below the window's plan on a forecast of one time, else, or where that is not "
                   "certified, the plain search) gives a lower bound on fuel [kg] for the window (least fuel of "
                   "the space arriving by its end) and the space's best plan inside it (taken when it burns "
                   "less); summary.json 'certificate' per window (lower_bound_kg, best_kg, gap_pct). About 5-10 s "
                   "per window on demo by branch and bound, 45-65 s by the plain search (about 8 min for demo's 31).")
@OPERATORS_OPTION
@click.option("--ensemble", is_flag=True, default=None,
              help="The forecast is an ensemble (ECMWF ENS, GEFS): plan the windows in --member (default the "
                   "first, ECMWF's control 0), then fly every window's plan through every member: rta_options.csv "
                   "gains confidence (0-1: the share of members arriving inside the window), arrival_spread_s and "
                   "fuel_spread_kg (max - min over the members), ensemble.csv one row per window and member.")
@flight_options
@resumable
@NO_PLOTS_OPTION
def rta_cmd(scenario_name, windows, window_s, rta0, window_list, variant, seed, population, generations, hybrid,
            polish, no_polish, certify, operators, ensemble, origin, destination, aircraft_type, departure, mass_kg,
            fuel_kg, weather_files, member, airspace_file, via, out_dir, checkpoint_every, resume, max_wall_s, force,
            no_plots):
    """One minimum-fuel plan per Required-Time-of-Arrival window at WPT_final
    (the thesis' NSGA-II variant): a dispatcher can pick the next window's plan
    when ATC refuses one. Writes rta_options.csv (window, arrival UTC, fuel kg,
    flight time s, total cost kg, plan file), plans/, summary.json and
    (unless --no-plots) objective_space.png, evolution.png and report.html; windows outside the achievable flight
    times are reported unreachable with that range. Ctrl-C or --max-wall-s
    write the windows filled so far; --resume DIR continues a killed run from
    its last checkpoint to the same result as an uninterrupted run.

    Without a scenario file: --from/--to/... as for `optimize`.

    Example: flightopt rta --scenario demo --windows 31 --window-s 20 --rta0 auto --out rta/
    """
    from flightopt.errors import ScenarioError
    from flightopt.report.parallel import Painter
    from flightopt.workflows.common import parse_window_list, run_options, utc_arg

    if polish and no_polish:
        raise click.UsageError("--polish and --no-polish: choose one (--polish adds the DP's route to the local "
                               "search, --no-polish leaves the local search out)", ctx=click.get_current_context())
    if windows is not None and windows % 2 == 0:          # refused before any work (and before run.json)
        raise ScenarioError(f"--windows {windows} must be odd (the centre window is RTA0's)")
    if window_list:
        parse_window_list(window_list)
    if rta0 is not None and rta0 != "auto":
        utc_arg(rta0, "--rta0")
    # forked first: its worker imports matplotlib meanwhile
    with Painter(workers=1, maps=(False,), draw=not no_plots) as painter:
        from flightopt.workflows.rta import RTARunSettings, rta_options

        airspace_file = _areas_first(airspace_file, via)
        flight = _flight(locals())
        built = _Built(lambda o: (dict(o, member=_first_member(o)) if o.get("ensemble") and o.get("member") is None
                                  else o,))
        o = run_options(out_dir, resume, {"scenario_name": scenario_name, "windows": windows, "window_s": window_s,
                                           "rta0": rta0, "window_list": window_list, "variant": variant, "seed": seed,
                                           "population": population, "generations": generations, "hybrid": hybrid,
                                           "polish": polish, "no_polish": no_polish, "certify": certify,
                                           "ensemble": ensemble,
                                           "operators": operators, "out_dir": out_dir,
                                           **flight},
                         {"variant": 1, "seed": 1, "population": 62, "hybrid": False, "polish": False,
                          "no_polish": False, "certify": False,
                          "ensemble": False, "operators": "tuned"},
                         "rta",
                         force=force, check=built.check)
        st = RTARunSettings(windows=o["windows"], window_s=o["window_s"], rta0=o["rta0"], window_list=o["window_list"],
                            variant=o["variant"], seed=o["seed"], population=o["population"],
                            generations=o["generations"], hybrid=o.get("hybrid", False),
                            polish=bool(o.get("polish", False)), local_search=not o.get("no_polish", False),
                            certify=bool(o.get("certify", False)),
                            ensemble=bool(o.get("ensemble", False)), operators=o.get("operators") or "tuned",
                            checkpoint_every=checkpoint_every,
                            resume=resume is not None, max_wall_s=max_wall_s)
        if st.ensemble and o.get("member") is None:     # plan in the first member (ECMWF's control, 0)
            o = dict(o, member=_first_member(o))
        rr = rta_options(built.scenario(o), st, out_dir=o["out_dir"], progress=rich_progress(), painter=painter)
    summary, rows = rr.summary, rr.rows
    _print_rta(summary, rows, o["variant"], o["seed"], o["out_dir"])


def _first_member(o: dict) -> int:
    """The first ensemble member of the run's forecast files (WeatherError unless an ensemble)."""
    from flightopt import weather
    from flightopt.errors import WeatherError

    files = (list(o.get("weather_files") or []) if o.get("origin") or o.get("weather_files")
             else load(o["scenario_name"], check=False).weather_paths())
    members = weather.members(files)
    if len(members) < 2:
        raise WeatherError(f"--ensemble needs a forecast of several ensemble members; "
                           f"{', '.join(files or ['the embedded forecast'])} holds {len(members) or 'none'}")
    return members[0]


def _print_rta(summary, rows, variant, seed, out_dir):
    sc_name, W_n = summary["scenario"], summary["windows"]
    utc_lo, utc_hi = summary.get("reachable_utc", ("", ""))
    table = Table(title=f"{sc_name}: RTA options (RTA0 {summary['rta0_utc']}, variant {variant}, seed {seed})")
    cert = {w["k"]: w for w in summary["certificate"]["windows"]} if summary.get("certificate") else None
    ens = bool(summary.get("ensemble"))
    for col in (("k", "window (UTC)", "status", "arrival", "fuel kg", "TC kg") + (("bound kg", "gap %") if cert else ())
                + (("confidence", "arr. spread s", "fuel spread kg") if ens else ())):
        table.add_column(col, justify="right")
    for r_ in rows:
        extra = ()
        if cert:
            w = cert[r_["k"]]
            extra = (f"{w['lower_bound_kg']:,.1f}" if w["certified"] and w["lower_bound_kg"] is not None else "-",
                     f"{w['gap_pct']:.3f}" if w["certified"] and w["gap_pct"] is not None else "-")
        if ens:
            extra += tuple("" if r_[c] == "" else f"{r_[c]:,.{d}f}" for c, d in
                           (("confidence", 2), ("arrival_spread_s", 0), ("fuel_spread_kg", 0)))
        table.add_row(str(r_["k"]), f"{r_['window_start_utc'][11:19]}-{r_['window_end_utc'][11:19]}", r_["status"],
                      r_["arrival_utc"][11:19] if r_["arrival_utc"] else "",
                      f"{r_['fuel_kg']:,.0f}" if r_["fuel_kg"] != "" else "",
                      f"{r_['total_cost_kg']:,.0f}" if r_["total_cost_kg"] != "" else "", *extra)
    console.print(table)
    if summary["unreachable"]:
        lo_r, hi_r = summary["reachable_flight_time_s"]
        console.print(f"{summary['unreachable']} window(s) unreachable: achievable flight times "
                      f"{lo_r:,.0f}-{hi_r:,.0f} s (arrival {utc_lo} .. {utc_hi})")
    if summary.get("hybrid"):
        h = summary["hybrid"]
        console.print(f"GA + DP: {h['windows_improved']} window(s) improved by the DP routes, "
                      f"{h['fuel_saved_kg']:,.0f} kg in all ({h['dp_wall_s']:.1f} s)")
    if summary.get("polish"):
        p = summary["polish"]
        console.print(f"local search{' with DP routes' if p.get('routes') else ''}: {p['windows_improved']} "
                      f"window(s) improved, {p['fuel_saved_kg']:,.1f} kg in all ({p['wall_s']:.1f} s)")
    if summary.get("certificate"):
        c = summary["certificate"]
        gap = "" if c["max_gap_pct"] is None else f", largest gap {c['max_gap_pct']:.3f} %"
        console.print(f"certified: {c['windows_certified']}/{summary['filled']} windows (each against every plan of "
                      f"the space around its plan){gap}; {c['windows_improved']} window(s) took the space's better "
                      f"plan ({c['wall_s']:.0f} s)")
    if ens:
        e = summary["ensemble"]
        console.print(f"ensemble: planned in member {e['planned_in_member']}, flown in {len(e['members'])} members; "
                      f"confidence (share of members arriving inside the window) mean {e['confidence_mean']:.2f}, "
                      f"lowest {e['confidence_min']:.2f}; per member: ensemble.csv")
    console.print(f"{summary['filled']}/{W_n} windows filled; {summary['evaluations']:,} plans in "
                  f"{summary['wall_s']:.1f} s" + (" (interrupted: the TS so far is written)" if summary["interrupted"]
                                                 else ""))
    console.print(f"wrote {out_dir}/")


@click.command("dp")
@click.option("--scenario", "scenario_name", required=True, help=SCENARIO_HELP)
@click.option("--plan", "plan_path", required=True, type=click.Path(dir_okay=False),
              help="Plan JSON whose vertical plan is kept (its route is replaced; a file with only 'format' and "
                   "'vertical' also works).")
@click.option("--ci", type=FiniteFloatRange(0, 999), default=None,
              help="Cost index [kg/min] of the total-cost objective (default: the scenario's).")
@click.option("--rta", "rta_mode", is_flag=True,
              help="Minimum fuel per arrival window instead (windows from --windows/--window-s/--rta0 or "
                   "--window-list, default the scenario's).")
@click.option("--windows", type=click.IntRange(1, 1001), default=None, help="Number of windows (odd; with --rta).")
@click.option("--window-s", type=FiniteFloatRange(1, 3600), default=None, help="Window width [s] (with --rta).")
@click.option("--rta0", default=None, help="Centre arrival time (UTC) or 'auto' = the arrival of this vertical "
              "plan's total-cost optimum (with --rta; default: the scenario's).")
@click.option("--window-list", default=None, help="Explicit windows: START/END pairs in UTC, comma-separated.")
@click.option("--bucket-s", type=FiniteFloatRange(0.1, 600), default=None,
              help="Time bucket of the windows objective [s] (default: a quarter of the narrowest window).")
@click.option("--label-cap", type=click.IntRange(0, 1_000_000), default=0, show_default=True,
              help="At most this many labels per node (0: none); a capped result is not certified.")
@click.option("--full", is_flag=True,
              help="Route AND profile: the certified optimum over every route x the space around PLAN's vertical "
                   "plan (each section's altitude +-ALT-LEVELS x 1,000 ft and Mach +-MACH-STEPS x MACH-STEP/1000, "
                   "the final Mach likewise; PLAN's climb and descent, or with --climb-steps / --descent-steps the laws around "
                   "them); dp.json holds the certificate "
                   "(lower_bound_kg, gap_pct, space). With --rta: per window a lower bound on fuel [kg] and the "
                   "space's best plan inside it, from one search.")
@click.option("--alt-levels", type=click.IntRange(0, 30), default=1, show_default=True,
              help="With --full: altitudes +- this many 1,000 ft levels per section, clipped to the template's "
                   "cruise levels (15 on demo: every level FL280-FL430 in every section; with Mach +-0.002 about "
                   "5 min and 4.6 GB on demo).")
@click.option("--mach-step", type=click.IntRange(1, 20), default=2, show_default=True,
              help="With --full: Mach step in thousandths.")
@click.option("--mach-steps", type=click.IntRange(0, 3), default=1, show_default=True,
              help="With --full: Machs +- this many steps per section and for the final Mach.")
@click.option("--climb-steps", type=click.IntRange(0, 10), default=0, show_default=True,
              help="With --full: climb laws with CAS +- this many kt and Mach +- this many thousandths (every 1 kt "
                   "and 0.001) around PLAN's.")
@click.option("--descent-steps", type=click.IntRange(0, 10), default=0, show_default=True,
              help="With --full: descents likewise (each descent multiplies the search after the EOC).")
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False), help="Output folder.")
@click.option("--force", is_flag=True, help="Replace the flightopt outputs of an earlier run in OUT (a folder "
              "holding files is refused otherwise).")
@constraint_options
@member_option
@NO_PLOTS_OPTION
def dp_cmd(scenario_name, plan_path, ci, rta_mode, windows, window_s, rta0, window_list, bucket_s, label_cap, full,
           alt_levels, mach_step, mach_steps, climb_steps, descent_steps, out_dir, force, airspace_file, via, member,
           no_plots):
    """The optimal route through the routing grid for a fixed vertical plan
    (altitudes and Machs of PLAN), by dynamic programming over every lateral
    plan with the simulator's physics: certified minimum total cost = fuel
    [kg] + CI [kg/min] x time [min], or with --rta the minimum-fuel route per
    arrival window (windows certified when their plan is also the best plan
    arriving by the window's end). Writes the same files as `optimize`
    (summary.json, plan.json, trajectory.csv, route.geojson and, unless
    --no-plots, map.png, profile.png, report.html) plus dp.json (certificate and label statistics); with --rta
    rta_options.csv and plans/. When PLAN has a route of its own, its total
    cost is shown for comparison.

    Example: flightopt dp --scenario demo --plan opt/plan.json --ci 30 --out dp/

    Example: flightopt dp --scenario demo --plan opt/plan.json --full --out dpfull/
    """
    from flightopt.workflows.dp import DPSettings, route_for_vertical

    from flightopt.workflows.common import prepare_out_dir

    sc = scenario_named(scenario_name, member, airspace_file, via)
    prepare_out_dir(out_dir, force)
    st = DPSettings(ci=ci, rta=rta_mode, windows=windows, window_s=window_s, rta0=rta0, window_list=window_list,
                    bucket_s=bucket_s, label_cap=label_cap, full=full, alt_levels=alt_levels, mach_step=mach_step,
                    mach_steps=mach_steps, climb_steps=climb_steps, descent_steps=descent_steps, plots=not no_plots)
    res = route_for_vertical(sc, plan_path, st, out_dir=out_dir)
    if full:
        _print_full(res.summary, rta_mode, res.rows, out_dir)
        return
    r = res.result
    if not rta_mode:
        ci = res.summary["ci"]
        if r.plan is None:
            console.print(f"no valid lateral plan for this vertical plan ({'; '.join(r.reasons)})")
            console.print(f"wrote {out_dir}/dp.json")
            return
        summary, g = res.summary, res.given
        given = None if g is None else g.total_cost_kg
        t = Table(title=f"{sc.name}: DP route for the vertical plan of {os.path.basename(plan_path)}, CI {ci:g}")
        for col in ("plan", "fuel kg", "time s", "total cost kg"):
            t.add_column(col, justify="right")
        t.add_row("DP optimum", f"{r.fuel_kg:,.1f}", f"{r.time_s:,.0f}", f"{r.total_cost_kg:,.1f}")
        if given is not None:
            t.add_row("input plan's route", f"{g.fuel_kg:,.1f}", f"{g.time_s:,.0f}", f"{given:,.1f}")
        console.print(t)
        if given is not None:
            console.print(f"gap of the input route: {given - r.total_cost_kg:,.1f} kg "
                          f"({(given - r.total_cost_kg) / r.total_cost_kg * 100:.3f} %)")
        console.print("certified optimum for this vertical plan" if r.certified
                      else f"NOT certified: {'; '.join(r.reasons)}")
        console.print(f"route: {summary['route']}")
        console.print(f"{r.stats['labels']:,} labels in {r.wall_s:.2f} s; wrote {out_dir}/")
        return
    rows, W_n, bucket_s = res.rows, len(res.rows), res.bucket_s
    t = Table(title=f"{sc.name}: DP minimum-fuel routes per window for {os.path.basename(plan_path)}")
    for col in ("k", "window (UTC)", "status", "arrival", "fuel kg"):
        t.add_column(col, justify="right")
    for row in rows:
        t.add_row(str(row["k"]), f"{row['window_start_utc'][11:19]}-{row['window_end_utc'][11:19]}", row["status"],
                  row["arrival_utc"][11:19] if row["arrival_utc"] else "",
                  f"{row['fuel_kg']:,.1f}" if row["fuel_kg"] != "" else "")
    console.print(t)
    console.print(f"{r.stats['windows_filled']}/{W_n} windows filled, {r.stats['windows_certified']} certified "
                  f"(time buckets of {bucket_s:g} s); {r.stats['labels']:,} labels in {r.wall_s:.1f} s")
    if r.reasons:
        console.print(f"NOT certified: {'; '.join(r.reasons)}")
    console.print(f"wrote {out_dir}/")


def _print_full(s: dict, rta_mode: bool, rows, out_dir: str) -> None:
    if not rta_mode:
        c = s["certificate"]
        if s["valid"]:
            console.print(f"best plan of the space: {s['total_cost_kg']:,.1f} kg total cost at CI {s['ci']:g} "
                          f"(fuel {s['fuel_kg']:,.1f} kg, {hours_minutes(s['time_s'])})")
            if s.get("input_plan_total_cost_kg") is not None:
                console.print(f"input plan: {s['input_plan_total_cost_kg']:,.1f} kg")
        if c["certified"]:
            console.print(f"certified: no plan of the space ({c['space']['vertical_plans']:,} vertical plans x every "
                          f"route) costs less than {c['lower_bound_kg']:,.1f} kg; gap {c['gap_pct']:.3f} %")
        else:
            console.print(f"NOT certified: {'; '.join(c['not_certified_because'])}")
        console.print(f"{c['labels']:,} labels in {c['wall_s']:.1f} s; wrote {out_dir}/")
        return
    t = Table(title=f"{s['scenario']}: minimum fuel per window over the space (dp --full --rta)")
    for col in ("k", "window (UTC)", "status", "arrival", "fuel kg", "bound kg", "gap %"):
        t.add_column(col, justify="right")
    for row, w in zip(rows, s["windows"]):
        t.add_row(str(row["k"]), f"{row['window_start_utc'][11:19]}-{row['window_end_utc'][11:19]}", row["status"],
                  row["arrival_utc"][11:19] if row["arrival_utc"] else "",
                  f"{row['fuel_kg']:,.1f}" if row["fuel_kg"] != "" else "",
                  f"{w['lower_bound_kg']:,.1f}" if w["lower_bound_kg"] is not None else "-",
                  f"{w['gap_pct']:.3f}" if w["gap_pct"] is not None else "-")
    console.print(t)
    if s["not_certified_because"]:
        console.print(f"NOT certified: {'; '.join(s['not_certified_because'])}")
    console.print(f"{s['windows_filled']} window(s) with a plan of the space, {s['windows_certified']} with gap 0; "
                  f"{s['stats']['labels']:,} labels; wrote {out_dir}/")
