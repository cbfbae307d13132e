"""Planner: discretization, fast BVP, SLE integral, slice estimators, determinism, bad input."""

import numba
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import airdrop
from airdrop import InputError
from airdrop.core.dynamics import G0
from airdrop.distributions import Gaussian, ImpactDistribution, Region, Uniform
from airdrop.planner import compute_slices, discretize, plan, solve_fast, PlannerSettings

GAUSS = ImpactDistribution([Gaussian((0.0, 1300.0), ((1e5, 0.0), (0.0, 1e5)))])


def smooth_grid_wind():
    """A smooth 3D field: shear and rotation with altitude, horizontal gradients of ~1e-3 s-1."""
    x = np.linspace(-4000, 4000, 33)
    y = np.linspace(-3000, 5000, 33)
    h = np.linspace(0, 1200, 25)
    X, Y, H = np.meshgrid(x, y, h, indexing="ij")
    north = 3.0 * np.sin(X / 2500.0 + H / 800.0) + 0.5
    east = 6.0 + 2.0 * np.cos(Y / 2000.0) - 0.002 * H
    up = 0.3 * np.sin((X - Y) / 1500.0)
    return airdrop.GridWind(x, y, h, north, east, up)


def test_discretization_masses_and_density():
    s = discretize(GAUSS, airdrop.Uncertainty(), 4096, method="sobol", seed=1)
    assert len(s) == 4096
    assert s.mass.sum() == pytest.approx(1.0, abs=1e-12)
    # Eq. (29): the joint density is the product of phi_PI and the parameter densities.
    i = int(np.argmax(s.mass))
    u = airdrop.Uncertainty()
    ref = (GAUSS.pdf(*s.impact_xy[i]) * u.main_drag_coefficient.frozen().pdf(
        s.parameters.main_drag_coefficient[i]) * u.wind_magnitude_scale.frozen().pdf(
        s.parameters.wind_magnitude_scale[i]) * u.wind_direction_offset_rad.frozen().pdf(
        s.parameters.wind_direction_offset_rad[i]))
    assert s.log_density[i] == pytest.approx(np.log(ref), rel=1e-12)
    # the raw masses are a quasi-Monte Carlo estimate of the joint PDF's integral over the
    # support box (~1); 4,096 points in 5 dimensions on a peaked integrand: a few % error
    assert s.raw_mass_sum == pytest.approx(1.0, abs=0.1)
    g = discretize(GAUSS, airdrop.Uncertainty(), 20000, method="grid")
    assert g.raw_mass_sum == pytest.approx(1.0, abs=0.05)


def test_importance_sampling_draws_from_the_joint_pdf():
    """The default discretization: points drawn from Eq. (29) itself carry nearly equal masses
    (effective sample size close to N, against ~2 % for points spread over the box), and the
    weighted sample reproduces the distribution's moments."""
    n = 50_000
    u = airdrop.Uncertainty()
    s = discretize(GAUSS, u, n, seed=3)
    box = discretize(GAUSS, u, n, method="sobol", seed=3)
    ess = lambda m: m.sum() ** 2 / (m ** 2).sum() / m.size  # noqa: E731
    assert s.method == "importance" and len(s) == n
    assert ess(s.mass) > 0.95 and ess(box.mass) < 0.05
    assert s.mass.sum() == pytest.approx(1.0, abs=1e-12)
    assert s.raw_mass_sum == pytest.approx(1.0, abs=0.01)  # the box holds ~all the mass
    # moments against the Gaussian's (0, 1300), 1e5 m2: QMC error of the mean ~ sigma / sqrt(N)
    # = 1.4 m at worst; 5 m leaves room.  Covariance to 2 %.
    mean = s.mass @ s.impact_xy
    np.testing.assert_allclose(mean, [0.0, 1300.0], atol=5.0)
    d = s.impact_xy - mean
    cov = (s.mass[:, None] * d).T @ d
    np.testing.assert_allclose(cov, [[1e5, 0.0], [0.0, 1e5]], rtol=0.02, atol=2e3)
    # each parameter follows its law (truncated at 1e-4 tails)
    for name in airdrop.Parameters.names():
        v = getattr(s.parameters, name)
        law = getattr(u, name).frozen()
        assert s.mass @ v == pytest.approx(law.mean(), abs=0.02 * law.std())
        assert np.sqrt(s.mass @ (v - law.mean()) ** 2) == pytest.approx(law.std(), rel=0.02)
    # log_density is still the joint density of Eq. (29) at each point
    i = 17
    ref = (GAUSS.pdf(*s.impact_xy[i]) * u.main_drag_coefficient.frozen().pdf(
        s.parameters.main_drag_coefficient[i]) * u.wind_magnitude_scale.frozen().pdf(
        s.parameters.wind_magnitude_scale[i]) * u.wind_direction_offset_rad.frozen().pdf(
        s.parameters.wind_direction_offset_rad[i]))
    assert s.log_density[i] == pytest.approx(np.log(ref), rel=1e-12)


