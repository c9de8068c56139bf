"""The aircraft-performance backends, one table: name -> compiled-dispatch
id, loader, kernels module, description. It feeds the scenario validation
(``aircraft.backend``), the CLI's ``--backend`` choices, :func:`flightopt.aircraft.load`
and the compiled dispatch (:mod:`flightopt.aircraft.kernels`, which refuses
to import when a backend has no branch). Light on purpose: no numba, no
backend library is imported here.

To add a backend: a module in ``flightopt/aircraft/`` with the compiled
physics functions, a loader returning an ``AircraftModel``, a row here and
a branch per function in ``aircraft/kernels.py``.
"""

from __future__ import annotations

from dataclasses import dataclass

from flightopt.errors import AircraftError


@dataclass(frozen=True)
class Backend:
    name: str
    id: int                 # the branch of the compiled dispatch
    loader: str             # "module:function" (type, path, version) -> AircraftModel
    kernels: str            # the module holding the compiled drag, thrust, fuel_flow, ... functions
    description: str


REGISTRY: dict[str, Backend] = {b.name: b for b in (
    Backend("ps", 0, "flightopt.aircraft:_load_ps_type", "flightopt.aircraft.ps",
            "Poll-Schumann (pycontrails' parameters)"),
    Backend("openap", 1, "flightopt.aircraft:_load_openap_type", "flightopt.aircraft.openap", "OpenAP"),
    Backend("bada4", 2, "flightopt.aircraft:_load_bada4", "flightopt.aircraft.bada4",
            "BADA 4 through pyBADA (your licensed data, or pyBADA's DUMMY aircraft)"),
)}
NAMES: tuple[str, ...] = tuple(REGISTRY)


def get(name: str) -> Backend:
    """The backend called ``name``; AircraftError listing the names otherwise."""
    try:
        return REGISTRY[name]
    except KeyError:
        raise AircraftError(f"backend {name!r} is not available; choose one of {', '.join(NAMES)}") from None


def by_id(backend_id: int) -> Backend:
    """The backend of a compiled-dispatch id; AircraftError otherwise."""
    for b in REGISTRY.values():
        if b.id == backend_id:
            return b
    raise AircraftError(f"backend id {backend_id} is not registered; known: "
                        f"{', '.join(f'{b.id} ({b.name})' for b in REGISTRY.values())}")
