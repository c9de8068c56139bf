"""``flightopt bench``: benchmarks, each ending with a line ``RESULT key=value ...``."""

from __future__ import annotations

import click
from rich.table import Table

from flightopt.cli._helpers import SCENARIO_HELP, Group, backend_options, console, result_line, rich_progress


@click.group(cls=Group)
def bench():
    """Benchmarks; each ends with a line `RESULT key=value ...`."""


@bench.command("weather")
@click.option("--file", "files", multiple=True, type=click.Path(), help="Forecast file(s); default: embedded GFS.")
@click.option("--points", default=1_000_000, show_default=True, type=click.IntRange(1, 50_000_000),
              help="Number of random points.")
@click.option("--seed", default=0, show_default=True, type=int, help="Random seed for the points.")
def bench_weather(files, points, seed):
    """Time 4D interpolation of random points inside the forecast, vectorised
    (numpy) and compiled scalar (numba, one call per point, one core).

    Example: flightopt bench weather --points 1000000
    """
    from flightopt.bench import bench_weather as run

    d = run(list(files) or None, points=points, seed=seed)
    console.print(f"grid {d['grid_shape']} (var, time, level, lat, lon); {d['points']:,} points")
    console.print(f"vectorised     : {d['interp_points_per_s']:,.0f} points/s")
    console.print(f"compiled scalar: {d['scalar_points_per_s']:,.0f} points/s")
    console.print(f"max |scalar - vectorised| = {d['max_abs_diff']:.2e}")
    result_line(d, ["interp_points_per_s", "scalar_points_per_s"])


@bench.command("adm")
@click.option("--scenario", "scenario_name", default="tsc601", show_default=True, help=SCENARIO_HELP)
@click.option("--lookups", default=1_000_000, show_default=True, type=click.IntRange(1000, 50_000_000),
              help="Random node-time lookups for the speed ratio.")
@click.option("--seed", default=0, show_default=True, type=int, help="Random seed for the lookup points.")
def bench_adm(scenario_name, lookups, seed):
    """The thesis' ADM experiment: on a generated 5-step forecast (12-24 UTC,
    3-hourly, 0.6 deg, 300/350 hPa) and the four tsc601 grids, compare the ADM
    with 4D interpolation: build time (direct formulas vs via 4D), memory,
    max |ADM - 4D| (K, m/s) and lookup speed (compiled scalar, one core).

    Example: flightopt bench adm --scenario tsc601
    """
    from flightopt.bench import bench_adm as run

    d = run(scenario_name, lookups=lookups, seed=seed)
    console.print(f"cruise {d['alt_ft']:.0f} ft = {d['pressure_hpa']:.2f} hPa; {d['intervals']} forecast intervals; "
                  f"{d['check_times']} check times per node")
    table = Table(title="ADM vs 4D interpolation")
    for col in ("grid", "nodes", "direct ms", "4D ms", "x", "kB", "max|diff|", "ADM ns", "4D ns", "x"):
        table.add_column(col, justify="right")
    for r in d["rows"]:
        table.add_row(f"{r['max_dev_nm']:g}/{r['lateral_step_nm']:g}/{r['max_lateral_steps']}", str(r["nodes"]),
                      f"{r['build_direct_ms']:.2f}", f"{r['build_4d_ms']:.2f}", f"{r['build_speedup']:.2f}",
                      f"{r['bytes'] / 1e3:.0f}", f"{r['max_abs_diff']:.1e}", f"{r['lookup_adm_ns']:.1f}",
                      f"{r['lookup_4d_ns']:.1f}", f"{r['lookup_speedup']:.1f}")
    console.print(table)
    console.print("grid = (max deviation NM, lateral step NM, max lateral steps); build: ADM construction by the "
                  "direct formulas vs via 4D interpolation; lookup: compiled scalar, per point")
    result_line(d, ["grids", "nodes", "max_abs_diff", "lookup_speedup", "build_speedup", "lookup_speedup_min"])


@bench.command("aircraft")
@click.option("--type", "type_", default="B77W", show_default=True, help="ICAO aircraft type.")
@backend_options
@click.option("--points", default=1_000_000, show_default=True, type=click.IntRange(1000, 50_000_000),
              help="Random (mass, altitude, Mach, temperature) points.")
