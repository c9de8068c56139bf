import numpy as np
import pytest
from numba import njit

from flightopt import atmosphere as isa
from flightopt.units import FT, KT

openap_aero = pytest.importorskip("openap.aero")

H = np.linspace(0.0, 15000.0, 61)   # m, troposphere and lower stratosphere


def test_pressure_known_values():
    assert isa.pressure(0.0) == pytest.approx(101325.0)
    assert isa.pressure(11000.0) == pytest.approx(22632.06, rel=1e-6)
    assert isa.pressure(20000.0) == pytest.approx(5474.89, rel=1e-5)
    assert isa.pressure(35000 * FT) == pytest.approx(23842.3, rel=1e-4)
    assert isa.A0 == pytest.approx(340.294, rel=1e-6)


def test_pressure_altitude_round_trip():
    h = np.linspace(-500.0, 31000.0, 500)
    np.testing.assert_allclose(isa.altitude(isa.pressure(h)), h, atol=1e-6)


def test_against_openap_isa():
    # OpenAP rounds the stratosphere scale height (6341.55 m) and the density
    # exponent; it agrees with the exact ISA to 3e-4.
    p, rho, t = openap_aero.atmos(H)
    np.testing.assert_allclose(isa.pressure(H), p, rtol=5e-4)
    np.testing.assert_allclose(isa.temperature_isa(H), t, rtol=1e-9)
    np.testing.assert_allclose(isa.density_isa(H), rho, rtol=5e-4)
    np.testing.assert_allclose(isa.speed_of_sound(isa.temperature_isa(H)), openap_aero.vsound(H), rtol=1e-6)
    np.testing.assert_allclose(isa.altitude(p), openap_aero.h_isa(p), atol=2.0)


@pytest.mark.parametrize("cas_kt", [250.0, 290.0, 320.0])
def test_airspeeds_against_openap(cas_kt):
    cas = cas_kt * KT
    p, t = isa.pressure(H), isa.temperature_isa(H)
    tas = isa.cas_to_tas(cas, p, t)
    np.testing.assert_allclose(tas, openap_aero.cas2tas(cas, H), rtol=2e-4)
    np.testing.assert_allclose(isa.tas_to_cas(tas, p, t), cas, rtol=1e-12)
    np.testing.assert_allclose(isa.cas_to_mach(cas, p), openap_aero.cas2mach(cas, H), rtol=2e-4)
    mach = isa.cas_to_mach(cas, p)
    np.testing.assert_allclose(isa.mach_to_cas(mach, p), cas, rtol=1e-12)
    np.testing.assert_allclose(isa.mach_to_tas(0.8, t), openap_aero.mach2tas(0.8, H), rtol=1e-6)


def test_crossover_altitude():
    for cas_kt, mach in [(290.0, 0.78), (310.0, 0.84), (280.0, 0.80)]:
        h = isa.crossover_altitude(cas_kt * KT, mach)
        np.testing.assert_allclose(h, openap_aero.crossover_alt(cas_kt * KT, mach), atol=15.0)
        # at the crossover altitude the two give the same Mach
        assert isa.cas_to_mach(cas_kt * KT, isa.pressure(h)) == pytest.approx(mach, rel=1e-10)


def test_scalar_forms_equal_numpy_and_compile():
    @njit
    def run(h, out):
        for k in range(h.size):
            p = isa.pressure_s(h[k])
            out[0, k] = p
            out[1, k] = isa.altitude_s(p)
            out[2, k] = isa.temperature_isa_s(h[k])
            out[3, k] = isa.cas_to_tas(150.0, p, out[2, k])
            out[4, k] = isa.crossover_altitude_s(150.0, 0.8)
        return out

    h = np.linspace(-300.0, 31000.0, 300)
    out = run(h, np.empty((5, h.size)))
    np.testing.assert_allclose(out[0], isa.pressure(h), rtol=1e-13)
    np.testing.assert_allclose(out[1], h, atol=1e-6)
    np.testing.assert_allclose(out[2], isa.temperature_isa(h), rtol=1e-13)
    np.testing.assert_allclose(out[3], isa.cas_to_tas(150.0, isa.pressure(h), isa.temperature_isa(h)), rtol=1e-13)
    np.testing.assert_allclose(out[4], isa.crossover_altitude(150.0, 0.8), rtol=1e-12)
    # and the pure-Python scalar forms too
    assert isa.pressure_s(5000.0) == pytest.approx(float(isa.pressure(5000.0)), rel=1e-14)
    assert isa.altitude_s(30000.0) == pytest.approx(float(isa.altitude(30000.0)), rel=1e-14)
