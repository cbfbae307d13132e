"""WRF model output (``wrfout`` netCDF) -> :class:`~airdrop.wind.GridWind`.

Steps, for the selected output (an index or a datetime; a time between two outputs is the
linear blend, at each point of the resampled grid, of the two outputs resampled separately, so
that a moving nest, like the Katrina sample's, which follows the storm, is handled right):

1. destagger: ``U`` from ``west_east_stag``, ``V`` from ``south_north_stag`` and ``W`` and the
   geopotential ``PH + PHB`` from ``bottom_top_stag`` to the mass points (mean of the two
   neighbours);
2. heights above ground of the mass levels: ``(PH + PHB) / g - HGT`` with g = 9.81 m s-2 (WRF's
   constant), destaggered in the vertical;
3. grid-relative to earth-relative winds (:mod:`airdrop.weather.projection`; zero rotation for
   Mercator, ``MAP_PROJ = 3``);
4. ``XLAT``/``XLONG`` to the local frame around ``origin`` (default: the grid's centre point);
5. resampling to a regular x, y, altitude grid over ``box_m`` (:mod:`airdrop.weather.gridding`).

Files in the shapes people have them: variables are found by their dimension *names*, not their
positions, so a file cropped to a subset (``west_east``/``south_north`` and their ``_stag``
twins), reduced to one output (``Time`` squeezed away, as ``xarray``'s ``isel(Time=0)`` writes
it), or with static ``XLAT``/``XLONG`` (no ``Time`` dimension) reads the same as the whole file
where the content is the same.  A field already on the mass points (destaggered by a
post-processor) is used as it is.  Output times come from ``Times``, else from ``XTIME`` or a
``Time`` variable with CF units; a file without any is read by output index only.
"""

from __future__ import annotations

from datetime import datetime
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..quality import QCReport
from ..wind import GridWind
from .checks import MAX_GROUND_GAP_M, open_netcdf
from .gridding import columns_to_grid, default_box, screen_columns
from .projection import (LATLON, earth_relative, earth_relative_cos_sin, grid_angle,
                         rotation_angle, to_local)

G_WRF = 9.81  # m s-2, WRF's gravity constant
WRF_VARIABLES = ("U", "V", "PH", "PHB", "HGT", "XLAT", "XLONG")
TIME_DIM = "Time"


