"""Learning the wind on the way down (docs/learning.md): the correlated wind-error model, the
onboard Kalman wind estimator and the learning policy's safety rules.

Independent checks: the estimator against a known constant wind bias flown by the simulator
itself (coverage over 200 noise seeds); the error model's sample covariance against its kernel;
the banded per-drop truth against the plain simulator; the policy's drift model against the
simulator's impacts.
"""

from __future__ import annotations

import numpy as np
import pytest

import airdrop as ad
from airdrop.errors import InputError
from airdrop.montecarlo import CampaignSpec, run_campaign
from airdrop.montecarlo.wind_error import WindErrorModel, banded_wind
from airdrop.onboard import DrogueParams, OnboardConfig, SliceTable, WindColumn
from airdrop.onboard.estimator import EstimatorConfig, WindEstimator
from airdrop.onboard.learning import GroundMap, LearningConfig, LearningPolicy

WIND = (0.0, 7.0, 0.0)
BIAS = np.array([0.8, -0.6])          # north, east [m s-1]


@pytest.fixture(scope="module")
def biased_descent():
    """One drogue descent from 4,000 m to 700 m in a 7 m/s east wind plus BIAS, from the
    simulator (10 Hz rows)."""
    wind = ad.ConstantWind([WIND[0] + BIAS[0], WIND[1] + BIAS[1], 0.0])
    r = ad.simulate(ad.Release(0.0, 0.0, 4000.0), ad.FixedAltitude(700.0), wind,
                    record_history=True)
    h = r.history.isel(run=0)
    rows = np.flatnonzero(np.isfinite(h.altitude_m.values) & (h.phase.values == 0))
    return (h.time_s.values[rows], h.altitude_m.values[rows],
            np.column_stack([h.vx_ms.values[rows], h.vy_ms.values[rows]]))


def test_estimator_recovers_a_constant_bias_within_its_uncertainty(biased_descent):
    """200 noise seeds (0.1 m/s per component): the 95 % interval of the posterior wind error
    covers the bias at the current altitude, 500 m and the ground in 90-99 % of them, and the
    mean estimate is within 0.01 m/s of it."""
    t, alt, v = biased_descent
    seeds, sig = 200, 0.1
    rng = np.random.default_rng(12)
    est = WindEstimator(EstimatorConfig(sigma_ms=0.0, velocity_noise_ms=sig),
                        WindColumn.constant(*WIND))
    ids = np.arange(seeds)
    for k in range(t.size):
        est.update(ids, t[k], np.full(seeds, alt[k]), v[k] + sig * rng.standard_normal((seeds, 2)))
    assert est.trusted(ids).all()
    mean, sd = est.error_at(ids, [alt[-1], 500.0, 0.0])
    for q in range(3):
        cover = (np.abs(mean[:, q] - BIAS) <= 1.96 * sd[:, q]).mean(axis=0)
        assert np.all((cover >= 0.90) & (cover <= 0.99)), cover
        np.testing.assert_allclose(mean[:, q].mean(axis=0), BIAS, atol=0.01)


def test_estimator_with_the_correlated_prior_tracks_the_bias_and_widens_below(biased_descent):
    """With the correlated prior (sigma 1 m/s, L 1000 m) the same bias is found at the current
    altitude; below it the reported uncertainty grows with the kernel."""
    t, alt, v = biased_descent
    est = WindEstimator(EstimatorConfig(sigma_ms=1.0, length_m=1000.0),
                        WindColumn.constant(*WIND))
    rng = np.random.default_rng(3)
    for k in range(t.size):
        est.update([0], t[k], [alt[k]], v[k][None] + 0.1 * rng.standard_normal((1, 2)))
    mean, sd = est.error_at([0], [alt[-1], 300.0, 0.0])
    assert np.all(np.abs(mean[0, 0] - BIAS) <= 2.0 * sd[0, 0])
    assert np.all(sd[0, 0] < sd[0, 1]) and np.all(sd[0, 1] < sd[0, 2]) and np.all(sd[0, 2] < 1.0)


