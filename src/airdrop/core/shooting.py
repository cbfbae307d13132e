"""Main-canopy descent "until a boundary is violated", for the thesis's shooting BVP solvers.

The integration is the one of :mod:`airdrop.core.descent` (fixed-step RK4 with altitude ``h`` as
the independent variable, state ``(x, y, vx, vy, vh, t, T)``, the same per-half-level tables and
the same arithmetic), but every sample may stop at its own level and, optionally, at the first
level where it leaves the shrinking bounds of the modified simple shooting method (MSSM, thesis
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

import numba as nb
import numpy as np

from .dynamics import DIVERGED, runaway

OK = 0
OUT_OF_BOUNDS = 1
LEFT_WIND_DOMAIN = 2
NOT_DESCENDING = 4

#: Columns of ``out``.
X, Y, T, VX, VY, VH, STATUS, SLE, LEVEL = range(9)


@nb.njit(cache=True, parallel=True)
def shoot(x0, y0, vx0, vy0, vh0, cd, wind_cos, wind_sin, wind_scale, dh, drag_coef, grav,
          lvl_k, lvl_f, wind, stop_level, check_bounds, ref_x, ref_y, bound_half, out):
    """Integrate N main-canopy descents from a common start altitude down to per-sample levels.

    Parameters
    ----------
    x0, y0, vx0, vy0, vh0 : ndarray, shape (N,)
        Initial position [m] and velocity [m s-1] at the start altitude (``vh0 < 0``).
    cd, wind_cos, wind_sin, wind_scale : ndarray, shape (N,)
        Main drag coefficient and wind perturbation per sample (Eq. 22-26).
    dh : float
        Altitude step [m], positive; ``n = (len(drag_coef) - 1) // 2`` steps reach the ground.
    drag_coef, grav, lvl_k, lvl_f : ndarray, shape (2 n + 1,)
        Per half-level tables exactly as :func:`airdrop.core.descent.descend_main` takes them.
    wind : tuple
        Wind grid, see :mod:`airdrop.core.wind_interp`.
    stop_level : ndarray of int64, shape (N,)
        Level at which to stop, ``0 .. n`` (``n``: the ground).
    check_bounds : ndarray of bool, shape (N,)
        Stop at the first level ``< n`` where ``|x - ref_x| > bound_half[level]`` or
        ``|y - ref_y| > bound_half[level]``.
    ref_x, ref_y : ndarray, shape (N,)
        Constant reference path (the sample's target) [m].
    bound_half : ndarray, shape (n + 1,)
        Half-width of the bounds at each level [m].
    out : ndarray, shape (N, 9)
        Written: ``x, y, t, vx, vy, vh, status, T, level`` at the level where the integration
        stopped (``status`` 0 reached ``stop_level``, 1 violated the bounds at ``level``, 2 left
        the wind domain, 4 stopped descending, 8 (``DIVERGED``) stopped at a non-finite or runaway
        state, the last sound one kept; ``T`` the SLE integral from the start altitude).
    """
    n = x0.shape[0]
    for p in nb.prange(n):
        _one(p, x0, y0, vx0, vy0, vh0, cd, wind_cos, wind_sin, wind_scale, dh, drag_coef, grav,
             lvl_k, lvl_f, wind, stop_level, check_bounds, ref_x, ref_y, bound_half, out)


@nb.njit(cache=True)
def _one(p, x0, y0, vx0, vy0, vh0, cd, wind_cos, wind_sin, wind_scale, dh, drag_coef, grav,
         lvl_k, lvl_f, wind, stop_level, check_bounds, ref_x, ref_y, bound_half, out):
    ax, ay, ah, w, uniform, origin, inv_spacing, clamp = wind
    nx = ax.shape[0]
    ny = ay.shape[0]
    nh = w.shape[2]
    nsteps = (drag_coef.shape[0] - 1) // 2
    ux_uniform = uniform[0]
    uy_uniform = uniform[1]
    ox = origin[0]
    oy = origin[1]
    ix = inv_spacing[0]
    iy = inv_spacing[1]

    # The cell look-up and the blend repeat airdrop.core.descent's lane code term by term, so a
    # trajectory integrated here equals descend_main's to the last bit.
    def cell(axis, nn, uni, o, inv, v):
        if nn == 1:
            return 0, 0.0, True
        if v != v:  # NaN: no cell (int(NaN) would index anywhere)
            return 0, 0.0, False
        if uni:
            s = (v - o) * inv
            fi = math.floor(s)
            i = 0 if fi < 0.0 else (nn - 2 if fi > nn - 2 else int(fi))
            f = s - i
        else:
            i = np.searchsorted(axis, v, side="right") - 1
            i = 0 if i < 0 else (nn - 2 if i > nn - 2 else i)
            f = (v - axis[i]) / (axis[i + 1] - axis[i])
        good = True
        if f < 0.0:
            good = clamp or f > -1e-9
            f = 0.0
        elif f > 1.0:
            good = clamp or f < 1.0 + 1e-9
            f = 1.0
        return i, f, good

    def wind_lane(x, y, k, fh):
        i, fx, okx = cell(ax, nx, ux_uniform, ox, ix, x)
        j, fy, oky = cell(ay, ny, uy_uniform, oy, iy, y)
        i1 = i + 1 if nx > 1 else i
        j1 = j + 1 if ny > 1 else j
        k1 = k + 1 if nh > 1 else k
        gx, gy, gh = 1.0 - fx, 1.0 - fy, 1.0 - fh
        c00 = gx * gy
        c01 = gx * fy
        c10 = fx * gy
        c11 = fx * fy
        wn = (c00 * (gh * w[i, j, k, 0] + fh * w[i, j, k1, 0])
              + c01 * (gh * w[i, j1, k, 0] + fh * w[i, j1, k1, 0])
              + c10 * (gh * w[i1, j, k, 0] + fh * w[i1, j, k1, 0])
              + c11 * (gh * w[i1, j1, k, 0] + fh * w[i1, j1, k1, 0]))
        we = (c00 * (gh * w[i, j, k, 1] + fh * w[i, j, k1, 1])
              + c01 * (gh * w[i, j1, k, 1] + fh * w[i, j1, k1, 1])
              + c10 * (gh * w[i1, j, k, 1] + fh * w[i1, j, k1, 1])
              + c11 * (gh * w[i1, j1, k, 1] + fh * w[i1, j1, k1, 1]))
        wu = (c00 * (gh * w[i, j, k, 2] + fh * w[i, j, k1, 2])
              + c01 * (gh * w[i, j1, k, 2] + fh * w[i, j1, k1, 2])
              + c10 * (gh * w[i1, j, k, 2] + fh * w[i1, j, k1, 2])
              + c11 * (gh * w[i1, j1, k, 2] + fh * w[i1, j1, k1, 2]))
        return wn, we, wu, okx and oky

    st = np.empty(7)
    tmp = np.empty(7)
    kk = np.empty((4, 7))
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
    q = 0.5 * hs
    g = hs / 6.0
    while True:
        if bounded and level < nsteps:
            b = bound_half[level]
            if abs(st[0] - rx0) > b or abs(st[1] - ry0) > b:
                status = OUT_OF_BOUNDS
                break
        if level >= stop:
            break
        lev = 2 * level
        for stage in range(4):
            lv = lev if stage == 0 else (lev + 1 if stage < 3 else lev + 2)
            if stage == 0:
                for c in range(7):
                    tmp[c] = st[c]
            wn, we, wu, good = wind_lane(tmp[0], tmp[1], lvl_k[lv], lvl_f[lv])
            if not good:
                ok = False
            vx = tmp[2]
            vy = tmp[3]
            vh = min(tmp[4], -0.1)  # a stalled sample stays finite; flagged below
            rx = vx - sc * (cs * wn - sn * we)
            ry = vy - sc * (sn * wn + cs * we)
            rh = vh - wu
            c = drag_coef[lv] * cdl * math.sqrt(rx * rx + ry * ry + rh * rh)
            inv = 1.0 / vh
            kk[stage, 0] = vx * inv
            kk[stage, 1] = vy * inv
            kk[stage, 2] = -c * rx * inv
            kk[stage, 3] = -c * ry * inv
            kk[stage, 4] = (-c * rh - grav[lv]) * inv
            kk[stage, 5] = inv
            kk[stage, 6] = 4.0 * c * inv
            if stage < 3:
                f = q if stage < 2 else hs
                for cc in range(7):
                    tmp[cc] = st[cc] + f * kk[stage, cc]
        for cc in range(7):
            tmp[cc] = st[cc] + g * (kk[0, cc] + 2.0 * kk[1, cc] + 2.0 * kk[2, cc] + kk[3, cc])
        if runaway(tmp[2], tmp[3], tmp[4], tmp[0], tmp[1], tmp[5]) or not math.isfinite(tmp[6]):
            diverged = True
            break
        for cc in range(7):
            st[cc] = tmp[cc]
        if not st[4] < -0.1:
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
