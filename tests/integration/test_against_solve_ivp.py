"""The fixed-step simulator against an independent adaptive integration (scipy ``solve_ivp``).

The reference right-hand side is written here from the thesis, not from the kernel:

* Eq. (3) ``V_rel = v_p - v_w``; Eq. (4) ``m_a = 4/3 k_a rho pi R^3``;
* Eq. (11)-(12) in the frame of :mod:`airdrop.frame` (h up) with the sign convention documented
  in :mod:`airdrop.core.dynamics` (drag and the apparent-mass momentum term both oppose
  ``V_rel``; gravity acts on ``m`` only):
  ``dv/dt = -(rho S C_d |V_rel| + 8 k_a rho pi R^2 dR/dt) / (2 (m + m_a)) V_rel
  - m g / (m + m_a) e_h``;
* Eq. (15) radius law ``R = R0 (eta + (1 - eta)(t/t0)^3)`` (``power = 1``) and its derivative;
* Eq. (14) ``t0 = 0.339/(0.121 - C_eff) 2 R0 / V_S`` with the snatch speed ``V_S = |V_rel|`` at
  deployment;
* Eq. (21) density (``ThesisAtmosphere.density`` evaluated exactly, where the kernel uses a 1 m
  table).

Phases are stitched as the simulator defines them: drogue from release (package at rest relative
to the air) to the simulator's deployment time (the first 0.1 s sensor instant at or below the
transition altitude), inflation over ``t0``, then the main to a terminal ground event.
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import airdrop as ad
from airdrop.core.drop import LANDED

G0 = 9.80665  # standard gravity [m s-2]
IVP = dict(method="DOP853", rtol=1e-10, atol=1e-8)
TRANSITION_M = 625.0  # the thesis's baseline transition altitude
#: The requirement.  Measured: 2e-5 to 6e-5 m in all four winds (before the end-of-inflation
#: stage was fixed: 0.11-0.18 m, see test_state_after_inflation_matches_solve_ivp).
IMPACT_TOL_M = 0.5


def _rhs(wind, rho, m, canopy):
    """Eq. (11)-(12); ``canopy(t) -> (C_d, R, dR/dt, k_a)``; ``wind(x, y, h)``; ``rho(h)``."""

    def f(t, s):
        x, y, h, vx, vy, vh = s
        wn, we, wu = wind(x, y, h)
        cd, r, rdot, ka = canopy(t)
        d = rho(h)
        rx, ry, rh = vx - wn, vy - we, vh - wu
        speed = math.sqrt(rx * rx + ry * ry + rh * rh)
        mt = m + 4.0 / 3.0 * ka * d * math.pi * r ** 3
        c = (d * math.pi * r * r * cd * speed + 8.0 * ka * d * math.pi * r * r * rdot) / (2.0 * mt)
        return [vx, vy, vh, -c * rx, -c * ry, -c * rh - m * G0 / mt]

    return f


def _ground(t, s):
    return s[2]


_ground.terminal = True
_ground.direction = -1


def _rho(h):
    return float(ad.ThesisAtmosphere().density(h))


def reference_drop(vehicle, wind, x0, y0, h0, t_dep, main_cd=None):
    """Release at rest relative to the air -> drogue to ``t_dep`` -> inflation -> main -> ground.

    Returns a dict with the deployment state, ``t0`` and the impact ``(t, x, y)``, plus the
    dense solutions of the three phases.
    """
    m, dr, mn, inf = vehicle.mass_kg, vehicle.drogue, vehicle.main, vehicle.inflation
    cd_main = mn.drag_coefficient if main_cd is None else main_cd
    s0 = [x0, y0, h0, *wind(x0, y0, h0)]
    drogue = solve_ivp(_rhs(wind, _rho, m, lambda t: (dr.drag_coefficient, dr.radius_m, 0.0,
                                                      dr.apparent_mass_coefficient)),
                       (0.0, t_dep), s0, dense_output=True, **IVP)
    s_dep = drogue.y[:, -1]
    w = wind(*s_dep[:3])
    v_snatch = math.dist(s_dep[3:], w)
    t0 = 0.339 / (0.121 - inf.effective_porosity) * 2.0 * mn.radius_m / v_snatch  # Eq. (14)

    def inflating(t):  # Eq. (15), power 1, and its time derivative
        u = (t - t_dep) / t0
        return (cd_main, mn.radius_m * (inf.eta + (1.0 - inf.eta) * u ** 3),
                mn.radius_m * 3.0 * (1.0 - inf.eta) * u ** 2 / t0, mn.apparent_mass_coefficient)

    infl = solve_ivp(_rhs(wind, _rho, m, inflating), (t_dep, t_dep + t0), s_dep,
                     dense_output=True, **IVP)
    main = solve_ivp(_rhs(wind, _rho, m, lambda t: (cd_main, mn.radius_m, 0.0,
                                                    mn.apparent_mass_coefficient)),
                     (t_dep + t0, t_dep + t0 + 3600.0), infl.y[:, -1], events=_ground,
                     dense_output=True, **IVP)
    t_imp, s_imp = main.t_events[0][0], main.y_events[0][0]
    return dict(drogue=drogue, inflation=infl, main=main, t0=t0, h_dep=s_dep[2],
                t_imp=t_imp, x=s_imp[0], y=s_imp[1])


CASES = [("constant", None), ("profile", None), ("grid", None),
         ("grid", (1.12, 1.1, 0.2))]  # perturbed: main C_d, wind scale, direction offset [rad]


def _perturb(vehicle, case, perturbation):
    """(Parameters or None, reference wind, main C_d) for a case and an optional perturbation."""
    if perturbation is None:
        return None, case.fn, vehicle.main.drag_coefficient
    cd, scale, offset = perturbation
    params = ad.Parameters(np.array([cd]), np.array([scale]), np.array([offset]))
    return params, case.perturbed(scale, offset), cd


def _simulate_case(vehicle, case, perturbation):
    params, ref_wind, cd = _perturb(vehicle, case, perturbation)
    res = ad.simulate(ad.Release(0.0, 0.0, 4000.0), ad.FixedAltitude(TRANSITION_M), case.wind,
                      vehicle, params, record_history=True)
    return res, ref_wind, cd


@pytest.mark.parametrize("name, perturbation", CASES,
                         ids=["constant", "profile", "grid", "grid-perturbed"])
def test_drop_impact_matches_solve_ivp(vehicle, wind_case, col, name, perturbation):
    """Full drop from 4,000 m, Eq. (11)-(15), (21): impact point within 0.5 m of solve_ivp
    (DOP853, rtol 1e-10, atol 1e-8: its own error is < 1e-5 m)."""
    res, ref_wind, cd = _simulate_case(vehicle, wind_case(name), perturbation)
    assert col(res, "status")[0] == LANDED
    t_dep = float(col(res, "transition_time_s")[0])
    ref = reference_drop(vehicle, ref_wind, 0.0, 0.0, 4000.0, t_dep, cd)

    # Deployment at the first 10 Hz sensor instant at or below the transition altitude.
    assert t_dep == pytest.approx(round(t_dep / 0.1) * 0.1, abs=1e-9)
    assert ref["drogue"].sol(t_dep - 0.1)[2] > TRANSITION_M >= ref["h_dep"]
    # RK4 at 0.1 s under the drogue: altitude good to ~1e-6 m; 1e-4 m leaves margin.
    assert col(res, "transition_altitude_m")[0] == pytest.approx(ref["h_dep"], abs=1e-4)
    # Eq. (14) from the same snatch speed: relative 1e-7 (speed error ~1e-8 of 41 m/s).
    assert col(res, "opening_time_s")[0] == pytest.approx(ref["t0"], rel=1e-7)

    miss = math.hypot(col(res, "impact_x_m")[0] - ref["x"], col(res, "impact_y_m")[0] - ref["y"])
    assert miss < IMPACT_TOL_M
    # Impact time: 0.05 s ~ 0.5 m of drift at the ~10 m/s winds used here.
    assert col(res, "impact_time_s")[0] == pytest.approx(ref["t_imp"], abs=0.05)


@pytest.fixture(scope="module")
def constant_wind_drop(vehicle, wind_case, history):
    """The constant-wind drop: (history rows, reference solution)."""
    case = wind_case("constant")
    res, _, _ = _simulate_case(vehicle, case, None)
    ref = reference_drop(vehicle, case.fn, 0.0, 0.0, 4000.0,
                         float(res.impacts["transition_time_s"].values[0]))
    return history(res), ref


def test_inflation_phase_matches_solve_ivp(constant_wind_drop):
    """During inflation (Eq. 11 with dR/dt > 0, Eq. 15) the RK4 state stays within 1e-3 m/s
    and 1e-3 m of solve_ivp (measured: 2.7e-4 m/s, 1.3e-4 m; 4th order in dt)."""
    rows, ref = constant_wind_drop
    inflating = rows["phase"] == 1
    assert inflating.sum() >= 20  # t0 ~ 2.8 s of 0.1 s steps
    err = rows["state"][inflating] - ref["inflation"].sol(rows["time_s"][inflating]).T
    assert np.abs(err[:, :3]).max() < 1e-3
    assert np.abs(err[:, 3:]).max() < 1e-3


def test_state_after_inflation_matches_solve_ivp(constant_wind_drop):
    """Eq. (11) across the end of inflation: the first fully-inflated row must match solve_ivp as
    well as the inflating rows do (1e-3 m/s; RK4's error there is 2.3e-4 m/s once the last
    stage uses the left limit of dR/dt; with dR/dt = 0 there the error was 0.19 m/s)."""
    rows, ref = constant_wind_drop
    first_main = int(np.flatnonzero(rows["phase"] == 2)[0])
    t = rows["time_s"][first_main]
    assert abs(rows["vh_ms"][first_main] - ref["main"].sol(t)[5]) < 1e-3


def reference_main_descent(vehicle, wind, x0, y0, h0, cd):
    """Main canopy fully inflated from ``h0`` in the Eq. (30) start state (horizontal velocity
    = wind, vertical = Eq. 31 rate), integrated in time to the ground."""
    mn = vehicle.main
    wn, we, _ = wind(x0, y0, h0)
    v0 = math.sqrt(2.0 * vehicle.mass_kg * G0 / (_rho(h0) * cd * math.pi * mn.radius_m ** 2))
    sol = solve_ivp(_rhs(wind, _rho, vehicle.mass_kg, lambda t: (
        cd, mn.radius_m, 0.0, mn.apparent_mass_coefficient)),
        (0.0, 3600.0), [x0, y0, h0, wn, we, -v0], events=_ground, **IVP)
    return sol.t_events[0][0], sol.y_events[0][0]


@pytest.mark.parametrize("name, perturbation", CASES,
                         ids=["constant", "profile", "grid", "grid-perturbed"])
def test_descend_main_matches_solve_ivp(vehicle, wind_case, name, perturbation):
    """``descend_main`` (RK4 in altitude, 4 m steps) from 1,000 m vs solve_ivp in time:
    impact within 0.5 m (measured 2e-6 to 2e-4 m) and time within 0.01 s (measured < 2e-6 s)."""
    case = wind_case(name)
    x0, y0 = 100.0, -200.0
    params, wind, cd = _perturb(vehicle, case, perturbation)
    out = ad.descend_main([x0], [y0], 1000.0, case.wind, vehicle, params, step_m=4.0)
    t_ref, s_ref = reference_main_descent(vehicle, wind, x0, y0, 1000.0, cd)
    assert out.status[0] == 0
    assert math.dist(out.impact_xy[0], s_ref[:2]) < IMPACT_TOL_M
    assert out.impact_time_s[0] == pytest.approx(t_ref, abs=0.01)
