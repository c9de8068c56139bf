"""``flightopt plan`` and ``flightopt simulate``: single flight plans."""

from __future__ import annotations

import click
from rich.table import Table

from flightopt.cli._helpers import (
    FINITE,
    NO_PLOTS_OPTION,
    SCENARIO_HELP,
    FiniteFloatRange,
    Group,
    constraint_options,
    console,
    load,
    member_option,
    scenario_named,
)
from flightopt.units import hours_minutes


@click.group(cls=Group)
def plan():
    """Make flight plans (JSON files for `flightopt simulate`)."""


@plan.command("ort")
@click.option("--scenario", "scenario_name", required=True, help=SCENARIO_HELP)
@click.option("--alt-ft", type=FINITE, required=True, help="Cruise altitude [ft], a multiple of 1,000.")
@click.option("--mach", type=FINITE, required=True, help="Cruise Mach (also the climb and descent Mach).")
@click.option("--climb-cas-kt", type=int, default=300, show_default=True, help="Climb CAS [kt].")
@click.option("--descent-cas-kt", type=int, default=290, show_default=True, help="Descent CAS [kt].")
@click.option("--out", type=click.Path(dir_okay=False, writable=True), default="plan.json", show_default=True,
              help="Plan file to write.")
def plan_ort(scenario_name, alt_ft, mach, climb_cas_kt, descent_cas_kt, out):
    """The great-circle plan at one level and Mach (a baseline), validated
    against the scenario's template.

    Example: flightopt plan ort --scenario demo --alt-ft 35000 --mach 0.84 --out plan.json
    """
    from flightopt.workflows.simulate import orthodrome

    sc = load(scenario_name, check_weather=False)
    p = orthodrome(sc, alt_ft, mach, climb_cas_kt=climb_cas_kt, descent_cas_kt=descent_cas_kt)
    with open(out, "w") as fh:
        fh.write(p.to_json())
    g = sc.grid_model()
    console.print(f"wrote {out}: {p.route_string(g)} at {alt_ft:.0f} ft, M{mach:.3f}")


@click.command("simulate")
@click.option("--scenario", "scenario_name", required=True, help=SCENARIO_HELP)
@click.option("--plan", "plan_path", required=True, type=click.Path(dir_okay=False), help="Plan JSON file.")
@click.option("--policy", type=click.Choice(["ncfp", "cfp"]), default="ncfp", show_default=True,
              help="Envelope violations: ncfp = invalid plan; cfp = corrected plan.")
@click.option("--ci", type=FiniteFloatRange(0, 999), default=None, help="Cost index [kg/min] (default: the scenario's).")
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False), help="Output folder.")
@click.option("--force", is_flag=True, help="Replace the flightopt outputs of an earlier run in OUT (a folder "
              "holding files is refused otherwise).")
@constraint_options
@member_option
@NO_PLOTS_OPTION
def simulate_cmd(scenario_name, plan_path, policy, ci, out_dir, force, airspace_file, via, member, no_plots):
    """Fly one plan in the scenario's weather and write summary.json (fuel kg,
    time s, total cost kg, validity, TOC/EOC/TOD), trajectory.csv (one row per
    integration point: time, distance NM, lat, lon, ft, kt, Mach, kg, kg/h,
    phase), navlog.csv (a valid plan) and, unless --no-plots, profile.png.

    Example: flightopt simulate --scenario demo --plan plan.json --out sim/
    """
    from flightopt.report.parallel import Painter

    # forked first: matplotlib imported while the plan is flown
    with Painter(workers=1, maps=(False,), draw=not no_plots) as painter:
        from flightopt.report import prepare_plot

        painter.prepare(0, prepare_plot, "profile")     # profile.png's axes made while the plan is flown
        from flightopt.plan import FlightPlan
        from flightopt.workflows.common import prepare_out_dir
        from flightopt.workflows.simulate import fly

        sc = scenario_named(scenario_name, member, airspace_file, via)
        p = FlightPlan.load(plan_path)
        prepare_out_dir(out_dir, force)
        s = fly(sc, p, policy=policy, ci=ci)
        s.write(out_dir, painter)
    r, ctx = s.result, s.ctx
    table = Table(title=f"{sc.name}: {p.route_string(ctx.grid)[:60]}...", show_header=False)
    table.add_row("valid", "yes" if r.valid else f"no: {r.reason} ({r.where()})")
    if r.valid:
        table.add_row("fuel (kg)", f"{r.fuel_kg:,.0f}")
        table.add_row("time", f"{hours_minutes(r.time_s)} ({r.time_s:,.0f} s)")
        table.add_row(f"total cost (kg, CI {r.ci:g})", f"{r.total_cost_kg:,.0f}")
        for k in ("toc", "eoc", "tod"):
            table.add_row(k.upper(), f"{r.__dict__[k]['dist_nm']:,.1f} NM at {r.__dict__[k]['time_utc']}")
    console.print(table)
    written = ["summary.json", "trajectory.csv", *(["navlog.csv", "navlog.txt"] if r.valid else []),
               *([] if no_plots else ["profile.png"])]
    console.print(f"wrote {out_dir}/{', '.join(written)}")