@click.option("--seed", default=0, show_default=True, type=int, help="Random seed.")
def bench_aircraft(type_, backend, bada_path, bada_version, points, seed):
    """Level-flight fuel flow for random points, numpy (vectorised) and
    compiled (numba, one core).

    Example: flightopt bench aircraft --backend ps
    """
    from flightopt.bench import bench_aircraft as run

    d = run(type_, backend, points=points, seed=seed, path=bada_path, bada_version=bada_version)
    console.print(f"{d['type']} {d['backend']} ({d['backend_version']}), {d['points']:,} points")
    console.print(f"numpy    : {d['points_per_s']:,.0f} points/s")
    console.print(f"compiled : {d['compiled_points_per_s']:,.0f} points/s")
    console.print(f"max relative difference compiled vs numpy: {d['max_rel_diff']:.1e}")
    result_line(d, ["points_per_s", "compiled_points_per_s"])


@bench.command("simulate")
@click.option("--scenario", "scenario_name", default="demo", show_default=True, help=SCENARIO_HELP)
@click.option("--plans", default=10_000, show_default=True, type=click.IntRange(10, 1_000_000),
              help="Random template plans drawn inside the envelope.")
@click.option("--seed", default=0, show_default=True, type=int, help="Random seed for the plans.")
@click.option("--draw", type=click.Choice(["envelope", "uniform"]), default="envelope", show_default=True,
              help="envelope: plans drawn inside the envelope (the tuned operators); uniform: as published "
                   "(later sections' levels and Machs uniform over the scenario's ranges, no envelope filter).")
@click.option("--policy", type=click.Choice(["ncfp", "cfp"]), default="ncfp", show_default=True,
              help="ncfp: an invalid plan stays invalid (with its reason); cfp: the simulator corrects it.")
def bench_simulate(scenario_name, plans, seed, draw, policy):
    """Simulate random template plans in one compiled batch (one core, then all
    of numba's threads, results checked identical; after warm-up); also times
    the pure-Python reference path and the 4D-only path, and reports the valid
    share and why the others are invalid.

    Example: flightopt bench simulate --scenario demo

    Example: flightopt bench simulate --draw uniform --policy cfp --plans 2000
    """
    from flightopt.bench import bench_simulate as run

    d = run(scenario_name, plans=plans, seed=seed, draw=draw, policy=policy)
    console.print(f"{d['scenario']}, {d['backend']}: {d['plans']:,} plans ({d['draw']} draws, {d['policy']}), "
                  f"{d['valid_share']:.1%} valid")
    for why, n in d["invalid_reasons"].items():
        console.print(f"  invalid: {why}: {n:,}")
    console.print(f"compiled : {d['us_per_plan']:.1f} us/plan ({d['plans_per_s']:,.0f} plans/s)")
    console.print(f"reference: {d['reference_us_per_plan']:,.0f} us/plan (pure Python)")
    console.print(f"4D-only weather path / ADM path time: {d['adm_speedup']:.2f}")
    console.print(f"{d['threads']} threads: {d['plans_per_s_all_cores']:,.0f} plans/s ({d['speedup_all_cores']:.2f}x), "
                  f"results {'identical to' if d['same_as_one_core'] else 'DIFFERENT from'} one core")
    result_line(d, ["plans_per_s", "valid_share", "us_per_plan", "reference_us_per_plan", "adm_speedup", "threads",
                    "plans_per_s_all_cores", "speedup_all_cores", "same_as_one_core"])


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
    from flightopt.bench import bench_dp as run

    d = run(scenario_name, plans=plans, seed=seed)
    console.print(f"{d['scenario']}: {plans} vertical plans, {d['valid']} with valid routes; grid "
                  f"{d['n_seg']} segments x +-{d['side']} lateral nodes, Nw {d['nw']}")
    console.print(f"DP total cost: {d['dp_s_mean']:.3f} s mean, {d['dp_s_max']:.3f} s max per vertical plan; "
                  f"{d['labels_mean']:,.0f} labels")
    if "windows_s" in d:
        console.print(f"DP windows ({d['windows']} x {d['window_s']:g} s): {d['windows_s']:.2f} s")
    keys = ["dp_s_mean", "dp_s_max", "certified_share", "valid_share", "labels_mean", "windows_s"]
    result_line(d, [k for k in keys if k in d])


@bench.command("batch")
@click.option("--flights", type=click.IntRange(2, 10_000), default=24, show_default=True,
              help="Synthetic short flights (A320, Europe, embedded forecast).")
@click.option("--generations", type=click.IntRange(1, 100_000), default=200, show_default=True,
              help="GA generations per flight.")
