"""airdrop.weather's map geometry: grid-relative -> earth-relative rotation (checked on synthetic
winds against pyproj's own projection, not against our formula), the local frame, and the
structured-grid linear resampling."""

import numpy as np
import pytest
from pyproj import Geod, Proj

from airdrop.errors import InputError
from airdrop.weather import gridding
from airdrop.weather.projection import (
    cone_factor, earth_relative, earth_relative_cos_sin, rotation_angle, to_local)


def _grid_components(proj, lon, lat, u_east, v_north, d=1e-4):
    """Grid-relative (u, v) of an earth-relative wind, by moving a point along the wind on the
    ellipsoid and projecting: the direction it moves in the projection's x, y."""
    speed = np.hypot(u_east, v_north)
    az = np.degrees(np.arctan2(u_east, v_north))
    lon2, lat2, _ = Geod(a=6370000.0, b=6370000.0).fwd(lon, lat, az, np.full(np.shape(lon), 100.0))
    x1, y1 = proj(lon, lat)
    x2, y2 = proj(lon2, lat2)
    dx, dy = x2 - x1, y2 - y1
    n = np.hypot(dx, dy)
    return speed * dx / n, speed * dy / n


@pytest.mark.parametrize("truelats", [(39.338, 39.338), (30.0, 60.0), (-35.0, -35.0)])
def test_lambert_rotation_recovers_the_earth_wind(truelats):
    t1, t2 = truelats
    stand_lon = -100.0
    proj = Proj(proj="lcc", lat_1=t1, lat_2=t2, lat_0=t1, lon_0=stand_lon, R=6370000.0)
    rng = np.random.default_rng(3)
    lon = stand_lon + rng.uniform(-25, 25, 50)
    lat = np.sign(t1) * rng.uniform(20, 60, 50)
    u, v = rng.normal(0, 10, 50), rng.normal(0, 10, 50)
    ug, vg = _grid_components(proj, lon, lat, u, v)
    assert np.max(np.hypot(ug - u, vg - v)) > 0.5  # the rotation matters here
    alpha = rotation_angle(lon, 1, t1, t2, stand_lon)
    ue, vn = earth_relative(ug, vg, alpha)
    # 100 m finite steps on the sphere: the recovered wind agrees to 1e-4 of 10 m/s
    np.testing.assert_allclose(ue, u, atol=2e-3)
    np.testing.assert_allclose(vn, v, atol=2e-3)


def test_cone_angle_matches_pyproj_meridian_convergence():
    # the bundled met_em file's projection (MAP_PROJ = 1, TRUELAT1 = TRUELAT2 = 39.338)
    proj = Proj(proj="lcc", lat_1=39.338, lat_2=39.338, lat_0=39.338, lon_0=-106.807,
                R=6370000.0)
    lon = np.array([-107.305, -107.29, -107.276, -100.0, -115.0])
    lat = np.array([39.69, 39.70, 39.72, 45.0, 35.0])
    conv = proj.get_factors(lon, lat).meridian_convergence
    alpha = rotation_angle(lon, 1, 39.338, 39.338, -106.807)
    np.testing.assert_allclose(np.degrees(alpha), conv, atol=1e-6)


def test_polar_and_mercator_cones():
    assert cone_factor(3, 0.0, 0.0) == 0.0
    assert cone_factor(2, 60.0, 60.0) == 1.0
    np.testing.assert_allclose(rotation_angle([-80.0, -120.0], 3, 30.0, 30.0, -100.0), 0.0)
    proj = Proj(proj="stere", lat_0=90, lat_ts=60, lon_0=-100.0, R=6370000.0)
    lon, lat = np.array([-60.0, -150.0, 10.0]), np.array([70.0, 60.0, 80.0])
    u, v = np.array([5.0, -3.0, 0.0]), np.array([0.0, 8.0, -12.0])
    ug, vg = _grid_components(proj, lon, lat, u, v)
    ue, vn = earth_relative(ug, vg, rotation_angle(lon, 2, 60.0, 60.0, -100.0))
    np.testing.assert_allclose(ue, u, atol=2e-3)
    np.testing.assert_allclose(vn, v, atol=2e-3)


def test_cosalpha_sinalpha_convention_is_the_same_rotation():
    alpha = np.array([0.3, -0.2, 0.0])
    u, v = np.array([3.0, -4.0, 1.0]), np.array([1.0, 2.0, -5.0])
    a = earth_relative(u, v, alpha)
    b = earth_relative_cos_sin(u, v, np.cos(alpha), -np.sin(alpha))
    np.testing.assert_allclose(a, b)


def test_unknown_projection_without_cos_sin_is_an_input_error():
    with pytest.raises(InputError, match="MAP_PROJ"):
        cone_factor(6, 0.0, 0.0)


def test_local_frame_distances_and_bearings_from_the_origin():
    g = Geod(ellps="WGS84")
    origin = (22.8, -90.5)
    lon, lat, _ = g.fwd(np.full(4, origin[1]), np.full(4, origin[0]), np.array([0., 90, 225, 333]),
                        np.array([10e3, 25e3, 40e3, 5e3]))
    x, y = to_local(lat, lon, origin)
    np.testing.assert_allclose(np.hypot(x, y), [10e3, 25e3, 40e3, 5e3], rtol=1e-9)
    np.testing.assert_allclose(np.degrees(np.arctan2(y, x)) % 360, [0, 90, 225, 333],
                               atol=1e-6)
    with pytest.raises(InputError, match="origin"):
        to_local(lat, lon, (95.0, 0.0))


def test_structured_resampling_is_exact_for_linear_fields_and_nan_outside():
    rng = np.random.default_rng(0)
    j, i = np.meshgrid(np.arange(12.0), np.arange(15.0), indexing="ij")
    X = 1000 * j + 40 * np.sin(i) + rng.normal(0, 30, j.shape)  # a distorted grid
    Y = 900 * i + 0.05 * X
    f = np.column_stack([(3 + 2e-3 * X - 1e-3 * Y).ravel(), (7 - 4e-3 * Y).ravel()])
    q = np.column_stack([rng.uniform(500, 10000, 400), rng.uniform(1500, 11500, 400)])
    out = gridding._structured_linear(X, Y, f, q)
    ok = np.isfinite(out[:, 0])
    assert ok.mean() > 0.9
    np.testing.assert_allclose(out[ok, 0], 3 + 2e-3 * q[ok, 0] - 1e-3 * q[ok, 1], atol=1e-9)
    np.testing.assert_allclose(out[ok, 1], 7 - 4e-3 * q[ok, 1], atol=1e-9)
    far = gridding._structured_linear(X, Y, f, np.array([[-5000.0, 0.0], [0.0, 50000.0]]))
    assert np.isnan(far).all()
