"""``flightopt dp``, ``flightopt bench dp`` and ``flightopt experiment gap``:
the routing-grid DP (docs/dp.md)."""

from __future__ import annotations

import json
import os

import click
import numpy as np
from rich.table import Table

from flightopt.cli import (SCENARIO_HELP, _build_windows, _result, _utc, bench, cli, console, experiment,
                           write_windows)


def load_vertical(path: str, n_nodes: int):
    """The vertical plan of a plan file: a flightopt plan (its lateral part is
    ignored) or the same JSON with only 'format' and 'vertical'. Returns
    (vertical plan, the file's lateral plan or None)."""
    from flightopt.errors import PlanError
    from flightopt.plan import PLAN_FORMAT, FlightPlan

    try:
        with open(path, encoding="utf-8") as fh:
            d = json.loads(fh.read())
    except OSError as e:
        raise PlanError(f"{path}: cannot read ({e.strerror})") from None
    except json.JSONDecodeError as e:
        raise PlanError(f"{path}: not valid JSON ({e.msg} at line {e.lineno})") from None
    if isinstance(d, dict) and d.get("format") == PLAN_FORMAT and "lateral" not in d:
        d = dict(d, lateral={"offsets": [0] * n_nodes})
        return FlightPlan.from_dict(d, path).vertical, None
    p = FlightPlan.from_dict(d, path)
    return p.vertical, p.lateral


class _Optimum:
    """What outputs.write_optimum needs of a result."""

    def __init__(self, plan):
        self._plan = plan

    def plan(self):
        return self._plan


@cli.command("dp")
@click.option("--scenario", "scenario_name", required=True, help=SCENARIO_HELP)
@click.option("--plan", "plan_path", required=True, type=click.Path(dir_okay=False),
              help="Plan JSON whose vertical plan is kept (its route is replaced; a file with only 'format' and "
                   "'vertical' also works).")
@click.option("--ci", type=click.FloatRange(0, 999), default=None,
              help="Cost index [kg/min] of the total-cost objective (default: the scenario's).")
@click.option("--rta", "rta_mode", is_flag=True,
              help="Minimum fuel per arrival window instead (windows from --windows/--window-s/--rta0 or "
                   "--window-list, default the scenario's).")
@click.option("--windows", type=click.IntRange(1, 1001), default=None, help="Number of windows (odd; with --rta).")
@click.option("--window-s", type=click.FloatRange(1, 3600), default=None, help="Window width [s] (with --rta).")
@click.option("--rta0", default=None, help="Centre arrival time (UTC) or 'auto' = the arrival of this vertical "
              "plan's total-cost optimum (with --rta; default: the scenario's).")
@click.option("--window-list", default=None, help="Explicit windows: START/END pairs in UTC, comma-separated.")
@click.option("--bucket-s", type=click.FloatRange(0.1, 600), default=None,
              help="Time bucket of the windows objective [s] (default: a quarter of the narrowest window).")
