"""Guards against silent wrong numbers (issue 15 part B, issue 14 item 2): kernels that return
to Python between fixed chunks (Ctrl-C is seen) with the same numbers to the bit, a status of
its own for a non-finite or runaway state, the RK4 stability limit of the planner's altitude
step, the BVP miss re-checked by a finer integration, physical bounds in the scenario schema.
"""

import sys

import numpy as np
import pytest

import airdrop as ad
from airdrop import InputError
from airdrop.core import descent as dkernel
from airdrop.core import drop as drop_kernel
from airdrop.core.dynamics import DIVERGED, G0, RUNAWAY_SPEED_MS
from airdrop.descent import RK4_REAL_STABILITY, rk4_step_limit_m
from airdrop.distributions import Gaussian, ImpactDistribution
from airdrop.planner import PlannerSettings, plan, solve_fast
from airdrop.scenario import parse_scenario

GAUSS = ImpactDistribution([Gaussian((0.0, 1300.0), ((1e5, 0.0), (0.0, 1e5)))])


def sheared_grid_wind(top=1200.0):
    """A 3D field with shear, rotation and horizontal gradients (as tests/unit/test_planner)."""
    x = np.linspace(-4000, 4000, 33)
    y = np.linspace(-3000, 5000, 33)
    h = np.linspace(0, top, 25)
    X, Y, H = np.meshgrid(x, y, h, indexing="ij")
    north = 3.0 * np.sin(X / 2500.0 + H / 800.0) + 0.5
    east = 6.0 + 2.0 * np.cos(Y / 2000.0) - 0.002 * H
    up = 0.3 * np.sin((X - Y) / 1500.0)
    return ad.GridWind(x, y, h, north, east, up)


# -- chunked kernels: Python runs between the parts, the numbers do not change -----------------
def _counting(monkeypatch, module, name):
    calls = []
    real = getattr(module, name)

    def wrapper(*a, **k):
        calls.append(1)
        return real(*a, **k)

    monkeypatch.setattr(module, name, wrapper)
    return calls


def test_simulate_returns_to_python_between_chunks_with_identical_numbers(monkeypatch):
    par = ad.Uncertainty().sample(40, 3)
    rel = ad.Release(np.linspace(-300, 300, 40), 0.0, 3000.0)
    wind = sheared_grid_wind(3200.0)
    one = ad.simulate(rel, ad.FixedAltitude(700.0), wind, parameters=par)
    monkeypatch.setattr(sys.modules["airdrop.simulate"], "DROP_STEPS_PER_CALL", 40 * 97)
    calls = _counting(monkeypatch, drop_kernel, "run_drops")
    parts = ad.simulate(rel, ad.FixedAltitude(700.0), wind, parameters=par)
    # the drops fall for ~200 s = 2,000 steps: about 20 calls, and the same numbers to the bit
    assert len(calls) > 10
    for k in ("impact_x_m", "impact_y_m", "impact_time_s", "transition_altitude_m"):
        np.testing.assert_array_equal(parts.impacts[k].values, one.impacts[k].values)


def test_a_keyboard_interrupt_between_chunks_reaches_the_caller(monkeypatch):
    monkeypatch.setattr(sys.modules["airdrop.simulate"], "DROP_STEPS_PER_CALL", 100)
    calls = []
    real = drop_kernel.run_drops

    def interrupted(*a):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt  # what Python raises on SIGINT once the kernel returns
        return real(*a)

    monkeypatch.setattr(drop_kernel, "run_drops", interrupted)
    with pytest.raises(KeyboardInterrupt):
        ad.simulate(ad.Release(0.0, 0.0, 3000.0), ad.FixedAltitude(700.0), ad.ConstantWind())
    assert len(calls) == 3


