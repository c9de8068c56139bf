"""The thesis' optimiser experiments: many GA runs per CI and policy, many
RTA runs per variant; statistics tables in markdown and CSV. Finished runs
are journaled (OUT/runs.jsonl) so the same call again reuses them."""

from __future__ import annotations

import os
from dataclasses import dataclass
from types import SimpleNamespace
from typing import TYPE_CHECKING

import numpy as np

from flightopt.errors import ScenarioError
from flightopt.workflows.common import ProgressFactory, no_progress, write_csv

if TYPE_CHECKING:
    from flightopt.scenario import Scenario


def parse_cis(cis: str) -> list[float]:
    """'0,30,999' -> [0.0, 30.0, 999.0]."""
    try:
        return [float(x) for x in cis.split(",") if x.strip()]
    except ValueError:
        raise ScenarioError(f"--cis {cis!r}: need comma-separated numbers in 0..999") from None


def parse_variants(variants: str) -> list[int]:
    """'1-7' or '1,3' -> the variant numbers (each in 1..7)."""
    from flightopt.optimize import rta

    try:
        if "-" in variants:
            a, b = variants.split("-")
            vlist = list(range(int(a), int(b) + 1))
        else:
            vlist = [int(x) for x in variants.split(",") if x.strip()]
    except ValueError:
        raise ScenarioError(f"--variants {variants!r}: need a range like 1-7 or a list like 1,3") from None
    for v in vlist:
        if v not in rta.VARIANTS:
            raise ScenarioError(f"--variants: {v} is not one of 1..7")
    return vlist


@dataclass(frozen=True)
class ExperimentResult:
    """The statistics rows (one per CI/policy or variant), the per-run rows
    and whether Ctrl-C stopped the experiment early."""

    rows: list
    runs: list
    stopped: bool