@click.option("--label-cap", type=click.IntRange(0, 1_000_000), default=0, show_default=True,
              help="At most this many labels per node (0: none); a capped result is not certified.")
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False), help="Output folder.")
def dp_cmd(scenario_name, plan_path, ci, rta_mode, windows, window_s, rta0, window_list, bucket_s, label_cap,
           out_dir):
    """The optimal route through the routing grid for a fixed vertical plan
    (altitudes and Machs of PLAN), by dynamic programming over every lateral
    plan with the simulator's physics: certified minimum total cost = fuel
    [kg] + CI [kg/min] x time [min], or with --rta the minimum-fuel route per
    arrival window (windows certified when their plan is also the best plan
    arriving by the window's end). Writes the same files as `optimize`
    (summary.json, plan.json, trajectory.csv, route.geojson, map.png,
    profile.png) plus dp.json (certificate and label statistics); with --rta
    rta_options.csv and plans/. When PLAN has a route of its own, its total
    cost is shown for comparison.

    Example: flightopt dp --scenario demo --plan opt/plan.json --ci 30 --out dp/
    """
    from flightopt import simulate as sim
    from flightopt.optimize import dp
    from flightopt.optimize.outputs import write_optimum
    from flightopt.plan import FlightPlan
    from flightopt.scenario import load_scenario

    sc = load_scenario(scenario_name)
    ctx = sim.context(sc)
    vertical, lateral = load_vertical(plan_path, ctx.grid.n_seg + 1)
    os.makedirs(out_dir, exist_ok=True)
    ci = sc.cost.ci if ci is None else ci
    if not rta_mode:
        r = dp.solve(ctx, vertical, ci=ci, cap=label_cap)
        summary = {"scenario": sc.name, "aircraft": ctx.aircraft.type, "backend": ctx.aircraft.backend,
                   "backend_version": ctx.aircraft.backend_version, "ci": ci, "method": "dp",
                   "certified": r.certified, "not_certified_because": r.reasons, "wall_s": round(r.wall_s, 3),
                   "valid": r.plan is not None, "start_mass_kg": ctx.mass_kg, "fuel_on_board_kg": ctx.fuel_kg}
        with open(os.path.join(out_dir, "dp.json"), "w") as fh:
            json.dump(r.summary(), fh, indent=2, default=float)
        if r.plan is None:
            console.print(f"no valid lateral plan for this vertical plan ({'; '.join(r.reasons)})")
            console.print(f"wrote {out_dir}/dp.json")
            return
        summary.update(fuel_kg=r.fuel_kg, time_s=r.time_s, total_cost_kg=r.total_cost_kg)
        given = None
        if lateral is not None:
            g = sim.simulate(FlightPlan(lateral, vertical), ctx, ci=ci)
            given = g.total_cost_kg if g.valid else None
            summary["input_plan_total_cost_kg"] = given
        summary = write_optimum(out_dir, ctx, _Optimum(r.plan), summary,
                                [(0, r.total_cost_kg, r.total_cost_kg, 1.0)])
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
    t0 = sc.start.time_s
    rta0_s = rta0 if rta0 is not None else ("auto" if sc.rta.rta0 == "auto" else sc.rta.rta0.timestamp())
    if window_list:
        ft0 = 0.0
    elif rta0_s == "auto":
        best = dp.solve(ctx, vertical, ci=sc.cost.ci)
        if best.plan is None:
            from flightopt.errors import PlanError

            raise PlanError("--rta0 auto: no valid lateral plan for this vertical plan")
        ft0 = best.time_s
    else:
        ft0 = (_utc(rta0_s, "--rta0") if isinstance(rta0_s, str) else float(rta0_s)) - t0
    W = _build_windows(window_list, t0, ft0, windows or sc.rta.windows, window_s or sc.rta.window_s)
    if bucket_s is None:
        bucket_s = float((W.hi - W.lo).min()) / 4.0
    r = dp.solve(ctx, vertical, windows=W, bucket_s=bucket_s, cap=label_cap)
    rows = write_windows(out_dir, ctx, W, [w.plan for w in r.windows], [w.fuel_kg for w in r.windows],
                         [w.time_s for w in r.windows],
                         ["certified" if w.certified else ("best found" if w.plan is not None else "none found")
                          for w in r.windows])
    s = dict(r.summary(), scenario=sc.name, windows_filled=r.stats["windows_filled"],
             windows_certified=r.stats["windows_certified"])
    for fn in ("summary.json", "dp.json"):
        with open(os.path.join(out_dir, fn), "w") as fh:
            json.dump(s, fh, indent=2, default=float)
    t = Table(title=f"{sc.name}: DP minimum-fuel routes per window for {os.path.basename(plan_path)}")
    for col in ("k", "window (UTC)", "status", "arrival", "fuel kg"):
        t.add_column(col, justify="right")
    for row in rows:
        t.add_row(str(row["k"]), f"{row['window_start_utc'][11:19]}-{row['window_end_utc'][11:19]}", row["status"],
                  row["arrival_utc"][11:19] if row["arrival_utc"] else "",
                  f"{row['fuel_kg']:,.1f}" if row["fuel_kg"] != "" else "")
    console.print(t)
    console.print(f"{r.stats['windows_filled']}/{W.n} windows filled, {r.stats['windows_certified']} certified "
                  f"(time buckets of {bucket_s:g} s); {r.stats['labels']:,} labels in {r.wall_s:.1f} s")
    if r.reasons:
        console.print(f"NOT certified: {'; '.join(r.reasons)}")
    console.print(f"wrote {out_dir}/")


