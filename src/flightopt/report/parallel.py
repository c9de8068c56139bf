"""Two drawing jobs at once: one in a forked child process, one here.

Matplotlib and cartopy hold the GIL while they draw, so the second core is
used by a child process (fork: it inherits the loaded modules and data, and
writes its own file). An exception in the child is sent back and raised
here, so a failed plot is an error of the command, never a missing file.
Without fork (or with ``FLIGHTOPT_SERIAL_PLOTS=1``) the jobs run one after
the other; the files are the same either way.
"""

from __future__ import annotations

import os
import pickle
import sys
from typing import Callable

from flightopt.errors import FlightoptError


def _serial() -> bool:
    return not hasattr(os, "fork") or os.environ.get("FLIGHTOPT_SERIAL_PLOTS", "") not in ("", "0")


def both(first: Callable[[], None], second: Callable[[], None]) -> None:
    """Run ``first()`` in a child process while ``second()`` runs here;
    wait for both; the child's exception (if any) is raised here."""
    if _serial():
        first()
        second()
        return
    sys.stdout.flush()
    sys.stderr.flush()
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:                                    # the child: draw, report, leave without any cleanup
        os.close(r)
        status = 0
        try:
            first()
            msg = b""
        except BaseException as e:                  # noqa: BLE001 - everything goes back to the parent
            status = 1
            try:
                msg = pickle.dumps(e)
            except Exception:                       # noqa: BLE001 - an exception that cannot be pickled
                msg = pickle.dumps(FlightoptError(f"{type(e).__name__}: {e}"))
        with os.fdopen(w, "wb") as fh:
            fh.write(msg)
        os._exit(status)
    os.close(w)
    try:
        second()
    finally:
        with os.fdopen(r, "rb") as fh:
            data = fh.read()
        os.waitpid(pid, 0)
    if data:
        raise pickle.loads(data)