def test_estimator_faults_restart_the_trust_count():
    est = WindEstimator(EstimatorConfig(min_updates=5), WindColumn.constant(*WIND))
    for k in range(6):
        est.update([0, 1], 0.1 * k, [3000.0 - 4.5 * k] * 2, [[0.0, 7.0], [0.0, 7.0]])
    assert est.trusted([0, 1]).all()
    ok = est.update([0, 1], 0.6, [2973.0, np.nan], [[0.0, 7.0], [0.0, 7.0]])
    assert ok.tolist() == [True, False]
    assert est.trusted([0, 1]).tolist() == [True, False]
    ok = est.update([0], 0.7, [2968.5], [[0.0, 60.0]])          # a 53 m/s jump: gated out
    assert not ok[0] and est.trusted([0])[0]                     # a lone one is tolerated
    for k in (0.8, 0.9):
        assert not est.update([0], k, [2968.5 - 45 * (k - 0.7)], [[0.0, 60.0]])[0]
    assert not est.trusted([0])[0]                               # three in a row are a fault


def test_correlated_profiles_have_the_kernel_covariance():
    """Sample covariance of 4,000 drawn profiles against sigma^2 exp(-|dh| / L) (standard
    error ~ 0.02 sigma^2); components independent; each run's profile depends only on the seed
    and its run number."""
    m = WindErrorModel(sigma_ms=1.5, length_m=600.0, step_m=50.0)
    e = m.profiles(np.arange(4000), 2000.0, seed=4)
    lv = m.levels(2000.0)
    for comp in range(2):
        c = np.cov(e[:, :, comp].T)
        k = 1.5 ** 2 * np.exp(-np.abs(lv[:, None] - lv[None, :]) / 600.0)
        assert np.max(np.abs(c - k)) < 0.15 * 1.5 ** 2
        assert abs(np.mean(np.diag(c)) / 1.5 ** 2 - 1.0) < 0.05
    assert abs(np.corrcoef(e[:, 10, 0], e[:, 10, 1])[0, 1]) < 0.06
    np.testing.assert_array_equal(m.profiles([7, 3], 2000.0, seed=4), e[[7, 3]])
    assert not np.array_equal(m.profiles([7], 2000.0, seed=5), e[[7]])


def test_wind_error_settings_are_checked():
    with pytest.raises(InputError, match="montecarlo.wind_error.length_m"):
        WindErrorModel(length_m=0.0)
    with pytest.raises(InputError, match="montecarlo.wind_error.model"):
        WindErrorModel(model="gusty")
    grid = ad.WindField([0.0, 1.0], [0.0], [0.0, 100.0], np.zeros((2, 1, 2, 3)))
    with pytest.raises(InputError, match="montecarlo.wind_error"):
        banded_wind(grid, WindErrorModel(), np.ones(1), np.zeros(1), np.zeros((1, 6, 2)), 100.0)


def test_banded_truth_without_error_equals_the_plain_campaign():
    """sigma = 0 (and sensor noise on a static policy) flies the banded grid: impacts equal the
    plain campaign's; with sigma = 1 m/s the fixed policy's dispersion grows."""
    wind = ad.ConstantWind(list(WIND))
    spec = CampaignSpec(runs=12, seed=3, release_xy_m=(0.0, 284.0),
                        release_half_width_m=(0.0, 170.0),
                        perturb=("main_drag_coefficient", "wind_magnitude_scale"))
    pol = {"fixed": ad.FixedAltitude(625.0)}
    a = run_campaign(pol, wind, spec, target_xy=(0.0, 1300.0), ci=False)
    b = run_campaign(pol, wind, spec, target_xy=(0.0, 1300.0), ci=False,
                     wind_error=WindErrorModel(sigma_ms=0.0, sensor_velocity_noise_ms=0.1))
    for k in ("impact_x_m", "impact_y_m", "release_x_m", "wind_magnitude_scale"):
        np.testing.assert_allclose(a.impacts["fixed"][k].values, b.impacts["fixed"][k].values,
                                   atol=1e-6)
    c = run_campaign(pol, wind, spec, target_xy=(0.0, 1300.0), ci=False,
                     wind_error=WindErrorModel(sigma_ms=1.0, length_m=1000.0))
    spread = np.std(c.impacts["fixed"].impact_x_m.values)
    assert spread > 3.0 * np.std(a.impacts["fixed"].impact_x_m.values) + 10.0


