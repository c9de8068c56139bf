"""Single plans: the great-circle plan at one level and Mach, and one plan
flown through the scenario's weather with its files."""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import TYPE_CHECKING

from flightopt.plan import FlightPlan
from flightopt.workflows.common import write_json

if TYPE_CHECKING:
    from flightopt.scenario import Scenario


def orthodrome(scenario: Scenario, alt_ft: float, mach: float, *, climb_cas_kt: int = 300,
               descent_cas_kt: int = 290) -> FlightPlan:
    """The great-circle plan at ``alt_ft`` [ft] and ``mach``, validated
    against the scenario's template and the aircraft's VMO/MMO."""
    from flightopt import aircraft as acmod
    from flightopt.optimize.operators import orthodrome_plan
    from flightopt.units import KT

    sc = scenario
    g = sc.grid_model()
    p = orthodrome_plan(g, sc.vertical, alt_ft, mach, climb_cas_kt=climb_cas_kt, descent_cas_kt=descent_cas_kt)
    ac = acmod.load(sc.aircraft.type, sc.aircraft.backend, path=sc.aircraft.path)
    p.validate(g, sc.vertical, (ac.vmo_ms / KT, ac.mmo))
    return p


@dataclass(frozen=True)
class SimulateResult:
    """One flown plan: summary (summary.json), the simulation result and context."""

    summary: dict
    result: object
    ctx: object
    policy: str

    def write(self, out_dir: str, painter=None) -> None:
        """summary.json, trajectory.csv, navlog.csv (a valid plan), profile.png
        (and the corrected plan.json under CFP). ``painter``: a report.parallel.Painter to draw with (None:
        drawn here)."""
        from flightopt.report import profile_data, profile_plot

        r, ctx = self.result, self.ctx
        os.makedirs(out_dir, exist_ok=True)
        if r.trajectory is not None and len(r.trajectory["time_s"]):
            title = f"{ctx.scenario.name}: {'valid' if r.valid else 'INVALID: ' + r.reason + ' (' + r.where() + ')'}"
            if painter is None:
                profile_plot(r, os.path.join(out_dir, "profile.png"), title)
            elif painter.draw:
                painter.submit(0, profile_plot, profile_data(r), os.path.join(out_dir, "profile.png"), title)
            r.write_csv(os.path.join(out_dir, "trajectory.csv"), ctx.start_time_s)
        if r.valid and r.trajectory is not None:
            from flightopt import navlog

            navlog.write_csv(os.path.join(out_dir, "navlog.csv"), navlog.navlog(r, r.plan, ctx))
        write_json(os.path.join(out_dir, "summary.json"), self.summary)
        if self.policy == "cfp":
            with open(os.path.join(out_dir, "plan.json"), "w") as fh:
                fh.write(r.plan.to_json())


def fly(scenario: Scenario, plan: FlightPlan, *, policy: str = "ncfp", ci: float | None = None) -> SimulateResult:
    """Fly ``plan`` in the scenario's weather with its trajectory; ``policy``
    'ncfp' (invalid + reason) or 'cfp' (corrected plan)."""
    from flightopt import simulate as sim

    sc = scenario
    ctx = sim.context(sc, policy=policy, ci=ci)
    r = sim.simulate(plan, ctx, trajectory=True)
    summary = r.summary()
    from flightopt.navlog import atc_route

    summary.update({"scenario": sc.name, "policy": policy, "route": r.plan.route_string(ctx.grid),
                    "atc_route": atc_route(r.plan, ctx.grid, sc),
                    "aircraft": ctx.aircraft.type, "backend": ctx.aircraft.backend,
                    "backend_version": ctx.aircraft.backend_version, "start_mass_kg": ctx.mass_kg,
                    "fuel_on_board_kg": ctx.fuel_kg})
    return SimulateResult(summary, r, ctx, policy)
