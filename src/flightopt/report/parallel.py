"""Plots drawn by forked worker processes that get ready while the search runs.

Matplotlib and cartopy hold the GIL while they import and draw, and their
import alone costs about 0.3-0.5 s. A :class:`Painter` forks one worker when
it is made (before the search): it imports matplotlib (and cartopy and the
shipped coastlines, when a worker needs them) while the parent searches,
then forks the painter's other workers, which so start ready (one import
for all: the idle cycles a search leaves are few). Each worker draws the
jobs it is sent (a module-level function and picklable arguments, sent
through a pipe) and writes its own files. An exception in a worker is sent
back and raised by :meth:`Painter.close`, so a failed plot is an error of
the command, never a missing file. Workers ignore Ctrl-C (the parent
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
import warnings
from typing import Callable

from flightopt.errors import FlightoptError

HEADER = 8          # bytes of a job's length before its pickle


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


def _read(fd: int, n: int) -> bytes | None:
    """``n`` bytes from ``fd``; None at the end of the pipe."""
    buf = bytearray()
    while len(buf) < n:
        chunk = os.read(fd, n - len(buf))
        if not chunk:
            return None
        buf += chunk
    return bytes(buf)


def _reader(jobs_fd: int, jobs: queue.Queue) -> None:
    """Read the parent's jobs as they come (so the parent never waits on a
    full pipe while this worker is still importing or drawing). Only bytes:
    a job is unpickled by the worker's own thread, so this thread holds no
    import lock when the first worker forks the others."""
    while True:
        head = _read(jobs_fd, HEADER)
        job = None if head is None else _read(jobs_fd, int.from_bytes(head, "little"))
        jobs.put(job)                   # None: the parent went away (or gave up), nothing more to draw
        if job is None:
            return


def _serve(jobs_fd: int, result_fd: int, ready: Callable[[], None] = lambda: None) -> None:
    """A worker's life: read jobs in a thread, get ready (``ready``), draw
    the jobs in order, send back the first error (or None)."""
    jobs: queue.Queue = queue.Queue()
    threading.Thread(target=_reader, args=(jobs_fd, jobs), daemon=True).start()
    ready()
    error = None
    while True:
        raw = jobs.get()
        if raw is None:
            break
        try:
            job = pickle.loads(raw)
        except BaseException as e:      # noqa: BLE001 - e.g. a job that cannot be unpickled
            error = error or e
            break
        if job is None:
            break
        fn, args, kwargs, optional = job
        if error is not None or (optional and not jobs.empty()):    # a preparation is moot once work waits
            continue
        try:
            fn(*args, **kwargs)
        except BaseException as e:      # noqa: BLE001 - everything goes back to the parent
            error = e
    try:
        msg = pickle.dumps(error)
    except Exception:                   # noqa: BLE001 - an exception that cannot be pickled
        msg = pickle.dumps(FlightoptError(f"{type(error).__name__}: {error}"))
    with os.fdopen(result_fd, "wb") as fh:
        fh.write(msg)


def _first_worker(pipes: list[tuple[int, int]], maps: bool) -> None:
    """Worker 0: get ready for every worker's plots (``maps``: cartopy and the
    coastlines too), fork the other workers (``pipes[1:]``: their job and
    result ends), draw its own jobs, then wait for the others to leave."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        os.nice(19)                     # get ready on the cycles the search leaves idle, not on the search's
    except OSError:
        pass
    children = []

    def ready() -> None:
        try:
            _warm(maps)
        except Exception:               # noqa: BLE001 - an import problem shows when the job runs
            pass
        for q in range(1, len(pipes)):
            with warnings.catch_warnings():     # the other thread only reads bytes: forking is safe here
                warnings.simplefilter("ignore", DeprecationWarning)
                pid = os.fork()
            if pid == 0:
                for k, (jr, rw) in enumerate(pipes):
                    if k != q and (k == 0 or k > q):    # worker 0's ends and the workers not yet forked
                        os.close(jr)
                        os.close(rw)
                status = 0
                try:
                    _serve(*pipes[q])
                except BaseException:   # noqa: BLE001
                    status = 1
                os._exit(status)
            children.append(pid)
            os.close(pipes[q][0])
            os.close(pipes[q][1])

    _serve(pipes[0][0], pipes[0][1], ready)
    for pid in children:
        os.waitpid(pid, 0)


class Painter:
    """``workers`` forked plotting processes (``maps``: which of them also
    load cartopy and the coastlines). Use as a context manager; ``submit``
    jobs, ``close`` waits for them and raises the first worker error.
    ``draw=False``: no workers, and every job is dropped (nothing drawn)."""

    def __init__(self, workers: int = 2, maps: tuple[bool, ...] = (True, False), draw: bool = True):
        self._procs = []                            # (pid or None, jobs file, result fd); pid: worker 0's only
        self._drawing: set[int] = set()             # the workers sent a drawing (not only a preparation)
        self.draw = draw
        if serial() or not draw:
            return
        sys.stdout.flush()
        sys.stderr.flush()
        pipes = [(os.pipe(), os.pipe()) for _ in range(workers)]      # (jobs r, w), (results r, w)
        pid = os.fork()
        if pid == 0:                                # worker 0 (it forks the others): draw, report, leave
            status = 0
            try:
                for (_, jw), (rr, _) in pipes:      # the parent's ends
                    os.close(jw)
                    os.close(rr)
                _first_worker([(jr, rw) for (jr, _), (_, rw) in pipes], any(maps[:workers]))
            except BaseException:                   # noqa: BLE001
                status = 1
            os._exit(status)
        for q, ((jr, jw), (rr, rw)) in enumerate(pipes):
            os.close(jr)
            os.close(rw)
            self._procs.append((pid if q == 0 else None, os.fdopen(jw, "wb"), rr))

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
        _put(fh, job)

    def close(self) -> None:
        """Wait for every job; raise the first error a worker met."""
        errors = []
        procs, self._procs = self._procs, []
        self._drawing.clear()
        for _, fh, _ in procs:
            _put(fh, None)
            try:
                fh.close()
            except OSError:                         # a worker that died: its result says so below
                pass
        for pid, _, fd in procs:
            data = _drain(fd)
            os.close(fd)
            if pid is not None:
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
        """Stop the workers (on an error): those that were sent a drawing finish the drawings they have (never a
        half-written file) and are waited for; when none was, worker 0 is killed at once (with the workers it
        forked, which have nothing to do then and leave), so that a refused command does not wait for its
        workers' imports (0.5-0.8 s)."""
        procs, self._procs = self._procs, []
        idle = not self._drawing
        self._drawing.clear()
        if idle and procs and procs[0][0] is not None:
            try:
                os.kill(procs[0][0], signal.SIGKILL)
            except OSError:
                pass
        for _, fh, _ in procs:
            try:
                fh.close()
            except OSError:
                pass
        for pid, _, fd in procs:
            if not idle:
                _drain(fd)                          # the worker's end: its drawings are written
            os.close(fd)
            if pid is not None:
                os.waitpid(pid, 0)

    def __enter__(self) -> "Painter":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abandon()


def _put(fh, job) -> None:
    """Send ``job`` (None: no more) to a worker, length first."""
    data = pickle.dumps(job)
    try:
        fh.write(len(data).to_bytes(HEADER, "little") + data)
        fh.flush()
    except OSError:                 # the worker stopped (its error, or its absence, is raised by close)
        pass


def _drain(fd: int) -> bytes:
    """Everything a worker sends back, read until it closes its end."""
    out = bytearray()
    while True:
        chunk = os.read(fd, 65536)
        if not chunk:
            return bytes(out)
        out += chunk
