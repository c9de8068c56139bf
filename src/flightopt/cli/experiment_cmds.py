"""``flightopt experiment``: long experiments (many optimisations); tables in markdown and CSV."""

from __future__ import annotations

import click
from rich.table import Table

from flightopt.cli._helpers import SCENARIO_HELP, FiniteFloatRange, Group, console, load, rich_progress


@click.group(cls=Group)
def experiment():
    """Long experiments (many optimisations); tables in markdown and CSV."""


@experiment.command("ga")
@click.option("--scenario", "scenario_name", required=True, help=SCENARIO_HELP)
@click.option("--cis", default="0,10,30,50,100,999", show_default=True, help="Cost indices [kg/min], comma-separated.")
@click.option("--runs", type=click.IntRange(1, 1000), default=10, show_default=True, help="Runs (seeds 1..N) per CI.")
@click.option("--policies", default="ncfp", show_default=True, help="Policies, comma-separated (ncfp,cfp).")
@click.option("--operators", default="tuned", show_default=True,
              help="Operator sets, comma-separated (tuned,published: METHOD.md section 10).")
@click.option("--generations", type=click.IntRange(1, 100_000), default=500, show_default=True, help="GA generations.")
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False), help="Output folder.")
def experiment_ga(scenario_name, cis, runs, policies, operators, generations, out_dir):
    """The thesis' GA experiment: for each CI and policy, RUNS optimisations
    with seeds 1..RUNS; per CI the optimum total costs, their spread
    (max - min, % of min) and the mean wall time. Writes ga_experiment.csv and
    ga_experiment.md. Each finished run is journaled in OUT/runs.jsonl: the
    same command again (e.g. after a kill) reuses them.

    Example: flightopt experiment ga --scenario demo --cis 0,30,999 --runs 10 --out exp/
    """
    from flightopt.workflows.experiments import ga_experiment, parse_cis

    ci_list = parse_cis(cis)
    pols = [p.strip() for p in policies.split(",") if p.strip()]
    sc = load(scenario_name)
    ops = tuple(o.strip() for o in operators.split(",") if o.strip())
    res = ga_experiment(sc, ci_list, runs, tuple(pols), generations, out_dir=out_dir, operators=ops,
                        progress=rich_progress())
    summary, stopped = res.rows, res.stopped
    table = Table(title=f"GA experiment: {sc.name}")
    for col in ("operators", "policy", "CI", "runs (valid)", "best TC kg", "worst TC kg", "spread %", "valid share",
                "mean wall s"):
        table.add_column(col, justify="right")
    for s_ in summary:
        table.add_row(s_["operators"], s_["policy"], f"{s_['ci']:g}", f"{s_['runs']} ({s_['valid_runs']})",
                      f"{s_['best_tc_kg']:,.0f}", f"{s_['worst_tc_kg']:,.0f}", f"{s_['spread_pct']:.3f}",
                      f"{s_['valid_share_initial']:.2f} -> {s_['valid_share_final']:.2f}", f"{s_['mean_wall_s']:.1f}")
    console.print(table)
    console.print(f"wrote {out_dir}/ga_experiment.md, ga_experiment.csv, ga_runs.csv"
                  + (" (interrupted: the runs done so far)" if stopped else ""))


