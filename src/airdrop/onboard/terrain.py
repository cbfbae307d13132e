"""The terrain the flight computer carries: ground heights above the datum, numpy only.

What the optimizer measures (issue 19).  The package's altitude is above the **datum** (the
scenario's reference elevation, :attr:`OnboardConfig.ground_elevation_m` above mean sea level):
GPS altitude above sea level minus the datum's elevation, the same altitude the simulator's state,
the wind column and the planner's slices use, so the slice look-up stays one interpolation.  The
height above the **ground below the package** is that altitude minus this table's height at the
measured ``(x, y)``.  The transition window ``[z_min, z_max]`` stays in datum altitudes (the
slices' axis); the safety limit is in height above the local ground: z_t* is never below
``ground(x, y) + min_height_agl_m`` (the thesis's z_min, now above the ground under the package),
evaluated at every update at the measured position, so at the update that deploys it is the
ground under the deployment point.

Where the ground under the package is unknown (outside the table, invalid position) the floor is
taken above the table's highest ground (:attr:`GroundTable.max_height_m`): deploying higher than
needed is safe, lower is not.  Nothing here raises in flight; the table is validated once, when
it is built.

The same bilinear surface as :mod:`airdrop.core.terrain` (which the simulator uses, and which this
module may not import); ``tests/unit/test_onboard_terrain.py`` checks the two against each other.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def _finite(name, value):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"onboard.terrain.{name} = {value!r}: must be a number") from None
    if not math.isfinite(v):
        raise ValueError(f"onboard.terrain.{name} = {value!r}: must be finite")
    return v


@dataclass(frozen=True, eq=False)
class GroundTable:
    """Ground heights above the datum on a regular grid (x north, y east), node ``[i, j]`` at
    ``(x0 + i dx, y0 + j dy)``; the fields of :class:`airdrop.core.terrain.TerrainTable`.

    Parameters
    ----------
    x0_m, y0_m : float
        Position of node ``[0, 0]`` [m].
    dx_m, dy_m : float
        Node spacing [m], positive.
    height_m : array_like, shape (nx, ny)
        Ground height above the datum [m], finite; a one-node axis is flat along it.

    Examples
    --------
    >>> g = GroundTable(0.0, 0.0, 100.0, 100.0, [[0.0, 10.0], [20.0, 30.0]])
    >>> h, known = g.height([50.0], [50.0])
    >>> float(h[0]), bool(known[0])
    (15.0, True)
    """

    x0_m: float
    y0_m: float
    dx_m: float
    dy_m: float
    height_m: np.ndarray

    def __post_init__(self):
        s = object.__setattr__
        for k in ("x0_m", "y0_m", "dx_m", "dy_m"):
            s(self, k, _finite(k, getattr(self, k)))
        if not (self.dx_m > 0 and self.dy_m > 0):
            raise ValueError(f"onboard.terrain.dx_m, dy_m = {self.dx_m:g}, {self.dy_m:g}: "
                             "must be > 0")
        try:
            h = np.array(self.height_m, dtype=float)
        except (TypeError, ValueError):
            raise ValueError("onboard.terrain.height_m: must be a 2-D array of numbers") from None
        if h.ndim != 2 or h.size == 0:
            raise ValueError(f"onboard.terrain.height_m: must be a non-empty 2-D array (nx, ny), "
                             f"got shape {h.shape}")
        if not np.all(np.isfinite(h)):
            raise ValueError("onboard.terrain.height_m: must be finite (no NaN or infinity)")
        h.setflags(write=False)
        s(self, "height_m", h)

    @classmethod
    def from_table(cls, table) -> "GroundTable":
        """From anything with the fields of :class:`airdrop.core.terrain.TerrainTable`."""
        return cls(table.x0_m, table.y0_m, table.dx_m, table.dy_m, table.height_m)

    @property
    def max_height_m(self) -> float:
        """The highest node [m above the datum]: the ground assumed where it is unknown."""
        return float(self.height_m.max())

    def height(self, x, y):
        """Bilinear ground height [m above the datum] at ``(x, y)`` (arrays of one shape) and
        whether it is known there (on the grid, finite position).  Where it is not known the
        height is :attr:`max_height_m`.  Never raises for float input."""
        with np.errstate(all="ignore"):
            x = np.asarray(x, dtype=float)
            y = np.asarray(y, dtype=float)
            nx, ny = self.height_m.shape
            i, fx, okx = _axis((x - self.x0_m) / self.dx_m, nx)
            j, fy, oky = _axis((y - self.y0_m) / self.dy_m, ny)
            i1 = np.minimum(i + 1, nx - 1)
            j1 = np.minimum(j + 1, ny - 1)
            h = self.height_m
            lo = h[i, j] + fx * (h[i1, j] - h[i, j])
            hi = h[i, j1] + fx * (h[i1, j1] - h[i, j1])
            out = lo + fy * (hi - lo)
            known = okx & oky
            return np.where(known, out, self.max_height_m), known


def _axis(s, n):
    """Cell index, fraction and on-grid flag along an axis of ``n`` nodes (node units ``s``)."""
    if n == 1:
        return (np.zeros(s.shape, dtype=np.intp), np.zeros(s.shape),
                np.isfinite(s))
    inside = (s >= 0.0) & (s <= n - 1.0)          # False for NaN
    sc = np.where(inside, s, 0.0)
    i = np.minimum(np.floor(sc).astype(np.intp), n - 2)
    return i, sc - i, inside
