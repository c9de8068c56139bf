"""Kill anywhere (#24): SIGKILL a long command at random moments, continue it
the way a user would, and compare with an uninterrupted run byte for byte.

``flightopt bench kill --command optimize|rta --kills 10`` runs it: one full
run, then per kill a fresh run killed after a delay drawn uniformly over the
full run's wall time (so before the first checkpoint, in the search, in the
local search or while the outputs are written), then ``--resume`` when the
folder holds the run's options (run.json), else the same command again into
the same folder. The outputs that carry the result (plans, tables,
trajectories; summary.json without its wall-clock keys) must be identical.
"""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time

COMMANDS = {
    "optimize": ["optimize", "--scenario", "demo", "--checkpoint-every", "10"],
    "rta": ["rta", "--scenario", "demo", "--windows", "11", "--checkpoint-every", "10"],
}
TIMING_KEYS = {"wall_s", "search_wall_s", "dp_wall_s"}     # wall-clock times: they differ between runs by nature
NOT_RECORDED = ("--no-plots",)      # options run.json does not keep: a user gives them again with --resume


def _run(args: list[str], **kw) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "flightopt", *args], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, **kw)


def _result_files(folder: str) -> dict:
    """{relative path: bytes} of the files that carry the result."""
    out = {}
    for root, _, files in os.walk(folder):
        for f in files:
            rel = os.path.relpath(os.path.join(root, f), folder)
            if f.endswith((".png", ".html")) or f in ("run.json",) or f.startswith("checkpoint"):
                continue
            with open(os.path.join(root, f), "rb") as fh:
                data = fh.read()
            if f == "summary.json":
                data = json.dumps(strip_timing(json.loads(data)), sort_keys=True).encode()
            out[rel] = data
    return out


def strip_timing(obj):
    """A decoded JSON document without its wall-clock keys (:data:`TIMING_KEYS`)."""
    if isinstance(obj, dict):
        return {k: strip_timing(v) for k, v in obj.items() if k not in TIMING_KEYS}
    if isinstance(obj, list):
        return [strip_timing(v) for v in obj]
    return obj


def kill_anywhere(command: str = "optimize", kills: int = 10, seed: int = 1, generations: int = 150, *,
                  out_root: str, progress=None, extra: tuple = ()) -> dict:
    """The kill-anywhere check of ``command`` (see the module doc; ``extra``:
    more options of the command, e.g. ("--certify",) or ("--polish",));
    returns the counts and, per kill, its delay and what continuing it took."""
    from flightopt.errors import FlightoptError

    if command not in COMMANDS:
        raise FlightoptError(f"--command {command!r}: one of {', '.join(COMMANDS)}")
    args = COMMANDS[command] + ["--generations", str(generations), "--seed", str(seed), *extra]
    full = os.path.join(out_root, "full")
    t0 = time.perf_counter()
    if _run(args + ["--out", full]).wait() != 0:
        raise FlightoptError(f"the uninterrupted {command} run failed")
    wall = time.perf_counter() - t0
    want = _result_files(full)
    rng = random.Random(seed)
    rows = []
    for k in range(kills):
        cut = os.path.join(out_root, f"cut{k}")
        delay = rng.uniform(0.05, wall)
        p = _run(args + ["--out", cut])
        time.sleep(delay)
        finished = p.poll() is not None
        if not finished:
            p.send_signal(signal.SIGKILL)
        p.wait()
        if finished and p.returncode == 0:
            how = "finished before the kill"
        elif os.path.exists(os.path.join(cut, "run.json")):
            how = "resumed"
            if _run([command, "--resume", cut, *(a for a in extra if a in NOT_RECORDED)]).wait() != 0:
                how = "resume failed"
        else:
            how = "started again"
            if _run(args + ["--out", cut, "--force"]).wait() != 0:
                how = "restart failed"
        same = _result_files(cut) == want
        rows.append({"kill": k, "delay_s": round(delay, 2), "continued": how, "identical": same})
        if progress is not None:
            progress(k + 1)
    return {"command": command, "kills": kills, "full_wall_s": round(wall, 2),
            "identical": sum(r["identical"] for r in rows),
            "resumed": sum(r["continued"] == "resumed" for r in rows),
            "started_again": sum(r["continued"] == "started again" for r in rows),
            "finished_before_kill": sum(r["continued"] == "finished before the kill" for r in rows),
            "runs": rows}
