"""File locations, whole outputs and output checks.

Inputs: ``bundled:NAME`` names a file shipped in the package's ``data`` folder
(:func:`bundled_file`), anything else a path relative to the file that names it
(:func:`resolve_path`).

Outputs: files and study folders are written to a temporary sibling, then renamed.  A failed or
interrupted write (an exception, Ctrl-C) never leaves a half-written output or a temporary file
behind, and the earlier output stays as it was:

* :func:`atomic_path` / :func:`write_text` / :func:`write_dataset`: one file;
* :func:`atomic_folder`: a study folder (``montecarlo -o``, ``reproduce --out``, ``demo --out``,
  the studio's runs), refused when it already holds files unless ``overwrite``, and then
  replaced as a whole, so a folder never mixes two runs;
* :func:`check_output_file` / :func:`check_output_folder`: the checks a command runs on its
  output paths *before* it starts working, each raising one
  :class:`~airdrop.errors.InputError` that names the option.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from contextlib import contextmanager
from importlib import resources
from pathlib import Path

import numpy as np

from .errors import InputError

#: Prefix of a file shipped with the package (``bundled:p3_dropsonde_20200117.csv``).
BUNDLED_PREFIX = "bundled:"


def bundled_file(name: str) -> Path:
    """The path of a data file shipped in the package (``"p3_dropsonde_20200117.csv"``, with or
    without the ``bundled:`` prefix)."""
    if name.startswith(BUNDLED_PREFIX):
        name = name[len(BUNDLED_PREFIX):]
    return Path(str(resources.files("airdrop") / "data" / name))


def resolve_path(name: str, base) -> Path:
    """Resolve ``bundled:NAME`` or a path relative to the folder ``base`` (None: as given)."""
    if name.startswith(BUNDLED_PREFIX):
        return bundled_file(name)
    p = Path(name).expanduser()
    return p if p.is_absolute() or base is None else (Path(base) / p)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _nearest_existing(path: Path) -> Path:
    p = path.absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def _check_parent(field: str, path: Path) -> None:
    """The folders above ``path`` exist or can be created, and the nearest one is writable."""
    anchor = _nearest_existing(path.parent)
    if not anchor.is_dir():
        raise InputError(field, str(path), f"cannot be created: {anchor} is a file, not a folder")
    if not os.access(anchor, os.W_OK | os.X_OK):
        raise InputError(field, str(path), f"cannot be created: folder {anchor} is not writable")


def check_output_file(field: str, path, suffixes: tuple[str, ...] | None = None) -> Path:
    """Check, before any work, that ``path`` can be written as a file.

    Parameters
    ----------
    field : str
        The option or key named in the error (``"--impacts"``).
    path : path
        The file to be written (need not exist; its folders are created when written).
    suffixes : tuple of str, optional
        Allowed endings (``(".nc", ".csv")``).

    Raises
    ------
    InputError
        The suffix is not allowed, ``path`` is a folder, a folder above it is a file, or the
        nearest existing folder is not writable.  Nothing is created.
    """
    path = Path(path)
    if suffixes is not None and path.suffix.lower() not in suffixes:
        raise InputError(field, str(path), f"must end in {' or '.join(suffixes)}")
    if path.is_dir():
        raise InputError(field, str(path), "is a folder; must be a file to write")
    if path.exists() and not os.access(path, os.W_OK):
        raise InputError(field, str(path), "is not writable")
    _check_parent(field, path)
    return path


def _has_files(path: Path) -> bool:
    return path.is_dir() and any(path.iterdir())


def check_output_folder(field: str, path, overwrite: bool = False) -> Path:
    """Check, before any work, that ``path`` can become a study folder.

    Raises
    ------
    InputError
        ``path`` is a file, it is a folder that already holds files and ``overwrite`` is
        false, a folder above it is a file, or the nearest existing folder is not writable.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise InputError(field, str(path), "is a file; must be a folder (or not exist yet)")
    if _has_files(path) and not overwrite:
        raise InputError(field, str(path), "already holds files (an earlier run?); choose "
                         "another folder, or pass --overwrite to replace it as a whole")
    _check_parent(field, path)
    return path


