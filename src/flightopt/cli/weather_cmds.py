"""``flightopt weather``: inspect forecast files."""

from __future__ import annotations

import json

import click
from rich.table import Table

from flightopt.cli._helpers import Group, console


@click.group(cls=Group)
def weather():
    """Inspect forecast files (GRIB1/2, NetCDF, zarr)."""


@weather.command("info")
@click.argument("files", nargs=-1, type=click.Path(dir_okay=True))
@click.option("--json", "as_json", is_flag=True, help="Print JSON (keys: variables, levels_hpa, "
              "lat [min, max, step], lon [min, max, step], times).")
@click.option("--member", type=click.IntRange(0, 10000), default=None,
              help="Ensemble member to read (GRIB perturbationNumber / NetCDF 'number'); needed for a file of "
                   "several members.")
def weather_info(files, as_json, member):
    """Show variables, levels (hPa), lat/lon range and step (deg) and valid times (UTC).

    Several FILES stack into one forecast (different valid times form its time
    axis). With no FILE, the embedded GFS forecast is described.

    Example: flightopt weather info gfs.grib2 --json
    """
    from flightopt import weather as wxmod

    info = wxmod.load(list(files) or None, member=member).info()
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
