import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from flightopt import atmosphere as isa
from flightopt import simulate
from flightopt.optimize import operators as op
from flightopt.plan import FlightPlan, LateralPlan, VerticalPlan, encode
from flightopt.scenario import bundled_path, load_scenario
from flightopt.simulate import layout as L
from flightopt.units import FT, KT, NM
from flightopt.weather.synthetic import write_grib2

DEMO = bundled_path("demo").read_text()


@pytest.fixture(scope="module")
def ctx():
    return simulate.context(load_scenario("demo"))


@pytest.fixture(scope="module")
def env(ctx):
    return op.envelope_for(ctx)


@pytest.fixture(scope="module")
def plans(ctx, env):
    return op.random_plans(np.random.default_rng(7), ctx, 40, env)


def level_plan(alt_ft=33000, mach=0.84, n=10, **kw):
    d = dict(climb_cas_kt=300, climb_mach=mach, cruise_alt_ft=[alt_ft] * n, cruise_mach=[mach] * n,
             final_mach=mach, descent_mach=mach, descent_cas_kt=290)
    d.update(kw)
    return FlightPlan(LateralPlan([0] * 61), VerticalPlan(**d))


def test_ort_plan_is_valid_and_plausible(ctx):
    r = simulate.simulate(level_plan(), ctx, trajectory=True)
    assert r.valid, r.reason
    assert 45_000 < r.fuel_kg < 75_000                # B77W, 3,000 NM westbound into the jet
    assert 6.0 * 3600 < r.time_s < 8.0 * 3600
    assert r.total_cost_kg == pytest.approx(r.fuel_kg + 30.0 * r.time_s / 60.0)
    assert 0 < r.toc["dist_nm"] < r.tod["dist_nm"] < 2990.6
    tr = r.trajectory
    assert set(tr["phase"]) >= {"climb", "cruise", "descent"}
    assert tr["dist_nm"][-1] == pytest.approx(2990.618, abs=1e-3)
    assert tr["alt_ft"][-1] == pytest.approx(10000.0)


def test_fast_path_equals_reference_and_batch(ctx, plans):
    lat, vert = encode(plans[:4])
    fast = simulate.simulate_many(lat, vert, ctx)
    ref = simulate.simulate_reference(lat, vert, ctx)
    np.testing.assert_allclose(fast["raw"], ref, rtol=1e-12, atol=1e-9)
    for k, p in enumerate(plans[:4]):
        one = simulate.simulate(p, ctx)
        assert one.valid == fast["valid"][k]
        if one.valid:
            assert one.fuel_kg == fast["fuel_kg"][k] and one.time_s == fast["time_s"][k]


def test_random_template_plans_mostly_valid(ctx, plans):
    for p in plans:
        p.validate(ctx.grid, ctx.scenario.vertical, (ctx.aircraft.vmo_ms / KT, ctx.aircraft.mmo))
    lat, vert = encode(plans)
    r = simulate.simulate_many(lat, vert, ctx)
    assert r["valid"].mean() >= 0.9


def test_halving_every_step_changes_fuel_little(plans):
    sc = load_scenario("demo")
    base = simulate.context(sc)
    d = simulate.DEFAULTS
    # every step halved: altitude steps, speed steps, and every grid segment in two cruise steps
    fine = simulate.context(sc, climb_dh_ft=d["climb_dh_ft"] / 2, descent_dh_ft=d["descent_dh_ft"] / 2,
                            max_ds_nm=0.5 * 50.0, dv_step_kt=d["dv_step_kt"] / 2)
    lat, vert = encode(plans[:20])
    a = simulate.simulate_many(lat, vert, base)
    b = simulate.simulate_many(lat, vert, fine)
    ok = a["valid"] & b["valid"]
    assert ok.sum() >= 16
    rel = np.abs(a["fuel_kg"][ok] / b["fuel_kg"][ok] - 1.0)
    assert rel.max() < 0.002, rel            # the bound; measured ~1.3e-4
    # and the time to 10 s in ~8 h: a first-order error (e.g. the track of the
    # wrong segment at a waypoint) shows up here as 20-40 s
    assert np.abs(a["time_s"][ok] - b["time_s"][ok]).max() < 10.0


