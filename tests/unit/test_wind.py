"""Wind models of Chapter 2 (constant, wind stick, 3D field, Eq. 18) and the Eq. (22)-(25)
perturbation.

Interpolation is linear along each varying axis, so references are ``np.interp`` and
``scipy.interpolate.RegularGridInterpolator(method="linear")`` on the same node values; the
kernel computes the same convex combination in a different order, so 1e-12 relative (plus 1e-12
absolute near zero) is the float-rounding bound.
"""

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.interpolate import RegularGridInterpolator

import airdrop as ad

TOL = dict(rtol=1e-12, atol=1e-12)
RNG_SEED = 20240601


def test_constant_wind_everywhere():
    """Eq. (18) for the constant-wind model: the same vector at any point, exactly."""
    rng = np.random.default_rng(RNG_SEED)
    w = ad.ConstantWind((3.0, -4.0, 0.5))
    pts = rng.uniform([-1e5, -1e5, 0.0], [1e5, 1e5, 2e4], size=(50, 3))
    assert_allclose(w.velocity(*pts.T), np.tile([3.0, -4.0, 0.5], (50, 1)), rtol=0, atol=0)


@pytest.mark.parametrize("levels", [np.linspace(100.0, 4100.0, 9),
                                    np.array([50.0, 60.0, 300.0, 1000.0, 1100.0, 4100.0])],
                         ids=["uniform", "non-uniform"])
def test_profile_is_linear_in_altitude(levels):
    """Wind stick: np.interp per component inside; the lowest level's wind below it (always);
    outside above in "error" mode, the top level's wind in "clamp" mode."""
    rng = np.random.default_rng(RNG_SEED)
    comps = rng.normal(0.0, 8.0, size=(3, levels.size))
    prof = ad.WindProfile(levels, *comps)
    clamp = ad.WindProfile(levels, *comps, out_of_bounds="clamp")
    h = np.concatenate([rng.uniform(0.0, 4100.0, 200), levels, [0.0]])
    x, y = rng.uniform(-5e4, 5e4, (2, h.size))  # horizontal position is irrelevant
    ref = np.column_stack([np.interp(h, levels, c) for c in comps])
    assert_allclose(prof.velocity(x, y, h), ref, **TOL)
    above = np.array([4100.5, 6000.0])
    with pytest.raises(ad.InputError):
        prof.velocity(0.0, 0.0, above)
    assert_allclose(clamp.velocity(np.zeros(2), np.zeros(2), above),
                    np.tile(comps[:, -1], (2, 1)), **TOL)


def _grid(nonuniform):
    x = np.array([-1000.0, -700.0, 0.0, 150.0, 1200.0, 3000.0]) if nonuniform \
        else np.linspace(-1000.0, 3000.0, 6)
    y = np.array([-2000.0, -1900.0, -500.0, 400.0, 2000.0]) if nonuniform \
        else np.linspace(-2000.0, 2000.0, 5)
    h = np.array([0.0, 20.0, 400.0, 1000.0, 2500.0, 2600.0, 5000.0]) if nonuniform \
        else np.linspace(0.0, 5000.0, 7)
    rng = np.random.default_rng(RNG_SEED)
    values = rng.normal(0.0, 6.0, size=(x.size, y.size, h.size, 3))
    return (x, y, h), values


@pytest.mark.parametrize("nonuniform", [False, True], ids=["uniform", "non-uniform"])
def test_grid_is_trilinear(nonuniform):
    """3D grid wind against RegularGridInterpolator at random points and at the nodes; the
    kernel's uniform-axis shortcut and its searchsorted path are both exercised."""
    axes, values = _grid(nonuniform)
    wind = ad.GridWind(*axes, values[..., 0], values[..., 1], values[..., 2])
    assert list(wind.kernel_grid()[4]) == [not nonuniform] * 3
    rgi = RegularGridInterpolator(axes, values, method="linear")
    rng = np.random.default_rng(RNG_SEED + 1)
    lo, hi = [a[0] for a in axes], [a[-1] for a in axes]
    pts = rng.uniform(lo, hi, size=(300, 3))
    assert_allclose(wind.velocity(*pts.T), rgi(pts), **TOL)
    nodes = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    assert_allclose(wind.velocity(*nodes.T), values.reshape(-1, 3), **TOL)


@pytest.mark.parametrize("nonuniform", [False, True], ids=["uniform", "non-uniform"])
def test_grid_outside(nonuniform):
    """Outside the grid: "error" raises, "clamp" takes the nearest edge value (RGI at the point
    clipped to the box); below the lowest level the lowest level is held even in "error"."""
    axes, values = _grid(nonuniform)
    err = ad.GridWind(*axes, *np.moveaxis(values, -1, 0))
    clamp = ad.GridWind(*axes, *np.moveaxis(values, -1, 0), out_of_bounds="clamp")
    rgi = RegularGridInterpolator(axes, values, method="linear")
    lo, hi = np.array([a[0] for a in axes]), np.array([a[-1] for a in axes])
    rng = np.random.default_rng(RNG_SEED + 2)
    pts = rng.uniform(lo - 2000.0, hi + 2000.0, size=(300, 3))
    assert_allclose(clamp.velocity(*pts.T), rgi(np.clip(pts, lo, hi)), **TOL)
    for p in ([hi[0] + 1.0, 0.0, 100.0], [0.0, lo[1] - 1.0, 100.0], [0.0, 0.0, hi[2] + 1.0]):
        with pytest.raises(ad.InputError):
            err.velocity(*p)
    below = np.array([[500.0, 100.0, -30.0]])
    assert_allclose(err.velocity(*below.T), rgi(np.clip(below, lo, hi)), **TOL)


