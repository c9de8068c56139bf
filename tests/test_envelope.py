"""The envelope at every integration step (#20): each check of the simulator
fires at a step inside a phase, not only at the phase's first point, and
names the stage and section where it does."""

import numpy as np
import pytest

from flightopt import atmosphere as isa
from flightopt import simulate
from flightopt.aircraft import kernels as ak
from flightopt.plan import FlightPlan, LateralPlan, VerticalPlan
from flightopt.scenario import load_scenario
from flightopt.simulate import layout as L
from flightopt.simulate import segments as SG
from flightopt.simulate import steps as S
from flightopt.units import FT


@pytest.fixture(scope="module")
def ctx():
    return simulate.context(load_scenario("demo"))


def _path(ctx):
    g, a = ctx.grid, ctx.grid_args
    off = np.zeros(g.n_seg + 1, dtype=np.int64)
    return S.path(off, a.seg_len_m, a.az_dep, a.az_arr, a.lat, a.lon, a.node_id, g.side, g.nw)


def _cruise(ctx, m, alt_ft, mach, start_node, end_node, check):
    Ln, cum, azd, aza, nid, plat, plon = _path(ctx)
    h = alt_ft * FT
    level = SG.level_index(ctx.cf, ctx.ic, alt_ft)
    buf = np.zeros((1, L.N_COLS))
    return SG.cruise_to(ctx.aircraft.backend_id, ctx.aircraft.params, ctx.w4, ctx.adm_args, ctx.cf, cum, plat, plon,
                        azd, aza, nid, m, ctx.cf[L.T0] + 1800.0, cum[start_node], cum[end_node], h, mach, level, buf,
                        0, False, check, np.empty((0, 3)))


def test_stability_and_margin_are_checked_at_every_cruise_step(ctx):
    """A cruise leg started (check level 1, as inside a section and in the
    routing-grid DP's plain edges) below the minimum-drag speed or above the
    ceiling fails at its first step; without checks it flies on."""
    m = ctx.cf[L.M0] - 2000.0
    for alt_ft, mach, code in ((33000, 0.70, L.WHY_UNSTABLE_SPEED), (43000, 0.84, L.WHY_CLIMB_MARGIN)):
        assert _cruise(ctx, m, alt_ft, mach, 5, 9, 1)[4] == code
        out = _cruise(ctx, m, alt_ft, mach, 5, 9, 0)
        assert out[4] == 0 and out[0] < m                    # flown to the end, burning fuel
    # a valid leg passes every step
    assert _cruise(ctx, m, 33000, 0.84, 5, 9, 1)[4] == 0


def test_a_limit_broken_inside_a_section_names_its_stage(ctx):
    """The climb margin lost in the middle of a long first section (the plan
    level at FL410 from the start: valid at the TOC's mass? no — so the
    first violation is in the climb or the cruise, never unnamed)."""
    v = VerticalPlan(climb_cas_kt=300, climb_mach=0.84, cruise_alt_ft=[41000] * 10, cruise_mach=[0.84] * 10,
                     final_mach=0.84, descent_mach=0.84, descent_cas_kt=290)
    r = simulate.simulate(FlightPlan(LateralPlan([0] * 61), v), ctx)
    assert not r.valid and r.violation["stage"] in ("climb", "cruise") and r.violation["node"] >= 0


def test_climb_and_descent_check_the_speed_limits_at_every_step(ctx):
    """A climb Mach above MMO - 0.01 fails in the climb at the first step
    above the crossover; a descent Mach above it fails in the descent."""
    mmo = ctx.aircraft.mmo
    bad = round(mmo - 0.005, 3)
    from flightopt.plan import encode

    # 310 kt / M0.885: the crossover at 34,200 ft, below the cruise level: the Mach part is flown
    base = dict(climb_cas_kt=310, climb_mach=0.84, cruise_alt_ft=[37000] * 10, cruise_mach=[0.84] * 10,
                final_mach=0.84, descent_mach=0.84, descent_cas_kt=310)
    for key, stage in (("climb_mach", L.ST_CLIMB), ("descent_mach", L.ST_DESCENT)):
        v = VerticalPlan(**{**base, key: bad})
        lat, vert = encode([FlightPlan(LateralPlan([0] * 61), v)])
        raw = simulate.simulate_many(lat, vert, ctx)["raw"][0]
        assert raw[L.R_REASON] == L.WHY_SPEED_LIMIT and raw[L.R_STAGE] == stage, (key, raw[L.R_STAGE])
        assert raw[L.R_FAIL_H] > 20000 * FT                  # at altitude, not at the phase's start


def test_lift_limit_matches_pybada_buffet_onset():
    """BADA 4's lift limit (the buffet-onset CL_max(M)) is the one pyBADA
    gives; Poll-Schumann and OpenAP have none."""
    pytest.importorskip("pyBADA")
    from pyBADA.bada4 import Bada4Aircraft

    from flightopt import aircraft

    ac = aircraft.load("Dummy-TWIN", "bada4")
    ref = Bada4Aircraft(badaVersion="DUMMY", acName="Dummy-TWIN")
    n_lim = 0
    for mass in (45_000.0, 60_000.0, 75_000.0):
        for alt_ft in (25_000, 33_000, 39_000, 43_000):
            p = float(isa.pressure(alt_ft * FT))
            for mach in (0.45, 0.55, 0.65, 0.75, 0.8):
                c_l = ref.CL(delta=p / isa.P0, mass=mass, M=mach)
                expect = c_l <= ref.CLmax(M=mach, HLid=0, LG="LGUP")
                assert ak.lift_ok(ac.backend_id, ac.params, mass, p, mach) == expect, (mass, alt_ft, mach)
                n_lim += not expect
    assert n_lim > 0                                         # the limit binds somewhere in this range
    ps = aircraft.load("B77W", "ps")
    assert ak.lift_ok(ps.backend_id, ps.params, 350_000.0, 10_000.0, 0.3)


def test_the_envelope_check_reports_the_lift_limit_first_where_it_binds():
    """With BADA 4, a (mass, level, Mach) whose lift coefficient is above
    buffet onset is refused by the simulator's envelope check with the lift
    reason (the CFP then corrects it like any other envelope violation)."""
    pytest.importorskip("pyBADA")
    from flightopt import aircraft

    ac = aircraft.load("Dummy-TWIN", "bada4")
    cf = np.zeros(L.N_CF)
    cf[L.MMO], cf[L.VMO], cf[L.MAX_ALT] = ac.mmo, ac.vmo_ms, ac.max_alt_m
    seen = 0
    for mach in np.arange(0.40, 0.80, 0.02):
        h = 35_000 * FT             # below the Dummy-TWIN maximum altitude (37,000 ft)
        p, T = float(isa.pressure(h)), float(isa.temperature_isa(h))
        code = S.envelope_code(ac.backend_id, ac.params, cf, 75_000.0, h, p, float(isa.mach_to_tas(mach, T)), T,
                               float(mach))
        lift = ak.lift_ok(ac.backend_id, ac.params, 75_000.0, p, float(mach))
        assert (code == L.WHY_LIFT_LIMIT) == (not lift and mach <= ac.mmo - 0.01)
        seen += code == L.WHY_LIFT_LIMIT
    assert seen > 0
