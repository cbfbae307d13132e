"""The main-canopy RK4 in altitude shared by :mod:`.descent` and :mod:`.shooting`.

With altitude ``h`` the independent variable, the state is ``(x, y, vx, vy, vh, t, T)`` and every
derivative of Eq. (12) is divided by ``vh``; ``T`` is the Stochastic Liouville integral of
Eq. (34), ``dT/dh = Tr(J) / vh`` with ``Tr(J) = -4 c |V_rel|`` (see :mod:`.descent`).

A step from level ``k`` (half-level ``2k``) evaluates its four stages at half-levels
:data:`STAGE_HALF_LEVEL` ``= 2k, 2k + 1, 2k + 1, 2k + 2``; stage ``s + 1`` starts from the step's
start advanced by :data:`STAGE_ADVANCE` ``[s]`` times the (negative) step ``hs = -dh`` along
stage ``s``'s slope, and the step ends at ``X + hs / 6 * (k0 + 2 k1 + 2 k2 + k3)`` summed left to
right (the same additions in the same order in both kernels).  Both kernels evaluate each stage with :func:`main_slope` and the wind of
:func:`.wind_interp.winds_on_half_level`, so a sample integrated by either is the same to the bit.

The kernels take their arguments as the named tuples below (numba compiles them as tuples; a
parallel loop takes no tuple nested in a tuple, so the wind grid is a separate argument).
"""

import math
from typing import NamedTuple

import numba as nb
import numpy as np

#: Number of state components ``(x, y, vx, vy, vh, t, T)``.
NSTATE = 7

#: Descent rate [m s-1] a stalled state is held at in the slope (so it stays finite); the
#: kernels flag a state that no longer descends faster than this.
MIN_DESCENT_MS = -0.1


class MainSamples(NamedTuple):
    """Start state at the start altitude and perturbation of each sample, arrays of shape (N,)."""

    x_m: np.ndarray
    y_m: np.ndarray
    vx_ms: np.ndarray
    vy_ms: np.ndarray
    #: Vertical velocity [m s-1], negative.
    vh_ms: np.ndarray
    #: Main drag coefficient C_d [-].
    drag_coefficient: np.ndarray
    #: Wind direction offset (cos, sin) and magnitude factor [-] (Eq. 22-26).
    wind_cos: np.ndarray
    wind_sin: np.ndarray
    wind_scale: np.ndarray


class MainLevels(NamedTuple):
    """What every sample of a main-canopy descent shares, per half-level ``0 .. 2n`` (half-level
    ``2k`` is level ``k``, from the start altitude down to the ground)."""

    #: Altitude step dh [m], positive; ``n = (len(drag_per_m) - 1) // 2`` steps reach the ground.
    step_m: float
    #: ``rho S / (2 (m + m_a))`` of the main canopy [m-1] (Eq. 12).
    drag_per_m: np.ndarray
    #: ``m g / (m + m_a)`` [m s-2].
    gravity_ms2: np.ndarray
    #: Wind-grid altitude cell index (int64), or the plane index when ``wind_fraction`` is empty.
    wind_level: np.ndarray
    #: Fraction in the altitude cell [-]; empty when the wind values are one horizontal plane
    #: per half-level, ``w[k, i, j, c]`` (:func:`.wind_interp.winds_on_half_level`; needs an x and a y
    #: axis of length > 1).
    wind_fraction: np.ndarray


#: Half-level offset from ``2k`` of each stage of the step from level ``k``.
STAGE_HALF_LEVEL = (0, 1, 1, 2)

#: Fraction of the step from the step's start to the state the next stage starts from.
STAGE_ADVANCE = (0.5, 0.5, 1.0)


@nb.njit(cache=True, inline="always")
def stage_offsets(stage):
    """``(STAGE_HALF_LEVEL[stage], STAGE_ADVANCE[stage])`` as branches (the advance is 0 for
    the last stage), inlined: numba reads a global tuple at a run-time index through a
    switch per stage, which made the profile wind's descents ~15 % slower than constants."""
    if stage == 0:
        return 0, 0.5
    if stage == 1:
        return 1, 0.5
    if stage == 2:
        return 1, 1.0
    return 2, 0.0


@nb.njit(cache=True)
def main_slope(vx, vy, vh, wn, we, wu, scale, cos, sin, drag_per_m, cd, grav_ms2):
    """Slopes ``d/dh`` of ``(x, y, vx, vy, vh, t, T)`` of the main canopy, Eq. (12) and (34).

    Parameters
    ----------
    vx, vy, vh : float
        Package velocity [m s-1]; ``vh`` is held at or below :data:`MIN_DESCENT_MS`.
    wn, we, wu : float
        Wind north, east, up [m s-1] at the stage's position, before the perturbation.
    scale, cos, sin : float
        Wind magnitude factor and direction offset (cos, sin) of the sample (Eq. 22-26).
    drag_per_m : float
        ``rho S / (2 (m + m_a))`` at the stage's half-level [m-1].
    cd : float
        Main drag coefficient of the sample [-].
    grav_ms2 : float
        ``m g / (m + m_a)`` at the stage's half-level [m s-2].

    Returns
    -------
    tuple of 7 float
        ``dx/dh, dy/dh`` [-], ``dvx/dh, dvy/dh, dvh/dh`` [s-1], ``dt/dh`` [s m-1] and
        ``dT/dh = 4 c / vh`` [m-1] with ``c = drag_per_m C_d |V_rel|``.
    """
    vh = min(vh, MIN_DESCENT_MS)  # a stalled state stays finite; the kernels flag it
    rx = vx - scale * (cos * wn - sin * we)
    ry = vy - scale * (sin * wn + cos * we)
    rh = vh - wu
    c = drag_per_m * cd * math.sqrt(rx * rx + ry * ry + rh * rh)
    inv = 1.0 / vh
    return (vx * inv, vy * inv, -c * rx * inv, -c * ry * inv, (-c * rh - grav_ms2) * inv, inv,
            4.0 * c * inv)
