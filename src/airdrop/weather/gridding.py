"""Resampling model columns onto the regular x, y, altitude grid of :class:`~airdrop.wind.GridWind`.

A model gives winds in columns: at the points of the model grid projected to the local frame and,
in each column, at its own heights above ground (terrain-following or pressure levels).  The
resampling is linear in both steps:

1. in each column, linear interpolation in height to the requested altitudes; below the lowest
   valid level the lowest level's wind is held (as :class:`~airdrop.wind.WindProfile` does);
   above the column's top the value is missing, so the requested top must lie below every
   column's top;
2. horizontally, linear (barycentric) interpolation on triangles of the model grid (each grid
   cell split along its diagonal), at the nodes of the requested x, y grid; nodes outside the
   data's footprint, or in a triangle touching a column without data, are an error.  (scipy's
   ``LinearNDInterpolator`` on the same points gives the same kind of result but took 7-13 s
   for the Katrina box: its evaluation is slow for many value columns.)
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..quality import MAX_PLAUSIBLE_VERTICAL_WIND_MS, MAX_PLAUSIBLE_WIND_MS
from ..wind import GridWind
from .checks import MAX_GROUND_GAP_M, altitude_reach, some_valid
from .projection import to_local


def screen_columns(qc, height_m, wind, *, below_ground=None) -> np.ndarray:
    """Quality control of model columns before gridding: record in ``qc`` (a
    :class:`~airdrop.quality.QCReport`) and drop (mark the level NaN) the levels whose wind or
    height is not finite and those with an implausible speed (horizontal over
    :data:`~airdrop.quality.MAX_PLAUSIBLE_WIND_MS`, vertical over
    :data:`~airdrop.quality.MAX_PLAUSIBLE_VERTICAL_WIND_MS`).

    Parameters
    ----------
    qc : QCReport
    height_m : ndarray, shape (ncol, nlev)
        Level heights above ground [m]; NaN marks a level already not used.
    wind : ndarray, shape (ncol, nlev, 3)
        ``(north, east, up)`` [m s-1].
    below_ground : ndarray of bool, shape (ncol, nlev), optional
        Levels the reader left out because they lie below the terrain (recorded, with their
        heights).

    Returns
    -------
    ndarray
        ``height_m`` with the dropped levels set to NaN (a new array).
    """
    h = np.array(height_m, float)
    if below_ground is not None:
        qc.add("below_ground", "dropped", count=int(below_ground.sum()),
               detail="levels below the model terrain (WPS and GRIB fill them by extrapolation)")
    bad = ~np.all(np.isfinite(wind), axis=-1) | ~np.isfinite(h)
    if below_ground is not None:
        bad &= ~below_ground
    qc.add("non_finite", "dropped", h[bad & np.isfinite(h)], count=int(bad.sum()),
           detail="levels with a missing or non-finite wind or height")
    with np.errstate(invalid="ignore"):
        fast = (np.hypot(wind[..., 0], wind[..., 1]) > MAX_PLAUSIBLE_WIND_MS) | (
            np.abs(wind[..., 2]) > MAX_PLAUSIBLE_VERTICAL_WIND_MS)
    fast &= ~bad
    qc.add("implausible_speed", "dropped", h[fast],
           detail=f"horizontal wind over {MAX_PLAUSIBLE_WIND_MS:g} m/s or vertical over "
                  f"{MAX_PLAUSIBLE_VERTICAL_WIND_MS:g} m/s")
    h[bad | fast] = np.nan
    return h


def axis(lo: float, hi: float, step: float) -> np.ndarray:
    """Regular axis from ``lo`` to ``hi`` (inclusive when it divides evenly) [m]."""
    n = int(np.floor((hi - lo) / step + 1e-9)) + 1
    return lo + step * np.arange(max(n, 1))


def local_grid(lat, lon, origin=None, box_m=None):
    """A model grid's points in the local frame: ``(x, y, origin, box_m)``.

    ``lat``, ``lon`` [deg] have the grid's 2-D shape; ``origin`` (lat, lon) defaults to the
    grid's middle point, ``x``, ``y`` are north and east of it [m] (:func:`~.projection.to_local`)
    and ``box_m`` defaults to :func:`default_box` of the footprint.
    """
    if origin is None:
        j, i = lat.shape[0] // 2, lat.shape[1] // 2
        origin = (float(lat[j, i]), float(lon[j, i]))
    x, y = to_local(lat, lon, origin)
    return x, y, origin, (default_box(x, y) if box_m is None else box_m)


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
                    drop_altitude_m=None, max_ground_gap_m=MAX_GROUND_GAP_M,
                    ground_m=None) -> GridWind:
    """Resample columns of wind to a :class:`~airdrop.wind.GridWind`.

    Parameters
    ----------
    name : str
        Source named in error messages.
    x, y : ndarray, shape (nj, ni)
        Column positions of the (structured) model grid in the local frame (north, east) [m];
        ``ncol = nj * ni`` in row-major order.
    height_m : ndarray, shape (ncol, nlev)
        Level heights [m] above the columns' reference: the ground under each column, or a
        datum when ``ground_m`` is given; NaN marks a level not to use (below the terrain,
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
    ground_m : ndarray, shape (ncol,), optional
        The ground under each column in the same reference as ``height_m`` [m]; default 0
        (heights above the local ground).  With it the ground-gap and drop-altitude checks
        are made above each column's ground, the altitude axis starts at the lowest ground
        (rounded down to the step) when that is below 0, and below a column's lowest level
        the wind is that level's (``numpy.interp`` holds the end value).
    """
    shape = np.shape(x)
    if len(shape) != 2:
        raise ValueError("columns_to_grid needs the model grid's 2-D x, y arrays")
    x, y = np.ravel(x), np.ravel(y)
    ok = np.isfinite(height_m) & np.all(np.isfinite(wind), axis=-1)
    some_valid(name, ok)
    used = ok.any(axis=1)
    g = np.zeros(x.size) if ground_m is None else np.asarray(ground_m, float).ravel()
    lowest = np.where(ok, height_m, np.inf).min(axis=1)[used]
    tops = np.where(ok, height_m, -np.inf).max(axis=1)[used]
    column_top = float(tops.min())
    altitude_reach(name, float((lowest - g[used]).max()), float((tops - g[used]).min()),
                   drop_altitude_m, max_ground_gap_m)
    if top_m is None:
        top_m = np.floor(column_top / altitude_step_m) * altitude_step_m
    elif top_m > column_top:
        raise InputError("top_m", float(top_m), f"must be <= {column_top:.0f} m, the lowest "
                         f"column top of {name}")
    bottom = min(0.0, float(np.floor(g[used].min() / altitude_step_m) * altitude_step_m))
    h_axis = axis(bottom, float(top_m), altitude_step_m)
    if h_axis.size < 2:
        raise InputError("altitude_step_m", altitude_step_m, f"must be < the data's top "
                         f"({top_m:.0f} m)")
    prof = _columns_on_axis(height_m, wind, ok, used, h_axis)
    x0, x1, y0, y1 = (float(b) for b in box)
    if not (x1 > x0 and y1 > y0):
        raise InputError("box_m", list(box), "must be [x_min, x_max, y_min, y_max] with "
                         "x_min < x_max and y_min < y_max")
    xa, ya = axis(x0, x1, resolution_m), axis(y0, y1, resolution_m)
    if xa.size < 2 or ya.size < 2:
        raise InputError("resolution_m", resolution_m, f"must be smaller than the box "
                         f"({x1 - x0:.0f} m x {y1 - y0:.0f} m)")
    X, Y = np.meshgrid(xa, ya, indexing="ij")
    query = np.column_stack([X.ravel(), Y.ravel()])
    out = _structured_linear(x.reshape(shape), y.reshape(shape), prof.reshape(x.size, -1), query)
    if not np.all(np.isfinite(out)):
        raise InputError("box_m", [x0, x1, y0, y1],
                         f"reaches outside the data of {name} (x {x.min():.0f} to "
                         f"{x.max():.0f} m, y {y.min():.0f} to {y.max():.0f} m around the "
                         "origin); choose a smaller box or another origin")
    out = out.reshape(xa.size, ya.size, h_axis.size, 3)
    return GridWind(xa, ya, h_axis, out[..., 0], out[..., 1], out[..., 2], out_of_bounds)


def _columns_on_axis(height_m, wind, ok, used, h_axis):
    """Each used column's valid levels interpolated in height to ``h_axis`` (ncol, nh, 3);
    ends held (``numpy.interp``), unused columns NaN."""
    prof = np.full((height_m.shape[0], h_axis.size, 3), np.nan)
    for i in np.flatnonzero(used):
        z = height_m[i, ok[i]]
        order = np.argsort(z)
        for c in range(3):
            prof[i, :, c] = np.interp(h_axis, z[order], wind[i, ok[i], c][order])
    return prof


def _structured_linear(X2, Y2, values, query):
    """Linear interpolation on a structured 2-D grid of points, NaN outside it.

    Each grid cell ``(j, i)-(j+1, i+1)`` is split into the triangles ``00-01-11`` and
    ``00-11-10``; a query point takes the barycentric mean of the triangle that holds it.  The
    cell is searched among the four around the nearest grid point (a k-d tree query), so the
    cost does not depend on how the query points lie in the grid.

    Parameters
    ----------
    X2, Y2 : ndarray, shape (nj, ni)
        Grid point positions [m].
    values : ndarray, shape (nj * ni, nv)
        Values at the grid points (row-major).
    query : ndarray, shape (nq, 2)
        Points ``(x, y)`` to interpolate at [m].
    """
    from scipy.spatial import cKDTree

    nj, ni = X2.shape
    pts = np.column_stack([X2.ravel(), Y2.ravel()])
    _, near = cKDTree(pts).query(query)
    j0, i0 = np.divmod(near, ni)
    best_w = np.full(len(query), -np.inf)
    best_w3 = np.zeros((len(query), 3))
    best_idx = np.zeros((len(query), 3), dtype=np.int64)
    for dj in (-1, 0):
        for di in (-1, 0):
            j = np.clip(j0 + dj, 0, nj - 2)
            i = np.clip(i0 + di, 0, ni - 2)
            k00, k01 = j * ni + i, j * ni + i + 1
            k10, k11 = k00 + ni, k01 + ni
            for tri in ((k00, k01, k11), (k00, k11, k10)):
                a, b, c = (pts[t] for t in tri)
                v0, v1, v2 = b - a, c - a, query - a
                det = v0[:, 0] * v1[:, 1] - v1[:, 0] * v0[:, 1]
                with np.errstate(divide="ignore", invalid="ignore"):
                    l1 = (v2[:, 0] * v1[:, 1] - v1[:, 0] * v2[:, 1]) / det
                    l2 = (v0[:, 0] * v2[:, 1] - v2[:, 0] * v0[:, 1]) / det
                w3 = np.column_stack([1.0 - l1 - l2, l1, l2])
                wmin = np.where(np.isfinite(w3).all(axis=1), w3.min(axis=1), -np.inf)
                better = wmin > best_w
                best_w = np.where(better, wmin, best_w)
                best_w3[better] = w3[better]
                best_idx[better] = np.column_stack(tri)[better]
    out = np.einsum("nk,nkv->nv", best_w3, values[best_idx])
    out[best_w < -1e-9] = np.nan
    return out