# -- the policy ------------------------------------------------------------------------------------
def _config(estimate=True, **kw):
    alt = np.arange(1000.0, 239.0, -4.0)
    e = np.repeat(np.array([[-3000.0, 0.0, 3000.0]]), alt.size, 0)
    ey = np.repeat(np.array([[-2000.0, 1000.0, 4000.0]]), alt.size, 0)
    table = SliceTable(alt, e, ey, np.ones((alt.size, 2, 2)) * 1e-8)
    base = OnboardConfig(table, WindColumn.constant(*WIND), z_inf_m=127.6,
                         inflation_time_s=5.49)

    def gauss(x, y):
        return np.exp(-0.5 * (x ** 2 + (y - 1300.0) ** 2) / 1e5) / (2 * np.pi * 1e5)

    ground = GroundMap.from_function(gauss, (-1300.0, 1300.0), (0.0, 2600.0), 10.0)
    return LearningConfig(base, ground, estimator=EstimatorConfig(sigma_ms=1.0), draws=16,
                          estimate=estimate, **kw)


def test_drift_model_matches_the_simulator():
    """The policy's drift model (one draw at the prior mean, no C_d spread) against the
    simulator's impact for the same deployment, from a drogue state at 2,000 m: within 5 m for
    z_t = 300, 600 and 1,000 m.  The landing is read through :meth:`scores` with ground maps
    that are linear in x and in y (bilinear interpolation is exact on them)."""
    c = _config()
    wind = ad.ConstantWind(list(WIND))
    r = ad.simulate(ad.Release(0.0, 0.0, 3000.0), ad.FixedAltitude(100.0), wind,
                    record_history=True)
    h = r.history.isel(run=0)
    i = int(np.flatnonzero(h.altitude_m.values <= 2000.0)[0])
    s = np.array([float(h[k].values[i]) for k in ("x_m", "y_m", "altitude_m", "vx_ms", "vy_ms",
                                                  "vh_ms")])
    xs, ys = np.arange(-200.0, 200.5, 2.0), np.arange(0.0, 4000.5, 2.0)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    land = []
    for values in (X + 1000.0, Y):
        g = GroundMap(float(xs[0]), float(ys[0]), 2.0, 2.0, values)
        pol = LearningPolicy(LearningConfig(c.base, g, c.main, 0.0, EstimatorConfig(
            sigma_ms=0.0, sigma_scale=0.0, sigma_direction_rad=0.0), draws=1))
        land.append(pol.scores(s[None, :3], s[None, 3:5], np.zeros((1, 4)), np.zeros((1, 4, 4)),
                               np.array([[300.0, 600.0, 1000.0]]))[0])
    land = np.column_stack([land[0] - 1000.0, land[1]])
    for k, zt in enumerate((300.0, 600.0, 1000.0)):
        sim = ad.simulate(ad.Release(s[0], s[1], s[2], velocity_ms=s[3:]),
                          ad.FixedAltitude(zt + 127.6), wind)
        miss = np.hypot(*(land[k] - sim.impact_xy[0]))
        print(f"z_t {zt:.0f} m: drift model off by {miss:.2f} m")
        assert miss < 5.0, (zt, land[k], sim.impact_xy[0])


@pytest.mark.parametrize("estimate", [True, False])
def test_policy_stays_in_the_window_and_survives_bad_sensors(estimate):
    """Every returned deployment altitude is z_t + z_inf with z_t in [z_min, z_max] (or the
    current altitude, firing); NaN / absurd sensors give the thesis fallback, never an
    exception; 'now' fires."""
    c = _config(estimate)
    pol = LearningPolicy(c)
    b = c.base
    rng = np.random.default_rng(0)
    n = 6
    h = np.full(n, 1500.0)
    y = np.linspace(0.0, 600.0, n)
    t = 0.0
    seen = []
    while h.max() > b.z_min_m + b.z_inf_m:
        s = np.column_stack([np.zeros(n), y, h, np.zeros(n), np.full(n, 7.0), np.full(n, -45.0)])
        s[:, 3:5] += 0.1 * rng.standard_normal((n, 2))
        if 3.0 < t < 3.5:
            s[0] = np.nan
            s[1, 3] = 1e9
        dep = pol.transition_altitude(t, s, np.arange(n))
        assert dep.shape == (n,) and np.all(np.isfinite(dep))
        z = dep - b.z_inf_m
        firing = dep >= h - 1e-9
        assert np.all(firing | ((z >= b.z_min_m - 1e-9) & (z <= b.z_max_m + 1e-9)))
        seen.append(dep)
        t += 0.1
        h -= 4.5
        y += 0.7
    assert not pol.warnings
    assert pol.learned_rows > 0 and pol.fallback_rows > 0


