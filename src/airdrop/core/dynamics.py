"""Parachute-package point-mass dynamics with apparent mass, thesis Eq. (2)-(12).

All quantities are SI and expressed in the local frame of :mod:`airdrop.frame` (x north, y east,
h altitude above ground, positive up).  The functions are pure: state and parameters in,
derivative out.

Notes
-----
With ``V_rel = v_p - v_w`` (Eq. 3), apparent mass ``m_a = 4/3 k_a rho pi R^3`` (Eq. 4) and its rate
``dm_a/dt = 4 k_a rho pi R^2 dR/dt`` (Eq. 9), Newton's law on the control volume (Eq. 8) gives

    dv_p/dt = -[(rho S C_d |V_rel| + 8 k_a rho pi R^2 dR/dt) / (2 (m + m_a))] V_rel
              + m / (m + m_a) g_vec,                       g_vec = (0, 0, -g)

The thesis writes Eq. (2) without the minus sign that makes drag oppose ``V_rel``; carried into
Eq. (11)-(12) that makes the apparent-mass term appear with a minus sign relative to the drag term.
Its C++ listing (Appendix A) applies drag with the correct sign.  Physically both the drag and the
momentum given to newly entrained air decelerate the package relative to the air, so both terms
carry the same sign here.  The apparent mass' weight is cancelled by its buoyancy (Eq. 5), hence
gravity acts on ``m`` only.
"""

import math

import numba as nb

#: Standard gravitational acceleration [m s-2].
G0 = 9.80665

#: A speed no parachute package reaches [m s-1] (three times the speed of sound; a HALO package
#: in free fall at 10 km falls at about 100 m s-1, winds over 100 m s-1 are refused by the
#: readers): a state faster than this, or non-finite, is a numerical runaway, and the kernels
#: stop the trajectory with status :data:`DIVERGED` instead of reporting its numbers.
RUNAWAY_SPEED_MS = 1000.0

#: Status of a trajectory stopped for a non-finite or runaway state (every kernel).
DIVERGED = 8


@nb.njit(cache=True)
def runaway(vx, vy, vh, x, y, h):
    """True when the state is non-finite or a component of the velocity exceeds
    :data:`RUNAWAY_SPEED_MS` (``not <=`` is also true for NaN)."""
    if not (abs(vx) <= RUNAWAY_SPEED_MS and abs(vy) <= RUNAWAY_SPEED_MS
            and abs(vh) <= RUNAWAY_SPEED_MS):
        return True
    return not (math.isfinite(x) and math.isfinite(y) and math.isfinite(h))


@nb.njit(cache=True)
def apparent_mass(ka, rho, radius):
    """Apparent mass ``m_a = 4/3 k_a rho pi R^3`` [kg], Eq. (4).

    The thesis's C++ listing computes ``(4/3)`` in integer arithmetic, i.e. 1, which under-states
    the apparent mass by 25 %; the factor is computed in floating point here.
    """
    return (4.0 / 3.0) * ka * rho * math.pi * radius * radius * radius


@nb.njit(cache=True)
def acceleration(vx, vy, vh, wx, wy, wh, rho, cd, radius, rdot, ka, mass):
    """Package acceleration [m s-2] (north, east, up), Eq. (11)-(12) with the sign fix above.

    Parameters
    ----------
    vx, vy, vh : float
        Package velocity [m s-1].
    wx, wy, wh : float
        Wind velocity at the package [m s-1].
    rho : float
        Air density [kg m-3].
    cd, radius, rdot, ka : float
        Canopy drag coefficient [-], radius [m], radius rate [m s-1], apparent-mass coefficient [-].
    mass : float
        Package mass [kg].
    """
    rx = vx - wx
    ry = vy - wy
    rh = vh - wh
    speed = math.sqrt(rx * rx + ry * ry + rh * rh)
    r2 = radius * radius
    ma = (4.0 / 3.0) * ka * rho * math.pi * r2 * radius
    mt = mass + ma
    c = (rho * math.pi * r2 * cd * speed + 8.0 * ka * rho * math.pi * r2 * rdot) / (2.0 * mt)
    return -c * rx, -c * ry, -c * rh - mass * G0 / mt


@nb.njit(cache=True)
def steady_descent_rate(mass, rho, cd, area):
    """Quasi-steady descent speed ``sqrt(2 m g / (rho C_d S))`` [m s-1], Eq. (31)."""
    return math.sqrt(2.0 * mass * G0 / (rho * cd * area))
