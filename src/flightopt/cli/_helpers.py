"""What the command modules share: the consoles, the error-handling group,
the RESULT line, common options and the rich rendering of workflow progress."""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import click
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

from flightopt import backends
from flightopt.errors import FlightoptError

console = Console()
err_console = Console(stderr=True)

class FiniteFloatRange(click.FloatRange):
    """click's FloatRange that also refuses NaN and infinity (click lets NaN
    through every range check)."""

    def convert(self, value, param, ctx):  # noqa: ANN001, ANN201
        rv = super().convert(value, param, ctx)
        if not math.isfinite(rv):
            self.fail(f"{value!r} is not a finite number.", param, ctx)
        return rv


class FiniteFloat(click.types.FloatParamType):
    """click's FLOAT that refuses NaN and infinity."""

    def convert(self, value, param, ctx):  # noqa: ANN001, ANN201
        rv = super().convert(value, param, ctx)
        if not math.isfinite(rv):
            self.fail(f"{value!r} is not a finite number.", param, ctx)
        return rv


FINITE = FiniteFloat()               # any finite float

SCENARIO_HELP = "Bundled scenario name (demo, aal107, swr40, tsc601, wk24) or path to a scenario TOML file."


# click >= 8.2 signals "a group called without a command" as a usage error of its own
_NO_ARGS_IS_HELP = getattr(click.exceptions, "NoArgsIsHelpError", ())


class Group(click.Group):
    """A click group that turns flightopt errors into one line and exit code 2."""

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):  # noqa: ANN001
        """Click's usage errors (unknown option, bad value, missing argument)
        as one ``error:`` line and a hint naming the command's --help, exit 2
        (click itself prints a usage block, a 'Try' line and the error)."""
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, standalone_mode, **extra)
        try:
            rv = super().main(args, prog_name, complete_var, False, **extra)
        except click.UsageError as e:
            if isinstance(e, _NO_ARGS_IS_HELP):          # a group called bare: its help, as click shows it
                e.show()
                sys.exit(e.exit_code)
            path = e.ctx.command_path if e.ctx is not None else (prog_name or "flightopt")
            click.echo(f"error: {e.format_message()}", err=True)
            click.echo(f"hint: {path} --help", err=True)
            sys.exit(2)
        except click.ClickException as e:
            click.echo(f"error: {e.format_message()}", err=True)
            sys.exit(e.exit_code)
        except click.Abort:
            click.echo("interrupted", err=True)
            sys.exit(130)
        sys.exit(rv if isinstance(rv, int) else 0)

    def invoke(self, ctx: click.Context) -> Any:
        try:
            return super().invoke(ctx)
        except FlightoptError as e:
            click.echo(f"error: {e}", err=True)
            ctx.exit(2)
        except OSError as e:              # an output folder or file that cannot be made or written
            where = e.filename if e.filename is not None else "file system"
            click.echo(f"error: {where}: {e.strerror or e}", err=True)
            ctx.exit(2)
        except RecursionError:
            click.echo("error: input nested too deeply", err=True)
            ctx.exit(2)
        except KeyboardInterrupt:
            click.echo("interrupted", err=True)
            ctx.exit(130)


def result_line(d: dict, keys) -> None:
    """The benchmark's closing line: ``RESULT key=value ...`` (floats to 4 significant digits)."""
    parts = []
    for k in keys:
        v = d[k]
        parts.append(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}")
    click.echo("RESULT " + " ".join(parts))


def with_options(opts: list) -> Callable:
    """Apply a list of click options in the order listed."""
    def deco(f):
        for o in reversed(opts):
            f = o(f)
        return f
    return deco


