"""Terrain files the page can use: uploads kept in ``<workdir>/terrain/`` (issue 19).

An upload is read with :func:`airdrop.terrain.read_terrain` (a raster GDAL reads, or a
wrfout's ``HGT`` / a met_em's ``HGT_M``, sniffed from the content) before it is kept; what the
page shows of it is :func:`airdrop.terrain.summary.describe`'s rows, the file's own name in
place of its path.  A scenario names an upload as ``[terrain] kind = "raster"`` (or ``"wrf"``),
``file = "terrain/NAME"``; the studio's run flies it like ``airdrop montecarlo`` does.
"""

from __future__ import annotations

import threading
from pathlib import Path

from ..errors import InputError
from .messages import strip_paths
from .paths import confined, relative_name
from .winds import safe_wind_name

TERRAIN_FOLDER = "terrain"
_LOCK = threading.RLock()  # GDAL and netCDF handles are not shared between threads


def safe_terrain_name(name) -> str:
    """The base name of an uploaded terrain file, reduced to ``[A-Za-z0-9._-]``."""
    return safe_wind_name(name, "terrain")


def read(path: Path):
    """Read a terrain file: ``(kind, Terrain)``, the kind (``'raster'`` or ``'wrf'``) from
    the content."""
    from ..terrain import detect_kind, read_terrain

    with _LOCK:
        kind = detect_kind(path)
        return kind, read_terrain(path, kind)


def describe_terrain(kind: str, terrain, ref: str, workdir: Path) -> dict:
    """What ``POST /api/terrain`` answers: the kind, the summary rows (no server path) and
    the ``[terrain]`` table that names the upload."""
    from ..terrain.summary import describe

    rows = []
    for quantity, value in describe(terrain):
        if quantity == "file":
            value = ref  # never the server's path
        rows.append([quantity, strip_paths(str(value), (workdir,))])
    return {"file": ref, "kind": kind, "summary": rows,
            "scenario": {"kind": kind, "file": ref}}


def list_terrains(workdir: Path) -> dict:
    """``GET /api/terrains``: the uploads in ``terrain/`` (links leading outside left out)."""
    folder = Path(workdir) / TERRAIN_FOLDER
    files = []
    if folder.is_dir():
        for p in sorted(folder.iterdir()):
            if p.is_file() and not p.name.startswith("."):
                try:
                    files.append(relative_name(workdir, confined(
                        workdir, f"{TERRAIN_FOLDER}/{p.name}", suffixes=("",),
                        field="terrain.file")))
                except InputError:
                    continue
    return {"files": files}
