"""WPS metgrid output (``met_em`` netCDF, pressure levels) -> :class:`~airdrop.wind.GridWind`.

``UU`` (``west_east_stag``) and ``VV`` (``south_north_stag``) are destaggered to the mass
points and rotated from grid-relative to earth-relative (:mod:`airdrop.weather.projection`).
Level heights are the geopotential heights ``GHT`` [m above sea level] minus the terrain
``HGT_M``.  A pressure level is used in a column only where it lies above the terrain: WPS fills
the levels below the ground with extrapolated values (near 0.2-0.5 m s-1 in the bundled file).
The first level of a met_em file is the surface (``GHT == HGT_M``); its winds are the 10 m winds,
so they are placed 10 m above ground.
"""

from __future__ import annotations

import numpy as np

from .checks import MAX_GROUND_GAP_M, open_netcdf
from .gridding import columns_to_grid, default_box
from .projection import to_local
from .wrf import _at_time, _times, rotate

MET_EM_VARIABLES = ("Times", "UU", "VV", "GHT", "HGT_M", "XLAT_M", "XLONG_M")
SURFACE_WIND_HEIGHT_M = 10.0


def read_met_em(path, *, origin=None, box_m=None, resolution_m=None,
                altitude_step_m: float = 100.0, top_m=None, out_of_bounds: str = "error",
                drop_altitude_m=None, max_ground_gap_m: float = MAX_GROUND_GAP_M):
    """Read a WPS ``met_em`` file as a 3D wind grid in the local frame.

    Parameters are those of :func:`airdrop.weather.wrf.read_wrfout` (one time per file, so no
    ``time``).  The vertical velocity is zero (met_em files carry none).
    """
    with open_netcdf(path, "WPS met_em", MET_EM_VARIABLES) as ds:
        ds.set_auto_mask(False)
        time = str(_times(ds)[0])
        get = lambda name: _at_time(ds[name], 0, 0, 0.0)  # noqa: E731
        UU, VV, ght, hgt = get("UU"), get("VV"), get("GHT"), get("HGT_M")
        lat, lon = get("XLAT_M"), get("XLONG_M")
        attrs = {a: ds.getncattr(a) for a in ds.ncattrs()}
        cos_sin = ((get("COSALPHA"), get("SINALPHA"))
                   if {"COSALPHA", "SINALPHA"} <= set(ds.variables) else None)
    u = 0.5 * (UU[..., :-1] + UU[..., 1:])
    v = 0.5 * (VV[:, :-1] + VV[:, 1:])
    map_proj = int(attrs.get("MAP_PROJ", 0))
    u_e, v_n = rotate(u, v, lon, map_proj, attrs, cos_sin)
    agl = ght - hgt[None]
    surface = np.abs(agl) < 1.0
    height = np.where(surface, SURFACE_WIND_HEIGHT_M, np.where(agl >= 1.0, agl, np.nan))
    if origin is None:
        j, i = lat.shape[0] // 2, lat.shape[1] // 2
        origin = (float(lat[j, i]), float(lon[j, i]))
    x, y = to_local(lat, lon, origin)
    if box_m is None:
        box_m = default_box(x, y)
    resolution_m = float(attrs.get("DX", 1000.0)) if resolution_m is None else resolution_m
    nz = u.shape[0]
    wind = np.stack([v_n, u_e, np.zeros_like(u)], axis=-1).reshape(nz, -1, 3).transpose(1, 0, 2)
    grid = columns_to_grid(path.name, x, y, height.reshape(nz, -1).T, wind,
                           box=box_m, resolution_m=float(resolution_m),
                           altitude_step_m=float(altitude_step_m), top_m=top_m,
                           out_of_bounds=out_of_bounds, drop_altitude_m=drop_altitude_m,
                           max_ground_gap_m=max_ground_gap_m)
    used = np.isfinite(height)
    grid.source = {"kind": "met_em", "path": str(path), "time": time, "origin": tuple(origin),
                   "box_m": tuple(float(b) for b in box_m), "pressure_levels": int(nz),
                   "levels_above_terrain": (int(used.sum(0).min()), int(used.sum(0).max())),
                   "map_proj": map_proj, "terrain_m": (float(hgt.min()), float(hgt.max()))}
    return grid


def is_met_em(names, attrs) -> bool:
    """Whether a netCDF file's variables/attributes look like WPS metgrid output."""
    return {"UU", "VV", "GHT"} <= names
