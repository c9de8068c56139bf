import functools
import itertools

import numpy as np
import pytest

from flightopt import aircraft
from flightopt import atmosphere as isa
from flightopt.aircraft import IDLE, MCMB, MCRZ
from flightopt.aircraft import openap as oa_backend
from flightopt.aircraft import ps as ps_backend
from flightopt.errors import AircraftError
from flightopt.units import FT, KT

pycontrails = pytest.importorskip("pycontrails")
openap = pytest.importorskip("openap")

MASS = [180_000.0, 240_000.0, 300_000.0, 340_000.0]
ALT_FT = [12_000.0, 24_000.0, 31_000.0, 35_000.0, 39_000.0]
MACH = [0.45, 0.70, 0.80, 0.84]
DT = [-10.0, 0.0, 12.0]
THETA_DEG = [0.0, 1.5, -2.5]


def grid():
    m, a, M, d = (np.array(x) for x in zip(*itertools.product(MASS, ALT_FT, MACH, DT)))
    h = a * FT
    t = isa.temperature_isa(h) + d
    return m, h, isa.pressure(h), M, t


@pytest.fixture(scope="module")
def b77w_ps():
    return aircraft.load("B77W", "ps")


@pytest.fixture(scope="module")
def b77w_oa():
    return aircraft.load("B77W", "openap")


# ---------------------------------------------------------------- PS vs pycontrails
def test_ps_equals_pycontrails_functions(b77w_ps):
    from pycontrails.models.ps_model import ps_model as pm
    from pycontrails.models.ps_model import ps_operational_limits as lims
    from pycontrails.physics import units

    atyp = ps_backend.table()[0]["B77W"]
    m, h, p, M, t = grid()
    tas = units.mach_number_to_tas(M, t)
    P = b77w_ps.params
    for theta in THETA_DEG:
        c_l = pm.lift_coefficient(atyp.wing_surface_area, m, p, M, theta)
        rn = pm.reynolds_number(atyp.wing_surface_area, M, t, p)
        c_d0 = pm.zero_lift_drag_coefficient(pm.skin_friction_coefficient(rn), atyp.psi_0)
        e_ls = pm.oswald_efficiency_factor(c_d0, atyp)
        c_d = pm.airframe_drag_coefficient(c_d0, pm.wave_drag_coefficient(M, c_l, atyp), c_l, e_ls,
                                           atyp.wing_aspect_ratio)
        dv_dt = 0.3
        f_ref = pm.thrust_force(m, c_l, c_d, dv_dt, theta)
        # ours: drag at lift = m g cos(theta), plus the climb and acceleration terms
        th = np.radians(theta)
        f = ps_backend.drag(P, m, h, p, tas, t, np.cos(th)) + m * 9.80665 * np.sin(th) + m * dv_dt
        np.testing.assert_allclose(f, f_ref, rtol=1e-9)
    # maximum available thrust and fuel flow at a thrust
    ct_eta_b = pm.thrust_coefficient_at_max_efficiency(M, atyp.m_des, atyp.c_t_des)
    ct_av = lims.max_available_thrust_coefficient(t, M, ct_eta_b, atyp)
    qs = 0.5 * 1.4 * p * M ** 2 * atyp.wing_surface_area
    np.testing.assert_allclose(ps_backend.thrust(P, MCMB, h, p, tas, t), ct_av * qs, rtol=1e-9)
    np.testing.assert_allclose(ps_backend.thrust(P, MCRZ, h, p, tas, t), ps_backend.MCRZ_FACTOR * ct_av * qs, rtol=1e-9)
    np.testing.assert_allclose(ps_backend.idle_fuel_flow(P, h, p, tas, t), lims.fuel_flow_idle(atyp.ff_idle_sls, h / FT),
                               rtol=1e-9)
    # the Mach limits
    np.testing.assert_allclose(ps_backend.max_mach_by_pressure(P, p),
                               lims.max_mach_number_by_altitude(h / FT, p, atyp.max_mach_num, atyp.p_i_max,
                                                                atyp.p_inf_co, atm_speed_limit=False), rtol=1e-9)
    # where pycontrails' Newton iteration converges (it fails where the wing cannot carry the mass)
    cruise = (h >= 31_000 * FT) & (h <= 35_000 * FT) & (m <= 300_000)
    mm = lims.minimum_mach_num(p[cruise], m[cruise], atyp)
    np.testing.assert_allclose(ps_backend.min_mach_by_lift(P, m[cruise], p[cruise]), mm, atol=2e-4)  # newton tol 1e-4


