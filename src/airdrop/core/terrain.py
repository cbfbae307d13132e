"""Terrain as the kernels see it: ground height above the datum on a regular x-y grid.

The datum is the scenario's reference elevation (``[atmosphere] ground_elevation_m``, metres above
sea level), the altitude the kernels' state measures from; flat ground at the datum is the 1 x 1
table of height 0, which is today's flat-ground model exactly.
"""

from typing import NamedTuple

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
