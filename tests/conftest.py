"""Shared fixtures: paths of the real data and small generated forecasts."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from flightopt.weather.synthetic import write_grib2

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


def analytic_field(var, t_s, p_pa, lat, lon):
    """A smooth, non-linear field that changes with time (for 4D tests)."""
    h = (t_s - T_START_S) / 3600.0
    jet = np.exp(-((lat - 45.0 - 0.5 * h) / 8.0) ** 2)
    if var == "T":
        return 220.0 + 0.3 * (60.0 - lat) + 2e-4 * (p_pa - 25000.0) + 0.2 * h + 3.0 * np.sin(np.radians(3 * lon))
    if var == "U":
        return 10.0 + 60.0 * jet * (1.0 + 1e-5 * (p_pa - 30000.0)) + 0.5 * h
    return 5.0 * np.cos(np.radians(2 * lon + 10 * h)) - 2e-5 * p_pa


@pytest.fixture(scope="session")
def multistep_grib(tmp_path_factory):
    """A 3-step (3-hourly) GRIB2 forecast over the North Atlantic, levels 200-400 hPa."""
    path = tmp_path_factory.mktemp("wx") / "multistep.grib2"
    times = [T_START + np.timedelta64(3 * k, "h") for k in range(3)]
    write_grib2(str(path), times, [200, 250, 300, 350, 400], np.arange(70.0, 19.0, -1.5),
                np.arange(-90.0, 10.1, 2.0), analytic_field)
    return path
