"""The routing-grid DP as a command: the certified optimal route for a fixed
vertical plan (total cost, or minimum fuel per arrival window)."""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import TYPE_CHECKING

from flightopt.errors import PlanError
from flightopt.plan import PLAN_FORMAT, FlightPlan, LateralPlan, VerticalPlan
from flightopt.workflows.common import build_windows, rta0_setting, utc_arg, write_json, write_windows

if TYPE_CHECKING:
    from flightopt.scenario import Scenario


def load_vertical(path: str, n_nodes: int) -> tuple[VerticalPlan, LateralPlan | None]:
    """The vertical plan of a plan file: a flightopt plan (its lateral part is
    ignored) or the same JSON with only 'format' and 'vertical'. Returns
    (vertical plan, the file's lateral plan or None)."""
    from flightopt.jsonio import read_json

    d = read_json(path, PlanError, "a plan")
    if isinstance(d, dict) and d.get("format") == PLAN_FORMAT and "lateral" not in d:
        d = dict(d, lateral={"offsets": [0] * n_nodes})
        return FlightPlan.from_dict(d, path).vertical, None
    p = FlightPlan.from_dict(d, path)
    return p.vertical, p.lateral


class _Optimum:
    """What outputs.write_optimum needs of a result."""

    def __init__(self, plan):
        self._plan = plan

    def plan(self) -> FlightPlan:
        return self._plan


@dataclass(frozen=True)
class DPSettings:
    """ci: cost index [kg/min] (None: the scenario's); rta: minimum fuel per
    window instead (windows/window_s/rta0/window_list as for `rta`);
    bucket_s: time bucket [s] (None: a quarter of the narrowest window);
    label_cap: labels per node (0: none); full: route AND profile over the
    space around the plan (optimize.certify: per section altitude
    +-alt_levels x 1,000 ft, Mach +-mach_steps x mach_step / 1000, the final
    Mach likewise; the climb law's CAS and Mach +-climb_steps x 1 kt / 0.001,
    the descent's +-descent_steps); plots: map.png, profile.png and
    report.html too (False: the data files only)."""

    ci: float | None = None
    rta: bool = False
    windows: int | None = None
    window_s: float | None = None
    rta0: str | None = None
    window_list: str | None = None
    bucket_s: float | None = None
    label_cap: int = 0
    plots: bool = True
    full: bool = False
    alt_levels: int = 1
    mach_step: int = 2
    mach_steps: int = 1
    climb_steps: int = 0
    descent_steps: int = 0


@dataclass(frozen=True)
class DPRunResult:
    """summary (summary.json), the DP's result, the windows' rows (with --rta)
    and the input plan's own simulation (or None)."""

    summary: dict
    result: object
    rows: list | None
    given: object | None
    bucket_s: float | None = None


def route_for_vertical(scenario: Scenario, plan_path: str, settings: DPSettings = DPSettings(), *,
                       out_dir: str) -> DPRunResult:
    """The DP's optimal route(s) for the vertical plan in ``plan_path``;
    writes what `optimize` writes plus dp.json (or, with ``rta``,
    rta_options.csv and plans/) into ``out_dir``."""
    from flightopt import simulate as sim
    from flightopt.optimize import dp
    from flightopt.optimize.outputs import write_optimum

    s = settings
    sc = scenario
    ctx = sim.context(sc)
    vertical, lateral = load_vertical(plan_path, ctx.grid.n_seg + 1)
    os.makedirs(out_dir, exist_ok=True)
    ci = sc.cost.ci if s.ci is None else s.ci
    if s.full:
        return _full(sc, ctx, vertical, lateral, s, ci, out_dir)
    if not s.rta:
        r = dp.solve(ctx, vertical, ci=ci, cap=s.label_cap)
        summary = {"scenario": sc.name, "aircraft": ctx.aircraft.type, "backend": ctx.aircraft.backend,
                   "backend_version": ctx.aircraft.backend_version, "ci": ci, "method": "dp",
                   "certified": r.certified, "not_certified_because": r.reasons, "wall_s": round(r.wall_s, 3),
                   "valid": r.plan is not None, "start_mass_kg": ctx.mass_kg, "fuel_on_board_kg": ctx.fuel_kg}
        write_json(os.path.join(out_dir, "dp.json"), r.summary())
        if r.plan is None:
            return DPRunResult(summary, r, None, None)
        summary.update(fuel_kg=r.fuel_kg, time_s=r.time_s, total_cost_kg=r.total_cost_kg)
        given = None
        if lateral is not None:
            given = sim.simulate(FlightPlan(lateral, vertical), ctx, ci=ci)
            summary["input_plan_total_cost_kg"] = given.total_cost_kg if given.valid else None
        summary = write_optimum(out_dir, ctx, _Optimum(r.plan), summary, [(0, r.total_cost_kg, r.total_cost_kg, 1.0)],
                                painter=_painter(s))
        return DPRunResult(summary, r, None, given if given is not None and given.valid else None)
    W = _windows_for(sc, ctx, vertical, s)
    bucket_s = float((W.hi - W.lo).min()) / 4.0 if s.bucket_s is None else s.bucket_s
    r = dp.solve(ctx, vertical, windows=W, bucket_s=bucket_s, cap=s.label_cap)
    rows = write_windows(out_dir, ctx, W, [w.plan for w in r.windows], [w.fuel_kg for w in r.windows],
                         [w.time_s for w in r.windows],
                         ["certified" if w.certified else ("best found" if w.plan is not None else "none found")
                          for w in r.windows])
    summary = dict(r.summary(), scenario=sc.name, windows_filled=r.stats["windows_filled"],
                   windows_certified=r.stats["windows_certified"])
    for fn in ("summary.json", "dp.json"):
        write_json(os.path.join(out_dir, fn), summary)
    return DPRunResult(summary, r, rows, None, bucket_s)