def test_ps_level_flight_equals_psflight(b77w_ps):
    from pycontrails.models.ps_model import PSFlight
    from pycontrails.physics import units

    m, h, p, M, t = grid()
    keep = M <= ps_backend.max_mach_by_pressure(b77w_ps.params, p)   # PSFlight clips faster speeds
    m, h, p, M, t = m[keep], h[keep], p[keep], M[keep], t[keep]
    tas = units.mach_number_to_tas(M, t)
    ref = PSFlight().calculate_aircraft_performance(
        aircraft_type="B77W", altitude_ft=units.pl_to_ft(p / 100.0), air_temperature=t, time=None,
        true_airspeed=tas, aircraft_mass=m, engine_efficiency=None, fuel_flow=None, thrust=None,
        q_fuel=ps_backend.Q_FUEL, correct_fuel_flow=True, engine_deterioration_factor=0.025)
    d = b77w_ps.drag(m, h, tas, t)
    np.testing.assert_allclose(d, ref.thrust, rtol=1e-9)
    ff = b77w_ps.module.fuel_flow(b77w_ps.params, d, h, p, tas, t)
    idle = ref.fuel_flow <= ps_backend.idle_fuel_flow(b77w_ps.params, h, p, tas, t) * (1 + 1e-4)
    np.testing.assert_allclose(ff[~idle], ref.fuel_flow[~idle], rtol=1e-9)
    np.testing.assert_allclose(ff[idle], ref.fuel_flow[idle], rtol=1e-4)   # pycontrails' idle uses its own altitude
    assert (~idle).sum() > 0.8 * idle.size


def test_ps_idle_thrust_gives_idle_fuel_flow(b77w_ps):
    m, h, p, M, t = grid()
    tas = isa.mach_to_tas(M, t)
    P = b77w_ps.params
    f_idle = ps_backend.thrust(P, IDLE, h, p, tas, t)
    assert np.all(f_idle > 0) and np.all(f_idle < 0.2 * ps_backend.thrust(P, MCMB, h, p, tas, t))
    raw = ps_backend._ff_raw(P, f_idle / ps_backend._q_s(P, p, ps_backend.mach_of(tas, t)), p, t,
                             ps_backend.mach_of(tas, t), ps_backend._ct_eta_b(P, ps_backend.mach_of(tas, t)))
    np.testing.assert_allclose(raw, ps_backend.idle_fuel_flow(P, h, p, tas, t), rtol=1e-9)


def test_b77w_ps_numbers_an_airline_recognises(b77w_ps):
    h = 35000 * FT
    t = isa.temperature_isa(h)
    tas = isa.mach_to_tas(0.84, t)
    d = b77w_ps.drag(290_000, h, tas, t)
    assert 290_000 * 9.80665 / d == pytest.approx(20.0, abs=0.3)
    assert b77w_ps.level_fuel_flow(290_000, h, 0.84, t) * 3600 == pytest.approx(8600, rel=0.03)


