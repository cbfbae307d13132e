"""Wind interpolation kernel shared by every wind model.

Every wind source is handed to the kernels as one rectilinear grid: axes ``ax`` (north, x [m]),
``ay`` (east, y [m]) and ``ah`` (altitude above ground, h [m]) and values ``w[nx, ny, nh, 3]``
holding the north, east and up wind components [m s-1].  An axis of length one means "does not
vary along this axis": a constant wind is a 1x1x1 grid, a wind-stick profile a 1x1xN grid, a 3D
field a full grid.  Interpolation is (tri)linear.

The grid travels as a tuple ``wind = (ax, ay, ah, w, uniform, origin, inv_spacing, clamp)`` where
``uniform[k]`` says axis ``k`` is evenly spaced (then the cell index is computed directly),
``origin[k]`` and ``inv_spacing[k]`` describe that spacing, and ``clamp`` chooses what happens
outside the grid: clamp to the edge value (``True``) or report the point as outside (``False``).  Below the lowest altitude level the lowest level's
wind is always held: wind data seldom reach the ground exactly, and the last integration step's
stages dip below it.
"""

import numba as nb
import numpy as np


@nb.njit(cache=True)
def locate(axis, uniform, origin, inv_spacing, v, clamp_lo, clamp_hi):
    """Cell index ``i`` and fraction ``f`` of coordinate ``v`` on ``axis``.

    Returns
    -------
    i : int
        Lower cell index (0 for an axis of length one).
    f : float
        Fraction in ``[0, 1]`` between ``axis[i]`` and ``axis[i + 1]``.
    ok : bool
        False when ``v`` lies below the axis and ``clamp_lo`` is False, or above it and
        ``clamp_hi`` is False.
    """
    n = axis.shape[0]
    if n == 1:
        return 0, 0.0, True
    if v != v:  # NaN (a diverged state): no cell; int(NaN) would index anywhere
        return 0, 0.0, False
    if uniform:
        s = (v - origin) * inv_spacing
        fi = np.floor(s)
        if fi < 0.0:
            i = 0
        elif fi > n - 2:
            i = n - 2
        else:
            i = int(fi)
        f = s - i
    else:
        i = np.searchsorted(axis, v, side="right") - 1
        if i < 0:
            i = 0
        elif i > n - 2:
            i = n - 2
        f = (v - axis[i]) / (axis[i + 1] - axis[i])
    ok = True
    if f < 0.0:
        ok = clamp_lo or f > -1e-9
        f = 0.0
    elif f > 1.0:
        ok = clamp_hi or f < 1.0 + 1e-9
        f = 1.0
    return i, f, ok


@nb.njit(cache=True)
def wind_at(wind, x, y, h):
    """Wind ``(w_north, w_east, w_up)`` [m s-1] at one point; ``ok`` is False outside the grid."""
    ax, ay, ah, w, uniform, origin, inv_spacing, clamp = wind
    i, fx, okx = locate(ax, uniform[0], origin[0], inv_spacing[0], x, clamp, clamp)
    j, fy, oky = locate(ay, uniform[1], origin[1], inv_spacing[1], y, clamp, clamp)
    k, fh, okh = locate(ah, uniform[2], origin[2], inv_spacing[2], h, True, clamp)
    return blend(w, i, j, k, fx, fy, fh) + (okx and oky and okh,)


@nb.njit(cache=True)
def wind_at_level(wind, x, y, k, fh):
    """Wind at ``(x, y)`` between altitude levels ``k`` and ``k + 1`` with fraction ``fh``.

    Used by altitude-stepped kernels, which precompute ``k`` and ``fh`` once per altitude.
    """
    ax, ay, ah, w, uniform, origin, inv_spacing, clamp = wind
    i, fx, okx = locate(ax, uniform[0], origin[0], inv_spacing[0], x, clamp, clamp)
    j, fy, oky = locate(ay, uniform[1], origin[1], inv_spacing[1], y, clamp, clamp)
    return blend(w, i, j, k, fx, fy, fh) + (okx and oky,)


@nb.njit(cache=True)
def blend(w, i, j, k, fx, fy, fh):
    nx, ny, nh = w.shape[0], w.shape[1], w.shape[2]
    i1 = i + 1 if nx > 1 else i
    j1 = j + 1 if ny > 1 else j
    k1 = k + 1 if nh > 1 else k
    gx, gy, gh = 1.0 - fx, 1.0 - fy, 1.0 - fh
    out0 = 0.0
    out1 = 0.0
    out2 = 0.0
    for c in range(3):
        v = (
            gx * (gy * (gh * w[i, j, k, c] + fh * w[i, j, k1, c])
                  + fy * (gh * w[i, j1, k, c] + fh * w[i, j1, k1, c]))
            + fx * (gy * (gh * w[i1, j, k, c] + fh * w[i1, j, k1, c])
                    + fy * (gh * w[i1, j1, k, c] + fh * w[i1, j1, k1, c]))
        )
        if c == 0:
            out0 = v
        elif c == 1:
            out1 = v
        else:
            out2 = v
    return (out0, out1, out2)


@nb.njit(cache=True, parallel=True)
def wind_at_points(wind, x, y, h):
    """Vectorized :func:`wind_at` over arrays of points; returns ``(w[N, 3], ok[N])``."""
    n = x.shape[0]
    out = np.empty((n, 3))
    ok = np.empty(n, dtype=np.bool_)
    for p in nb.prange(n):
        a, b, c, good = wind_at(wind, x[p], y[p], h[p])
        out[p, 0] = a
        out[p, 1] = b
        out[p, 2] = c
        ok[p] = good
    return out, ok