def test_policy_never_raises_on_garbage():
    pol = LearningPolicy(_config())
    for bad in (np.full((2, 6), np.nan), np.full((2, 6), np.inf), "junk"):
        out = pol.transition_altitude(0.0, bad, np.arange(2))
        assert np.all(np.isfinite(np.asarray(out, float)))


def test_learning_config_is_checked():
    c = _config()
    with pytest.raises(ValueError, match="learning.draws"):
        LearningConfig(c.base, c.ground, draws=0)
    with pytest.raises(ValueError, match="ground"):
        GroundMap(0.0, 0.0, 1.0, 1.0, np.ones((1, 3)))
    with pytest.raises(ValueError, match="estimator.length_m"):
        EstimatorConfig(length_m=0.0)
    assert isinstance(c.main, DrogueParams)


def test_exclusion_penalty_marks_the_zones_below_zero():
    """``ground_map(..., exclusion_penalty=p)``: -p times the map's peak inside the exclusion
    zones, phi_PI unchanged outside; 0 leaves the thesis's map (zero in the zones); a negative
    penalty is one clear error."""
    from airdrop.distributions import Gaussian, ImpactDistribution, Region
    from airdrop.montecarlo.learning import ground_map

    zone = Region.rectangle(60.0, 140.0, -75.0, 75.0)
    dist = ImpactDistribution([Gaussian((0.0, 0.0), ((1e5, 0.0), (0.0, 1e5)))], exclusions=[zone])
    plain, pen = ground_map(dist), ground_map(dist, exclusion_penalty=2.0)
    peak = plain.values.max()
    assert plain.at(100.0, 0.0) == 0.0
    np.testing.assert_allclose(pen.at(100.0, 0.0), -2.0 * peak)
    np.testing.assert_allclose(pen.at(-200.0, 30.0), plain.at(-200.0, 30.0))
    np.testing.assert_allclose(pen.at(-200.0, 30.0), dist.pdf(-200.0, 30.0), rtol=1e-3)
    with pytest.raises(InputError, match="learning_exclusion_penalty"):
        ground_map(dist, exclusion_penalty=-1.0)


def test_sampling_draws_the_posterior_phi_d():
    """``selection = "sample"`` (Eq. 36): 4,000 drops in the same state draw z_t with the density
    proportional to the mean phi_PI the policy scores (estimation off: the prior); the share in
    each of four altitude bands matches the scores' (on an 8 m grid) within 0.03 (sampling sd
    ~0.008), and a fresh policy draws the same numbers (the uniform is a hash of seed, drop and
    decision count)."""
    from dataclasses import replace

    c = _config(estimate=False)
    c = replace(c, base=replace(c.base, selection="sample"))
    m = 4000
    pos = np.tile([0.0, 300.0, 1500.0], (m, 1))
    vel = np.tile([0.0, 7.0, -45.0], (m, 1))
    ids = np.arange(m)
    draws = []
    for _ in range(2):
        pol = LearningPolicy(c)
        pol._ensure(m)
        draws.append(pol._decide(ids, pos, vel))
    z = draws[0]
    np.testing.assert_array_equal(z, draws[1])
    b = c.base
    e = c.estimator
    grid = np.arange(b.z_min_m, b.z_max_m + 1e-9, 8.0)
    cov = np.diag([e.sigma_scale ** 2, e.sigma_direction_rad ** 2, e.sigma_ms ** 2,
                   e.sigma_ms ** 2])[None]
    sv = LearningPolicy(c).scores(pos[:1], vel[:1, :2], np.zeros((1, 4)), cov, grid[None])[0]
    assert sv.max() > 2.0 * sv.min()            # the density is far from flat
    edges = np.linspace(b.z_min_m, b.z_max_m, 5)
    for lo, hi in zip(edges[:-1], edges[1:]):
        want = sv[(grid >= lo) & (grid < hi)].sum() / sv.sum()
        got = np.mean((z >= lo) & (z < hi))
        assert abs(got - want) < 0.03, (lo, hi, got, want)


