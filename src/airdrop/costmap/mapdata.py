"""Map files in: roads (polylines with an OSM ``highway`` class) and areas (polygons with tags).

Readers:

* OpenStreetMap ``.osm``, ``.osm.bz2``, ``.osm.gz``, ``.osm.pbf`` through pyosmium (node
  locations resolved in memory; closed ways and multipolygon relations become areas);
* GeoJSON, Shapefile, GeoPackage (anything GDAL reads) through geopandas/pyogrio; a file with
  a CRS is transformed to WGS84, one without is taken as longitude/latitude (RFC 7946).  Line
  features are roads (class from a ``highway`` column, else ``"road"``), polygon features
  are areas.

Every vertex is also projected to the local frame (x north, y east [m]) around ``origin``
(:class:`airdrop.costmap.geo.LocalFrame`); the default origin is the centre of the map's
bounds.  :func:`load_map` caches parsed files (keyed on path, size, modification time and
origin), so the studio can recompute cost maps without re-reading the map.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..io import bundled_file, resolve_path
from .geo import LocalFrame
from .spec import BUILTIN_KOTKA

OSM_SUFFIXES = (".osm", ".osm.bz2", ".osm.gz", ".osm.pbf", ".pbf")
#: Tags that make an OSM area worth showing (buildings are left out: thousands, no use here).
AREA_KEYS = ("landuse", "leisure", "natural", "water", "amenity", "aeroway", "military")
BUILTIN_FILES = {BUILTIN_KOTKA: "pyrosm_test.osm.pbf"}
OSM_CREDIT = "© OpenStreetMap contributors (ODbL)"


@dataclass(frozen=True)
class Road:
    """One road polyline: ``lonlat`` [deg] and ``xy`` ([x_north, y_east] [m]), shape (n, 2)."""

    highway: str
    lonlat: np.ndarray
    xy: np.ndarray
    name: str = ""
    id: int | str = ""


@dataclass(frozen=True)
class Area:
    """One polygon (exterior ring, closed): ``lonlat`` [deg] and ``xy`` [m], with its tags."""

    tags: dict
    lonlat: np.ndarray
    xy: np.ndarray
    id: int | str = ""


@dataclass(frozen=True)
class MapData:
    """Roads and areas of a map file in both longitude/latitude and the local frame.

    Attributes
    ----------
    roads, areas : tuple
        :class:`Road` and :class:`Area` items.
    bounds : tuple
        ``(lon_min, lat_min, lon_max, lat_max)`` [deg] of all vertices.
    origin : tuple
        ``(latitude, longitude)`` [deg] of the local frame.
    source : str
        The file read.
    osm : bool
        True when the data is OpenStreetMap's (figures and pages must credit it).
    """

    roads: tuple
    areas: tuple
    bounds: tuple
    origin: tuple
    source: str
    osm: bool
    frame: LocalFrame = field(repr=False, compare=False, default=None)

    @property
    def highways(self) -> list[str]:
        """The distinct highway classes present, most frequent first."""
        counts: dict[str, int] = {}
        for r in self.roads:
            counts[r.highway] = counts.get(r.highway, 0) + 1
        return sorted(counts, key=lambda k: -counts[k])

    def select_roads(self, highways) -> list[Road]:
        """Roads whose class is in ``highways``."""
        keep = set(highways)
        return [r for r in self.roads if r.highway in keep]

    def to_geojson(self) -> dict:
        """A GeoJSON FeatureCollection ([lon, lat], RFC 7946) of the roads (``LineString``,
        property ``highway``) and areas (``Polygon``, their tags), with the credit in
        ``attribution`` when the data is OpenStreetMap's."""
        feats = []
        for r in self.roads:
            feats.append({"type": "Feature", "id": str(r.id),
                          "properties": {"kind": "road", "highway": r.highway, "name": r.name},
                          "geometry": {"type": "LineString",
                                       "coordinates": np.round(r.lonlat, 7).tolist()}})
        for a in self.areas:
            feats.append({"type": "Feature", "id": str(a.id),
                          "properties": {"kind": "area", **{k: str(v) for k, v in a.tags.items()}},
                          "geometry": {"type": "Polygon",
                                       "coordinates": [np.round(a.lonlat, 7).tolist()]}})
        out = {"type": "FeatureCollection", "features": feats, "bbox": list(self.bounds),
               "origin": list(self.origin)}
        if self.osm:
            out["attribution"] = OSM_CREDIT
        return out


def resolve_map_path(name: str, base_dir=None) -> Path:
    """``builtin:kotka`` (or ``bundled:FILE``) -> the packaged file; else a path relative to
    ``base_dir``."""
    if name in BUILTIN_FILES:
        return bundled_file(BUILTIN_FILES[name])
    return resolve_path(name, base_dir)


_CACHE: OrderedDict = OrderedDict()
_CACHE_SIZE = 8
_LOCK = threading.Lock()


