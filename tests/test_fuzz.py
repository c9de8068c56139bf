"""A short fuzzing pass (2,000 inputs per harness; `make fuzz` runs 100,000):
only flightopt.errors exceptions may escape the loaders."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("atheris")
FUZZ = Path(__file__).resolve().parents[1] / "fuzz"


def test_short_fuzz_pass_finds_nothing(tmp_path):
    p = subprocess.run([sys.executable, str(FUZZ / "run.py"), "--runs", "2000"], capture_output=True, text=True,
                       timeout=600)
    assert p.returncode == 0, p.stdout + p.stderr[-3000:]
    last = p.stdout.strip().splitlines()[-1]
    assert last.startswith("RESULT ") and "crashes=0" in last
    for name in ("grib", "scenario", "tracks", "plan", "airspace", "flights"):
        assert f"{name}=2000" in last


@pytest.mark.parametrize("data", [b"", b"GRIB", b"GRIB\x00\x00\x00\x02" + b"\xff" * 40, b"\x89HDF\r\n\x1a\n" + b"\x00" * 30,
                                  b"PAR1" + b"\x00" * 12, b"{\"result\": {\"response\": {\"data\": {\"flight\": "
                                  b"{\"track\": [{}]}}}}}", b"time,lat,lon,alt_ft\nx,1,2,3\n"])
def test_regressions_only_typed_errors(data):
    sys.path.insert(0, str(FUZZ))
    import targets

    for t in targets.TARGETS.values():
        t(data)


def test_regression_empty_scenario_text_without_a_source():
    """Found by the scenario harness: parse_scenario(text, None) raised TypeError."""
    from flightopt.errors import ScenarioError
    from flightopt.scenario import parse_scenario

    for text in ("", "# nothing\n"):
        with pytest.raises(ScenarioError, match="empty scenario"):
            parse_scenario(text, None)