def _full(sc, ctx, vertical, lateral, s: DPSettings, ci: float, out_dir: str) -> DPRunResult:
    """``dp --full``: the certified optimum over routes and profiles of the
    space around the plan (total cost, or minimum fuel per window)."""
    from flightopt import simulate as sim
    from flightopt.optimize import certify, certify_wide
    from flightopt.optimize.outputs import write_optimum
    from flightopt.plan import encode

    n1 = ctx.grid.n_seg + 1
    row = encode([FlightPlan(lateral or LateralPlan([0] * n1), vertical)])[1][0].astype("int64")
    space = certify.default_space(ctx, row, s.alt_levels, s.mach_step, s.mach_steps, s.climb_steps, s.descent_steps)
    head = {"scenario": sc.name, "aircraft": ctx.aircraft.type, "backend": ctx.aircraft.backend,
            "backend_version": ctx.aircraft.backend_version, "method": "dp --full"}
    if not s.rta:
        given = sim.simulate(FlightPlan(lateral, vertical), ctx, ci=ci) if lateral is not None else None
        inc = given.total_cost_kg if given is not None and given.valid else None
        lat = None if inc is None else encode([FlightPlan(lateral, vertical)])[0][0].astype("int64")
        c = certify_wide.solve_space(ctx, ci, space, row, lat, inc)        # branch and bound below a valid plan
        cert = c.summary(ctx.grid, incumbent_kg=inc, incumbent_in_space=True if inc is not None else None)
        summary = dict(head, ci=ci, certified=c.certified, not_certified_because=c.reasons, wall_s=round(c.wall_s, 3),
                       valid=c.lat is not None, start_mass_kg=ctx.mass_kg, fuel_on_board_kg=ctx.fuel_kg,
                       certificate=cert)
        write_json(os.path.join(out_dir, "dp.json"), cert)
        plan = certify.plan_rows(c)
        if plan is None:
            return DPRunResult(summary, c, None, None)
        best = sim.simulate(plan, ctx, ci=ci)
        summary.update(fuel_kg=best.fuel_kg, time_s=best.time_s, total_cost_kg=best.total_cost_kg)
        if inc is not None:
            summary["input_plan_total_cost_kg"] = inc
        summary = write_optimum(out_dir, ctx, _Optimum(plan), summary, [(0, best.total_cost_kg, best.total_cost_kg,
                                                                         1.0)], painter=_painter(s))
        return DPRunResult(summary, c, None, given if inc is not None else None)
    W = _windows_for(sc, ctx, vertical, s)
    bounds, stats, reasons = certify.solve_windows(ctx, space, W)
    plans = [None if b.lat is None else certify.plan_rows(certify.Certificate(space, 0.0, b.lat, b.vert))
             for b in bounds]
    rows = write_windows(out_dir, ctx, W, plans, [b.best_kg for b in bounds], [b.time_s for b in bounds],
                         [("certified" if b.certified and b.gap_pct == 0 else "best in space") if b.lat is not None
                          else "none in space" for b in bounds])
    summary = dict(head, objective="minimum fuel per arrival window", certified=not reasons,
                   not_certified_because=reasons, space=space.describe(ctx.grid), stats=stats,
                   windows_filled=sum(b.lat is not None for b in bounds),
                   windows_certified=sum(1 for b in bounds if b.certified and b.gap_pct == 0),
                   windows=[dict(b.summary(), lo_s=b.lo_s, hi_s=b.hi_s) for b in bounds])
    for fn in ("summary.json", "dp.json"):
        write_json(os.path.join(out_dir, fn), summary)
    return DPRunResult(summary, bounds, rows, None)


def _painter(s: DPSettings):
    """write_optimum's painter: None (it makes one and draws) or, without plots, one that draws nothing."""
    from flightopt.report.parallel import Painter

    return None if s.plots else Painter(draw=False)


def _windows_for(sc, ctx, vertical, s: DPSettings):
    """The arrival windows of a ``dp --rta`` run (rta0 auto: the arrival of
    the vertical plan's DP total-cost optimum)."""
    from flightopt.optimize import dp

    t0 = sc.start.time_s
    rta0_s = rta0_setting(s.rta0, sc)
    if s.window_list:
        ft0 = 0.0
    elif rta0_s == "auto":
        best = dp.solve(ctx, vertical, ci=sc.cost.ci)
        if best.plan is None:
            raise PlanError("--rta0 auto: no valid lateral plan for this vertical plan")
        ft0 = best.time_s
    else:
        ft0 = (utc_arg(rta0_s, "--rta0") if isinstance(rta0_s, str) else float(rta0_s)) - t0
    return build_windows(s.window_list, t0, ft0, s.windows or sc.rta.windows, s.window_s or sc.rta.window_s)
