"""``flightopt bound``: the whole-space lower bound (optimize.bound) against a
plan: is any plan of the wide space cheaper than this one, and by how much at
most?"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import TYPE_CHECKING

from flightopt.errors import PlanError
from flightopt.workflows.common import write_json

if TYPE_CHECKING:
    from flightopt.scenario import Scenario


@dataclass(frozen=True)
class BoundSettings:
    """ci: cost index [kg/min] (None: the scenario's); mach_step: cruise and
    final Mach grid [thousandths]; speed_step: climb and descent grid (kt and
    thousandths alike); levels: (lowest, highest) cruise level [thousands of
    ft] (None: the template's range); machs: (lowest, highest) cruise and
    final Mach [thousandths] (None: the template's range); max_labels: the
    search's limit."""

    ci: float | None = None
    mach_step: int = 10
    speed_step: int = 40
    levels: tuple[int, int] | None = None
    machs: tuple[int, int] | None = None
    max_labels: int = 20_000_000
    certify: bool = False           # the branch-and-bound certificate with the plan's total cost as upper bound


def whole_space_bound(scenario: Scenario, plan_path: str | None, settings: BoundSettings = BoundSettings(), *,
                      out_dir: str) -> dict:
    """The bound over the wide space, and with ``plan_path`` the plan's total
    cost and the gap; with ``settings.certify`` (a plan with a route needed)
    the branch-and-bound certificate of :mod:`flightopt.optimize.certify_wide`
    below the plan's total cost under ``certificate`` (and the space's better
    plan, if any, as ``out_dir``/plan.json); writes ``out_dir``/bound.json and
    returns its content."""
    from flightopt import resources
    from flightopt import simulate as sim
    from flightopt.optimize import bound
    from flightopt.plan import FlightPlan, encode
    from flightopt.workflows.dp import load_vertical

    s = settings
    resources.check_labels("bound: --max-labels", s.max_labels)
    ctx = sim.context(scenario)
    ci = scenario.cost.ci if s.ci is None else s.ci
    space = bound.wide_space(ctx, mach_step=s.mach_step, climb=(s.speed_step, s.speed_step),
                             descent=(s.speed_step, s.speed_step), levels=s.levels, machs=s.machs)
    best = None
    in_space = None
    if plan_path is not None:
        vertical, lateral = load_vertical(plan_path, ctx.grid.n_seg + 1)
        if lateral is not None:
            p = FlightPlan(lateral, vertical)
            r = sim.simulate(p, ctx, ci=ci)
            best = r.total_cost_kg if r.valid else None
            in_space = space.contains(encode([p])[1][0])
    if s.certify and best is None:
        raise PlanError("bound --certify needs a --plan with a route that is valid in the scenario (its total cost "
                        "is the upper bound)")
    b = bound.solve(ctx, ci, space, max_labels=s.max_labels)
    cert = None
    if s.certify:
        from flightopt.optimize import certify, certify_wide

        w = certify_wide.solve(ctx, ci, space, best, max_labels=s.max_labels)
        cert = w.summary(ctx.grid)
        cert.pop("space")                   # the same as bound.json's
        if w.best_kg is not None and w.best_kg < best:
            os.makedirs(out_dir, exist_ok=True)
            plan = certify.plan_rows(certify.Certificate(space, ci, lat=w.lat, vert=w.vert))
            with open(os.path.join(out_dir, "plan.json"), "w") as fh:
                fh.write(plan.to_json())
    out = {"scenario": scenario.name, "ci": ci, **b.summary(ctx.grid, best_kg=best),
           "plan": None if plan_path is None else os.path.basename(plan_path), "plan_total_cost_kg": best,
           "plan_in_space": in_space,
           "proof": ("no plan of the space costs less than lower_bound_kg (the relaxation of "
                     "docs/optimality.md: lighter flights stand for heavier ones)" if b.lower_bound_kg is not None
                     else "nothing"),
           **({"certificate": cert} if cert is not None else {})}
    os.makedirs(out_dir, exist_ok=True)
    write_json(os.path.join(out_dir, "bound.json"), out)
    return out
