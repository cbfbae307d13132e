"""Checks every weather reader shares: one-line :class:`~airdrop.errors.InputError` messages for
files of the wrong kind, missing variables, all-missing data and altitude ranges that do not reach
the ground or the drop altitude.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import InputError

#: Largest gap [m] allowed between the ground and the lowest wind level by default.
MAX_GROUND_GAP_M = 100.0


def existing_file(path, what: str) -> Path:
    """Return ``path`` as a :class:`~pathlib.Path` if it is an existing file."""
    p = Path(path).expanduser()
    if not p.is_file():
        raise InputError("wind.file", str(p), f"must be an existing {what} file")
    return p


def open_netcdf(path, what: str, variables=()):
    """Open an existing netCDF file for reading (netCDF4), checking it holds ``variables``.

    ``what`` names the format in the messages (e.g. ``"WRF output"``).  Returns the open
    ``netCDF4.Dataset``; use it in a ``with`` block.
    """
    import netCDF4

    p = existing_file(path, f"{what} netCDF")
    try:
        ds = netCDF4.Dataset(p)
    except OSError:
        raise InputError("wind.file", str(p), f"must be a netCDF file ({what})") from None
    try:
        require_variables(p, variables, set(ds.variables), what)
    except InputError:
        ds.close()
        raise
    return ds


def require_variables(path: Path, names, present, what: str):
    """Raise if any of ``names`` is not among ``present`` (the variables a file holds)."""
    missing = [n for n in names if n not in present]
    if missing:
        raise InputError(f"{Path(path).name}: variables", sorted(present)[:12],
                         f"a {what} file must hold {', '.join(missing)} (missing)")


def altitude_reach(name: str, lowest_m: float, top_m: float, drop_altitude_m=None,
                   max_ground_gap_m: float = MAX_GROUND_GAP_M):
    """Check that winds reach down to the ground and up to the drop altitude.

    Parameters
    ----------
    name : str
        The file (or source) named in the message.
    lowest_m, top_m : float
        Lowest and highest altitude with wind data [m above ground].
    drop_altitude_m : float, optional
        Release altitude the data must reach [m above ground].
    max_ground_gap_m : float
        Largest allowed height of the lowest level above the ground [m].
    """
    if lowest_m > max_ground_gap_m:
        raise InputError(f"{name}: altitude range", f"{lowest_m:.0f} to {top_m:.0f} m",
                         f"does not reach the ground: the lowest wind is {lowest_m:.0f} m above "
                         f"ground (at most {max_ground_gap_m:g} m allowed, option "
                         "max_ground_gap_m)")
    if drop_altitude_m is not None and top_m < float(drop_altitude_m):
        raise InputError(f"{name}: altitude range", f"{lowest_m:.0f} to {top_m:.0f} m",
                         f"does not reach the drop altitude {float(drop_altitude_m):g} m "
                         f"(the highest wind is {top_m:.0f} m above ground)")


def some_valid(name: str, valid: np.ndarray, what: str = "wind"):
    """Raise if ``valid`` (a boolean mask) has no true entry."""
    if not np.any(valid):
        raise InputError(f"{name}: {what}", "all missing",
                         "the file holds no valid wind data (every value is missing or a fill "
                         "value)")


def masked_to_nan(a) -> np.ndarray:
    """A masked (netCDF4) array as float64 with NaN where masked or non-finite."""
    out = np.ma.filled(np.ma.asarray(a).astype(float), np.nan)
    out[~np.isfinite(out)] = np.nan
    return out