def test_importance_sampling_respects_exclusions_and_levels():
    a, b = Region.rectangle(0, 100, 0, 100), Region.rectangle(200, 300, 0, 100)
    hole = Region.rectangle(40, 60, 40, 60)
    dist = ImpactDistribution([Uniform(a, 2.0), Uniform(b, 1.0)], exclusions=[hole])
    s = discretize(dist, airdrop.Uncertainty.none(), 40_000, seed=1)
    x, y = s.impact_xy.T
    assert s.mass[hole.contains(x, y)].sum() == 0.0
    # 2:1 levels over equal areas, less the hole in the first: (2 * 0.96) / (2 * 0.96 + 1)
    assert s.mass[a.contains(x, y)].sum() == pytest.approx(1.92 / 2.92, abs=0.01)
    assert s.mass[b.contains(x, y)].sum() == pytest.approx(1.0 / 2.92, abs=0.01)


@pytest.mark.parametrize("wind", [airdrop.ConstantWind([7.0, 0.0, 0.0]),
                                  airdrop.WindProfile([0, 500, 1200], [1, 4, 9], [2, -1, 3])])
def test_fast_bvp_two_shots_on_constant_and_stick_winds(wind):
    """Thesis Tables 3.1-3.2: an ideal solver needs 2 iterations when trajectories only translate."""
    s = discretize(GAUSS, airdrop.Uncertainty(), 500, method="random", seed=2)
    b = solve_fast(s.impact_xy, s.parameters, wind, 1000.0)
    assert b.converged.all()
    assert b.iterations.max() <= 2
    assert b.miss_m.max() < 0.01
    d = airdrop.descend_main(b.start_xy[:, 0], b.start_xy[:, 1], 1000.0, wind,
                             parameters=s.parameters)
    np.testing.assert_allclose(d.impact_xy, s.impact_xy, atol=0.01)


def test_fast_bvp_3d_wind_converges():
    """Issue target: non-convergence < 0.1 % and mean miss < 0.01 m on a 3D field (thesis MSSM:
    2.0 %, 0.42 m, Table 3.3)."""
    s = discretize(GAUSS, airdrop.Uncertainty(), 2000, method="random", seed=3)
    b = solve_fast(s.impact_xy, s.parameters, smooth_grid_wind(), 1000.0)
    assert (~b.converged).mean() < 0.001
    assert b.miss_m[b.converged].mean() < 0.01
    # measured 2.0 shots and no Jacobian descent: the drift guess lands within centimetres and
    # its own Jacobian makes the second shot converge (issue 18); the finite-difference one took
    # 2.9 shots and 4.9 descents
    assert b.iterations.mean() < 2.1
    assert b.evaluations / len(s) < 2.2