@bench.command("dp")
@click.option("--scenario", "scenario_name", default="demo", show_default=True, help=SCENARIO_HELP)
@click.option("--plans", type=click.IntRange(1, 1000), default=10, show_default=True,
              help="Random template vertical plans (inside the envelope) to route.")
@click.option("--seed", default=0, show_default=True, type=int, help="Random seed for the vertical plans.")
def bench_dp(scenario_name, plans, seed):
    """Time the routing-grid DP (total cost at the scenario's CI, one core,
    after compilation) on random template vertical plans; also one windows
    pass (the scenario's RTA windows around the first plan's optimum, buckets
    of a quarter window). Prints RESULT dp_s_mean, dp_s_max (per vertical
    plan), certified share, labels and windows_s.

    Example: flightopt bench dp --scenario demo --plans 10
    """
    import time

    from flightopt import simulate as sim
    from flightopt.optimize import dp
    from flightopt.optimize import operators as op
    from flightopt.optimize.rta import Windows
    from flightopt.plan import decode
    from flightopt.scenario import load_scenario

    sc = load_scenario(scenario_name)
    ctx = sim.context(sc)
    rng = np.random.default_rng(seed)
    env = op.envelope_for(ctx)
    tab = op.section_table(ctx, env)
    bounds = op.bounds_for(ctx)
    verts = []
    while len(verts) < plans:            # vertical plans that have valid routes
        row = op.random_vertical_row(rng, tab, bounds)
        v = decode(np.zeros((1, ctx.grid.n_seg + 1), dtype=np.int16), row[None, :].astype(np.int32))[0].vertical
        verts.append(v)
    dp.solve(ctx, verts[0], ci=sc.cost.ci)                      # compile
    times, cert, labels, valid = [], 0, [], 0
    first = None
    for v in verts:
        t = time.perf_counter()
        r = dp.solve(ctx, v, ci=sc.cost.ci)
        times.append(time.perf_counter() - t)
        cert += r.certified
        labels.append(r.stats["labels"])
        if r.plan is not None:
            valid += 1
            first = first or r
    d = {"scenario": sc.name, "plans": plans, "dp_s_mean": float(np.mean(times)), "dp_s_max": float(np.max(times)),
         "certified_share": cert / plans, "valid_share": valid / plans, "labels_mean": float(np.mean(labels))}
    if first is not None:
        W = Windows.contiguous(first.time_s, sc.rta.windows, sc.rta.window_s)
        t = time.perf_counter()
        rw = dp.solve(ctx, first.vertical, windows=W, bucket_s=sc.rta.window_s / 4.0)
        d["windows_s"] = time.perf_counter() - t
        d["windows_filled"] = rw.stats["windows_filled"]
    console.print(f"{sc.name}: {plans} vertical plans, {valid} with valid routes; grid "
                  f"{ctx.grid.n_seg} segments x +-{ctx.grid.side} lateral nodes, Nw {ctx.grid.nw}")
    console.print(f"DP total cost: {d['dp_s_mean']:.3f} s mean, {d['dp_s_max']:.3f} s max per vertical plan; "
                  f"{d['labels_mean']:,.0f} labels")
    if "windows_s" in d:
        console.print(f"DP windows ({sc.rta.windows} x {sc.rta.window_s:g} s): {d['windows_s']:.2f} s")
    keys = ["dp_s_mean", "dp_s_max", "certified_share", "valid_share", "labels_mean", "windows_s"]
    _result(d, [k for k in keys if k in d])


def _experiment_options(default_out):
    """The options `experiment gap` and `experiment hybrid` share."""
    return lambda f: _add_options(f, default_out)


def _add_options(f, default_out):
    for opt in reversed([
        click.option("--scenario", "scenario_name", default="demo", show_default=True, help=SCENARIO_HELP),
        click.option("--runs", type=click.IntRange(1, 1000), default=10, show_default=True,
                     help="GA and RTA runs (seeds 1..N)."),
        click.option("--ci", type=click.FloatRange(0, 999), default=None,
                     help="Cost index [kg/min] (default: the scenario's)."),
        click.option("--generations", type=click.IntRange(1, 100_000), default=None,
                     help="Generations of both optimisers (default: theirs, 500 and 300)."),
        click.option("--no-rta", is_flag=True, help="Only the total-cost GA runs."),
        click.option("--out", "out_dir", default=default_out, show_default=True, type=click.Path(file_okay=False),
                     help="Output folder.")]):
        f = opt(f)
    return f