def read_wrfout(path, *, time=None, origin=None, box_m=None, resolution_m=None,
                altitude_step_m: float = 100.0, top_m=None, out_of_bounds: str = "error",
                drop_altitude_m=None, max_ground_gap_m: float = MAX_GROUND_GAP_M,
                datum_m=None):
    """Read one time of a ``wrfout`` file as a 3D wind grid in the local frame.

    Parameters
    ----------
    path : path-like
        WRF output (netCDF) with ``U``, ``V`` (``W`` optional), ``PH``, ``PHB``, ``HGT``,
        ``XLAT``, ``XLONG``, ``Times``.
    time : int, str or datetime, optional
        Output index, or a time (``"2005-08-28T13:30"``) at or between the file's times (linear
        in time between the two neighbours); default the first output.
    origin : (lat, lon), optional
        Frame origin [deg]; default the grid's centre point.
    box_m : (x_min, x_max, y_min, y_max), optional
        Extent of the grid [m] around the origin; default the largest box inside the model
        domain.
    resolution_m : float, optional
        Horizontal spacing [m]; default the model's ``DX``.
    altitude_step_m, top_m
        Vertical spacing and top of the grid [m above ground]; default top: the lowest column
        top of the model (mass levels).
    out_of_bounds, drop_altitude_m, max_ground_gap_m
        See :func:`airdrop.weather.read_wind`.
    datum_m : float, optional
        Put the heights above this datum [m above sea level] instead of above each column's
        ground: ``(PH + PHB) / g - datum_m`` (what the kernels fly over a terrain,
        docs/terrain.md); the ground checks stay above each column's ground, and below a
        column's lowest level its wind is that level's.  ``source["altitude_reference"]``
        says which (``"AGL"`` or ``"datum"``).

    Returns
    -------
    GridWind
        With a ``source`` dict (time, origin, box, model levels, terrain range).
    """
    path = Path(path)
    qc = QCReport(path.name, "AGL")
    with open_netcdf(path, "WRF output", WRF_VARIABLES) as ds:
        ds.set_auto_mask(False)
        times = _times(ds)
        (i0, i1), f = select_time(times, time)
        attrs = {a: ds.getncattr(a) for a in ds.ncattrs()}
        cols = [_columns(ds, i, attrs, qc) for i in ((i0,) if f == 0.0 else (i0, i1))]
    hgt = cols[0]["hgt"]
    origin, xy, box_m = _placed(cols, origin, box_m)
    resolution_m = float(attrs.get("DX", 10000.0)) if resolution_m is None else resolution_m
    grids = []
    for c, (x, y) in zip(cols, xy):
        kw = dict(box=box_m, resolution_m=float(resolution_m),
                  altitude_step_m=float(altitude_step_m), top_m=top_m,
                  out_of_bounds=out_of_bounds, drop_altitude_m=drop_altitude_m,
                  max_ground_gap_m=max_ground_gap_m)
        height, ground = c["height"], None
        if datum_m is not None:
            ground = (c["hgt"] - float(datum_m)).ravel()
            height = height + ground[:, None]
        grids.append(columns_to_grid(path.name, x, y, height, c["wind"], ground_m=ground, **kw))
        top_m = grids[0].altitude_m[-1]  # the second time on the first time's levels
    grid = grids[0]
    if len(grids) == 2:  # linear in time at fixed points (the nest may move between outputs)
        blend = (1.0 - f) * grids[0].velocity_ms + f * grids[1].velocity_ms
        grid = GridWind(grid.x_m, grid.y_m, grid.altitude_m, blend[..., 0], blend[..., 1],
                        blend[..., 2], out_of_bounds)
    grid.source = {"kind": "wrfout", "path": str(path), "time": _when(times, i0, i1, f),
                   "times_in_file": [str(t) for t in times], "origin": tuple(origin),
                   "altitude_reference": "AGL" if datum_m is None else "datum",
                   "datum_elevation_m": None if datum_m is None else float(datum_m),
                   "box_m": tuple(float(b) for b in box_m),
                   "model_levels": int(cols[0]["height"].shape[1]),
                   "map_proj": int(attrs.get("MAP_PROJ", 0)),
                   "terrain_m": (float(hgt.min()), float(hgt.max())),
                   "ground_elevation_m": float(_nearest(hgt, *xy[0]))}
    grid.qc = qc
    return grid


def _placed(cols, origin, box_m):
    """``(origin, [(x, y) per time], box_m)``: the frame origin (default the first time's
    centre point), each time's columns in the local frame [m] and the grid's box (default
    the largest box inside every time's domain: a moving nest's common part)."""
    if origin is None:
        lat, lon = cols[0]["lat"], cols[0]["lon"]
        j, i = lat.shape[0] // 2, lat.shape[1] // 2
        origin = (float(lat[j, i]), float(lon[j, i]))
    xy = [to_local(c["lat"], c["lon"], origin) for c in cols]
    if box_m is None:
        boxes = [default_box(x, y) for x, y in xy]
        box_m = (max(b[0] for b in boxes), min(b[1] for b in boxes),
                 max(b[2] for b in boxes), min(b[3] for b in boxes))
    return origin, xy, box_m


def field_at(ds, name: str, index: int, ndim: int) -> np.ndarray:
    """Variable ``name`` at output ``index`` as float64 with ``ndim`` dimensions: the ``Time``
    axis (wherever it is) is indexed; a variable without one (static, or a one-output file
    with ``Time`` squeezed away) is the same at every output."""
    var = ds[name]
    a = np.asarray(var[:], float)
    if TIME_DIM in var.dimensions:
        a = np.take(a, index, axis=var.dimensions.index(TIME_DIM))
    if a.ndim != ndim:
        raise InputError(f"{name} dimensions", list(var.dimensions),
                         f"must be {ndim}-D in space (plus an optional {TIME_DIM})")
    return a


