"""Main-canopy descent "until a boundary is violated", for the thesis's shooting BVP solvers.

The integration is the one of :mod:`airdrop.core.descent` (fixed-step RK4 with altitude ``h`` as
the independent variable, state ``(x, y, vx, vy, vh, t, T)``, the same per-half-level tables, the
same stages and slopes of :mod:`airdrop.core.altitude_rk4` and the same wind look-up of
:func:`airdrop.core.wind_interp.winds_on_half_level`, so a sample integrated here is
``descend_main``'s to the bit), but every sample may stop at its own level and, optionally, at the
first level where it leaves the shrinking bounds of the modified simple shooting method (MSSM, thesis
Chapter 3, Fig. 3.6): a constant reference path at the sample's target ``(x_d, y_d)`` with a
half-width ``bound_half[level]`` per altitude level.

Levels are numbered from the start altitude (level 0) down to the ground (level ``n``).  As in the
thesis's C++ listing (Appendix A), where the bounds are checked on each state *before* the next
integration step, the bounds are checked at levels ``0 .. n - 1`` only: the ground state is never
a violation (the MSSM's final Newton correction at the ground takes over there).

Each sample is integrated by one scalar loop; samples run in parallel (``prange``), so the result
of a sample does not depend on the others or on the number of threads.
"""

import math
from typing import NamedTuple

import numba as nb
import numpy as np

from .altitude_rk4 import MIN_DESCENT_MS, NSTATE, main_slope, stage_offsets
from .descent import LEFT_WIND_DOMAIN, NOT_DESCENDING, OK
from .dynamics import DIVERGED, runaway
from .wind_interp import winds_on_half_level

OUT_OF_BOUNDS = 1

#: Columns of ``out``.
X, Y, T, VX, VY, VH, STATUS, SLE, LEVEL = range(9)


class ShootingStops(NamedTuple):
    """Where each sample stops (arrays of shape (N,) unless said)."""

    #: Level at which to stop, ``0 .. n`` (``n``: the ground), int64.
    stop_level: np.ndarray
    #: Stop at the first level ``< n`` where ``|x - ref_x| > bound_half[level]`` or
    #: ``|y - ref_y| > bound_half[level]`` (bool).
    check_bounds: np.ndarray
    #: Constant reference path (the sample's target) [m].
    ref_x_m: np.ndarray
    ref_y_m: np.ndarray
    #: Half-width of the bounds at each level [m], shape (n + 1,).
    bound_half_m: np.ndarray


@nb.njit(cache=True, parallel=True)
def shoot(samples, levels, wind, stops, out):
    """Integrate N main-canopy descents from a common start altitude down to per-sample levels.

    Parameters
    ----------
    samples : MainSamples
        Start state and perturbation of each sample
        (:class:`~airdrop.core.altitude_rk4.MainSamples`).
    levels : MainLevels
        Per half-level tables, exactly as :func:`airdrop.core.descent.descend_main` takes them
        (``n = (len(levels.drag_per_m) - 1) // 2`` steps reach the ground).
    wind : WindGrid
        Wind grid (or planes), as :func:`airdrop.core.descent.descend_main` takes it.
    stops : ShootingStops
        Stop level and MSSM bounds of each sample.
    out : ndarray, shape (N, 9)
        Written: ``x, y, t, vx, vy, vh, status, T, level`` at the level where the integration
        stopped (``status`` 0 reached ``stop_level``, 1 violated the bounds at ``level``, 2 left
        the wind domain, 4 stopped descending, 8 (``DIVERGED``) stopped at a non-finite or runaway
        state, the last sound one kept; ``T`` the SLE integral from the start altitude).
    """
    n = samples.x_m.shape[0]
    for p in nb.prange(n):
        # a sample's work arrays, allocated here so that _one runs without reference counting
        work = np.empty((3, NSTATE))
        wbuf = np.empty((5, 1))
        good = np.empty(1, dtype=np.bool_)
        _one(p, samples, levels, wind, stops, out, work, wbuf, good)


