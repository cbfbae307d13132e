"""File names sent by the page, confined to the studio's working folder.

Every path the browser names (a scenario to save or load, an uploaded map) is relative to the
working folder given to ``airdrop studio --workdir``.  Absolute paths, ``..`` parts, home-folder
shorthands and symbolic links that lead outside the folder are refused with
:class:`PathOutsideWorkdir` (HTTP 403); a wrong suffix is ordinary bad input (HTTP 400).
"""

from __future__ import annotations

import os
from pathlib import Path, PurePosixPath, PureWindowsPath

from ..errors import InputError


class PathOutsideWorkdir(InputError):
    """A path from the page that would leave the working folder."""


def confined(workdir: Path, name, *, suffixes: tuple[str, ...], field: str = "path") -> Path:
    """Resolve ``name`` inside ``workdir``.

    Parameters
    ----------
    workdir : Path
        The working folder (already resolved).
    name : str
        Relative path from the page, '/'-separated.
    suffixes : tuple of str
        Allowed endings (e.g. ``(".toml",)``), compared case-insensitively.
    field : str
        Field name for the error message.

    Returns
    -------
    Path
        The absolute, symlink-resolved path; it lies inside ``workdir``.
    """
    if not isinstance(name, str) or not name.strip() or "\x00" in name:
        raise InputError(field, name, "must be a non-empty relative path inside the working "
                         "folder")
    inside = "must be a relative path inside the working folder"
    if (name.startswith(("/", "\\", "~")) or PurePosixPath(name).is_absolute()
            or PureWindowsPath(name).is_absolute() or PureWindowsPath(name).drive):
        raise PathOutsideWorkdir(field, name, inside + " (absolute paths are refused)")
    parts = PurePosixPath(name.replace("\\", "/")).parts
    if ".." in parts:
        raise PathOutsideWorkdir(field, name, inside + " ('..' is refused)")
    if not name.lower().endswith(tuple(s.lower() for s in suffixes)):
        raise InputError(field, name, f"must end in {' or '.join(suffixes)}")
    root = Path(workdir).resolve()
    full = Path(os.path.realpath(root.joinpath(*parts)))
    if not full.is_relative_to(root):
        raise PathOutsideWorkdir(field, name, inside + " (a symbolic link leads outside it)")
    return full


def relative_name(workdir: Path, path: Path) -> str:
    """``path`` as the '/'-separated name the page uses (relative to ``workdir``)."""
    return Path(path).resolve().relative_to(Path(workdir).resolve()).as_posix()