def _rhs_main(vehicle, wind_fn, cd):
    atm = airdrop.ThesisAtmosphere()
    m, R, ka = vehicle.mass_kg, vehicle.main.radius_m, vehicle.main.apparent_mass_coefficient

    def f(t, s):
        x, y, h, vx, vy, vh = s
        rho = float(atm.density(h))
        w = wind_fn(x, y, h)
        r = np.array([vx, vy, vh]) - w
        ma = 4 / 3 * ka * rho * np.pi * R ** 3
        a = -rho * np.pi * R ** 2 * cd * np.linalg.norm(r) / (2 * (m + ma)) * r
        a[2] -= m * G0 / (m + ma)
        return np.array([vx, vy, vh, *a])
    return f


def test_liouville_integral_matches_numerical_divergence():
    """Eq. (34): log phi(z) = log phi_0 - int Tr(J)/vh. Reference: solve_ivp trajectory with the
    trace of a central-difference Jacobian of an independently written Eq. (12) right-hand side."""
    wind = airdrop.ConstantWind([1.0, 6.0, 0.0])
    v = airdrop.Vehicle()
    cd = 1.1
    f = _rhs_main(v, lambda x, y, h: np.array([1.0, 6.0, 0.0]), cd)
    vss = float(airdrop.steady_descent_rate(v.main, v.mass_kg, 1000.0, drag_coefficient=cd))
    s0 = np.array([0.0, 0.0, 1000.0, 1.0, 6.0, -vss])
    ground = lambda t, s: s[2]  # noqa: E731
    ground.terminal = True
    sol = solve_ivp(f, (0, 400), s0, rtol=1e-10, atol=1e-9, events=ground, dense_output=True)
    ts = np.linspace(0, sol.t_events[0][0], 4001)

    def trace(s):
        tr = 0.0
        for i in range(6):
            e = np.zeros(6)
            e[i] = 1e-5
            tr += (f(0, s + e)[i] - f(0, s - e)[i]) / 2e-5
        return tr
    tr = np.array([trace(sol.sol(t)) for t in ts])
    ref = -np.trapezoid(tr, ts)  # int of -Tr dt from start to ground = our liouville_integral
    d = airdrop.descend_main([0.0], [0.0], 1000.0, wind,
                             parameters=airdrop.Parameters(np.array([cd]), np.ones(1),
                                                           np.zeros(1)), step_m=2.0)
    # trapezoid on 4000 intervals and the 1e-5 difference step: ~1e-6 relative
    assert d.liouville_integral[0] == pytest.approx(ref, rel=1e-5)


def _small_plan(wind=None, **kw):
    settings = PlannerSettings(**{"samples": 20000, "z_max_m": 800.0, "z_min_m": 240.0,
                                  "bins": (40, 40), **kw})
    return plan(GAUSS, wind or airdrop.ConstantWind([0.0, 7.0, 0.0]), settings=settings)


def test_mass_estimator_conserves_probability():
    r = _small_plan()
    sl = r.slices
    area = np.diff(sl.x_edges_m, axis=1)[:, :, None] * np.diff(sl.y_edges_m, axis=1)[:, None, :]
    total = (sl.density * area).sum(axis=(1, 2))
    expect = r.samples.mass[r.bvp.converged].sum()
    np.testing.assert_allclose(total, expect, rtol=0, atol=1e-9)


def test_thesis_estimator_is_normalized_too():
    r = _small_plan(estimator="thesis")
    sl = r.slices
    area = np.diff(sl.x_edges_m, axis=1)[:, :, None] * np.diff(sl.y_edges_m, axis=1)[:, None, :]
    np.testing.assert_allclose((sl.density * area).sum(axis=(1, 2)), 1.0, atol=1e-9)


def test_same_seed_same_slices_and_threads_do_not_matter():
    a = _small_plan(seed=5)
    b = _small_plan(seed=5)
    np.testing.assert_array_equal(a.slices.density, b.slices.density)
    n = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        c = _small_plan(seed=5)
    finally:
        numba.set_num_threads(n)
    np.testing.assert_array_equal(a.slices.density, c.slices.density)
    d = _small_plan(seed=6)
    assert not np.array_equal(a.slices.density, d.slices.density)