def test_envelope_violation_policies(ctx):
    # 41,000 ft at the start mass is above the ceiling: NCFP marks it invalid, CFP corrects it
    p = level_plan(alt_ft=41000, mach=0.84)
    r = simulate.simulate(p, ctx, policy="ncfp")
    assert not r.valid and ("ceiling" in r.reason or "climb" in r.reason)
    r = simulate.simulate(p, ctx, policy="cfp")
    if r.valid:
        assert r.plan.vertical.cruise_alt_ft[0] <= 41000


def test_too_little_fuel_is_invalid():
    text = DEMO.replace("mass_kg = 301800", "mass_kg = 216800").replace("fuel_kg = 100000", "fuel_kg = 15000")
    sc = load_scenario_text(text)
    c = simulate.context(sc)
    r = simulate.simulate(level_plan(), c)
    assert not r.valid and r.reason == L.REASONS[4]


def load_scenario_text(text, tmp=None):
    import tempfile
    import os

    d = tmp or tempfile.mkdtemp()
    path = os.path.join(d, "s.toml")
    with open(path, "w") as fh:
        fh.write(text)
    return load_scenario(path)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(seed=st.integers(0, 10_000))
def test_trajectory_properties(ctx, env, seed):
    p = op.random_plans(np.random.default_rng(seed), ctx, 1, env)[0]
    r = simulate.simulate(p, ctx, trajectory=True)
    if not r.valid:
        return
    tr = r.trajectory
    assert np.all(np.diff(tr["time_s"]) > 0)
    assert np.all(np.diff(tr["mass_kg"]) <= 0)
    assert np.all(np.diff(tr["dist_nm"]) >= -1e-9)
    assert r.tod["dist_nm"] < tr["dist_nm"][-1]
    cruise = np.array([ph == "cruise" for ph in tr["phase"]])
    plan_alts = set(p.vertical.cruise_alt_ft)
    assert set(np.round(tr["alt_ft"][cruise]).astype(int)) <= plan_alts
    # cruise points inside the envelope (300 ft/min MCRZ margin at n = 1.2, speed limits)
    ac = ctx.aircraft
    h = tr["alt_ft"][cruise] * FT
    temp = (tr["tas_kt"][cruise] * KT / tr["mach"][cruise]) ** 2 / (1.4 * isa.R_AIR)
    margin = ac.climb_margin_fpm(tr["mass_kg"][cruise], h, tr["mach"][cruise], temp)
    assert np.all(margin >= 299.0)
    assert np.all(tr["mach"][cruise] <= ac.mmo - 0.01 + 1e-9)


# ---------------------------------------------------------------- against independent computations
def _no_wind_isa(path, sc):
    g = sc.grid_model()
    la, lo = g.node_latlon()
    lats = np.arange(np.ceil(la.max()) + 3, np.floor(la.min()) - 3.5, -1.0)
    lons = np.arange(np.floor(lo.min()) - 3, np.ceil(lo.max()) + 3.5, 1.0)

    def field(var, t_s, p_pa, lat, lon):
        if var == "T":
            return np.full(lat.shape, float(isa.temperature_isa(isa.altitude(p_pa))))
        return np.zeros(lat.shape)

    write_grib2(str(path), [np.datetime64("2011-01-15T12:00", "s")], [150, 200, 250, 264, 300, 400, 500, 600, 700, 750],
                lats, lons, field)


