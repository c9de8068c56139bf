"""The reference plan of a recorded flight and the optimum it is compared with
(METHOD.md section 8, scenario ``wk24``).

The recorded track is cleaned and cut at its 10,000 ft points; the lateral
reference plan follows it within 5 NM (waypoints from the 5 NM rule, plus
waypoints 300 NM from both ends and where each recorded step climb starts);
its altitudes are the recorded cruise levels; only its speeds are optimised
(the GA on speed genes: population 30, 300 generations, best of 5 runs) with
the same mass, weather, cost index and simulator as the optimiser, which
then searches the whole routing grid. The reference plan is not on the
routing grid: it is simulated on a one-column route through its waypoints
(:func:`flightopt.grid.from_waypoints`), with cruise steps of at most 50 NM.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

from flightopt import aircraft as acmod
from flightopt import atmosphere as isa
from flightopt import grid as gridmod
from flightopt import simulate, tracks
from flightopt.errors import FlightoptError
from flightopt.optimize import ga
from flightopt.scenario import route_template
from flightopt.units import FT, NM, utc_iso

REFERENCE_GA = dict(population=30, generations=300, elites=2, children=16, mutants=6, randoms=6)
REFERENCE_RUNS = 5
MAX_DS_NM = 50.0                 # integration steps on the reference route (legs up to hundreds of NM)


def fuel_for_flight(ac, flight_time_s: float, payload_fraction: float = 0.5) -> dict:
    """Fuel on board for a recorded flight time: trip fuel at the aircraft's
    level fuel flow (FL350, M0.82, ISA, mid-trip mass) x 1.05 contingency +
    30 min at the end-of-trip flow; gross mass = OEW + payload_fraction x max
    payload + fuel, capped at MTOW and the maximum fuel (the cap lowers the fuel)."""
    h = 35_000 * FT
    t = float(isa.temperature_isa(h))
    zfm = ac.oew_kg + payload_fraction * ac.max_payload_kg
    fuel = 0.5 * ac.max_fuel_kg
    for _ in range(30):
        ff_mid = float(ac.level_fuel_flow(zfm + 0.55 * fuel, h, 0.82, t))
        trip = ff_mid * flight_time_s
        ff_end = float(ac.level_fuel_flow(zfm + 0.05 * fuel, h, 0.82, t))
        new = 1.05 * trip + 1800.0 * ff_end
        if abs(new - fuel) < 1.0:
            break
        fuel = new
    capped = min(fuel, ac.max_fuel_kg, ac.mtow_kg - zfm)
    return {"rule": "OEW + payload_fraction x max payload + fuel; fuel = 1.05 x trip fuel at the level fuel flow "
                    "(FL350, M0.82, ISA) over the recorded 10,000 ft -> 10,000 ft time + 30 min, capped at MTOW "
                    "and the maximum fuel",
            "payload_fraction": payload_fraction, "flight_time_h": round(flight_time_s / 3600.0, 3),
            "fuel_needed_kg": round(fuel), "fuel_kg": round(capped), "mass_kg": round(zfm + capped),
            "capped": bool(capped < fuel - 1.0)}


def track_scenario(tr: tracks.Track, i0: int, i1: int, scenario=None, aircraft: str | None = None,
                   backend: str | None = None):
    """The scenario of the recorded segment: ``scenario`` (or a default one)
    with the start and end at the track's 10,000 ft cut points and the start
    time of the climb point. Returns (scenario, mass notes)."""
    from flightopt.scenario import parse_scenario

    if scenario is None:
        atype = aircraft or tr.meta.get("aircraft")
        if not atype:
            raise FlightoptError("the track names no aircraft type: give --aircraft (e.g. A343)")
        ac = acmod.load(atype, backend or "ps")
        mass = fuel_for_flight(ac, float(tr.time_s[i1] - tr.time_s[i0]))
        text = f'''name = "track"
description = "recorded track {tr.meta.get('file', '')}"
[aircraft]
type = "{atype}"
{f'backend = "{backend}"' if backend else ""}
[start]
lat = {tr.lat[i0]:.6f}
lon = {tr.lon[i0]:.6f}
alt_ft = 10000
cas_kt = 250
time_utc = {utc_iso(tr.time_s[i0])}
payload_fraction = {mass['payload_fraction']}
fuel_kg = {mass['fuel_kg']}
[end]
lat = {tr.lat[i1]:.6f}
lon = {tr.lon[i1]:.6f}
alt_ft = 10000
cas_kt = 250
[weather]
files = ["embedded"]
'''
        sc = parse_scenario(text, None)
        g = sc.grid_model()
        sc = sc.derive(vertical=sc.vertical.model_copy(update=route_template(sc.vertical, g.n_seg, g.step_m / NM)))
        return sc, mass
    import datetime as dt

    start = scenario.start.model_copy(update={"lat": float(tr.lat[i0]), "lon": float(tr.lon[i0]), "airport": None,
                                              "along_track_nm": 0.0, "alt_ft": 10000.0, "cas_kt": 250.0,
                                              "time_utc": dt.datetime.fromtimestamp(float(tr.time_s[i0]),
                                                                                    dt.timezone.utc)})
    end = scenario.end.model_copy(update={"lat": float(tr.lat[i1]), "lon": float(tr.lon[i1]), "airport": None,
                                          "along_track_nm": 0.0, "alt_ft": 10000.0, "cas_kt": 250.0})
    sc = scenario.model_copy(update={"start": start, "end": end})
    if aircraft and aircraft != sc.aircraft.type:
        sc = sc.model_copy(update={"aircraft": sc.aircraft.model_copy(update={"type": aircraft})})
    return sc, {"rule": f"from the scenario {scenario.name!r}: {scenario.notes or 'its start mass settings'}"}


@dataclass
class Reference:
    route: tracks.ReferenceRoute
    ctx: object                  # simulation context on the reference route
    plan: object                 # FlightPlan (lateral all zeros on the route)
    result: object               # SimResult at the CI
    runs: list                   # total cost of each speed-GA run
    wall_s: float
    evaluations: int


def reference_context(sc, route: tracks.ReferenceRoute):
    """Simulation context on the reference route with its vertical template.
    The recorded flight is flown as it was: without the scenario's airspace
    constraints and via points (they bind the optimum only)."""
    alts = route.cruise_alt_ft
    v = sc.vertical.model_copy(update={"initial_cruise_node": route.initial_cruise_node,
                                       "change_nodes": tuple(route.change_nodes), "eoc_node": route.eoc_node,
                                       "cruise_alt_ft": (float(min(alts)), float(max(alts)))})
    sc_ref = sc.model_copy(update={"vertical": v, "constraints": type(sc.constraints)()})
    g = gridmod.from_waypoints(route.lat, route.lon, sc.grid.earth)
    return simulate.context(sc_ref, grid=g, max_ds_nm=MAX_DS_NM)


def reference_plan(sc, route: tracks.ReferenceRoute, ci: float, seed: int = 1, runs: int = REFERENCE_RUNS,
                   generations: int | None = None, progress=None) -> Reference:
    """Optimise the reference plan's speeds (best of ``runs`` speed-only GA
    runs, seeds seed .. seed + runs - 1)."""
    t0 = time.perf_counter()
    ctx = reference_context(sc, route)
    settings = ga.GASettings(**{**REFERENCE_GA, **({"generations": generations} if generations is not None else {})},
                             fixed_alts=tuple(int(a // 1000) for a in route.cruise_alt_ft))
    best, costs, evals = None, [], 0
    for r in range(runs):
        res = ga.run(ctx, ci, settings, seed=seed + r,
                     progress=(lambda g_, c_, v_, r=r: progress(r, g_, c_)) if progress else None)
        evals += res.evaluations
        costs.append(float(res.best_cost) if res.best_valid else math.inf)
        if res.best_valid and (best is None or res.best_cost < best.best_cost):
            best = res
        if res.interrupted:
            break
    if best is None:
        raise FlightoptError("no valid reference plan: the recorded levels and the speed ranges give no valid "
                             "flight for this aircraft and mass (try another --aircraft or the scenario's mass)")
    plan = best.plan()
    result = simulate.simulate(plan, ctx, ci=ci, trajectory=True)
    return Reference(route, ctx, plan, result, costs, time.perf_counter() - t0, evals)


def optimum(sc, ci: float, seed: int = 1, generations: int | None = None, progress=None, *,
            operators: str = "tuned", policy: str = "ncfp"):
    """The optimiser's plan on the scenario's routing grid (the GA with
    ``operators`` and ``policy``): (context, GAResult, SimResult)."""
    ctx = simulate.context(sc)
    st = ga.GASettings(operators=operators, policy=policy,
                       **({"generations": generations} if generations is not None else {}))
    res = ga.run(ctx, ci, st, seed=seed, progress=progress)
    if not res.best_valid:
        raise FlightoptError("the optimiser found no valid plan")
    return ctx, res, simulate.simulate(res.plan(), ctx, ci=ci, trajectory=True)


def summary(res) -> dict:
    return {"fuel_kg": round(res.fuel_kg, 1), "time_s": round(res.time_s, 1),
            "total_cost_kg": round(res.total_cost_kg, 1), "valid": bool(res.valid)}


def reduction_pct(ref_tc: float, opt_tc: float) -> float:
    return float((ref_tc - opt_tc) / ref_tc * 100.0)


def route_json(route: tracks.ReferenceRoute, plan, sc, result, ci: float) -> dict:
    """``reference_plan.json``: the waypoints, the vertical template and plan, the result."""
    v = plan.vertical
    return {"format": "flightopt-reference-plan/1", "scenario": sc.name, "ci": ci,
            "waypoints": [[round(float(a), 6), round(float(o), 6)] for a, o in zip(route.lat, route.lon)],
            "initial_cruise_node": route.initial_cruise_node, "change_nodes": list(route.change_nodes),
            "eoc_node": route.eoc_node, "recorded_steps": list(route.steps),
            "vertical": {"climb_cas_kt": v.climb_cas_kt, "climb_mach": v.climb_mach,
                         "cruise_alt_ft": list(v.cruise_alt_ft), "cruise_mach": list(v.cruise_mach),
                         "final_mach": v.final_mach, "descent_mach": v.descent_mach,
                         "descent_cas_kt": v.descent_cas_kt},
            "result": summary(result)}
