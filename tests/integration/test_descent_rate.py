"""Steady descent rates of the simulator against the quasi-steady rate of Eq. (31).

Eq. (31): ``v = sqrt(2 m g / (rho C_d S))``.  At steady state Eq. (12) with ``dR/dt = 0`` and
``V_rel`` vertical gives exactly this speed (the apparent mass changes how fast it is reached, not
its value), so the simulated speed once settled must equal Eq. (31) at the density it flies in.

Under the altitude-varying density of Eq. (21) a descending package lags its local quasi-steady
speed (~0.4-0.7 % under the drogue, ~0.04 % under the main), so the strict comparison of both
canopies uses a uniform density equal to Eq. (21) at each test altitude.
"""

import math

import numpy as np
import pytest

import airdrop as ad

G0 = 9.80665  # standard gravity [m s-2]
ALTITUDES = (0.0, 500.0, 1000.0, 4000.0)
REL = 1e-3  # the 0.1 % requirement; measured errors are 2e-5 (drogue) and 1e-11 (main)


def eq21(h):
    """Thesis Eq. (21) as printed (NED z = -h): 1.2257 (1 - 0.00002257 h)^4.258."""
    return 1.2257 * (1.0 - 0.00002257 * np.asarray(h, float)) ** 4.258


def test_vehicle_defaults_are_table_b1(vehicle):
    """Appendix B, Table B1: m, main C_d and R, drogue C_d and R, k_a."""
    assert vehicle.mass_kg == 1048.0
    assert (vehicle.main.drag_coefficient, vehicle.main.radius_m) == (1.0487, 9.75)
    assert (vehicle.drogue.drag_coefficient, vehicle.drogue.radius_m) == (0.6, 2.3)
    assert vehicle.main.apparent_mass_coefficient == 0.25
    assert vehicle.drogue.apparent_mass_coefficient == 0.25


def test_density_is_eq21():
    """Eq. (21).  The code uses the C++ listing's constants (1.22566578, 2.25696709e-5), which
    differ from the printed ones by 3e-5 relative at sea level and 2e-5 more at 10 km; 1e-4
    allows that and nothing else (a wrong sign in the bracket is 10 % off at 2 km)."""
    h = np.array([0.0, 500.0, 1000.0, 2000.0, 4000.0, 10000.0])
    assert ad.ThesisAtmosphere().density(h) == pytest.approx(eq21(h), rel=1e-4)


def test_eq31_sea_level_numbers(vehicle):
    """Eq. (31) with Table B1 at sea level: drogue ~41.0 m/s, main ~7.32 m/s (thesis's numbers),
    and the function is the formula itself (1e-12: same arithmetic, float rounding only)."""
    m = vehicle.mass_kg
    drogue = float(ad.steady_descent_rate(vehicle.drogue, m))
    main = float(ad.steady_descent_rate(vehicle.main, m))
    assert drogue == pytest.approx(41.0, abs=0.05)  # 41.01 m/s
    assert main == pytest.approx(7.32, abs=0.005)  # 7.3175 m/s
    rho = float(ad.ThesisAtmosphere().density(0.0))
    for canopy, v in ((vehicle.drogue, drogue), (vehicle.main, main)):
        area = math.pi * canopy.radius_m ** 2
        hand = math.sqrt(2 * m * G0 / (rho * canopy.drag_coefficient * area))
        assert v == pytest.approx(hand, rel=1e-12)


