"""The ``flightopt`` command line. Each command parses its options, calls one
library function and prints or writes the result. Errors from bad input are
one line on stderr and exit code 2."""

from __future__ import annotations

import json
import sys

import click
import numpy as np
from rich.console import Console
from rich.table import Table

from flightopt import __version__
from flightopt.errors import FlightoptError
from flightopt.units import hours_minutes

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


# ---------------------------------------------------------------- aircraft
_BACKEND = click.option("--backend", type=click.Choice(["ps", "openap", "bada4"]), default=None,
                        help="Performance model (default: Poll-Schumann when it covers the type, else OpenAP; "
                             "bada4: TYPE is the BADA 4 aircraft name, e.g. Dummy-TWIN).")
_BADA_PATH = click.option("--bada-path", type=click.Path(file_okay=False), default=None,
                          help="Folder holding your BADA 4 version folders (default: pyBADA's DUMMY data).")
_BADA_VERSION = click.option("--bada-version", default="DUMMY", show_default=True,
                             help="BADA 4 version folder (4.2, 4.3, DUMMY).")


def BACKEND_OPT(f):
    return _BACKEND(_BADA_PATH(_BADA_VERSION(f)))


def _load_ac(type_, backend, bada_path, bada_version):
    from flightopt import aircraft as acmod

    return acmod.load(type_, backend, path=bada_path, bada_version=bada_version)


@cli.group(cls=_Group)
def aircraft():
    """Aircraft performance models (Poll-Schumann, OpenAP, BADA 4) and the flight envelope."""


@aircraft.command("info")
@click.argument("type_")
@BACKEND_OPT
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
def aircraft_info(type_, backend, bada_path, bada_version, as_json):
    """Masses (kg), VMO (kt CAS), MMO, maximum altitude (ft), wing area and engines of TYPE.

    Example: flightopt aircraft info B77W
    """
    info = _load_ac(type_, backend, bada_path, bada_version).info()
    if as_json:
        click.echo(json.dumps(info, indent=2))
        return
    table = Table(title=f"{info['type']}: {info['name']}", show_header=False)
    for k, v in info.items():
        if k not in ("type", "name", "notes"):
            table.add_row(k, _num(v))
    console.print(table)
    for n in info["notes"]:
        console.print(f"note: {n}")


def _num(v) -> str:
    if isinstance(v, float):
        return f"{v:,.0f}" if abs(v) >= 1000 else f"{v:.4g}"
    return str(v)


def _point(ac, mass_kg, alt_ft, mach, isa_dev):
    from flightopt import atmosphere as isa
    from flightopt.units import FT, NM

    h = alt_ft * FT
    ac.check_point(mass_kg, h, mach)
    t = float(isa.temperature_isa(h)) + isa_dev
    tas = float(isa.mach_to_tas(mach, t))
    d = float(ac.drag(mass_kg, h, tas, t))
    ff = float(ac.fuel_flow(d, h, mach, t))
    ceiling = ac.ceiling(mass_kg, mach, lambda a: isa.temperature_isa(a) + isa_dev)
    lo, hi = ac.speed_range(mass_kg, h, t)
    return {"type": ac.type, "backend": ac.backend, "backend_version": ac.backend_version,
            "mass_kg": mass_kg, "alt_ft": alt_ft, "mach": mach, "isa_dev_k": isa_dev, "tas_kt": tas / 0.514444,
            "drag_n": d, "lift_to_drag": mass_kg * 9.80665 / d,
            "thrust_mcmb_n": float(ac.thrust("MCMB", h, mach, t)), "thrust_mcrz_n": float(ac.thrust("MCRZ", h, mach, t)),
            "thrust_idle_n": float(ac.thrust("IDLE", h, mach, t)), "fuel_flow_kgh": ff * 3600.0,
            "specific_range_nm_per_kg": tas / ff / NM,
            "ceiling_ft": None if np.isnan(ceiling) else round(ceiling / FT),
            "mach_min": None if np.isnan(lo) else round(lo, 3), "mach_max": None if np.isnan(hi) else round(hi, 3)}


POINT_OPTS = [
    click.option("--mass-kg", type=float, required=True, help="Gross mass [kg]."),
    click.option("--alt-ft", type=float, required=True, help="Pressure altitude [ft]."),
    click.option("--mach", type=float, required=True, help="Mach number."),
    click.option("--isa-dev", type=float, default=0.0, show_default=True, help="Temperature deviation from ISA [K]."),
]


def _with(opts):
    def deco(f):
        for o in reversed(opts):
            f = o(f)
        return f
    return deco


@aircraft.command("point")
@click.argument("type_")
@_with(POINT_OPTS)
@BACKEND_OPT
@click.option("--json", "as_json", is_flag=True, help="Print JSON (backend, drag_n, thrust_mcmb_n, thrust_mcrz_n, "
              "thrust_idle_n, fuel_flow_kgh, specific_range_nm_per_kg, ceiling_ft, mach_min, mach_max).")
def aircraft_point(type_, mass_kg, alt_ft, mach, isa_dev, backend, bada_path, bada_version, as_json):
    """Performance at one point: drag (N), thrust at MCMB/MCRZ/IDLE (N),
    level-flight fuel flow (kg/h), specific range (NM/kg), the ceiling (ft) at
    that mass and Mach, and the valid Mach range at that altitude.

    Example: flightopt aircraft point B77W --mass-kg 300000 --alt-ft 35000 --mach 0.84
    """
    d = _point(_load_ac(type_, backend, bada_path, bada_version), mass_kg, alt_ft, mach, isa_dev)
    if as_json:
        click.echo(json.dumps(d, indent=2))
        return
    table = Table(title=f"{d['type']} ({d['backend']}, {d['backend_version']})", show_header=False)
    for k, v in d.items():
        if k not in ("type", "backend", "backend_version"):
            table.add_row(k, "none (empty envelope)" if v is None else _num(v))
    console.print(table)


@aircraft.command("compare")
@click.argument("type_")
@_with(POINT_OPTS)
def aircraft_compare(type_, mass_kg, alt_ft, mach, isa_dev):
    """One table of drag, L/D, fuel flow and specific range from every backend
    that covers TYPE, at one point.

    Example: flightopt aircraft compare B77W --mass-kg 290000 --alt-ft 35000 --mach 0.84
    """
    from flightopt import aircraft as acmod
    from flightopt.errors import AircraftError

    rows = []
    for b in ("ps", "openap"):
        try:
            rows.append(_point(acmod.load(type_, b), mass_kg, alt_ft, mach, isa_dev))
        except AircraftError as e:
            if "not covered" not in str(e):
                raise
    if not rows:
        raise AircraftError(f"aircraft type {type_!r} is not covered by any backend")
    table = Table(title=f"{type_.upper()} at {mass_kg:,.0f} kg, {alt_ft:,.0f} ft, M{mach:.3f}, ISA{isa_dev:+g} K")
    for col in ("backend", "drag N", "L/D", "fuel flow kg/h", "SR NM/kg", "ceiling ft", "Mach range"):
        table.add_column(col, justify="right")
    for d in rows:
        mr = "empty" if d["mach_min"] is None else f"{d['mach_min']:.3f}-{d['mach_max']:.3f}"
        table.add_row(d["backend"], f"{d['drag_n']:,.0f}", f"{d['lift_to_drag']:.2f}",
                      f"{d['fuel_flow_kgh']:,.0f}", f"{d['specific_range_nm_per_kg']:.4f}",
                      "none" if d["ceiling_ft"] is None else f"{d['ceiling_ft']:,}", mr)
    table.caption = "; ".join(d["backend_version"] for d in rows)
    console.print(table)


@aircraft.command("envelope")
@click.argument("type_")
@click.option("--mass-kg", type=float, required=True, help="Gross mass [kg].")
@click.option("--png", type=click.Path(dir_okay=False, writable=True), required=True, help="Output image.")
@BACKEND_OPT
def aircraft_envelope(type_, mass_kg, png, backend, bada_path, bada_version):
    """Plot the altitude-Mach envelope at one mass (ISA): valid speeds at every
    1,000 ft, the ceiling, the minimum-drag and MMO/VMO limits.

    Example: flightopt aircraft envelope B77W --mass-kg 300000 --png envelope.png
    """
    from flightopt.report import envelope_plot

    ac = _load_ac(type_, backend, bada_path, bada_version)
    ac.check_mass(mass_kg)
    envelope_plot(ac, mass_kg, png)
    console.print(f"wrote {png}")


