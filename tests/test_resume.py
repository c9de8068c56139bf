"""Interrupts (#24 class 3): kill -9 at any moment and --resume ends
byte-identical to an uninterrupted run, before the first checkpoint
included; Ctrl-C and --max-wall-s keep the best so far; checkpoints from
other runs are refused. (Split from test_hardening.py so the two test
workers share the long runs.)"""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from test_hardening import EXE, run

def _next_gen(d: Path) -> int:
    try:
        with np.load(d / "checkpoint.npz", allow_pickle=False) as z:
            return json.loads(bytes(z["__meta__"]).decode())["next_gen"]
    except (OSError, ValueError, KeyError):
        return -1


def _kill_at(args, out: Path, at_gen: int, timeout=120.0, delay=0.0) -> int:
    """Start `flightopt ARGS --out OUT` and SIGKILL it ``delay`` s after its checkpoint
    has reached generation ``at_gen``; returns the checkpoint's generation."""
    p = subprocess.Popen([EXE, *map(str, args), "--out", str(out)], stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL)
    t0 = time.time()
    try:
        while time.time() - t0 < timeout:
            if p.poll() is not None:
                pytest.fail(f"the run finished before generation {at_gen}: make it longer")
            if _next_gen(out) >= at_gen:
                time.sleep(delay)
                p.send_signal(signal.SIGKILL)
                p.wait()
                return _next_gen(out)
            time.sleep(0.02)
    finally:
        if p.poll() is None:
            p.kill()
    pytest.fail("no checkpoint appeared")


def _same_files(a: Path, b: Path, names):
    for n in names:
        assert (a / n).read_bytes() == (b / n).read_bytes(), n


@pytest.mark.parametrize("seed", [3])
def test_optimize_killed_and_resumed_is_byte_identical(tmp_path, seed):
    # the GA's checkpoints (the local search's own resume: the next test)
    args = ["optimize", "--scenario", "demo", "--generations", 300, "--seed", seed, "--checkpoint-every", 10,
            "--no-polish", "--no-plots"]
    full, cut = tmp_path / "full", tmp_path / "cut"
    assert run(*args, "--out", full).exit_code == 0
    assert not (full / "checkpoint.npz").exists()          # a finished run leaves nothing to resume
    at = random.Random(seed).randint(50, 250)
    got = _kill_at(args, cut, at)
    assert got >= at and not (cut / "plan.json").exists()
    r = run("optimize", "--resume", cut, "--no-plots")
    assert r.exit_code == 0, r.output
    _same_files(full, cut, ["plan.json", "convergence.csv", "trajectory.csv", "route.geojson"])
    a, b = (json.loads((d / "summary.json").read_text()) for d in (full, cut))
    for k in ("wall_s",):
        a.pop(k), b.pop(k)
    assert a == b


def test_optimize_killed_in_its_local_search_resumes_byte_identical(tmp_path):
    """SIGKILL after the GA's last checkpoint, while the local search (not checkpointed) runs: --resume redoes
    that phase and ends as an uninterrupted run."""
    args = ["optimize", "--scenario", "demo", "--generations", 60, "--seed", 2, "--checkpoint-every", 10, "--no-plots"]
    full, cut = tmp_path / "full", tmp_path / "cut"
    assert run(*args, "--out", full).exit_code == 0
    assert json.loads((full / "summary.json").read_text())["polish"]["evaluations"] > 10_000    # ~1 s to land in
    assert _kill_at(args, cut, 60, delay=0.3) == 60
    assert not (cut / "summary.json").exists()          # killed before the outputs: in the local search
    r = run("optimize", "--resume", cut, "--no-plots")
    assert r.exit_code == 0, r.output
    _same_files(full, cut, ["plan.json", "convergence.csv", "trajectory.csv", "navlog.csv"])


def test_rta_killed_and_resumed_is_byte_identical(tmp_path):
    # the GA's checkpoints; a kill anywhere in the default rta (its local search too): test_kill_anywhere_check
    args = ["rta", "--scenario", "demo", "--generations", 150, "--checkpoint-every", 10, "--no-polish", "--no-plots"]
    full, cut = tmp_path / "full", tmp_path / "cut"
    assert run(*args, "--out", full).exit_code == 0
    at = random.Random(7).randint(20, 120)
    _kill_at(args, cut, at)
    r = run("rta", "--resume", cut, "--no-plots")
    assert r.exit_code == 0, r.output
    assert not [f for f in os.listdir(cut) if f.endswith((".png", ".html"))]
    _same_files(full, cut, ["rta_options.csv"] + [f"plans/{f}" for f in sorted(os.listdir(full / "plans"))])


