"""Compute a cost map from a :class:`~airdrop.costmap.spec.CostmapSpec` (thesis Ch. 4).

Draw-drop-zone mode (last equation of "Scenario Computation")::

    J_ij = exclusion level (0)  in an exclusion zone or region (overrides all)
           1                    in a constant-probability region
           high (0.99) > medium (0.66) > low (0.33) where drawn, higher levels on top
           0                    elsewhere

Road-network mode: ``J = alpha R^gamma + beta G^delta`` (:mod:`airdrop.costmap.roads`) inside
the road-network region (0 outside), ``J = alpha R^gamma`` with ``all_roads_equal``, scaled to
[0, 1] by its maximum, then the masks: exclusion -> 0 (overrides all), constant -> 1.

Both modes, with ``slope_max_deg``: the cells whose ground (the terrain's bilinear slope at the
cell centre, :mod:`airdrop.terrain`) is steeper than it -> 0, last (a drop-zone criterion).

The pieces that do not depend on alpha..delta (distance matrix, road network image, geodesic
distance) are cached, so re-tuning the weights (the studio's live preview) only recombines
arrays.
"""

from __future__ import annotations

import threading
from collections import OrderedDict

import numpy as np

from ..errors import InputError
from .grid import Grid, polygon_mask, union_mask
from .mapdata import MapData, load_map, resolve_map_path
from .result import CostMap
from .roads import distance_matrix, geodesic_cost, geodesic_distance, road_cost
from .roads import road_network_image
from .spec import CostmapSpec, parse_costmap

_CACHE: OrderedDict = OrderedDict()
_CACHE_SIZE = 16


_LOCK = threading.Lock()  # the studio computes from several request threads


def _cached(key, make):
    with _LOCK:
        if key in _CACHE:
            _CACHE.move_to_end(key)
            return _CACHE[key][1]
    md, value = make()  # outside the lock: two threads may compute the same piece once each
    with _LOCK:
        _CACHE[key] = (md, value)  # keep the map alive so id() in the key stays unique
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    return value


def clear_cache() -> None:
    """Forget cached distance matrices and geodesic distances."""
    with _LOCK:
        _CACHE.clear()


def spec_map(spec: CostmapSpec, base_dir=None, origin=None) -> MapData:
    """Load the spec's map in the spec's frame (``origin`` argument > ``spec.origin`` > map
    centre)."""
    return load_map(resolve_map_path(spec.map, base_dir),
                    origin if origin is not None else spec.origin)


def to_local(spec: CostmapSpec, md: MapData, points, field: str) -> np.ndarray:
    """Spec coordinates (in ``spec.crs``) -> (n, 2) local ``[x_north, y_east]`` [m]."""
    return md.frame.from_crs(points, spec.crs, f"costmap.{field}")


def build_grid(spec: CostmapSpec, md: MapData) -> Grid:
    """The grid: ``spec.extent`` if given, else the road region (roads mode), the drawn
    polygons (zones mode) or the map's roads and areas."""
    if spec.extent is not None:
        pts = to_local(spec, md, list(spec.extent), "extent")
    elif spec.mode == "roads" and spec.roads.region is not None:
        pts = to_local(spec, md, spec.roads.region, "roads.region")
    elif spec.mode == "zones" and (spec.zones or spec.constant or spec.exclusions):
        pts = np.vstack([to_local(spec, md, z.polygon, "zones")
                         for z in (*spec.zones, *spec.constant, *spec.exclusions)])
    else:
        pts = np.vstack([r.xy for r in md.roads] + [a.xy for a in md.areas])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    return Grid(float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1]), tuple(spec.shape))


def masks(spec: CostmapSpec, md: MapData, grid: Grid):
    """``(exclusion, constant)`` boolean masks: the exclusion regions plus exclusion-level
    zones, and the constant-probability regions."""
    ex = [to_local(spec, md, r.polygon, f"exclusions[{i}].polygon")
          for i, r in enumerate(spec.exclusions)]
    ex += [to_local(spec, md, z.polygon, f"zones[{i}].polygon")
           for i, z in enumerate(spec.zones) if z.level == "exclusion"]
    co = [to_local(spec, md, r.polygon, f"constant[{i}].polygon")
          for i, r in enumerate(spec.constant)]
    return union_mask(grid, ex), union_mask(grid, co)


def zones_cost(spec: CostmapSpec, md: MapData, grid: Grid) -> np.ndarray:
    """Draw-drop-zone levels before the masks: low, then medium, then high painted on top."""
    out = np.zeros(grid.shape)
    for level in ("low", "medium", "high"):
        value = getattr(spec.levels, level)
        for i, z in enumerate(spec.zones):
            if z.level == level:
                m = polygon_mask(grid, to_local(spec, md, z.polygon, f"zones[{i}].polygon"))
                if not m.any():
                    raise InputError(f"costmap.zones[{i}].polygon", z.name or z.polygon,
                                     "covers no cell of the grid (north "
                                     f"{grid.x_min:.0f}..{grid.x_max:.0f} m, east "
                                     f"{grid.y_min:.0f}..{grid.y_max:.0f} m): zones must "
                                     "overlap the grid (check costmap.extent and crs)")
                out[m] = value
    return out


