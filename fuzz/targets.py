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
    from flightopt.scenario import parse_scenario

    try:
        sc = parse_scenario(data.decode("utf-8", errors="replace"), "fuzz.toml")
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
    from flightopt.plan import FlightPlan

    try:
        FlightPlan.from_json(data.decode("utf-8", errors="replace"), "fuzz")
    except FlightoptError:
        pass


TARGETS = {"grib": grib, "scenario": scenario, "tracks": tracks, "plan": plan}
