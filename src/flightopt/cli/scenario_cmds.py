"""``flightopt scenario`` and ``flightopt grid``: scenarios and their routing grids."""

from __future__ import annotations

import json

import click
from rich.table import Table

from flightopt.cli._helpers import FINITE, SCENARIO_HELP, Group, console


@click.group(cls=Group)
def scenario():
    """List, check and show scenarios (TOML files; see docs/scenario.md)."""


@scenario.command("list")
def scenario_list():
    """List the bundled scenarios with their description.

    Example: flightopt scenario list
    """
    from flightopt.scenario import BUNDLED, load_scenario

    table = Table(title="bundled scenarios")
    table.add_column("name")
    table.add_column("aircraft")
    table.add_column("description")
    for name in BUNDLED:
        sc = load_scenario(name, check=False)
        table.add_row(name, sc.aircraft.type, sc.description)
    console.print(table)


@scenario.command("show")
@click.argument("name")
@click.option("--json", "as_json", is_flag=True, help="Print the validated scenario as JSON.")
@click.option("--no-weather-check", is_flag=True, help="Skip the check that the forecast covers the grid.")
def scenario_show(name, as_json, no_weather_check):
    """Validate a scenario (fields, grid, weather coverage) and print it.

    NAME is a bundled scenario or a path. Units: ft, kt, NM, kg, UTC.

    Example: flightopt scenario show demo --json
    """
    from flightopt.scenario import load_scenario

    sc = load_scenario(name, check_weather=not no_weather_check)
    data = sc.model_dump(mode="json")
    if as_json:
        click.echo(json.dumps(data, indent=2))
        return
    for section, value in data.items():
        console.print(f"[bold]{section}[/bold]: {value}")


@click.command("grid")
@click.option("--scenario", "scenario_name", required=True, help=SCENARIO_HELP)
@click.option("--max-dev-nm", type=FINITE, help="Maximum lateral deviation from the orthodrome [NM].")
@click.option("--lateral-step-nm", type=FINITE, help="Spacing of the lateral nodes [NM].")
@click.option("--max-lateral-steps", type=int, help="Largest sideways move per segment [lateral steps].")
@click.option("--step-nm", type=FINITE, help="Longest along-track segment [NM].")
@click.option("--earth", type=click.Choice(["wgs84", "sphere"]), help="Earth model for the geodesics.")
@click.option("--json", "as_json", is_flag=True, help="Print JSON (ort_nm, segments, segment_nm, nodes_total, max_across, ...).")
@click.option("--geojson", type=click.Path(dir_okay=False, writable=True), help="Write the nodes, grid outline and orthodrome as GeoJSON.")
def grid_cmd(scenario_name, max_dev_nm, lateral_step_nm, max_lateral_steps, step_nm, earth, as_json, geojson):
    """Build the routing grid of a scenario and describe it: orthodrome length
    [NM], number of segments, segment length [NM], nodes along track, max nodes
    across, total usable nodes. Options override the scenario's grid settings.

    Example: flightopt grid --scenario tsc601 --max-dev-nm 250 --json
    """
    from flightopt.scenario import load_scenario

    sc = load_scenario(scenario_name, check_weather=False)
    g = sc.grid_model(max_dev_nm=max_dev_nm, lateral_step_nm=lateral_step_nm,
                      max_lateral_steps=max_lateral_steps, step_nm=step_nm, earth=earth)
    info = g.summary()
    if geojson:
        g.write_geojson(geojson)
    if as_json:
        click.echo(json.dumps(info, indent=2))
        return
    table = Table(title=f"routing grid: {sc.name}", show_header=False)
    for k, label in (("ort_nm", "orthodrome (NM)"), ("segments", "segments"), ("segment_nm", "segment length (NM)"),
                     ("nodes_along", "nodes along track"), ("max_across", "max nodes across"),
                     ("nodes_total", "usable nodes"), ("lateral_step_nm", "lateral step (NM)"),
                     ("max_lateral_steps", "max lateral steps / segment"), ("earth", "earth model")):
        table.add_row(label, str(info[k]))
    console.print(table)
    if geojson:
        console.print(f"wrote {geojson}")
