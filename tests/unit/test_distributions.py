"""Desired impact distributions: normalization, unions with levels, exclusions, rasters."""

import numpy as np
import pytest
import xarray as xr

from airdrop import InputError
from airdrop.distributions import Gaussian, ImpactDistribution, Raster, Region, Uniform
from airdrop.scenario import parse_scenario
from airdrop.study import build_distribution


def integral(d, n=1200):
    x0, x1, y0, y1 = d.bounds()
    xs = np.linspace(x0, x1, n)
    ys = np.linspace(y0, y1, n)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    return d.pdf(X, Y).sum() * (xs[1] - xs[0]) * (ys[1] - ys[0])


def test_gaussian_matches_scipy_and_integrates_to_one():
    from scipy.stats import multivariate_normal

    g = Gaussian((1000.0, 700.0), ((1e5, 2e4), (2e4, 5e4)))
    d = ImpactDistribution([g])
    pts = np.array([[1000, 700], [1300, 600], [800, 900]], float)
    ref = multivariate_normal((1000, 700), [[1e5, 2e4], [2e4, 5e4]]).pdf(pts)
    # +-4 sigma truncation loses 6e-4 of the mass, renormalized away
    np.testing.assert_allclose(d.pdf(pts[:, 0], pts[:, 1]), ref, rtol=2e-3)
    assert integral(d) == pytest.approx(1.0, rel=5e-3)


def test_case9_union_with_levels_gives_two_thirds_one_third():
    """Thesis Case 9: U1 has twice the density of U2 (equal areas): 2/3 and 1/3 of the mass."""
    u1 = Region.rectangle(-200, 0, 0, 200)
    u2 = Region.rectangle(100, 300, 0, 200)
    d = ImpactDistribution([Uniform(u1, level=2.0), Uniform(u2, level=1.0)],
                           purpose="distribution")
    assert d.fraction_in(u1) == pytest.approx(2 / 3, abs=0.01)
    assert d.fraction_in(u2) == pytest.approx(1 / 3, abs=0.01)


def test_polygon_and_exclusion():
    tri = Region([[0, 0], [400, 0], [0, 400]])
    assert tri.area_m2 == pytest.approx(80000.0)
    hole = Region.rectangle(0, 100, 0, 100)
    d = ImpactDistribution([Uniform(tri)], exclusions=[hole])
    assert d.pdf(50.0, 50.0) == 0.0
    assert d.pdf(200.0, 100.0) == pytest.approx(1 / (80000 - 10000), rel=0.02)
    assert d.pdf(350.0, 350.0) == 0.0  # outside the triangle
    assert integral(d) == pytest.approx(1.0, rel=0.02)


def test_raster_from_netcdf_and_npy(tmp_path):
    x = np.linspace(0, 1000, 11)
    y = np.linspace(0, 500, 6)
    v = np.outer(np.ones(11), np.arange(6.0))
    xr.Dataset({"cost": (("x_m", "y_m"), v)}, coords={"x_m": x, "y_m": y}).to_netcdf(
        tmp_path / "r.nc")
    np.save(tmp_path / "r.npy", v)
    a = Raster.read(tmp_path / "r.nc")
    b = Raster.read(tmp_path / "r.npy", x, y)
    np.testing.assert_array_equal(a.values, b.values)
    assert a.density(500.0, 250.0) == pytest.approx(2.5)  # bilinear between cell centres
    d = ImpactDistribution([a])
    assert integral(d) == pytest.approx(1.0, rel=0.02)
    with pytest.raises(InputError, match="raster.x_m"):
        Raster.read(tmp_path / "r.npy")


def test_scenario_builds_each_component(tmp_path):
    x = np.linspace(0, 1000, 11)
    xr.Dataset({"c": (("x_m", "y_m"), np.ones((11, 11)))},
               coords={"x_m": x, "y_m": x}).to_netcdf(tmp_path / "m.nc")
    s = parse_scenario({"planner": {"distribution": {
        "purpose": "distribution",
        "components": [{"kind": "gaussian", "mean_m": [0, 0]},
                       {"kind": "uniform", "rectangle_m": [0, 10, 0, 10], "level": 2.0},
                       {"kind": "uniform", "polygon_m": [[0, 0], [5, 0], [0, 5]]},
                       {"kind": "raster", "file": "m.nc", "weight": 0.5}],
        "exclusions": [{"rectangle_m": [-5, 5, -5, 5]}]}}})
    d = build_distribution(s, tmp_path)
    assert d.purpose == "distribution" and len(d.components) == 4
    assert d.pdf(0.0, 0.0) == 0.0
    with pytest.raises(InputError, match="exactly one of"):
        parse_scenario({"planner": {"distribution": {"exclusions": [{}]}}})
