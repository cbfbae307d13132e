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
    """Boolean (nx, ny) mask of the cells whose centre lies inside or on the polygon
    ``ring_xy`` (``(n, 2)`` [x_north, y_east] [m])."""
    import shapely

    poly = shapely.Polygon(np.asarray(ring_xy, float))
    shapely.prepare(poly)
    X, Y = grid.centres()
    return shapely.intersects_xy(poly, X, Y)


def union_mask(grid: Grid, rings) -> np.ndarray:
    """Cells inside any of ``rings``."""
    out = np.zeros(grid.shape, bool)
    for r in rings:
        out |= polygon_mask(grid, r)
    return out
