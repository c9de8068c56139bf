"""The corrected flight plan policy (simulate/cfp.py): every uniform random
plan of the template comes back valid unless it runs out of fuel or leaves
the forecast, the returned plan is the one flown (NCFP re-simulation gives
the same bytes), corrections stay inside the template, and each kind of
violation is corrected the way the method states."""

import numpy as np
import pytest

from flightopt import simulate
from flightopt.optimize import operators as op
from flightopt.optimize import published as pub
from flightopt.plan import FlightPlan, LateralPlan, VerticalPlan, decode, encode
from flightopt.scenario import load_scenario
from flightopt.simulate import layout as L

NOT_ENVELOPE = {int(L.Reason.FUEL), int(L.Reason.OUTSIDE_FORECAST), int(L.Reason.CROSSWIND),
                int(L.Reason.TOD_NOT_CONVERGED), int(L.Reason.AIRSPACE)}


@pytest.fixture(scope="module")
def ctx():
    return simulate.context(load_scenario("demo"))


def uniform(ctx, n, seed):
    rng = np.random.default_rng(seed)
    ops, env = pub.OperatorSet("published"), op.envelope_for(ctx)
    tab, bounds = op.section_table(ctx, env), op.bounds_for(ctx)
    lat = np.array([ops.random_lateral_row(rng, ctx.grid) for _ in range(n)], dtype=np.int64)
    vert = np.array([ops.random_vertical_row(rng, tab, bounds) for _ in range(n)], dtype=np.int64)
    return lat, vert


def test_uniform_plans_all_corrected_and_self_consistent(ctx):
    lat, vert = uniform(ctx, 1500, 11)
    nc = simulate.simulate_many(lat, vert.copy(), ctx.with_policy("ncfp"))
    assert nc["valid"].mean() < 0.05                   # the published draws: nearly all invalid as drawn
    c = simulate.simulate_many(lat, vert.copy(), ctx.with_policy("cfp"))
    bad = ~c["valid"] & ~np.isin(c["reason"], list(NOT_ENVELOPE))
    assert not bad.any(), np.bincount(c["reason"][bad])
    assert c["valid"].mean() == 1.0                   # demo: no plan runs out of fuel
    changed = (c["vert"] != vert).any(axis=1)
    assert changed.mean() > 0.9
    # the corrected plans, flown as given, are the same flights to the last bit
    again = simulate.simulate_many(lat, c["vert"].copy(), ctx.with_policy("ncfp"))
    np.testing.assert_array_equal(again["raw"], c["raw"])
    assert np.array_equal(again["vert"], c["vert"])
    # and they are members of the template (decode + validate)
    ac = ctx.aircraft
    for p in decode(lat[:200], c["vert"][:200].astype(np.int32)):
        p.validate(ctx.grid, ctx.scenario.vertical, limits=(ac.vmo_ms / 0.514444, ac.mmo))
    # altitudes never decrease
    K = ctx.ic[L.IC_NCHANGE] + 1
    alts = c["vert"][:, 2:2 + K]
    assert (np.diff(alts, axis=1) >= 0).all()


def test_cfp_compiled_equals_reference(ctx):
    lat, vert = uniform(ctx, 3, 5)
    c = simulate.simulate_many(lat, vert.copy(), ctx.with_policy("cfp"))
    ref = simulate.simulate_reference(lat, vert.copy(), ctx.with_policy("cfp"))
    np.testing.assert_allclose(c["raw"], ref, rtol=1e-12, atol=1e-9)


def plan(n=10, alt_ft=33000, mach=0.84, **kw):
    d = dict(climb_cas_kt=300, climb_mach=0.84, cruise_alt_ft=[alt_ft] * n, cruise_mach=[mach] * n,
             final_mach=0.84, descent_mach=0.84, descent_cas_kt=290)
    d.update(kw)
    return FlightPlan(LateralPlan([0] * 61), VerticalPlan(**d))


def cases(ctx, p):
    nc = simulate.simulate(p, ctx, policy="ncfp")
    c = simulate.simulate(p, ctx, policy="cfp")
    assert not nc.valid and c.valid, (nc.reason, c.reason)
    again = simulate.simulate(c.plan, ctx, policy="ncfp")
    assert (again.fuel_kg, again.time_s) == (c.fuel_kg, c.time_s)
    return nc, c.plan.vertical


def test_each_kind_of_violation_is_corrected(ctx):
    # above the ceiling at the start mass: the initial level comes down
    nc, v = cases(ctx, plan(alt_ft=41000, mach=0.84))
    assert v.cruise_alt_ft[0] < 41000
    # a cruise Mach below the minimum-drag speed: raised, the altitude kept
    nc, v = cases(ctx, plan(mach=0.75, climb_mach=0.80, final_mach=0.80))
    assert "minimum-drag" in nc.reason
    assert v.cruise_alt_ft[0] == 33000 and v.cruise_mach[0] > 0.75     # later, lighter: 0.75 is valid again
    # a step climb the aircraft cannot fly (to 43,000 ft two sections in): the step comes down
    alts = [33000, 33000, 43000, 43000, 43000, 43000, 43000, 43000, 43000, 43000]
    nc, v = cases(ctx, plan(cruise_alt_ft=alts))
    assert max(v.cruise_alt_ft) < 43000 and v.cruise_alt_ft[0] == 33000
    # a final Mach below the minimum-drag speed at the EOC: raised
    nc, v = cases(ctx, plan(final_mach=0.70))
    assert v.final_mach > 0.70 and v.cruise_mach == (0.84,) * 10


def test_cfp_is_reproducible_and_reports_non_envelope_failures(ctx):
    lat, vert = uniform(ctx, 200, 3)
    a = simulate.simulate_many(lat, vert.copy(), ctx.with_policy("cfp"))
    b = simulate.simulate_many(lat, vert.copy(), ctx.with_policy("cfp"))
    np.testing.assert_array_equal(a["raw"], b["raw"])
    # an invalid plan names where it failed first: stage and section
    nc = simulate.simulate_many(lat, vert.copy(), ctx.with_policy("ncfp"))
    raw = nc["raw"][~nc["valid"]]
    assert (raw[:, L.R_STAGE] > 0).all()
    assert set(np.unique(raw[:, L.R_STAGE]).astype(int)) <= set(range(1, len(L.STAGES)))
    lat1, vert1 = encode([plan()])
    assert simulate.simulate_many(lat1, vert1, ctx)["raw"][0, L.R_STAGE] == 0