# _nrt=False: no reference counting (the work arrays come from the caller), so no atomic
# increments of the arrays every thread shares at each call of the wind look-up
@nb.njit(cache=True, _nrt=False)
def _one(p, samples, levels, wind, stops, out, work, wbuf, good):
    x0, y0, vx0, vy0, vh0, cd, wind_cos, wind_sin, wind_scale = samples
    dh = levels.step_m
    drag_coef = levels.drag_per_m
    grav = levels.gravity_ms2
    lvl_k = levels.wind_level
    lvl_f = levels.wind_fraction
    stop_level, check_bounds, ref_x, ref_y, bound_half = stops
    ax = wind.x_m
    ay = wind.y_m
    w = wind.velocity_ms
    clamp = wind.clamp
    ux, uy = wind.uniform[0], wind.uniform[1]
    ox, oy = wind.origin[0], wind.origin[1]
    ix, iy = wind.inv_spacing[0], wind.inv_spacing[1]
    # planes: the wind values are one plane per half-level (see descend_main's ``levels``)
    planes = ax.shape[0] > 1 and ay.shape[0] > 1 and lvl_f.shape[0] == 0
    nsteps = (drag_coef.shape[0] - 1) // 2

    st = work[0]
    tmp = work[1]
    acc = work[2]
    pos = wbuf[3:]
    st[0] = x0[p]
    st[1] = y0[p]
    st[2] = vx0[p]
    st[3] = vy0[p]
    st[4] = vh0[p]
    st[5] = 0.0
    st[6] = 0.0
    cdl = cd[p]
    cs = wind_cos[p]
    sn = wind_sin[p]
    sc = wind_scale[p]
    stop = stop_level[p]
    if stop > nsteps:
        stop = nsteps
    bounded = check_bounds[p]
    rx0 = ref_x[p]
    ry0 = ref_y[p]
    ok = True
    descending = True
    diverged = False
    status = OK
    level = 0
    hs = -dh
    g = hs / 6.0
    for c in range(NSTATE):
        tmp[c] = st[c]
    while True:
        if bounded and level < nsteps:
            b = bound_half[level]
            if abs(st[0] - rx0) > b or abs(st[1] - ry0) > b:
                status = OUT_OF_BOUNDS
                break
        if level >= stop:
            break
        for stage in range(4):
            # stage 0 starts from st (equal to tmp here), the others from tmp
            dl, adv = stage_offsets(stage)
            lv = 2 * level + dl
            pos[0, 0] = tmp[0]
            pos[1, 0] = tmp[1]
            winds_on_half_level(ax, ay, w, ux, uy, ox, oy, ix, iy, clamp, planes, pos, 1,
                                lvl_k[lv], 0.0 if planes else lvl_f[lv], wbuf, good)
            wn, we, wu = wbuf[0, 0], wbuf[1, 0], wbuf[2, 0]
            if not good[0]:
                ok = False
            d = main_slope(tmp[2], tmp[3], tmp[4], wn, we, wu, sc, cs, sn, drag_coef[lv], cdl,
                           grav[lv])
            for cc in range(NSTATE):
                if stage == 0:
                    acc[cc] = d[cc]
                elif stage < 3:
                    acc[cc] += 2.0 * d[cc]
                else:
                    acc[cc] += d[cc]
            if stage < 3:
                f = hs * adv
                for cc in range(NSTATE):
                    tmp[cc] = st[cc] + f * d[cc]
        for cc in range(NSTATE):
            tmp[cc] = st[cc] + g * acc[cc]
        if runaway(tmp[2], tmp[3], tmp[4], tmp[0], tmp[1], tmp[5]) or not math.isfinite(tmp[6]):
            diverged = True
            break
        for cc in range(NSTATE):
            st[cc] = tmp[cc]
        if not st[4] < MIN_DESCENT_MS:
            descending = False
        level += 1
    if diverged:
        status = DIVERGED
    elif not ok:
        status = LEFT_WIND_DOMAIN
    elif not descending:
        status = NOT_DESCENDING
    out[p, X] = st[0]
    out[p, Y] = st[1]
    out[p, T] = st[5]
    out[p, VX] = st[2]
    out[p, VY] = st[3]
    out[p, VH] = st[4]
    out[p, STATUS] = status
    out[p, SLE] = st[6]
    out[p, LEVEL] = level
