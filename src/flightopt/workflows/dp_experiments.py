"""Experiments with the routing-grid DP: the optimisers' lateral optimality
gap, and GA + DP against the plain GA. Finished runs are journaled in
OUT/runs.jsonl and reused by the same call again."""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from flightopt.workflows.common import ProgressFactory, no_progress, write_csv

if TYPE_CHECKING:
    from flightopt.scenario import Scenario


def _setup(kind, scenario, ci, generations, no_rta, out_dir, **extra):
    """(CI, context, journal) of an experiment; the journal is keyed by its inputs."""
    from flightopt import checkpoint as ckpt
    from flightopt import simulate as sim

    sc = scenario
    ci = sc.cost.ci if ci is None else ci
    os.makedirs(out_dir, exist_ok=True)
    journal = ckpt.Journal(out_dir, ckpt.fingerprint(kind=f"experiment {kind}", scenario=sc.model_dump(mode="json"),
                                                     ci=float(ci), generations=generations, rta=not no_rta, **extra))
    return ci, sim.context(sc), journal


@dataclass(frozen=True)
class GapResult:
    """Per GA run and per RTA window: the optimiser's result, the DP's and the gap."""

    ci: float
    ga_rows: list
    win_rows: list = field(default_factory=list)

    def ga_stats(self) -> dict:
        gaps = np.array([r["gap_kg"] for r in self.ga_rows])
        pct = np.array([r["gap_pct"] for r in self.ga_rows])
        return {"n": len(self.ga_rows), "max_kg": gaps.max(), "max_pct": pct.max(), "mean_kg": gaps.mean(),
                "mean_pct": pct.mean(), "min_kg": gaps.min(), "certified": sum(r["certified"] for r in self.ga_rows)}

    def certified_stats(self) -> dict | None:
        """GA alone and the default (GA + local search) against the certified optimum of the space around the
        default's plan (``--certified``): gaps in % of the lower bound."""
        rows = [r for r in self.ga_rows if r.get("lower_bound_kg") is not None]
        if not rows:
            return None
        ga = np.array([r["ga_vs_bound_pct"] for r in rows])
        de = np.array([r["default_vs_bound_pct"] for r in rows])
        return {"n": len(rows), "total": len(self.ga_rows), "ga_max_pct": ga.max(), "ga_mean_pct": ga.mean(),
                "default_max_pct": de.max(), "default_mean_pct": de.mean()}

    def window_stats(self) -> dict | None:
        if not self.win_rows:
            return None
        wg = np.array([r["gap_kg"] for r in self.win_rows if r["gap_kg"] is not None])
        wp = np.array([r["gap_pct"] for r in self.win_rows if r["gap_pct"] is not None])
        return {"n": wg.size, "total": len(self.win_rows), "max_kg": wg.max(), "max_pct": wp.max(),
                "mean_kg": wg.mean(), "mean_pct": wp.mean(), "min_kg": wg.min(),
                "runs": len({r["seed"] for r in self.win_rows}),
                "certified": sum(r["certified"] for r in self.win_rows)}


def gap_experiment(scenario: Scenario, runs: int = 10, ci: float | None = None, generations: int | None = None,
                   no_rta: bool = False, certified: bool = False, *, out_dir: str,
                   progress: ProgressFactory = no_progress) -> GapResult:
    """For each GA run (total cost at CI) the DP-certified optimal route for
    its vertical plan: gap = GA total cost - DP total cost [kg, %]; with
    ``certified`` also the default answer (GA + local search) and the
    certified optimum (route AND profile) of the space around it, and both
    the GA's and the default's gap to that lower bound; for each RTA run
    (variant 1, the scenario's windows around the GA optimum's arrival) the
    same per window in fuel. Writes gap_runs.csv, gap_windows.csv and
    gap_experiment.md."""
    from flightopt import simulate as sim
    from flightopt.optimize import dp, ga, rta
    from flightopt.optimize import hybrid_rta as hy

    sc = scenario
    ci, ctx, journal = _setup("gap", sc, ci, generations, no_rta, out_dir,
                              **({"certified": True} if certified else {}))
    ga_rows, win_rows = [], []
    with progress("count", runs * (1 if no_rta else 2), description="gap experiment") as update:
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
                if certified:
                    rec.update(_certified_run(ctx, ci, g))
                journal.add(f"ga|{seed}", rec)
            gap = rec["ga_tc_kg"] - rec["dp_tc_kg"]
            ga_rows.append(dict(rec, gap_kg=gap, gap_pct=gap / rec["dp_tc_kg"] * 100.0))
            update(advance=1)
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
            update(advance=1)
    out = GapResult(ci, ga_rows, win_rows)
    _write_gap(out_dir, sc.name, out)
    return out