def test_read_csv_speed_direction_and_sorting(tmp_path):
    """Wind-stick CSV: comment lines skipped, rows sorted by altitude, meteorological speed and
    direction (blowing *from*, clockwise from north) converted to components."""
    path = tmp_path / "stick.csv"
    path.write_text("# a dropsonde\naltitude_m,speed_ms,direction_deg\n"
                    "1000,10,90\n0,4,0\n# mid comment\n500,2,225\n")
    prof = ad.WindProfile.read_csv(path)
    assert_allclose(prof.altitude_m, [0.0, 500.0, 1000.0])
    s = np.sqrt(2.0)
    expected = [[-4.0, 0.0, 0.0], [s, s, 0.0], [0.0, -10.0, 0.0]]
    assert_allclose(prof.velocity(np.zeros(3), np.zeros(3), prof.altitude_m), expected, atol=1e-12)


def test_grid_dataset_round_trip():
    """A 3D field (Eq. 18 on a WRF-like grid) survives to_dataset / from_dataset bit for bit."""
    axes, values = _grid(True)
    wind = ad.GridWind(*axes, *np.moveaxis(values, -1, 0))
    back = ad.GridWind.from_dataset(wind.to_dataset())
    assert_allclose(back.velocity_ms, wind.velocity_ms, rtol=0, atol=0)
    for a, b in zip((back.x_m, back.y_m, back.altitude_m), axes):
        assert_allclose(a, b, rtol=0, atol=0)


# -- Eq. (22)-(25): scale the magnitude, rotate the direction clockwise from north -------------
def _rotate(w, scale, offset):
    c, s = np.cos(offset), np.sin(offset)
    return scale * (c * w[0] - s * w[1]), scale * (s * w[0] + c * w[1])


def _impact(col, release, wind, params=None):
    res = ad.simulate(release, ad.FixedAltitude(625.0), wind, parameters=params)
    return np.array([col(res, "impact_x_m")[0], col(res, "impact_y_m")[0],
                     col(res, "impact_time_s")[0]])


@pytest.mark.parametrize("scale, offset", [(1.0, np.pi / 2), (1.15, 0.3), (0.9, -0.2)])
def test_perturbed_constant_wind_equals_rotated_wind(col, scale, offset):
    """Eq. (22)-(25): a drop in ConstantWind(w) with magnitude factor `scale` and direction
    offset `offset` lands where an unperturbed drop in the rotated, scaled wind lands (1e-9 m:
    rounding of the rotation, applied at every step vs once)."""
    w = (9.0, 4.0, 0.0)
    rel = ad.Release(0.0, 0.0, 3000.0)
    p = ad.Parameters(np.array([1.0487]), np.array([scale]), np.array([offset]))
    perturbed = _impact(col, rel, ad.ConstantWind(w), p)
    built = _impact(col, rel, ad.ConstantWind((*_rotate(w, scale, offset), 0.0)))
    assert_allclose(perturbed, built, rtol=0, atol=1e-9)


def test_direction_offset_is_clockwise_from_north(col):
    """Thesis azimuth (Eq. 19) is measured from north towards east: +90 deg turns a northward wind
    into an eastward one; a magnitude factor of 2 doubles the drift."""
    rel = ad.Release(0.0, 0.0, 3000.0)
    base = _impact(col, rel, ad.ConstantWind((10.0, 0.0, 0.0)))
    turned = _impact(col, rel, ad.ConstantWind((10.0, 0.0, 0.0)),
                     ad.Parameters(np.array([1.0487]), np.array([2.0]), np.array([np.pi / 2])))
    assert base[0] > 1000.0 and abs(base[1]) < 1e-9
    assert turned[1] == pytest.approx(2.0 * base[0], rel=1e-12)
    assert abs(turned[0]) < 1e-9 * base[0]


def test_perturbation_leaves_vertical_wind_alone(col):
    """uncertainty.py: "the wind perturbation scales and rotates the horizontal wind; the vertical
    wind is left as it is"."""
    rel = ad.Release(0.0, 0.0, 3000.0)
    updraft = ad.ConstantWind((0.0, 0.0, 1.5))
    p = ad.Parameters(np.array([1.0487]), np.array([1.5]), np.array([0.7]))
    assert_allclose(_impact(col, rel, updraft, p), _impact(col, rel, updraft), rtol=0, atol=0)


def test_perturbed_profile_equals_rotated_profile(col):
    """Same as for a constant wind, for a wind stick (the perturbation is uniform over the field,
    Eq. 22-23); 1e-9 m for rounding."""
    h = np.linspace(0.0, 3500.0, 8)
    north, east = 5.0 + 0.002 * h, 3.0 * np.sin(h / 700.0)
    scale, offset = 1.1, -0.4
    p = ad.Parameters(np.array([1.0487]), np.array([scale]), np.array([offset]))
    rel = ad.Release(0.0, 0.0, 3000.0)
    perturbed = _impact(col, rel, ad.WindProfile(h, north, east), p)
    built = _impact(col, rel, ad.WindProfile(h, *_rotate((north, east), scale, offset)))
    assert_allclose(perturbed, built, rtol=0, atol=1e-9)
