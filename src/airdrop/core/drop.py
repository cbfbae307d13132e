"""Batched HALO drop kernel: drogue -> main inflation -> main -> ground, fixed-step RK4 in time.

Every drop advances in lock-step on the global step index ``k`` (time ``k * dt``) so that a
transition policy above this layer can be queried for all drops at once at each sensor update.
Drops are independent, so the result does not depend on how numba spreads them over threads.

A drop whose state turns non-finite or faster than
:data:`~airdrop.core.dynamics.RUNAWAY_SPEED_MS` stops at once with status ``DIVERGED`` (its
last finite state kept), so a numerical runaway is never reported as an impact.

Phases: ``DROGUE`` (drogue inflated from release, as the thesis assumes), ``INFLATING`` (drogue cut,
main inflating over ``t0``, Eq. 13-15), ``MAIN`` (fully inflated main), then a terminal status.

Ground.  Altitudes are above the datum (:mod:`airdrop.core.terrain`); the ground is a terrain table
of heights above the same datum.  A drop lands in the step at whose end its altitude is at or
below the ground under it: the crossing is solved within the step on the step's cubic Hermite
interpolant of the position, ``h(t) - ground(x(t), y(t)) = 0`` (safeguarded Newton on the
bilinear surface), and the impact is that point, on the surface.  A flat table (1 x 1) takes the
flat-ground solver unchanged, so flat ground at the datum gives exactly the numbers of the
flat-ground model.  A drop that reaches the ground outside the table stops with status
``OFF_TERRAIN`` and no impact.  Crossings are looked for at step ends: a trajectory that enters
and leaves the terrain within one step (a ridge narrower than a step's horizontal travel, under a
metre at 0.1 s) is not seen.

Deployment floor.  ``floor_agl`` [m] deploys the main at the first sensor update at which the
height above the ground under the package is at or below it, whatever the policy asked (an
automatic activation device); ``-inf`` turns it off.
"""

import math

import numba as nb
import numpy as np

from .dynamics import DIVERGED, G0, acceleration, runaway
from .inflation import opening_time, radius_and_rate
from .tables import lerp_uniform
from .terrain import height_and_slope
from .wind_interp import blend, locate

DROGUE = 0
INFLATING = 1
MAIN = 2

RUNNING = 0
LANDED = 1
LEFT_WIND_DOMAIN = 2
TIME_LIMIT = 3
OFF_TERRAIN = 5

#: Columns of the history array.
HISTORY_COLUMNS = ("time_s", "x_m", "y_m", "altitude_m", "vx_ms", "vy_ms", "vh_ms", "phase",
                   "canopy_radius_m")


@nb.njit(cache=True)
def _hermite_ground(sa, sb, dt, ground):
    """Fraction of the step and state where cubic Hermite interpolation of altitude meets flat
    ground at height ``ground`` (Newton on the altitude's cubic alone)."""
    ha, hb = sa[2] - ground, sb[2] - ground
    va, vb = sa[5] * dt, sb[5] * dt
    th = ha / (ha - hb)
    for _ in range(8):
        t2 = th * th
        t3 = t2 * th
        f = (2 * t3 - 3 * t2 + 1) * ha + (t3 - 2 * t2 + th) * va + (-2 * t3 + 3 * t2) * hb \
            + (t3 - t2) * vb
        df = (6 * t2 - 6 * th) * ha + (3 * t2 - 4 * th + 1) * va + (-6 * t2 + 6 * th) * hb \
            + (3 * t2 - 2 * th) * vb
        if df == 0.0:
            break
        step = f / df
        th -= step
        if abs(step) < 1e-13:
            break
    th = min(max(th, 0.0), 1.0)
    t2 = th * th
    t3 = t2 * th
    h00 = 2 * t3 - 3 * t2 + 1
    h10 = t3 - 2 * t2 + th
    h01 = -2 * t3 + 3 * t2
    h11 = t3 - t2
    x = h00 * sa[0] + h10 * dt * sa[3] + h01 * sb[0] + h11 * dt * sb[3]
    y = h00 * sa[1] + h10 * dt * sa[4] + h01 * sb[1] + h11 * dt * sb[4]
    vx = sa[3] + th * (sb[3] - sa[3])
    vy = sa[4] + th * (sb[4] - sa[4])
    vh = sa[5] + th * (sb[5] - sa[5])
    return th, (x, y, ground, vx, vy, vh)