@experiment.command("rta")
@click.option("--scenario", "scenario_name", required=True, help=SCENARIO_HELP)
@click.option("--variants", default="1-7", show_default=True, help="Variants: a range 1-7 or a list 1,3.")
@click.option("--runs", type=click.IntRange(1, 1000), default=10, show_default=True, help="Runs (seeds 1..N) per variant.")
@click.option("--generations", type=click.IntRange(1, 100_000), default=None, help="Generations (default: the variant's).")
@click.option("--operators", type=click.Choice(["tuned", "published"]), default="tuned", show_default=True,
              help="The RTA operators (published: METHOD.md section 10; variant 6's uncorrected initial "
                   "population only differs from variant 1 with the published, uniform draws).")
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False), help="Output folder.")
def experiment_rta(scenario_name, variants, runs, generations, operators, out_dir):
    """The thesis' RTA experiment: for each variant, RUNS runs (seeds 1..RUNS)
    on the scenario's windows around the CI-optimal arrival; per variant the
    generation of the first solution per window, the fuel gap of the final
    plans to the best plan found for the window over all runs (kg and %), the
    generations needed to come within 1 %, 0.1 %, 100 kg and 50 kg of the final
    fuel, and the wall time. Writes rta_experiment.md/.csv and rta_runs.csv.
    Finished runs are journaled in OUT/runs.jsonl and reused by the same
    command again (e.g. after a kill).

    Example: flightopt experiment rta --scenario demo --variants 1,3 --runs 10 --out exp/
    """
    from flightopt.workflows.experiments import parse_variants, rta_experiment

    vlist = parse_variants(variants)
    sc = load(scenario_name)
    res = rta_experiment(sc, vlist, runs, generations, out_dir=out_dir, operators=operators, progress=rich_progress())
    rows, stopped = res.rows, res.stopped
    table = Table(title=f"RTA experiment: {sc.name}, {res.windows} windows")
    for col in ("variant", "runs", "first gen max", "gap max kg", "gap max %", "gap mean kg", "wall s"):
        table.add_column(col, justify="right")
    for r_ in rows:
        table.add_row(str(r_["variant"]), str(r_["runs"]), f"{r_['first_gen_max']:.0f}", f"{r_['gap_kg_max']:.0f}",
                      f"{r_['gap_pct_max']:.3f}", f"{r_['gap_kg_mean']:.1f}", f"{r_['wall_s_mean']:.1f}")
    console.print(table)
    console.print(f"wrote {out_dir}/rta_experiment.md, rta_experiment.csv, rta_runs.csv"
                  + (" (interrupted: the runs done so far)" if stopped else ""))


@experiment.command("reference")
@click.option("--track", "track_file", default=None, type=click.Path(dir_okay=False),
              help="Recorded track (default: the shipped WK24 Flightradar24 track).")
@click.option("--scenario", "scenario_name", default="wk24", show_default=True, help=SCENARIO_HELP)
@click.option("--cis", default="0,10,30,50,100,999", show_default=True, help="Cost indices [kg/min], comma-separated.")
@click.option("--runs", type=click.IntRange(1, 1000), default=10, show_default=True,
              help="Optimiser runs (seeds 1..N) per CI.")
@click.option("--generations", type=click.IntRange(1, 100_000), default=None,
              help="GA generations (default: 300 for the reference, 500 for the optimum).")
@click.option("--operators", type=click.Choice(["tuned", "published"]), default="tuned", show_default=True,
              help="The optimiser's operator set (METHOD.md section 10; the reference plan is always the tuned "
                   "speed-only GA).")
@click.option("--policy", type=click.Choice(["ncfp", "cfp"]), default="ncfp", show_default=True,
              help="The optimiser's envelope policy: ncfp = penalty, cfp = corrected plans.")
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False), help="Output folder.")
def experiment_reference(track_file, scenario_name, cis, runs, generations, operators, policy, out_dir):
    """The thesis' Table 4.6: per CI [kg/min] the best reference plan (best of
    5 speed-only runs) and the best and worst of RUNS optimiser runs, with
    their total-cost reductions [%]. Writes reference_experiment.csv and .md;
    finished runs are journaled in OUT/runs.jsonl and reused by the same
    command again.

    Example: flightopt experiment reference --cis 0,10,30,50,100,999 --runs 10 --out exp/

    Example: flightopt experiment reference --operators published --policy cfp --cis 30 --runs 3 --out exp/
    """
    from flightopt.workflows.experiments import parse_cis
    from flightopt.workflows.reference import reference_experiment

    ci_list = parse_cis(cis)
    rows = reference_experiment(track_file, load(scenario_name), ci_list, runs, generations, out_dir=out_dir,
                                operators=operators, policy=policy, progress=rich_progress())
    t = Table(title="reference experiment")
    for col in ("CI", "reference TC", "best TC", "worst TC", "best red. %", "worst red. %"):
        t.add_column(col, justify="right")
    for r in rows:
        t.add_row(f"{r['ci']:g}", f"{r['reference_tc_kg']:,.0f}", f"{r['best_tc_kg']:,.0f}", f"{r['worst_tc_kg']:,.0f}",
                  f"{r['best_reduction_pct']:.2f}", f"{r['worst_reduction_pct']:.2f}")
    console.print(t)
    console.print(f"wrote {out_dir}/reference_experiment.md, reference_experiment.csv")


def _experiment_options(default_out):
    """The options `experiment gap` and `experiment hybrid` share."""
    return lambda f: _add_options(f, default_out)