def test_cruise_equals_independent_openap_integration(tmp_path):
    from geographiclib.geodesic import Geodesic
    from openap import FuelFlow

    sc0 = load_scenario("demo", check=False)
    _no_wind_isa(tmp_path / "isa.grib2", sc0)
    text = (DEMO.replace('files = ["embedded"]', 'files = ["isa.grib2"]')
            .replace('type = "B77W"', 'type = "B77W"\nbackend = "openap"')
            .replace("mass_kg = 301800", "mass_kg = 240000").replace("fuel_kg = 100000", "fuel_kg = 70000"))
    sc = load_scenario_text(text, str(tmp_path))
    c = simulate.context(sc)
    alt_ft, mach = 33000, 0.84
    r = simulate.simulate(level_plan(alt_ft, mach), c, trajectory=True)
    assert r.valid, r.reason
    tr = r.trajectory
    ph = np.array(tr["phase"])
    k_toc = int(np.argmax(ph == "cruise"))
    k_tod = int(np.argmax(ph == "descent"))
    m_toc, m_tod = tr["mass_kg"][k_toc], tr["mass_kg"][k_tod]
    t_cruise = tr["time_s"][k_tod] - tr["time_s"][k_toc]
    s_cruise = (tr["dist_nm"][k_tod] - tr["dist_nm"][k_toc]) * NM
    # the orthodrome's length from geographiclib, independently of the grid
    ort = Geodesic.WGS84.Inverse(51.5144, -1.0188, 40.3386, -73.8018)["s12"]
    assert c.grid.ort_m == pytest.approx(ort, rel=1e-12)
    h = alt_ft * FT
    dist = s_cruise * (3440.1 * NM + h) / (3440.1 * NM)
    T = float(c.weather.interp(50.0, -30.0, isa.pressure(h), 0.0)[0])
    tas = mach * np.sqrt(1.4 * 287.05287 * T)
    dT = T - float(isa.temperature_isa(h))
    ff = FuelFlow("B77W")
    # RK4 in distance, 0.5 NM steps: dm/ds = -ff(m) / TAS
    n = int(dist / (0.5 * NM))
    ds = dist / n
    m = m_toc
    f = lambda mm: -float(ff.enroute(mm, tas / 0.514444, alt_ft, 0, dT=dT)) / tas  # noqa: E731
    for _ in range(n):
        k1 = f(m)
        k2 = f(m + 0.5 * ds * k1)
        k3 = f(m + 0.5 * ds * k2)
        k4 = f(m + ds * k3)
        m += ds * (k1 + 2 * k2 + 2 * k3 + k4) / 6.0
    assert (m_toc - m_tod) == pytest.approx(m_toc - m, rel=1e-3)
    assert t_cruise == pytest.approx(dist / tas, rel=1e-3)


def test_adm_and_4d_paths_give_the_same_totals(tmp_path):
    from flightopt.bench import tsc601_forecast

    sc = load_scenario("tsc601", check=False)
    tsc601_forecast(str(tmp_path / "tsc.grib2"), sc)
    text = (bundled_path("tsc601").read_text().replace('files = ["embedded"]', 'files = ["tsc.grib2"]')
            .replace("time_utc = 2016-06-14T13:39:39Z", "time_utc = 2016-06-14T13:30:00Z"))
    sc = load_scenario_text(text, str(tmp_path))
    a = simulate.context(sc)
    b = simulate.context(sc, use_adm=False)
    assert a.weather.times.size == 5
    for spec in sc.lateral_plans:
        p = FlightPlan(LateralPlan(spec.offsets), VerticalPlan(
            climb_cas_kt=280, climb_mach=0.80, cruise_alt_ft=(30000,), cruise_mach=(0.80,), final_mach=0.80,
            descent_mach=0.80, descent_cas_kt=280))
        ra, rb = simulate.simulate(p, a), simulate.simulate(p, b)
        assert ra.valid and rb.valid, (ra.reason, rb.reason)
        assert ra.fuel_kg == pytest.approx(rb.fuel_kg, rel=1e-9)
        assert ra.time_s == pytest.approx(rb.time_s, rel=1e-9)