def _experiment_setup(kind, scenario_name, ci, generations, no_rta, out_dir):
    """(scenario, CI, context, journal) of an experiment; the journal is
    OUT/runs.jsonl, keyed by the experiment's inputs."""
    from flightopt import checkpoint as ckpt
    from flightopt import simulate as sim
    from flightopt.scenario import load_scenario

    sc = load_scenario(scenario_name)
    ci = sc.cost.ci if ci is None else ci
    os.makedirs(out_dir, exist_ok=True)
    journal = ckpt.Journal(out_dir, ckpt.fingerprint(kind=f"experiment {kind}", scenario=sc.model_dump(mode="json"),
                                                     ci=float(ci), generations=generations, rta=not no_rta))
    return sc, ci, sim.context(sc), journal


@experiment.command("gap")
@_experiment_options("gap-out")
def experiment_gap(scenario_name, runs, ci, generations, no_rta, out_dir):
    """The optimisers' lateral optimality gap: for each GA run (total cost at
    CI) fix its vertical plan and compute the DP-certified optimal route: gap
    = GA total cost - DP total cost [kg, %]; for each RTA run (variant 1, the
    scenario's windows around the GA optimum's arrival) the same per window
    with the minimum-fuel DP route of that window's vertical plan (gap in
    fuel). Writes gap_runs.csv, gap_windows.csv and gap_experiment.md;
    finished runs are journaled in OUT/runs.jsonl and reused by the same
    command again.

    Example: flightopt experiment gap --scenario demo --runs 10
    """
    import csv as _csv

    from rich.progress import Progress

    from flightopt import simulate as sim
    from flightopt.optimize import dp, ga, rta
    from flightopt.optimize import hybrid as hy

    sc, ci, ctx, journal = _experiment_setup("gap", scenario_name, ci, generations, no_rta, out_dir)
    ga_rows, win_rows = [], []
    with Progress(console=console) as bar:
        task = bar.add_task("gap experiment", total=runs * (1 if no_rta else 2))
        for seed in range(1, runs + 1):
            rec = journal.get(f"ga|{seed}")
            if rec is None:
                st = ga.GASettings(**({"generations": generations} if generations else {}))
                g = ga.run(ctx, ci, st, seed=seed)
                plan = g.plan()
                r = dp.solve(ctx, plan.vertical, ci=ci)
                ft = sim.simulate(plan, ctx, ci=ci).time_s
                rec = {"seed": seed, "ga_tc_kg": g.best_cost, "dp_tc_kg": r.total_cost_kg, "certified": r.certified,
                       "ga_time_s": ft, "ga_wall_s": g.wall_s, "dp_wall_s": r.wall_s}
                journal.add(f"ga|{seed}", rec)
            gap = rec["ga_tc_kg"] - rec["dp_tc_kg"]
            ga_rows.append(dict(rec, gap_kg=gap, gap_pct=gap / rec["dp_tc_kg"] * 100.0))
            bar.advance(task)
            if no_rta:
                continue
            wrec = journal.get(f"rta|{seed}")
            if wrec is None:
                W = rta.Windows.contiguous(rec["ga_time_s"], sc.rta.windows, sc.rta.window_s)
                stt = rta.RTASettings.variant(1, **({"generations": generations} if generations else {}))
                res = rta.run(ctx, W, rec["ga_time_s"], stt, seed=seed)
                wins = [{"window": k, "rta_fuel_kg": float(res.ts_fuel[k]),
                         "dp_fuel_kg": float(w.fuel_kg) if w.plan is not None else None,
                         "certified": bool(w.certified)}
                        for k, w in hy.window_routes(ctx, res, bucket_s=sc.rta.window_s / 4.0).items()]
                wrec = {"seed": seed, "windows": wins, "rta_wall_s": res.wall_s}
                journal.add(f"rta|{seed}", wrec)
            for w in wrec["windows"]:
                dpf = w["dp_fuel_kg"]
                gap = w["rta_fuel_kg"] - dpf if dpf is not None else None
                win_rows.append(dict(w, seed=seed, gap_kg=gap,
                                     gap_pct=gap / dpf * 100.0 if gap is not None else None))
            bar.advance(task)
    _write_gap(out_dir, sc.name, ci, ga_rows, win_rows, _csv)


