"""The ``flightopt`` command line. Each command parses its options, calls one
workflow (:mod:`flightopt.workflows`) and prints or writes the result.
Errors from bad input are one line on stderr and exit code 2.

One module per command group, each registered here with ``add_command``."""

from __future__ import annotations

import sys

import click

from flightopt._version import __version__
from flightopt.cli._helpers import Group
from flightopt.cli.aircraft_cmds import aircraft
from flightopt.cli.batch_cmd import batch_cmd
from flightopt.cli.bench_cmds import bench
from flightopt.cli.bound_cmd import bound_cmd
from flightopt.cli.demo_cmd import demo
from flightopt.cli.experiment_cmds import experiment
from flightopt.cli.optimize_cmds import dp_cmd, optimize_cmd, rta_cmd
from flightopt.cli.plan_cmds import plan, simulate_cmd
from flightopt.cli.scenario_cmds import grid_cmd, scenario
from flightopt.cli.track_cmds import reference_cmd, track
from flightopt.cli.weather_cmds import weather


@click.group(name="flightopt", cls=Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="flightopt")
def cli():
    """flightopt: cost-optimal flight plans in real forecast weather.

    Units at the edges are aviation units (ft, kt, NM, FL, Mach, kg, UTC);
    every command has --help with an example.
    """


for _cmd in (weather, scenario, grid_cmd, aircraft, plan, simulate_cmd, optimize_cmd, rta_cmd, dp_cmd, experiment,
             track, reference_cmd, demo, batch_cmd, bench, bound_cmd):
    cli.add_command(_cmd)


def main(argv: list[str] | None = None) -> None:
    """Console-script entry point."""
    try:
        cli.main(args=argv, prog_name="flightopt", standalone_mode=True)
    except SystemExit as e:
        sys.exit(e.code)


if __name__ == "__main__":
    main()