def test_bada4_climb_and_descent_match_pybada(tmp_path):
    pytest.importorskip("pyBADA")
    from pyBADA import TCL
    from pyBADA import myTypes as T
    from pyBADA.bada4 import Bada4Aircraft

    from flightopt import geo

    start = (51.5, -1.0)
    lat1, lon1, _ = geo.direct(start[0], start[1], 260.0, 1480 * NM)
    g_levels = list(range(150, 751, 25))
    path = tmp_path / "isa.grib2"
    lats = np.arange(60.0, 39.0, -1.0)
    lons = np.arange(-40.0, 4.0, 1.0)
    write_grib2(str(path), [np.datetime64("2011-01-15T12:00", "s")], g_levels, lats, lons,
                lambda var, t, p, la, lo: (np.full(la.shape, float(isa.temperature_isa(isa.altitude(p))))
                                           if var == "T" else np.zeros(la.shape)))
    text = f"""
name = "bada"
[aircraft]
type = "Dummy-TWIN"
backend = "bada4"
[start]
lat = {start[0]}
lon = {start[1]}
alt_ft = 10000
cas_kt = 290
time_utc = 2011-01-15T12:00:00Z
mass_kg = 60000
fuel_kg = 14000
[end]
lat = {float(lat1)}
lon = {float(lon1)}
alt_ft = 10000
cas_kt = 290
[weather]
files = ["isa.grib2"]
[grid]
step_nm = 25
max_dev_nm = 100
[vertical]
cruise_alt_ft = [28000, 37000]
"""
    sc = load_scenario_text(text, str(tmp_path))
    c = simulate.context(sc)
    r = simulate.simulate(level_plan(35000, 0.78, climb_cas_kt=290, descent_cas_kt=290), c, trajectory=True)
    assert r.valid, r.reason
    tr = r.trajectory
    ph = np.array(tr["phase"])
    k_toc = int(np.argmax(ph == "cruise"))
    k_tod = int(np.argmax(ph == "descent"))
    ours_climb = (60000 - tr["mass_kg"][k_toc], tr["time_s"][k_toc], tr["dist_nm"][k_toc])
    m_tod = tr["mass_kg"][k_tod]
    ours_desc = (m_tod - tr["mass_kg"][-1], tr["time_s"][-1] - tr["time_s"][k_tod],
                 tr["dist_nm"][-1] - tr["dist_nm"][k_tod])
    ac = Bada4Aircraft(badaVersion="DUMMY", acName="Dummy-TWIN")
    sched = T.CASMACHSpeedSchedule(CASbelowFL100=290.0, CASaboveFL100=290.0, Mach=0.78)
    cl = TCL.apcClimbCalculation(
        climbType=T.ClimbType.CASMACH, AC=ac, pressureAltitude=T.PressureAltitude(10000.0, 35000.0, 1000.0),
        speed=T.Speed(accelerationLevelKind=T.AccelerationLevelKind.AFTER), mass=60000.0, meteo=T.Meteo(),
        CASMACHProfileConfiguration=T.ClimbCASMACHProfileConfiguration(casMachSpeedSchedule=sched)).getFT(AC=ac)
    de = TCL.apcDescentCalculation(
        descentType=T.DescentType.CASMACH, AC=ac, pressureAltitude=T.PressureAltitude(35000.0, 10000.0, 1000.0),
        speed=T.Speed(accelerationLevelKind=T.AccelerationLevelKind.BEFORE), mass=float(m_tod), meteo=T.Meteo(),
        CASMACHProfileConfiguration=T.DescentCASMACHProfileConfiguration(casMachSpeedSchedule=sched)).getFT(AC=ac)
    for name, ours, ref in (("climb", ours_climb, cl), ("descent", ours_desc, de)):
        fuel = ref["FUELCONSUMED"].iloc[-1] - ref["FUELCONSUMED"].iloc[0]
        time_s = ref["time"].iloc[-1] - ref["time"].iloc[0]
        dist = ref["dist"].iloc[-1] - ref["dist"].iloc[0]
        print(name, "flightopt fuel/time/dist", np.round(ours, 2), "pyBADA", round(fuel, 2), round(time_s, 1),
              round(dist, 2))
        assert ours[0] == pytest.approx(fuel, rel=0.03)
        assert ours[1] == pytest.approx(time_s, rel=0.03)
        assert ours[2] == pytest.approx(dist, rel=0.03)


