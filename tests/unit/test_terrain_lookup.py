"""The kernels' bilinear terrain look-up (airdrop.core.terrain) against scipy's interpolator."""

import numpy as np
from scipy.interpolate import RegularGridInterpolator

from airdrop.core.terrain import TerrainTable, flat_table, height_and_slope, heights, kernel_tuple


def _table():
    rng = np.random.default_rng(19)
    return TerrainTable(-300.0, 150.0, 60.0, 40.0, rng.uniform(-50.0, 250.0, (9, 13)))


def test_heights_match_scipy_bilinear():
    t = _table()
    xs = t.x0_m + t.dx_m * np.arange(9)
    ys = t.y0_m + t.dy_m * np.arange(13)
    ref = RegularGridInterpolator((xs, ys), t.height_m, method="linear", bounds_error=False,
                                  fill_value=None)
    rng = np.random.default_rng(1)
    x = rng.uniform(xs[0], xs[-1], 500)
    y = rng.uniform(ys[0], ys[-1], 500)
    x[:3], y[:3] = xs[[0, -1, 4]], ys[[0, -1, 7]]          # the corners and a node
    h, gx, gy, ok = heights(kernel_tuple(t), x, y)
    np.testing.assert_allclose(h, ref(np.column_stack([x, y])), atol=1e-9)
    assert ok.all()
    # the slope is the surface's derivative inside a cell (central differences, 1e-3 m)
    e = 1e-3
    inner = (np.abs((x - xs[0]) / t.dx_m % 1 - 0.5) < 0.45) & \
        (np.abs((y - ys[0]) / t.dy_m % 1 - 0.5) < 0.45)
    fd_x = (ref(np.column_stack([x + e, y])) - ref(np.column_stack([x - e, y]))) / (2 * e)
    fd_y = (ref(np.column_stack([x, y + e])) - ref(np.column_stack([x, y - e]))) / (2 * e)
    np.testing.assert_allclose(gx[inner], fd_x[inner], atol=1e-6)
    np.testing.assert_allclose(gy[inner], fd_y[inner], atol=1e-6)


def test_outside_the_grid_is_the_edge_and_says_so():
    t = _table()
    tt = kernel_tuple(t)
    h, gx, gy, ok = height_and_slope(tt, t.x0_m - 500.0, t.y0_m)
    assert not ok and h == t.height_m[0, 0] and gx == 0.0
    _, _, _, ok = height_and_slope(tt, np.nan, t.y0_m)
    assert not ok
    h, _, _, ok = height_and_slope(tt, t.x0_m + 8 * t.dx_m, t.y0_m + 12 * t.dy_m)
    assert ok and h == t.height_m[-1, -1]


def test_flat_table_is_flat_everywhere():
    tt = kernel_tuple(flat_table(12.5))
    for x, y in [(0.0, 0.0), (1e6, -1e6), (-3.0, 7.0)]:
        assert height_and_slope(tt, x, y) == (12.5, 0.0, 0.0, True)
