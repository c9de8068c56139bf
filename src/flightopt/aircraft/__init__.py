"""Aircraft performance: Poll-Schumann (default), OpenAP, and the envelope.

>>> from flightopt import aircraft
>>> ac = aircraft.load("B77W")              # Poll-Schumann (pycontrails' parameters)
>>> ac.ceiling(300_000, 0.84) / 0.3048      # ft
"""

from __future__ import annotations

import difflib
from functools import lru_cache

import numpy as np

from flightopt import atmosphere as isa
from flightopt import backends
from flightopt.aircraft import openap as _oa
from flightopt.aircraft import ps as _ps
from flightopt.aircraft import snapshot
from flightopt.aircraft.base import IDLE, MCMB, MCRZ, RATINGS, AircraftModel
from flightopt.errors import AircraftError
from flightopt.units import FT, KT

BACKENDS = backends.NAMES

__all__ = ["load", "available", "AircraftModel", "MCMB", "MCRZ", "IDLE", "RATINGS", "BACKENDS"]


@lru_cache(maxsize=1)
def _ps_table():
    return snapshot.ps_table()


@lru_cache(maxsize=1)
def _openap_types() -> frozenset:
    return snapshot.openap_types()


def available() -> dict:
    """{backend: sorted list of ICAO types it covers} for 'ps' and 'openap'."""
    tab, syn = _ps_table()
    return {"ps": sorted(set(tab) | {k for k, v in syn.items() if v in tab}), "openap": sorted(_openap_types())}


def _ps_type(t: str):
    tab, syn = _ps_table()
    if t in tab:
        return t
    s = syn.get(t)
    return s if s in tab else None


def load(type: str, backend: str | None = None, path: str | None = None,  # noqa: A002
         bada_version: str = "DUMMY") -> AircraftModel:
    """Performance model of an aircraft type.

    ``backend``: None (Poll-Schumann when it covers the ICAO type, else
    OpenAP), 'ps', 'openap' or 'bada4'. For 'bada4', ``type`` is the BADA 4
    aircraft name (e.g. 'Dummy-TWIN'), ``path`` the folder holding the user's
    BADA 4 version folders (default: pyBADA's shipped DUMMY data) and
    ``bada_version`` the version folder ('4.2', '4.3', 'DUMMY').
    Raises AircraftError for an unknown type (listing close names), backend,
    BADA version or missing BADA files."""
    if backend is not None:
        backends.get(backend)                    # an unknown name: one error listing the registered ones
    if backend == "bada4":
        return _loader(backend)(type.strip(), path, bada_version)
    t = type.strip().upper()
    if backend is None:
        backend = "ps" if _ps_type(t) else "openap" if t in _openap_types() else None
    covered = _ps_type(t) if backend == "ps" else (t if t in _openap_types() else None) if backend == "openap" else None
    if covered is None:
        pool = set(available()["ps"]) | _openap_types() if backend is None else set(available()[backend])
        close = difflib.get_close_matches(t, sorted(pool), n=5, cutoff=0.5)
        where = f"backend {backend}" if backend else "any backend (ps, openap)"
        hint = f"; close names: {', '.join(close)}" if close else ""
        raise AircraftError(f"aircraft type {t!r} is not covered by {where}{hint}")
    return _loader(backend)(t, path, bada_version)


def _loader(name: str):
    """The registered loader of a backend (flightopt.backends)."""
    import importlib

    mod, _, fn = backends.get(name).loader.partition(":")
    return getattr(importlib.import_module(mod), fn)


def _load_ps_type(t: str, path=None, version=None) -> AircraftModel:
    return _load_ps(t, _ps_type(t))


def _load_openap_type(t: str, path=None, version=None) -> AircraftModel:
    return _load_openap(t)


def _openap_limits(t: str):
    if t not in _openap_types():
        return None
    return snapshot.openap_aircraft(t)


@lru_cache(maxsize=64)
def _load_ps(t: str, ps_type: str) -> AircraftModel:
    atyp = _ps_table()[0][ps_type]
    oa = _openap_limits(t)
    notes = []
    if oa is not None:
        max_fuel = oa["limits"]["MFC"] * _oa.FUEL_DENSITY
        notes.append(f"max fuel from OpenAP's capacity {oa['limits']['MFC']:.0f} L x {_oa.FUEL_DENSITY} kg/L")
    else:
        max_fuel = atyp.amass_mtow - atyp.amass_oew
        notes.append("max fuel not in the PS table: taken as MTOW - OEW (an upper bound)")
    if oa is not None:
        vmo = float(oa["limits"]["VMO"]) * KT
        notes.append("VMO from OpenAP's type data (the PS table's impact-pressure limit implies a higher VMO)")
    else:
        vmo = float(isa.A0 * np.sqrt(5.0 * ((atyp.p_i_max / isa.P0 + 1.0) ** (2.0 / 7.0) - 1.0)))
        notes.append("VMO from the PS table's maximum impact pressure")
    if ps_type != t:
        notes.append(f"PS parameters of {ps_type} (synonym of {t})")
    notes.append(f"MCRZ = {_ps.MCRZ_FACTOR} x maximum available (max continuous climb) thrust")
    return AircraftModel(type=t, backend="ps", backend_version=_ps.version(),
                         name=f"{atyp.manufacturer} {atyp.aircraft_type}", mtow_kg=float(atyp.amass_mtow),
                         oew_kg=float(atyp.amass_oew), max_payload_kg=float(atyp.amass_mpl),
                         mzfw_kg=float(atyp.amass_mzfw), max_fuel_kg=float(max_fuel), vmo_ms=vmo,
                         mmo=float(atyp.max_mach_num), max_alt_m=float(atyp.fl_max) * 100.0 * FT,
                         wing_area_m2=float(atyp.wing_surface_area), n_engines=int(atyp.n_engine),
                         params=_ps.params(atyp), module=_ps, notes=tuple(notes))