RESUMABLE = [
    click.option("--out", "out_dir", default=None, type=click.Path(file_okay=False), help="Output folder."),
    click.option("--checkpoint-every", type=click.IntRange(1, 100_000), default=25, show_default=True,
                 help="Write OUT/checkpoint.npz every N generations (atomically)."),
    click.option("--resume", default=None, type=click.Path(file_okay=False),
                 help="Continue the run whose output folder is DIR from its last checkpoint."),
    click.option("--max-wall-s", type=FiniteFloatRange(min=0.0), default=None,
                 help="Stop after this many seconds [s]; the best results so far are written."),
    click.option("--force", is_flag=True, help="Replace the flightopt outputs of an earlier run in OUT (a folder "
                 "holding files is refused otherwise).")]
resumable = with_options(RESUMABLE)

BACKEND_OPTS = [
    click.option("--backend", type=click.Choice(list(backends.NAMES)), default=None,
                 help="Performance model (default: Poll-Schumann when it covers the type, else OpenAP; "
                      "bada4: TYPE is the BADA 4 aircraft name, e.g. Dummy-TWIN)."),
    click.option("--bada-path", type=click.Path(file_okay=False), default=None,
                 help="Folder holding your BADA 4 version folders (default: pyBADA's DUMMY data)."),
    click.option("--bada-version", default="DUMMY", show_default=True,
                 help="BADA 4 version folder (4.2, 4.3, DUMMY)."),
]
backend_options = with_options(BACKEND_OPTS)


def _columns(kind: str) -> tuple:
    if kind == "ga":
        return (TextColumn("[bold]GA[/bold] gen {task.completed}/{task.total}"), BarColumn(),
                TextColumn("best TC {task.fields[best]:,.0f} kg  valid {task.fields[valid]:.0%}"),
                TimeElapsedColumn())
    if kind == "rta":
        return (TextColumn("[bold]RTA[/bold] gen {task.completed}/{task.total}"), BarColumn(),
                TextColumn("windows filled {task.fields[filled]}/{task.fields[n]}  mean TS fuel "
                           "{task.fields[fuel]:,.0f} kg"), TimeElapsedColumn())
    if kind == "certify":
        return (TextColumn("[bold]certify[/bold] (exact search of the space around the plan)"), BarColumn(),
                TextColumn("best TC {task.fields[best]:,.0f} kg"), TimeElapsedColumn())
    if kind == "polish-rta":
        return (TextColumn("[bold]local search[/bold] windows {task.completed}/{task.total}"), BarColumn(),
                TimeElapsedColumn())
    if kind == "certify-rta":
        return (TextColumn("[bold]certify[/bold] windows {task.completed}/{task.total} (exact search of the space "
                           "around each window's plan)"), BarColumn(), TimeElapsedColumn())
    if kind == "polish":
        return (TextColumn("[bold]local search[/bold]"), BarColumn(),
                TextColumn("best TC {task.fields[best]:,.0f} kg"), TimeElapsedColumn())
    if kind == "batch":
        return (TextColumn("[bold]flights[/bold] {task.completed}/{task.total}"), BarColumn(),
                TextColumn("failed {task.fields[failed]}  running {task.fields[running]}"), TimeElapsedColumn(),
                TextColumn("ETA"), TimeRemainingColumn())
    return Progress.get_default_columns()


def rich_progress(quiet: bool = False):
    """A workflow progress factory (see flightopt.workflows.common) drawing rich bars."""
    @contextmanager
    def factory(kind: str, total: int | None = None, description: str = "", **fields: Any) -> Iterator[Callable]:
        with Progress(*_columns(kind), console=console, disable=quiet) as bar:
            task = bar.add_task(description or kind, total=total, **fields)
            yield lambda **kw: bar.update(task, **kw)
    return factory


def load(name_or_path: str, **kw):
    """A validated scenario by bundled name or path."""
    from flightopt.scenario import load_scenario

    return load_scenario(name_or_path, **kw)


MEMBER_OPTION = click.option(
    "--member", type=click.IntRange(0, 10000), default=None,
    help="Ensemble member of the forecast to fly in (ECMWF ENS / GEFS 'number'; a scenario's [weather] member "
         "otherwise).")
