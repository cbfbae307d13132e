"""Wind interpolation kernel shared by every wind model.

Every wind source is handed to the kernels as one rectilinear grid: axes ``ax`` (north, x [m]),
``ay`` (east, y [m]) and ``ah`` (altitude above ground, h [m]) and values ``w[nx, ny, nh, 3]``
holding the north, east and up wind components [m s-1].  An axis of length one means "does not
vary along this axis": a constant wind is a 1x1x1 grid, a wind-stick profile a 1x1xN grid, a 3D
field a full grid.  Interpolation is (tri)linear.

The grid travels as a :class:`WindGrid` named tuple ``(x_m, y_m, altitude_m, velocity_ms,
uniform, origin, inv_spacing, clamp)`` where ``uniform[k]`` says axis ``k`` is evenly spaced (then
the cell index is computed directly), ``origin[k]`` and ``inv_spacing[k]`` describe that spacing,
and ``clamp`` chooses what happens outside the grid: clamp to the edge value (``True``) or report
the point as outside (``False``).  Below the lowest altitude level the lowest level's wind is
always held: wind data seldom reach the ground exactly, and the last integration step's stages
dip below it.

This module is the one home of the wind interpolation: the time-stepped drop kernel evaluates
:func:`locate` and :func:`blend` at each point; the altitude-stepped kernels
(:mod:`.descent`, :mod:`.shooting`), whose samples share their altitudes, evaluate
:func:`winds_on_half_level` for a block of lanes with the altitude cell found once per
half-level, or, for a 3D grid already interpolated in altitude to one plane per half-level,
bilinearly.
"""

from typing import NamedTuple

import numba as nb
import numpy as np


class WindGrid(NamedTuple):
    """A wind field as the kernels take it (see the module docstring)."""

    #: North axis x [m], shape (nx,).
    x_m: np.ndarray
    #: East axis y [m], shape (ny,).
    y_m: np.ndarray
    #: Altitude axis above the ground h [m], shape (nh,).
    altitude_m: np.ndarray
    #: Wind north, east, up [m s-1], shape (nx, ny, nh, 3); or, for the altitude-stepped
    #: kernels, one plane per half-level, shape (2 n + 1, nx, ny, 3) (:func:`winds_on_half_level`).
    velocity_ms: np.ndarray
    #: Per axis (x, y, h): evenly spaced (bool, shape (3,)).
    uniform: np.ndarray
    #: Per axis: first value [m] and inverse spacing [m-1] (shape (3,), used where uniform).
    origin: np.ndarray
    inv_spacing: np.ndarray
    #: Outside the grid: hold the edge value (True) or report the point as outside (False).
    clamp: bool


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
def blend(w, i, j, k, fx, fy, fh):
    """Trilinear blend of ``w[nx, ny, nh, 3]`` in the cell ``(i, j, k)`` at fractions
    ``(fx, fy, fh)``; an axis of length one is constant along it.  Returns ``(north, east, up)``
    [m s-1]."""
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


