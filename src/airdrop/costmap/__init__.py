"""Cost maps from real maps: the Custom Scenario Creator of thesis Chapter 4 as a library.

Geometry in, raster out: read roads and areas from GeoJSON, Shapefile/GeoPackage or
OpenStreetMap files (:func:`load_map`), project them to the local frame (x north, y east [m])
around an origin, and compute a cost map on a regular grid (:func:`compute_costmap`) in
draw-drop-zone mode (drawn high/medium/low/exclusion polygons) or road-network mode
(``J = alpha R^gamma + beta G^delta`` from distance to the roads and geodesic distance along
them to a desired impact point, with exclusion and constant-probability masks).  The result
(:class:`CostMap`) is written to netCDF, read by the planner as a raster distribution, and
drawn by :func:`plot_costmap`.  See ``docs/costmap.md``.

The bundled map (``"builtin:kotka"``) is OpenStreetMap data, © OpenStreetMap contributors
(ODbL).
"""

from .compute import (build_grid, clear_cache, combine, compute_costmap, masks, road_layers,
                      road_polylines, selected_roads, spec_map, to_local, zones_cost)
from .geo import LocalFrame
from .grid import Grid, polygon_mask, union_mask
from .mapdata import OSM_CREDIT, Area, MapData, Road, load_map, resolve_map_path
from .result import CostMap, read_costmap
from .roads import (NetworkImage, distance_matrix, geodesic_cost, geodesic_distance,
                    road_cost, road_network_image)
from .spec import (BUILTIN_KOTKA, DEFAULT_HIGHWAYS, MAX_CELLS_PER_SIDE, CostmapSpec,
                   LevelsSpec, PolygonSpec, RoadsSpec, ZoneSpec, load_costmap_spec,
                   parse_costmap)


def plot_costmap(costmap, path, map_data=None, **kwargs):
    """Draw a cost map (thesis Figs. 4.4, 4.9-4.10, 4.20) to a PNG; see
    :func:`airdrop.costmap.plot.plot_costmap`."""
    from .plot import plot_costmap as _plot

    return _plot(costmap, path, map_data, **kwargs)


__all__ = ["Area", "BUILTIN_KOTKA", "CostMap", "CostmapSpec", "DEFAULT_HIGHWAYS", "Grid",
           "LevelsSpec", "LocalFrame", "MAX_CELLS_PER_SIDE", "MapData", "NetworkImage",
           "OSM_CREDIT", "PolygonSpec", "Road", "RoadsSpec", "ZoneSpec", "build_grid",
           "clear_cache", "combine", "compute_costmap", "distance_matrix", "geodesic_cost",
           "geodesic_distance", "load_costmap_spec", "load_map", "masks", "parse_costmap",
           "plot_costmap", "polygon_mask", "read_costmap", "resolve_map_path", "road_cost",
           "road_layers", "road_polylines", "road_network_image", "selected_roads",
           "spec_map", "to_local",
           "union_mask", "zones_cost"]