def _write_gap(out_dir, name, ci, ga_rows, win_rows, _csv):
    with open(os.path.join(out_dir, "gap_runs.csv"), "w", newline="") as fh:
        w = _csv.DictWriter(fh, fieldnames=list(ga_rows[0]))
        w.writeheader()
        w.writerows(ga_rows)
    gaps = np.array([r["gap_kg"] for r in ga_rows])
    pct = np.array([r["gap_pct"] for r in ga_rows])
    md = [f"# Lateral optimality gap: {name}, CI {ci:g}", "",
          "GA: total cost of the GA's plan minus the DP-certified optimum for the same vertical plan.", "",
          "| seed | GA TC (kg) | DP TC (kg) | gap (kg) | gap % | certified | DP s |",
          "| ---: | ---: | ---: | ---: | ---: | :---: | ---: |"]
    md += [f"| {r['seed']} | {r['ga_tc_kg']:,.1f} | {r['dp_tc_kg']:,.1f} | {r['gap_kg']:,.1f} | {r['gap_pct']:.3f} | "
           f"{'yes' if r['certified'] else 'no'} | {r['dp_wall_s']:.2f} |" for r in ga_rows]
    md += ["", f"GA gap: max {gaps.max():,.1f} kg ({pct.max():.3f} %), mean {gaps.mean():,.1f} kg "
               f"({pct.mean():.3f} %), min {gaps.min():,.1f} kg over {len(ga_rows)} runs."]
    t = Table(title=f"lateral optimality gap, {name}, CI {ci:g}")
    for col in ("optimiser", "runs", "max gap kg", "max gap %", "mean gap kg", "mean gap %", "certified"):
        t.add_column(col, justify="right")
    t.add_row("GA (total cost)", str(len(ga_rows)), f"{gaps.max():,.1f}", f"{pct.max():.3f}", f"{gaps.mean():,.1f}",
              f"{pct.mean():.3f}", f"{sum(r['certified'] for r in ga_rows)}/{len(ga_rows)}")
    if win_rows:
        with open(os.path.join(out_dir, "gap_windows.csv"), "w", newline="") as fh:
            w = _csv.DictWriter(fh, fieldnames=list(win_rows[0]))
            w.writeheader()
            w.writerows(win_rows)
        wg = np.array([r["gap_kg"] for r in win_rows if r["gap_kg"] is not None])
        wp = np.array([r["gap_pct"] for r in win_rows if r["gap_pct"] is not None])
        n_c = sum(r["certified"] for r in win_rows)
        md += ["", "RTA (variant 1): per filled window, the window's fuel minus the DP's minimum-fuel route for the "
                   "window's vertical plan (time buckets of a quarter window; 'certified' windows are exact).", "",
               f"RTA window gap: max {wg.max():,.1f} kg ({wp.max():.3f} %), mean {wg.mean():,.1f} kg "
               f"({wp.mean():.3f} %), min {wg.min():,.1f} kg over {wg.size} windows of {len({r['seed'] for r in win_rows})}"
               f" runs; {n_c} windows certified."]
        t.add_row("RTA (per window, fuel)", str(wg.size), f"{wg.max():,.1f}", f"{wp.max():.3f}", f"{wg.mean():,.1f}",
                  f"{wp.mean():.3f}", f"{n_c}/{len(win_rows)}")
    with open(os.path.join(out_dir, "gap_experiment.md"), "w") as fh:
        fh.write("\n".join(md) + "\n")
    console.print(t)
    console.print(f"wrote {out_dir}/gap_experiment.md, gap_runs.csv" + (", gap_windows.csv" if win_rows else ""))


