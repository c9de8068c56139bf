"""Plots drawn by forked worker processes that get ready while the search runs.

Matplotlib and cartopy hold the GIL while they import and draw, and their
import alone costs about 0.3-0.5 s. A :class:`Painter` forks its workers
when it is made (before the search): each imports matplotlib (and cartopy
and the shipped coastlines, when asked) while the parent searches, then
draws the jobs it is sent (a module-level function and picklable arguments,
sent through a pipe) and writes its own files. An exception in a worker is
sent back and raised by :meth:`Painter.close`, so a failed plot is an error
of the command, never a missing file. Workers ignore Ctrl-C (the parent
decides: an interrupted search still writes its best plan) and leave when
the parent closes their pipe.

Without fork (or with ``FLIGHTOPT_SERIAL_PLOTS=1``) the jobs run in the
parent, one after the other; the files are the same either way. A painter
made with ``draw=False`` (the commands' ``--no-plots``) forks nothing and
drops its jobs: no image or page is written.
"""

from __future__ import annotations

import os
import pickle
import queue
import signal
import sys
import threading
from typing import Callable

from flightopt.errors import FlightoptError


def serial() -> bool:
    """True when plots are drawn in this process (no fork, or asked)."""
    return not hasattr(os, "fork") or os.environ.get("FLIGHTOPT_SERIAL_PLOTS", "") not in ("", "0")


def _warm(maps: bool) -> None:
    """The imports (and, for maps, the coastlines) a worker needs, done early."""
    from flightopt import report

    report._plt()
    if maps:
        report._cartopy()
        report._natural_earth("physical", "coastline")
        report._natural_earth("cultural", "admin_0_boundary_lines_land")


def _reader(jobs_fd: int, jobs: queue.Queue) -> None:
    """Read the parent's jobs as they come (so the parent never waits on a
    full pipe while this worker is still importing or drawing)."""
    with os.fdopen(jobs_fd, "rb") as fh:
        while True:
            try:
                job = pickle.load(fh)
            except EOFError:        # the parent went away (or gave up): nothing more to draw
                job = None
            except BaseException as e:  # noqa: BLE001 - e.g. a job that cannot be unpickled
                job = e
            jobs.put(job)
            if job is None or isinstance(job, BaseException):
                return


def _worker(jobs_fd: int, result_fd: int, maps: bool) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        os.nice(19)                 # get ready on the cycles the search leaves idle, not on the search's
    except OSError:
        pass
    jobs: queue.Queue = queue.Queue()
    threading.Thread(target=_reader, args=(jobs_fd, jobs), daemon=True).start()
    error = None
    try:
        _warm(maps)
    except Exception:               # noqa: BLE001 - an import problem shows when the job runs
        pass
    while True:
        job = jobs.get()
        if job is None:
            break
        if isinstance(job, BaseException):
            error = error or job
            break
        fn, args, kwargs, optional = job
        if error is not None or (optional and not jobs.empty()):    # a preparation is moot once work waits
            continue
        try:
            fn(*args, **kwargs)
        except BaseException as e:  # noqa: BLE001 - everything goes back to the parent
            error = e
    try:
        msg = pickle.dumps(error)
    except Exception:               # noqa: BLE001 - an exception that cannot be pickled
        msg = pickle.dumps(FlightoptError(f"{type(error).__name__}: {error}"))
    with os.fdopen(result_fd, "wb") as fh:
        fh.write(msg)


class Painter:
    """``workers`` forked plotting processes (``maps``: which of them also
    load cartopy and the coastlines). Use as a context manager; ``submit``
    jobs, ``close`` waits for them and raises the first worker error.
    ``draw=False``: no workers, and every job is dropped (nothing drawn)."""

    def __init__(self, workers: int = 2, maps: tuple[bool, ...] = (True, False), draw: bool = True):
        self._procs = []                            # (pid, jobs file, result fd)
        self._drawing: set[int] = set()             # the workers sent a drawing (not only a preparation)
        self.draw = draw
        if serial() or not draw:
            return
        sys.stdout.flush()
        sys.stderr.flush()
        for q in range(workers):
            jr, jw = os.pipe()
            rr, rw = os.pipe()
            pid = os.fork()
            if pid == 0:                            # the worker: draw, report, leave without any cleanup
                os.close(jw)
                os.close(rr)
                for _, fh, fd in self._procs:       # the earlier workers' pipe ends are not ours
                    fh.close()
                    os.close(fd)
                status = 0
                try:
                    _worker(jr, rw, maps[q] if q < len(maps) else False)
                except BaseException:               # noqa: BLE001
                    status = 1
                os._exit(status)
            os.close(jr)
            os.close(rw)
            self._procs.append((pid, os.fdopen(jw, "wb"), rr))

    def submit(self, worker: int, fn: Callable, *args, **kwargs) -> None:
        """Draw ``fn(*args, **kwargs)`` in worker ``worker`` (here when serial; not at all unless ``draw``)."""
        if not self.draw:
            return
        if not self._procs:
            fn(*args, **kwargs)
            return
        self._send(worker, (fn, args, kwargs, False))

    def prepare(self, worker: int, fn: Callable, *args, **kwargs) -> None:
        """A job that only makes later jobs of ``worker`` faster (e.g. a map's
        coastlines projected while the search runs): run by the worker only if
        no other job waits when it gets to it; never run when drawing in this
        process (there it would only add its time)."""
        if self._procs:
            self._send(worker, (fn, args, kwargs, True))

    def _send(self, worker: int, job: tuple) -> None:
        if not job[3]:
            self._drawing.add(worker % len(self._procs))
        _, fh, _ = self._procs[worker % len(self._procs)]
        try:
            pickle.dump(job, fh)
            fh.flush()
        except OSError:             # the worker stopped (its error, or its absence, is raised by close)
            pass

    def close(self) -> None:
        """Wait for every job; raise the first error a worker met."""
        errors = []
        procs, self._procs = self._procs, []
        self._drawing.clear()
        for pid, fh, fd in procs:
            try:
                pickle.dump(None, fh)
                fh.close()
            except OSError:                         # a worker that died: its result says so below
                pass
            with os.fdopen(fd, "rb") as rf:
                data = rf.read()
            os.waitpid(pid, 0)
            if not data:
                errors.append(FlightoptError("a plotting process ended without drawing its plots"))
            else:
                e = pickle.loads(data)
                if e is not None:
                    errors.append(e)
        if errors:
            raise errors[0]

    def abandon(self) -> None:
        """Stop the workers (on an error): one that was sent a drawing finishes the drawings it has (never a
        half-written file); one that was not is killed at once, so that a refused command does not wait for
        its workers' imports (0.5-0.8 s)."""
        procs, self._procs = self._procs, []
        for q, (pid, fh, fd) in enumerate(procs):
            if q not in self._drawing:
                try:
                    os.kill(pid, signal.SIGKILL)
                except OSError:
                    pass
            try:
                fh.close()
            except OSError:
                pass
            os.close(fd)
            os.waitpid(pid, 0)
        self._drawing.clear()

    def __enter__(self) -> "Painter":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abandon()
