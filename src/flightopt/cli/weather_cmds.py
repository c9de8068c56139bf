"""``flightopt weather``: inspect forecast files."""

from __future__ import annotations

import json

import click
import numpy as np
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
@click.option("--bbox", default=None, help="Show what would be read of this area only: LAT_MIN,LON_MIN,LAT_MAX,LON_MAX "
              "[deg] (LON_MAX < LON_MIN crosses the longitude seam).")
@click.option("--levels", default=None, help="Show what would be read of these isobaric levels only: hPa, "
              "comma-separated (e.g. 200,250,300).")
def weather_info(files, as_json, member, bbox, levels):
    """Show variables, levels (hPa), lat/lon range and step (deg) and valid times (UTC).

    Several FILES stack into one forecast (different valid times form its time
    axis). With no FILE, the embedded GFS forecast is described. --bbox and
    --levels show what a read of that area and those levels decodes.

    Example: flightopt weather info gfs.grib2 --json

    Example: flightopt weather info gfs.grib2 --bbox 40,-75,60,0 --levels 200,250,300
    """
    from flightopt import weather as wxmod
    from flightopt.errors import WeatherError

    def floats(text, what, n=None):
        try:
            vals = [float(x) for x in text.split(",") if x.strip()]
        except ValueError:
            raise WeatherError(f"--{what} {text!r}: need comma-separated numbers") from None
        if (n is not None and len(vals) != n) or not vals or not all(np.isfinite(vals)):
            raise WeatherError(f"--{what} {text!r}: need {n or 'one or more'} finite numbers, comma-separated")
        return vals

    box = None
    if bbox is not None:
        box = tuple(floats(bbox, "bbox", 4))
        if not (-90 <= box[0] < box[2] <= 90):
            raise WeatherError(f"--bbox {bbox!r}: need -90 <= LAT_MIN < LAT_MAX <= 90")
    lev = floats(levels, "levels") if levels is not None else None
    info = wxmod.load(list(files) or None, member=member, bbox=box, levels_hpa=lev).info()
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
