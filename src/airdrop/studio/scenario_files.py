"""File references inside a scenario: found in one place, confined, moved between folders.

:func:`file_refs` is the one list of where a scenario names a file: ``costmap.map``,
``wind.file``, ``onboard.slices``, every distribution component's ``file`` (cost maps,
rasters), and any other key called ``file``, ``map``, ``slices`` or ending in ``_file`` or
``_path`` (so a terrain file added to the schema later is covered without a new rule).

:func:`confine_files` checks that each of them is a bundled name or a file inside the working
folder, symbolic links resolved (:func:`airdrop.studio.paths.confined`).

The page names files relative to the working folder; a scenario file names them relative to
its own folder (``airdrop.scenario.resolve_path``).  Saving into or loading from a subfolder
therefore rewrites the relative references (:func:`rebase_files`).  Absolute paths,
``builtin:`` and ``bundled:`` names are left alone.
"""

from __future__ import annotations

import copy
import os
from pathlib import Path, PurePosixPath

FILE_KEYS = ("file", "map", "slices")
FILE_SUFFIXES = ("_file", "_path")


def _is_file_key(key) -> bool:
    return isinstance(key, str) and (key in FILE_KEYS or key.endswith(FILE_SUFFIXES))


def file_refs(data):
    """Yield ``(field, container, key)`` for every file reference in scenario dict ``data``
    (``container[key]`` is the name; ``field`` its scenario path, e.g. ``wind.file``)."""
    stack = [(data, "")]
    while stack:
        node, where = stack.pop()
        items = node.items() if isinstance(node, dict) else enumerate(node)
        for k, v in items:
            path = (f"{where}[{k}]" if isinstance(k, int) else (f"{where}.{k}" if where else k))
            if isinstance(v, (dict, list)):
                stack.append((v, path))
            elif isinstance(v, str) and isinstance(node, dict) and _is_file_key(k):
                yield path, node, k


def confine_files(data: dict, workdir: Path, base: Path | None = None, *,
                  must_exist: bool = False) -> list[tuple]:
    """Check every file reference of ``data`` (relative to ``base``, default ``workdir``).

    Returns ``(field, path)`` of the files that exist, resolved (for error messages: their
    lines are redacted, an error naming the file is put on its field).  Raises
    :class:`~airdrop.studio.paths.PathOutsideWorkdir` (HTTP 403) naming the field for one that
    leaves the working folder, a ``bundled:``/``builtin:`` name that is not one; with
    ``must_exist`` (before a run), an error for a file that is not
    there (:class:`~airdrop.studio.messages.PageError`).
    """
    from .messages import PageError, label
    from ..costmap.mapdata import BUILTIN_FILES, resolve_map_path
    from .paths import PathOutsideWorkdir, confined
    from .winds import BUNDLED_PREFIX, bundled_path

    workdir = Path(workdir).resolve()
    base = workdir if base is None else Path(base).resolve()
    found = []
    for field, node, key in list(file_refs(data)):
        name = node[key]
        if field == "costmap.map" and name in BUILTIN_FILES:
            found.append((field, Path(resolve_map_path(name))))
            continue
        if name.startswith(BUNDLED_PREFIX):
            if field.startswith("wind."):
                found.append((field, bundled_path(name)))
                continue
            raise PathOutsideWorkdir(field, name, "must be a file in the working folder")
        rel = name
        if base != workdir and not PurePosixPath(name.replace("\\", "/")).is_absolute():
            rel = Path(os.path.relpath(base / name, workdir)).as_posix()
        full = confined(workdir, rel, suffixes=("",), field=field)
        if full.is_file():
            found.append((field, full))
        elif must_exist:
            raise PageError(field, name, "must name a file in the working folder",
                            message=f"{label(field)}: {name} is not a file in the working "
                            "folder (upload it or correct the name)")
    return found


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
    for _, node, key in list(file_refs(out)):
        node[key] = _moved(node[key], src, dst)
    return out
