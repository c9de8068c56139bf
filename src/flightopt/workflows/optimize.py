"""The total-cost optimisation as one call: scenario + settings -> the
optimum, its summary, and the files ``flightopt optimize`` writes."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

from flightopt.optimize import ga, polish
from flightopt.plan import FlightPlan
from flightopt.workflows.common import ProgressFactory, no_progress

if TYPE_CHECKING:
    from flightopt.scenario import Scenario
    from flightopt.weather import WeatherGrid


def population_split(population: int) -> dict:
    """The GA's population rule: 2 elites, a fifth mutants, an even number of
    children (about 3/5) and the rest random plans."""
    mutants = population // 5
    children = 2 * ((population - 2 - 2 * mutants) // 2)
    return {"children": children, "mutants": mutants, "randoms": population - 2 - mutants - children}


def ga_settings(population: int = 30, generations: int = 500, policy: str = "ncfp",
                hybrid: bool = False, operators: str = "tuned") -> ga.GASettings:
    """GA settings for a population size by :func:`population_split`."""
    return ga.GASettings(population=population, generations=generations, policy=policy, hybrid=bool(hybrid),
                         operators=operators, **population_split(population))


@dataclass(frozen=True)
class OptimizeSettings:
    """What a total-cost optimisation needs besides the scenario.

    ci: cost index [kg/min] (None: the scenario's); checkpoint_every:
    generations between checkpoints in the output folder (None: none);
    max_wall_s: stop after this many seconds [s] with the best plan so far."""

    ci: float | None = None
    seed: int = 1
    population: int = 30
    generations: int = 500
    policy: str = "ncfp"
    hybrid: bool = False
    polish: bool = True
    certify: bool = False
    closure_cost: bool = True       # with airspace: also the unconstrained optimum, for the constraints' cost
    operators: str = "tuned"        # "published": the GA's operators as the method states them (no local search)
    checkpoint_every: int | None = None
    resume: bool = False
    max_wall_s: float | None = None


@dataclass(frozen=True)
class OptimizeResult:
    """The optimum of a scenario: ``summary`` (the summary.json content),
    the plan, the simulation context and the GA's result (history)."""

    summary: dict
    plan: FlightPlan
    ctx: object
    ga: ga.GAResult

    def write(self, out_dir: str, painter=None) -> dict:
        """summary.json, plan.json, route.geojson, convergence.csv/png,
        trajectory.csv, profile.png and map.png; returns the summary with the
        route and the TOC/EOC/TOD points. ``painter``: see
        optimize.outputs.write_optimum."""
        from flightopt.optimize.outputs import write_optimum

        return write_optimum(out_dir, self.ctx, self.ga, self.summary, self.ga.history, painter=painter)


def optimize(scenario: Scenario, settings: OptimizeSettings = OptimizeSettings(), *, out_dir: str | None = None,
             progress: ProgressFactory = no_progress, weather: WeatherGrid | None = None,
             painter=None) -> OptimizeResult:
    """Minimum total cost = fuel [kg] + CI [kg/min] x time [min] for
    ``scenario`` (a validated Scenario) with the GA; compares with the best
    great-circle plan at one level and Mach. With ``out_dir`` the files are
    written there (and checkpoints, if asked); the returned summary then also
    holds the route and the TOC/EOC/TOD points. ``weather``: an already
    loaded forecast (a WeatherGrid) instead of the scenario's files.
    ``painter``: a report.parallel.Painter (worker 0 with maps) whose workers
    draw the plots and which the caller closes (the images exist once it
    has); None: one made here, its workers importing while the search runs."""
    from flightopt import simulate as sim

    sc = scenario
    s = settings
    own = painter is None and out_dir is not None
    if own:                             # plotting workers import matplotlib/cartopy while the search runs
        from flightopt.report.parallel import Painter

        painter = Painter()
    try:
        ctx = sim.context(sc, policy=s.policy, weather=weather)
        deadline = None if s.max_wall_s is None else time.perf_counter() + s.max_wall_s
        if painter is not None and out_dir is not None:
            from flightopt.report import prepare_plot, prepare_route_map
            from flightopt.simulate import constraints as AS

            painter.prepare(0, prepare_route_map, ctx.grid, AS.map_areas(ctx.airspace))    # map.png's worker
            painter.prepare(1, prepare_plot, "profile")         # profile.png's and convergence.png's
            painter.prepare(1, prepare_plot, "convergence")
        out = _optimize(sc, s, ctx, deadline, out_dir, progress, painter if out_dir is not None else None)
    except BaseException:
        if own:
            painter.abandon()
        raise
    if own:
        painter.close()
    return out


def _search(ctx, ci: float, s: OptimizeSettings, deadline, progress, out_dir, label: str = "ga"):
    """The GA, then the local search from its best plan: (GA result with the
    best plan, polish result or None)."""
    gs = ga_settings(s.population, s.generations, s.policy, s.hybrid, s.operators)
    with progress(label, s.generations, best=float("nan"), valid=0.0) as update:
        res = ga.run(ctx, ci, gs, seed=s.seed,
                     progress=lambda g, b, v: update(completed=g, best=b, valid=v),
                     checkpoint_dir=out_dir if s.checkpoint_every else None, checkpoint_every=s.checkpoint_every or 25,
                     resume=s.resume, deadline=deadline)
    pol = None
    if s.polish and s.operators == "tuned" and not res.interrupted and res.best_valid:
        with progress("polish", 1, best=res.best_cost, valid=1.0) as update:
            pol = polish.polish(ctx, ci, res.best_lat, res.best_vert, res.best_cost, deadline=deadline)
            update(completed=1, best=pol.cost, valid=1.0)
        if pol.cost < res.best_cost:
            res.best_lat, res.best_vert, res.best_cost = pol.lat, pol.vert, pol.cost
        res.wall_s += pol.wall_s
        res.evaluations += pol.evaluations
        res.interrupted = pol.interrupted
    return res, pol


def closure_cost(ctx, ci: float, s: OptimizeSettings, cost_kg: float, deadline, progress) -> dict | None:
    """What the airspace constraints cost: the same search (settings, seed)
    without them, and the difference to the constrained optimum ``cost_kg``."""
    import dataclasses

    free = dataclasses.replace(ctx, airspace=None)
    res, _ = _search(free, ci, dataclasses.replace(s, checkpoint_every=None, resume=False), deadline, progress, None,
                     "unconstrained")
    if res.interrupted or not res.best_valid:
        return None
    return {"unconstrained_total_cost_kg": round(res.best_cost, 3), "cost_kg": round(cost_kg - res.best_cost, 3),
            "cost_pct": round((cost_kg / res.best_cost - 1.0) * 100.0, 3), "wall_s": round(res.wall_s, 3),
            "note": "the same search (settings, seed) without the airspace constraints"}


INTERRUPTED = "interrupted (Ctrl-C) during the certificate's search"


def _certify(ctx, ci: float, res, progress) -> dict:
    """``optimize --certify``: the certificate of the search's answer (and the
    space's better plan, if any, into ``res``). Ctrl-C stops it (the label
    searches at their next stage): the certificate then says so and proves
    nothing, ``res.interrupted`` is set, and the answer is written as found."""
    from flightopt.optimize import certify_wide, manoeuvres

    incumbent, row = res.best_cost, res.best_vert.copy()
    t0 = time.perf_counter()
    try:
        with progress("certify", 1, best=incumbent, valid=1.0) as update:
            c, space, tried = certify_wide.solve_ladder(ctx, ci, row, lat=res.best_lat, incumbent_kg=incumbent)
            update(completed=1, best=c.best_kg, valid=1.0)
    except KeyboardInterrupt:
        res.interrupted = True
        res.wall_s += time.perf_counter() - t0
        return {"certified": False, "interrupted": True, "lower_bound_kg": None, "gap_pct": None,
                "not_certified_because": [INTERRUPTED]}
    cert = c.summary(ctx.grid, incumbent_kg=incumbent, incumbent_in_space=space.contains(row))
    cert["spaces_tried"] = tried
    if c.lat is not None and c.best_kg < res.best_cost:
        res.best_lat, res.best_vert, res.best_cost = c.lat, c.vert, c.best_kg
    res.wall_s += sum(a["wall_s"] for a in tried)
    if c.certified:                 # every gene over its whole range, one at a time
        t = time.perf_counter()
        try:
            cert["whole_range_laws"] = manoeuvres.whole_range(ctx, ci, res.best_lat, res.best_vert, res.best_cost)
        except KeyboardInterrupt:
            res.interrupted = True
            cert["whole_range_laws"] = {"interrupted": True, "proven": f"nothing: {INTERRUPTED}"}
        cert["whole_range_laws"]["wall_s"] = round(time.perf_counter() - t, 3)
        res.wall_s += cert["whole_range_laws"]["wall_s"]
    return cert


def _optimize(sc, s: OptimizeSettings, ctx, deadline, out_dir, progress, painter) -> OptimizeResult:
    from flightopt import checkpoint as ckpt
    from flightopt import simulate as sim

    ci = sc.cost.ci if s.ci is None else s.ci
    res, pol = _search(ctx, ci, s, deadline, progress, out_dir)
    cert = _certify(ctx, ci, res, progress) if s.certify and not res.interrupted and res.best_valid else None
    base = ga.baseline(ctx, ci)
    summary = {"scenario": sc.name, "aircraft": ctx.aircraft.type, "backend": ctx.aircraft.backend,
               "backend_version": ctx.aircraft.backend_version, "ci": ci, "seed": s.seed, "policy": s.policy,
               "population": s.population, "generations": res.generations_done, "evaluations": res.evaluations,
               **({"operators": s.operators} if s.operators != "tuned" else {}),
               "hybrid": bool(s.hybrid), "polish": pol.summary() if pol is not None else None,
               **({"certificate": cert} if s.certify else {}),
               "wall_s": round(res.wall_s, 3), "interrupted": res.interrupted, "valid": res.best_valid,
               "start_mass_kg": ctx.mass_kg, "fuel_on_board_kg": ctx.fuel_kg}
    plan = res.plan()
    best = sim.simulate(plan, ctx, ci=ci)
    summary.update({"fuel_kg": best.fuel_kg, "time_s": best.time_s, "total_cost_kg": best.total_cost_kg})
    summary["baseline"] = (None if base is None
                           else {k: base[k] for k in ("alt_ft", "mach", "fuel_kg", "time_s", "total_cost_kg")})
    summary["improvement_pct"] = ((1.0 - best.total_cost_kg / base["total_cost_kg"]) * 100.0
                                  if base is not None and best.valid else None)
    if ctx.airspace is not None and s.closure_cost and best.valid and not res.interrupted:
        summary["closure_cost"] = closure_cost(ctx, ci, s, best.total_cost_kg, deadline, progress)
    out = OptimizeResult(summary, plan, ctx, res)
    if out_dir is not None:
        out = OptimizeResult(out.write(out_dir, painter), plan, ctx, res)
        if s.checkpoint_every and not res.interrupted:
            ckpt.remove(out_dir)           # finished: nothing to resume
    return out

