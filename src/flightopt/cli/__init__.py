"""The ``flightopt`` command line. Each command parses its options, calls one
library function and prints or writes the result. Errors from bad input are
one line on stderr and exit code 2."""

from __future__ import annotations

import json
import sys

import click
from rich.console import Console
from rich.table import Table

from flightopt import __version__
from flightopt.errors import FlightoptError

console = Console()
err_console = Console(stderr=True)


class _Group(click.Group):
    """A click group that turns flightopt errors into one line and exit code 2."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except FlightoptError as e:
            click.echo(f"error: {e}", err=True)
            ctx.exit(2)
        except KeyboardInterrupt:
            click.echo("interrupted", err=True)
            ctx.exit(130)


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="flightopt")
def cli():
    """flightopt: cost-optimal flight plans in real forecast weather.

    Units at the edges are aviation units (ft, kt, NM, FL, Mach, kg, UTC);
    every command has --help with an example.
    """


# ---------------------------------------------------------------- weather
@cli.group(cls=_Group)
def weather():
    """Inspect forecast files (GRIB1/2, NetCDF, zarr)."""


@weather.command("info")
@click.argument("files", nargs=-1, type=click.Path(dir_okay=True))
@click.option("--json", "as_json", is_flag=True, help="Print JSON (keys: variables, levels_hpa, "
              "lat [min, max, step], lon [min, max, step], times).")
def weather_info(files, as_json):
    """Show variables, levels (hPa), lat/lon range and step (deg) and valid times (UTC).

    Several FILES stack into one forecast (different valid times form its time
    axis). With no FILE, the embedded GFS forecast is described.

    Example: flightopt weather info gfs.grib2 --json
    """
    from flightopt import weather as wxmod

    info = wxmod.load(list(files) or None).info()
    if as_json:
        click.echo(json.dumps(info, indent=2))
        return
    table = Table(title="forecast", show_header=False)
    table.add_row("files", ", ".join(info["sources"]))
    table.add_row("variables", ", ".join(info["variables"]) + "  (T K; U east, V north m/s)")
    table.add_row("levels (hPa)", f"{len(info['levels_hpa'])}: " + " ".join(f"{x:g}" for x in info["levels_hpa"]))
    for k in ("lat", "lon"):
        lo, hi, st = info[k]
        table.add_row(f"{k} (deg)", f"{lo:g} .. {hi:g}, step {st if st is None else f'{st:g}'}"
                      + ("  (global, periodic)" if k == "lon" and info["periodic"] else ""))
    table.add_row("valid times (UTC)", ", ".join(info["times"])
                  + ("  (one time: field constant in time)" if len(info["times"]) == 1 else ""))
    table.add_row("memory", f"{info['bytes'] / 1e6:.1f} MB")
    console.print(table)


# ---------------------------------------------------------------- bench
@cli.group(cls=_Group)
def bench():
    """Benchmarks; each ends with a line `RESULT key=value ...`."""


def _result(d: dict, keys) -> None:
    parts = []
    for k in keys:
        v = d[k]
        parts.append(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}")
    click.echo("RESULT " + " ".join(parts))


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
    _result(d, ["interp_points_per_s", "scalar_points_per_s"])


# ---------------------------------------------------------------- scenarios and grid
SCENARIO_HELP = "Bundled scenario name (demo, aal107, swr40, tsc601, wk24) or path to a scenario TOML file."


@cli.group(cls=_Group)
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


@cli.command("grid")
@click.option("--scenario", "scenario_name", required=True, help=SCENARIO_HELP)
@click.option("--max-dev-nm", type=float, help="Maximum lateral deviation from the orthodrome [NM].")
@click.option("--lateral-step-nm", type=float, help="Spacing of the lateral nodes [NM].")
@click.option("--max-lateral-steps", type=int, help="Largest sideways move per segment [lateral steps].")
@click.option("--step-nm", type=float, help="Longest along-track segment [NM].")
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
    _result(d, ["grids", "nodes", "max_abs_diff", "lookup_speedup", "build_speedup", "lookup_speedup_min"])


# ---------------------------------------------------------------- demo
@cli.command("demo")
def demo():
    """Run the embedded offline demo: describe the embedded GFS forecast and
    benchmark weather interpolation on it. No network needed.

    Example: flightopt demo
    """
    ctx = click.get_current_context()
    console.rule("flightopt demo: the embedded forecast")
    ctx.invoke(weather_info, files=(), as_json=False)
    console.rule("weather interpolation benchmark")
    ctx.invoke(bench_weather, files=(), points=1_000_000, seed=0)


def main(argv=None):
    """Console-script entry point."""
    try:
        cli.main(args=argv, prog_name="flightopt", standalone_mode=True)
    except SystemExit as e:
        sys.exit(e.code)


if __name__ == "__main__":
    main()