@contextmanager
def atomic_path(target):
    """Yield a temporary path next to ``target``; on success it replaces ``target``."""
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=target.suffix, dir=target.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        # mkstemp creates 0600; give the output the permissions a plain open() would
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


@contextmanager
def atomic_folder(target, overwrite: bool = False, *, field: str = "--out"):
    """Write a whole folder: yield a fresh temporary sibling, renamed to ``target`` on success.

    Parameters
    ----------
    target : path
        The folder to produce.  Its parent folders are created.
    overwrite : bool
        If false, a ``target`` that already holds files is refused (before the body runs); if
        true, it is replaced as a whole when the body succeeds: nothing of the earlier run is
        left in it (no stale figures), and until then it stays untouched.
    field : str
        The option named in the error (``"--out"``).

    Yields
    ------
    pathlib.Path
        An empty folder ``.NAME.XXXX.tmp`` next to ``target``; write everything into it.

    Raises
    ------
    InputError
        As :func:`check_output_folder`, on entry.

    Notes
    -----
    If the body raises (or is interrupted), the temporary folder is removed and ``target`` is
    as it was.  The swap renames the earlier folder aside, renames the new one into place and
    then deletes the earlier one; if the second rename fails the earlier folder is put back.
    Example::

        with atomic_folder("study", overwrite=True) as tmp:
            write_study(study, tmp)
    """
    target = Path(target)
    check_output_folder(field, target, overwrite)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent))
    try:
        yield tmp
        os.chmod(tmp, 0o777 & ~_umask())  # mkdtemp makes 0700; give what mkdir would
        old = None
        if target.exists():
            if _has_files(target) and not overwrite:  # filled by someone else meanwhile
                check_output_folder(field, target, overwrite)
            old = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".old",
                                        dir=target.parent))
            os.replace(target, old / target.name)
        try:
            os.replace(tmp, target)
        except BaseException:
            if old is not None:
                os.replace(old / target.name, target)
                shutil.rmtree(old, ignore_errors=True)
            raise
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def write_text(target, text: str) -> Path:
    """Write ``text`` to ``target`` atomically."""
    with atomic_path(target) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(target)


def table_columns(ds):
    """``ds`` with every dimension of labelled components made into columns, for a table.

    A dimension whose coordinate holds strings (``component`` = north, east, up) becomes one
    variable per label, ``NAME_LABEL`` (``impact_velocity_ms_north``), and is dropped, so that
    :meth:`xarray.Dataset.to_dataframe` gives one row per value of the other dimensions
    (per ``run``) instead of repeating every row once per label.
    """
    ds = ds.copy()
    for dim in [d for d in ds.dims if d in ds.coords and ds[d].dtype.kind in "OUS"]:
        labels = [str(v) for v in ds[dim].values]
        for name in [n for n in ds.data_vars if dim in ds[n].dims]:
            for i, label in enumerate(labels):
                ds[f"{name}_{label}"] = ds[name].isel({dim: i}, drop=True)
            ds = ds.drop_vars(name)
        ds = ds.drop_vars([c for c in ds.coords if dim in ds[c].dims])
    return ds


def jsonable(v):
    """``v`` as plain JSON values: dicts (keys as strings), lists (from tuples and arrays),
    bools, ints and floats from their numpy kinds, non-finite floats as ``None`` (null)."""
    if isinstance(v, dict):
        return {str(k): jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple, np.ndarray)):
        return [jsonable(x) for x in v]
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (np.integer, int)):
        return int(v)
    if isinstance(v, (np.floating, float)):
        return float(v) if math.isfinite(float(v)) else None
    return v


def write_json(target, doc) -> Path:
    """Write ``doc`` (through :func:`jsonable`) to ``target`` as indented JSON, atomically."""
    return write_text(target, json.dumps(jsonable(doc), indent=2) + "\n")


def write_dataset(ds, target) -> Path:
    """Write an xarray Dataset to netCDF (``.nc``) or CSV (``.csv``) atomically.

    A CSV gets one row per value of the dataset's numeric dimensions (:func:`table_columns`).
    """
    target = Path(target)
    with atomic_path(target) as tmp:
        if target.suffix == ".csv":
            table_columns(ds).to_dataframe().to_csv(tmp)
        else:
            ds.to_netcdf(tmp)
    return target
