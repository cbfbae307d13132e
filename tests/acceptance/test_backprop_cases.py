"""Thesis Chapter 5, "PDF Back-Propagation Examples", Cases 1 and 2.

Static wind w_y = 2 m/s with a w_x = 5 m/s jet between y = 700 and 800 m; desired Gaussian at
(1000, 700) m with variance 1e5 m2 in x and y; back-propagated to 700 m; drop points drawn from
phi_xy^700 with fresh parameter draws and simulated to the ground under the main canopy.  The
thesis uses N = 500,000 and 100,000 validation drops; these tests use N = 100,000 and 20,000,
for which the sampling error of the mean is ~ sqrt(1e5 / 2e4) = 2.2 m and of a variance ~1 %,
so the issue's tolerances (10 m, 10 %) test the method, not the noise.
"""

import numpy as np
import pytest

import airdrop
from airdrop.distributions import Gaussian, ImpactDistribution, Region
from airdrop.planner import PlannerSettings, plan

TARGET = (1000.0, 700.0)
COV = ((1e5, 0.0), (0.0, 1e5))
EXCLUSION = Region.rectangle(1000.0, 1400.0, 700.0, 1100.0)


def jet_wind():
    y = np.array([-6000.0, 699.999, 700.0, 800.0, 800.001, 8000.0])
    wx = np.array([0.0, 0.0, 5.0, 5.0, 0.0, 0.0])
    north = np.broadcast_to(wx[None, :, None], (2, 6, 2))
    return airdrop.GridWind([-6000.0, 8000.0], y, [0.0, 2000.0], north, np.full((2, 6, 2), 2.0))


def validate(distribution, estimator="mass", n=100_000, n_val=20_000):
    wind = jet_wind()
    # 2 m steps: the jet's 1 mm edges are discontinuities, and a 4 m RK4 step across one lands
    # up to ~1.5 m off (0.8 % of the BVP starts re-flown at 0.5 m miss by more than the
    # planner's 1 m check, with the solver of before issue 18 as with today's: which of them
    # the check's 64 samples hit was luck)
    settings = PlannerSettings(samples=n, z_max_m=700.0, z_min_m=600.0, bins=(60, 60),
                               estimator=estimator, seed=1, step_m=2.0)
    r = plan(distribution, wind, settings=settings)
    rng = np.random.default_rng(7)
    start = r.slices.sample_positions(700.0, n_val, rng)
    params = airdrop.Uncertainty().sample(n_val, 8)
    d = airdrop.descend_main(start[:, 0], start[:, 1], 700.0, wind, parameters=params)
    return r, d.impact_xy


def test_case1_gaussian_is_recovered_at_the_ground():
    _, imp = validate(ImpactDistribution([Gaussian(TARGET, COV)]))
    mean = imp.mean(axis=0)
    cov = np.cov(imp.T)
    assert np.hypot(*(mean - TARGET)) < 10.0
    np.testing.assert_allclose(np.diag(cov), [1e5, 1e5], rtol=0.10)
    assert abs(cov[0, 1]) < 0.10 * 1e5


def test_case2_exclusion_zone_is_avoided():
    plain = ImpactDistribution([Gaussian(TARGET, COV)])
    excl = ImpactDistribution([Gaussian(TARGET, COV)], exclusions=[EXCLUSION])
    _, imp = validate(excl)
    inside = EXCLUSION.contains(imp[:, 0], imp[:, 1]).mean()
    # desired fraction inside: 0; without the exclusion the Gaussian puts this much there:
    would_be = plain.fraction_in(EXCLUSION)
    assert would_be > 0.15
    # The 60 x 60 bins (~40 m) blur the zone's edge, as the thesis's Fig. 5.2 shows ("fuzzy
    # boundary"), so some impacts land just inside; most of the zone's mass must be gone.
    assert inside < 0.25 * would_be
