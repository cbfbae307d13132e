"""Terrain as the kernels see it: ground height above the datum on a regular x-y grid.

The datum is the scenario's reference elevation (``[atmosphere] ground_elevation_m``, metres above
sea level), the altitude the kernels' state measures from; flat ground at the datum is the 1 x 1
table of height 0, which is today's flat-ground model exactly.

The look-ups (:func:`height_and_slope`, :func:`heights`) are bilinear between the nodes; outside
the grid they return the nearest edge's height with zero slope and say so (``inside`` False),
and the caller decides what that means (:mod:`airdrop.core.drop` stops a drop that reaches the
ground there with status ``OFF_TERRAIN``).
"""

import math
from typing import NamedTuple

import numba as nb
import numpy as np


class TerrainTable(NamedTuple):
    """Ground heights on a regular grid in the local frame (x north, y east; see airdrop.frame).

    Attributes
    ----------
    x0_m, y0_m : float
        Local-frame coordinates of node ``[0, 0]`` [m].
    dx_m, dy_m : float
        Node spacing along x and y [m], positive.
    height_m : ndarray, shape (nx, ny), float64, C-contiguous
        Ground height above the datum at node ``[i, j]`` = ``(x0 + i dx, y0 + j dy)`` [m]; a
        1 x 1 table is flat ground at that height.
    """

    x0_m: float
    y0_m: float
    dx_m: float
    dy_m: float
    height_m: np.ndarray


def flat_table(height_m: float = 0.0) -> TerrainTable:
    """Flat ground ``height_m`` above the datum (the default: the datum itself)."""
    return TerrainTable(0.0, 0.0, 1.0, 1.0, np.full((1, 1), float(height_m)))


def kernel_tuple(table: TerrainTable) -> tuple:
    """``(x0, y0, dx, dy, height, top)`` as the numba look-ups take it (``top``: the highest
    node, above which no drop needs a look-up)."""
    h = np.ascontiguousarray(table.height_m, dtype=np.float64)
    return (float(table.x0_m), float(table.y0_m), float(table.dx_m), float(table.dy_m), h,
            float(h.max()))


@nb.njit(cache=True)
def _axis(s, n):
    """Cell index, fraction in the cell and whether ``s`` (node units) lies on the grid, for
    an axis of ``n`` nodes; one node is flat along the axis (always on the grid)."""
    if n == 1:
        return 0, 0.0, True
    inside = 0.0 <= s <= n - 1.0           # False for NaN
    if not inside:
        s = min(max(s, 0.0), n - 1.0) if s == s else 0.0
    i = min(int(math.floor(s)), n - 2)
    return i, s - i, inside


@nb.njit(cache=True)
def height_and_slope(terrain, x, y):
    """Bilinear ground height above the datum at ``(x, y)`` [m] and its slope.

    Parameters
    ----------
    terrain : tuple
        :func:`kernel_tuple`.
    x, y : float
        Local-frame position, north and east [m].

    Returns
    -------
    height : float
        Ground height above the datum [m]; outside the grid, the nearest edge's.
    dh_dx, dh_dy : float
        Slope of the bilinear surface along x and y [m m-1]; 0 along an axis off the grid.
    inside : bool
        Whether ``(x, y)`` lies on the grid (a one-node axis is unbounded).
    """
    x0, y0, dx, dy, hgt, _ = terrain
    nx, ny = hgt.shape
    i, fx, inx = _axis((x - x0) / dx, nx)
    j, fy, iny = _axis((y - y0) / dy, ny)
    i1 = i + 1 if nx > 1 else i
    j1 = j + 1 if ny > 1 else j
    h00, h10, h01, h11 = hgt[i, j], hgt[i1, j], hgt[i, j1], hgt[i1, j1]
    lo = h00 + fx * (h10 - h00)
    hi = h01 + fx * (h11 - h01)
    h = lo + fy * (hi - lo)
    gx = 0.0
    gy = 0.0
    if nx > 1 and inx:
        gx = ((h10 - h00) * (1.0 - fy) + (h11 - h01) * fy) / dx
    if ny > 1 and iny:
        gy = (hi - lo) / dy
    return h, gx, gy, inx and iny


@nb.njit(cache=True)
def heights(terrain, x, y):
    """:func:`height_and_slope` over 1-d arrays ``x``, ``y``: ``(height, dh_dx, dh_dy,
    inside)`` arrays."""
    n = x.shape[0]
    h = np.empty(n)
    gx = np.empty(n)
    gy = np.empty(n)
    ok = np.empty(n, dtype=np.bool_)
    for k in range(n):
        h[k], gx[k], gy[k], ok[k] = height_and_slope(terrain, x[k], y[k])
    return h, gx, gy, ok