def test_descent_parts_give_the_same_slices_to_the_bit(monkeypatch):
    """The planner's kernel in parts of whole blocks per chunk (each chunk visits its blocks in
    the same order): identical BVP starts and slice densities with one block per call."""
    desc = sys.modules["airdrop.descent"]
    settings = PlannerSettings(samples=3000, z_max_m=600.0, z_min_m=500.0, bins=(20, 16),
                               chunk_samples=1500)
    wind = sheared_grid_wind()
    one = plan(GAUSS, wind, settings=settings)
    monkeypatch.setattr(desc, "LANE_STEPS_PER_CALL", 1)  # one block of 64 lanes per call
    calls = _counting(monkeypatch, dkernel, "descend_main")
    parts = plan(GAUSS, wind, settings=settings)
    assert len(calls) > 30  # 6 parts per chunk and pass: two BVP shots and the binning pass
    np.testing.assert_array_equal(parts.bvp.start_xy, one.bvp.start_xy)
    np.testing.assert_array_equal(parts.slices.density, one.slices.density)
    np.testing.assert_array_equal(parts.slices.x_edges_m, one.slices.x_edges_m)


# -- runaway states get a status of their own and no impact --------------------------------------
def test_a_runaway_drop_is_flagged_diverged_not_reported_as_an_impact():
    """A 1 kg package under the 9.75 m main with no apparent mass: the drag relaxation rate
    2 k |V| ~ 90 s-1 puts the 0.1 s RK4 step far outside its stability interval and the state
    explodes after the deployment.  Before: both drops "landed" at their release point."""
    stiff = ad.Vehicle(mass_kg=1.0, main=ad.Canopy(1.0487, 9.75, 0.0))
    r = ad.simulate(ad.Release([0.0, 50.0], 0.0, 2000.0), ad.FixedAltitude(1999.0),
                    ad.ConstantWind(), stiff, max_time_s=400.0)
    from airdrop.simulate import STATUS_NAMES

    assert np.all(r.impacts.status.values == DIVERGED)
    assert STATUS_NAMES[DIVERGED] == "diverged"
    assert np.all(np.isnan(r.impacts.impact_x_m.values))
    assert np.all(np.isnan(r.impacts.impact_time_s.values))
    assert any("diverged" in w for w in r.warnings)


def test_a_runaway_descent_is_flagged_diverged_with_nan_impact():
    """An updraft stronger than the descent: the altitude-stepped kernel's 1 / v_h blows up
    (the dropsonde case of issue 14 reached 7e+277 m and read as "not descending")."""
    up = ad.WindProfile([0.0, 500.0, 1000.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0],
                        [0.0, 40.0, 40.0])
    d = ad.descend_main([0.0, 10.0], [0.0, 0.0], 1000.0, up, on_outside="flag")
    assert np.all(d.status == DIVERGED), d.status
    assert np.all(np.isnan(d.impact_xy))
    calm = ad.descend_main([0.0], [0.0], 1000.0, ad.ConstantWind())
    assert calm.status[0] == 0 and np.all(np.isfinite(calm.impact_xy))


def test_runaway_threshold_is_far_above_any_real_speed():
    # free fall under the drogue at 15 km (thin air) stays below 300 m/s; winds are capped at
    # 100 m/s by the readers
    v = ad.vehicle.steady_descent_rate(ad.Vehicle().drogue, ad.Vehicle().mass_kg, 15000.0)
    assert 3 * float(v) < RUNAWAY_SPEED_MS


def test_campaign_metrics_leave_out_runs_without_impact(monkeypatch):
    import airdrop.montecarlo.campaign as camp

    real = camp.fly

    def one_lost(*a, **k):
        r = real(*a, **k)
        r.impacts["impact_x_m"][0] = np.nan
        r.impacts["impact_y_m"][0] = np.nan
        r.impacts["status"][0] = DIVERGED
        return r

    monkeypatch.setattr(camp, "fly", one_lost)
    spec = camp.CampaignSpec(runs=6, seed=1, release_altitude_m=1500.0)
    res = camp.run_campaign({"fixed": ad.FixedAltitude(600.0)}, ad.ConstantWind((0.0, 3.0, 0.0)),
                            spec, target_xy=(0.0, 0.0), ci=False)
    m = res.metrics["fixed"]
    assert m["runs"] == 5 and m["runs_without_impact"] == 1
    assert np.isfinite(m["cep50_m"])
    assert any("have no impact" in w for w in res.warnings["fixed"])


