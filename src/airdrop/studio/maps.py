"""Maps the page can show: the bundled extract and files in the working folder.

:class:`MapStore` resolves a ``costmap.map`` reference from the page (``builtin:kotka`` or a path
inside the working folder, never outside it), validates uploads with
:func:`airdrop.costmap.load_map` and keeps each map's GeoJSON so it is built once.
"""

from __future__ import annotations

import re
import threading
from pathlib import Path

from ..costmap.mapdata import BUILTIN_FILES, OSM_CREDIT, load_map
from ..errors import InputError
from .paths import confined

#: File endings a map upload may have (OSM XML / PBF, GeoJSON, GeoPackage, zipped Shapefile).
MAP_SUFFIXES = (".osm", ".osm.bz2", ".osm.gz", ".osm.pbf", ".pbf", ".geojson", ".json", ".gpkg",
                ".zip")


#: Serializes map reading and cost-map computation across the server's threads (the library's
#: caches are plain dicts shared by every request and the run thread).
COMPUTE_LOCK = threading.RLock()


class UploadTooLarge(InputError):
    """An upload over the size limit (HTTP 413)."""


def safe_upload_name(name: str) -> str:
    """The base name of an uploaded file, reduced to ``[A-Za-z0-9._-]``, with an allowed
    ending."""
    base = re.split(r"[\\/]", str(name or ""))[-1]
    clean = re.sub(r"[^A-Za-z0-9._-]", "_", base).lstrip(".")
    if not clean or not clean.lower().endswith(MAP_SUFFIXES):
        raise InputError("map upload name", name, f"must end in {', '.join(MAP_SUFFIXES)}")
    return clean


class MapStore:
    """Map references of one working folder."""

    def __init__(self, workdir: Path):
        self.workdir = Path(workdir).resolve()
        self._geojson: dict = {}
        self._lock = threading.Lock()

    def path(self, ref: str) -> Path:
        """The file behind ``ref``: a bundled map, or a file inside the working folder."""
        if ref in BUILTIN_FILES:
            from ..costmap.mapdata import resolve_map_path

            return resolve_map_path(ref)
        full = confined(self.workdir, ref, suffixes=MAP_SUFFIXES, field="costmap.map")
        if not full.is_file():
            raise InputError("costmap.map", ref, "must be 'builtin:kotka' or a map file in the "
                             "working folder")
        return full

    def load(self, ref: str, origin=None):
        """:class:`~airdrop.costmap.MapData` of ``ref`` (parsed once, then cached)."""
        path = self.path(ref)
        with COMPUTE_LOCK:
            return load_map(path, origin)

    def validate(self, path: Path) -> None:
        """Read ``path`` as a map; raises :class:`InputError` if it is empty, unreadable or
        holds no roads and no areas."""
        with COMPUTE_LOCK:
            load_map(Path(path))

    def forget(self, ref: str) -> None:
        with self._lock:
            self._geojson = {k: v for k, v in self._geojson.items() if k[0] != ref}

    def describe(self, ref: str) -> dict:
        """What ``GET /api/map`` answers: the map's GeoJSON, origin, bounds and credit."""
        p = self.path(ref)
        st = p.stat()
        key = (ref, st.st_size, st.st_mtime_ns)
        with self._lock:
            hit = self._geojson.get(key)
        if hit is None:
            md = self.load(ref)
            hit = {"map": ref, "name": ref if ref in BUILTIN_FILES else p.name,
                   "origin": list(md.origin), "bounds": list(md.bounds),
                   "features": len(md.roads) + len(md.areas), "roads": len(md.roads),
                   "areas": len(md.areas), "highways": md.highways,
                   "credit": OSM_CREDIT if md.osm else "", "geojson": md.to_geojson()}
            with self._lock:
                self._geojson[key] = hit
        return hit
