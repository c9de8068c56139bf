"""Ctrl-C stops a long label search (flightopt.optimize.stoppable): the kernel reads its stop flag once per
stage; from the main thread it runs in a worker thread so that SIGINT reaches Python while it runs; `bound`
ends with one line and exit 130, `optimize --certify` writes the plan found with its certificate marked
interrupted."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from test_certify import SPACE
from test_dp import _cli, _scenario

from flightopt import simulate
from flightopt.optimize import bound, stoppable


@pytest.fixture(scope="module")
def gfs_ctx(tmp_path_factory):
    return simulate.context(_scenario(tmp_path_factory.mktemp("st"), "embedded", 1, cn="4", eoc=5))


def test_a_set_stop_flag_aborts_the_label_search_at_its_first_stage(gfs_ctx, monkeypatch):
    whole = bound.solve(gfs_ctx, 30.0, SPACE)
    assert whole.lower_bound_kg is not None and whole.stats["labels"] > 50
    monkeypatch.setattr(stoppable, "flag", lambda: np.ones(1, dtype=np.int64))
    b = bound.solve(gfs_ctx, 30.0, SPACE)
    assert b.lower_bound_kg is None and b.stats["labels"] <= 1 and b.stats["finals"] == 0


def test_a_stop_asked_while_the_kernel_runs_is_raised_as_ctrl_c():
    """stoppable.call from the main thread: the kernel in a worker thread, KeyboardInterrupt in the waiting
    thread sets the flag, the kernel returns, KeyboardInterrupt is raised; an error of the kernel is raised
    as it is; from another thread the kernel runs in that thread."""
    import threading

    stop = stoppable.flag()
    seen = {}

    def kernel(flag):
        seen["thread"] = threading.current_thread().name
        t0 = time.perf_counter()
        while flag[0] == 0 and time.perf_counter() - t0 < 30.0:
            time.sleep(0.01)
        return int(flag[0])

    timer = threading.Timer(0.3, lambda: signal.pthread_kill(threading.main_thread().ident, signal.SIGINT))
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        timer.start()
        t0 = time.perf_counter()
        with pytest.raises(KeyboardInterrupt):
            stoppable.call(kernel, stop, stop=stop)
        assert time.perf_counter() - t0 < 10.0 and stop[0] == 1 and seen["thread"] == "flightopt-label-search"
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, old)

    def failing(flag):
        raise ValueError("kernel error")

    with pytest.raises(ValueError, match="kernel error"):
        stoppable.call(failing, stoppable.flag(), stop=stoppable.flag())
    out = {}
    th = threading.Thread(target=lambda: out.update(v=stoppable.call(kernel, np.ones(1, dtype=np.int64),
                                                                     stop=stoppable.flag())), name="other")
    th.start()
    th.join()
    assert out["v"] == 1 and seen["thread"] == "other"


def test_ctrl_c_stops_a_whole_space_bound_at_once(tmp_path):
    """A bound whose search runs for minutes, SIGINT once it is running: the command ends within seconds with
    "interrupted" (one line, no traceback) and exit 130. Before, the signal waited for the compiled search to
    return (25 minutes on demo's whole range)."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    cmd = [sys.executable, "-m", "flightopt", "bound", "--scenario", "demo", "--levels", "33-41", "--mach-step", "20",
           "--speed-step", "80", "--out", str(tmp_path / "b")]
    # SIGINT as a terminal delivers it: a test run started in the background (a non-interactive shell's `&`)
    # passes its children SIGINT ignored, and Python then installs no handler
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    time.sleep(8.0)                         # scenario, forecast and kernels loaded: the search runs (about 90 s)
    assert proc.poll() is None
    t0 = time.perf_counter()
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    waited = time.perf_counter() - t0
    assert proc.returncode == 130, (out, err)
    assert err.strip().splitlines()[-1] == "interrupted" and "Traceback" not in err, err
    assert waited < 30.0, waited
    assert not (tmp_path / "b" / "bound.json").exists()


def test_ctrl_c_in_optimize_certify_writes_the_plan_found(tmp_path, monkeypatch):
    """Ctrl-C while the certificate is searched: the plan the search found is written, the summary says the run
    was interrupted and the certificate proves nothing; the command ends normally."""
    from flightopt.optimize import certify_wide

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(certify_wide, "solve_ladder", interrupted)
    _scenario(tmp_path, "embedded", 1, cn="4", eoc=5)
    r = _cli("optimize", "--scenario", tmp_path / "s-1-40-5.toml", "--population", 10, "--generations", 8,
             "--seed", 2, "--certify", "--no-plots", "--out", tmp_path / "o")
    assert r.exit_code == 0, r.output
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    c = s["certificate"]
    assert s["interrupted"] and c["interrupted"] and not c["certified"] and c["lower_bound_kg"] is None
    assert "interrupted (Ctrl-C)" in c["not_certified_because"][0]
    assert (tmp_path / "o" / "plan.json").exists() and s["valid"]
    text = " ".join(r.output.split())
    assert "not certified: interrupted" in text and "best so far written" in text
