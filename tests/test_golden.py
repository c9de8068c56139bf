"""Whole commands against the outputs pinned before the restructure
(tests/golden/manifest.json, written by ``python tests/golden_outputs.py
capture DIR``): every output file byte-identical (JSON compared without its
wall-clock keys; images and the HTML report left out).

Run twice in a child process with its own, empty numba cache: the first run
compiles every kernel in-process, the second loads them from the cache. Both
must give the same bytes (with value-changing fast-math flags they did not:
see ``flightopt.simulate.layout.FAST``)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from golden_outputs import GOLDEN

pytestmark = pytest.mark.slow
HERE = Path(__file__).resolve().parent


def _digest(out: Path, cache: Path) -> dict:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    r = subprocess.run([sys.executable, str(HERE / "golden_outputs.py"), "digest", str(out)], env=env,
                       cwd=HERE.parent, capture_output=True, text=True, timeout=1200)
    assert r.returncode == 0, r.stderr[-2000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_outputs_unchanged_compiled_and_cached(tmp_path):
    want = json.loads(GOLDEN.read_text())
    cache = tmp_path / "numba-cache"
    for run in ("compiled", "cached"):
        got = _digest(tmp_path / run, cache)
        for name in want:
            changed = sorted(k for k in set(want[name]) | set(got[name]) if want[name].get(k) != got[name].get(k))
            assert not changed, f"{run} run, {name}: files differ from the golden outputs: {changed[:10]}"