@bench.command("aircraft")
@click.option("--type", "type_", default="B77W", show_default=True, help="ICAO aircraft type.")
@BACKEND_OPT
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
    _result(d, ["points_per_s", "compiled_points_per_s"])


# ---------------------------------------------------------------- plans and simulation
@cli.group(cls=_Group)
def plan():
    """Make flight plans (JSON files for `flightopt simulate`)."""


@plan.command("ort")
@click.option("--scenario", "scenario_name", required=True, help=SCENARIO_HELP)
@click.option("--alt-ft", type=float, required=True, help="Cruise altitude [ft], a multiple of 1,000.")
@click.option("--mach", type=float, required=True, help="Cruise Mach (also the climb and descent Mach).")
@click.option("--climb-cas-kt", type=int, default=300, show_default=True, help="Climb CAS [kt].")
@click.option("--descent-cas-kt", type=int, default=290, show_default=True, help="Descent CAS [kt].")
@click.option("--out", type=click.Path(dir_okay=False, writable=True), default="plan.json", show_default=True,
              help="Plan file to write.")
def plan_ort(scenario_name, alt_ft, mach, climb_cas_kt, descent_cas_kt, out):
    """The great-circle plan at one level and Mach (a baseline), validated
    against the scenario's template.

    Example: flightopt plan ort --scenario demo --alt-ft 35000 --mach 0.84 --out plan.json
    """
    from flightopt import aircraft as acmod
    from flightopt.optimize.operators import orthodrome_plan
    from flightopt.scenario import load_scenario
    from flightopt.units import KT

    sc = load_scenario(scenario_name, check_weather=False)
    g = sc.grid_model()
    p = orthodrome_plan(g, sc.vertical, alt_ft, mach, climb_cas_kt=climb_cas_kt, descent_cas_kt=descent_cas_kt)
    ac = acmod.load(sc.aircraft.type, sc.aircraft.backend, path=sc.aircraft.path)
    p.validate(g, sc.vertical, (ac.vmo_ms / KT, ac.mmo))
    with open(out, "w") as fh:
        fh.write(p.to_json())
    console.print(f"wrote {out}: {p.route_string(g)} at {alt_ft:.0f} ft, M{mach:.3f}")


@cli.command("simulate")
@click.option("--scenario", "scenario_name", required=True, help=SCENARIO_HELP)
@click.option("--plan", "plan_path", required=True, type=click.Path(dir_okay=False), help="Plan JSON file.")
@click.option("--policy", type=click.Choice(["ncfp", "cfp"]), default="ncfp", show_default=True,
              help="Envelope violations: ncfp = invalid plan; cfp = corrected plan.")
@click.option("--ci", type=click.FloatRange(0, 999), default=None, help="Cost index [kg/min] (default: the scenario's).")
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False), help="Output folder.")
def simulate_cmd(scenario_name, plan_path, policy, ci, out_dir):
    """Fly one plan in the scenario's weather and write summary.json (fuel kg,
    time s, total cost kg, validity, TOC/EOC/TOD), trajectory.csv (one row per
    integration point: time, distance NM, lat, lon, ft, kt, Mach, kg, kg/h,
    phase) and profile.png.

    Example: flightopt simulate --scenario demo --plan plan.json --out sim/
    """
    import os

    from flightopt import simulate as sim
    from flightopt.plan import FlightPlan
    from flightopt.report import profile_plot
    from flightopt.scenario import load_scenario

    sc = load_scenario(scenario_name)
    p = FlightPlan.load(plan_path)
    ctx = sim.context(sc, policy=policy, ci=ci)
    r = sim.simulate(p, ctx, trajectory=True)
    os.makedirs(out_dir, exist_ok=True)
    summary = r.summary()
    summary.update({"scenario": sc.name, "policy": policy, "route": r.plan.route_string(ctx.grid),
                    "aircraft": ctx.aircraft.type, "backend": ctx.aircraft.backend,
                    "backend_version": ctx.aircraft.backend_version, "start_mass_kg": ctx.mass_kg,
                    "fuel_on_board_kg": ctx.fuel_kg})
    with open(os.path.join(out_dir, "summary.json"), "w") as fh:
        json.dump(summary, fh, indent=2, default=float)
    if policy == "cfp":
        with open(os.path.join(out_dir, "plan.json"), "w") as fh:
            fh.write(r.plan.to_json())
    if r.trajectory is not None and len(r.trajectory["time_s"]):
        r.write_csv(os.path.join(out_dir, "trajectory.csv"), ctx.cf[2])
        profile_plot(r, os.path.join(out_dir, "profile.png"),
                     f"{sc.name}: {'valid' if r.valid else 'INVALID: ' + r.reason}")
    table = Table(title=f"{sc.name}: {p.route_string(ctx.grid)[:60]}...", show_header=False)
    table.add_row("valid", "yes" if r.valid else f"no: {r.reason}")
    if r.valid:
        table.add_row("fuel (kg)", f"{r.fuel_kg:,.0f}")
        table.add_row("time", f"{hours_minutes(r.time_s)} ({r.time_s:,.0f} s)")
        table.add_row(f"total cost (kg, CI {r.ci:g})", f"{r.total_cost_kg:,.0f}")
        for k in ("toc", "eoc", "tod"):
            table.add_row(k.upper(), f"{r.__dict__[k]['dist_nm']:,.1f} NM at {r.__dict__[k]['time_utc']}")
    console.print(table)
    console.print(f"wrote {out_dir}/summary.json, trajectory.csv, profile.png")


@bench.command("simulate")
@click.option("--scenario", "scenario_name", default="demo", show_default=True, help=SCENARIO_HELP)
@click.option("--plans", default=10_000, show_default=True, type=click.IntRange(10, 1_000_000),
              help="Random template plans drawn inside the envelope.")
@click.option("--seed", default=0, show_default=True, type=int, help="Random seed for the plans.")
def bench_simulate(scenario_name, plans, seed):
    """Simulate random template plans in one compiled batch (one core, after
    warm-up); also times the pure-Python reference path and the 4D-only path.

    Example: flightopt bench simulate --scenario demo
    """
    from flightopt.bench import bench_simulate as run

    d = run(scenario_name, plans=plans, seed=seed)
    console.print(f"{d['scenario']}, {d['backend']}: {d['plans']:,} plans, {d['valid_share']:.1%} valid")
    console.print(f"compiled : {d['us_per_plan']:.1f} us/plan ({d['plans_per_s']:,.0f} plans/s)")
    console.print(f"reference: {d['reference_us_per_plan']:,.0f} us/plan (pure Python)")
    console.print(f"4D-only weather path / ADM path time: {d['adm_speedup']:.2f}")
    _result(d, ["plans_per_s", "valid_share", "us_per_plan", "reference_us_per_plan", "adm_speedup"])


