"""Published numbers of the thesis that the Chapter 2 framework must reproduce."""

import pytest

import airdrop


def test_sea_level_descent_rates_appendix_b():
    """Issue text / Eq. (31) with Appendix B: drogue ~41 m/s, main ~7.3 m/s at sea level."""
    v = airdrop.Vehicle()
    assert airdrop.steady_descent_rate(v.drogue, v.mass_kg, 0.0) == pytest.approx(41.0, abs=0.1)
    assert airdrop.steady_descent_rate(v.main, v.mass_kg, 0.0) == pytest.approx(7.32, abs=0.01)


def test_inflation_distance_matches_the_thesis_130_m():
    """Chapter 3: 'A value of z_inf = 130 m was determined via simulation'.

    The default porosity was chosen to reproduce it (see InflationModel); 5 m is about one
    10 Hz sensor interval of drogue descent plus the 1 % settling criterion's spread, so a change
    to the inflation or apparent-mass model that moves z_inf noticeably fails here.
    """
    assert airdrop.inflation_distance() == pytest.approx(130.0, abs=5.0)