# -- the planner's altitude step: RK4 stability limit --------------------------------------------
def test_rk4_stability_interval_end():
    """``|R(z)| = 1`` at the end of RK4's real stability interval."""
    r = lambda z: 1 + z + z ** 2 / 2 + z ** 3 / 6 + z ** 4 / 24  # noqa: E731
    assert abs(r(-RK4_REAL_STABILITY)) == pytest.approx(1.0, abs=1e-12)
    assert abs(r(-RK4_REAL_STABILITY + 1e-3)) < 1 < abs(r(-RK4_REAL_STABILITY - 1e-3))


def test_step_limit_is_the_largest_eigenvalue_of_the_altitude_relaxation():
    """Independent check of the derivation: the Jacobian of ``d(vx, vy, vh)/dh`` (Eq. 12 over
    ``vh``) at steady descent, by central differences, has largest eigenvalue ``2 k``, and the
    limit is 2.785 over it.  Appendix B vehicle at sea level: 16.2 m."""
    v = ad.Vehicle()
    rho = 1.225
    mt = v.mass_kg + v.main.apparent_mass_kg(rho)
    k = rho * v.main.area_m2 * v.main.drag_coefficient / (2 * mt)
    g = v.mass_kg * G0 / mt
    vs = -np.sqrt(g / k)

    def f(s):
        vx, vy, vh = s
        sp = np.sqrt(vx * vx + vy * vy + vh * vh)
        return np.array([-k * sp * vx / vh, -k * sp * vy / vh, (-k * sp * vh - g) / vh])

    s0 = np.array([0.0, 0.0, vs])
    jac = np.column_stack([(f(s0 + e) - f(s0 - e)) / 2e-6 for e in np.eye(3) * 1e-6])
    lam = np.max(np.abs(np.linalg.eigvals(jac)))
    assert lam == pytest.approx(2 * k, rel=1e-6)
    limit = rk4_step_limit_m([rho * v.main.area_m2 / (2 * mt)], [v.main.drag_coefficient])
    assert limit == pytest.approx(RK4_REAL_STABILITY / lam, rel=1e-6)
    assert limit == pytest.approx(16.2, abs=0.05)


def test_planner_step_above_the_stability_limit_is_refused(one_line):
    """Before: ``planner.step_m = 20`` diverged silently (the top slice's mean moved from 337 m
    to -847 m)."""
    with pytest.raises(InputError) as e:
        plan(GAUSS, ad.ConstantWind((0.0, 7.0, 0.0)),
             settings=PlannerSettings(samples=500, step_m=20.0, z_max_m=600.0, z_min_m=500.0,
                                      resolution_m=20.0))
    # the limit with the largest sampled C_d (about 1.2): 16.2 m x 1.0487 / 1.2
    one_line(e, "planner.step_m = 20.0", "must be <= 1", "stability limit")
    with pytest.raises(InputError):
        ad.descend_main([0.0], [0.0], 1000.0, ad.ConstantWind(), step_m=17.0)
    # just below the limit it integrates (and stays finite)
    d = ad.descend_main([0.0], [0.0], 1000.0, ad.ConstantWind(), step_m=15.9)
    assert np.all(np.isfinite(d.impact_xy))