def _certified_run(ctx, ci: float, g) -> dict:
    """The default answer from GA run ``g`` (its local search) and the
    certificate of the space around it (optimize.certify.default_space; by
    branch and bound below the answer where it applies)."""
    from flightopt.optimize import certify, certify_wide, polish

    pol = polish.polish(ctx, ci, g.best_lat, g.best_vert, g.best_cost)
    c = certify_wide.solve_space(ctx, ci, certify.default_space(ctx, pol.vert), pol.vert, pol.lat, pol.cost)
    lb = c.bound_kg
    out = {"default_tc_kg": pol.cost, "polish_wall_s": pol.wall_s, "lower_bound_kg": lb,
           "not_certified_because": "; ".join(c.reasons), "certify_wall_s": c.wall_s, "certify_labels":
           c.stats.get("labels", 0), "ga_vs_bound_pct": None, "default_vs_bound_pct": None}
    if lb is not None:
        out["ga_vs_bound_pct"] = (g.best_cost - lb) / lb * 100.0
        out["default_vs_bound_pct"] = (pol.cost - lb) / lb * 100.0
    return out


def _write_gap(out_dir, name, res: GapResult) -> None:
    ga_rows, ci = res.ga_rows, res.ci
    write_csv(os.path.join(out_dir, "gap_runs.csv"), ga_rows)
    s = res.ga_stats()
    md = [f"# Lateral optimality gap: {name}, CI {ci:g}", "",
          "GA: total cost of the GA's plan minus the DP-certified optimum for the same vertical plan.", "",
          "| seed | GA TC (kg) | DP TC (kg) | gap (kg) | gap % | certified | DP s |",
          "| ---: | ---: | ---: | ---: | ---: | :---: | ---: |"]
    md += [f"| {r['seed']} | {r['ga_tc_kg']:,.1f} | {r['dp_tc_kg']:,.1f} | {r['gap_kg']:,.1f} | {r['gap_pct']:.3f} | "
           f"{'yes' if r['certified'] else 'no'} | {r['dp_wall_s']:.2f} |" for r in ga_rows]
    md += ["", f"GA gap: max {s['max_kg']:,.1f} kg ({s['max_pct']:.3f} %), mean {s['mean_kg']:,.1f} kg "
               f"({s['mean_pct']:.3f} %), min {s['min_kg']:,.1f} kg over {len(ga_rows)} runs."]
    c = res.certified_stats()
    if any("default_tc_kg" in r for r in ga_rows):
        md += ["", "Against the certified optimum (route AND profile) of the space around the default answer "
                   "(every route x each section's altitude +-1,000 ft and Mach +-0.002 x the final Mach +-0.002): "
                   "gap = (plan - lower bound) / lower bound.", "",
               "| seed | GA TC (kg) | default TC (kg) | lower bound (kg) | GA gap % | default gap % | certify s |",
               "| ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
        for r in ga_rows:
            lb = r["lower_bound_kg"]
            md.append(f"| {r['seed']} | {r['ga_tc_kg']:,.1f} | {r['default_tc_kg']:,.1f} | "
                      + (f"{lb:,.1f} | {r['ga_vs_bound_pct']:.3f} | {r['default_vs_bound_pct']:.3f}" if lb is not None
                         else f"not certified ({r['not_certified_because']}) | - | -")
                      + f" | {r['certify_wall_s']:.1f} |")
        if c is not None:
            md += ["", f"Certified in {c['n']} of {c['total']} runs: GA gap max {c['ga_max_pct']:.3f} % (mean "
                       f"{c['ga_mean_pct']:.3f} %); default gap max {c['default_max_pct']:.3f} % (mean "
                       f"{c['default_mean_pct']:.3f} %)."]
    w = res.window_stats()
    if w is not None:
        write_csv(os.path.join(out_dir, "gap_windows.csv"), res.win_rows)
        md += ["", "RTA (variant 1): per filled window, the window's fuel minus the DP's minimum-fuel route for the "
                   "window's vertical plan (time buckets of a quarter window; 'certified' windows are exact).", "",
               f"RTA window gap: max {w['max_kg']:,.1f} kg ({w['max_pct']:.3f} %), mean {w['mean_kg']:,.1f} kg "
               f"({w['mean_pct']:.3f} %), min {w['min_kg']:,.1f} kg over {w['n']} windows of {w['runs']}"
               f" runs; {w['certified']} windows certified."]
    with open(os.path.join(out_dir, "gap_experiment.md"), "w") as fh:
        fh.write("\n".join(md) + "\n")


@dataclass(frozen=True)
class HybridResult:
    """Per seed: plain GA and GA + DP totals and wall times; ``verdict`` is
    the markdown's closing line."""

    ci: float
    rows: list
    verdict: str


def hybrid_experiment(scenario: Scenario, runs: int = 10, ci: float | None = None, generations: int | None = None,
                      no_rta: bool = False, *, out_dir: str,
                      progress: ProgressFactory = no_progress) -> HybridResult:
    """GA + DP against the plain GA, seed by seed: total cost at CI [kg] and
    wall time [s] of `optimize` and `optimize --hybrid`, and the mean window
    fuel [kg] and wall time of `rta` and `rta --hybrid`. Writes
    hybrid_runs.csv and hybrid_experiment.md."""
    from flightopt import simulate as sim
    from flightopt.optimize import ga, rta
    from flightopt.optimize import hybrid_rta as hy

    sc = scenario
    ci, ctx, journal = _setup("hybrid", sc, ci, generations, no_rta, out_dir)
    gen = {"generations": generations} if generations else {}
    rows = []
    with progress("count", runs, description="hybrid experiment") as update:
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
            update(advance=1)
    write_csv(os.path.join(out_dir, "hybrid_runs.csv"), rows)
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
    return HybridResult(ci, rows, md[-1])
