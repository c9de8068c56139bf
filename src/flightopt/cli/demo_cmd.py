"""``flightopt demo``: the embedded offline demo."""

from __future__ import annotations

import click
from rich.table import Table

from flightopt.cli._helpers import console, rich_progress


@click.command("demo")
@click.option("--out", "out_dir", default="demo-out", show_default=True, type=click.Path(file_okay=False),
              help="Output folder.")
def demo(out_dir):
    """Run the embedded offline demo on the `demo` scenario (London -> New York,
    B777-300ER, the real GFS forecast of 2011-01-15 12 UTC): the CI = 30
    kg/min optimisation (route, altitudes, speeds; outputs in OUT/optimize/),
    the 31-window RTA optimisation (OUT/rta/), a map of the routes and the
    wind, and OUT/report.html, one self-contained page (images inlined) with
    the scenario, the map, the profiles, the RTA options table, the
    convergence plots and the numbers against the great-circle baseline. No
    network needed.

    Example: flightopt demo --out demo-out
    """
    from flightopt.workflows.demo import demo as run

    res = run(out_dir, progress=rich_progress(),
              say=lambda text, heading: console.rule(text) if heading else console.print(text))
    opt, rta_s, rows, cert, wall, report = res.opt, res.rta_summary, res.rta_rows, res.dp, res.wall, res.report
    filled = [r for r in rows if r["status"] == "filled"]
    t = Table(title="flightopt demo: summary")
    t.add_column("")
    t.add_column("value", justify="right")
    b = opt["baseline"]
    t.add_row("CI-30 optimum: fuel / time / total cost",
              f"{opt['fuel_kg']:,.0f} kg / {opt['time_s'] / 3600:.2f} h / {opt['total_cost_kg']:,.0f} kg")
    if b:
        t.add_row(f"great circle FL{b['alt_ft'] // 100} M{b['mach']:.2f}: total cost",
                  f"{b['total_cost_kg']:,.0f} kg ({opt['improvement_pct']:.2f} % saved by the optimum)")
    if cert.plan is not None:
        t.add_row("exact route for that vertical plan (DP" + (", certified)" if cert.certified else ")"),
                  f"{cert.total_cost_kg:,.0f} kg total cost: the GA's route is "
                  f"{opt['total_cost_kg'] - cert.total_cost_kg:,.0f} kg above (optimize --hybrid takes it)")
    t.add_row("RTA windows filled", f"{rta_s['filled']}/{rta_s['windows']}")
    if filled:
        t.add_row("RTA plans: fuel range", f"{min(r['fuel_kg'] for r in filled):,.0f} - "
                                           f"{max(r['fuel_kg'] for r in filled):,.0f} kg")
        t.add_row("RTA plans: arrivals", f"{filled[0]['arrival_utc'][11:19]} - {filled[-1]['arrival_utc'][11:19]} UTC")
    for k, v in wall.items():
        t.add_row(f"wall time: {k}", f"{v:.1f} s")
    t.add_row("report", report)
    console.print(t)
