"""Long compiled searches that Ctrl-C stops.

A label search (``optimize.dp_labels.label_search``: certificates, bounds) is
one compiled call that may run for minutes. Python handles Ctrl-C (SIGINT)
in the main thread only, between bytecodes, so while the call runs there the
signal waits for it to return (a whole-space bound: 25 minutes), and a
signal that arrives while the compiled code calls back into Python surfaces
as numba's ``SystemError`` with a traceback. :func:`call` runs the kernel
(compiled with ``nogil=True``) in a worker thread instead; the main thread
waits for it and, on Ctrl-C, sets the kernel's stop flag, which the kernel
reads once per stage (where it checks its label limit too). The kernel then
returns at its next stage and :func:`call` raises KeyboardInterrupt, which
the caller handles as any Ctrl-C (the CLI: "interrupted", exit 130; ``optimize
--certify``: the plan found is written, its certificate marked interrupted).
"""

from __future__ import annotations

import threading
from typing import Any, Callable

import numpy as np

WAIT_S = 0.1        # the main thread's wait between looks at the worker (and at Ctrl-C)


def flag() -> np.ndarray:
    """A stop flag for a kernel: one int64, 0 (go on) or 1 (stop at the next stage)."""
    return np.zeros(1, dtype=np.int64)


def call(kernel: Callable, *args: Any, stop: np.ndarray) -> Any:
    """``kernel(*args)``, where ``stop`` is among ``args``: in a worker thread
    when called from the main thread, so that Ctrl-C reaches this thread while
    the kernel runs. On Ctrl-C ``stop[0]`` is set to 1, the kernel is waited
    for (it returns at its next stage) and KeyboardInterrupt is raised; an
    error of the kernel is raised here."""
    if threading.current_thread() is not threading.main_thread():
        return kernel(*args)                   # no signal is delivered to this thread: nothing to wait for
    out: dict = {}

    def work() -> None:
        try:
            out["value"] = kernel(*args)
        except BaseException as e:             # noqa: BLE001 -- raised again in the caller's thread
            out["error"] = e

    worker = threading.Thread(target=work, name="flightopt-label-search", daemon=True)
    worker.start()
    stopped = False
    while worker.is_alive():
        try:
            worker.join(WAIT_S)
        except KeyboardInterrupt:
            stop[0] = 1
            stopped = True
    if "error" in out:
        raise out["error"]
    if stopped:
        raise KeyboardInterrupt
    return out["value"]
