"""The frame of :mod:`airdrop.frame`: x north, y east, h up; thesis NED (Eq. 1) has z = -h;
Eq. (19) azimuth ``atan2(w_y, w_x)`` is the direction the air moves *towards*, while
meteorological data give the direction it blows *from*."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

import airdrop as ad
from airdrop import frame


@pytest.mark.parametrize("direction_from, north, east", [
    (0.0, -10.0, 0.0),     # northerly: blows towards the south
    (90.0, 0.0, -10.0),    # easterly: towards the west
    (180.0, 10.0, 0.0),    # southerly: towards the north
    (270.0, 0.0, 10.0),    # westerly: towards the east
    (45.0, -10 / np.sqrt(2), -10 / np.sqrt(2)),
])
def test_from_speed_direction(direction_from, north, east):
    """Meteorological (speed, direction *from*) to the (w_x north, w_y east) of Eq. (18)."""
    assert_allclose(frame.from_speed_direction(10.0, direction_from), (north, east), atol=1e-12)


def test_from_meteo_uv():
    """Eq. (18) components from meteorological u (eastward) and v (northward): (u, v) = (3, 4)
    is w_north = 4, w_east = 3."""
    wn, we = frame.from_meteo_uv([3.0, -1.0], [4.0, 2.0])
    assert_allclose(wn, [4.0, 2.0])
    assert_allclose(we, [3.0, -1.0])


def test_eq19_azimuth_is_towards():
    """Eq. (19) atan2(w_east, w_north) of a wind from d degrees is d + 180 degrees."""
    d = np.array([0.0, 30.0, 135.0, 200.0, 300.0])
    az = frame.wind_direction(*frame.from_speed_direction(7.0, d))
    assert_allclose(np.mod(np.rad2deg(az), 360.0), np.mod(d + 180.0, 360.0), atol=1e-9)


def test_ned_round_trip():
    """Eq. (1) NED: down = -h, north and east unchanged."""
    x, y, h = frame.ned_to_local([1.0, 2.0], [3.0, 4.0], [-500.0, 10.0])
    assert_allclose(h, [500.0, -10.0])
    assert_allclose((x, y), ([1.0, 2.0], [3.0, 4.0]))
    assert_allclose(frame.local_to_ned(x, y, h), ([1.0, 2.0], [3.0, 4.0], [-500.0, 10.0]))


def test_a_northerly_wind_carries_the_drop_south(col):
    """End to end (Eq. 3, 12): a 10 m/s wind *from* the north (0 deg) moves the package
    towards -x (south), with no east drift."""
    wn, we = frame.from_speed_direction(10.0, 0.0)
    res = ad.simulate(ad.Release(0.0, 0.0, 2000.0), ad.FixedAltitude(625.0),
                      ad.ConstantWind((float(wn), float(we), 0.0)))
    assert col(res, "impact_x_m")[0] < -1000.0
    assert abs(col(res, "impact_y_m")[0]) < 1e-6
