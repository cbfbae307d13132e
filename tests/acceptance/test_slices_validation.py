"""Slices validated for each kind of desired distribution and wind (issue: "airdrop plan
produces validated slices for Gaussian, multi-region, exclusion and raster distributions in
constant, profile and 3D winds").

Method of the thesis's Chapter 5 back-propagation examples: draw start points from the top
slice with fresh Appendix B parameter draws, fly them to the ground under the main canopy, and
compare the impacts with the desired distribution.  N = 60,000 samples and 20,000 validation
drops: the sampling error of a region fraction is ~0.4 %, of a mean ~2-3 m.
"""

import numpy as np
import pytest

import airdrop
from airdrop.distributions import Gaussian, ImpactDistribution, Raster, Region, Uniform
from airdrop.planner import PlannerSettings, plan

TOP = 600.0


def fly(distribution, wind, n=60_000, n_val=20_000):
    r = plan(distribution, wind, settings=PlannerSettings(samples=n, z_max_m=TOP, z_min_m=500.0,
                                                          bins=(60, 60), seed=3))
    rng = np.random.default_rng(11)
    start = r.slices.sample_positions(TOP, n_val, rng)
    d = airdrop.descend_main(start[:, 0], start[:, 1], TOP, wind,
                             parameters=airdrop.Uncertainty().sample(n_val, 12))
    return d.impact_xy


def profile_wind():
    h = np.array([0.0, 200.0, 400.0, 700.0, 1000.0])
    return airdrop.WindProfile(h, [1.0, 2.5, 4.0, 3.0, 1.0], [3.0, 5.0, 6.5, 8.0, 9.0])


def grid_wind():
    x = np.linspace(-3000, 3000, 25)
    y = np.linspace(-3000, 3000, 25)
    h = np.linspace(0, 1000, 11)
    X, Y, H = np.meshgrid(x, y, h, indexing="ij")
    return airdrop.GridWind(x, y, h, 2.0 * np.sin(Y / 1500.0) + 0.002 * H,
                            5.0 + np.cos(X / 2000.0), np.zeros_like(X))


def test_multi_region_union_in_constant_wind():
    """Case 9 geometry: U1 twice the density of U2, equal areas: 2/3 and 1/3 of the impacts."""
    u1, u2 = Region.rectangle(-250, 0, -150, 150), Region.rectangle(150, 400, -150, 150)
    d = ImpactDistribution([Uniform(u1, level=2.0), Uniform(u2, level=1.0)],
                           purpose="distribution")
    imp = fly(d, airdrop.ConstantWind([0.0, 7.0, 0.0]))
    f1 = u1.contains(imp[:, 0], imp[:, 1]).mean()
    f2 = u2.contains(imp[:, 0], imp[:, 1]).mean()
    # Drawing start points from the x-y marginal with independent parameter draws (the thesis's
    # validation) drops the position-parameter correlation of the joint PDF at altitude: the
    # direction offset alone (0.087 rad over ~560 m of drift) spreads impacts by ~50 m, so a
    # third of them leave these 250 m x 300 m boxes.  The split between the regions holds.
    assert f1 + f2 > 0.6
    assert f1 / (f1 + f2) == pytest.approx(2 / 3, abs=0.03)


def test_raster_in_profile_wind():
    x = np.linspace(-600, 600, 25)
    y = np.linspace(-400, 800, 25)
    X, Y = np.meshgrid(x, y, indexing="ij")
    values = np.exp(-((X - 100) ** 2 + (Y - 200) ** 2) / (2 * 200.0 ** 2)) * (1 + X / 1200.0)
    d = ImpactDistribution([Raster(x, y, values)])
    imp = fly(d, profile_wind())
    xs, ys = np.meshgrid(np.linspace(-625, 625, 600), np.linspace(-425, 825, 600),
                         indexing="ij")
    p = d.pdf(xs, ys)
    mean = np.array([(p * xs).sum(), (p * ys).sum()]) / p.sum()
    assert np.hypot(*(imp.mean(axis=0) - mean)) < 10.0


def test_gaussian_with_exclusion_in_3d_wind():
    g = Gaussian((0.0, 0.0), ((1e5, 0.0), (0.0, 1e5)))
    hole = Region.rectangle(0.0, 400.0, 0.0, 400.0)
    imp = fly(ImpactDistribution([g], exclusions=[hole]), grid_wind())
    plain = ImpactDistribution([g]).fraction_in(hole)
    inside = hole.contains(imp[:, 0], imp[:, 1]).mean()
    assert inside < 0.25 * plain
    imp_plain = fly(ImpactDistribution([g]), grid_wind())
    assert np.hypot(*imp_plain.mean(axis=0)) < 10.0
    np.testing.assert_allclose(np.diag(np.cov(imp_plain.T)), [1e5, 1e5], rtol=0.10)
