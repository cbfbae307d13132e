"""The onboard optimizer over terrain (issue 19): the transition floor above the local ground.

* :class:`airdrop.onboard.GroundTable` (numpy) against the simulator's numba look-up
  (:mod:`airdrop.core.terrain`): the same bilinear surface, two implementations.
* z_t* is never below ``min_height_agl_m`` above the ground under the package, for any state
  (hypothesis, NaN and positions off the table included), and says so in its status; where the
  ground is unknown the floor is above the table's highest ground.
* In :func:`airdrop.simulate` over a plateau the onboard policy deploys the main
  ``min_height_agl_m + z_inf`` above the ground below (the simulator's own measure).
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import airdrop as ad
from airdrop.core.terrain import TerrainTable, heights, kernel_tuple
from airdrop.onboard import (GroundTable, OnboardConfig, OnboardOptimizer, OnboardPolicy, Status,
                             SliceTable, WindColumn)

WIND_E = 7.0
Z_INF = 130.0


def _table():
    """Inverse-cost slices (1,000 to 240 m) of a Gaussian centred where a steady main descent in
    the 7 m/s east wind meets a target 1,300 m east: without terrain the choice is ~500-600 m."""
    alt = np.arange(1000.0, 239.0, -4.0)
    c = 1300.0 - WIND_E * alt / 7.4
    xe = np.repeat(np.linspace(-1500.0, 1500.0, 61)[None], alt.size, 0)
    ye = c[:, None] + np.linspace(-1520.0, 1480.0, 61)[None]
    xc = 0.5 * (xe[:, 1:] + xe[:, :-1])
    yc = 0.5 * (ye[:, 1:] + ye[:, :-1])
    d = np.exp(-0.5 * (xc[:, :, None] ** 2 + (yc[:, None, :] - c[:, None, None]) ** 2) / 1e5)
    return SliceTable(alt, xe, ye, d, "inverse_cost")


def _terrain(height=0.0):
    """A plateau ``height`` above the datum with a 10 % ramp to the north, 4 x 4 km."""
    xs = -2000.0 + 100.0 * np.arange(41)
    ys = -2000.0 + 100.0 * np.arange(41)
    h = height + 0.1 * np.clip(xs, 0.0, None)[:, None] + 0.0 * ys[None, :]
    return TerrainTable(xs[0], ys[0], 100.0, 100.0, h)


def test_ground_table_is_the_kernels_surface():
    rng = np.random.default_rng(7)
    t = TerrainTable(-500.0, 250.0, 60.0, 80.0, rng.uniform(0.0, 300.0, (12, 7)))
    g = GroundTable.from_table(t)
    x = rng.uniform(-700.0, 400.0, 400)
    y = rng.uniform(100.0, 900.0, 400)
    h_core, _, _, in_core = heights(kernel_tuple(t), x, y)
    h, known = g.height(x, y)
    np.testing.assert_array_equal(known, in_core)
    assert 50 < known.sum() < 400                                # both sides of the edge
    np.testing.assert_allclose(h[known], h_core[known], atol=1e-9)
    assert np.all(h[~known] == t.height_m.max())                 # unknown: the highest ground
    h, known = g.height(np.array([np.nan, np.inf]), np.array([300.0, 300.0]))
    assert not known.any() and np.all(h == t.height_m.max())


def test_ground_table_rejects_bad_input():
    with pytest.raises(ValueError, match="height_m"):
        GroundTable(0.0, 0.0, 10.0, 10.0, [[0.0, np.nan]])
    with pytest.raises(ValueError, match="dx_m"):
        GroundTable(0.0, 0.0, 0.0, 10.0, [[0.0]])
    with pytest.raises(ValueError, match="2-D"):
        GroundTable(0.0, 0.0, 10.0, 10.0, [1.0, 2.0])


def _config(**kw):
    return OnboardConfig(_table(), WindColumn.constant(0.0, WIND_E), **kw)


def test_floor_raises_the_choice_over_high_ground():
    """Over flat ground at the datum the choice stands; over a plateau 450 m high it is raised
    to 450 + 300 m (status TERRAIN_FLOOR, deploy 130 m higher still); off the table the floor is
    above the highest ground (TERRAIN_UNKNOWN)."""
    pos, vel = (0.0, 650.0, 1200.0), (0.0, WIND_E, -44.0)      # meets the peak at ~545 m
    base = OnboardOptimizer(_config()).update(10.0, pos, vel)
    assert base.ok and base.transition_altitude_m < 700.0
    low = OnboardOptimizer(_config(terrain=_terrain(0.0), min_height_agl_m=300.0))
    d = low.update(10.0, pos, vel)
    assert d.ok and d.transition_altitude_m == base.transition_altitude_m
    high = OnboardOptimizer(_config(terrain=_terrain(450.0), min_height_agl_m=300.0))
    d = high.update(10.0, pos, vel)
    assert d.status == ad.onboard.STATUS_TEXT[Status.TERRAIN_FLOOR]
    assert d.transition_altitude_m == pytest.approx(750.0)
    assert d.deploy_altitude_m == pytest.approx(880.0)
    assert not d.deploy_now
    assert high.update(10.1, (0.0, 650.0, 880.0), vel).deploy_now
    t = _terrain(450.0)
    north = TerrainTable(100.0, t.y0_m, t.dx_m, t.dy_m, t.height_m)   # starts north of x = 0
    off = OnboardOptimizer(_config(terrain=north, min_height_agl_m=300.0))
    d = off.update(10.0, pos, vel)
    assert d.status == ad.onboard.STATUS_TEXT[Status.TERRAIN_UNKNOWN]
    assert d.transition_altitude_m == pytest.approx(650.0 + 300.0)   # ramp top 650 m + 300 m


def test_default_floor_is_z_min_above_the_local_ground():
    c = _config(terrain=_terrain(100.0))
    assert c.min_height_agl_m == c.z_min_m
    assert c.terrain_ceiling_m == pytest.approx(300.0 + c.z_min_m)
    assert _config().terrain is None and _config().terrain_ceiling_m == -np.inf


FLOATS = st.one_of(st.floats(-5000.0, 5000.0), st.just(np.nan), st.just(np.inf))


@settings(max_examples=150, deadline=None)
@given(x=FLOATS, y=FLOATS, h=st.one_of(st.floats(-100.0, 6000.0), st.just(np.nan)),
       vh=st.floats(-80.0, 5.0), t=st.floats(0.0, 300.0))
def test_policy_never_commands_below_the_floor(x, y, h, vh, t):
    pol = _policy()
    state = np.array([[x, y, h, 0.0, WIND_E, vh]])
    dep = pol.transition_altitude(t, state, np.array([0]))
    g, known = pol.config.terrain.height(np.array([x]), np.array([y]))
    floor = g[0] + 300.0 if known[0] else pol.config.terrain_ceiling_m
    assert np.isfinite(dep[0]) and dep[0] >= floor + Z_INF - 1e-9
    assert not pol.warnings


_POLICY = {}


def _policy():
    if "p" not in _POLICY:
        _POLICY["p"] = OnboardPolicy(_config(terrain=_terrain(450.0), min_height_agl_m=300.0))
    p = _POLICY["p"]
    p.reset()
    return p


def test_simulated_deployment_respects_the_floor(vehicle):
    """End to end: over the 450 m plateau the simulator measures every deployment at least
    430 m (300 + z_inf) above the ground below, less one 10 Hz update's fall (4.5 m)."""
    terrain = _terrain(450.0)
    cfg = _config(terrain=terrain, min_height_agl_m=300.0)
    res = ad.simulate(ad.Release(-1000.0, [100.0, 300.0], 3000.0), OnboardPolicy(cfg),
                      ad.ConstantWind((0.0, WIND_E, 0.0)), vehicle, terrain=terrain)
    agl = res.impacts.transition_height_agl_m.values
    assert np.all(res.impacts.status.values == 1)
    assert np.all(agl > 300.0 + Z_INF - 4.6), agl
    # the drop released further east meets the peak low and is held at the floor; the other
    # chooses above it
    assert agl[1] < 300.0 + Z_INF + 2.6 and agl[0] > 300.0 + Z_INF + 50.0, agl
    np.testing.assert_allclose(res.impacts.impact_ground_height_m, 450.0)