def _add_options(f, default_out):
    for opt in reversed([
        click.option("--scenario", "scenario_name", default="demo", show_default=True, help=SCENARIO_HELP),
        click.option("--runs", type=click.IntRange(1, 1000), default=10, show_default=True,
                     help="GA and RTA runs (seeds 1..N)."),
        click.option("--ci", type=FiniteFloatRange(0, 999), default=None,
                     help="Cost index [kg/min] (default: the scenario's)."),
        click.option("--generations", type=click.IntRange(1, 100_000), default=None,
                     help="Generations of both optimisers (default: theirs, 500 and 300)."),
        click.option("--no-rta", is_flag=True, help="Only the total-cost GA runs."),
        click.option("--out", "out_dir", default=default_out, show_default=True, type=click.Path(file_okay=False),
                     help="Output folder.")]):
        f = opt(f)
    return f


@experiment.command("gap")
@_experiment_options("gap-out")
@click.option("--certified", is_flag=True,
              help="Also the default answer (GA + local search) and the certified optimum (route AND profile) of "
                   "the space around it, as `optimize --certify`; the GA's and the default's gap [%] to that lower "
                   "bound (about 20-40 s per run on demo).")
def experiment_gap(scenario_name, runs, ci, generations, no_rta, certified, out_dir):
    """The optimisers' lateral optimality gap: for each GA run (total cost at
    CI) fix its vertical plan and compute the DP-certified optimal route: gap
    = GA total cost - DP total cost [kg, %]; for each RTA run (variant 1, the
    scenario's windows around the GA optimum's arrival) the same per window
    with the minimum-fuel DP route of that window's vertical plan (gap in
    fuel). Writes gap_runs.csv, gap_windows.csv and gap_experiment.md;
    finished runs are journaled in OUT/runs.jsonl and reused by the same
    command again.

    Example: flightopt experiment gap --scenario demo --runs 10

    Example: flightopt experiment gap --scenario demo --runs 5 --no-rta --certified
    """
    from flightopt.workflows.dp_experiments import gap_experiment

    sc = load(scenario_name)
    res = gap_experiment(sc, runs, ci, generations, no_rta, certified, out_dir=out_dir, progress=rich_progress())
    s, w = res.ga_stats(), res.window_stats()
    t = Table(title=f"lateral optimality gap, {sc.name}, CI {res.ci:g}")
    for col in ("optimiser", "runs", "max gap kg", "max gap %", "mean gap kg", "mean gap %", "certified"):
        t.add_column(col, justify="right")
    t.add_row("GA (total cost)", str(s["n"]), f"{s['max_kg']:,.1f}", f"{s['max_pct']:.3f}", f"{s['mean_kg']:,.1f}",
              f"{s['mean_pct']:.3f}", f"{s['certified']}/{s['n']}")
    if w is not None:
        t.add_row("RTA (per window, fuel)", str(w["n"]), f"{w['max_kg']:,.1f}", f"{w['max_pct']:.3f}",
                  f"{w['mean_kg']:,.1f}", f"{w['mean_pct']:.3f}", f"{w['certified']}/{w['total']}")
    console.print(t)
    c = res.certified_stats()
    if c is not None:
        console.print(f"against the certified optimum of the space around the default answer ({c['n']}/{c['total']} "
                      f"runs certified): GA gap max {c['ga_max_pct']:.3f} %, default gap max "
                      f"{c['default_max_pct']:.3f} %")
    elif certified:
        console.print("no run certified (see gap_experiment.md)")
    console.print(f"wrote {out_dir}/gap_experiment.md, gap_runs.csv" + (", gap_windows.csv" if w is not None else ""))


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
    from flightopt.workflows.dp_experiments import hybrid_experiment

    sc = load(scenario_name)
    res = hybrid_experiment(sc, runs, ci, generations, no_rta, out_dir=out_dir, progress=rich_progress())
    t = Table(title=f"GA + DP vs GA, {sc.name}, CI {res.ci:g}")
    for col in ("seed", "GA TC", "GA s", "hybrid TC", "hybrid s", "hybrid - GA"):
        t.add_column(col, justify="right")
    for r in res.rows:
        t.add_row(str(r["seed"]), f"{r['ga_tc_kg']:,.1f}", f"{r['ga_wall_s']:.1f}", f"{r['hybrid_tc_kg']:,.1f}",
                  f"{r['hybrid_wall_s']:.1f}", f"{r['delta_kg']:,.1f}")
    console.print(t)
    console.print(res.verdict)
    console.print(f"wrote {out_dir}/hybrid_experiment.md, hybrid_runs.csv")