@lru_cache(maxsize=64)
def _load_openap(t: str) -> AircraftModel:
    try:
        P = _oa.params(t.lower())
    except Exception as e:   # OpenAP raises ValueError/KeyError for types without a drag polar or engine
        raise AircraftError(f"OpenAP cannot build {t}: {e}") from None
    a = _openap_limits(t)
    lim = a["limits"]
    ps_type = _ps_type(t)
    notes = [f"MCMB = OpenAP climb thrust at {_oa.MCMB_ROC_FPM:g} ft/min; MCRZ = OpenAP cruise thrust; "
             f"IDLE = OpenAP descent idle"]
    if ps_type:
        atyp = _ps_table()[0][ps_type]
        mpl, mzfw = float(atyp.amass_mpl), float(atyp.amass_mzfw)
        notes.append(f"max payload and MZFW from the PS table ({ps_type})")
    else:
        mpl = float(lim["MLW"] - lim["OEW"])
        mzfw = float(lim["MLW"])
        notes.append("max payload taken as MLW - OEW (OpenAP has no MZFW)")
    return AircraftModel(type=t, backend="openap", backend_version=_oa.version(), name=a["aircraft"],
                         mtow_kg=float(lim["MTOW"]), oew_kg=float(lim["OEW"]), max_payload_kg=mpl, mzfw_kg=mzfw,
                         max_fuel_kg=float(lim["MFC"]) * _oa.FUEL_DENSITY, vmo_ms=float(lim["VMO"]) * KT,
                         mmo=float(lim["MMO"]), max_alt_m=float(lim["ceiling"]),
                         wing_area_m2=float(a["wing"]["area"]), n_engines=int(a["engine"]["number"]),
                         params=P, module=_oa, notes=tuple(notes))


@lru_cache(maxsize=16)
def _load_bada4(name: str, path: str | None, version: str) -> AircraftModel:
    try:
        from flightopt.aircraft import bada4 as _b4
    except ImportError:   # pragma: no cover - pyBADA is an optional extra
        raise AircraftError("backend bada4 needs pyBADA: pip install 'flightopt[bada]'") from None
    try:
        ac = _b4._bada4_aircraft(name, path, version)
    except ImportError:
        raise AircraftError("backend bada4 needs pyBADA: pip install 'flightopt[bada]'") from None
    return AircraftModel(type=name, backend="bada4", backend_version=f"{_b4.version()}, BADA {version}",
                         name=f"{ac.model} ({ac.engines})", mtow_kg=float(ac.MTOW), oew_kg=float(ac.OEW),
                         max_payload_kg=float(ac.MPL), mzfw_kg=float(ac.MZFW), max_fuel_kg=float(ac.MFL),
                         vmo_ms=float(ac.VMO) * KT, mmo=float(ac.MMO), max_alt_m=float(ac.hmo) * FT,
                         wing_area_m2=float(ac.S), n_engines=int(ac.n_eng), params=_b4.params(ac), module=_b4,
                         notes=("MCRZ/MCMB from the BADA 4 rating polynomials; IDLE = LIDL; ceiling by "
                                "flightopt's rule, not pyBADA's maxAltitude",))


def point_performance(ac: AircraftModel, mass_kg: float, alt_ft: float, mach: float, isa_dev: float = 0.0) -> dict:
    """Performance at one point (ISA + ``isa_dev`` K): drag [N], L/D, thrust
    at MCMB/MCRZ/IDLE [N], level-flight fuel flow [kg/h], specific range
    [NM/kg], the ceiling [ft] at that mass and Mach and the valid Mach range
    at that altitude (None where the envelope is empty)."""
    from flightopt.units import G0, KT_4DP, NM

    h = alt_ft * FT
    ac.check_point(mass_kg, h, mach)
    t = float(isa.temperature_isa(h)) + isa_dev
    tas = float(isa.mach_to_tas(mach, t))
    d = float(ac.drag(mass_kg, h, tas, t))
    ff = float(ac.fuel_flow(d, h, mach, t))
    ceiling = ac.ceiling(mass_kg, mach, lambda a: isa.temperature_isa(a) + isa_dev)
    lo, hi = ac.speed_range(mass_kg, h, t)
    return {"type": ac.type, "backend": ac.backend, "backend_version": ac.backend_version,
            "mass_kg": mass_kg, "alt_ft": alt_ft, "mach": mach, "isa_dev_k": isa_dev, "tas_kt": tas / KT_4DP,
            "drag_n": d, "lift_to_drag": mass_kg * G0 / d,
            "thrust_mcmb_n": float(ac.thrust("MCMB", h, mach, t)), "thrust_mcrz_n": float(ac.thrust("MCRZ", h, mach, t)),
            "thrust_idle_n": float(ac.thrust("IDLE", h, mach, t)), "fuel_flow_kgh": ff * 3600.0,
            "specific_range_nm_per_kg": tas / ff / NM,
            "ceiling_ft": None if np.isnan(ceiling) else round(ceiling / FT),
            "mach_min": None if np.isnan(lo) else round(lo, 3), "mach_max": None if np.isnan(hi) else round(hi, 3)}
