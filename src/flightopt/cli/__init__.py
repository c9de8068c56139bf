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
