"""Terrain input: the ground's elevation over the local frame (issue 19; docs/terrain.md).

:class:`Terrain` is flat ground at an elevation or a grid read by :func:`read_terrain` (any
raster GDAL reads, WRF ``HGT``, met_em ``HGT_M``); it gives bilinear elevations, gradients
and slopes at local points and, with :meth:`Terrain.table`, the
:class:`~airdrop.core.terrain.TerrainTable` the kernels take.  ``[terrain]`` in scenarios is
:class:`TerrainSpec`.
"""

from .readers import KINDS, detect_kind, read_raster, read_terrain, read_wrf_terrain, wrf_proj4
from .spec import (TerrainSpec, parse_terrain, scenario_datum, scenario_terrain,
                   scenario_terrain_table, toml_terrain)
from .surface import MAX_ELEVATION_M, MIN_ELEVATION_M, GridGeo, Terrain

__all__ = ["KINDS", "MAX_ELEVATION_M", "MIN_ELEVATION_M", "GridGeo", "Terrain", "TerrainSpec",
           "detect_kind", "parse_terrain", "read_raster", "read_terrain", "read_wrf_terrain",
           "scenario_datum", "scenario_terrain", "scenario_terrain_table", "toml_terrain",
           "wrf_proj4"]