def test_sampled_deployments_follow_the_drawn_density():
    """Eq. (36) as a stopping rule: 1,500 drops released together in a known 7 m/s wind
    (perfect sensors) over a ground map whose value is 2 below the impact of a z_t = 620 m
    deployment and 1 above it, across the whole reach of the window.  The deployed z_t must
    fall below 620 m in 2/3 of the drops (2 x 380 m against 1 x 380 m of window), within 0.035
    (3.3 sampling sd).  A held draw redrawn before it fires, or bands of altitude covered by
    two decisions, bias this by 3 points or more (seen while building it)."""
    from dataclasses import replace

    c = _config()
    b = c.base
    wind = ad.ConstantWind(list(WIND))
    yb = float(ad.simulate(ad.Release(0.0, 0.0, 2500.0), ad.FixedAltitude(620.0 + b.z_inf_m),
                           wind).impact_xy[0, 1])
    lo = float(ad.simulate(ad.Release(0.0, 0.0, 2500.0), ad.FixedAltitude(200.0), wind)
               .impact_xy[0, 1])

    def step(x, y):
        return np.where(y < yb, 2.0, 1.0) * (y > lo - 300.0) * (y < yb + 1500.0)

    ground = GroundMap.from_function(step, (-600.0, 600.0), (lo - 400.0, yb + 1600.0), 5.0)
    c = replace(c, ground=ground, base=replace(b, selection="sample"),
                estimator=EstimatorConfig(sigma_ms=0.0, sigma_scale=0.05,
                                          sigma_direction_rad=0.05))
    n = 1500
    r = ad.simulate(ad.Release(np.zeros(n), np.zeros(n), 2500.0), LearningPolicy(c), wind)
    zt = r.impacts.transition_altitude_m.values - b.z_inf_m
    assert np.all((zt > b.z_min_m - 30.0) & (zt < b.z_max_m + 30.0))
    assert abs(np.mean(zt < 620.0) - 2.0 / 3.0) < 0.035


def test_unseen_drift_matches_a_brute_force_kernel_split():
    """:meth:`LearningPolicy.unseen_drift` against error profiles drawn here, independently:
    an exponential-kernel AR(1) process on a 1 m grid (sigma 1 m/s, L 1,000 m), split at the
    deployment altitude h_d = z_t + z_inf into its kernel continuation and the rest, the rest
    integrated over the main's descent from z_t (time per metre 1 / v_main).  The per-component
    std of the two agree within 8 % (2,000 draws each: ~2.2 % sampling error of the ratio) for
    z_t = 300 and 800 m; it is exactly 0 for a transition at the ground, and grows with z_t."""
    c = _config()
    pol = LearningPolicy(LearningConfig(c.base, c.ground, c.main, 0.0, c.estimator, draws=2000,
                                        seed=5, grid_top_m=3000.0))
    z_inf = c.base.z_inf_m
    assert np.all(pol.unseen_drift(0.0, z_inf) == 0.0)
    rng = np.random.default_rng(9)
    L, s, dz = 1000.0, 1.0, 1.0
    stds = []
    for z_t in (300.0, 800.0):
        hd = z_t + z_inf
        h = np.arange(0.0, hd + dz / 2, dz)                          # ground .. h_d
        rho = np.exp(-dz / L)
        u = np.empty((2000, h.size, 2))
        u[:, -1] = s * rng.standard_normal((2000, 2))
        for j in range(h.size - 2, -1, -1):
            u[:, j] = rho * u[:, j + 1] + s * np.sqrt(1 - rho ** 2) * rng.standard_normal((2000, 2))
        rest = u - np.exp(-(hd - h) / L)[None, :, None] * u[:, -1:, :]
        below = h <= z_t
        w = 1.0 / c.main.descent_rate(h[below], c.base.ground_elevation_m)
        brute = np.trapezoid(rest[:, below] * w[None, :, None], dx=dz, axis=1)   # (D, 2)
        got = pol.unseen_drift(z_t, z_inf)
        ratio = got.std(axis=0) / brute.std(axis=0)
        assert np.all(np.abs(ratio - 1.0) < 0.08), (z_t, ratio)
        stds.append(got.std())
    assert stds[1] > stds[0] > 0.0