def test_slices_round_trip_netcdf(tmp_path):
    from airdrop.planner import open_slices

    r = _small_plan()
    r.slices.save(tmp_path / "s.nc")
    back = open_slices(tmp_path / "s.nc")
    np.testing.assert_array_equal(back.density, r.slices.density)
    np.testing.assert_array_equal(back.altitude_m, r.slices.altitude_m)
    for key in ("estimator", "samples", "purpose", "airdrop_version", "sampling"):
        assert key in back.attrs


@pytest.mark.parametrize("kw, field", [
    ({"z_min_m": 900.0}, "planner.z_min_m"),
    ({"samples": 0}, "planner.samples"),
    ({"resolution_m": 0.0}, "planner.resolution_m"),
    ({"resolution_m": 3.0}, "planner.resolution_m"),
])
def test_bad_settings(kw, field):
    with pytest.raises(InputError, match=field):
        _small_plan(**kw)


def test_zero_everywhere_distribution():
    with pytest.raises(InputError, match="zero everywhere"):
        ImpactDistribution([Uniform(Region.rectangle(0, 10, 0, 10))],
                           exclusions=[Region.rectangle(-1, 11, -1, 11)])


def test_wind_grid_not_covering_names_the_sample():
    x = np.linspace(-500, 500, 5)
    w = airdrop.GridWind(x, x, [0.0, 1500.0], np.zeros((5, 5, 2)), np.full((5, 5, 2), 7.0))
    with pytest.raises(InputError, match=r"wind \(sample \d+"):
        _small_plan(wind=w)


def test_nonconverged_samples_are_counted_and_excluded():
    # two shots (the drift guess, one quasi-Newton step) leave about half the samples of a
    # horizontally varying wind more than 0.03 mm off (measured: 3 to 180 um)
    r = _small_plan(wind=smooth_grid_wind(), max_iterations=2, tol_m=3e-5)
    bad = int((~r.bvp.converged).sum())
    assert 0 < bad < len(r.samples)
    assert r.warnings and f"{bad} of {len(r.samples)} BVPs did not converge" in r.warnings[0]
    assert r.slices.attrs["not_converged"] == bad
    area = np.diff(r.slices.x_edges_m, axis=1)[0][:, None] * np.diff(r.slices.y_edges_m,
                                                                      axis=1)[0][None]
    # excluded: the top slice holds only the converged samples' probability
    assert (r.slices.density[0] * area).sum() == pytest.approx(
        r.samples.mass[r.bvp.converged].sum(), abs=1e-9)


def test_no_converged_sample_is_an_error():
    # one shot from the drift guess misses by centimetres: nothing converges at 1 nm
    with pytest.raises(InputError, match="every BVP failed"):
        _small_plan(wind=smooth_grid_wind(), max_iterations=1, tol_m=1e-9)


def test_fast_bvp_strong_3d_field_beats_the_thesis_mssm():
    """The strongly varying field of the BVP comparison (wind turning 90 deg over 1,000 m,
    meandering +-1 rad over 4 km, 5-15 m/s): thesis Table 3.3 MSSM fails 2.0 % with a 0.42 m
    mean miss; the issue asks < 0.1 % and < 0.01 m of the fast solver (measured: 0 of 6,000)."""
    from airdrop.planner.bvp_compare import analytic_field

    dist = ImpactDistribution([Gaussian((0.0, 0.0), ((1e5, 0.0), (0.0, 1e5)))])
    s = discretize(dist, airdrop.Uncertainty(), 2000, method="random", seed=2020)
    b = solve_fast(s.impact_xy, s.parameters, analytic_field(), 1000.0)
    assert (~b.converged).mean() < 0.001
    assert b.miss_m[b.converged].mean() < 0.01