# ---------------------------------------------------------------- OpenAP vs openap
def test_openap_equals_openap_objects(b77w_oa):
    from openap import FuelFlow, Thrust
    from openap.drag import Drag

    m, h, p, M, t = grid()
    d_isa = t - isa.temperature_isa(h)
    tas = M * np.sqrt(1.4 * 287.05287 * t)
    tas_kt, alt_ft = tas / 0.514444, h / FT
    P = b77w_oa.params
    np.testing.assert_allclose(oa_backend.drag(P, m, h, p, tas, t, 1.0),
                               Drag("B77W").clean(m, tas_kt, alt_ft, dT=d_isa), rtol=1e-9)
    np.testing.assert_allclose(oa_backend.drag(P, m, h, p, tas, t, 1.3),
                               Drag("B77W").clean(1.3 * m, tas_kt, alt_ft, dT=d_isa), rtol=1e-9)
    th = Thrust("B77W")
    np.testing.assert_allclose(oa_backend.thrust(P, MCRZ, h, p, tas, t), th.cruise(tas_kt, alt_ft, dT=d_isa), rtol=1e-9)
    np.testing.assert_allclose(oa_backend.thrust(P, MCMB, h, p, tas, t),
                               th.climb(tas_kt, alt_ft, oa_backend.MCMB_ROC_FPM, dT=d_isa), rtol=1e-9)
    np.testing.assert_allclose(oa_backend.thrust(P, IDLE, h, p, tas, t), th.descent_idle(tas_kt, alt_ft, dT=d_isa),
                               rtol=1e-9)
    f = np.linspace(5e3, 6e5, m.size)
    np.testing.assert_allclose(oa_backend.fuel_flow(P, f, h, p, tas, t), FuelFlow("B77W").at_thrust(f), rtol=1e-9)


def test_openap_b77w_has_an_empty_envelope_at_300t(b77w_oa):
    assert np.isnan(b77w_oa.ceiling(300_000, 0.84))
    assert b77w_oa.level_fuel_flow(290_000, 35000 * FT, 0.84, isa.temperature_isa(35000 * FT)) * 3600 == \
        pytest.approx(11_800, rel=0.03)


# ---------------------------------------------------------------- compiled == numpy
@pytest.mark.parametrize("backend", ["ps", "openap"])
def test_compiled_kernels_equal_numpy(backend):
    from numba import njit

    ac = aircraft.load("B77W", backend)
    drag_k, thrust_k, ff_k, idle_k = ac.kernels
    m, h, p, M, t = grid()
    tas = isa.mach_to_tas(M, t)

    @njit
    def run(P, m, h, p, tas, t, out):
        for k in range(m.size):
            d = drag_k(P, m[k], h[k], p[k], tas[k], t[k], 1.2)
            out[0, k] = d
            out[1, k] = thrust_k(P, 0, h[k], p[k], tas[k], t[k])
            out[2, k] = thrust_k(P, 1, h[k], p[k], tas[k], t[k])
            out[3, k] = thrust_k(P, 2, h[k], p[k], tas[k], t[k])
            out[4, k] = ff_k(P, d, h[k], p[k], tas[k], t[k])
            out[5, k] = idle_k(P, h[k], p[k], tas[k], t[k])
        return out

    out = run(ac.params, m, h, p, tas, t, np.empty((6, m.size)))
    P, mod = ac.params, ac.module
    d = mod.drag(P, m, h, p, tas, t, 1.2)
    ref = [d, mod.thrust(P, 0, h, p, tas, t), mod.thrust(P, 1, h, p, tas, t), mod.thrust(P, 2, h, p, tas, t),
           mod.fuel_flow(P, d, h, p, tas, t), mod.idle_fuel_flow(P, h, p, tas, t)]
    np.testing.assert_allclose(out, np.stack(ref), rtol=1e-12)