member_option = MEMBER_OPTION

FLIGHT_OPTIONS = [
    click.option("--from", "origin", default=None, help="Instead of --scenario: origin ICAO code or 'lat,lon' [deg] "
                 "(the first 10,000 ft point)."),
    click.option("--to", "destination", default=None, help="Destination ICAO code or 'lat,lon' [deg] (with --from)."),
    click.option("--aircraft", "aircraft_type", default=None,
                 help="ICAO aircraft type (with --from; with --scenario: replaces the scenario's), e.g. B77W."),
    click.option("--departure", default=None, help="UTC time at the first 10,000 ft point (with --from; with --scenario: "
                 "replaces the scenario's start time), e.g. 2011-01-15T12:00Z."),
    click.option("--mass-kg", type=FiniteFloatRange(min=0.0, min_open=True), default=None,
                 help="Start mass [kg] (with --from; with --scenario: replaces the scenario's)."),
    click.option("--fuel-kg", type=FiniteFloatRange(min=0.0, min_open=True), default=None,
                 help="Fuel on board [kg] (with --from; with --scenario: replaces the scenario's)."),
    click.option("--weather", "weather_files", multiple=True, type=click.Path(), default=None,
                 help="Forecast file(s) (with --from, default: the embedded GFS forecast; with --scenario: "
                      "replace the scenario's [weather] files)."),
    MEMBER_OPTION,
]
AIRSPACE_OPTION = click.option(
    "--airspace", "airspace_file", type=click.Path(), default=None,
    help="GeoJSON FeatureCollection of closed / avoid areas (Polygon or MultiPolygon, lon/lat; properties name, "
         "kind closed|avoid, cost_kg_per_nm, lower_fl, upper_fl, active_from, active_to in UTC) the plans must "
         "respect; replaces the scenario's [constraints] airspace. See docs/constraints.md.")
VIA_OPTION = click.option(
    "--via", "via", multiple=True, default=None,
    help="A point the route must pass, 'LAT,LON[:NM]' [deg; NM default 10], e.g. --via 55,-30:20; repeat in the "
         "order flown. The distance is measured on the route's segment abreast of the point; replaces the "
         "scenario's [constraints] via.")
FLIGHT_OPTIONS += [AIRSPACE_OPTION, VIA_OPTION]
flight_options = with_options(FLIGHT_OPTIONS)
constraint_options = with_options([AIRSPACE_OPTION, VIA_OPTION])
FLIGHT_KEYS = ("origin", "destination", "aircraft_type", "departure", "mass_kg", "fuel_kg", "weather_files", "member",
               "airspace_file", "via")


def scenario_of(o: dict, ci: float | None = None):
    """The scenario of a run: the bundled/TOML one named by --scenario, or the
    flight given by --from/--to/--aircraft/--departure/--mass-kg/--fuel-kg
    (placed on the demo template by the batch rule)."""
    from flightopt.errors import ScenarioError

    if o.get("origin") is None:
        if o.get("destination") is not None:
            raise ScenarioError("--to needs --from (or use --scenario alone)")
        return scenario_named(o["scenario_name"], o.get("member"), o.get("airspace_file"), o.get("via"), o)
    missing = [f"--{k.replace('_type', '').replace('_', '-')}" for k in FLIGHT_KEYS[:6] if o.get(k) is None]
    missing = ["--to" if m == "--destination" else m for m in missing]
    if missing:
        raise ScenarioError(f"--from needs {', '.join(missing)} too")
    if o.get("scenario_name") is not None:
        raise ScenarioError("give either --scenario or --from/--to, not both")
    from flightopt.api import flight_scenario

    sc, _ = flight_scenario(o["aircraft_type"], o["origin"], o["destination"], o["departure"], o["mass_kg"],
                            o["fuel_kg"], 30.0 if ci is None else ci, list(o.get("weather_files") or []) or None)
    return with_constraints(_member(sc, o.get("member")), o.get("airspace_file"), o.get("via"))