def test_foreign_checkpoints_are_refused(tmp_path):
    out = tmp_path / "o"
    args = ["optimize", "--scenario", "demo", "--generations", 100_000, "--checkpoint-every", 5, "--max-wall-s", 0.5,
            "--no-plots"]
    r = run(*args, "--out", out)
    assert r.exit_code == 0 and (out / "checkpoint.npz").exists()          # stopped early: resumable
    r = run("optimize", "--resume", out, "--ci", 50)
    assert r.exit_code == 2 and "differs from the interrupted run" in r.output
    r = run("rta", "--resume", out)
    assert r.exit_code == 2 and "a `optimize` run, not `rta`" in r.output
    meta = json.loads((out / "run.json").read_text())
    meta["generations"] = 99_999                   # other settings: the fingerprint no longer matches
    (out / "run.json").write_text(json.dumps(meta))
    r = run("optimize", "--resume", out)
    assert r.exit_code == 2 and "fingerprint" in r.output
    r = run("optimize", "--resume", tmp_path / "nothing")
    assert r.exit_code == 2 and "no run to resume" in r.output
    (out / "checkpoint.npz").write_bytes(b"garbage")
    meta["generations"] = 100_000
    (out / "run.json").write_text(json.dumps(meta))
    r = run("optimize", "--resume", out)
    assert r.exit_code == 2 and "not a readable flightopt checkpoint" in r.output


def test_max_wall_s_stops_with_the_best_so_far(tmp_path):
    r = run("optimize", "--scenario", "demo", "--generations", 100_000, "--max-wall-s", 1.5, "--no-plots",
            "--out", tmp_path / "w")
    assert r.exit_code == 0, r.output
    s = json.loads((tmp_path / "w" / "summary.json").read_text())
    assert s["interrupted"] and s["valid"] and s["generations"] < 100_000 and s["wall_s"] < 10


def test_killed_before_the_first_checkpoint_resumes_from_the_start(tmp_path):
    """A run killed before it wrote any checkpoint is resumed from run.json's options to the same result; a
    finished run has nothing to resume."""
    args = ["optimize", "--scenario", "demo", "--generations", 20, "--seed", 4, "--checkpoint-every", 10,
            "--no-polish", "--no-plots"]          # the GA phase is the subject (test_optimize_killed_in_its_local_search: the rest)
    full, cut = tmp_path / "full", tmp_path / "cut"
    assert run(*args, "--out", full).exit_code == 0
    assert run(*args, "--out", cut).exit_code == 0
    for f in ("checkpoint.npz", "summary.json", "plan.json"):   # as if killed right after run.json was written
        (cut / f).unlink(missing_ok=True)
    r = run("optimize", "--resume", cut, "--no-plots")
    assert r.exit_code == 0, r.output
    _same_files(full, cut, ["plan.json", "convergence.csv", "trajectory.csv", "navlog.csv"])
    r = run("optimize", "--resume", full)
    assert r.exit_code == 2 and "that run finished" in r.output


def test_max_wall_s_zero_keeps_a_checkpoint_that_resumes_byte_identical(tmp_path):
    full, cut = tmp_path / "full", tmp_path / "cut"
    args = ["optimize", "--scenario", "demo", "--generations", 30, "--seed", 5, "--checkpoint-every", 1000, "--no-plots"]
    assert run(*args, "--out", full).exit_code == 0
    r = run(*args, "--max-wall-s", 0, "--out", cut)
    assert r.exit_code == 0 and "interrupted" in r.output and (cut / "checkpoint.npz").exists()
    assert _next_gen(cut) >= 1
    r = run("optimize", "--resume", cut, "--no-plots")
    assert r.exit_code == 0, r.output
    _same_files(full, cut, ["plan.json", "convergence.csv", "trajectory.csv"])
    for d in (full, cut):
        assert not (d / "checkpoint.npz").exists()


def test_ctrl_c_in_the_rta0_phase_stops_the_run(tmp_path, monkeypatch):
    """Ctrl-C while `rta` finds RTA0 (rta0 = auto) or the reachable range stops the command; it does not go on
    with a cut-short answer."""
    from flightopt.optimize import ga

    real = ga.run
    calls = []

    def interrupted_first(*a, **k):
        r = real(*a, **k)
        calls.append(1)
        if len(calls) == 1:
            r.interrupted = True          # as if Ctrl-C hit the first GA run
        return r

    monkeypatch.setattr(ga, "run", interrupted_first)
    r = run("rta", "--scenario", "demo", "--windows", 3, "--generations", 5, "--rta0", "auto", "--no-plots",
            "--out", tmp_path / "r")
    assert r.exit_code == 130 and "interrupted" in r.output
    assert not (tmp_path / "r" / "rta_options.csv").exists() and len(calls) == 1


def test_kill_anywhere_check(tmp_path):
    """`flightopt bench kill` (10 kills of optimize and of rta: docs/hardening.md) at one moment here (5 of
    the bench's 11 windows: each window's local search is most of an rta's time)."""
    from flightopt.killtest import kill_anywhere

    d = kill_anywhere("rta", kills=1, seed=3, generations=30, out_root=str(tmp_path),
                      extra=("--windows", "5", "--no-plots"))
    assert d["identical"] == d["kills"] == 1, d["runs"]
    assert not [f for f in os.listdir(tmp_path / "cut0") if f.endswith((".png", ".html"))]    # resumed: --no-plots