def load_map(path, origin=None) -> MapData:
    """Read a map file.

    Parameters
    ----------
    path : str or Path
        GeoJSON, Shapefile, GeoPackage or OpenStreetMap (.osm, .osm.bz2, .osm.pbf) file, or
        ``"builtin:kotka"`` for the bundled extract.
    origin : (float, float), optional
        ``(latitude, longitude)`` [deg] of the local frame; default the centre of the bounds.

    Raises
    ------
    InputError
        Field ``costmap.map`` for a missing, empty, unreadable or road- and area-less file.
    """
    p = resolve_map_path(str(path)) if isinstance(path, str) else Path(path)
    if not p.is_file():
        raise InputError("costmap.map", str(path), "must be an existing map file (GeoJSON, "
                         "Shapefile, GeoPackage, .osm, .osm.bz2, .osm.pbf)")
    st = p.stat()
    key = (str(p.resolve()), st.st_size, st.st_mtime_ns,
           None if origin is None else (float(origin[0]), float(origin[1])))
    with _LOCK:
        if key in _CACHE:
            _CACHE.move_to_end(key)
            return _CACHE[key]
    if st.st_size == 0:
        raise InputError("costmap.map", str(path), "is an empty file")
    name = p.name.lower()
    is_osm = name.endswith(OSM_SUFFIXES)
    try:
        roads, areas = _read_osm(p) if is_osm else _read_vector(p)
    except InputError:
        raise
    except Exception as exc:  # the readers' own errors: corrupt or unknown formats
        text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError("costmap.map", str(path), f"could not be read ({text[:160]})") from None
    if not roads and not areas:
        raise InputError("costmap.map", str(path), "holds no roads and no areas")
    md = _build(roads, areas, origin, str(p), is_osm)
    with _LOCK:
        _CACHE[key] = md
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    return md


def _build(roads, areas, origin, source, osm) -> MapData:
    allpts = np.concatenate([c for _, c, *_ in roads] + [c for _, c, _ in areas])
    bad = ~(np.isfinite(allpts).all(axis=1) & (np.abs(allpts[:, 0]) <= 180.0)
            & (np.abs(allpts[:, 1]) <= 90.0))
    if bad.any():
        lon, lat = allpts[np.flatnonzero(bad)[0]]
        raise InputError("costmap.map", source, f"has {int(bad.sum())} vertices out of range "
                         f"(first [lon, lat] = [{lon:g}, {lat:g}]): coordinates must be finite "
                         "with longitude in [-180, 180] and latitude in [-90, 90] deg")
    lo = allpts.min(axis=0)
    hi = allpts.max(axis=0)
    bounds = (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))
    if origin is None:
        origin = (0.5 * (bounds[1] + bounds[3]), 0.5 * (bounds[0] + bounds[2]))
    frame = LocalFrame(origin)
    # project every vertex in one call
    sizes = [len(c) for _, c, *_ in roads] + [len(c) for _, c, _ in areas]
    x, y = frame.to_local(allpts[:, 0], allpts[:, 1])
    xy = np.column_stack([x, y])
    parts = np.split(xy, np.cumsum(sizes)[:-1])
    out_roads = tuple(Road(h, c, parts[i], nm, i_d)
                      for i, (h, c, nm, i_d) in enumerate(roads))
    k = len(roads)
    out_areas = tuple(Area(t, c, parts[k + i], i_d) for i, (t, c, i_d) in enumerate(areas))
    return MapData(out_roads, out_areas, bounds, frame.origin, source, osm, frame)


def _read_osm(path: Path):
    import osmium

    roads, areas = [], []
    fp = osmium.FileProcessor(str(path)).with_locations().with_areas()
    for obj in fp:
        if obj.is_way():
            tags = obj.tags
            hw = tags.get("highway")
            if hw is None:
                continue
            # nodes outside an extract have no location: split the way there
            run = []
            for n in obj.nodes:
                if n.location.valid():
                    run.append((n.lon, n.lat))
                    continue
                if len(run) >= 2:
                    roads.append((hw, np.asarray(run, float), tags.get("name", ""), obj.id))
                run = []
            if len(run) >= 2:
                roads.append((hw, np.asarray(run, float), tags.get("name", ""), obj.id))
        elif obj.is_area():
            if "highway" in obj.tags or not any(k in obj.tags for k in AREA_KEYS):
                continue
            tags = {t.k: t.v for t in obj.tags}
            for ring in obj.outer_rings():
                coords = [(n.lon, n.lat) for n in ring if n.location.valid()]
                if len(coords) >= 4:
                    areas.append((tags, np.asarray(coords, float), obj.orig_id()))
    return roads, areas


def _read_vector(path: Path):
    import geopandas as gpd
    import shapely

    gdf = gpd.read_file(path)
    if gdf.crs is not None and not gdf.crs.equals("EPSG:4326"):
        gdf = gdf.to_crs("EPSG:4326")
    roads, areas = [], []
    cols = [c for c in gdf.columns if c != "geometry"]
    for i, row in enumerate(gdf.itertuples(index=False)):
        geom = row.geometry
        if geom is None or geom.is_empty:
            continue
        props = {c: getattr(row, c) for c in cols}
        hw = props.get("highway")
        hw = str(hw) if hw is not None and hw == hw else "road"
        name = props.get("name")
        name = str(name) if name is not None and name == name else ""
        for part in shapely.get_parts(geom):
            gt = part.geom_type
            if gt == "LineString" and len(part.coords) >= 2:
                roads.append((hw, np.asarray(part.coords, float)[:, :2], name, i))
            elif gt == "Polygon":
                tags = {k: v for k, v in props.items() if v is not None and v == v}
                areas.append((tags, np.asarray(part.exterior.coords, float)[:, :2], i))
    return roads, areas
