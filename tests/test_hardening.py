"""Hardening: kill -9 and resume ends byte-identical; checkpoints from other
runs are refused; resource limits; escaped reports; output paths."""

from __future__ import annotations

import json
import os
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from flightopt.cli import cli

EXE = shutil.which("flightopt") or str(Path(sys.executable).with_name("flightopt"))


def run(*args):
    return CliRunner().invoke(cli, list(map(str, args)))


def _next_gen(d: Path) -> int:
    try:
        with np.load(d / "checkpoint.npz", allow_pickle=False) as z:
            return json.loads(bytes(z["__meta__"]).decode())["next_gen"]
    except (OSError, ValueError, KeyError):
        return -1


def _kill_at(args, out: Path, at_gen: int, timeout=120.0) -> int:
    """Start `flightopt ARGS --out OUT` and SIGKILL it once its checkpoint has
    reached generation ``at_gen``; returns the checkpoint's generation."""
    p = subprocess.Popen([EXE, *map(str, args), "--out", str(out)], stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL)
    t0 = time.time()
    try:
        while time.time() - t0 < timeout:
            if p.poll() is not None:
                pytest.fail(f"the run finished before generation {at_gen}: make it longer")
            if _next_gen(out) >= at_gen:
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
    args = ["optimize", "--scenario", "demo", "--generations", 400, "--seed", seed, "--checkpoint-every", 10]
    full, cut = tmp_path / "full", tmp_path / "cut"
    assert run(*args, "--out", full).exit_code == 0
    assert not (full / "checkpoint.npz").exists()          # a finished run leaves nothing to resume
    at = random.Random(seed).randint(50, 300)
    got = _kill_at(args, cut, at)
    assert got >= at and not (cut / "plan.json").exists()
    r = run("optimize", "--resume", cut)
    assert r.exit_code == 0, r.output
    _same_files(full, cut, ["plan.json", "convergence.csv", "trajectory.csv", "route.geojson"])
    a, b = (json.loads((d / "summary.json").read_text()) for d in (full, cut))
    for k in ("wall_s",):
        a.pop(k), b.pop(k)
    assert a == b


def test_rta_killed_and_resumed_is_byte_identical(tmp_path):
    args = ["rta", "--scenario", "demo", "--generations", 150, "--checkpoint-every", 10]
    full, cut = tmp_path / "full", tmp_path / "cut"
    assert run(*args, "--out", full).exit_code == 0
    at = random.Random(7).randint(20, 120)
    _kill_at(args, cut, at)
    r = run("rta", "--resume", cut)
    assert r.exit_code == 0, r.output
    _same_files(full, cut, ["rta_options.csv"] + [f"plans/{f}" for f in sorted(os.listdir(full / "plans"))])


def test_foreign_checkpoints_are_refused(tmp_path):
    out = tmp_path / "o"
    args = ["optimize", "--scenario", "demo", "--generations", 100_000, "--checkpoint-every", 5, "--max-wall-s", 0.5]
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
    r = run("optimize", "--scenario", "demo", "--generations", 100_000, "--max-wall-s", 1.5, "--out", tmp_path / "w")
    assert r.exit_code == 0, r.output
    s = json.loads((tmp_path / "w" / "summary.json").read_text())
    assert s["interrupted"] and s["valid"] and s["generations"] < 100_000 and s["wall_s"] < 10