def scenario_named(name: str, member: int | None = None, airspace_file: str | None = None, via=None,
                   flight: dict | None = None):
    """A bundled or TOML scenario with the command line's --member, --airspace,
    --via and (``flight``) --aircraft/--departure/--mass-kg/--fuel-kg/--weather
    applied, then checked (an ensemble file is read in that member)."""
    sc = with_constraints(_member(_overrides(load(name, check=False), flight or {}), member), airspace_file, via)
    sc.check()
    return sc


def _overrides(sc, o: dict):
    """The scenario with the flight options given beside --scenario in place of its own values."""
    import os

    up = {}
    if o.get("aircraft_type") is not None:
        up["aircraft"] = sc.aircraft.model_copy(update={"type": o["aircraft_type"]})
    start = {}
    if o.get("departure") is not None:
        start["time_utc"] = o["departure"]
    if o.get("mass_kg") is not None:
        start.update(mass_kg=o["mass_kg"], payload_fraction=None)
    if o.get("fuel_kg") is not None:
        start.update(fuel_kg=o["fuel_kg"], fuel_fraction=None)
    if start:
        up["start"] = {**sc.start.model_dump(), **start}
    if o.get("weather_files"):
        up["weather"] = sc.weather.model_copy(update={"files": [os.path.abspath(f) for f in o["weather_files"]]})
    return sc.derive("the command line", **up) if up else sc


def with_constraints(sc, airspace_file: str | None, via=None):
    """The scenario with ``airspace_file`` as its airspace file and ``via``
    ('LAT,LON[:NM]' strings) as its via points (None / empty: as it is)."""
    if airspace_file is not None:
        sc = sc.with_airspace(airspace_file)
    if via:
        sc = sc.with_vias([parse_via(v) for v in via])
    return sc


def parse_via(text: str) -> tuple[float, float, float]:
    """'LAT,LON[:NM]' -> (lat, lon, within_nm); ScenarioError naming the value otherwise."""
    import math

    from flightopt.errors import ScenarioError

    where, _, nm = str(text).partition(":")
    try:
        lat, lon = (float(x) for x in where.split(","))
        d = float(nm) if nm else 10.0
    except ValueError:
        raise ScenarioError(f"--via {text!r}: need LAT,LON[:NM] in degrees and NM, e.g. 55,-30:20") from None
    if not (math.isfinite(lat) and math.isfinite(lon) and -90 <= lat <= 90 and -180 <= lon <= 180):
        raise ScenarioError(f"--via {text!r}: latitude must be in [-90, 90] and longitude in [-180, 180]")
    if not (math.isfinite(d) and 0 < d <= 500):
        raise ScenarioError(f"--via {text!r}: the distance {d:g} NM must be in (0, 500]")
    return lat, lon, d


def _member(sc, member: int | None):
    """The scenario flown in ensemble member ``member`` (None: as it is)."""
    if member is None:
        return sc
    return sc.derive(weather=sc.weather.model_copy(update={"member": int(member)}))


OPERATORS_OPTION = click.option(
    "--operators", type=click.Choice(["tuned", "published"]), default=None,
    help="tuned (default): today's operators; published: the method as written (METHOD.md section 10: uniform "
         "random vertical plans, roulette proportional to 1 / total cost, single-gene mutation, lateral segments "
         "within the grid, Chapter 5's vertical crossover for RTA; no local search). See "
         "docs/thesis_reproduction.md.")

NO_PLOTS_OPTION = click.option(
    "--no-plots", "no_plots", is_flag=True,
    help="Write the data files only (JSON, CSV, GeoJSON): no PNG plots and no report.html, and no plotting "
         "processes started. For scripted runs: about 2 s of CPU less per `optimize` on demo. Not recorded in run.json "
         "(a --resume chooses again).")