# -- the BVP miss, checked in full and by a finer integration ---------------------------------
def test_bvp_starts_re_descended_in_a_3d_wind_hit_their_targets_in_both_axes():
    """Re-descend the converged starts of the fast BVP in a sheared 3D wind at a 4x finer step
    and check the full 2-D miss (a miss measured on one axis only passed the other tests)."""
    rng = np.random.default_rng(4)
    tgt = np.column_stack([rng.normal(0, 300, 80), rng.normal(1300, 300, 80)])
    par = ad.Uncertainty().sample(80, 5)
    wind = sheared_grid_wind()
    r = solve_fast(tgt, par, wind, 1000.0, tol_m=1e-3)
    assert r.converged.mean() > 0.95
    i = np.flatnonzero(r.converged)
    d = ad.descend_main(r.start_xy[i, 0], r.start_xy[i, 1], 1000.0, wind,
                        parameters=par.take(i), step_m=1.0)
    err = d.impact_xy - tgt[i]
    # RK4 at 4 m against 1 m: the difference is well under a centimetre here
    assert np.max(np.abs(err[:, 0])) < 0.02 and np.max(np.abs(err[:, 1])) < 0.02
    assert np.all(r.miss_m[i] < 1e-3)
    assert np.allclose(np.hypot(*(ad.descend_main(
        r.start_xy[i, 0], r.start_xy[i, 1], 1000.0, wind, parameters=par.take(i)).impact_xy
        - tgt[i]).T), r.miss_m[i], atol=1e-9)


def test_plan_refuses_starts_that_a_finer_integration_says_miss(one_line, monkeypatch):
    import airdrop.planner.pipeline as pipe

    settings = PlannerSettings(samples=800, z_max_m=600.0, z_min_m=500.0, bins=(10, 10))
    wind = ad.ConstantWind((0.0, 7.0, 0.0))
    ok = plan(GAUSS, wind, settings=settings)
    assert 0 <= ok.slices.attrs["bvp_check_miss_m"] < 0.01
    real = pipe.solve_fast

    def off_by_3_m(*a, **k):
        r = real(*a, **k)
        r.start_xy[:, 0] += 3.0   # what a wrong integration (or miss) would hand back
        return r

    monkeypatch.setattr(pipe, "solve_fast", off_by_3_m)
    with pytest.raises(InputError) as e:
        plan(GAUSS, wind, settings=settings)
    one_line(e, "planner.step_m", "re-flown", "finer step")


# -- physical bounds in the scenario schema: no scenario can hang --------------------------------
@pytest.mark.parametrize("data, parts", [
    ({"vehicle": {"mass_kg": 1e-9}}, ("vehicle.mass_kg", "greater than or equal to 1")),
    ({"vehicle": {"mass_kg": 1e6}}, ("vehicle.mass_kg", "less than or equal to 50000")),
    ({"vehicle": {"mass_kg": 1.0}}, ("vehicle.mass_kg", "m/s", "Eq. 31")),
    ({"vehicle": {"main": {"drag_coefficient": 1.0, "radius_m": 500.0}}},
     ("vehicle.main.radius_m",)),
    ({"vehicle": {"drogue": {"drag_coefficient": 40.0, "radius_m": 2.0}}},
     ("vehicle.drogue.drag_coefficient",)),
    ({"vehicle": {"drogue": {"drag_coefficient": 0.6, "radius_m": 0.001}}},
     ("vehicle.drogue.radius_m",)),
    ({"simulation": {"time_step_s": 1e-7}}, ("simulation.time_step_s",)),
    ({"simulation": {"max_time_s": 1e9}}, ("simulation.max_time_s",)),
])
def test_scenario_physical_bounds(one_line, data, parts):
    with pytest.raises(InputError) as e:
        parse_scenario(data)
    one_line(e, *parts)


def test_simulate_refuses_a_time_limit_of_too_many_steps(one_line):
    with pytest.raises(InputError) as e:
        ad.simulate(ad.Release(0.0, 0.0, 1000.0), ad.FixedAltitude(500.0), ad.ConstantWind(),
                    time_step_s=1e-4, max_time_s=5000.0)
    one_line(e, "simulation.max_time_s", "steps")
    # a package that hardly descends: the default limit would need ~1e10 steps
    with pytest.raises(InputError):
        ad.simulate(ad.Release(0.0, 0.0, 1000.0), ad.FixedAltitude(500.0), ad.ConstantWind(),
                    ad.Vehicle(mass_kg=1e-9))


def test_step_limit_of_no_sample_is_unbounded():
    assert rk4_step_limit_m([0.1], []) == float("inf")
