"""File locations and atomic output files.

Inputs: ``bundled:NAME`` names a file shipped in the package's ``data`` folder
(:func:`bundled_file`), anything else a path relative to the file that names it
(:func:`resolve_path`).  Outputs are written to a temporary sibling, then renamed over the
target, so a failed or interrupted write never leaves a half-written output behind.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from contextlib import contextmanager
from importlib import resources
from pathlib import Path

import numpy as np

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


def write_text(target, text: str) -> Path:
    """Write ``text`` to ``target`` atomically."""
    with atomic_path(target) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(target)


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
    """Write an xarray Dataset to netCDF (``.nc``) or CSV (``.csv``) atomically."""
    target = Path(target)
    with atomic_path(target) as tmp:
        if target.suffix == ".csv":
            ds.to_dataframe().to_csv(tmp)
        else:
            ds.to_netcdf(tmp)
    return target