def selected_roads(spec: CostmapSpec, md: MapData, grid: Grid) -> list:
    """The selected classes' polylines [m], clipped to the road-network region.

    Raises
    ------
    InputError
        When no selected road lies in the region (or, without a region, on the grid).
    """
    import shapely

    lines = [r.xy for r in md.select_roads(spec.roads.highways)]
    if spec.roads.region is not None:
        region = shapely.Polygon(to_local(spec, md, spec.roads.region, "roads.region"))
        field, where = "costmap.roads.region", "inside the region"
    else:
        region = shapely.box(grid.x_min, grid.y_min, grid.x_max, grid.y_max)
        field, where = "costmap.roads.highways", "on the grid"
    shapely.prepare(region)
    clipped = []
    for c in lines:
        ln = shapely.LineString(c)
        if not region.intersects(ln):
            continue
        if spec.roads.region is None:
            clipped.append(c)  # without a region every road counts, wherever it runs
            continue
        for part in shapely.get_parts(region.intersection(ln)):
            if part.geom_type == "LineString" and len(part.coords) >= 2:
                clipped.append(np.asarray(part.coords)[:, :2])
    if not clipped:
        present = ", ".join(md.highways[:8]) or "none"
        raise InputError(field, spec.roads.region if spec.roads.region else
                         list(spec.roads.highways),
                         f"holds no roads of the selected classes {where} (classes in the "
                         f"map: {present})")
    return clipped


def road_polylines(spec, base_dir=None, *, origin=None) -> list:
    """The road polylines a road-mode cost map is computed from, in its local frame.

    The selected classes' roads clipped to the road-network region (:func:`selected_roads`
    on the spec's grid), ``[x_north, y_east]`` [m] each: what a Monte Carlo study measures the
    distance to road against (``montecarlo.roads_m``, thesis Table 5.2), so the metric and the
    cost map see the same roads.

    Parameters
    ----------
    spec : CostmapSpec or dict
    base_dir : path, optional
        Folder a relative ``spec.map`` is relative to.
    origin : (lat, lon), optional
        Frame origin overriding ``spec.origin`` (a scenario's ``[site]``).

    Returns
    -------
    list of (n_k, 2) ndarray
    """
    spec = parse_costmap(spec)
    if spec.mode != "roads":
        raise InputError("costmap.mode", spec.mode, "must be 'roads' to have road polylines")
    md = spec_map(spec, base_dir, origin)
    return [np.asarray(c, float) for c in selected_roads(spec, md, build_grid(spec, md))]


def _region_inside(spec, md, grid, fine: int | None = None):
    """The road region's cell mask (or, with ``fine = k``, its mask on the k-times finer
    geodesic image)."""
    from .grid import ring_mask

    if spec.roads.region is None:
        return None if fine else np.ones(grid.shape, bool)
    ring = to_local(spec, md, spec.roads.region, "roads.region")
    if not fine:
        return polygon_mask(grid, ring)
    shape = (grid.shape[0] * fine, grid.shape[1] * fine)
    return ring_mask(ring, grid.x_min, grid.y_min, grid.dx / fine, grid.dy / fine, shape)