# ---------------------------------------------------------------- optimisation
def _optimize(scenario_name, ci, seed, population, generations, policy, out_dir, quiet=False, checkpoint_every=None,
              resume=False, max_wall_s=None, hybrid=False):
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from flightopt import simulate as sim
    from flightopt.optimize import ga
    from flightopt.optimize.outputs import write_optimum
    from flightopt.scenario import load_scenario

    sc = load_scenario(scenario_name)
    ci = sc.cost.ci if ci is None else ci
    settings = ga.GASettings(population=population, generations=generations, policy=policy, hybrid=bool(hybrid),
                             children=2 * ((population - 2 - 2 * (population // 5)) // 2),
                             mutants=population // 5, randoms=population - 2 - population // 5
                             - 2 * ((population - 2 - 2 * (population // 5)) // 2))
    ctx = sim.context(sc, policy=policy)
    with Progress(TextColumn("[bold]GA[/bold] gen {task.completed}/{task.total}"), BarColumn(),
                  TextColumn("best TC {task.fields[best]:,.0f} kg  valid {task.fields[valid]:.0%}"),
                  TimeElapsedColumn(), console=console, disable=quiet) as bar:
        task = bar.add_task("ga", total=generations, best=float("nan"), valid=0.0)
        res = ga.run(ctx, ci, settings, seed=seed,
                     progress=lambda g, b, v: bar.update(task, completed=g, best=b, valid=v),
                     checkpoint_dir=out_dir if checkpoint_every else None, checkpoint_every=checkpoint_every or 25,
                     resume=resume,
                     deadline=None if max_wall_s is None else __import__("time").perf_counter() + max_wall_s)
    base = ga.baseline(ctx, ci)
    summary = {"scenario": sc.name, "aircraft": ctx.aircraft.type, "backend": ctx.aircraft.backend,
               "backend_version": ctx.aircraft.backend_version, "ci": ci, "seed": seed, "policy": policy,
               "population": population, "generations": res.generations_done, "evaluations": res.evaluations,
               "hybrid": bool(hybrid),
               "wall_s": round(res.wall_s, 3), "interrupted": res.interrupted, "valid": res.best_valid,
               "start_mass_kg": ctx.mass_kg, "fuel_on_board_kg": ctx.fuel_kg}
    from flightopt import simulate as sim2

    best = sim2.simulate(res.plan(), ctx, ci=ci)
    summary.update({"fuel_kg": best.fuel_kg, "time_s": best.time_s, "total_cost_kg": best.total_cost_kg})
    if base is not None:
        summary["baseline"] = {k: base[k] for k in ("alt_ft", "mach", "fuel_kg", "time_s", "total_cost_kg")}
        summary["improvement_pct"] = (1.0 - best.total_cost_kg / base["total_cost_kg"]) * 100.0
    else:
        summary["baseline"] = None
        summary["improvement_pct"] = None
    summary = write_optimum(out_dir, ctx, res, summary, res.history)
    if checkpoint_every and not res.interrupted:
        from flightopt import checkpoint as ckpt

        ckpt.remove(out_dir)           # finished: nothing to resume
    return summary


def _resumable(f):
    """The options every resumable command shares: --out, --checkpoint-every, --resume, --max-wall-s."""
    for opt in reversed([
        click.option("--out", "out_dir", default=None, type=click.Path(file_okay=False), help="Output folder."),
        click.option("--checkpoint-every", type=click.IntRange(1, 100_000), default=25, show_default=True,
                     help="Write OUT/checkpoint.npz every N generations (atomically)."),
        click.option("--resume", default=None, type=click.Path(file_okay=False),
                     help="Continue the run whose output folder is DIR from its last checkpoint."),
        click.option("--max-wall-s", type=click.FloatRange(min=0.0), default=None,
                     help="Stop after this many seconds [s]; the best results so far are written.")]):
        f = opt(f)
    return f


def _run_options(out_dir, resume, given: dict, defaults: dict, command: str) -> dict:
    """The options of a run: those given, or with --resume DIR those stored in
    DIR/run.json (options given again must agree with them)."""
    import os

    from flightopt.errors import CheckpointError

    if not resume:
        missing = [k for k in ("scenario_name", "out_dir") if given.get(k) is None]
        if missing:
            raise CheckpointError(f"{command}: missing option {'--scenario' if 'scenario_name' in missing else '--out'}"
                                  " (or --resume DIR)")
        opts = {k: (given[k] if given.get(k) is not None else defaults.get(k)) for k in set(given) | set(defaults)}
        os.makedirs(opts["out_dir"], exist_ok=True)
        with open(os.path.join(opts["out_dir"], "run.json"), "w") as fh:
            json.dump({"command": command, **opts}, fh, indent=2)
        return opts
    path = os.path.join(resume, "run.json")
    try:
        with open(path) as fh:
            stored = json.load(fh)
    except (OSError, ValueError):
        raise CheckpointError(f"{path}: no run to resume here (run.json missing or unreadable)") from None
    if stored.get("command") != command:
        raise CheckpointError(f"{path}: a `{stored.get('command')}` run, not `{command}`")
    for k, v in given.items():
        if v is not None and k != "out_dir" and stored.get(k) != v:
            raise CheckpointError(f"--resume {resume}: --{k.replace('_name', '').replace('_', '-')} {v} differs from "
                                  f"the interrupted run's {stored.get(k)}")
    stored.pop("command")
    stored["out_dir"] = resume
    return stored


@cli.command("optimize")
@click.option("--scenario", "scenario_name", default=None, help=SCENARIO_HELP)
@click.option("--ci", type=click.FloatRange(0, 999), default=None, help="Cost index [kg/min] (default: the scenario's).")
@click.option("--seed", type=int, default=None, help="Random seed (same seed, same result) [default: 1].")
@click.option("--population", type=click.IntRange(6, 1000), default=None, help="GA population [default: 30].")
@click.option("--generations", type=click.IntRange(0, 100_000), default=None, help="GA generations [default: 500].")
@click.option("--policy", type=click.Choice(["ncfp", "cfp"]), default=None,
              help="Envelope violations: ncfp = penalty; cfp = corrected plans [default: ncfp].")
@click.option("--hybrid", is_flag=True, default=None,
              help="GA + DP: every 25 generations the best member's route becomes the exact DP route for its "
                   "vertical plan, and the 5 best vertical plans at the end get theirs (never worse than the GA).")
@_resumable
def optimize_cmd(scenario_name, ci, seed, population, generations, policy, hybrid, out_dir, checkpoint_every, resume,
                 max_wall_s):
    """Find the flight plan (route through the grid and altitude/speed profile)
    of minimum total cost = fuel [kg] + CI [kg/min] x time [min] with the
    genetic algorithm, and compare it with the best great-circle plan at one
    level and Mach. Writes summary.json, plan.json, trajectory.csv,
    route.geojson, convergence.csv, map.png, profile.png. Ctrl-C, --max-wall-s
    or a kill stop it; the first two still write the best plan found so far,
    and --resume DIR continues from the last checkpoint to the same result as
    an uninterrupted run.

    Example: flightopt optimize --scenario demo --ci 30 --seed 1 --out opt/
    """
    o = _run_options(out_dir, resume, {"scenario_name": scenario_name, "ci": ci, "seed": seed,
                                       "population": population, "generations": generations, "policy": policy,
                                       "hybrid": hybrid, "out_dir": out_dir},
                     {"seed": 1, "population": 30, "generations": 500, "policy": "ncfp", "hybrid": False}, "optimize")
    s = _optimize(o["scenario_name"], o["ci"], o["seed"], o["population"], o["generations"], o["policy"],
                  o["out_dir"], checkpoint_every=checkpoint_every, resume=resume is not None, max_wall_s=max_wall_s,
                  hybrid=o.get("hybrid", False))
    out_dir = o["out_dir"]
    table = Table(title=f"{s['scenario']}: CI {s['ci']:g}, seed {s['seed']}, {s['policy']}"
                  + (", GA + DP" if s["hybrid"] else ""), show_header=True)
    for col in ("plan", "fuel kg", "time", "total cost kg"):
        table.add_column(col, justify="right")
    fmt_t = hours_minutes
    table.add_row("optimum", f"{s['fuel_kg']:,.0f}", fmt_t(s["time_s"]), f"{s['total_cost_kg']:,.0f}")
    if s["baseline"]:
        b = s["baseline"]
        table.add_row(f"great circle FL{b['alt_ft'] // 100} M{b['mach']:.2f}", f"{b['fuel_kg']:,.0f}",
                      fmt_t(b["time_s"]), f"{b['total_cost_kg']:,.0f}")
    console.print(table)
    if s["improvement_pct"] is not None:
        console.print(f"improvement over the great-circle baseline: {s['improvement_pct']:.2f} %")
    console.print(f"route: {s['route']}")
    console.print(f"{s['evaluations']:,} plans evaluated in {s['wall_s']:.1f} s"
                  + (" (interrupted: best so far written)" if s["interrupted"] else ""))
    console.print(f"wrote {out_dir}/")


def _utc(s: str, what: str) -> float:
    from flightopt.errors import ScenarioError
    from flightopt.weather import to_epoch_s

    try:
        return float(to_epoch_s(s))
    except Exception:
        raise ScenarioError(f"{what} {s!r} is not a UTC time like 2011-01-15T19:05:00Z") from None


@cli.command("rta")
@click.option("--scenario", "scenario_name", default=None, help=SCENARIO_HELP)
@click.option("--windows", type=click.IntRange(1, 1001), default=None, help="Number of windows (odd; default: the scenario's).")
@click.option("--window-s", type=click.FloatRange(1, 3600), default=None, help="Window width [s] (default: the scenario's).")
@click.option("--rta0", default=None, help="Centre arrival time (UTC, e.g. 2011-01-15T19:05:00Z) or 'auto' = the "
              "arrival of the scenario's CI-optimal plan (default: the scenario's).")
@click.option("--window-list", default=None, help="Explicit windows instead: START/END pairs in UTC, comma-separated.")
@click.option("--variant", type=click.IntRange(1, 7), default=None, help="Thesis variant 1..7 [default: 1].")
@click.option("--seed", type=int, default=None, help="Random seed (same seed, same result) [default: 1].")
@click.option("--population", type=click.IntRange(8, 2000), default=None, help="Population [default: 62].")
@click.option("--generations", type=click.IntRange(1, 100_000), default=None, help="Generations (default 300; variant 7: 1000).")
@click.option("--hybrid", is_flag=True, default=None,
              help="GA + DP: each filled window's vertical plan then gets the DP's minimum-fuel route for that "
                   "window; the window keeps the better plan.")
@_resumable
def rta_cmd(scenario_name, windows, window_s, rta0, window_list, variant, seed, population, generations, hybrid,
            out_dir, checkpoint_every, resume, max_wall_s):
    """One minimum-fuel plan per Required-Time-of-Arrival window at WPT_final
    (the thesis' NSGA-II variant): a dispatcher can pick the next window's plan
    when ATC refuses one. Writes rta_options.csv (window, arrival UTC, fuel kg,
    flight time s, total cost kg, plan file), plans/, objective_space.png,
    evolution.png and summary.json; windows outside the achievable flight
    times are reported unreachable with that range. Ctrl-C or --max-wall-s
    write the windows filled so far; --resume DIR continues a killed run from
    its last checkpoint to the same result as an uninterrupted run.

    Example: flightopt rta --scenario demo --windows 31 --window-s 20 --rta0 auto --out rta/
    """
    o = _run_options(out_dir, resume, {"scenario_name": scenario_name, "windows": windows, "window_s": window_s,
                                       "rta0": rta0, "window_list": window_list, "variant": variant, "seed": seed,
                                       "population": population, "generations": generations, "hybrid": hybrid,
                                       "out_dir": out_dir},
                     {"variant": 1, "seed": 1, "population": 62, "hybrid": False}, "rta")
    summary, rows, _, _ = _rta(o["scenario_name"], o["windows"], o["window_s"], o["rta0"], o["window_list"],
                               o["variant"], o["seed"], o["population"], o["generations"], o["out_dir"],
                               checkpoint_every=checkpoint_every, resume=resume is not None, max_wall_s=max_wall_s,
                               hybrid=o.get("hybrid", False))
    _print_rta(summary, rows, o["variant"], o["seed"], o["out_dir"])


def _build_windows(window_list, t0, ft0, n_win, width):
    """Arrival windows (flight-time bounds [s]): the explicit START/END UTC
    pairs of ``window_list``, or ``n_win`` contiguous windows of ``width`` s
    centred on the flight time ``ft0``."""
    from flightopt.optimize import rta

    if window_list:
        pairs = []
        for item in window_list.split(","):
            a, _, b = item.strip().partition("/")
            pairs.append((_utc(a, "--window-list start") - t0, _utc(b, "--window-list end") - t0))
        return rta.Windows.explicit(pairs)
    return rta.Windows.contiguous(ft0, n_win, width)


def _rta(scenario_name, windows, window_s, rta0, window_list, variant, seed, population, generations, out_dir,
         ft0=None, checkpoint_every=None, resume=False, max_wall_s=None, hybrid=False):
    """Run the RTA optimiser and write its outputs; ``ft0``: ft_RTA0 [s] if
    already known (the demo passes its CI-optimal plan's flight time, which is
    what rta0 = auto computes). Returns (summary, rows, result, context)."""
    import datetime as _dt
    import os

    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from flightopt import simulate as sim
    from flightopt.optimize import ga, rta
    from flightopt.report import rta_plots
    from flightopt.scenario import load_scenario

    t_wall = __import__("time").perf_counter()
    sc = load_scenario(scenario_name)
    ctx = sim.context(sc)
    t0 = sc.start.time_s
    n_win = windows or sc.rta.windows
    width = window_s or sc.rta.window_s
    rta0_s = rta0 if rta0 is not None else ("auto" if sc.rta.rta0 == "auto" else sc.rta.rta0.timestamp())
    stored = None
    if resume:                       # RTA0, windows and reachability as the interrupted run computed them
        from flightopt import checkpoint as ckpt

        _, stored = ckpt.load(out_dir, "rta")
        ft0 = stored["ft0"]
    if ft0 is None and rta0_s == "auto":
        opt = ga.run(ctx, sc.cost.ci, seed=seed)
        ft0 = sim.simulate(opt.plan(), ctx).time_s
    elif ft0 is None:
        ft0 = (_utc(rta0_s, "--rta0") if isinstance(rta0_s, str) else float(rta0_s)) - t0
    W = _build_windows(window_list, t0, ft0, n_win, width)
    st = rta.RTASettings.variant(variant, population=population,
                                 **({"generations": generations} if generations else {}))
    if stored is not None:
        W = rta.Windows(np.array(stored["windows_lo"]), np.array(stored["windows_hi"]),
                        np.array(stored["lo_closed"]), np.array(stored["hi_closed"]))
        reach = tuple(stored["reach"])
    else:
        reach = rta.reachable_range(ctx, seed)
    with Progress(TextColumn("[bold]RTA[/bold] gen {task.completed}/{task.total}"), BarColumn(),
                  TextColumn("windows filled {task.fields[filled]}/{task.fields[n]}  mean TS fuel {task.fields[fuel]:,.0f} kg"),
                  TimeElapsedColumn(), console=console) as bar:
        task = bar.add_task("rta", total=st.generations, filled=0, n=W.n, fuel=float("nan"))
        res = rta.run(ctx, W, ft0, st, seed=seed, reach=reach,
                      progress=lambda g, f, m: bar.update(task, completed=g, filled=f, fuel=m),
                      checkpoint_dir=out_dir if checkpoint_every else None, checkpoint_every=checkpoint_every or 25,
                      resume=resume,
                      deadline=None if max_wall_s is None else __import__("time").perf_counter() + max_wall_s)
    dp_gain = None
    if hybrid and not res.interrupted:
        from flightopt.optimize import hybrid as hy

        t_dp = __import__("time").perf_counter()
        n_better, saved = hy.refine_windows(ctx, res)
        dp_gain = {"windows_improved": n_better, "fuel_saved_kg": round(saved, 1),
                   "dp_wall_s": round(__import__("time").perf_counter() - t_dp, 3)}
    rows = write_windows(out_dir, ctx, W, [res.plan(k) if res.filled[k] else None for k in range(W.n)],
                         res.ts_fuel, res.ts_time, ["filled" if res.filled[k] else
                                                     ("unreachable" if not res.reachable[k] else "not found")
                                                     for k in range(W.n)])
    rta_plots(res, ft0, os.path.join(out_dir, "objective_space.png"), os.path.join(out_dir, "evolution.png"))
    utc = lambda s: _dt.datetime.fromtimestamp(t0 + s, _dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")  # noqa: E731
    summary = {"scenario": sc.name, "windows": W.n, "filled": int(res.filled.sum()),
               "unreachable": int((~res.reachable).sum()), "not_found": int((res.reachable & ~res.filled).sum()),
               "reachable_flight_time_s": [round(res.reach_range[0], 1), round(res.reach_range[1], 1)],
               "ft_rta0_s": round(ft0, 1), "rta0_utc": utc(ft0), "wall_s": round(__import__("time").perf_counter() - t_wall, 3),
               "search_wall_s": round(res.wall_s, 3), "evaluations": res.evaluations, "seed": seed, "variant": variant,
               "interrupted": res.interrupted, "aircraft": ctx.aircraft.type, "backend": ctx.aircraft.backend,
               "backend_version": ctx.aircraft.backend_version,
               "reachable_utc": [utc(res.reach_range[0]), utc(res.reach_range[1])], "hybrid": dp_gain}
    with open(os.path.join(out_dir, "summary.json"), "w") as fh:
        json.dump(summary, fh, indent=2)
    if checkpoint_every and not res.interrupted:
        from flightopt import checkpoint as ckpt

        ckpt.remove(out_dir)           # finished: nothing to resume
    return summary, rows, res, ctx


def write_windows(out_dir, ctx, W, plans, fuel, time_s, status) -> list:
    """rta_options.csv and plans/ (plan JSON and route GeoJSON per filled
    window) for windows ``W`` (flight-time bounds [s]); returns the rows."""
    import csv as _csv
    import datetime as _dt
    import os

    os.makedirs(os.path.join(out_dir, "plans"), exist_ok=True)
    t0 = ctx.scenario.start.time_s
    ci = ctx.scenario.cost.ci
    utc = lambda s: _dt.datetime.fromtimestamp(t0 + s, _dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")  # noqa: E731
    rows = []
    for k in range(W.n):
        row = {"k": k, "window_start_utc": utc(W.lo[k]), "window_end_utc": utc(W.hi[k])}
        if plans[k] is not None:
            name = f"plans/window_{k:03d}"
            with open(os.path.join(out_dir, name + ".plan.json"), "w") as fh:
                fh.write(plans[k].to_json())
            with open(os.path.join(out_dir, name + ".route.geojson"), "w") as fh:
                json.dump(plans[k].to_geojson(ctx.grid, {"window": k, "fuel_kg": float(fuel[k])}), fh)
            row.update(status=status[k], fuel_kg=round(float(fuel[k]), 1),
                       flight_time_s=round(float(time_s[k]), 1), arrival_utc=utc(time_s[k]),
                       total_cost_kg=round(float(fuel[k] + ci * time_s[k] / 60.0), 1),
                       plan_file=name + ".plan.json")
        else:
            row.update(status=status[k], fuel_kg="", flight_time_s="", arrival_utc="", total_cost_kg="",
                       plan_file="")
        rows.append(row)
    with open(os.path.join(out_dir, "rta_options.csv"), "w", newline="") as fh:
        w = _csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return rows


def _print_rta(summary, rows, variant, seed, out_dir):
    sc_name, W_n = summary["scenario"], summary["windows"]
    utc_lo, utc_hi = summary.get("reachable_utc", ("", ""))
    table = Table(title=f"{sc_name}: RTA options (RTA0 {summary['rta0_utc']}, variant {variant}, seed {seed})")
    for col in ("k", "window (UTC)", "status", "arrival", "fuel kg", "TC kg"):
        table.add_column(col, justify="right")
    for r_ in rows:
        table.add_row(str(r_["k"]), f"{r_['window_start_utc'][11:19]}-{r_['window_end_utc'][11:19]}", r_["status"],
                      r_["arrival_utc"][11:19] if r_["arrival_utc"] else "",
                      f"{r_['fuel_kg']:,.0f}" if r_["fuel_kg"] != "" else "",
                      f"{r_['total_cost_kg']:,.0f}" if r_["total_cost_kg"] != "" else "")
    console.print(table)
    if summary["unreachable"]:
        lo_r, hi_r = summary["reachable_flight_time_s"]
        console.print(f"{summary['unreachable']} window(s) unreachable: achievable flight times "
                      f"{lo_r:,.0f}-{hi_r:,.0f} s (arrival {utc_lo} .. {utc_hi})")
    if summary.get("hybrid"):
        h = summary["hybrid"]
        console.print(f"GA + DP: {h['windows_improved']} window(s) improved by the DP routes, "
                      f"{h['fuel_saved_kg']:,.0f} kg in all ({h['dp_wall_s']:.1f} s)")
    console.print(f"{summary['filled']}/{W_n} windows filled; {summary['evaluations']:,} plans in "
                  f"{summary['wall_s']:.1f} s" + (" (interrupted: the TS so far is written)" if summary["interrupted"]
                                                 else ""))
    console.print(f"wrote {out_dir}/")


@cli.group(cls=_Group)
def experiment():
    """Long experiments (many optimisations); tables in markdown and CSV."""


@experiment.command("ga")
@click.option("--scenario", "scenario_name", required=True, help=SCENARIO_HELP)
@click.option("--cis", default="0,10,30,50,100,999", show_default=True, help="Cost indices [kg/min], comma-separated.")
@click.option("--runs", type=click.IntRange(1, 1000), default=10, show_default=True, help="Runs (seeds 1..N) per CI.")
@click.option("--policies", default="ncfp", show_default=True, help="Policies, comma-separated (ncfp,cfp).")
@click.option("--generations", type=click.IntRange(1, 100_000), default=500, show_default=True, help="GA generations.")
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False), help="Output folder.")
def experiment_ga(scenario_name, cis, runs, policies, generations, out_dir):
    """The thesis' GA experiment: for each CI and policy, RUNS optimisations
    with seeds 1..RUNS; per CI the optimum total costs, their spread
    (max - min, % of min) and the mean wall time. Writes ga_experiment.csv and
    ga_experiment.md. Each finished run is journaled in OUT/runs.jsonl: the
    same command again (e.g. after a kill) reuses them.

    Example: flightopt experiment ga --scenario demo --cis 0,30,999 --runs 10 --out exp/
    """
    import csv as _csv
    import os

    from flightopt import simulate as sim
    from flightopt.optimize import ga
    from flightopt.scenario import load_scenario

    try:
        ci_list = [float(x) for x in cis.split(",") if x.strip()]
    except ValueError:
        from flightopt.errors import ScenarioError

        raise ScenarioError(f"--cis {cis!r}: need comma-separated numbers in 0..999") from None
    pols = [p.strip() for p in policies.split(",") if p.strip()]
    for p in pols:
        if p not in ("ncfp", "cfp"):
            from flightopt.errors import ScenarioError

            raise ScenarioError(f"--policies: {p!r} is not one of ncfp, cfp")
    from flightopt import checkpoint as ckpt

    sc = load_scenario(scenario_name)
    os.makedirs(out_dir, exist_ok=True)
    journal = ckpt.Journal(out_dir, ckpt.fingerprint(kind="experiment ga", scenario=sc.model_dump(mode="json"),
                                                     generations=generations))
    rows = []
    from rich.progress import Progress

    stopped = False
    with Progress(console=console) as bar:
        task = bar.add_task("experiment", total=len(ci_list) * len(pols) * runs)
        for pol in pols:
            ctx = None
            for ci in ci_list:
                for seed in range(1, runs + 1):
                    key = f"{pol}|{ci:g}|{seed}"
                    row = journal.get(key)
                    if row is None:
                        ctx = ctx or sim.context(sc, policy=pol)
                        r = ga.run(ctx, ci, ga.GASettings(generations=generations, policy=pol), seed=seed)
                        row = {"policy": pol, "ci": ci, "seed": seed, "total_cost_kg": r.best_cost,
                               "valid": r.best_valid, "wall_s": r.wall_s, "route": r.plan().route_string(ctx.grid),
                               "interrupted": r.interrupted}
                        if not r.interrupted:
                            journal.add(key, row)
                    rows.append(row)
                    bar.advance(task)
                    r_interrupted = row["interrupted"]
                    if r_interrupted:       # Ctrl-C: keep what is done, write the tables, stop
                        stopped = True
                        break
                if stopped:
                    break
            if stopped:
                break
    with open(os.path.join(out_dir, "ga_runs.csv"), "w", newline="") as fh:
        w = _csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    summary = []
    for pol in pols:
        for ci in ci_list:
            tc = np.array([r["total_cost_kg"] for r in rows if r["policy"] == pol and r["ci"] == ci])
            wall = np.array([r["wall_s"] for r in rows if r["policy"] == pol and r["ci"] == ci])
            if tc.size == 0:
                continue
            summary.append({"policy": pol, "ci": ci, "runs": tc.size, "best_tc_kg": tc.min(), "worst_tc_kg": tc.max(),
                            "mean_tc_kg": tc.mean(), "spread_pct": (tc.max() - tc.min()) / tc.min() * 100.0,
                            "mean_wall_s": wall.mean()})
    with open(os.path.join(out_dir, "ga_experiment.csv"), "w", newline="") as fh:
        w = _csv.DictWriter(fh, fieldnames=list(summary[0]))
        w.writeheader()
        w.writerows(summary)
    md = ["| policy | CI | runs | best TC (kg) | worst TC (kg) | spread (%) | mean wall (s) |",
          "| --- | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for s_ in summary:
        md.append(f"| {s_['policy']} | {s_['ci']:g} | {s_['runs']} | {s_['best_tc_kg']:,.0f} | {s_['worst_tc_kg']:,.0f} "
                  f"| {s_['spread_pct']:.3f} | {s_['mean_wall_s']:.1f} |")
    with open(os.path.join(out_dir, "ga_experiment.md"), "w") as fh:
        fh.write("\n".join(md) + "\n")
    table = Table(title=f"GA experiment: {sc.name}")
    for col in ("policy", "CI", "runs", "best TC kg", "worst TC kg", "spread %", "mean wall s"):
        table.add_column(col, justify="right")
    for s_ in summary:
        table.add_row(s_["policy"], f"{s_['ci']:g}", str(s_["runs"]), f"{s_['best_tc_kg']:,.0f}",
                      f"{s_['worst_tc_kg']:,.0f}", f"{s_['spread_pct']:.3f}", f"{s_['mean_wall_s']:.1f}")
    console.print(table)
    console.print(f"wrote {out_dir}/ga_experiment.md, ga_experiment.csv, ga_runs.csv"
                  + (" (interrupted: the runs done so far)" if stopped else ""))


def _mean_pos(a) -> float:
    a = np.asarray(a, dtype=float)
    a = a[a > 0]
    return float(a.mean()) if a.size else float("nan")


@experiment.command("rta")
@click.option("--scenario", "scenario_name", required=True, help=SCENARIO_HELP)
@click.option("--variants", default="1-7", show_default=True, help="Variants: a range 1-7 or a list 1,3.")
@click.option("--runs", type=click.IntRange(1, 1000), default=10, show_default=True, help="Runs (seeds 1..N) per variant.")
@click.option("--generations", type=click.IntRange(1, 100_000), default=None, help="Generations (default: the variant's).")
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False), help="Output folder.")
def experiment_rta(scenario_name, variants, runs, generations, out_dir):
    """The thesis' RTA experiment: for each variant, RUNS runs (seeds 1..RUNS)
    on the scenario's windows around the CI-optimal arrival; per variant the
    generation of the first solution per window, the fuel gap of the final
    plans to the best plan found for the window over all runs (kg and %), the
    generations needed to come within 1 %, 0.1 %, 100 kg and 50 kg of the final
    fuel, and the wall time. Writes rta_experiment.md/.csv and rta_runs.csv.
    Finished runs are journaled in OUT/runs.jsonl and reused by the same
    command again (e.g. after a kill).

    Example: flightopt experiment rta --scenario demo --variants 1,3 --runs 10 --out exp/
    """
    import csv as _csv
    import os

    from rich.progress import Progress

    from flightopt import simulate as sim
    from flightopt.errors import ScenarioError
    from flightopt.optimize import ga, rta
    from flightopt.scenario import load_scenario

    try:
        if "-" in variants:
            a, b = variants.split("-")
            vlist = list(range(int(a), int(b) + 1))
        else:
            vlist = [int(x) for x in variants.split(",") if x.strip()]
    except ValueError:
        raise ScenarioError(f"--variants {variants!r}: need a range like 1-7 or a list like 1,3") from None
    for v in vlist:
        if v not in rta.VARIANTS:
            raise ScenarioError(f"--variants: {v} is not one of 1..7")
    sc = load_scenario(scenario_name)
    ctx = sim.context(sc)
    ft0 = sim.simulate(ga.run(ctx, sc.cost.ci, seed=1).plan(), ctx).time_s
    W = rta.Windows.contiguous(ft0, sc.rta.windows, sc.rta.window_s)
    reach = rta.reachable_range(ctx, 1)
    from types import SimpleNamespace

    from flightopt import checkpoint as ckpt

    os.makedirs(out_dir, exist_ok=True)
    journal = ckpt.Journal(out_dir, ckpt.fingerprint(kind="experiment rta", scenario=sc.model_dump(mode="json"),
                                                     generations=generations, ft0=ft0, reach=list(reach)))
    results = {}
    stopped = False
    with Progress(console=console) as bar:
        task = bar.add_task("experiment", total=len(vlist) * runs)
        for v in vlist:
            st = rta.RTASettings.variant(v, **({"generations": generations} if generations else {}))
            results[v] = []
            for seed in range(1, runs + 1):
                key = f"{v}|{seed}"
                rec = journal.get(key)
                if rec is None:
                    r = rta.run(ctx, W, ft0, st, seed=seed, reach=reach)
                    if not r.interrupted:
                        journal.add(key, {"ts_fuel": r.ts_fuel.tolist(), "first_found": r.first_found.tolist(),
                                          "history": np.array(r.history).tolist(), "wall_s": r.wall_s})
                else:                     # a finished run of an earlier, killed invocation
                    tf = np.array([np.inf if x is None else x for x in rec["ts_fuel"]], dtype=float)
                    r = SimpleNamespace(ts_fuel=tf, filled=np.isfinite(tf), first_found=np.array(rec["first_found"]),
                                        history=[np.array(h, dtype=float) for h in rec["history"]],
                                        wall_s=rec["wall_s"], interrupted=False)
                results[v].append(r)
                bar.advance(task)
                if r.interrupted:
                    stopped = True
                    break
            if stopped:
                break
    allf = np.array([r.ts_fuel for rs in results.values() for r in rs])
    best = np.min(allf, axis=0)
    run_rows, rows = [], []
    for v, rs in results.items():
        gaps, firsts, walls, g1, g01, g100, g50 = [], [], [], [], [], [], []
        for seed, r in enumerate(rs, start=1):
            with np.errstate(invalid="ignore"):
                gap = r.ts_fuel - best
            gaps.append(gap)
            firsts.append(r.first_found)
            walls.append(r.wall_s)
            h = np.array(r.history) if r.history else np.full((1, W.n), np.inf)
            final = r.ts_fuel
            for thr, acc in ((lambda f: 0.01 * f, g1), (lambda f: 0.001 * f, g01), (lambda f: 100.0, g100),
                             (lambda f: 50.0, g50)):
                with np.errstate(invalid="ignore"):
                    ok = (h <= (final + thr(final))[None, :]) & np.isfinite(final)[None, :]
                acc.append(np.where(ok.any(axis=0), np.argmax(ok, axis=0) + 1, -1))
            run_rows.append({"variant": v, "seed": seed, "filled": int(r.filled.sum()), "wall_s": round(r.wall_s, 3),
                             "max_gap_kg": float(np.nanmax(np.where(np.isfinite(gap), gap, np.nan))),
                             "mean_fuel_kg": float(np.mean(r.ts_fuel[r.filled]))})
        gaps = np.array(gaps)
        finite = np.isfinite(gaps)
        if not finite.any():
            finite = np.zeros_like(finite)
            gaps = np.zeros_like(gaps)
            finite[...] = True
        with np.errstate(invalid="ignore"):
            gpct = gaps / best * 100.0
        fr = np.array(firsts, dtype=float)
        fr[fr < 0] = np.nan
        stat = lambda a: (float(np.nanmin(a)), float(np.nanmax(a)), float(np.nanmean(a)))  # noqa: E731
        rows.append({"variant": v, "runs": len(rs), "filled_min": int(min(r.filled.sum() for r in rs)),
                     "first_gen_min": stat(fr)[0], "first_gen_max": stat(fr)[1], "first_gen_mean": stat(fr)[2],
                     "gap_kg_min": float(gaps[finite].min()), "gap_kg_max": float(gaps[finite].max()),
                     "gap_kg_mean": float(gaps[finite].mean()), "gap_pct_max": float(gpct[finite].max()),
                     "gap_pct_mean": float(gpct[finite].mean()),
                     "gen_1pct_mean": _mean_pos(g1), "gen_0p1pct_mean": _mean_pos(g01),
                     "gen_100kg_mean": _mean_pos(g100), "gen_50kg_mean": _mean_pos(g50),
                     "wall_s_mean": float(np.mean(walls))})
    with open(os.path.join(out_dir, "rta_runs.csv"), "w", newline="") as fh:
        w = _csv.DictWriter(fh, fieldnames=list(run_rows[0]))
        w.writeheader()
        w.writerows(run_rows)
    with open(os.path.join(out_dir, "rta_experiment.csv"), "w", newline="") as fh:
        w = _csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    md = ["| variant | runs | min filled | first solution gen (min/max/mean) | gap to best kg (min/max/mean) "
          "| gap max % | gen to 1 % / 0.1 % / +100 kg / +50 kg | wall s |",
          "| ---: | ---: | ---: | --- | --- | ---: | --- | ---: |"]
    for r_ in rows:
        md.append(f"| {r_['variant']} | {r_['runs']} | {r_['filled_min']} | {r_['first_gen_min']:.0f} / "
                  f"{r_['first_gen_max']:.0f} / {r_['first_gen_mean']:.1f} | {r_['gap_kg_min']:.0f} / "
                  f"{r_['gap_kg_max']:.0f} / {r_['gap_kg_mean']:.1f} | {r_['gap_pct_max']:.3f} | "
                  f"{r_['gen_1pct_mean']:.0f} / {r_['gen_0p1pct_mean']:.0f} / {r_['gen_100kg_mean']:.0f} / "
                  f"{r_['gen_50kg_mean']:.0f} | {r_['wall_s_mean']:.1f} |")
    with open(os.path.join(out_dir, "rta_experiment.md"), "w") as fh:
        fh.write("\n".join(md) + "\n")
    table = Table(title=f"RTA experiment: {sc.name}, {W.n} windows")
    for col in ("variant", "runs", "first gen max", "gap max kg", "gap max %", "gap mean kg", "wall s"):
        table.add_column(col, justify="right")
    for r_ in rows:
        table.add_row(str(r_["variant"]), str(r_["runs"]), f"{r_['first_gen_max']:.0f}", f"{r_['gap_kg_max']:.0f}",
                      f"{r_['gap_pct_max']:.3f}", f"{r_['gap_kg_mean']:.1f}", f"{r_['wall_s_mean']:.1f}")
    console.print(table)
    console.print(f"wrote {out_dir}/rta_experiment.md, rta_experiment.csv, rta_runs.csv"
                  + (" (interrupted: the runs done so far)" if stopped else ""))


# ---------------------------------------------------------------- demo
# ---------------------------------------------------------------- recorded tracks
@cli.group(cls=_Group)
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


def _reference(track_file, aircraft, scenario_name, ci, seed, out_dir, runs=None, generations=None,
               quiet=False) -> dict:
    """Reference plan of a recorded track vs the optimum: compute and write everything."""
    import os

    from rich.progress import Progress

    from flightopt import tracks
    from flightopt.optimize import reference as R
    from flightopt.optimize.outputs import cruise_wind
    from flightopt.report import comparison_profile, route_map
    from flightopt.scenario import load_scenario
    from flightopt.units import NM

    tr = tracks.clean(tracks.read(track_file))
    i0, i1 = tracks.cut_points(tr)
    route = tracks.reference_route(tr, i0, i1)
    base = load_scenario(scenario_name) if scenario_name else None
    sc, mass = R.track_scenario(tr, i0, i1, base, aircraft)
    ci = sc.cost.ci if ci is None else ci
    os.makedirs(out_dir, exist_ok=True)
    with Progress(console=console, disable=quiet) as bar:
        t_ref = bar.add_task("reference plan (speed-only GA, 5 runs)", total=R.REFERENCE_RUNS * (
            (generations or R.REFERENCE_GA["generations"]) + 1))
        ref = R.reference_plan(sc, route, ci, seed=seed, runs=runs or R.REFERENCE_RUNS, generations=generations,
                               progress=lambda r, g, c: bar.advance(t_ref))
        t_opt = bar.add_task("optimum (GA on the routing grid)", total=(generations or 500) + 1)
        ctx, res, opt = R.optimum(sc, ci, seed=seed, generations=generations,
                                  progress=lambda g, c, v: bar.advance(t_opt))
    dev = tracks.max_deviation_nm(tr, i0, i1, route.lat, route.lon)
    rec_time = float(tr.time_s[i1] - tr.time_s[i0])
    comp = {"track": os.path.basename(track_file), "scenario": sc.name, "aircraft": sc.aircraft.type,
            "backend": ctx.aircraft.backend, "ci": ci, "seed": seed,
            "reference": R.summary(ref.result), "optimized": R.summary(opt),
            "reduction_pct": round(R.reduction_pct(ref.result.total_cost_kg, opt.total_cost_kg), 3),
            "fuel_reduction_pct": round(R.reduction_pct(ref.result.fuel_kg, opt.fuel_kg), 3),
            "recorded_flight_time_s": round(rec_time, 1),
            "mass": {"start_mass_kg": round(ctx.mass_kg), "fuel_on_board_kg": round(ctx.fuel_kg), **mass},
            "reference_runs_total_cost_kg": [round(c, 1) for c in ref.runs],
            "reference_route": {"waypoints": len(route.lat), "max_track_deviation_nm": round(dev, 3),
                                "cruise_alt_ft": list(route.cruise_alt_ft),
                                "recorded_steps": [{"fl": s["fl"], "time_utc": s["time_utc"]} for s in route.steps]},
            "cut_points": {"climb": {"index": i0, "time_utc": tracks._iso(tr.time_s[i0])},
                           "descent": {"index": i1, "time_utc": tracks._iso(tr.time_s[i1])}},
            "cleaning": list(tr.report),
            "weather_note": "the scenario's forecast (wk24: the stand-in GFS field of 2011-01-15, not the weather of "
                            "the recorded day): reference and optimum fly the same weather, the recorded flight did "
                            "not, so the simulated times differ from the recorded one",
            "wall_s": round(ref.wall_s, 1)}
    with open(os.path.join(out_dir, "reference_plan.json"), "w") as fh:
        json.dump(R.route_json(route, ref.plan, sc, ref.result, ci), fh, indent=2)
    with open(os.path.join(out_dir, "optimized_plan.json"), "w") as fh:
        fh.write(res.plan().to_json())
    with open(os.path.join(out_dir, "comparison.json"), "w") as fh:
        json.dump(comp, fh, indent=2, default=float)
    fmt_t = hours_minutes
    md = [f"# {comp['track']}: reference plan vs optimum (CI {ci:g})", "",
          f"Scenario `{sc.name}`, aircraft {sc.aircraft.type} ({ctx.aircraft.backend}), seed {seed}; start mass "
          f"{ctx.mass_kg:,.0f} kg with {ctx.fuel_kg:,.0f} kg fuel ({mass['rule']}).", "",
          "| plan | fuel (kg) | time | total cost (kg) |", "| --- | ---: | ---: | ---: |",
          f"| reference (recorded route and levels, speeds optimised) | {ref.result.fuel_kg:,.0f} | "
          f"{fmt_t(ref.result.time_s)} | {ref.result.total_cost_kg:,.0f} |",
          f"| optimum (routing grid, GA) | {opt.fuel_kg:,.0f} | {fmt_t(opt.time_s)} | {opt.total_cost_kg:,.0f} |", "",
          f"Total-cost reduction: **{comp['reduction_pct']:.2f} %** (fuel {comp['fuel_reduction_pct']:.2f} %). "
          f"Recorded flight time 10,000 ft -> 10,000 ft: {fmt_t(rec_time)}.", "",
          f"Reference route: {len(route.lat)} waypoints, every cleaned track point within {dev:.2f} NM; cruise "
          f"levels {', '.join(f'FL{a // 100}' for a in route.cruise_alt_ft)} (recorded steps "
          f"{' -> '.join('FL' + str(s['fl']) for s in route.steps)}).", "",
          "Cleaning: " + "; ".join(f"{r['rule']}: {r['count']} {r['action']}" for r in tr.report) + ".", "",
          comp["weather_note"] + "."]
    with open(os.path.join(out_dir, "comparison.md"), "w") as fh:
        fh.write("\n".join(md) + "\n")
    g = ctx.grid
    la_o, lo_o = res.plan().lateral.latlon(g)
    routes = [("recorded track", tr.lat[i0:i1 + 1], np.asarray(tracks.geo.unwrap_lon(tr.lon[i0:i1 + 1])),
               {"color": "0.5", "lw": 1.0}),
              ("reference plan", route.lat, route.lon, {"color": "tab:blue", "lw": 1.6}),
              ("optimum", la_o, lo_o, {"color": "tab:red", "lw": 2.0})]
    alt = max(set(res.plan().vertical.cruise_alt_ft), key=res.plan().vertical.cruise_alt_ft.count)
    route_map(g, routes, os.path.join(out_dir, "map.png"), wind=cruise_wind(ctx, alt),
              title=f"{comp['track']}: recorded, reference and optimum (CI {ci:g}), wind at FL{alt // 100}")
    d = tr.along_track_m()
    comparison_profile(((d[i0:i1 + 1] - d[i0]) / NM, tr.alt_ft[i0:i1 + 1]), ref.result, opt,
                       os.path.join(out_dir, "profile.png"), f"{comp['track']}: vertical profiles (CI {ci:g})")
    return comp


@cli.command("reference")
@click.option("--track", "track_file", required=True, type=click.Path(dir_okay=False),
              help="Recorded track file (Flightradar24 JSON, CSV, OpenSky/traffic CSV or parquet).")
@click.option("--aircraft", default=None, help="ICAO type (default: the track's, e.g. A343).")
@click.option("--scenario", "scenario_name", default=None,
              help="Scenario for mass, weather, grid and CI (e.g. wk24); its endpoints are replaced by the "
                   "track's 10,000 ft points. Default: the embedded forecast and a mass from the recorded time.")
@click.option("--ci", type=click.FloatRange(0, 999), default=None, help="Cost index [kg/min] (default: the scenario's, 30).")
@click.option("--seed", type=int, default=1, show_default=True, help="Random seed (same seed, same result).")
@click.option("--generations", type=click.IntRange(1, 100_000), default=None,
              help="GA generations for both searches (default: 300 for the reference, 500 for the optimum).")
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False), help="Output folder.")
def reference_cmd(track_file, aircraft, scenario_name, ci, seed, generations, out_dir):
    """How much would the optimum have saved? Builds the reference plan of a
    recorded flight (cut at its 10,000 ft points; route within 5 NM of the
    track; the recorded cruise levels; speeds optimised: population 30, 300
    generations, best of 5 runs) and the optimum on the routing grid with the
    same mass, weather and cost index, and compares their total costs
    (fuel [kg] + CI [kg/min] x time [min]). Writes reference_plan.json,
    optimized_plan.json, comparison.json, comparison.md, map.png, profile.png.

    Example: flightopt reference --track src/flightopt/data/fr24_wk24_lszh_mmun_20240406.json
    --aircraft A343 --scenario wk24 --ci 30 --out ref/
    """
    c = _reference(track_file, aircraft, scenario_name, ci, seed, out_dir, generations=generations)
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


@cli.command("demo")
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
    import os
    import time as _time

    from flightopt.optimize.outputs import cruise_wind
    from flightopt.plan import FlightPlan
    from flightopt.report import route_map
    from flightopt.report.html import demo_report
    from flightopt.scenario import load_scenario

    t_all = _time.perf_counter()
    wall = {}
    sc = load_scenario("demo")
    console.rule(f"flightopt demo: {sc.description}")
    t = _time.perf_counter()
    opt = _optimize("demo", 30.0, 1, 30, 500, "ncfp", os.path.join(out_dir, "optimize"))
    wall["optimisation"] = _time.perf_counter() - t
    console.print(f"CI 30 optimum: {opt['total_cost_kg']:,.0f} kg total cost, "
                  f"{opt['improvement_pct']:.2f} % below the great circle")
    console.rule("31 RTA windows of 20 s around the optimum's arrival")
    t = _time.perf_counter()
    rta_s, rows, res, ctx = _rta("demo", None, None, None, None, 1, 1, 62, None, os.path.join(out_dir, "rta"),
                                 ft0=float(opt["time_s"]))
    wall["RTA optimisation"] = _time.perf_counter() - t
    t = _time.perf_counter()
    g = ctx.grid
    plan = FlightPlan.load(os.path.join(out_dir, "optimize", "plan.json"))
    from flightopt.optimize import dp

    cert = dp.solve(ctx, plan.vertical, ci=30.0)       # the exact route for the optimum's vertical plan
    wall["DP certificate"] = _time.perf_counter() - t
    t = _time.perf_counter()
    routes = []
    for r in rows:
        if r["status"] == "filled":
            p = res.plan(r["k"])
            r["route"] = p.route_string(g)
            la, lo = p.lateral.latlon(g)
            routes.append((None, la, lo, {"color": "tab:orange", "lw": 0.8, "alpha": 0.6}))
    if routes:
        routes[0] = ("RTA-window plans",) + routes[0][1:]
    la, lo = plan.lateral.latlon(g)
    routes.append(("CI-30 optimum", la, lo, {"color": "tab:red", "lw": 2.2}))
    alts = plan.vertical.cruise_alt_ft
    main_alt = max(set(alts), key=alts.count)
    map_png = os.path.join(out_dir, "map.png")
    route_map(g, routes, map_png, wind=cruise_wind(ctx, main_alt),
              title=f"demo: CI-30 optimum and the {rta_s['filled']} RTA-window plans, wind at FL{main_alt // 100}")
    forecast = sc.load_weather(g).info()
    images = {f"map: routing grid outline, orthodrome, CI-30 optimum, RTA-window routes, wind at FL{main_alt // 100}":
              map_png,
              "profile: altitude and speeds of the CI-30 optimum (TOC, EOC, TOD marked)":
              os.path.join(out_dir, "optimize", "profile.png"),
              "GA convergence (best and median total cost per generation)":
              os.path.join(out_dir, "optimize", "convergence.png"),
              "RTA: fuel of the tentative solution per window over the generations":
              os.path.join(out_dir, "rta", "evolution.png"),
              "RTA: objective space of the last population with the window bands":
              os.path.join(out_dir, "rta", "objective_space.png")}
    images = {k: v for k, v in images.items() if os.path.exists(v)}
    wall["maps and report"] = _time.perf_counter() - t
    wall["total"] = _time.perf_counter() - t_all
    report = demo_report(os.path.join(out_dir, "report.html"), scenario=sc, ctx=ctx, opt=opt, rta_summary=rta_s,
                         rta_rows=rows, images=images, forecast=forecast, wall=wall,
                         dp=None if cert.plan is None else {"fuel_kg": cert.fuel_kg, "time_s": cert.time_s,
                                                             "total_cost_kg": cert.total_cost_kg,
                                                             "certified": cert.certified})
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


from flightopt.cli import batching  # noqa: E402,F401  (registers `batch` and `bench batch`)
from flightopt.cli import reference_exp  # noqa: E402,F401  (registers `experiment reference`)


def main(argv=None):
    """Console-script entry point."""
    try:
        cli.main(args=argv, prog_name="flightopt", standalone_mode=True)
    except SystemExit as e:
        sys.exit(e.code)


if __name__ == "__main__":
    main()
from flightopt.cli import dp_cmds  # noqa: E402,F401  (registers `dp`, `bench dp` and `experiment gap`)