@functools.lru_cache(maxsize=1)
def _at_one_condition():
    """The evaluations direct and at one flight condition, compiled once with the engine's flags for every backend
    (the backend id is an argument)."""
    from numba import njit

    from flightopt.aircraft import kernels as ak
    from flightopt.simulate.layout import FAST

    @njit(fastmath=FAST, error_model="numpy")
    def both(b, P, m, h, p, tas, t, out):
        for k in range(m.size):
            c = ak.condition(b, P, h[k], p[k], tas[k], t[k])
            d1, d12 = ak.drag_pair(b, P, m[k], 1.2 * m[k], h[k], p[k], tas[k], t[k])
            e1, e12 = ak.drag_pair_at(b, P, c, m[k], 1.2 * m[k])
            out[0, k, 0], out[0, k, 1] = d1, e1
            out[1, k, 0], out[1, k, 1] = d12, e12
            out[2, k, 0] = ak.drag(b, P, 0.97 * m[k], h[k], p[k], tas[k], t[k], 1.0)
            out[2, k, 1] = ak.drag_at(b, P, c, 0.97 * m[k], 1.0)
            for j, f in enumerate((d1, 0.0, 0.02 * d1, 50.0 * d1)):       # clipped at idle and at the maximum too
                out[3 + j, k, 0] = ak.fuel_flow(b, P, f, h[k], p[k], tas[k], t[k])
                out[3 + j, k, 1] = ak.fuel_flow_at(b, P, c, f)
            out[7, k, 0] = ak.thrust(b, P, 1, h[k], p[k], tas[k], t[k])
            out[7, k, 1] = ak.cruise_thrust_at(b, P, c)
        return out

    return both


@pytest.mark.parametrize("backend", ["ps", "openap"])
def test_evaluations_at_one_condition_are_the_same_bits(backend):
    """The cruise's evaluations at one flight condition (aircraft.kernels.condition: the mass-free terms once,
    reused by a step's end and the next step's start) give the same bits as drag / drag_pair / fuel_flow / thrust,
    compiled with the engine's flags, at masses and thrusts inside and outside the fuel-flow clips."""
    ac = aircraft.load("B77W", backend)
    m, h, p, M, t = grid()
    tas = isa.mach_to_tas(M, t)
    out = _at_one_condition()(ac.backend_id, ac.params, m, h, p, tas, t, np.empty((8, m.size, 2)))
    assert np.isfinite(out[:3]).all() and np.isfinite(out[7]).all()
    np.testing.assert_array_equal(out[..., 0], out[..., 1])          # NaN where both are (OpenAP at no thrust)


# ---------------------------------------------------------------- envelope
def test_b77w_default_envelope(b77w_ps):
    assert aircraft.load("B77W").backend == "ps"
    for mach in (0.80, 0.82, 0.84):
        c = b77w_ps.ceiling(300_000, mach) / FT
        assert 35_000 <= c <= 38_000 and c % 1000 == 0
    assert 39_000 <= b77w_ps.ceiling(250_000, 0.84) / FT <= 42_000
    lo, hi = b77w_ps.speed_range(300_000, 35_000 * FT, isa.temperature_isa(35_000 * FT))
    assert 0.75 <= lo <= 0.82 and 0.85 <= hi <= 0.88
    # heavier -> lower ceiling; the ceiling rule holds at the ceiling and fails 1,000 ft above
    assert b77w_ps.ceiling(340_000, 0.84) < b77w_ps.ceiling(300_000, 0.84)
    c = b77w_ps.ceiling(300_000, 0.84)
    t = isa.temperature_isa(np.array([c, c + 1000 * FT]))
    margin = b77w_ps.climb_margin_fpm(300_000, np.array([c, c + 1000 * FT]), 0.84, t)
    assert margin[0] >= 300 > margin[1]


def test_is_valid_rules(b77w_ps):
    h = 35_000 * FT
    t = isa.temperature_isa(h)
    assert b77w_ps.is_valid(300_000, h, 0.84, t)
    assert not b77w_ps.is_valid(300_000, h, 0.70, t)          # below minimum-drag speed
    assert not b77w_ps.is_valid(300_000, h, 0.885, t)         # above MMO - 0.01
    assert not b77w_ps.is_valid(300_000, 41_000 * FT, 0.84, isa.temperature_isa(41_000 * FT))   # no climb margin
    # CAS limit: VMO - 10 kt at low altitude
    h2 = 20_000 * FT
    m_vmo = isa.cas_to_mach(b77w_ps.vmo_ms - 10 * KT, isa.pressure(h2))
    assert not b77w_ps.is_valid(250_000, h2, m_vmo + 0.005, isa.temperature_isa(h2))