def road_layers(spec: CostmapSpec, md: MapData, grid: Grid) -> dict:
    """Road-mode components: ``distance_m`` (M), ``road_cost`` (R), ``geodesic_cost`` (G)
    and ``geodesic_distance_m`` (at the cell centres; NaN off the network) -- both absent with
    ``all_roads_equal`` -- and ``inside`` (the region mask)."""
    r = spec.roads
    base = (id(md), tuple(r.highways), None if r.region is None else tuple(r.region),
            spec.crs, grid.key())
    inside = _region_inside(spec, md, grid)

    def lines():
        return _cached(("lines",) + base, lambda: (md, selected_roads(spec, md, grid)))

    M = _cached(("M",) + base, lambda: (md, distance_matrix(lines(), grid)))
    out = {"inside": inside, "distance_m": M,
           "road_cost": road_cost(M, r.exponent, r.saturation, inside)}
    if r.all_roads_equal:
        return out
    net_key = ("net",) + base + (r.upsample, r.width_m)
    net = _cached(net_key, lambda: (md, road_network_image(
        lines(), grid, r.upsample, r.width_m, _region_inside(spec, md, grid, r.upsample))))
    impact = to_local(spec, md, [r.impact_point], "roads.impact_point")[0]
    gd = _cached(("gd",) + net_key[1:] + (tuple(impact),),
                 lambda: (md, geodesic_distance(net, impact)))
    out["geodesic_cost"] = geodesic_cost(gd, net, r.exponent)
    k = r.upsample
    out["geodesic_distance_m"] = gd[k // 2::k, k // 2::k]  # at the cell centres (Fig. 4.17)
    out["impact_xy"] = (float(impact[0]), float(impact[1]))
    return out


def combine(R, G, alpha, beta, gamma, delta, inside=None) -> np.ndarray:
    """``J = alpha R^gamma + beta G^delta`` (``G`` None: ``alpha R^gamma``), 0 outside
    ``inside``, scaled to [0, 1] by its maximum."""
    J = alpha * np.power(R, gamma)
    if G is not None:
        J = J + beta * np.power(G, delta)
    if inside is not None:
        J = np.where(inside, J, 0.0)
    top = J.max()
    return J / top if top > 0 else J


def steep_mask(spec: CostmapSpec, grid: Grid, origin, terrain):
    """``(slope_deg, steep)`` at the cell centres: the terrain's slope [deg] and the cells
    steeper than ``spec.slope_max_deg``.

    ``terrain`` is anything with ``slope_deg(x_m, y_m)`` and ``origin`` (an
    :class:`airdrop.Terrain`; this layer does not import it), or a callable ``origin ->`` such
    an object (built in the cost map's frame).
    """
    if terrain is None:
        raise InputError("costmap.slope_max_deg", spec.slope_max_deg, "needs a terrain: a "
                         "[terrain] table in the scenario (kind = 'raster' or 'wrf'; "
                         "docs/terrain.md)")
    if callable(terrain) and not hasattr(terrain, "slope_deg"):
        terrain = terrain(origin)
    if getattr(terrain, "is_flat", False):
        raise InputError("costmap.slope_max_deg", spec.slope_max_deg, "needs a terrain read "
                         "from a file ([terrain] kind = 'raster' or 'wrf'): flat ground has no "
                         "slope to exclude")
    t_origin = getattr(terrain, "origin", None)
    if t_origin is not None and max(abs(t_origin[0] - origin[0]),
                                    abs(t_origin[1] - origin[1])) > 1e-9:
        raise InputError("terrain origin", list(t_origin), f"must equal the cost map's frame "
                         f"origin {list(origin)}: one frame for terrain and map")
    X, Y = grid.centres()
    slope = np.asarray(terrain.slope_deg(X, Y, field="costmap grid cell centre"), float)
    return slope, slope > spec.slope_max_deg


def compute_costmap(spec, base_dir=None, *, origin=None, map_data: MapData | None = None,
                    terrain=None) -> CostMap:
    """Compute the cost map of a spec.

    Parameters
    ----------
    spec : CostmapSpec or dict
        The ``[costmap]`` table (a dict is validated with :func:`parse_costmap`).
    base_dir : path, optional
        Folder that a relative ``spec.map`` is relative to (the TOML file's).
    origin : (lat, lon), optional
        Frame origin overriding ``spec.origin`` (a scenario's ``[site]``).
    map_data : MapData, optional
        An already loaded map (its frame is used as is).
    terrain : Terrain or callable, optional
        The ground whose slope ``spec.slope_max_deg`` excludes (:func:`steep_mask`); needed
        only then.

    Returns
    -------
    CostMap
        ``values[i, j]`` in [0, 1] at ``(x[i], y[j])``.

    Raises
    ------
    InputError
        For a bad map file, an impact point off the network, a region without roads, ...
    """
    spec = parse_costmap(spec)
    md = map_data if map_data is not None else spec_map(spec, base_dir, origin)
    want = origin if origin is not None else spec.origin
    if want is not None and max(abs(md.origin[0] - want[0]), abs(md.origin[1] - want[1])) > 1e-12:
        raise InputError("costmap.origin", list(want), f"must match the map's frame origin "
                         f"{list(md.origin)} (load the map with this origin)")
    grid = build_grid(spec, md)
    excl, const = masks(spec, md, grid)
    layers = {"exclusion": excl, "constant": const}
    impact = None
    if spec.mode == "zones":
        values = zones_cost(spec, md, grid)
        values[excl] = spec.levels.exclusion
    else:
        r = spec.roads
        if r.alpha == 0 and (r.all_roads_equal or r.beta == 0):
            raise InputError("costmap.roads.alpha", r.alpha, "must be > 0 when beta = 0 or "
                             "all_roads_equal (else the cost map is zero everywhere)")
        parts = road_layers(spec, md, grid)
        G = parts.get("geodesic_cost")
        values = combine(parts["road_cost"], G, r.alpha, r.beta, r.gamma, r.delta,
                         parts["inside"])
        layers.update(distance_m=parts["distance_m"], road_cost=parts["road_cost"],
                      combined=values.copy(), inside=parts["inside"])
        if G is not None:
            layers["geodesic_cost"] = G
            layers["geodesic_distance_m"] = parts["geodesic_distance_m"]
        impact = parts.get("impact_xy")
        values[excl] = 0.0
    values[const & ~excl] = 1.0
    if spec.slope_max_deg is not None:
        slope, steep = steep_mask(spec, grid, md.origin, terrain)
        values[steep] = 0.0  # steep ground is no drop zone: overrides constant regions too
        layers.update(slope_deg=slope, steep=steep)
    return CostMap(grid.x, grid.y, values, md.origin, spec, layers, impact)