def ga_experiment(scenario: Scenario, cis: list[float], runs: int = 10, policies: tuple = ("ncfp",),
                  generations: int = 500, *, out_dir: str, operators: tuple = ("tuned",),
                  progress: ProgressFactory = no_progress) -> ExperimentResult:
    """For each operator set, policy and CI, ``runs`` GA optimisations with
    seeds 1..runs (the GA alone: no local search); per case the best/worst/mean
    total cost, its spread [%], the valid share of the initial and of the final
    population, the first generation whose best member is valid and the mean
    wall time (the analogue of the thesis' Tables 4.1-4.4). Writes
    ga_runs.csv, ga_experiment.csv and ga_experiment.md."""
    from flightopt.optimize import published

    for o in operators:
        published.check(o)
    from flightopt import checkpoint as ckpt
    from flightopt import simulate as sim
    from flightopt.optimize import ga

    for p in policies:
        if p not in ("ncfp", "cfp"):
            raise ScenarioError(f"--policies: {p!r} is not one of ncfp, cfp")
    sc = scenario
    os.makedirs(out_dir, exist_ok=True)
    journal = ckpt.Journal(out_dir, ckpt.fingerprint(kind="experiment ga", scenario=sc.model_dump(mode="json"),
                                                     generations=generations))
    rows = []
    stopped = False
    cases = [(o, pol) for o in operators for pol in policies]
    with progress("count", len(cis) * len(cases) * runs, description="experiment") as update:
        for ops, pol in cases:
            ctx = None
            for ci in cis:
                for seed in range(1, runs + 1):
                    key = f"{pol}|{ci:g}|{seed}" if ops == "tuned" else f"{ops}|{pol}|{ci:g}|{seed}"
                    row = journal.get(key)
                    if row is None or "valid_share_initial" not in row:
                        ctx = ctx or sim.context(sc, policy=pol)
                        r = ga.run(ctx, ci, ga.GASettings(generations=generations, policy=pol, operators=ops),
                                   seed=seed)
                        h = np.array(r.history, dtype=float).reshape(-1, 4)
                        ok = np.flatnonzero(h[:, 1] < ga.Problem(ctx, ci, ga.GASettings()).penalty)
                        row = {"operators": ops, "policy": pol, "ci": ci, "seed": seed, "total_cost_kg": r.best_cost,
                               "valid": r.best_valid, "wall_s": r.wall_s, "route": r.plan().route_string(ctx.grid),
                               "valid_share_initial": float(h[0, 3]) if h.size else float("nan"),
                               "valid_share_final": float(h[-1, 3]) if h.size else float("nan"),
                               "first_valid_generation": int(h[ok[0], 0]) if ok.size else -1,
                               "interrupted": r.interrupted}
                        if not r.interrupted:
                            journal.add(key, row)
                    rows.append(row)
                    update(advance=1)
                    if row["interrupted"]:       # Ctrl-C: keep what is done, write the tables, stop
                        stopped = True
                        break
                if stopped:
                    break
            if stopped:
                break
    write_csv(os.path.join(out_dir, "ga_runs.csv"), rows)
    summary = []
    for ops, pol in cases:
        for ci in cis:
            mine = [r for r in rows if r.get("operators", "tuned") == ops and r["policy"] == pol and r["ci"] == ci]
            if not mine:
                continue
            valid = [r for r in mine if r["valid"]]
            tc = np.array([r["total_cost_kg"] for r in valid]) if valid else np.array([np.nan])
            summary.append({"operators": ops, "policy": pol, "ci": ci, "runs": len(mine), "valid_runs": len(valid),
                            "best_tc_kg": tc.min(), "worst_tc_kg": tc.max(), "mean_tc_kg": tc.mean(),
                            "spread_pct": (tc.max() - tc.min()) / tc.min() * 100.0,
                            "valid_share_initial": float(np.mean([r["valid_share_initial"] for r in mine])),
                            "valid_share_final": float(np.mean([r["valid_share_final"] for r in mine])),
                            "first_valid_generation_max": max(r["first_valid_generation"] for r in mine),
                            "mean_wall_s": float(np.mean([r["wall_s"] for r in mine]))})
    write_csv(os.path.join(out_dir, "ga_experiment.csv"), summary)
    md = ["| operators | policy | CI | runs (valid) | best TC (kg) | worst TC (kg) | spread (%) | valid share: "
          "initial / final | first valid generation (worst run) | mean wall (s) |",
          "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for s_ in summary:
        md.append(f"| {s_['operators']} | {s_['policy']} | {s_['ci']:g} | {s_['runs']} ({s_['valid_runs']}) | "
                  f"{s_['best_tc_kg']:,.0f} | {s_['worst_tc_kg']:,.0f} | {s_['spread_pct']:.3f} | "
                  f"{s_['valid_share_initial']:.2f} / {s_['valid_share_final']:.2f} | "
                  f"{s_['first_valid_generation_max']} | {s_['mean_wall_s']:.1f} |")
    with open(os.path.join(out_dir, "ga_experiment.md"), "w") as fh:
        fh.write("\n".join(md) + "\n")
    return ExperimentResult(summary, rows, stopped)


def _mean_pos(a) -> float:
    a = np.asarray(a, dtype=float)
    a = a[a > 0]
    return float(a.mean()) if a.size else float("nan")


def _run_rta_variants(sc, ctx, W, ft0, reach, vlist, runs, generations, journal, update, operators="tuned"):
    """{variant: [run results]} and whether Ctrl-C stopped it."""
    from flightopt.optimize import rta

    results = {}
    for v in vlist:
        st = rta.RTASettings.variant(v, operators=operators, **({"generations": generations} if generations else {}))
        results[v] = []
        for seed in range(1, runs + 1):
            key = f"{v}|{seed}"
            rec = journal.get(key)
            if rec is None:
                r = rta.run(ctx, W, ft0, st, seed=seed, reach=reach)
                if not r.interrupted:
                    journal.add(key, {"ts_fuel": r.ts_fuel.tolist(), "first_found": r.first_found.tolist(),
                                      "history": np.array(r.history).tolist(), "wall_s": r.wall_s})
            else:                     # a finished run of an earlier, killed invocation
                tf = np.array([np.inf if x is None else x for x in rec["ts_fuel"]], dtype=float)
                r = SimpleNamespace(ts_fuel=tf, filled=np.isfinite(tf), first_found=np.array(rec["first_found"]),
                                    history=[np.array(h, dtype=float) for h in rec["history"]],
                                    wall_s=rec["wall_s"], interrupted=False)
            results[v].append(r)
            update(advance=1)
            if r.interrupted:
                return results, True
    return results, False


def _variant_stats(v, rs, best, W, run_rows):
    gaps, firsts, walls, g1, g01, g100, g50 = [], [], [], [], [], [], []
    for seed, r in enumerate(rs, start=1):
        with np.errstate(invalid="ignore"):
            gap = r.ts_fuel - best
        gaps.append(gap)
        firsts.append(r.first_found)
        walls.append(r.wall_s)
        h = np.array(r.history) if r.history else np.full((1, W.n), np.inf)
        final = r.ts_fuel
        for thr, acc in ((lambda f: 0.01 * f, g1), (lambda f: 0.001 * f, g01), (lambda f: 100.0, g100),
                         (lambda f: 50.0, g50)):
            with np.errstate(invalid="ignore"):
                ok = (h <= (final + thr(final))[None, :]) & np.isfinite(final)[None, :]
            acc.append(np.where(ok.any(axis=0), np.argmax(ok, axis=0) + 1, -1))
        ff = np.asarray(r.first_found)
        all_filled = int(ff.max()) if ff.size and (ff >= 0).all() else -1      # every window holds a plan
        run_rows.append({"variant": v, "seed": seed, "filled": int(r.filled.sum()),
                         "first_all_filled_generation": all_filled, "wall_s": round(r.wall_s, 3),
                         "max_gap_kg": float(np.nanmax(np.where(np.isfinite(gap), gap, np.nan))),
                         "mean_fuel_kg": float(np.mean(r.ts_fuel[r.filled]))})
    gaps = np.array(gaps)
    with np.errstate(invalid="ignore"):
        gpct = gaps / best * 100.0
    finite = np.isfinite(gaps)
    if finite.any():
        g, gp = gaps[finite], gpct[finite]
    else:                               # no window ever filled: no gap to speak of (NaN, not 0)
        g = gp = np.array([np.nan])
    fr = np.array(firsts, dtype=float)
    fr[fr < 0] = np.nan
    stat = lambda a: (float(np.nanmin(a)), float(np.nanmax(a)), float(np.nanmean(a)))  # noqa: E731
    aff = [row["first_all_filled_generation"] for row in run_rows if row["variant"] == v]
    return {"variant": v, "runs": len(rs), "filled_min": int(min(r.filled.sum() for r in rs)),
            "first_all_filled_generation": -1 if -1 in aff else max(aff),
            "first_gen_min": stat(fr)[0], "first_gen_max": stat(fr)[1], "first_gen_mean": stat(fr)[2],
            "gap_kg_min": float(g.min()), "gap_kg_max": float(g.max()), "gap_kg_mean": float(g.mean()),
            "gap_pct_max": float(gp.max()), "gap_pct_mean": float(gp.mean()),
            "gen_1pct_mean": _mean_pos(g1), "gen_0p1pct_mean": _mean_pos(g01),
            "gen_100kg_mean": _mean_pos(g100), "gen_50kg_mean": _mean_pos(g50),
            "wall_s_mean": float(np.mean(walls))}


@dataclass(frozen=True)
class RTAExperimentResult(ExperimentResult):
    windows: int = 0


def rta_experiment(scenario: Scenario, variants: list[int], runs: int = 10, generations: int | None = None, *,
                   out_dir: str, operators: str = "tuned",
                   progress: ProgressFactory = no_progress) -> RTAExperimentResult:
    """For each variant, ``runs`` RTA runs (seeds 1..runs) on the scenario's
    windows around the CI-optimal arrival; per variant the generation of the
    first solution per window, the fuel gap to the best plan of the window
    over all runs of all variants [kg, %], the first generation at which every
    window holds a plan (the worst run), the generations to come within 1 %, 0.1 %, 100 kg
    and 50 kg of the final fuel, and the wall time. Writes rta_runs.csv,
    rta_experiment.csv and rta_experiment.md."""
    from flightopt import checkpoint as ckpt
    from flightopt import simulate as sim
    from flightopt.optimize import ga, rta

    sc = scenario
    ctx = sim.context(sc)
    ft0 = sim.simulate(ga.run(ctx, sc.cost.ci, seed=1).plan(), ctx).time_s
    W = rta.Windows.contiguous(ft0, sc.rta.windows, sc.rta.window_s)
    reach = rta.reachable_range(ctx, 1)
    os.makedirs(out_dir, exist_ok=True)
    journal = ckpt.Journal(out_dir, ckpt.fingerprint(kind="experiment rta", scenario=sc.model_dump(mode="json"),
                                                     generations=generations, ft0=ft0, reach=list(reach),
                                                     **({"operators": operators} if operators != "tuned" else {})))
    with progress("count", len(variants) * runs, description="experiment") as update:
        results, stopped = _run_rta_variants(sc, ctx, W, ft0, reach, variants, runs, generations, journal, update,
                                             operators)
    allf = np.array([r.ts_fuel for rs in results.values() for r in rs])
    best = np.min(allf, axis=0)
    run_rows: list = []
    rows = [_variant_stats(v, rs, best, W, run_rows) for v, rs in results.items()]
    write_csv(os.path.join(out_dir, "rta_runs.csv"), run_rows)
    write_csv(os.path.join(out_dir, "rta_experiment.csv"), rows)
    md = ["| variant | runs | min filled | every window filled by gen (worst run) | first solution gen "
          "(min/max/mean) | gap to best kg (min/max/mean) | gap max % | gen to 1 % / 0.1 % / +100 kg / +50 kg | wall s |",
          "| ---: | ---: | ---: | ---: | --- | --- | ---: | --- | ---: |"]
    for r_ in rows:
        md.append(f"| {r_['variant']} | {r_['runs']} | {r_['filled_min']} | {r_['first_all_filled_generation']} | "
                  f"{r_['first_gen_min']:.0f} / "
                  f"{r_['first_gen_max']:.0f} / {r_['first_gen_mean']:.1f} | {r_['gap_kg_min']:.0f} / "
                  f"{r_['gap_kg_max']:.0f} / {r_['gap_kg_mean']:.1f} | {r_['gap_pct_max']:.3f} | "
                  f"{r_['gen_1pct_mean']:.0f} / {r_['gen_0p1pct_mean']:.0f} / {r_['gen_100kg_mean']:.0f} / "
                  f"{r_['gen_50kg_mean']:.0f} | {r_['wall_s_mean']:.1f} |")
    with open(os.path.join(out_dir, "rta_experiment.md"), "w") as fh:
        fh.write("\n".join(md) + "\n")
    return RTAExperimentResult(rows, run_rows, stopped, W.n)
