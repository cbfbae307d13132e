"""Invariances of the equations of motion (Eq. 11-12) checked on random inputs (hypothesis).

* Eq. (11) depends on position only through the wind and the density (altitude): in a uniform
  wind, moving the release horizontally moves the trajectory rigidly; in a wind stick (wind a
  function of altitude only) the impact offset from the release does not depend on x, y.
* A package released at rest relative to a constant wind has ``V_rel`` vertical for the whole
  descent, so its horizontal drift is exactly the wind times the fall time (zero wind: it lands
  below the release point).
* Eq. (31) ``sqrt(2 m g / (rho C_d S))`` grows with altitude because Eq. (21) density falls.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import airdrop as ad

SETTINGS = settings(max_examples=20, deadline=None)
#: Horizontal positions add increments that do not depend on x, y, so only float rounding of
#: |x| <= 2e4 m (ulp ~4e-12 m over ~2,000 steps) separates the two sides: 1e-7 m is ample.
ATOL_M = 1e-7

coord = st.floats(-2e4, 2e4, allow_nan=False)
horizontal_wind = st.floats(-20.0, 20.0, allow_nan=False)
release_altitude = st.floats(800.0, 5000.0)


def _fly(x, y, h, wind, params=None):
    res = ad.simulate(ad.Release(x, y, h), ad.FixedAltitude(600.0), wind, parameters=params)
    imp = res.impacts
    return np.array([imp["impact_x_m"].values[0], imp["impact_y_m"].values[0]]), \
        float(imp["impact_time_s"].values[0])


@SETTINGS
@given(x=coord, y=coord, h=release_altitude)
def test_zero_wind_lands_below_the_release(x, y, h):
    """Eq. (12) with w = 0 and a release at rest: x, y accelerations vanish identically, so the
    impact is the release point (to float rounding)."""
    xy, _ = _fly(x, y, h, ad.ConstantWind())
    np.testing.assert_allclose(xy, [x, y], rtol=0, atol=ATOL_M)


@SETTINGS
@given(x=coord, y=coord, dx=coord, dy=coord, h=release_altitude, wn=horizontal_wind,
       we=horizontal_wind, wu=st.floats(-2.0, 2.0))
def test_constant_wind_translates_the_trajectory(x, y, dx, dy, h, wn, we, wu):
    """Shifting the release by (dx, dy) shifts the impact by (dx, dy); and the drift is the
    horizontal wind times the fall time (the fall time does not depend on the shift)."""
    wind = ad.ConstantWind((wn, we, wu))
    a, ta = _fly(x, y, h, wind)
    b, tb = _fly(x + dx, y + dy, h, wind)
    np.testing.assert_allclose(b - a, [dx, dy], rtol=0, atol=ATOL_M)
    assert ta == tb
    # Drift = w * t to rounding; 1e-9 relative covers the ~1e-12 per-step rounding of 2,000 steps.
    np.testing.assert_allclose(a - [x, y], [wn * ta, we * ta], rtol=1e-9, atol=ATOL_M)


# Levels to 6 km, above the highest release: the updraft at the top lifts a package released
# at rest relative to the air for its first instants.
_PROFILE = ad.WindProfile(np.linspace(0.0, 6000.0, 11),
                          12.0 * np.sin(np.linspace(0.0, 3.0, 11)),
                          -6.0 + np.linspace(0.0, 9.0, 11) ** 1.5 / 3.0,
                          0.3 * np.cos(np.linspace(0.0, 5.0, 11)))


@SETTINGS
@given(x=coord, y=coord, h=release_altitude,
       scale=st.floats(0.8, 1.2), offset=st.floats(-0.5, 0.5), cd=st.floats(0.9, 1.2))
def test_wind_stick_offset_is_independent_of_release_xy(x, y, h, scale, offset, cd):
    """Wind stick + any Eq. (22)-(26) parameters: impact - release is the same from (x, y) as
    from (0, 0)."""
    p = ad.Parameters(np.array([cd]), np.array([scale]), np.array([offset]))
    here, t_here = _fly(x, y, h, _PROFILE, p)
    origin, t_origin = _fly(0.0, 0.0, h, _PROFILE, p)
    np.testing.assert_allclose(here - [x, y], origin, rtol=0, atol=ATOL_M)
    assert t_here == t_origin


@SETTINGS
@given(h1=st.floats(0.0, 10000.0), dh=st.floats(1.0, 5000.0),
       mass=st.floats(100.0, 5000.0), cd=st.floats(0.3, 2.0), radius=st.floats(1.0, 15.0))
def test_eq31_grows_with_altitude(h1, dh, mass, cd, radius):
    """Eq. (31) with Eq. (21): strictly faster higher up, for any canopy and mass."""
    canopy = ad.Canopy(cd, radius)
    v1, v2 = ad.steady_descent_rate(canopy, mass, [h1, min(h1 + dh, 10500.0)])
    assert v2 > v1


@settings(max_examples=15, deadline=None)
@given(mass=st.floats(500.0, 2000.0), cd=st.floats(0.8, 1.3))
def test_simulated_main_descent_rate_grows_with_altitude(vehicle, history, mass, cd):
    """Simulator, main canopy under Eq. (21), deployed at release (released at the drogue's rate
    so the Eq. 14 opening is ordinary): once settled (20 s after inflation, > 20 time constants),
    the descent speed falls step by step as the package sinks into denser air."""
    veh = ad.Vehicle(mass_kg=mass, main=ad.Canopy(cd, vehicle.main.radius_m))
    v_dr = float(ad.steady_descent_rate(veh.drogue, mass, 3000.0))
    res = ad.simulate(ad.Release(0.0, 0.0, 3000.0, velocity_ms=(0.0, 0.0, -v_dr)),
                      ad.FixedAltitude(3000.0), ad.ConstantWind(), veh, record_history=True)
    rows = history(res)
    settled = rows["time_s"] > res.impacts["opening_time_s"].values[0] + 20.0
    speed = -rows["vh_ms"][settled][:-1]  # the last row is the interpolated ground impact
    assert speed.size > 200
    assert np.all(np.diff(speed) < 0.0)
    h = rows["altitude_m"][settled][:-1]
    # ... and it is the Eq. (31) rate at the local altitude to 0.1 % (lag ~0.03 %).
    assert speed == pytest.approx(ad.steady_descent_rate(veh.main, mass, h), rel=1e-3)