def test_a343_loads_and_flies():
    ac = aircraft.load("A343")
    assert ac.backend == "ps" and ac.n_engines == 4
    assert 33_000 <= ac.ceiling(230_000, 0.82) / FT <= 41_000


# ---------------------------------------------------------------- bad input
def test_unknown_type_lists_close_names():
    with pytest.raises(AircraftError, match=r"aircraft type 'B77X' is not covered by any backend .*close names: .*B77W"):
        aircraft.load("B77X")
    with pytest.raises(AircraftError, match="backend 'bada3' is not available"):
        aircraft.load("B77W", "bada3")


def test_mass_checks(b77w_ps):
    with pytest.raises(AircraftError, match="above the B77W MTOW 351530 kg"):
        b77w_ps.check_mass(400_000)
    with pytest.raises(AircraftError, match="below the B77W OEW"):
        b77w_ps.check_mass(100_000)


# ---------------------------------------------------------------- BADA 4 vs pyBADA
@pytest.fixture(scope="module")
def dummy_twin():
    pytest.importorskip("pyBADA")
    return aircraft.load("Dummy-TWIN", "bada4")


def test_bada4_reference_point(dummy_twin):
    from pyBADA.bada4 import Bada4Aircraft

    h = 35000 * FT
    t = isa.temperature_isa(h)
    tas = isa.mach_to_tas(0.78, t)
    d = dummy_twin.drag(52_000, h, tas, t)
    assert d == pytest.approx(33_537, abs=1.0)
    ref = Bada4Aircraft(badaVersion="DUMMY", acName="Dummy-TWIN")
    delta = isa.pressure(h) / isa.P0
    assert ref.CL(delta=delta, mass=52_000, M=0.78) == pytest.approx(0.4249, abs=1e-4)
    assert dummy_twin.fuel_flow(d, h, 0.78, t) == pytest.approx(0.6045, abs=1e-4)


def test_bada4_equals_pybada_scalar_functions(dummy_twin):
    from pyBADA.bada4 import Bada4Aircraft

    ref = Bada4Aircraft(badaVersion="DUMMY", acName="Dummy-TWIN")
    P, mod = dummy_twin.params, dummy_twin.module
    for mass, alt_ft, mach, dtemp in itertools.product([45_000.0, 60_000.0], [15_000.0, 29_000.0, 37_000.0],
                                                      [0.5, 0.72, 0.80, 0.815], [-10.0, 0.0, 15.0]):
        h = alt_ft * FT
        p = float(isa.pressure(h))
        t = float(isa.temperature_isa(h)) + dtemp
        tas = mach * np.sqrt(1.4 * 287.05287 * t)
        delta, theta = p / isa.P0, t / 288.15
        c_l = ref.CL(delta=delta, mass=mass, M=mach)
        d_ref = ref.D(delta=delta, M=mach, CD=ref.CD(HLid=0, LG="LGUP", CL=c_l, M=mach))
        assert mod.drag(P, mass, h, p, tas, t, 1.0) == pytest.approx(d_ref, rel=1e-9)
        for rating, name in ((MCMB, "MCMB"), (MCRZ, "MCRZ"), (IDLE, "LIDL")):
            f_ref = ref.Thrust(delta=delta, rating=name, theta=theta, M=mach, deltaTemp=dtemp)
            assert mod.thrust(P, rating, h, p, tas, t) == pytest.approx(f_ref, rel=1e-9, abs=1e-6)
        ff_ref = ref.ff(delta=delta, theta=theta, deltaTemp=dtemp, M=mach, CT=d_ref / (delta * ref.WREF))
        assert mod.fuel_flow(P, d_ref, h, p, tas, t) == pytest.approx(ff_ref, rel=1e-9)
        idle_ref = ref.ff(delta=delta, theta=theta, deltaTemp=dtemp, M=mach, rating="LIDL")
        assert mod.idle_fuel_flow(P, h, p, tas, t) == pytest.approx(idle_ref, rel=1e-9)
    # vectorised over arrays too
    m = np.array([50_000.0, 55_000.0])
    h = np.array([30_000.0, 35_000.0]) * FT
    t = isa.temperature_isa(h)
    np.testing.assert_allclose(dummy_twin.drag(m, h, isa.mach_to_tas(0.78, t), t),
                               [float(dummy_twin.drag(m[k], h[k], isa.mach_to_tas(0.78, t[k]), t[k])) for k in range(2)])