@nb.njit(cache=True)
def _hermite(sa, sb, dt, th):
    """Position on the step's cubic Hermite interpolant at fraction ``th`` and its derivative
    with respect to ``th``: ``(x, y, h, dx, dy, dh)``."""
    t2 = th * th
    t3 = t2 * th
    h00, h10, h01, h11 = 2 * t3 - 3 * t2 + 1, t3 - 2 * t2 + th, -2 * t3 + 3 * t2, t3 - t2
    d00, d10, d01, d11 = 6 * t2 - 6 * th, 3 * t2 - 4 * th + 1, -6 * t2 + 6 * th, 3 * t2 - 2 * th
    out = np.empty(6)
    for c in range(3):
        a, b, va, vb = sa[c], sb[c], sa[3 + c] * dt, sb[3 + c] * dt
        out[c] = h00 * a + h10 * va + h01 * b + h11 * vb
        out[3 + c] = d00 * a + d10 * va + d01 * b + d11 * vb
    return out


@nb.njit(cache=True)
def _terrain_crossing(sa, sb, dt, terrain):
    """Where the step's cubic Hermite interpolant meets the terrain surface.

    Solves ``f(th) = h(th) - ground(x(th), y(th)) = 0`` on ``th`` in [0, 1] (``f(0) > 0 >=
    f(1)``) by Newton's method on the bilinear surface, kept inside the bracket (bisection
    when a Newton step leaves it), to 1e-12 of the step.  Returns the fraction, the state
    there (altitude on the surface, velocity linear in the step) and whether that point lies on
    the terrain grid.
    """
    fa = sa[2] - height_and_slope(terrain, sa[0], sa[1])[0]
    fb = sb[2] - height_and_slope(terrain, sb[0], sb[1])[0]
    lo, hi = 0.0, 1.0
    th = fa / (fa - fb) if fa > fb else 1.0
    th = min(max(th, 0.0), 1.0)
    for _ in range(60):
        q = _hermite(sa, sb, dt, th)
        g, gx, gy, _ = height_and_slope(terrain, q[0], q[1])
        f = q[2] - g
        if f > 0.0:
            lo = th
        else:
            hi = th
        df = q[5] - gx * q[3] - gy * q[4]
        new = th - f / df if df != 0.0 else -1.0
        if not (lo < new < hi):
            new = 0.5 * (lo + hi)
        done = abs(new - th) < 1e-12 or hi - lo < 1e-12
        th = new
        if done:
            break
    q = _hermite(sa, sb, dt, th)
    g, _, _, inside = height_and_slope(terrain, q[0], q[1])
    vx = sa[3] + th * (sb[3] - sa[3])
    vy = sa[4] + th * (sb[4] - sa[4])
    vh = sa[5] + th * (sb[5] - sa[5])
    return th, (q[0], q[1], g, vx, vy, vh), inside


@nb.njit(cache=True, parallel=True)
def run_drops(state, phase, status, t_dep, t_open, dep_alt, dep_agl, floor_hit, impact,
              z_deploy, cd_main, wind_cos, wind_sin, wind_scale, vehicle, atmos, wind, terrain,
              floor_agl, dt, k0, k1, steps_per_sensor, hist, record):
    """Advance every running drop from step ``k0`` to step ``k1`` (at most).

    Parameters
    ----------
    state : ndarray, shape (N, 6)
        ``x, y, h, vx, vy, vh`` [m, m s-1], updated in place.
    phase, status : ndarray of int64, shape (N,)
        Current phase and terminal status (``RUNNING``, ``LANDED``, ...), updated in place.
    t_dep, t_open, dep_alt : ndarray, shape (N,)
        Deployment time [s], main opening time t0 [s] (Eq. 14) and deployment altitude above
        the datum [m], written when the main is deployed.
    dep_agl : ndarray, shape (N,)
        Height of the deployment above the ground under the package [m].
    floor_hit : ndarray of int64, shape (N,)
        1 where the deployment floor ``floor_agl`` deployed the main, else 0.
    impact : ndarray, shape (N, 7)
        ``x, y, t, vx, vy, vh`` and the ground height above the datum at ground impact,
        written on landing.
    z_deploy : ndarray, shape (N,)
        Altitude above the datum [m] at or below which the main is deployed, checked at each
        sensor update.
    cd_main, wind_cos, wind_sin, wind_scale : ndarray, shape (N,)
        Per-drop main drag coefficient and wind perturbation (Eq. 22-26): horizontal wind rotated
        by the direction offset (cos, sin) and scaled by the magnitude factor.
    vehicle : tuple
        ``(mass, cd_drogue, r_drogue, ka_drogue, r0_main, ka_main, porosity, eta, power)``.
    atmos : tuple
        ``(rho_table, h0, inv_dh)``, density on a uniform altitude grid.
    wind : tuple
        Wind grid, see :mod:`airdrop.core.wind_interp`.
    terrain : tuple
        Ground heights above the datum, :func:`airdrop.core.terrain.kernel_tuple`.
    floor_agl : float
        Deployment floor above the ground under the package [m]; ``-inf``: none.
    dt : float
        Time step [s].
    k0, k1 : int
        First and end step index.
    steps_per_sensor : int
        Steps between sensor updates (deployment checks).
    hist : ndarray, shape (N, M, 9)
        History (see ``HISTORY_COLUMNS``), row ``k`` is the state at step ``k``; only written when
        ``record``.
    """
    n = state.shape[0]
    for p in nb.prange(n):
        # np.int64: a prange index is unsigned, and a second integer type compiles _run_one twice
        _run_one(np.int64(p), state, phase, status, t_dep, t_open, dep_alt, dep_agl, floor_hit,
                 impact, z_deploy, cd_main, wind_cos, wind_sin, wind_scale, vehicle, atmos, wind,
                 terrain, floor_agl, dt, k0, k1, steps_per_sensor, hist, record)