# -- issue 18: fewer descents per sample ----------------------------------------------------------
def test_bounds_from_the_converging_shots_equal_a_bounds_pass():
    """The slice bounds collected on the converging BVP shots (kernel MODE_BOUNDS_ACCEPTED) are
    those of a separate bounds descent of the converged starts, to the bit; samples that do not
    converge (two shots at 0.03 mm leave about half) and zero-mass samples are left out."""
    from airdrop.planner.slices import chunk_bounds, slice_levels

    s = discretize(GAUSS, airdrop.Uncertainty(), 3000, method="random", seed=7)
    wind = smooth_grid_wind()
    lv = slice_levels(800.0, 240.0, bins=(40, 40))
    mass = np.where(np.arange(len(s)) % 7 == 0, 0.0, s.mass)
    for kw in ({}, {"max_iterations": 2, "tol_m": 3e-5}):
        b = solve_fast(s.impact_xy, s.parameters, wind, 800.0, step_m=lv.step_m,
                       bounds_levels=(lv.sub, lv.n_slices, mass), **kw)
        assert b.converged.any()
        ref = chunk_bounds(lv, b.start_xy, s.parameters, np.where(b.converged, mass, 0.0), wind)
        np.testing.assert_array_equal(b.slice_bounds, ref)
    assert 0 < (~b.converged).sum() < len(s)


def test_drift_guess_lands_close_and_its_jacobian_is_the_descents():
    """The lagged drift guess against full RK4 descents: its first shot lands within 0.3 m on a
    3D field (the plain quasi-steady drift misses by metres) and its own derivative inverts the
    forward-difference Jacobian of the descents to 5e-3 (which makes the second shot converge)."""
    from airdrop.planner.bvp import _fd_jacobian, drift_guess, quasi_steady_guess

    s = discretize(GAUSS, airdrop.Uncertainty(), 400, method="random", seed=8)
    wind = smooth_grid_wind()
    start, g = drift_guess(s.impact_xy, s.parameters, wind, 1000.0)
    d = airdrop.descend_main(start[:, 0], start[:, 1], 1000.0, wind, parameters=s.parameters)
    miss = np.hypot(*(d.impact_xy - s.impact_xy).T)
    assert miss.max() < 0.3
    plain = quasi_steady_guess(s.impact_xy, s.parameters, wind, 1000.0)
    d0 = airdrop.descend_main(plain[:, 0], plain[:, 1], 1000.0, wind, parameters=s.parameters)
    assert np.median(np.hypot(*(d0.impact_xy - s.impact_xy).T)) > 10 * np.median(miss)
    j = _fd_jacobian(start, np.arange(len(s)), d.impact_xy, s.parameters, wind, 1000.0, 1.0,
                     dict(step_m=4.0, on_outside="flag"))
    assert np.abs(j - np.eye(2)).max() > 0.01     # the field does shear the flow
    np.testing.assert_allclose(g @ j, np.broadcast_to(np.eye(2), j.shape), atol=5e-3)


def test_plan_counts_its_descents_and_loses_no_sample(monkeypatch):
    """Two shots and the binning pass per sample on a 3D field (issue 18: <= 3; before: 2.6
    shots, 2 Jacobian descents, a bounds and a binning pass), the same slices on 1 and 2 numba
    threads, and a bounding box that misses a trajectory is an error, not a lost sample."""
    r = _small_plan(wind=smooth_grid_wind())
    n = len(r.samples)
    assert r.bvp.converged.all() and r.bvp.miss_m.max() < 1e-3
    assert r.descents == r.bvp.evaluations + n
    assert r.descents_per_sample == pytest.approx(r.slices.attrs["descents_per_sample"])
    assert r.descents_per_sample <= 3.0
    threads = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = _small_plan(wind=smooth_grid_wind())
    finally:
        numba.set_num_threads(threads)
    np.testing.assert_array_equal(one.slices.density, r.slices.density)
    np.testing.assert_array_equal(one.slices.x_edges_m, r.slices.x_edges_m)

    import airdrop.planner.pipeline as pipeline

    real = pipeline.bin_edges

    def shrunk(levels, bounds):
        b = bounds.copy()
        b[5, 1] = 0.5 * (b[5, 0] + b[5, 1])   # one slice's north edge halfway in
        return real(levels, b)

    monkeypatch.setattr(pipeline, "bin_edges", shrunk)
    with pytest.raises(RuntimeError, match="fell outside the bins of the slice at 780 m"):
        _small_plan(wind=smooth_grid_wind())
