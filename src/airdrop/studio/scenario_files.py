"""File references inside a scenario, moved between folders.

The page names files relative to the working folder; a scenario file names them relative to
its own folder (``airdrop.scenario.resolve_path``).  Saving into or loading from a subfolder
therefore rewrites the relative references the studio knows about: ``costmap.map``,
``wind.file``, ``onboard.slices`` and raster components' ``file``.  Absolute paths,
``builtin:`` and ``bundled:`` names are left alone.
"""

from __future__ import annotations

import copy
import os
from pathlib import Path, PurePosixPath


def _moved(name, src: Path, dst: Path):
    if not isinstance(name, str) or not name or ":" in name.split("/")[0]:
        return name  # builtin:..., bundled:..., or not a path
    p = PurePosixPath(name.replace("\\", "/"))
    if p.is_absolute() or name.startswith("~"):
        return name
    return Path(os.path.relpath(Path(src) / p, Path(dst))).as_posix()


def rebase_files(data: dict, src: Path, dst: Path) -> dict:
    """A copy of scenario dict ``data`` with relative file references that were relative to
    folder ``src`` made relative to folder ``dst``."""
    out = copy.deepcopy(data)
    if Path(src).resolve() == Path(dst).resolve():
        return out
    for table, key in (("costmap", "map"), ("wind", "file"), ("onboard", "slices")):
        t = out.get(table)
        if isinstance(t, dict) and key in t:
            t[key] = _moved(t[key], src, dst)
    dist = (out.get("planner") or {}).get("distribution") if isinstance(out.get("planner"),
                                                                        dict) else None
    if isinstance(dist, dict):
        for c in dist.get("components") or []:
            if isinstance(c, dict) and "file" in c:
                c["file"] = _moved(c["file"], src, dst)
    return out