@nb.njit(cache=True)
def _run_one(p, state, phase, status, t_dep, t_open, dep_alt, dep_agl, floor_hit, impact,
             z_deploy, cd_main, wind_cos, wind_sin, wind_scale, vehicle, atmos, wind, terrain,
             floor_agl, dt, k0, k1, steps_per_sensor, hist, record):
    if status[p] != RUNNING:
        return
    cdm = cd_main[p]
    wc, ws, wsc = wind_cos[p], wind_sin[p], wind_scale[p]
    mass, cd_dr, r_dr, ka_dr, r0, ka_m, porosity, eta, power = vehicle
    rho_tab, rho_h0, rho_inv = atmos
    ax, ay, ah, w, uniform, origin, inv_spacing, clamp = wind
    ux, uy, uh = uniform[0], uniform[1], uniform[2]
    ox, oy, oh = origin[0], origin[1], origin[2]
    ix, iy, ih = inv_spacing[0], inv_spacing[1], inv_spacing[2]
    top = terrain[5]                       # no ground above the highest node
    flat = terrain[4].size == 1
    use_floor = floor_agl > -math.inf

    def wind_here(x, y, h):
        i, fx, okx = locate(ax, ux, ox, ix, x, clamp, clamp)
        j, fy, oky = locate(ay, uy, oy, iy, y, clamp, clamp)
        k, fh, okh = locate(ah, uh, oh, ih, h, True, clamp)
        wn, we, wu = blend(w, i, j, k, fx, fy, fh)
        return (wsc * (wc * wn - ws * we), wsc * (ws * wn + wc * we), wu, okx and oky and okh)

    def deriv(x, y, h, vx, vy, vh, tau, phase, t0):
        rho = lerp_uniform(rho_tab, rho_h0, rho_inv, h)
        if phase == DROGUE:
            cd, r, rdot, ka = cd_dr, r_dr, 0.0, ka_dr
        elif phase == INFLATING:
            r, rdot = radius_and_rate(tau, r0, eta, t0, power)
            cd, ka = cdm, ka_m
        else:
            cd, r, rdot, ka = cdm, r0, 0.0, ka_m
        wx, wy, wh, good = wind_here(x, y, h)
        a0, a1, a2 = acceleration(vx, vy, vh, wx, wy, wh, rho, cd, r, rdot, ka, mass)
        return vx, vy, vh, a0, a1, a2, good

    def rk4(s0, tau, dt, phase, t0):
        x, y, h, vx, vy, vh = s0
        a0, a1, a2, a3, a4, a5, ok1 = deriv(x, y, h, vx, vy, vh, tau, phase, t0)
        hh = 0.5 * dt
        b0, b1, b2, b3, b4, b5, ok2 = deriv(x + hh * a0, y + hh * a1, h + hh * a2, vx + hh * a3,
                                            vy + hh * a4, vh + hh * a5, tau + hh, phase, t0)
        c0, c1, c2, c3, c4, c5, ok3 = deriv(x + hh * b0, y + hh * b1, h + hh * b2, vx + hh * b3,
                                            vy + hh * b4, vh + hh * b5, tau + hh, phase, t0)
        d0, d1, d2, d3, d4, d5, ok4 = deriv(x + dt * c0, y + dt * c1, h + dt * c2, vx + dt * c3,
                                            vy + dt * c4, vh + dt * c5, tau + dt, phase, t0)
        g = dt / 6.0
        out = (x + g * (a0 + 2.0 * b0 + 2.0 * c0 + d0),
               y + g * (a1 + 2.0 * b1 + 2.0 * c1 + d1),
               h + g * (a2 + 2.0 * b2 + 2.0 * c2 + d2),
               vx + g * (a3 + 2.0 * b3 + 2.0 * c3 + d3),
               vy + g * (a4 + 2.0 * b4 + 2.0 * c4 + d4),
               vh + g * (a5 + 2.0 * b5 + 2.0 * c5 + d5))
        return out, ok1 and ok2 and ok3 and ok4

    s = (state[p, 0], state[p, 1], state[p, 2], state[p, 3], state[p, 4], state[p, 5])
    ph = phase[p]
    for k in range(k0, k1):
        t = k * dt
        deploy = False
        if ph == DROGUE and k % steps_per_sensor == 0:
            deploy = s[2] <= z_deploy[p]
            if use_floor and not deploy and s[2] <= top + floor_agl:
                if s[2] - height_and_slope(terrain, s[0], s[1])[0] <= floor_agl:
                    deploy = True
                    floor_hit[p] = 1
        if deploy:
            dep_agl[p] = s[2] - height_and_slope(terrain, s[0], s[1])[0]
            wx, wy, wh, ok = wind_here(s[0], s[1], s[2])
            vs = math.sqrt((s[3] - wx) ** 2 + (s[4] - wy) ** 2 + (s[5] - wh) ** 2)
            vs = max(vs, 1e-3)
            ph = INFLATING
            t_dep[p] = t
            dep_alt[p] = s[2]
            # power 0 is the instant model (Vehicle.kernel_tuple): fully open at once, t0 = 0
            t_open[p] = opening_time(vehicle[4], vehicle[6], vs) if power > 0.0 else 0.0
        tau = t - t_dep[p]
        if ph == INFLATING and tau + dt > t_open[p]:
            h1 = t_open[p] - tau
            if h1 > 1e-12:
                s1, ok = rk4(s, tau, h1, INFLATING, t_open[p])
            else:
                s1, ok = s, True
            s_new, ok2 = rk4(s1, tau + h1, dt - h1, MAIN, t_open[p])
            ok = ok and ok2
            ph_new = MAIN
        else:
            s_new, ok = rk4(s, tau, dt, ph, t_open[p])
            ph_new = ph
        if runaway(s_new[3], s_new[4], s_new[5], s_new[0], s_new[1], s_new[2]):
            status[p] = DIVERGED
            break
        if not ok:
            status[p] = LEFT_WIND_DOMAIN
            break
        if s_new[2] <= top and s_new[2] <= height_and_slope(terrain, s_new[0], s_new[1])[0]:
            if flat:
                th, s_imp = _hermite_ground(s, s_new, dt, top)
                inside = True
            else:
                th, s_imp, inside = _terrain_crossing(s, s_new, dt, terrain)
            s = s_imp
            ph = ph_new
            if inside:
                impact[p, 0] = s_imp[0]
                impact[p, 1] = s_imp[1]
                impact[p, 2] = t + th * dt
                impact[p, 3] = s_imp[3]
                impact[p, 4] = s_imp[4]
                impact[p, 5] = s_imp[5]
                impact[p, 6] = s_imp[2]
                status[p] = LANDED
            else:
                status[p] = OFF_TERRAIN
            if record:
                _record(hist, p, k + 1, t + th * dt, s, ph, tau + th * dt, vehicle, t_open[p])
            break
        s = s_new
        ph = ph_new
        if record:
            _record(hist, p, k + 1, t + dt, s, ph, tau + dt, vehicle, t_open[p])
    for c in range(6):
        state[p, c] = s[c]
    phase[p] = ph


@nb.njit(cache=True)
def _record(hist, p, row, t, s, ph, tau, vehicle, t_open):
    hist[p, row, 0] = t
    for c in range(6):
        hist[p, row, 1 + c] = s[c]
    hist[p, row, 7] = ph
    if ph == DROGUE:
        hist[p, row, 8] = vehicle[2]
    elif ph == INFLATING:
        hist[p, row, 8] = radius_and_rate(tau, vehicle[4], vehicle[7], t_open, vehicle[8])[0]
    else:
        hist[p, row, 8] = vehicle[4]


def empty_history():
    """A placeholder history array for runs that do not record one."""
    return np.zeros((1, 1, 9))


__all__ = ["run_drops", "DROGUE", "INFLATING", "MAIN", "RUNNING", "LANDED", "LEFT_WIND_DOMAIN",
           "TIME_LIMIT", "OFF_TERRAIN", "DIVERGED", "HISTORY_COLUMNS", "empty_history", "G0"]
