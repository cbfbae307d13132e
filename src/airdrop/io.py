"""Atomic output files: write to a temporary sibling, then rename over the target.

A failed or interrupted write never leaves a half-written output behind.
"""

from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path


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


def write_dataset(ds, target) -> Path:
    """Write an xarray Dataset to netCDF (``.nc``) or CSV (``.csv``) atomically."""
    target = Path(target)
    with atomic_path(target) as tmp:
        if target.suffix == ".csv":
            ds.to_dataframe().to_csv(tmp)
        else:
            ds.to_netcdf(tmp)
    return target
