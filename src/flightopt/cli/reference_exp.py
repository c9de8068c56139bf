"""``flightopt experiment reference``: the thesis' Table 4.6 on a recorded track."""

from __future__ import annotations

import click
from rich.table import Table

from flightopt.cli import SCENARIO_HELP, console, experiment


@experiment.command("reference")
@click.option("--track", "track_file", default=None, type=click.Path(dir_okay=False),
              help="Recorded track (default: the shipped WK24 Flightradar24 track).")
@click.option("--scenario", "scenario_name", default="wk24", show_default=True, help=SCENARIO_HELP)
@click.option("--cis", default="0,10,30,50,100,999", show_default=True, help="Cost indices [kg/min], comma-separated.")
@click.option("--runs", type=click.IntRange(1, 1000), default=10, show_default=True,
              help="Optimiser runs (seeds 1..N) per CI.")
@click.option("--generations", type=click.IntRange(1, 100_000), default=None,
              help="GA generations (default: 300 for the reference, 500 for the optimum).")
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False), help="Output folder.")
def experiment_reference(track_file, scenario_name, cis, runs, generations, out_dir):
    """The thesis' Table 4.6: per CI [kg/min] the best reference plan (best of
    5 speed-only runs) and the best and worst of RUNS optimiser runs, with
    their total-cost reductions [%]. Writes reference_experiment.csv and .md;
    finished runs are journaled in OUT/runs.jsonl and reused by the same
    command again.

    Example: flightopt experiment reference --cis 0,10,30,50,100,999 --runs 10 --out exp/
    """
    import csv as _csv
    import os
    from importlib import resources

    from rich.progress import Progress

    from flightopt import checkpoint as ckpt
    from flightopt import tracks
    from flightopt.errors import ScenarioError
    from flightopt.optimize import reference as R
    from flightopt.scenario import load_scenario

    try:
        ci_list = [float(x) for x in cis.split(",") if x.strip()]
    except ValueError:
        raise ScenarioError(f"--cis {cis!r}: need numbers like 0,30,999") from None
    track_file = track_file or str(resources.files("flightopt") / "data" / "fr24_wk24_lszh_mmun_20240406.json")
    tr = tracks.clean(tracks.read(track_file))
    i0, i1 = tracks.cut_points(tr)
    route = tracks.reference_route(tr, i0, i1)
    sc, _ = R.track_scenario(tr, i0, i1, load_scenario(scenario_name))
    os.makedirs(out_dir, exist_ok=True)
    journal = ckpt.Journal(out_dir, ckpt.fingerprint(kind="experiment reference", track=os.path.basename(track_file),
                                                     scenario=sc.model_dump(mode="json"), generations=generations))
    rows = []
    with Progress(console=console) as bar:
        task = bar.add_task("experiment", total=len(ci_list) * (1 + runs))
        for ci in ci_list:
            rec = journal.get(f"ref|{ci:g}")
            if rec is None:
                ref = R.reference_plan(sc, route, ci, seed=1, generations=generations)
                rec = {"total_cost_kg": ref.result.total_cost_kg}
                journal.add(f"ref|{ci:g}", rec)
            ref_tc = rec["total_cost_kg"]
            bar.advance(task)
            tcs = []
            for seed in range(1, runs + 1):
                o = journal.get(f"opt|{ci:g}|{seed}")
                if o is None:
                    _, res, opt = R.optimum(sc, ci, seed=seed, generations=generations)
                    o = {"total_cost_kg": opt.total_cost_kg}
                    journal.add(f"opt|{ci:g}|{seed}", o)
                tcs.append(o["total_cost_kg"])
                bar.advance(task)
            rows.append({"ci": ci, "reference_tc_kg": round(ref_tc, 1), "best_tc_kg": round(min(tcs), 1),
                         "worst_tc_kg": round(max(tcs), 1),
                         "best_reduction_pct": round(R.reduction_pct(ref_tc, min(tcs)), 3),
                         "worst_reduction_pct": round(R.reduction_pct(ref_tc, max(tcs)), 3), "runs": runs})
    with open(os.path.join(out_dir, "reference_experiment.csv"), "w", newline="") as fh:
        w = _csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    md = [f"# Reference experiment: {os.path.basename(track_file)}, scenario {scenario_name}", "",
          "| CI | reference TC (kg) | best optimum TC (kg) | worst optimum TC (kg) | best reduction % | "
          "worst reduction % |", "| ---: | ---: | ---: | ---: | ---: | ---: |"]
    md += [f"| {r['ci']:g} | {r['reference_tc_kg']:,.0f} | {r['best_tc_kg']:,.0f} | {r['worst_tc_kg']:,.0f} | "
           f"{r['best_reduction_pct']:.2f} | {r['worst_reduction_pct']:.2f} |" for r in rows]
    with open(os.path.join(out_dir, "reference_experiment.md"), "w") as fh:
        fh.write("\n".join(md) + "\n")
    t = Table(title="reference experiment")
    for col in ("CI", "reference TC", "best TC", "worst TC", "best red. %", "worst red. %"):
        t.add_column(col, justify="right")
    for r in rows:
        t.add_row(f"{r['ci']:g}", f"{r['reference_tc_kg']:,.0f}", f"{r['best_tc_kg']:,.0f}", f"{r['worst_tc_kg']:,.0f}",
                  f"{r['best_reduction_pct']:.2f}", f"{r['worst_reduction_pct']:.2f}")
    console.print(t)
    console.print(f"wrote {out_dir}/reference_experiment.md, reference_experiment.csv")
