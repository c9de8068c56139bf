"""The performance tables the backends read at load time, kept in the package
(``data/aircraft_tables.json``) so that loading an aircraft does not import
pycontrails (about 1 s) or OpenAP (about 0.8 s): pycontrails' Poll-Schumann
parameter table and synonyms, OpenAP's type list and type data.

The snapshot records the library versions it was made from; it is used only
when the installed versions are the same (read from the package metadata,
without importing the libraries), else the libraries are read directly.
``python -m flightopt.aircraft.snapshot`` writes a new snapshot from the
installed libraries; tests/test_aircraft.py checks it equals them.
"""

from __future__ import annotations

import dataclasses
import json
from functools import lru_cache
from importlib import metadata, resources
from types import SimpleNamespace

SNAPSHOT = "aircraft_tables.json"


def installed(dist: str) -> str | None:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


def build() -> dict:
    """The tables from the installed pycontrails and OpenAP."""
    from openap import prop
    from pycontrails.models.ps_model.ps_aircraft_params import load_aircraft_engine_params
    from pycontrails.models.ps_model.ps_model import get_aircraft_synonym_dict_ps

    types = sorted(t.upper() for t in prop.available_aircraft())
    return {"pycontrails": installed("pycontrails"), "openap": installed("openap"),
            "ps": {k: dataclasses.asdict(v) for k, v in load_aircraft_engine_params().items()},
            "ps_synonyms": dict(get_aircraft_synonym_dict_ps()),
            "openap_types": types, "openap_aircraft": {t: prop.aircraft(t.lower()) for t in types}}


@lru_cache(maxsize=1)
def _shipped() -> dict:
    try:
        return json.loads((resources.files("flightopt") / "data" / SNAPSHOT).read_text())
    except (OSError, ValueError):
        return {}


def _usable(lib: str) -> bool:
    snap = _shipped()
    return bool(snap) and snap.get(lib) == installed(lib)


def ps_table() -> tuple[dict, dict]:
    """({ICAO type: PS parameters (attributes as pycontrails' PSAircraftEngineParams)}, synonyms)."""
    if _usable("pycontrails"):
        snap = _shipped()
        return {k: SimpleNamespace(**v) for k, v in snap["ps"].items()}, dict(snap["ps_synonyms"])
    from pycontrails.models.ps_model.ps_aircraft_params import load_aircraft_engine_params
    from pycontrails.models.ps_model.ps_model import get_aircraft_synonym_dict_ps

    return load_aircraft_engine_params(), get_aircraft_synonym_dict_ps()


def openap_types() -> frozenset:
    """The ICAO types OpenAP has data for (upper case)."""
    if _usable("openap"):
        return frozenset(_shipped()["openap_types"])
    from openap import prop

    return frozenset(t.upper() for t in prop.available_aircraft())


def openap_aircraft(t: str) -> dict:
    """OpenAP's type data (``openap.prop.aircraft``) of ICAO type ``t``."""
    if _usable("openap"):
        return json.loads(json.dumps(_shipped()["openap_aircraft"][t.upper()]))     # a copy
    from openap import prop

    return prop.aircraft(t.lower())


if __name__ == "__main__":
    print(json.dumps(build(), sort_keys=True))
