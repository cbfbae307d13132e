"""Main-canopy inflation (Eq. 13-15) and the apparent-mass terms of Eq. (4), (9), (11)."""

import math

import numpy as np
import pytest

import airdrop as ad
from airdrop.core import dynamics, inflation

G0 = 9.80665  # standard gravity [m s-2]
RHO0 = 1.2257  # Eq. (21) at sea level [kg m-3]


def test_opening_time_eq14_by_hand():
    """Eq. (14): t0 = 0.339/(0.121 - C_eff) * 2 R0 / V_S.  C_eff = 0.08, R0 = 9.75 m,
    V_S = 41 m/s: 0.339/0.041 = 8.268293, * 19.5 / 41 = 3.932480 s (hand value, 7 digits)."""
    model = ad.InflationModel(effective_porosity=0.08)
    assert float(model.opening_time_s(9.75, 41.0)) == pytest.approx(3.932480, rel=1e-6)
    assert inflation.opening_time(9.75, 0.08, 41.0) == pytest.approx(3.932480, rel=1e-6)
    # inversely proportional to V_S, proportional to R0 (the two kernels agree to rounding)
    assert float(model.opening_time_s(2 * 9.75, 82.0)) == pytest.approx(3.932480, rel=1e-6)


@pytest.mark.parametrize("power", [1.0, 2.0])
def test_radius_law_endpoints_and_rate(power):
    """Eq. (15) (power 1): R = R0 (eta + (1 - eta)(t/t0)^3), R(0) = eta R0, R(t0) = R0, and R0
    after; Eq. (13) (power 2) starts at eta^2 R0.  The returned rate is dR/dt: checked against a
    central difference (error ~ h^2 R''' ~ 1e-9 with h = 1e-5 s) and, for power 2, against Eq. (13)
    as printed."""
    r0, eta, t0 = 9.75, 0.1, 2.8
    model = ad.InflationModel(eta=eta, power=power)
    assert inflation.radius_and_rate(0.0, r0, eta, t0, power)[0] == pytest.approx(eta ** power * r0)
    assert float(model.radius_m(0.0, r0, t0)) == pytest.approx(eta ** power * r0)
    assert inflation.radius_and_rate(t0, r0, eta, t0, power)[0] == pytest.approx(r0, rel=1e-14)
    assert inflation.radius_and_rate(t0 + 1.0, r0, eta, t0, power)[0] == r0
    assert float(model.radius_m(t0 + 1.0, r0, t0)) == r0
    for t in np.linspace(0.05, t0 - 0.05, 9):
        r, rdot = inflation.radius_and_rate(t, r0, eta, t0, power)
        assert r == pytest.approx(float(model.radius_m(t, r0, t0)), rel=1e-13)
        assert r == pytest.approx(r0 * (eta + (1 - eta) * (t / t0) ** 3) ** power, rel=1e-13)
        h = 1e-5
        fd = (inflation.radius_and_rate(t + h, r0, eta, t0, power)[0]
              - inflation.radius_and_rate(t - h, r0, eta, t0, power)[0]) / (2 * h)
        assert rdot == pytest.approx(fd, rel=1e-7)
        if power == 2.0:
            eq13 = 6 * r0 * (1 - eta) / t0 ** 6 * ((1 - eta) * t ** 5 + eta * t0 ** 3 * t ** 2)
            assert rdot == pytest.approx(eq13, rel=1e-12)


@pytest.mark.parametrize("power", [1.0, 2.0])
def test_history_radius_follows_the_inflation_law(vehicle, history, col, power):
    """Simulated radius history (Eq. 13-15): drogue radius until deployment, then the radius law
    from the line-stretch value eta^power R0 at the deployment instant up to R0 at t0 (Eq. 14),
    and R0 from then on; phases never go back."""
    veh = ad.Vehicle(inflation=ad.InflationModel(power=power))
    wind = (6.0, -3.0, 0.0)
    res = ad.simulate(ad.Release(0.0, 0.0, 2000.0), ad.FixedAltitude(625.0), ad.ConstantWind(wind),
                      veh, record_history=True)
    rows = history(res)
    t, ph, r = rows["time_s"], rows["phase"], rows["canopy_radius_m"]
    t_dep, t0 = col(res, "transition_time_s")[0], col(res, "opening_time_s")[0]
    r0, eta = veh.main.radius_m, veh.inflation.eta

    assert np.all(np.diff(ph) >= 0) and set(np.unique(ph)) == {0.0, 1.0, 2.0}
    assert np.all(r[ph == 0] == veh.drogue.radius_m)
    assert np.all(t[ph == 0] <= t_dep + 1e-9) and np.all(t[ph > 0] > t_dep + 1e-9)

    infl = ph == 1
    tau = t[infl] - t_dep
    assert np.all(tau <= t0)
    law = r0 * (eta + (1 - eta) * (tau / t0) ** 3) ** power
    assert r[infl] == pytest.approx(law, rel=1e-12)
    # At deployment the law starts at the line-stretch value; the first recorded inflating row
    # is one 0.1 s step later, (1 - eta)(0.1/t0)^3 ~ 4e-5 of R0 above it.
    assert r[infl][0] == pytest.approx(eta ** power * r0, rel=power * (0.1 / t0) ** 3 / eta)

    main = ph == 2
    assert np.all(r[main] == r0)
    first_main = t[main][0]
    assert t_dep + t0 < first_main <= t_dep + t0 + 0.1 + 1e-9

    # Eq. (14) with the snatch speed |V_rel| of the state at the deployment instant.
    k = int(np.argmin(np.abs(t - t_dep)))  # the row of step t_dep / dt
    v_snatch = np.linalg.norm(rows["state"][k, 3:] - np.array(wind))
    assert t0 == pytest.approx(float(veh.inflation.opening_time_s(r0, v_snatch)), rel=1e-12)