def _settled_speed(vehicle, canopy, density):
    """Simulated |vh| of every history row once the speed has settled, under uniform density.

    Drogue: FixedAltitude(0) never deploys the main; rows after 30 s (> 7 time constants
    v/g ~ 4-5 s) are settled.  Main: deployed at release, with the package released at the
    drogue's steady rate (released at rest relative to the air, the snatch speed of Eq. 14 would
    be ~0 and t0 ~1e5 s); rows 20 s after full inflation (~25 time constants of ~0.8 s) are
    settled.
    """
    atm = ad.ConstantAtmosphere(density_kg_m3=density)
    if canopy == "drogue":
        res = ad.simulate(ad.Release(0.0, 0.0, 4000.0), ad.FixedAltitude(0.0),
                          ad.ConstantWind(), vehicle, atmosphere=atm, record_history=True)
        t_settled = 30.0
    else:
        v_dr = float(ad.steady_descent_rate(vehicle.drogue, vehicle.mass_kg, 0.0, atm))
        res = ad.simulate(ad.Release(0.0, 0.0, 1000.0, velocity_ms=(0.0, 0.0, -v_dr)),
                          ad.FixedAltitude(1000.0), ad.ConstantWind(), vehicle, atmosphere=atm,
                          record_history=True)
        t_settled = float(res.impacts["opening_time_s"].values[0]) + 20.0
        assert t_settled < 30.0
    h = res.history
    t = h["time_s"].values[0]
    rows = np.isfinite(t) & (t > t_settled)
    phase = h["phase"].values[0][rows]
    assert np.all(phase == (0 if canopy == "drogue" else 2))
    assert rows.sum() > 400  # at least 40 s of settled descent
    return -h["vh_ms"].values[0][rows]


@pytest.mark.parametrize("altitude", ALTITUDES)
@pytest.mark.parametrize("canopy", ["drogue", "main"])
def test_simulated_steady_rate_is_eq31(vehicle, canopy, altitude):
    """Eq. (31) vs the simulator (Eq. 11-12, RK4) at the Eq. (21) density of each altitude."""
    rho = float(ad.ThesisAtmosphere().density(altitude))
    expected = float(ad.steady_descent_rate(getattr(vehicle, canopy), vehicle.mass_kg, altitude))
    speed = _settled_speed(vehicle, canopy, rho)
    assert np.max(np.abs(speed / expected - 1.0)) < REL


def test_main_rate_under_eq21_follows_eq31(vehicle, history):
    """Main canopy under the altitude-varying Eq. (21): the settled speed stays within 0.1 % of
    the local Eq. (31) rate from 4.2 km to the ground (the measured lag is < 0.04 %, and it is
    a lag: descending into denser air, the package is slightly faster than the local rate)."""
    v_dr = float(ad.steady_descent_rate(vehicle.drogue, vehicle.mass_kg, 4500.0))
    res = ad.simulate(ad.Release(0.0, 0.0, 4500.0, velocity_ms=(0.0, 0.0, -v_dr)),
                      ad.FixedAltitude(4500.0), ad.ConstantWind(), vehicle, record_history=True)
    rows = history(res)
    settled = rows["time_s"] > float(res.impacts["opening_time_s"].values[0]) + 20.0
    h = rows["altitude_m"][settled]
    ratio = -rows["vh_ms"][settled] / ad.steady_descent_rate(vehicle.main, vehicle.mass_kg, h)
    assert h.max() > 4000.0 and h.min() == 0.0  # covers 4000, 1000, 500 and 0 m
    assert np.all(ratio - 1.0 < REL)
    assert np.all(ratio > 1.0)


def test_drogue_rate_under_eq21_lags_eq31(vehicle, history):
    """Drogue under Eq. (21): the package is faster than the local Eq. (31) rate (it has not yet
    decelerated to the denser air's rate) by a fraction of a percent: the lag that makes the
    strict test above use uniform density.  Bounds 0 < lag < 1 % (measured 0.4-0.7 %)."""
    res = ad.simulate(ad.Release(0.0, 0.0, 6000.0), ad.FixedAltitude(0.0), ad.ConstantWind(),
                      vehicle, record_history=True)
    rows = history(res)
    settled = rows["time_s"] > 40.0
    h = rows["altitude_m"][settled]
    ratio = -rows["vh_ms"][settled] / ad.steady_descent_rate(vehicle.drogue, vehicle.mass_kg, h)
    assert np.all(ratio > 1.0) and np.all(ratio < 1.01)