def bench_batch(flights, generations):
    """Flights planned per minute with 1 and with 2 Dask workers (LocalCluster)
    and the scaling ratio; ends with `RESULT flights_per_min_1=...
    flights_per_min_2=... scaling=...`.

    Example: flightopt bench batch --flights 24
    """
    from flightopt.bench import bench_batch as run

    d = run(flights, generations, report=console.print)
    console.print(f"RESULT flights_per_min_1={d['flights_per_min_1']:.2f} flights_per_min_2={d['flights_per_min_2']:.2f} "
                  f"scaling={d['scaling']:.3f}")


@bench.command("ga")
@click.option("--scenario", "scenario_name", default="demo", show_default=True, help=SCENARIO_HELP)
@click.option("--seed", default=1, show_default=True, type=int, help="Random seed of the GA.")
@click.option("--repeats", default=3, show_default=True, type=click.IntRange(1, 20), help="Timed runs (best kept).")
def bench_ga(scenario_name, seed, repeats):
    """Time one total-cost GA (population 30 x 500 generations, the scenario's
    CI, one core, after a warm-up): wall time [s], plans simulated and the
    share of the time spent in the simulation (the rest: the operators).

    Example: flightopt bench ga --scenario demo
    """
    from flightopt.bench import bench_ga as run

    d = run(scenario_name, seed=seed, repeats=repeats)
    console.print(f"{d['scenario']}: GA 30 x 500 in {d['ga_s']:.3f} s, {d['plans']:,} plans, "
                  f"{d['sim_share']:.0%} of it simulating; best total cost {d['best_cost_kg']:,.1f} kg")
    result_line(d, ["ga_s", "plans", "sim_share"])


@bench.command("rta")
@click.option("--scenario", "scenario_name", default="demo", show_default=True, help=SCENARIO_HELP)
@click.option("--seed", default=1, show_default=True, type=int, help="Random seed of the runs.")
@click.option("--repeats", default=3, show_default=True, type=click.IntRange(1, 20), help="Timed runs (best kept).")
def bench_rta(scenario_name, seed, repeats):
    """Time one RTA-window optimisation (the scenario's windows, 31 x 20 s on
    demo, around its CI-optimal arrival; variant 1: population 62 x 300
    generations; one core, after a warm-up): wall time [s], plans simulated,
    share of the time spent simulating.

    Example: flightopt bench rta --scenario demo
    """
    from flightopt.bench import bench_rta as run

    d = run(scenario_name, seed=seed, repeats=repeats)
    console.print(f"{d['scenario']}: {d['windows']} windows, {d['filled']} filled in {d['rta_s']:.3f} s, "
                  f"{d['plans']:,} plans, {d['sim_share']:.0%} of it simulating")
    result_line(d, ["rta_s", "plans", "sim_share"])



@bench.command("kill")
@click.option("--command", "command", type=click.Choice(["optimize", "rta"]), default="optimize", show_default=True,
              help="The command to kill (on demo; rta with 11 windows).")
@click.option("--kills", default=10, show_default=True, type=click.IntRange(1, 200), help="Random kill moments.")
@click.option("--seed", default=1, show_default=True, type=int, help="Seed of the runs and of the kill moments.")
@click.option("--generations", default=150, show_default=True, type=click.IntRange(10, 10_000),
              help="Generations of the killed runs.")
@click.option("--with", "extra", multiple=True, type=click.Choice(["--certify", "--polish", "--hybrid"]),
              help="Run the command with this option too (repeatable): kills then land in its phase as well "
                   "(--polish is rta's).")
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False), help="Scratch folder for the runs.")
def bench_kill(command, kills, seed, generations, extra, out_dir):
    """Kill anywhere: SIGKILL the command at KILLS moments drawn uniformly over
    an uninterrupted run's wall time, continue each (--resume when run.json
    exists, else the same command again) and compare its outputs with the
    uninterrupted run's, byte for byte (summary.json without wall times).

    Example: flightopt bench kill --command rta --kills 10 --out /tmp/kill

    Example: flightopt bench kill --command optimize --with --certify --kills 3 --out /tmp/kill
    """
    from flightopt.killtest import kill_anywhere

    with rich_progress()("count", kills, description=f"kill {command}") as update:
        d = kill_anywhere(command, kills, seed, generations, out_root=out_dir,
                          progress=lambda k: update(completed=k), extra=tuple(extra))
    for r in d["runs"]:
        console.print(f"kill {r['kill']}: after {r['delay_s']:.2f} s, {r['continued']}, "
                      f"{'identical' if r['identical'] else 'DIFFERENT'}")
    result_line(d, ["kills", "identical", "resumed", "started_again", "finished_before_kill", "full_wall_s"])