# _nrt=False: no reference counting of the arrays in here (it allocates nothing); counting the
# references of the wind arrays, which every thread shares, at each call cost more than the
# look-ups themselves
@nb.njit(cache=True, _nrt=False)
def winds_on_half_level(ax, ay, w, ux, uy, ox, oy, ix, iy, clamp, planes, pos, m, k, fh, wind_out,
                        good):
    """Wind at the positions ``(pos[0, b], pos[1, b])``, ``b < m``, of lanes on one half-level of
    an altitude-stepped kernel.

    The one wind look-up of :mod:`.descent` and :mod:`.shooting` (so both integrate the same
    numbers): the cell look-up of :func:`locate` (on x and y) and a bilinear blend on a plane or
    the trilinear one of :func:`blend`.  It works on a whole block of lanes per call, so that
    the kernels' lane loops stay free of calls.

    Parameters
    ----------
    ax, ay, w, ux, uy, ox, oy, ix, iy, clamp
        The grid (:class:`WindGrid`) unpacked: axes, values, and per-axis ``uniform``,
        ``origin``, ``inv_spacing`` of x and y.
    planes : bool
        ``w`` holds one plane per half-level (shape (2 n + 1, nx, ny, 3)) and ``k`` is the
        half-level: bilinear.  Otherwise ``w`` is the grid
        (nx, ny, nh, 3) and ``k, fh`` are the altitude cell and fraction of the half-level:
        trilinear (:func:`blend`).
    pos : ndarray, shape (>= 2, >= m)
        Positions: north x and east y [m] in the first two rows (the kernels' state arrays).
    m : int
    k : int
    fh : float
    wind_out : ndarray, shape (3, >= m)
        Written: north, east, up [m s-1] of each lane.
    good : ndarray of bool, shape (>= m,)
        Written: False where the lane lies outside the grid's x or y extent and ``clamp`` is
        False (or at a NaN position).
    """
    nx = ax.shape[0]
    ny = ay.shape[0]
    nh = w.shape[2]

    # closures, inlined here by numba; the same arithmetic as locate and blend
    def cell(axis, n, uni, o, inv, v):
        if n == 1:
            return 0, 0.0, True
        if v != v:  # NaN: no cell (int(NaN) would index anywhere)
            return 0, 0.0, False
        if uni:
            s = (v - o) * inv
            fi = np.floor(s)
            i = 0 if fi < 0.0 else (n - 2 if fi > n - 2 else int(fi))
            f = s - i
        else:
            i = np.searchsorted(axis, v, side="right") - 1
            i = 0 if i < 0 else (n - 2 if i > n - 2 else i)
            f = (v - axis[i]) / (axis[i + 1] - axis[i])
        ok = True
        if f < 0.0:
            ok = clamp or f > -1e-9
            f = 0.0
        elif f > 1.0:
            ok = clamp or f < 1.0 + 1e-9
            f = 1.0
        return i, f, ok

    if planes:
        for b in range(m):
            i, fx, okx = cell(ax, nx, ux, ox, ix, pos[0, b])
            j, fy, oky = cell(ay, ny, uy, oy, iy, pos[1, b])
            good[b] = okx and oky
            c00 = (1.0 - fx) * (1.0 - fy)
            c01 = (1.0 - fx) * fy
            c10 = fx * (1.0 - fy)
            c11 = fx * fy
            wind_out[0, b] = (c00 * w[k, i, j, 0] + c01 * w[k, i, j + 1, 0]
                              + c10 * w[k, i + 1, j, 0] + c11 * w[k, i + 1, j + 1, 0])
            wind_out[1, b] = (c00 * w[k, i, j, 1] + c01 * w[k, i, j + 1, 1]
                              + c10 * w[k, i + 1, j, 1] + c11 * w[k, i + 1, j + 1, 1])
            wind_out[2, b] = (c00 * w[k, i, j, 2] + c01 * w[k, i, j + 1, 2]
                              + c10 * w[k, i + 1, j, 2] + c11 * w[k, i + 1, j + 1, 2])
    else:
        k1 = k + 1 if nh > 1 else k
        gh = 1.0 - fh
        for b in range(m):
            i, fx, okx = cell(ax, nx, ux, ox, ix, pos[0, b])
            j, fy, oky = cell(ay, ny, uy, oy, iy, pos[1, b])
            good[b] = okx and oky
            i1 = i + 1 if nx > 1 else i
            j1 = j + 1 if ny > 1 else j
            gx, gy = 1.0 - fx, 1.0 - fy
            for c in range(3):
                wind_out[c, b] = (
                    gx * (gy * (gh * w[i, j, k, c] + fh * w[i, j, k1, c])
                          + fy * (gh * w[i, j1, k, c] + fh * w[i, j1, k1, c]))
                    + fx * (gy * (gh * w[i1, j, k, c] + fh * w[i1, j, k1, c])
                            + fy * (gh * w[i1, j1, k, c] + fh * w[i1, j1, k1, c])))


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