def destagger(a: np.ndarray, axis: int, n_mass: int, name: str) -> np.ndarray:
    """``a`` on the mass points along ``axis``: the mean of the two neighbours where it is
    staggered (``n_mass + 1`` points), as it is where it already has ``n_mass`` points."""
    n = a.shape[axis]
    if n == n_mass:
        return a
    if n == n_mass + 1:
        lo = np.take(a, np.arange(n_mass), axis=axis)
        hi = np.take(a, np.arange(1, n_mass + 1), axis=axis)
        return 0.5 * (lo + hi)
    raise InputError(f"{name} size", n, f"must be {n_mass} (mass points) or {n_mass + 1} "
                     "(staggered) along that axis: a cropped file must cut each staggered "
                     "dimension to one more point than its mass dimension")


def _columns(ds, index, attrs, qc=None) -> dict:
    """One output's model columns: positions, mass-level heights above ground and
    earth-relative ``(north, east, up)`` winds, shapes ``(ncol, nz)`` and ``(ncol, nz, 3)``."""
    hgt, lat, lon = (field_at(ds, n, index, 2) for n in ("HGT", "XLAT", "XLONG"))
    nj, ni = hgt.shape
    U, V = field_at(ds, "U", index, 3), field_at(ds, "V", index, 3)
    u = destagger(U, 2, ni, "U west_east")
    nz = u.shape[0]
    v = destagger(V, 1, nj, "V south_north")
    if "W" in ds.variables:
        w = destagger(field_at(ds, "W", index, 3), 0, nz, "W bottom_top")
    else:
        w = np.zeros_like(u)
    z = destagger((field_at(ds, "PH", index, 3) + field_at(ds, "PHB", index, 3)) / G_WRF,
                  0, nz, "PH bottom_top")
    height = z - hgt[None]
    cos_sin = ((field_at(ds, "COSALPHA", index, 2), field_at(ds, "SINALPHA", index, 2))
               if {"COSALPHA", "SINALPHA"} <= set(ds.variables) else None)
    u_e, v_n = rotate(u, v, lon, int(attrs.get("MAP_PROJ", 0)), attrs, cos_sin, lat)
    wind = np.stack([v_n, u_e, w], axis=-1).reshape(nz, -1, 3).transpose(1, 0, 2)
    height = height.reshape(nz, -1).T
    if qc is not None:
        height = screen_columns(qc, height, wind)
    return {"lat": lat, "lon": lon, "hgt": hgt, "height": height, "wind": wind}


def rotate(u, v, lon, map_proj, attrs, cos_sin=None, lat=None):
    """Grid-relative ``(u, v)`` to earth-relative ``(u_east, v_north)`` for a WRF/WPS grid.

    Lambert (1), polar stereographic (2) and Mercator (3) use the formula of
    :mod:`airdrop.weather.projection`; latitude-longitude grids (6, rotated pole included) use
    WRF's ``COSALPHA``/``SINALPHA`` where the file has them, else the angle of the grid's rows
    measured on ``lat``/``lon`` themselves (:func:`~airdrop.weather.projection.grid_angle`).
    """
    if map_proj == LATLON or map_proj not in (1, 2, 3):
        if cos_sin is not None:
            return earth_relative_cos_sin(u, v, *cos_sin)
        if lat is None:
            raise InputError("MAP_PROJ", map_proj, "needs COSALPHA and SINALPHA in the file to "
                             "rotate winds (only 1 Lambert, 2 polar, 3 Mercator have a formula)")
        return earth_relative(u, v, grid_angle(lat, lon))
    alpha = rotation_angle(lon, map_proj, float(attrs.get("TRUELAT1", 0.0)),
                           float(attrs.get("TRUELAT2", 0.0)), float(attrs.get("STAND_LON", 0.0)))
    return earth_relative(u, v, alpha)