def test_bada4_compiled_equals_numpy(dummy_twin):
    drag_k, thrust_k, ff_k, idle_k = dummy_twin.kernels
    P = dummy_twin.params
    h = 33_000 * FT
    p = float(isa.pressure(h))
    t = float(isa.temperature_isa(h))
    tas = float(isa.mach_to_tas(0.78, t))
    mod = dummy_twin.module
    assert drag_k(P, 52_000.0, h, p, tas, t, 1.2) == pytest.approx(mod.drag(P, 52_000.0, h, p, tas, t, 1.2), rel=1e-13)
    for r in (0, 1, 2):
        assert thrust_k(P, r, h, p, tas, t) == pytest.approx(mod.thrust(P, r, h, p, tas, t), rel=1e-13)
    assert ff_k(P, 3e4, h, p, tas, t) == pytest.approx(mod.fuel_flow(P, 3e4, h, p, tas, t), rel=1e-13)
    assert idle_k(P, h, p, tas, t) == pytest.approx(mod.idle_fuel_flow(P, h, p, tas, t), rel=1e-13)


def test_bada4_envelope_uses_our_ceiling_rule(dummy_twin):
    c = dummy_twin.ceiling(52_000, 0.78) / FT
    assert 30_000 <= c <= 37_000 and c % 1000 == 0


def test_bada4_errors(tmp_path):
    pytest.importorskip("pyBADA")
    with pytest.raises(AircraftError, match=r"BADA 4 version '4\.9' not found .*available: DUMMY"):
        aircraft.load("Dummy-TWIN", "bada4", bada_version="4.9")
    with pytest.raises(AircraftError, match=r"BADA 4 aircraft 'A320' not in .*available: .*Dummy-TWIN"):
        aircraft.load("A320", "bada4")
    with pytest.raises(AircraftError, match="missing BADA files"):
        aircraft.load("Dummy-TWIN", "bada4", path=str(tmp_path / "nothing"), bada_version="4.3")


def test_shipped_tables_equal_the_libraries():
    """The snapshot the loaders read instead of importing pycontrails / OpenAP
    (data/aircraft_tables.json) holds exactly the installed libraries' tables;
    with other library versions the loaders read the libraries."""
    import json
    from importlib import resources

    from flightopt.aircraft import snapshot

    shipped = json.loads((resources.files("flightopt") / "data" / snapshot.SNAPSHOT).read_text())
    fresh = json.loads(json.dumps(snapshot.build()))
    for lib in ("pycontrails", "openap"):
        if shipped[lib] != snapshot.installed(lib):
            pytest.skip(f"installed {lib} {snapshot.installed(lib)} differs from the snapshot's {shipped[lib]}: "
                        "the loaders read the library (regenerate: python -m flightopt.aircraft.snapshot)")
    assert shipped == fresh
    tab, syn = snapshot.ps_table()
    assert tab["B77W"].amass_mtow == shipped["ps"]["B77W"]["amass_mtow"] and syn == shipped["ps_synonyms"]
    assert snapshot.openap_types() == frozenset(shipped["openap_types"])
