"""Resampling model columns onto the regular x, y, altitude grid of :class:`~airdrop.wind.GridWind`.

A model gives winds in columns: at scattered horizontal points (the projected model grid) and,
in each column, at its own heights above ground (terrain-following or pressure levels).  The
resampling is linear in both steps:

1. in each column, linear interpolation in height to the requested altitudes; below the lowest
   valid level the lowest level's wind is held (as :class:`~airdrop.wind.WindProfile` does);
   above the column's top the value is missing, so the requested top must lie below every
   column's top;
2. horizontally, linear (barycentric) interpolation on the Delaunay triangulation of the
   column positions, at the nodes of the requested x, y grid; nodes outside the data's
   footprint are an error.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..wind import GridWind
from .checks import MAX_GROUND_GAP_M, altitude_reach, some_valid


def axis(lo: float, hi: float, step: float) -> np.ndarray:
    """Regular axis from ``lo`` to ``hi`` (inclusive when it divides evenly) [m]."""
    n = int(np.floor((hi - lo) / step + 1e-9)) + 1
    return lo + step * np.arange(max(n, 1))


def default_box(x, y, centre=(0.0, 0.0), fraction: float = 1.0):
    """The largest axis-aligned box inside a (roughly rectangular) model grid's footprint.

    ``x``, ``y`` have the model grid's 2-D shape ``(south_north, west_east)``; the box is bounded
    by the innermost point of each edge row/column, then shrunk about ``centre`` by ``fraction``.
    """
    x_lo, x_hi = np.max(x[0]), np.min(x[-1])
    y_lo, y_hi = np.max(y[:, 0]), np.min(y[:, -1])
    cx, cy = centre
    return (cx - fraction * (cx - x_lo), cx + fraction * (x_hi - cx),
            cy - fraction * (cy - y_lo), cy + fraction * (y_hi - cy))


def columns_to_grid(name, x, y, height_m, wind, *, box, resolution_m: float,
                    altitude_step_m: float, top_m=None, out_of_bounds="error",
                    drop_altitude_m=None, max_ground_gap_m=MAX_GROUND_GAP_M) -> GridWind:
    """Resample columns of wind to a :class:`~airdrop.wind.GridWind`.

    Parameters
    ----------
    name : str
        Source named in error messages.
    x, y : ndarray, shape (ncol,)
        Column positions in the local frame (north, east) [m].
    height_m : ndarray, shape (ncol, nlev)
        Level heights above ground [m]; NaN marks a level not to use (below the terrain,
        missing).
    wind : ndarray, shape (ncol, nlev, 3)
        ``(north, east, up)`` [m s-1] at the levels.
    box : (x_min, x_max, y_min, y_max)
        Requested horizontal extent [m].
    resolution_m, altitude_step_m : float
        Horizontal and vertical grid spacing [m].
    top_m : float, optional
        Highest altitude of the grid [m]; default the lowest column top (rounded down to the
        step).
    """
    from scipy.interpolate import LinearNDInterpolator

    ok = np.isfinite(height_m) & np.all(np.isfinite(wind), axis=-1)
    some_valid(name, ok)
    used = ok.any(axis=1)
    x, y, height_m, wind, ok = x[used], y[used], height_m[used], wind[used], ok[used]
    lowest = np.where(ok, height_m, np.inf).min(axis=1)
    tops = np.where(ok, height_m, -np.inf).max(axis=1)
    column_top = float(tops.min())
    altitude_reach(name, float(lowest.max()), column_top, drop_altitude_m, max_ground_gap_m)
    if top_m is None:
        top_m = np.floor(column_top / altitude_step_m) * altitude_step_m
    elif top_m > column_top:
        raise InputError("top_m", float(top_m), f"must be <= {column_top:.0f} m, the lowest "
                         f"column top of {name}")
    h_axis = axis(0.0, float(top_m), altitude_step_m)
    if h_axis.size < 2:
        raise InputError("altitude_step_m", altitude_step_m, f"must be < the data's top "
                         f"({top_m:.0f} m)")
    prof = np.empty((x.size, h_axis.size, 3))
    for i in range(x.size):
        z = height_m[i, ok[i]]
        order = np.argsort(z)
        for c in range(3):
            prof[i, :, c] = np.interp(h_axis, z[order], wind[i, ok[i], c][order])
    x0, x1, y0, y1 = (float(b) for b in box)
    if not (x1 > x0 and y1 > y0):
        raise InputError("box_m", list(box), "must be [x_min, x_max, y_min, y_max] with "
                         "x_min < x_max and y_min < y_max")
    xa, ya = axis(x0, x1, resolution_m), axis(y0, y1, resolution_m)
    if xa.size < 2 or ya.size < 2:
        raise InputError("resolution_m", resolution_m, f"must be smaller than the box "
                         f"({x1 - x0:.0f} m x {y1 - y0:.0f} m)")
    X, Y = np.meshgrid(xa, ya, indexing="ij")
    interp = LinearNDInterpolator(np.column_stack([x, y]), prof.reshape(x.size, -1))
    out = interp(X.ravel(), Y.ravel())
    if not np.all(np.isfinite(out)):
        raise InputError("box_m", [x0, x1, y0, y1],
                         f"reaches outside the data of {name} (x {x.min():.0f} to "
                         f"{x.max():.0f} m, y {y.min():.0f} to {y.max():.0f} m around the "
                         "origin); choose a smaller box or another origin")
    out = out.reshape(xa.size, ya.size, h_axis.size, 3)
    return GridWind(xa, ya, h_axis, out[..., 0], out[..., 1], out[..., 2], out_of_bounds)
