"""Whole commands against the outputs pinned before the restructure
(tests/golden/manifest.json, written by ``python tests/golden_outputs.py
capture DIR``): every output file byte-identical (JSON compared without its
wall-clock keys; images and the HTML report left out).

Run twice in a child process with its own, empty numba cache: the first run
compiles every kernel in-process, the second loads them from the cache. Both
must give the same bytes (with value-changing fast-math flags they did not:
see ``flightopt.simulate.layout.FAST``). Under ``make test`` on a fresh cache
the first run is the build step's (``golden_outputs.py first-run``, which
compiled the kernels running these commands): the test adds the cached run."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from golden_outputs import FIRST_RUN, GOLDEN

pytestmark = pytest.mark.slow
HERE = Path(__file__).resolve().parent


def _digest(out: Path, cache: Path | None) -> dict:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache)) if cache is not None else dict(os.environ)
    r = subprocess.run([sys.executable, str(HERE / "golden_outputs.py"), "digest", str(out)], env=env,
                       cwd=HERE.parent, capture_output=True, text=True, timeout=1200)
    assert r.returncode == 0, r.stderr[-2000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


def _first_run() -> dict | None:
    """The digests of ``make test``'s build step when it compiled the kernels
    for these very sources (tests/golden_outputs.py first-run), else None."""
    from flightopt import _kernel_cache

    try:
        d = json.loads(FIRST_RUN.read_text())
    except (OSError, ValueError):
        return None
    return d["digests"] if d.get("compiled") and d.get("sources") == _kernel_cache.sources_hash() else None


def test_outputs_unchanged_compiled_and_cached(tmp_path):
    want = json.loads(GOLDEN.read_text())
    cache = tmp_path / "numba-cache"
    first = _first_run()
    if first is not None:
        # make test compiled every kernel while running the commands (a fresh cache): that is the "compiled"
        # run; the "cached" one loads the kernels from the package's cache it filled
        runs = (("compiled (make test's build step)", lambda: first),
                ("cached", lambda: _digest(tmp_path / "cached", None)))
    else:
        runs = tuple((run, lambda run=run: _digest(tmp_path / run, cache)) for run in ("compiled", "cached"))
    for run, get in runs:
        got = get()
        for name in want:
            changed = sorted(k for k in set(want[name]) | set(got[name]) if want[name].get(k) != got[name].get(k))
            assert not changed, f"{run} run, {name}: files differ from the golden outputs: {changed[:10]}"
