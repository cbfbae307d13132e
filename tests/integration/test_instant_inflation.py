"""``[vehicle.inflation] model = "instant"``: the main is fully open at the transition.

After an instant opening the descent is the main-canopy ODE (thesis Eq. 11-12 with ``R = R0``,
``dR/dt = 0`` and the main's ``C_d``) from the deployment state, so a whole drop is checked
against two ``solve_ivp`` integrations stitched at the simulator's deployment time: drogue from
release (package at rest relative to the air), then the main to a terminal ground event.  The
reference right-hand side is written here from the thesis (Eq. 3, 4, 11, 12; Eq. 21 density
evaluated exactly where the kernel uses a 1 m table), not from the kernel.
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import airdrop as ad
from airdrop.core.drop import LANDED, MAIN
from airdrop.scenario import parse_scenario

G0 = 9.80665  # standard gravity [m s-2]
IVP = dict(method="DOP853", rtol=1e-10, atol=1e-8)
TRANSITION_M = 625.0
#: RK4 at 0.1 s; the instant opening decelerates the package from ~41 m/s at a rate of ~3.4 s-1
#: (0.34 per step), so the first main steps carry most of the error.  Measured: 4.4e-3 m
#: (constant wind) and 2.7e-3 m (profile); 0.05 m leaves a factor of ~10.
IMPACT_TOL_M = 0.05


def _rhs(wind, m, cd, r, ka):
    """Eq. (11)-(12) with a constant canopy (no radius rate): drogue, or the open main."""
    atmosphere = ad.ThesisAtmosphere()

    def f(t, s):
        x, y, h, vx, vy, vh = s
        wn, we, wu = wind(x, y, h)
        d = float(atmosphere.density(h))
        rx, ry, rh = vx - wn, vy - we, vh - wu
        speed = math.sqrt(rx * rx + ry * ry + rh * rh)
        mt = m + 4.0 / 3.0 * ka * d * math.pi * r ** 3  # Eq. (4)
        c = d * math.pi * r * r * cd * speed / (2.0 * mt)
        return [vx, vy, vh, -c * rx, -c * ry, -c * rh - m * G0 / mt]

    return f


def _ground(t, s):
    return s[2]


_ground.terminal = True
_ground.direction = -1


def _instant_vehicle():
    return ad.Vehicle(inflation=ad.InflationModel(model="instant"))


@pytest.mark.parametrize("name", ["constant", "profile"])
def test_instant_drop_is_drogue_then_main_ode(wind_case, col, history, name):
    """Release at 4,000 m, transition at 625 m: the impact lies within 0.05 m of solve_ivp's
    drogue -> main stitch, t0 is 0 and the phase is MAIN from the deployment row on."""
    case = wind_case(name)
    veh = _instant_vehicle()
    res = ad.simulate(ad.Release(0.0, 0.0, 4000.0), ad.FixedAltitude(TRANSITION_M), case.wind,
                      veh, record_history=True)
    assert col(res, "status")[0] == LANDED
    assert col(res, "opening_time_s")[0] == 0.0
    t_dep = float(col(res, "transition_time_s")[0])
    rows = history(res)
    after = rows["time_s"] > t_dep + 1e-9
    assert np.all(rows["phase"][after] == MAIN)
    assert np.all(rows["canopy_radius_m"][after] == veh.main.radius_m)

    dr, mn = veh.drogue, veh.main
    s0 = [0.0, 0.0, 4000.0, *case.fn(0.0, 0.0, 4000.0)]
    drogue = solve_ivp(_rhs(case.fn, veh.mass_kg, dr.drag_coefficient, dr.radius_m,
                            dr.apparent_mass_coefficient), (0.0, t_dep), s0, **IVP)
    s_dep = drogue.y[:, -1]
    assert col(res, "transition_altitude_m")[0] == pytest.approx(s_dep[2], abs=1e-4)
    main = solve_ivp(_rhs(case.fn, veh.mass_kg, mn.drag_coefficient, mn.radius_m,
                          mn.apparent_mass_coefficient), (t_dep, t_dep + 3600.0), s_dep,
                     events=_ground, **IVP)
    t_imp, s_imp = main.t_events[0][0], main.y_events[0][0]
    miss = math.hypot(col(res, "impact_x_m")[0] - s_imp[0], col(res, "impact_y_m")[0] - s_imp[1])
    assert miss < IMPACT_TOL_M
    assert col(res, "impact_time_s")[0] == pytest.approx(t_imp, abs=1e-3)


def test_instant_lands_sooner_than_thesis_inflation(vehicle, col):
    """Without the opening transient the package slows sooner: it spends longer under the slow
    main, so from the same transition it lands later, and its inflation distance (altitude lost
    until within 1 % of Eq. 31) is shorter than the thesis model's ~129 m."""
    release, policy = ad.Release(0.0, 0.0, 4000.0), ad.FixedAltitude(TRANSITION_M)
    thesis = ad.simulate(release, policy, ad.ConstantWind(), vehicle)
    instant = ad.simulate(release, policy, ad.ConstantWind(), _instant_vehicle())
    assert col(instant, "impact_time_s")[0] > col(thesis, "impact_time_s")[0]
    z_thesis = ad.inflation_distance(vehicle)
    z_instant = ad.inflation_distance(_instant_vehicle())
    assert 0.0 < z_instant < 0.8 * z_thesis


def test_scenario_instant_model(one_line):
    """The schema takes model = "instant" (default "thesis") and refuses other names."""
    sc = parse_scenario({"vehicle": {"inflation": {"model": "instant"}}})
    assert sc.vehicle.build().inflation.instant
    assert not parse_scenario({}).vehicle.build().inflation.instant
    with pytest.raises(ad.InputError) as exc:
        parse_scenario({"vehicle": {"inflation": {"model": "slow"}}})
    one_line(exc, "vehicle.inflation.model", "slow", "instant")
    with pytest.raises(ad.InputError):
        ad.InflationModel(model="slow")
    assert float(ad.InflationModel(model="instant").opening_time_s(9.75, 41.0)) == 0.0
