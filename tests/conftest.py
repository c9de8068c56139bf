"""Shared fixtures: paths of the real data and small generated forecasts."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np
import pytest

from flightopt.weather.synthetic import moving_jet, write_grib2

# forecast areas read by the tests (and the commands they start) are cached here, not in the user's ~/.cache
os.environ.setdefault("FLIGHTOPT_CACHE_DIR", os.path.join(tempfile.gettempdir(), f"flightopt-test-cache-{os.getuid()}"))

REPO = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("FLIGHTOPT_SHARED_DATA", REPO.parent / "shared" / "data"))
TESTDATA = REPO / "tests" / "data"

T_START = np.datetime64("2011-01-15T12:00", "s")
T_START_S = float(T_START.astype(np.int64))


def shared_file(name: str) -> Path:
    """A file of ../shared/data, or the copy kept in tests/data; skip if neither."""
    for base in (TESTDATA, SHARED):
        p = base / name
        if p.exists():
            return p
    pytest.skip(f"{name} not available")


analytic_field = moving_jet(T_START_S)


@pytest.fixture(scope="session")
def multistep_grib(tmp_path_factory):
    """A 3-step (3-hourly) GRIB2 forecast over the North Atlantic, levels 200-400 hPa."""
    path = tmp_path_factory.mktemp("wx") / "multistep.grib2"
    times = [T_START + np.timedelta64(3 * k, "h") for k in range(3)]
    write_grib2(str(path), times, [200, 250, 300, 350, 400], np.arange(70.0, 19.0, -1.5),
                np.arange(-90.0, 10.1, 2.0), analytic_field)
    return path
