"""``flightopt aircraft``: performance models and the flight envelope."""

from __future__ import annotations

import json

import click
from rich.table import Table

from flightopt.cli._helpers import FINITE, Group, backend_options, console, with_options


@click.group(cls=Group)
def aircraft():
    """Aircraft performance models (Poll-Schumann, OpenAP, BADA 4) and the flight envelope."""


def _load_ac(type_, backend, bada_path, bada_version):
    from flightopt import aircraft as acmod

    return acmod.load(type_, backend, path=bada_path, bada_version=bada_version)


@aircraft.command("info")
@click.argument("type_")
@backend_options
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
def aircraft_info(type_, backend, bada_path, bada_version, as_json):
    """Masses (kg), VMO (kt CAS), MMO, maximum altitude (ft), wing area and engines of TYPE.

    Example: flightopt aircraft info B77W
    """
    info = _load_ac(type_, backend, bada_path, bada_version).info()
    if _show(info, as_json, f"{info['type']}: {info['name']}", ("type", "name", "notes")):
        return
    for n in info["notes"]:
        console.print(f"note: {n}")


def _show(d: dict, as_json: bool, title: str, skip: tuple) -> bool:
    """``d`` as JSON, or as a two-column table without the ``skip`` keys (None
    shown as an empty envelope); True when printed as JSON."""
    if as_json:
        click.echo(json.dumps(d, indent=2))
        return True
    table = Table(title=title, show_header=False)
    for k, v in d.items():
        if k not in skip:
            table.add_row(k, "none (empty envelope)" if v is None else _num(v))
    console.print(table)
    return False


def _num(v) -> str:
    if isinstance(v, float):
        return f"{v:,.0f}" if abs(v) >= 1000 else f"{v:.4g}"
    return str(v)


POINT_OPTS = [
    click.option("--mass-kg", type=FINITE, required=True, help="Gross mass [kg]."),
    click.option("--alt-ft", type=FINITE, required=True, help="Pressure altitude [ft]."),
    click.option("--mach", type=FINITE, required=True, help="Mach number."),
    click.option("--isa-dev", type=FINITE, default=0.0, show_default=True, help="Temperature deviation from ISA [K]."),
]


@aircraft.command("point")
@click.argument("type_")
@with_options(POINT_OPTS)
@backend_options
@click.option("--json", "as_json", is_flag=True, help="Print JSON (backend, drag_n, thrust_mcmb_n, thrust_mcrz_n, "
              "thrust_idle_n, fuel_flow_kgh, specific_range_nm_per_kg, ceiling_ft, mach_min, mach_max).")
def aircraft_point(type_, mass_kg, alt_ft, mach, isa_dev, backend, bada_path, bada_version, as_json):
    """Performance at one point: drag (N), thrust at MCMB/MCRZ/IDLE (N),
    level-flight fuel flow (kg/h), specific range (NM/kg), the ceiling (ft) at
    that mass and Mach, and the valid Mach range at that altitude.

    Example: flightopt aircraft point B77W --mass-kg 300000 --alt-ft 35000 --mach 0.84
    """
    from flightopt import aircraft as acmod

    d = acmod.point_performance(_load_ac(type_, backend, bada_path, bada_version), mass_kg, alt_ft, mach, isa_dev)
    _show(d, as_json, f"{d['type']} ({d['backend']}, {d['backend_version']})", ("type", "backend", "backend_version"))


@aircraft.command("compare")
@click.argument("type_")
@with_options(POINT_OPTS)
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
            rows.append(acmod.point_performance(acmod.load(type_, b), mass_kg, alt_ft, mach, isa_dev))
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
@click.option("--mass-kg", type=FINITE, required=True, help="Gross mass [kg].")
@click.option("--png", type=click.Path(dir_okay=False, writable=True), required=True, help="Output image.")
@backend_options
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
