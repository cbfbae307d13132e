"""Exact distance from the points of a regular grid to the nearest of many line segments.

Plain float64 arrays in metres; nothing of the package is imported.  Used for the cost map's
minimum distance matrix ``M_ij = min_k D_k,ij`` (thesis Ch. 4, "Scenario Computation").
"""

import numba as nb
import numpy as np


@nb.njit(cache=True, inline="always")
def _point_segment(px, py, ax, ay, bx, by):
    dx = bx - ax
    dy = by - ay
    L2 = dx * dx + dy * dy
    t = 0.0
    if L2 > 0.0:
        t = ((px - ax) * dx + (py - ay) * dy) / L2
        t = min(1.0, max(0.0, t))
    ex = ax + t * dx - px
    ey = ay + t * dy - py
    return np.sqrt(ex * ex + ey * ey)


@nb.njit(cache=True)
def grid_segment_distance(xs, ys, seg, tile):
    """Distance [m] from every grid point ``(xs[i], ys[j])`` to the nearest segment.

    Parameters
    ----------
    xs, ys : float64[:]
        Increasing grid coordinates [m].
    seg : float64[:, 4]
        Segments ``(ax, ay, bx, by)`` [m]; at least one.
    tile : int
        Points per tile side: segments are pruned per tile with a bounding-box lower bound
        against the tile's best upper bound, so the result is exact.

    Returns
    -------
    float64[nx, ny]
    """
    nx, ny, ns = xs.size, ys.size, seg.shape[0]
    out = np.empty((nx, ny))
    lo_x = np.minimum(seg[:, 0], seg[:, 2])
    hi_x = np.maximum(seg[:, 0], seg[:, 2])
    lo_y = np.minimum(seg[:, 1], seg[:, 3])
    hi_y = np.maximum(seg[:, 1], seg[:, 3])
    tx = (nx + tile - 1) // tile
    ty = (ny + tile - 1) // tile
    for t in range(tx * ty):
        i0 = (t // ty) * tile
        j0 = (t % ty) * tile
        i1 = min(i0 + tile, nx)
        j1 = min(j0 + tile, ny)
        bx0, bx1 = xs[i0], xs[i1 - 1]
        by0, by1 = ys[j0], ys[j1 - 1]
        cx = 0.5 * (bx0 + bx1)
        cy = 0.5 * (by0 + by1)
        half = 0.5 * np.sqrt((bx1 - bx0) ** 2 + (by1 - by0) ** 2)
        ub = np.inf
        for k in range(ns):
            d = _point_segment(cx, cy, seg[k, 0], seg[k, 1], seg[k, 2], seg[k, 3]) + half
            ub = min(ub, d)
        cand = np.empty(ns, np.int64)
        nc = 0
        for k in range(ns):
            gx = max(0.0, max(lo_x[k] - bx1, bx0 - hi_x[k]))
            gy = max(0.0, max(lo_y[k] - by1, by0 - hi_y[k]))
            if gx * gx + gy * gy <= ub * ub:
                cand[nc] = k
                nc += 1
        for i in range(i0, i1):
            for j in range(j0, j1):
                best = np.inf
                for c in range(nc):
                    k = cand[c]
                    d = _point_segment(xs[i], ys[j], seg[k, 0], seg[k, 1], seg[k, 2],
                                       seg[k, 3])
                    if d < best:
                        best = d
                out[i, j] = best
    return out