def test_flight_outlasting_the_forecast_is_reported(tmp_path):
    from flightopt.weather.synthetic import moving_jet

    t0 = np.datetime64("2011-01-15T12:00", "s")
    write_grib2(str(tmp_path / "short.grib2"), [t0, t0 + np.timedelta64(3, "h")], [150, 200, 250, 300, 400, 500, 700, 750],
                np.arange(70.0, 29.0, -1.0), np.arange(-85.0, 10.0, 1.0), moving_jet(float(t0.astype(np.int64))))
    sc = load_scenario_text(DEMO.replace('files = ["embedded"]', 'files = ["short.grib2"]'), str(tmp_path))
    r = simulate.simulate(level_plan(), simulate.context(sc))
    assert not r.valid and r.reason == L.REASONS[9]


PARALLEL_CHECK = """
import numba, numpy as np
from flightopt import simulate
from flightopt.optimize import operators as op
from flightopt.plan import encode
from flightopt.scenario import load_scenario
assert numba.get_num_threads() == 2, numba.get_num_threads()
ctx = simulate.context(load_scenario("demo"))
lat, vert = encode(op.random_plans(np.random.default_rng(7), ctx, 40, op.envelope_for(ctx)))
many = simulate.simulate_many(lat, vert, ctx)["raw"]
numba.set_num_threads(1)
one = simulate.simulate_many(lat, vert, ctx)["raw"]
assert np.array_equal(many, one)
print("same bytes")
"""


def test_parallel_batch_equals_one_thread():
    """simulate_many runs the plans on all of numba's threads: the same bytes as on one (in a process with two
    threads, whatever this one has: make test gives each pytest worker one)."""
    import os
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-c", PARALLEL_CHECK], capture_output=True, text=True, timeout=600,
                       env={**os.environ, "NUMBA_NUM_THREADS": "2"})
    assert r.returncode == 0 and "same bytes" in r.stdout, r.stderr[-2000:]


def test_cached_kernels_follow_every_kernel_source(tmp_path):
    """numba invalidates a cached kernel only when its own file changes; the
    package drops every cached kernel when any kernel source changed (a cached
    _batch would otherwise keep the engine's old steps inlined)."""
    from flightopt import _kernel_cache

    pkg = tmp_path / "pkg"
    (pkg / "simulate" / "__pycache__").mkdir(parents=True)
    (pkg / "simulate" / "steps.py").write_text("X = 1\n")
    cached = pkg / "simulate" / "__pycache__" / "engine.run-1.py311.nbi"
    cached.write_bytes(b"index")
    assert _kernel_cache.refresh(pkg) and not cached.exists()      # unknown sources: dropped, hash recorded
    cached.write_bytes(b"index")
    assert not _kernel_cache.refresh(pkg) and cached.exists()      # same sources: kept
    (pkg / "simulate" / "steps.py").write_text("X = 2\n")
    assert _kernel_cache.refresh(pkg) and not cached.exists()      # a step changed: dropped


def test_every_kernel_module_another_kernel_module_imports_is_hashed():
    """A kernel module whose functions another module's cached kernels call or inline must be in
    _kernel_cache.KERNEL_SOURCES (numba does not notice an edit to a callee's file: the callers' cached
    kernels would run the old code; dp_prune.py and dp_togo.py were missing once)."""
    import ast
    from pathlib import Path

    from flightopt import _kernel_cache

    root = _kernel_cache.ROOT
    kern = {f for f in root.rglob("*.py") if "__pycache__" not in f.parts
            and ("@njit" in (t := f.read_text()) or "register_jitable" in t or "@vectorize" in t)}
    listed = set()
    for entry in _kernel_cache.KERNEL_SOURCES:
        p = root / entry
        listed |= set(p.rglob("*.py")) if p.is_dir() else {p}

    def module_file(dotted):
        if "." not in dotted:
            return None
        rel = Path(*dotted.split(".")[1:])
        for cand in (root / rel.with_suffix(".py"), root / rel / "__init__.py"):
            if cand.exists():
                return cand
        return None

    missing = set()
    for f in kern:
        for node in ast.walk(ast.parse(f.read_text())):
            names = []
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("flightopt"):
                names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names if a.name.startswith("flightopt")]
            for name in names:
                g = module_file(name)
                if g is not None and g != f and g in kern and g not in listed:
                    missing.add(str(g.relative_to(root)))
    assert not missing, f"kernel modules called from other kernel modules, not in KERNEL_SOURCES: {sorted(missing)}"


