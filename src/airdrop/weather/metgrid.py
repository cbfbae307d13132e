"""WPS metgrid output (``met_em`` netCDF, pressure levels) -> :class:`~airdrop.wind.GridWind`.

``UU`` (``west_east_stag``) and ``VV`` (``south_north_stag``) are destaggered to the mass
points and rotated from grid-relative to earth-relative (:mod:`airdrop.weather.projection`).
Level heights are the geopotential heights ``GHT`` [m above sea level] minus the terrain
``HGT_M``.  A pressure level is used in a column only where it lies above the terrain: WPS fills
the levels below the ground with extrapolated values (near 0.2-0.5 m s-1 in the bundled file).
The first level of a met_em file is the surface (``GHT == HGT_M``); its winds are the 10 m winds,
so they are placed 10 m above ground.

With ``datum_m`` (a scenario with a terrain, docs/terrain.md) the heights are above that datum
instead, ``GHT - datum_m`` per column (the surface level at ``HGT_M + 10 - datum_m``), so the
wind is on the altitudes the kernels fly at; the levels used are the same.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..quality import QCReport
from .checks import MAX_GROUND_GAP_M, open_netcdf
from .gridding import columns_to_grid, local_grid, screen_columns
from .wrf import _times, destagger, field_at, rotate

MET_EM_VARIABLES = ("UU", "VV", "GHT", "HGT_M", "XLAT_M", "XLONG_M")
SURFACE_WIND_HEIGHT_M = 10.0


def read_met_em(path, *, origin=None, box_m=None, resolution_m=None,
                altitude_step_m: float = 100.0, top_m=None, out_of_bounds: str = "error",
                drop_altitude_m=None, max_ground_gap_m: float = MAX_GROUND_GAP_M,
                datum_m=None):
    """Read a WPS ``met_em`` file as a 3D wind grid in the local frame.

    Parameters are those of :func:`airdrop.weather.wrf.read_wrfout` (one time per file, so no
    ``time``; ``datum_m`` as there).  The vertical velocity is zero (met_em files carry none).
    """
    path = Path(path)
    qc = QCReport(path.name, "AGL")
    with open_netcdf(path, "WPS met_em", MET_EM_VARIABLES) as ds:
        ds.set_auto_mask(False)
        t0 = _times(ds)[0]
        time = None if np.isnat(t0) else str(t0)
        hgt, lat, lon = (field_at(ds, n, 0, 2) for n in ("HGT_M", "XLAT_M", "XLONG_M"))
        nj, ni = hgt.shape
        UU, VV, ght = (field_at(ds, n, 0, 3) for n in ("UU", "VV", "GHT"))
        attrs = {a: ds.getncattr(a) for a in ds.ncattrs()}
        cos_sin = ((field_at(ds, "COSALPHA", 0, 2), field_at(ds, "SINALPHA", 0, 2))
                   if {"COSALPHA", "SINALPHA"} <= set(ds.variables) else None)
    u = destagger(UU, 2, ni, "UU west_east")
    v = destagger(VV, 1, nj, "VV south_north")
    map_proj = int(attrs.get("MAP_PROJ", 0))
    u_e, v_n = rotate(u, v, lon, map_proj, attrs, cos_sin, lat)
    agl = ght - hgt[None]
    surface = np.abs(agl) < 1.0
    below = (agl < 1.0) & ~surface
    height = np.where(surface, SURFACE_WIND_HEIGHT_M, np.where(agl >= 1.0, agl, np.nan))
    ground = None
    if datum_m is not None:  # above the datum: the same levels, shifted by each column's ground
        ground = (hgt - float(datum_m)).ravel()
        height = height + (hgt - float(datum_m))[None]
    x, y, origin, box_m = local_grid(lat, lon, origin, box_m)
    resolution_m = float(attrs.get("DX", 1000.0)) if resolution_m is None else resolution_m
    nz = u.shape[0]
    wind = np.stack([v_n, u_e, np.zeros_like(u)], axis=-1).reshape(nz, -1, 3).transpose(1, 0, 2)
    height = screen_columns(qc, height.reshape(nz, -1).T, wind,
                            below_ground=below.reshape(nz, -1).T)
    grid = columns_to_grid(path.name, x, y, height, wind,
                           box=box_m, resolution_m=float(resolution_m),
                           altitude_step_m=float(altitude_step_m), top_m=top_m,
                           out_of_bounds=out_of_bounds, drop_altitude_m=drop_altitude_m,
                           max_ground_gap_m=max_ground_gap_m, ground_m=ground)
    used = np.isfinite(height).T
    grid.source = {"kind": "met_em", "path": str(path), "time": time, "origin": tuple(origin),
                   "altitude_reference": "AGL" if datum_m is None else "datum",
                   "datum_elevation_m": None if datum_m is None else float(datum_m),
                   "ground_elevation_m": float(hgt.ravel()[np.argmin(x.ravel() ** 2
                                                                     + y.ravel() ** 2)]),
                   "box_m": tuple(float(b) for b in box_m), "pressure_levels": int(nz),
                   "levels_above_terrain": (int(used.sum(0).min()), int(used.sum(0).max())),
                   "map_proj": map_proj, "terrain_m": (float(hgt.min()), float(hgt.max()))}
    grid.qc = qc
    return grid


def is_met_em(names, attrs) -> bool:
    """Whether a netCDF file's variables/attributes look like WPS metgrid output."""
    return {"UU", "VV", "GHT"} <= names