def _times(ds) -> np.ndarray:
    """Output times: ``Times`` (WRF's strings), else ``XTIME`` or ``Time`` with CF units (as
    xarray writes decoded times back), else ``NaT`` per output (selection by index only)."""
    n = ds.dimensions[TIME_DIM].size if TIME_DIM in ds.dimensions else 1
    if "Times" not in ds.variables:
        for name in ("XTIME", TIME_DIM):
            var = ds.variables.get(name)
            if var is not None and "since" in str(getattr(var, "units", "")):
                import netCDF4

                vals = np.atleast_1d(np.asarray(var[:], float))
                dates = netCDF4.num2date(vals, var.units, getattr(var, "calendar", "standard"),
                                         only_use_cftime_datetimes=False)
                return np.array([np.datetime64(d.isoformat()) for d in np.atleast_1d(dates)],
                                dtype="datetime64[s]")
        return np.full(n, np.datetime64("NaT"), dtype="datetime64[s]")
    raw = ds["Times"][:]
    if raw.dtype.kind in "SU" and raw.ndim <= 1 and raw.dtype.itemsize > 1 + 3 * (
            raw.dtype.kind == "U"):  # strings already (an xarray round trip can give these)
        text = [str(t.decode() if isinstance(t, bytes) else t).strip()
                for t in np.atleast_1d(raw)]
    else:
        rows = np.atleast_2d(raw)
        text = ["".join(c.decode() if isinstance(c, bytes) else str(c) for c in row).strip()
                for row in rows]
    try:
        return np.array([np.datetime64(t.replace("_", "T")) for t in text])
    except ValueError:
        raise InputError("Times", text[:2], "must hold WRF times 'YYYY-MM-DD_hh:mm:ss'") from None


def select_time(times: np.ndarray, time):
    """Indices ``(i0, i1)`` and weight ``f`` of ``time`` among ``times`` (value = (1-f) at i0 +
    f at i1).  ``time`` is an index, a datetime/ISO string, or ``None`` (the first)."""
    n = len(times)
    if time is None:
        return (0, 0), 0.0
    if isinstance(time, (int, np.integer)) and not isinstance(time, bool):
        if not -n <= time < n:
            raise InputError("time", int(time), f"must be an index in [0, {n - 1}]")
        return (int(time) % n,) * 2, 0.0
    if np.issubdtype(times.dtype, np.datetime64) and np.isnat(times).any():
        raise InputError("time", str(time), "must be an output index: the file holds no output "
                         "times (no Times, XTIME or Time variable)")
    try:
        t = np.datetime64(time.isoformat() if isinstance(time, datetime) else str(time)
                          .replace("_", "T").replace(" ", "T").rstrip("Z"))
    except ValueError:
        raise InputError("time", str(time), "must be an index or an ISO time like "
                         "'2005-08-28T15:00'") from None
    t = t.astype(times.dtype)
    if t < times[0] or t > times[-1]:
        raise InputError("time", str(time), f"must lie within the file's times {times[0]} to "
                         f"{times[-1]}")
    i1 = int(np.searchsorted(times, t))
    if times[i1] == t:
        return (i1, i1), 0.0
    i0 = i1 - 1
    f = float((t - times[i0]) / (times[i1] - times[i0]))
    return (i0, i1), f


def _when(times, i0, i1, f):
    if np.isnat(times[i0]):
        return None
    t = times[i0] + (times[i1] - times[i0]) * f if f else times[i0]
    return str(np.datetime64(t, "s"))


def _nearest(field2d, x, y) -> float:
    k = int(np.argmin(x.ravel() ** 2 + y.ravel() ** 2))
    return field2d.ravel()[k]


def is_wrfout(names, attrs) -> bool:
    """Whether a netCDF file's variables/attributes look like WRF output."""
    return "WRF" in str(attrs.get("TITLE", "")).upper() and {"U", "V", "PH", "PHB"} <= names