def test_kernels_load_without_registries_compile_without_blas_probe_and_scipy_still_imports():
    """_kernel_cache.load_without_registries: cached kernels load without numba's lowering registries (0.25-0.3 s)
    and without scipy.linalg (numba's BLAS probe, 0.2 s); the simulation is the same; a function compiled
    afterwards loads the registries then, still without the probe; scipy.linalg imports normally afterwards."""
    import subprocess
    import sys

    from flightopt.scenario import load_scenario
    from flightopt.workflows.simulate import orthodrome

    sc = load_scenario("demo")
    fuel = simulate.simulate(orthodrome(sc, 35000, 0.84), simulate.context(sc)).fuel_kg      # the kernels cached
    code = """
import sys
from flightopt.scenario import load_scenario
from flightopt.simulate import context, simulate
from flightopt.workflows.simulate import orthodrome
sc = load_scenario("demo")
r = simulate(orthodrome(sc, 35000, 0.84), context(sc))
assert "numba.np.arraymath" not in sys.modules, "the registries were loaded"
assert "scipy.linalg" not in sys.modules, "numba imported scipy.linalg"
from numba import njit
assert njit(lambda x: x + 1.0)(1.0) == 2.0
import numba.np.arraymath as am
assert am._HAVE_BLAS is False and "scipy.linalg" not in sys.modules
import scipy.linalg.cython_blas, scipy.linalg
print(repr(r.fuel_kg))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert float(out.stdout.strip()) == fuel


def test_flown_from_the_first_changed_section_equals_the_whole_flight(ctx, plans):
    """simulate_from resumes each neighbour at the first section whose genes
    differ from the base plan's: every result field the same bits as flying
    it whole -- for moves of every gene (the climb, each section's level and
    Mach, the finish), a base that fails part-way (its neighbours before the
    failure resumed, after it flown whole) and under the CFP (flown whole)."""
    from flightopt.optimize import polish
    from flightopt.plan import v_alt, v_mach, v_sections

    lat, vert = encode(plans[:6])
    r = simulate.simulate_many(lat, vert, ctx.with_policy("ncfp"))
    k = int(np.flatnonzero(r["valid"])[0])
    base, lat_row = vert[k].astype(np.int64), lat[k].astype(np.int64)
    K = v_sections(base.size)
    b = op.bounds_for(ctx)
    lo, hi = ctx.scenario.vertical.cruise_alt_ft
    rows = polish.neighbours(base, K, b, int(np.ceil(lo / 1000)), int(hi // 1000))
    first = simulate.first_sections(base, rows)
    assert set(first) == set(range(-1, K + 1))              # every part of the flight resumed from somewhere
    failing = base.copy()
    failing[v_mach(K, K // 2)] = b.cruise_mach[1] + 200         # unflyable from the middle section on
    for nctx, start in ((ctx.with_policy("ncfp"), base), (ctx.with_policy("ncfp"), failing),
                        (ctx.with_policy("cfp"), base)):
        whole = simulate.simulate_many(np.repeat(lat_row[None, :], rows.shape[0], 0), rows, nctx, ci=30.0)
        resumed = simulate.simulate_from(lat_row, start, rows, nctx, ci=30.0)
        assert np.array_equal(whole["raw"], resumed["raw"], equal_nan=True)
        assert np.array_equal(whole["vert"], resumed["vert"])
    f = simulate.simulate_many(lat_row[None, :], failing[None, :], ctx.with_policy("ncfp"))["raw"][0]
    assert f[L.R_VALID] == 0 and f[L.R_SEC] == K // 2           # the failing base fails in that section
    assert simulate.first_sections(base, failing[None, :])[0] == K // 2
    assert simulate.first_sections(base, np.stack([base, base]))[1] == K      # the same genes: the finish only
    lifted = base.copy()
    lifted[v_alt(K, 0)] -= 1                                     # the first level: the climb's top
    assert simulate.first_sections(base, lifted[None, :])[0] == -1
    assert whole["valid"].mean() > 0.5
