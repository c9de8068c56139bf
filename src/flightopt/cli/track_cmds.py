"""``flightopt track`` and ``flightopt reference``: recorded flights against the optimum."""

from __future__ import annotations

import json

import click
from rich.table import Table

from flightopt.cli._helpers import (
    NO_PLOTS_OPTION,
    FiniteFloatRange,
    Group,
    console,
    constraint_options,
    load,
    parse_via,
    rich_progress,
)


@click.group(cls=Group)
def track():
    """Recorded flight tracks (Flightradar24 JSON, CSV, OpenSky/traffic CSV or parquet)."""


@track.command("info")
@click.argument("file", type=click.Path(dir_okay=False))
@click.option("--json", "as_json", is_flag=True, help="Print JSON instead of a table.")
def track_info(file, as_json):
    """Describe a recorded track after cleaning: aircraft, origin/destination,
    points, duration [h], gaps over 10 min, estimated points, what cleaning
    removed or filled and why, the cruise altitude steps (FL, where, when) and
    the 10,000 ft climb/descent cut points.

    Example: flightopt track info src/flightopt/data/fr24_wk24_lszh_mmun_20240406.json
    """
    from flightopt import tracks

    d = tracks.info(tracks.clean(tracks.read(file)))
    if as_json:
        click.echo(json.dumps(d, indent=2))
        return
    t = Table(title=f"track {d.get('file', file)}", show_header=False)
    for key in ("flight", "callsign", "aircraft", "aircraft_name", "registration", "origin", "destination",
                "source", "points", "start_utc", "end_utc", "duration_h", "max_alt_ft", "estimated_points"):
        if key in d:
            t.add_row(key, str(d[key]))
    cp = d["cut_points"]
    if "error" in cp:
        t.add_row("cut points", cp["error"])
    else:
        for name in ("climb", "descent"):
            c = cp[name]
            t.add_row(f"10,000 ft {name} point", f"#{c['index']} {c['time_utc']} {c['lat']:.4f} {c['lon']:.4f} "
                                                 f"{c['alt_ft']:.0f} ft")
        t.add_row("segment", f"{d['segment']['duration_h']} h, {d['segment']['track_nm']} NM along the track")
    console.print(t)
    if d["altitude_steps"]:
        st = Table(title="cruise levels (step climbs)")
        for col in ("FL", "from (UTC)", "lat", "lon", "NM from the climb point"):
            st.add_column(col, justify="right")
        for s in d["altitude_steps"]:
            st.add_row(str(s["fl"]), s["time_utc"], f"{s['lat']:.3f}", f"{s['lon']:.3f}", f"{s['dist_nm']:.0f}")
        console.print(st)
    if d["gaps_over_10_min"]:
        console.print("gaps over 10 min: " + ", ".join(f"{g['from_utc'][11:16]}-{g['to_utc'][11:16]} "
                                                       f"({g['minutes']} min)" for g in d["gaps_over_10_min"]))
    for r in d["cleaning"]:
        console.print(f"cleaning: {r['rule']}: {r['count']} {r['action']} ({r['why']})")


@click.command("reference")
@click.option("--track", "track_file", required=True, type=click.Path(dir_okay=False),
              help="Recorded track file (Flightradar24 JSON, CSV, OpenSky/traffic CSV or parquet).")
@click.option("--aircraft", default=None, help="ICAO type (default: the track's, e.g. A343).")
@click.option("--scenario", "scenario_name", default=None,
              help="Scenario for mass, weather, grid and CI (e.g. wk24); its endpoints are replaced by the "
                   "track's 10,000 ft points. Default: the embedded forecast and a mass from the recorded time.")
@click.option("--ci", type=FiniteFloatRange(0, 999), default=None, help="Cost index [kg/min] (default: the scenario's, 30).")
@click.option("--seed", type=int, default=1, show_default=True, help="Random seed (same seed, same result).")
@click.option("--generations", type=click.IntRange(1, 100_000), default=None,
              help="GA generations for both searches (default: 300 for the reference, 500 for the optimum).")
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False), help="Output folder.")
@click.option("--force", is_flag=True, help="Replace the flightopt outputs of an earlier run in OUT (a folder "
              "holding files is refused otherwise).")
@constraint_options
@NO_PLOTS_OPTION
def reference_cmd(track_file, aircraft, scenario_name, ci, seed, generations, out_dir, force, airspace_file, via,
                  no_plots):
    """How much would the optimum have saved? Builds the reference plan of a
    recorded flight (cut at its 10,000 ft points; route within 5 NM of the
    track; the recorded cruise levels; speeds optimised: population 30, 300
    generations, best of 5 runs) and the optimum on the routing grid with the
    same mass, weather and cost index, and compares their total costs
    (fuel [kg] + CI [kg/min] x time [min]). Writes reference_plan.json,
    optimized_plan.json, comparison.json, comparison.md, both plans' navlogs
    and routes (CSV, GeoJSON) and, unless --no-plots, map.png, profile.png
    and report.html.

    Example: flightopt reference --track src/flightopt/data/fr24_wk24_lszh_mmun_20240406.json
    --aircraft A343 --scenario wk24 --ci 30 --out ref/
    """
    from flightopt.workflows.reference import ReferenceSettings, compare

    st = ReferenceSettings(aircraft=aircraft, scenario=load(scenario_name) if scenario_name else None, ci=ci,
                           seed=seed, generations=generations, airspace=airspace_file,
                           via=tuple(parse_via(v) for v in via or ()), plots=not no_plots)
    from flightopt.workflows.common import prepare_out_dir

    prepare_out_dir(out_dir, force)
    c = compare(track_file, st, out_dir=out_dir, progress=rich_progress())
    t = Table(title=f"{c['track']}: CI {c['ci']:g}, seed {c['seed']}")
    for col in ("plan", "fuel kg", "time s", "total cost kg"):
        t.add_column(col, justify="right")
    for name in ("reference", "optimized"):
        r = c[name]
        t.add_row(name, f"{r['fuel_kg']:,.0f}", f"{r['time_s']:,.0f}", f"{r['total_cost_kg']:,.0f}")
    console.print(t)
    console.print(f"total-cost reduction {c['reduction_pct']:.2f} %; reference route within "
                  f"{c['reference_route']['max_track_deviation_nm']:.2f} NM of the track")
    console.print(f"wrote {out_dir}/")
