"""``flightopt bound``: the whole-space lower bound."""

from __future__ import annotations

import click

from flightopt.cli._helpers import SCENARIO_HELP, FiniteFloatRange, console, scenario_named


def _span(value: str | None, number, give: str, inside, need: str) -> tuple | None:
    """LOW-HIGH parsed with ``number``; ``give``: how to write it, ``inside(lo, hi)``: the allowed range, ``need``:
    that range in words."""
    if value is None:
        return None
    try:
        lo, hi = (number(x) for x in value.split("-"))
    except ValueError:
        raise click.BadParameter(f"{value!r}: give LOW-HIGH {give}") from None
    if not inside(lo, hi):
        raise click.BadParameter(f"{value!r}: need {need}")
    return lo, hi


def _levels(value: str | None) -> tuple[int, int] | None:
    return _span(value, int, "in thousands of ft, e.g. 31-41", lambda lo, hi: 0 < lo <= hi <= 60,
                 "0 < LOW <= HIGH <= 60 (thousands of ft)")


def _machs(value: str | None) -> tuple[int, int] | None:
    span = _span(value, float, "as Mach numbers, e.g. 0.76-0.88", lambda lo, hi: 0.0 < lo <= hi < 1.0,
                 "0 < LOW <= HIGH < 1 (Mach)")
    return None if span is None else (round(span[0] * 1000), round(span[1] * 1000))


@click.command("bound")
@click.option("--scenario", "scenario_name", required=True, help=SCENARIO_HELP)
@click.option("--plan", "plan_path", default=None, type=click.Path(dir_okay=False),
              help="A plan (e.g. optimize's plan.json) to compare: its total cost and the gap to the bound.")
@click.option("--ci", type=FiniteFloatRange(0, 999), default=None,
              help="Cost index [kg/min] (default: the scenario's).")
@click.option("--mach-step", type=click.IntRange(1, 50), default=10, show_default=True,
              help="Cruise and final Mach grid [thousandths of Mach].")
@click.option("--speed-step", type=click.IntRange(1, 100), default=40, show_default=True,
              help="Climb and descent grid: CAS [kt] and Mach [thousandths] alike.")
@click.option("--levels", default=None,
              help="Cruise levels LOW-HIGH [thousands of ft], e.g. 31-41 (default: the template's range).")
@click.option("--machs", default=None,
              help="Cruise and final Machs LOW-HIGH, e.g. 0.76-0.88 (default: the template's range; the rest is "
                   "listed as not covered).")
@click.option("--max-labels", type=click.IntRange(1000, 200_000_000), default=20_000_000, show_default=True,
              help="The search stops past this many labels (then nothing is proven); about 100 bytes each, and a "
              "limit whose label table could pass 80 % of this machine's memory is refused.")
@click.option("--certify", is_flag=True, default=False,
              help="Also prove it (needs --plan with a route): branch and bound over the same space with the "
                   "plan's total cost as upper bound; the space's optimum when it is cheaper (then written as "
                   "OUT/plan.json), else the plan proven optimal over the space; under 'certificate'.")
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False), help="Output folder.")
def bound_cmd(scenario_name, plan_path, ci, mach_step, speed_step, levels, machs, max_labels, certify,
              out_dir):
    """A proven lower bound on the total cost [kg] of every plan of a wide
    space: every route of the grid x every cruise level of the template in
    every section (altitudes never decreasing) x cruise and final Machs every
    MACH-STEP thousandths x climb laws and descents every SPEED-STEP (kt,
    thousandths), by a relaxed label search (docs/optimality.md): one
    optimistic label per node, column and state instead of a Pareto front.
    With --plan, the gap of that plan to the bound; with --certify, the
    branch-and-bound certificate of the plan over the space (exact where the
    relaxation is not). Writes OUT/bound.json. Needs a forecast of one time.

    Example: flightopt bound --scenario demo --plan opt/plan.json --certify --out bound/
    """
    from flightopt.workflows.bound import BoundSettings, whole_space_bound

    sc = scenario_named(scenario_name)
    with console.status("relaxed label search over the wide space"):
        d = whole_space_bound(sc, plan_path, BoundSettings(ci=ci, mach_step=mach_step, speed_step=speed_step,
                                                           levels=_levels(levels), machs=_machs(machs),
                                                           max_labels=max_labels,
                                                           certify=certify),
                              out_dir=out_dir)
    vp = d["space"]["vertical_plans"]
    if d["proven"]:
        console.print(f"lower bound {d['lower_bound_kg']:,.3f} kg over {vp:.3e} vertical plans x every route "
                      f"({d['labels']:,} labels, {d['wall_s']:.1f} s)")
    else:
        console.print(f"not proven: {'; '.join(d['not_proven_because'])}")
    if d.get("gap_pct") is not None:
        console.print(f"plan {d['plan']}: {d['plan_total_cost_kg']:,.3f} kg, within {d['gap_pct']:.4f} % of the bound"
                      f"{'' if d['plan_in_space'] else ' (the plan itself lies off the grid)'}")
    c = d.get("certificate")
    if c is not None:
        if c["found_better"]:
            console.print(f"a cheaper plan of the space: {c['best_kg']:,.3f} kg (written as {out_dir}/plan.json)")
        if c["exact"]:
            console.print(f"certified by branch and bound: no plan of the space costs less than "
                          f"{c['lower_bound_kg']:,.3f} kg; gap {c['gap_pct']:.4f} % ({c['wall_s']:.1f} s)")
        elif c["proven"]:
            console.print(f"branch and bound not exact ({'; '.join(c['not_exact_because'])}); its backward bound "
                          f"proves no plan of the space costs less than {c['lower_bound_kg']:,.3f} kg; gap "
                          f"{c['gap_pct']:.4f} % ({c['wall_s']:.1f} s)")
        else:
            console.print(f"branch and bound proves nothing: {'; '.join(c['not_proven_because'])}")
    console.print(f"wrote {out_dir}/bound.json")
