"""Whole commands against the outputs pinned before the restructure
(tests/golden/manifest.json, written by ``python tests/golden_outputs.py
capture DIR``): every output file byte-identical (JSON compared without its
wall-clock keys; images and the HTML report left out)."""

import json

import pytest

from golden_outputs import GOLDEN, run_all

pytestmark = pytest.mark.slow


def test_outputs_unchanged(tmp_path):
    want = json.loads(GOLDEN.read_text())
    got = run_all(tmp_path)
    for name in want:
        changed = sorted(k for k in set(want[name]) | set(got[name]) if want[name].get(k) != got[name].get(k))
        assert not changed, f"{name}: files differ from the golden outputs: {changed[:10]}"