@experiment.command("hybrid")
@_experiment_options("hybrid-out")
def experiment_hybrid(scenario_name, runs, ci, generations, no_rta, out_dir):
    """GA + DP against the plain GA, seed by seed: total cost at CI [kg] and
    wall time [s] of `optimize` and `optimize --hybrid`, and the mean window
    fuel [kg] and wall time of `rta` and `rta --hybrid` (variant 1, the
    scenario's windows around the plain GA optimum's arrival). Writes
    hybrid_runs.csv and hybrid_experiment.md; finished runs are journaled in
    OUT/runs.jsonl.

    Example: flightopt experiment hybrid --scenario demo --runs 10 --out hybrid/
    """
    import csv as _csv
    import time

    from rich.progress import Progress

    from flightopt import simulate as sim
    from flightopt.optimize import ga, rta
    from flightopt.optimize import hybrid as hy

    sc, ci, ctx, journal = _experiment_setup("hybrid", scenario_name, ci, generations, no_rta, out_dir)
    gen = {"generations": generations} if generations else {}
    rows = []
    with Progress(console=console) as bar:
        task = bar.add_task("hybrid experiment", total=runs)
        for seed in range(1, runs + 1):
            rec = journal.get(f"run|{seed}")
            if rec is None:
                a = ga.run(ctx, ci, ga.GASettings(**gen), seed=seed)
                b = ga.run(ctx, ci, ga.GASettings(hybrid=True, **gen), seed=seed)
                rec = {"seed": seed, "ga_tc_kg": a.best_cost, "ga_wall_s": a.wall_s, "hybrid_tc_kg": b.best_cost,
                       "hybrid_wall_s": b.wall_s}
                if not no_rta:
                    ft0 = sim.simulate(a.plan(), ctx, ci=ci).time_s
                    W = rta.Windows.contiguous(ft0, sc.rta.windows, sc.rta.window_s)
                    res = rta.run(ctx, W, ft0, rta.RTASettings.variant(1, **gen), seed=seed)
                    plain = res.ts_fuel[res.filled].copy()
                    t = time.perf_counter()
                    hy.refine_windows(ctx, res)
                    rec.update(rta_filled=int(res.filled.sum()), rta_mean_fuel_kg=float(plain.mean()),
                               rta_wall_s=res.wall_s, hybrid_rta_mean_fuel_kg=float(res.ts_fuel[res.filled].mean()),
                               hybrid_rta_wall_s=res.wall_s + time.perf_counter() - t)
                journal.add(f"run|{seed}", rec)
            rows.append(dict(rec, delta_kg=rec["hybrid_tc_kg"] - rec["ga_tc_kg"]))
            bar.advance(task)
    with open(os.path.join(out_dir, "hybrid_runs.csv"), "w", newline="") as fh:
        w = _csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    d = np.array([r["delta_kg"] for r in rows])
    md = [f"# GA + DP against the plain GA: {sc.name}, CI {ci:g}", "",
          "| seed | GA TC (kg) | GA s | hybrid TC (kg) | hybrid s | hybrid - GA (kg) |"
          + (" RTA mean fuel (kg) | RTA s | hybrid RTA mean fuel (kg) | hybrid RTA s |" if not no_rta else ""),
          "| ---: | ---: | ---: | ---: | ---: | ---: |" + (" ---: | ---: | ---: | ---: |" if not no_rta else "")]
    for r in rows:
        line = (f"| {r['seed']} | {r['ga_tc_kg']:,.1f} | {r['ga_wall_s']:.1f} | {r['hybrid_tc_kg']:,.1f} | "
                f"{r['hybrid_wall_s']:.1f} | {r['delta_kg']:,.1f} |")
        if not no_rta:
            line += (f" {r['rta_mean_fuel_kg']:,.1f} | {r['rta_wall_s']:.1f} | {r['hybrid_rta_mean_fuel_kg']:,.1f} | "
                     f"{r['hybrid_rta_wall_s']:.1f} |")
        md.append(line)
    md += ["", f"hybrid total cost <= GA's in {int((d <= 1e-9).sum())} of {len(rows)} runs; "
               f"hybrid - GA: mean {d.mean():,.1f} kg, worst {d.max():,.1f} kg."]
    with open(os.path.join(out_dir, "hybrid_experiment.md"), "w") as fh:
        fh.write("\n".join(md) + "\n")
    t = Table(title=f"GA + DP vs GA, {sc.name}, CI {ci:g}")
    for col in ("seed", "GA TC", "GA s", "hybrid TC", "hybrid s", "hybrid - GA"):
        t.add_column(col, justify="right")
    for r in rows:
        t.add_row(str(r["seed"]), f"{r['ga_tc_kg']:,.1f}", f"{r['ga_wall_s']:.1f}", f"{r['hybrid_tc_kg']:,.1f}",
                  f"{r['hybrid_wall_s']:.1f}", f"{r['delta_kg']:,.1f}")
    console.print(t)
    console.print(md[-1])
    console.print(f"wrote {out_dir}/hybrid_experiment.md, hybrid_runs.csv")