def test_apparent_mass_has_the_4_3_factor():
    """Eq. (4): m_a = 4/3 k_a rho pi R^3.  Main canopy at sea level: 4/3 * 0.25 * 1.2257 * pi *
    9.75^3 = 1189.7 kg (the C++ listing's integer 4/3 = 1 would give 892.3 kg)."""
    main = ad.Canopy(1.0487, 9.75, 0.25)
    assert float(main.apparent_mass_kg(RHO0)) == pytest.approx(1189.67, abs=0.01)
    assert dynamics.apparent_mass(0.25, RHO0, 9.75) == pytest.approx(1189.67, abs=0.01)


def _eq11(v, w, rho, cd, r, rdot, ka, m):
    """Eq. (11) by hand, h up, with both drag and dm_a/dt terms opposing V_rel."""
    rel = np.subtract(v, w)
    ma = 4.0 / 3.0 * ka * rho * math.pi * r ** 3
    coef = (rho * math.pi * r * r * cd * np.linalg.norm(rel)
            + 8.0 * ka * rho * math.pi * r * r * rdot) / (2.0 * (m + ma))
    return -coef * rel + np.array([0.0, 0.0, -m * G0 / (m + ma)])


@pytest.mark.parametrize("rdot", [0.0, 6.9])
def test_acceleration_is_eq11(rdot):
    """Eq. (11)-(12) incl. the apparent-mass rate term 8 k_a rho pi R^2 dR/dt (Eq. 9) against a
    hand evaluation (1e-12: same formula, different operation order)."""
    v, w = (3.0, -2.0, -25.0), (5.0, 1.0, 0.4)
    args = (1.1, 1.0487, 6.5, rdot, 0.25, 1048.0)
    got = dynamics.acceleration(*v, *w, *args)
    assert np.asarray(got) == pytest.approx(_eq11(v, w, *args), rel=1e-12, abs=1e-12)


def test_apparent_mass_rate_term_decelerates_relative_to_the_air():
    """Eq. (8)-(11): the momentum given to the entrained air, dm_a/dt V_rel, acts like extra drag;
    the difference rdot > 0 vs rdot = 0 is exactly -8 k_a rho pi R^2 dR/dt / (2 (m + m_a)) V_rel."""
    v, w = (3.0, -2.0, -25.0), (5.0, 1.0, 0.4)
    rho, cd, r, ka, m, rdot = 1.1, 1.0487, 6.5, 0.25, 1048.0, 6.9
    a_inf = np.array(dynamics.acceleration(*v, *w, rho, cd, r, rdot, ka, m))
    a_0 = np.array(dynamics.acceleration(*v, *w, rho, cd, r, 0.0, ka, m))
    rel = np.subtract(v, w)
    ma = 4.0 / 3.0 * ka * rho * math.pi * r ** 3
    expected = -8.0 * ka * rho * math.pi * r * r * rdot / (2.0 * (m + ma)) * rel
    assert a_inf - a_0 == pytest.approx(expected, rel=1e-10)
    assert np.dot(a_inf - a_0, rel) < 0.0


def test_gravity_acts_on_the_package_mass_only():
    """Eq. (5): the apparent mass' weight is cancelled by buoyancy, so at V_rel = 0 the
    acceleration is -m g / (m + m_a) (with the 4/3 of Eq. 4: 1048 g / 2237.7 = 4.5929 m/s2)."""
    a = dynamics.acceleration(2.0, 1.0, 0.0, 2.0, 1.0, 0.0, RHO0, 1.0487, 9.75, 3.0, 0.25, 1048.0)
    assert a[0] == 0.0 and a[1] == 0.0
    assert a[2] == pytest.approx(-1048.0 * G0 / (1048.0 + 1189.67), rel=1e-5)
