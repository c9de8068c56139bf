"""Fuzz targets: each takes the fuzzer's bytes and may only raise
``flightopt.errors.FlightoptError``; anything else is a bug."""

from __future__ import annotations

import os
import tempfile

from flightopt.errors import FlightoptError

_TMP = tempfile.mkdtemp(prefix="flightopt-fuzz-")


def _file(data: bytes, suffix: str) -> str:
    path = os.path.join(_TMP, "input" + suffix)
    with open(path, "wb") as fh:
        fh.write(data)
    return path


def grib(data: bytes) -> None:
    from flightopt import weather

    try:
        weather.load([_file(data, ".grib2")])
    except FlightoptError:
        pass


def scenario(data: bytes) -> None:
    """The real entry point: a TOML file on disk, its bytes as they are."""
    from flightopt.scenario import load_scenario

    try:
        sc = load_scenario(_file(data, ".toml"), check=False)
        sc.endpoints()
        sc.vertical.cruise_levels_ft()
    except FlightoptError:
        pass


def tracks(data: bytes) -> None:
    from flightopt import tracks as T

    # the first byte picks the file name's suffix; readers detect the format from the content
    suffix = (".json", ".csv", ".parquet")[data[0] % 3] if data else ".json"
    try:
        tr = T.clean(T.read(_file(data[1:], suffix)))
        T.info(tr)
    except FlightoptError:
        pass


def plan(data: bytes) -> None:
    """A plan JSON file on disk, its bytes as they are."""
    from flightopt.plan import FlightPlan

    try:
        FlightPlan.load(_file(data, ".json"))
    except FlightoptError:
        pass


def airspace(data: bytes) -> None:
    """An airspace GeoJSON file on disk, then its table on a small grid."""
    from flightopt import airspace as A

    try:
        areas = A.load(_file(data, ".geojson"))
        A.build(areas, _small_grid())
    except FlightoptError:
        pass


def flights(data: bytes) -> None:
    """A batch FLIGHTS.csv on disk, every row made a scenario on the demo template."""
    from flightopt.scenario import load_scenario
    from flightopt.workflows import batch

    try:
        tpl = load_scenario("demo", check=False)
        for row in batch.read_flights(_file(data, ".csv"))[:3]:
            batch.flight_scenario(row, tpl)
    except FlightoptError:
        pass


_GRID = []


def _small_grid():
    from flightopt import grid

    if not _GRID:
        _GRID.append(grid.build((51.5, -1.0), (45.0, -30.0), step_nm=100, max_dev_nm=200, lateral_step_nm=20))
    return _GRID[0]


TARGETS = {"grib": grib, "scenario": scenario, "tracks": tracks, "plan": plan, "airspace": airspace,
           "flights": flights}
