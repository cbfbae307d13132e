"""The cost-map grid and polygon masks on it.

Cell ``[i, j]`` is centred at ``(x[i], y[j])``: ``i`` counts north, ``j`` east (the layout of
:class:`airdrop.distributions.Raster`).  A cell belongs to a polygon when its centre lies inside
or on the outline.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError


@dataclass(frozen=True)
class Grid:
    """Regular grid of ``shape = (nx, ny)`` cells over ``[x_min, x_max] x [y_min, y_max]`` [m]."""

    x_min: float
    x_max: float
    y_min: float
    y_max: float
    shape: tuple

    def __post_init__(self):
        if not (self.x_max > self.x_min and self.y_max > self.y_min):
            raise InputError("costmap.extent", [self.x_min, self.x_max, self.y_min, self.y_max],
                             "must span a non-empty area")

    @property
    def dx(self) -> float:
        """Cell size north [m]."""
        return (self.x_max - self.x_min) / self.shape[0]

    @property
    def dy(self) -> float:
        """Cell size east [m]."""
        return (self.y_max - self.y_min) / self.shape[1]

    @property
    def x(self) -> np.ndarray:
        """Cell-centre north coordinates [m], shape (nx,)."""
        return self.x_min + (np.arange(self.shape[0]) + 0.5) * self.dx

    @property
    def y(self) -> np.ndarray:
        """Cell-centre east coordinates [m], shape (ny,)."""
        return self.y_min + (np.arange(self.shape[1]) + 0.5) * self.dy

    def centres(self):
        """``(X, Y)`` cell centres, each of shape (nx, ny) (``indexing='ij'``)."""
        return np.meshgrid(self.x, self.y, indexing="ij")

    def key(self) -> tuple:
        return (self.x_min, self.x_max, self.y_min, self.y_max, tuple(self.shape))

    def cell_of(self, x, y):
        """``(i, j)`` of the cell holding point ``(x, y)`` [m], or None outside the grid."""
        i = int(np.floor((x - self.x_min) / self.dx))
        j = int(np.floor((y - self.y_min) / self.dy))
        if 0 <= i < self.shape[0] and 0 <= j < self.shape[1]:
            return i, j
        return None


def polygon_mask(grid: Grid, ring_xy) -> np.ndarray:
    """Boolean (nx, ny) mask of the cells whose centre lies inside the polygon ``ring_xy``
    (``(n, 2)`` [x_north, y_east] [m]); scan-line fill (:func:`ring_mask`)."""
    return ring_mask(ring_xy, grid.x_min, grid.y_min, grid.dx, grid.dy, grid.shape)


def ring_mask(ring_xy, x0, y0, dx, dy, shape) -> np.ndarray:
    """Cells of a regular raster (edges from ``(x0, y0)``, sizes ``dx``, ``dy``, ``shape``)
    whose centres lie inside the polygon ``ring_xy`` [m] (even-odd scan lines, half-open in
    x so a centre on a vertex row is counted once)."""
    r = np.asarray(ring_xy, float)
    a, b = r, np.roll(r, -1, axis=0)
    xs = x0 + (np.arange(shape[0]) + 0.5) * dx
    ys = y0 + (np.arange(shape[1]) + 0.5) * dy
    out = np.zeros(shape, bool)
    lo = np.minimum(a[:, 0], b[:, 0])
    hi = np.maximum(a[:, 0], b[:, 0])
    ok = hi > lo
    a, b, lo, hi = a[ok], b[ok], lo[ok], hi[ok]
    i0 = max(int(np.searchsorted(xs, lo.min() if lo.size else 0.0)), 0)
    i1 = int(np.searchsorted(xs, hi.max() if hi.size else 0.0))
    for i in range(i0, i1):
        x = xs[i]
        hit = (lo <= x) & (x < hi)
        if not hit.any():
            continue
        ah, bh = a[hit], b[hit]
        yc = np.sort(ah[:, 1] + (x - ah[:, 0]) * (bh[:, 1] - ah[:, 1]) / (bh[:, 0] - ah[:, 0]))
        out[i] = (np.searchsorted(yc, ys) % 2) == 1
    return out


def union_mask(grid: Grid, rings) -> np.ndarray:
    """Cells inside any of ``rings``."""
    out = np.zeros(grid.shape, bool)
    for r in rings:
        out |= polygon_mask(grid, r)
    return out
