"""The aircraft model: one interface over the performance backends, and the
flight envelope of METHOD.md section 4.

A backend is a module of array-agnostic functions (numpy arrays from Python,
scalars in numba) with the signatures

    drag(P, mass, h, p, tas, temp, n)        -> N
    thrust(P, rating, h, p, tas, temp)       -> N      rating 0 MCMB, 1 MCRZ, 2 IDLE
    fuel_flow(P, thrust, h, p, tas, temp)    -> kg/s
    idle_fuel_flow(P, h, p, tas, temp)       -> kg/s

(h pressure altitude m, p its ISA pressure Pa, tas m/s, temp K, P the
backend's parameter vector). :class:`AircraftModel` wires a backend and a
type's parameters together and adds the envelope rules.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import ModuleType

import numpy as np
from numba import njit

from flightopt import atmosphere as isa
from flightopt.errors import AircraftError
from flightopt.units import FPM, FT, KT
from flightopt.units import G0 as G

MCMB, MCRZ, IDLE = 0, 1, 2
RATINGS = {"MCMB": MCMB, "MCRZ": MCRZ, "IDLE": IDLE}

# envelope rules (METHOD.md section 4)
CLIMB_MARGIN_FPM = 300.0       # still able to climb this fast ...
MARGIN_LOAD_FACTOR = 1.2       # ... at this load factor, with MCRZ thrust
VMO_MARGIN_KT = 10.0           # explored CAS up to VMO - 10 kt
MMO_MARGIN = 0.01              # explored Mach up to MMO - 0.01
STABILITY_DMACH = 0.005        # speed stability: drag must not fall when Mach drops this much
MACH_STEP = 0.001
ALT_STEP_FT = 1000.0


@dataclass(frozen=True, eq=False)
class AircraftModel:
    """A type's performance model (SI in, SI out, vectorised)."""

    type: str
    backend: str
    backend_version: str
    name: str
    mtow_kg: float
    oew_kg: float
    max_payload_kg: float
    mzfw_kg: float
    max_fuel_kg: float
    vmo_ms: float                 # VMO as CAS, m/s
    mmo: float
    max_alt_m: float
    wing_area_m2: float
    n_engines: int
    params: np.ndarray
    module: ModuleType = field(repr=False)
    notes: tuple = ()

    # ------------------------------------------------------------ compiled kernels
    @property
    def backend_id(self) -> int:
        """Backend id of the compiled dispatch (:mod:`flightopt.backends`); an unregistered backend raises."""
        from flightopt import backends

        return backends.get(self.backend).id

    @property
    def kernels(self):
        """Compiled (numba) (drag, thrust, fuel_flow, idle_fuel_flow) of the backend."""
        return compiled_kernels(self.module)

    # ------------------------------------------------------------ physics (numpy)
    def _state(self, alt, tas, temp):
        alt = np.asarray(alt, dtype=np.float64)
        return alt, isa.pressure(alt), np.asarray(tas, dtype=np.float64), np.asarray(temp, dtype=np.float64)

    def drag(self, mass, alt, tas, temp, load_factor=1.0):
        """Clean drag [N] at mass [kg], pressure altitude [m], TAS [m/s], temperature [K]."""
        h, p, v, t = self._state(alt, tas, temp)
        return self.module.drag(self.params, np.asarray(mass, dtype=np.float64), h, p, v, t,
                                np.asarray(load_factor, dtype=np.float64))

    def thrust(self, rating, alt, mach, temp):
        """Thrust [N] at a rating ('MCMB', 'MCRZ', 'IDLE' or 0/1/2), altitude [m], Mach, temperature [K]."""
        r = RATINGS[rating.upper()] if isinstance(rating, str) else int(rating)
        h, p, _, t = self._state(alt, 0.0, temp)
        return self.module.thrust(self.params, r, h, p, isa.mach_to_tas(np.asarray(mach, dtype=float), t), t)

    def fuel_flow(self, thrust, alt, mach, temp):
        """Fuel flow [kg/s] delivering ``thrust`` [N] at altitude [m], Mach, temperature [K]."""
        h, p, _, t = self._state(alt, 0.0, temp)
        return self.module.fuel_flow(self.params, np.asarray(thrust, dtype=np.float64), h, p,
                                     isa.mach_to_tas(np.asarray(mach, dtype=float), t), t)

    def idle_fuel_flow(self, alt, mach, temp):
        """Fuel flow [kg/s] at idle thrust."""
        h, p, _, t = self._state(alt, 0.0, temp)
        return self.module.idle_fuel_flow(self.params, h, p, isa.mach_to_tas(np.asarray(mach, dtype=float), t), t)

    def level_fuel_flow(self, mass, alt, mach, temp):
        """Fuel flow [kg/s] in steady level flight (thrust = drag)."""
        t = np.asarray(temp, dtype=np.float64)
        tas = isa.mach_to_tas(np.asarray(mach, dtype=float), t)
        return self.fuel_flow(self.drag(mass, alt, tas, t), alt, mach, t)

    # ------------------------------------------------------------ envelope
    def climb_margin_fpm(self, mass, alt, mach, temp):
        """Rate of climb [ft/min] available with MCRZ thrust at load factor 1.2."""
        t = np.asarray(temp, dtype=np.float64)
        tas = isa.mach_to_tas(np.asarray(mach, dtype=float), t)
        excess = self.thrust(MCRZ, alt, mach, t) - self.drag(mass, alt, tas, t, MARGIN_LOAD_FACTOR)
        return excess * tas / (np.asarray(mass, dtype=float) * G) / FPM

    def mach_limits(self, alt):
        """(lowest, highest) Mach explored at altitude [m] from the speed limits alone:
        0.3 .. min(MMO - 0.01, Mach of VMO - 10 kt)."""
        p = isa.pressure(np.asarray(alt, dtype=float))
        m_vmo = isa.cas_to_mach(self.vmo_ms - VMO_MARGIN_KT * KT, p)
        return np.full(np.shape(p), 0.3), np.minimum(self.mmo - MMO_MARGIN, m_vmo)

    def min_drag_mach(self, mass, alt, temp):
        """Mach of minimum drag at (mass, altitude, temperature): below it speed is unstable."""
        mass, alt, temp = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (mass, alt, temp)))
        machs = np.arange(0.3, self.mmo + 1e-9, MACH_STEP)
        tas = isa.mach_to_tas(machs[:, None], temp.ravel()[None, :])
        d = self.drag(mass.ravel()[None, :], alt.ravel()[None, :], tas, temp.ravel()[None, :])
        return machs[np.argmin(d, axis=0)].reshape(mass.shape)

    def is_valid(self, mass, alt, mach, temp):
        """True where (mass, altitude [m], Mach, temperature [K]) is inside the envelope:
        speed limits, altitude limit, above the minimum-drag Mach, lift limit,
        and the 300 ft/min MCRZ climb margin at load factor 1.2."""
        mass, alt, mach, temp = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (mass, alt, mach, temp)))
        lo, hi = self.mach_limits(alt)
        ok = (mach >= lo - 1e-9) & (mach <= hi + 1e-9) & (alt <= self.max_alt_m + 1e-6)
        ok &= mach >= self.min_drag_mach(mass, alt, temp) - 1e-9
        ok &= mach >= self.min_mach_lift(mass, alt) - 1e-9
        ok &= self.climb_margin_fpm(mass, alt, mach, temp) >= CLIMB_MARGIN_FPM
        return ok

    def min_mach_lift(self, mass, alt):
        """Lowest Mach at which the wing carries the mass (backend's lift limit; 0 if it has none)."""
        f = getattr(self.module, "min_mach_by_lift", None)
        if f is None:
            return np.zeros(np.broadcast(np.asarray(mass), np.asarray(alt)).shape)
        mass, alt = np.broadcast_arrays(np.asarray(mass, dtype=float), np.asarray(alt, dtype=float))
        return f(self.params, mass, isa.pressure(alt))

    def speed_range(self, mass, alt, temp):
        """(mach_min, mach_max) of the valid speeds at (mass, altitude [m],
        temperature [K]) on a 0.001 Mach grid; NaNs when no speed is valid."""
        lo, hi = self.mach_limits(alt)
        machs = np.arange(0.3, float(np.max(hi)) + 1e-9, MACH_STEP)
        ok = self.is_valid(mass, alt, machs, temp)
        if not ok.any():
            return np.nan, np.nan
        return float(machs[ok].min()), float(machs[ok].max())

    def ceiling(self, mass, mach, temp_profile=None):
        """Highest altitude [m] (a multiple of 1,000 ft, <= the maximum operating
        altitude) where a climb of 300 ft/min is still possible with MCRZ thrust
        at load factor 1.2, at ``mass`` [kg] and ``mach``; ``temp_profile(alt_m)``
        gives the temperature [K] (default ISA). NaN when no altitude qualifies
        (an empty envelope)."""
        alts = np.arange(10000.0, np.floor(self.max_alt_m / FT / ALT_STEP_FT) * ALT_STEP_FT + 1.0, ALT_STEP_FT) * FT
        temp = temp_profile(alts) if temp_profile is not None else isa.temperature_isa(alts)
        mass, mach = np.broadcast_arrays(np.asarray(mass, dtype=float), np.asarray(mach, dtype=float))
        ok = self.climb_margin_fpm(mass[..., None], alts, mach[..., None], temp) >= CLIMB_MARGIN_FPM
        top = np.where(ok.any(axis=-1), alts[::-1][np.argmax(ok[..., ::-1], axis=-1)], np.nan)
        return top if top.ndim else float(top)

    def envelope_table(self, alts_m, masses_kg, temps_k, mach_lo: float = 0.3, mach_hi: float | None = None):
        """Valid Mach range (lo, hi) for every (altitude, mass): arrays (n_alt, n_mass),
        NaN where no speed is valid. ``temps_k`` gives the temperature [K] at each
        altitude. The same rules as :meth:`is_valid`, on a 0.001 Mach grid, vectorised."""
        alts = np.asarray(alts_m, dtype=float)[:, None, None]
        masses = np.asarray(masses_kg, dtype=float)[None, :, None]
        temps = np.asarray(temps_k, dtype=float)[:, None, None]
        _, m_top = self.mach_limits(np.asarray(alts_m, dtype=float))
        hi = float(np.max(m_top)) if mach_hi is None else mach_hi
        machs = np.arange(mach_lo, hi + 1e-9, MACH_STEP)[None, None, :]
        tas = isa.mach_to_tas(machs, temps)
        d = self.drag(masses, alts, tas, temps)
        stable = np.empty(d.shape, dtype=bool)
        stable[..., 1:] = d[..., 1:] >= d[..., :-1]
        stable[..., 0] = stable[..., 1] if d.shape[-1] > 1 else True
        margin = (self.thrust(MCRZ, alts, machs, temps) - self.drag(masses, alts, tas, temps, MARGIN_LOAD_FACTOR)) \
            * tas / (masses * G) / FPM >= CLIMB_MARGIN_FPM
        ok = stable & margin & (machs <= m_top[:, None, None] + 1e-9) & (alts <= self.max_alt_m + 1e-6)
        ok &= machs >= self.min_mach_lift(masses[..., 0], alts[..., 0])[..., None] - 1e-9
        any_ok = ok.any(axis=-1)
        m = np.broadcast_to(machs, ok.shape)
        lo = np.where(any_ok, np.where(ok, m, np.inf).min(axis=-1), np.nan)
        hi_v = np.where(any_ok, np.where(ok, m, -np.inf).max(axis=-1), np.nan)
        return lo, hi_v

    def info(self) -> dict:
        return {"type": self.type, "name": self.name, "backend": self.backend,
                "backend_version": self.backend_version, "mtow_kg": self.mtow_kg, "oew_kg": self.oew_kg,
                "max_payload_kg": self.max_payload_kg, "mzfw_kg": self.mzfw_kg, "max_fuel_kg": self.max_fuel_kg,
                "vmo_kt": self.vmo_ms / KT, "mmo": self.mmo, "max_alt_ft": self.max_alt_m / FT,
                "wing_area_m2": self.wing_area_m2, "n_engines": self.n_engines, "notes": list(self.notes)}

    def check_point(self, mass_kg: float, alt_m: float, mach: float) -> None:
        """Raise AircraftError when a mass [kg], altitude [m] or Mach is outside the model's range."""
        self.check_mass(mass_kg)
        if not 0.0 <= alt_m <= self.max_alt_m * (1 + 1e-9):
            raise AircraftError(f"altitude {alt_m / FT:.0f} ft is outside 0 .. {self.max_alt_m / FT:.0f} ft "
                                f"(the {self.type} maximum)")
        if not 0.2 <= mach <= self.mmo:
            raise AircraftError(f"Mach {mach:g} is outside 0.2 .. {self.mmo:g} (the {self.type} MMO)")

    def check_mass(self, mass_kg: float) -> None:
        if mass_kg > self.mtow_kg * (1 + 1e-9):
            raise AircraftError(f"mass {mass_kg:.0f} kg is above the {self.type} MTOW {self.mtow_kg:.0f} kg")
        if mass_kg < self.oew_kg:
            raise AircraftError(f"mass {mass_kg:.0f} kg is below the {self.type} OEW {self.oew_kg:.0f} kg")


_KERNELS: dict = {}


def compiled_kernels(module):
    """(drag, thrust, fuel_flow, idle_fuel_flow) of a backend module, numba-compiled (cached per module)."""
    k = _KERNELS.get(module.__name__)
    if k is None:
        k = tuple(njit(cache=False)(getattr(module, n)) for n in ("drag", "thrust", "fuel_flow", "idle_fuel_flow"))
        _KERNELS[module.__name__] = k
    return k
