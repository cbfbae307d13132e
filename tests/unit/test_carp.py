"""Line of control and CARP (airdrop.planner.release_point).

References: thesis Chapter 3 ("Transition Altitude Optimization": the line of control is fixed by
the wind at release; z_inf ~ 130 m), Fig. 5.7 (wind stick: the line only translates with the
release point), Fig. 5.14 (3D wind), Appendix B Table B1 (window 240 m .. 1,000 m).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

import airdrop as ad
from airdrop.distributions import Gaussian, ImpactDistribution, Region, Uniform
from airdrop.planner import CARP, LineOfControl, carp, line_of_control, peak_of

RELEASE_ALT = 4000.0
WIND = np.array([3.0, 6.0, 0.0])  # north and east, so the line is not along an axis


@pytest.fixture(scope="module")
def z_inf():
    return ad.inflation_distance()


@pytest.fixture(scope="module")
def constant_loc(z_inf):
    return line_of_control((100.0, -50.0), RELEASE_ALT, ad.ConstantWind(WIND), z_inf_m=z_inf)


@pytest.fixture(scope="module")
def grid_wind():
    """A smooth 3D field (after airdrop.benchmarks._grid_wind) tall enough for a 4 km release."""
    x = np.linspace(-8000.0, 8000.0, 49)
    y = np.linspace(-8000.0, 8000.0, 49)
    h = np.linspace(0.0, 4500.0, 46)
    X, Y, H = np.meshgrid(x, y, h, indexing="ij")
    north = 2.0 * np.sin(X / 3000.0) + 0.002 * H
    east = 7.0 + 1.5 * np.cos(Y / 2500.0) - 0.001 * H
    up = 0.2 * np.sin((X + Y) / 2000.0)
    return ad.GridWind(x, y, h, north, east, up)


@pytest.fixture(scope="module")
def gaussian():
    return ImpactDistribution([Gaussian((0.0, 1300.0), ((1e5, 0.0), (0.0, 1e5)))])


# -- line of control in a constant wind ----------------------------------------------------------

def test_line_shape_and_metadata(constant_loc, z_inf):
    loc = constant_loc
    assert isinstance(loc, LineOfControl)
    assert loc.impact_xy_m.shape == (41, 2)
    np.testing.assert_allclose(loc.transition_altitude_m[[0, -1]], [240.0, 1000.0])
    np.testing.assert_allclose(loc.deployment_altitude_m, loc.transition_altitude_m + z_inf)
    assert loc.z_inf_m == z_inf and loc.release_altitude_m == RELEASE_ALT
    assert loc.warnings == ()
    with pytest.raises(ValueError):
        loc.impact_xy_m[0, 0] = 0.0  # results are read-only


def test_constant_wind_line_is_straight_and_parallel_to_the_wind(constant_loc):
    # Released at rest relative to the air, the package never moves horizontally relative to a
    # uniform wind, so every impact lies on the ray from the release point along the wind.
    loc = constant_loc
    u = WIND[:2] / np.linalg.norm(WIND[:2])
    rel = loc.impact_xy_m - loc.release_xy_m
    cross = rel[:, 0] * u[1] - rel[:, 1] * u[0]
    assert np.abs(cross).max() < 1.0
    # and, independently of the wind direction, the samples are collinear (SVD line fit)
    c = loc.impact_xy_m - loc.impact_xy_m.mean(axis=0)
    assert np.linalg.svd(c, compute_uv=False)[1] / np.sqrt(len(c)) < 1.0


def test_higher_transition_drifts_further_downwind(constant_loc):
    # Higher z_t = longer under the slow main (~7 m/s against ~45 m/s under the drogue) = more
    # time in the wind: the downwind distance grows monotonically with z_t.
    loc = constant_loc
    u = WIND[:2] / np.linalg.norm(WIND[:2])
    downwind = (loc.impact_xy_m - loc.release_xy_m) @ u
    assert np.all(np.diff(downwind) > 0)
    assert downwind[-1] - downwind[0] > 400.0  # several hundred metres of control (Fig. 5.7)


def test_line_ends_against_independent_estimates(constant_loc, z_inf):
    loc = constant_loc
    wind = ad.ConstantWind(WIND)
    veh = ad.Vehicle()
    atm = ad.ThesisAtmosphere()

    def v_ss(canopy):
        return lambda h: float(ad.steady_descent_rate(canopy, veh.mass_kg, h, atm))

    for end in (0, -1):
        z_t = float(loc.transition_altitude_m[end])
        # (1) a separate single-drop simulation with the package's FixedAltitude policy
        r = ad.simulate(ad.Release(*loc.release_xy_m, RELEASE_ALT), ad.FixedAltitude(z_t + z_inf),
                        wind)
        np.testing.assert_allclose(loc.impact_xy_m[end], r.impact_xy[0], atol=1e-9)
        # (2) drift = wind x fall time, exact for a release at rest relative to a uniform wind
        t_fall = float(r.impacts.impact_time_s.values[0])
        np.testing.assert_allclose(loc.impact_xy_m[end] - loc.release_xy_m, WIND[:2] * t_fall,
                                   atol=1e-6)
        # (3) quasi-steady fall time from Eq. (31), integrated with scipy (no simulator): the
        # drogue above the deployment altitude, then the main below z_t (lower bound) or below
        # z_t + z_inf (upper bound); the inflation transient lies between the two.
        t_drogue = quad(lambda h: 1.0 / v_ss(veh.drogue)(h), z_t + z_inf, RELEASE_ALT)[0]
        t_lo = t_drogue + quad(lambda h: 1.0 / v_ss(veh.main)(h), 0.0, z_t)[0]
        t_hi = t_drogue + quad(lambda h: 1.0 / v_ss(veh.main)(h), 0.0, z_t + z_inf)[0]
        drift = np.linalg.norm(loc.impact_xy_m[end] - loc.release_xy_m)
        speed = np.linalg.norm(WIND[:2])
        assert speed * t_lo < drift < speed * t_hi, (z_t, drift / speed, t_lo, t_hi)


# -- translation in a horizontally uniform (profile) wind ----------------------------------------

def test_profile_line_translates_with_the_release(z_inf):
    h = np.array([0.0, 500.0, 1000.0, 2000.0, 3000.0, 4500.0])
    wind = ad.WindProfile(h, [1.0, 3.0, -2.0, 0.5, 6.0, 8.0], [4.0, 7.0, 9.0, 12.0, 10.0, 5.0],
                          [0.0, 0.1, -0.2, 0.0, 0.3, 0.0])
    v0 = (60.0, 30.0, 0.0)  # aircraft velocity at release
    a = line_of_control((0.0, 0.0), RELEASE_ALT, wind, z_inf_m=z_inf, release_velocity_ms=v0)
    shift = np.array([1234.5, -987.25])
    b = line_of_control(shift, RELEASE_ALT, wind, z_inf_m=z_inf, release_velocity_ms=v0)
    np.testing.assert_allclose(b.impact_xy_m - shift, a.impact_xy_m, rtol=0, atol=1e-6)
    # the sheared profile bends the line: it is not straight, so the check is not trivial
    c = a.impact_xy_m - a.impact_xy_m.mean(axis=0)
    assert np.linalg.svd(c, compute_uv=False)[1] / np.sqrt(len(c)) > 1.0


def test_grid_wind_line_does_not_just_translate(grid_wind, z_inf):
    a = line_of_control((-500.0, -200.0), RELEASE_ALT, grid_wind, z_inf_m=z_inf, count=5)
    b = line_of_control((1500.0, 1800.0), RELEASE_ALT, grid_wind, z_inf_m=z_inf, count=5)
    moved = (b.impact_xy_m - b.release_xy_m) - (a.impact_xy_m - a.release_xy_m)
    assert np.abs(moved).max() > 10.0


# -- queries on a line -------------------------------------------------------------------------

def test_impact_at_and_nearest_invert_each_other(constant_loc):
    loc = constant_loc
    for z in (240.0, 437.3, 620.0, 1000.0):
        p = loc.impact_at(z)
        z_back, d = loc.nearest(p)
        assert abs(z_back - z) < 1e-6 and d < 1e-6
    np.testing.assert_allclose(loc.impact_at(loc.transition_altitude_m), loc.impact_xy_m)
    # a point 50 m off the line, abeam the middle, is 50 m away at the middle's z_t
    u = WIND[:2] / np.linalg.norm(WIND[:2])
    off = loc.impact_at(620.0) + 50.0 * np.array([-u[1], u[0]])
    z, d = loc.nearest(off)
    assert abs(z - 620.0) < 1e-6 and abs(d - 50.0) < 1e-6
    # beyond the end: the end point
    z, d = loc.nearest(loc.impact_xy_m[-1] + 100.0 * u)
    assert z == 1000.0 and abs(d - 100.0) < 1e-6
    zs, ds = loc.nearest(np.vstack([off, off]))
    assert zs.shape == ds.shape == (2,)
    ds_ = loc.to_dataset()
    assert ds_.sizes["transition_altitude_m"] == 41
    with pytest.raises(ad.InputError, match="transition_altitude_m"):
        loc.impact_at(1200.0)


# -- peak of the desired distribution --------------------------------------------------------------

def test_peak_of_finds_the_higher_component():
    # The wide component carries more mass, the narrow one the higher density value:
    # peaks 1 / (2 pi 2e5) = 8.0e-7 and 0.7 / (2 pi 5e4) = 2.2e-6 m-2; they are 1.6 km apart,
    # so the other component shifts the maximum by far less than a metre.
    d = ImpactDistribution([Gaussian((-800.0, 200.0), ((2e5, 0.0), (0.0, 2e5))),
                            Gaussian((600.0, -400.0), ((5e4, 1e4), (1e4, 5e4)))],
                           weights=[1.0, 0.7])
    p = peak_of(d)
    assert np.hypot(p[0] - 600.0, p[1] + 400.0) < 2.0
    assert peak_of(d) == p  # deterministic


def test_peak_of_plateau_and_exclusion():
    # Case 9 style: U1 has twice the density of U2 -> the middle of U1
    u1 = Uniform(Region.rectangle(-400.0, 0.0, 0.0, 600.0), level=2.0)
    u2 = Uniform(Region.rectangle(200.0, 500.0, 0.0, 300.0), level=1.0)
    x, y = peak_of(ImpactDistribution([u1, u2]))
    assert abs(x + 200.0) < 5.0 and abs(y - 300.0) < 5.0
    # an exclusion over the Gaussian's mean pushes the peak to the nearest edge of the region
    box = Region.rectangle(-100.0, 100.0, -100.0, 300.0)
    d = ImpactDistribution([Gaussian((0.0, 0.0))], exclusions=[box])
    x, y = peak_of(d)
    assert d.pdf(x, y) > 0 and not box.contains(np.array([x]), np.array([y]))[0]
    assert abs(x) < 5.0 and abs(y + 100.0) < 5.0


# -- the CARP -------------------------------------------------------------------------------------

def _independent_impact(c: CARP, wind):
    r = ad.simulate(ad.Release(c.release_xy_m[0], c.release_xy_m[1], c.release_altitude_m),
                    ad.FixedAltitude(c.aim_transition_m + c.line_of_control.z_inf_m), wind)
    return r.impact_xy[0]


def test_carp_constant_wind_is_exact_after_one_step(gaussian, z_inf):
    wind = ad.ConstantWind(WIND)
    c = carp(gaussian, wind, RELEASE_ALT, z_inf_m=z_inf)
    assert c.converged and c.iterations == 1 and c.miss_m < 1e-6 and c.warnings == ()
    assert c.aim_transition_m == 620.0  # middle of the Table B1 window
    np.testing.assert_allclose(c.target_xy_m, [0.0, 1300.0], atol=0.01)
    assert np.linalg.norm(_independent_impact(c, wind) - c.target_xy_m) < 1.0
    z, d = c.line_of_control.nearest(c.target_xy_m)
    assert abs(z - 620.0) < 1e-6 and d < 1e-6
    # the release lies upwind of the target
    assert (c.target_xy_m - c.release_xy_m) @ WIND[:2] > 0


def test_carp_3d_grid_converges(gaussian, grid_wind, z_inf):
    c = carp(gaussian, grid_wind, RELEASE_ALT, z_inf_m=z_inf, tol_m=1.0)
    assert c.converged and c.miss_m <= 1.0 and 1 <= c.iterations <= 20
    assert np.linalg.norm(_independent_impact(c, grid_wind) - c.target_xy_m) <= 1.0
    np.testing.assert_allclose(c.line_of_control.release_xy_m, c.release_xy_m)


def test_carp_point_target_and_off_sample_aim(grid_wind, z_inf):
    c = carp((300.0, 900.0), grid_wind, RELEASE_ALT, z_inf_m=z_inf, aim_transition_m=400.0,
             tol_m=0.5)
    assert c.converged and c.aim_transition_m == 400.0
    assert np.linalg.norm(_independent_impact(c, grid_wind) - [300.0, 900.0]) <= 0.5


def test_carp_not_converged_is_flagged_not_raised(gaussian, grid_wind, z_inf):
    c = carp(gaussian, grid_wind, RELEASE_ALT, z_inf_m=z_inf, tol_m=1e-6, max_iterations=1)
    assert not c.converged and c.miss_m > 1e-6 and c.iterations == 1
    assert any("tol_m" in w for w in c.warnings)


# -- bad input ----------------------------------------------------------------------------------

W0 = ad.ConstantWind([0.0, 5.0, 0.0])


@pytest.mark.parametrize("call, field", [
    (lambda: line_of_control((0, 0), RELEASE_ALT, W0, z_min_m=800.0, z_max_m=800.0, z_inf_m=130.0),
     "z_min_m"),
    (lambda: line_of_control((0, 0), RELEASE_ALT, W0, z_min_m=900.0, z_max_m=300.0, z_inf_m=130.0),
     "z_min_m"),
    (lambda: line_of_control((0, 0), RELEASE_ALT, W0, count=1, z_inf_m=130.0), "count"),
    (lambda: line_of_control((0, 0), RELEASE_ALT, W0, count=2.5, z_inf_m=130.0), "count"),
    (lambda: line_of_control((0, 0), -100.0, W0, z_inf_m=130.0), "release_altitude_m"),
    (lambda: line_of_control((0, 0), 1100.0, W0, z_inf_m=130.0), "release_altitude_m"),
    (lambda: line_of_control((0, 0, 0), RELEASE_ALT, W0, z_inf_m=130.0), "release_xy_m"),
    (lambda: line_of_control((0, 0), RELEASE_ALT, W0, z_inf_m=-5.0), "z_inf_m"),
    (lambda: line_of_control((0, 0), RELEASE_ALT, [0, 5, 0], z_inf_m=130.0), "wind"),
    (lambda: carp((0, 0), W0, RELEASE_ALT, z_inf_m=130.0, aim_transition_m=1200.0),
     "aim_transition_m"),
    (lambda: carp((0, 0), W0, RELEASE_ALT, z_inf_m=130.0, aim_transition_m=100.0),
     "aim_transition_m"),
    (lambda: carp((0, 0), W0, -1.0, z_inf_m=130.0), "release_altitude_m"),
    (lambda: carp((0, 0), W0, RELEASE_ALT, z_inf_m=130.0, tol_m=0.0), "tol_m"),
    (lambda: carp((0, 0), W0, RELEASE_ALT, z_inf_m=130.0, max_iterations=0), "max_iterations"),
    (lambda: carp((0, float("nan")), W0, RELEASE_ALT, z_inf_m=130.0), "target"),
    (lambda: peak_of((0, 0)), "distribution"),
])
def test_bad_input_names_the_field(call, field):
    with pytest.raises(ad.InputError, match=field) as info:
        call()
    assert info.value.field.startswith(field)
    assert "\n" not in str(info.value)
