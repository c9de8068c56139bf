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
    """Console-script entry point. Run as the command (``argv`` None), it
    leaves through :func:`_leave`."""
    try:
        cli.main(args=argv, prog_name="flightopt", standalone_mode=True)
    except SystemExit as e:
        if argv is None:
            _leave(e.code)
        sys.exit(e.code)


def _leave(code) -> None:
    """End the process without the interpreter's teardown when that is safe.

    Once numba has loaded compiled kernels, the teardown after the command's
    last line takes 0.3-0.5 s on the project's 2-core machine (LLVM's and the
    modules' finalisation; measured: 0.44 s for a scenario's context, 0.05 s
    without numba). Every file a command writes is closed by then, so: the
    atexit handlers run, the standard streams are flushed and the process
    exits with ``os._exit``. Not when another non-daemon thread still runs,
    dask is loaded (its clusters clean up in the normal shutdown) or a profiler
    or tracer is on (``python -m cProfile -m flightopt ...`` writes its profile
    after the command returns; coverage likewise): then the normal exit.
    ``FLIGHTOPT_NORMAL_EXIT=1`` always takes the normal exit."""
    import atexit
    import os
    import threading

    if (os.environ.get("FLIGHTOPT_NORMAL_EXIT", "") not in ("", "0") or "distributed" in sys.modules
            or sys.getprofile() is not None or sys.gettrace() is not None
            or any(t is not threading.main_thread() and not t.daemon for t in threading.enumerate())):
        return
    status = code if isinstance(code, int) else (0 if code is None else 1)
    if not isinstance(code, (int, type(None))):
        print(code, file=sys.stderr)            # sys.exit("message"): the message, status 1
    try:
        atexit._run_exitfuncs()
        sys.stdout.flush()
        sys.stderr.flush()
    except BaseException:                       # noqa: BLE001 - a failing handler or a closed pipe: normal exit
        return
    os._exit(status)


if __name__ == "__main__":
    main()
