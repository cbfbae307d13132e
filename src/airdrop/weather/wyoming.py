"""University of Wyoming sounding text (``PRES HGHT TEMP ... DRCT SKNT ...``) -> wind profile.

Heights ``HGHT`` [m above sea level] become heights above ground by subtracting the station
elevation (default: the height of the first level that reports a wind, which in these files is
the surface observation).  Speeds ``SKNT`` [knots] are converted with 1 kn = 1852/3600 m s-1;
``DRCT`` is the direction the wind blows *from* [deg].  Levels without a wind (blank columns, as
at pressures below the ground) are dropped.
"""

from __future__ import annotations

import numpy as np

from .. import frame
from ..errors import InputError
from .checks import MAX_GROUND_GAP_M, existing_file
from .profiles import profile_from_samples

KNOT_MS = 1852.0 / 3600.0


def read_wyoming(path, *, station_elevation_m=None, out_of_bounds: str = "error",
                 drop_altitude_m=None, max_ground_gap_m: float = MAX_GROUND_GAP_M):
    """Read a University of Wyoming text sounding.

    Parameters
    ----------
    path : path-like
        The text file (the table between dashed lines under a ``PRES HGHT ...`` header).
    station_elevation_m : float, optional
        Station elevation [m above sea level]; default the file's ``Station elevation`` line if
        present, else the lowest level that reports a wind.
    out_of_bounds, drop_altitude_m, max_ground_gap_m
        See :func:`airdrop.weather.read_wind`.
    """
    path = existing_file(path, "Wyoming sounding text")
    lines = path.read_text(encoding="ascii", errors="replace").splitlines()
    head = next((i for i, ln in enumerate(lines) if ln.split()[:2] == ["PRES", "HGHT"]), None)
    if head is None:
        raise InputError(f"{path.name}: header", lines[0][:40] if lines else "",
                         "a Wyoming sounding must have a 'PRES HGHT TEMP ... DRCT SKNT' header")
    names = lines[head].split()
    for need in ("HGHT", "DRCT", "SKNT"):
        if need not in names:
            raise InputError(f"{path.name}: columns", names, f"must include {need}")
    # fixed-width table: every column is 7 characters wide
    width = 7
    idx = {n: i for i, n in enumerate(names)}
    rows, elevation = [], None
    body = lines[head + 3:]
    for ln in body:
        if ln.startswith("Station") or ln.strip().startswith("</") or not ln.strip():
            break
        if ln.startswith("-"):
            continue
        cells = [ln[i * width:(i + 1) * width].strip() for i in range(len(names))]
        rows.append([float(c) if c else np.nan for c in cells])
    for ln in lines:
        if "Station elevation" in ln:
            elevation = float(ln.split(":")[1])
    if not rows:
        raise InputError(f"{path.name}: table", "empty", "the sounding holds no data rows")
    a = np.array(rows)
    hght, drct, sknt = a[:, idx["HGHT"]], a[:, idx["DRCT"]], a[:, idx["SKNT"]]
    has_wind = np.isfinite(hght) & np.isfinite(drct) & np.isfinite(sknt)
    given = station_elevation_m
    if station_elevation_m is None:
        station_elevation_m = elevation if elevation is not None else \
            (float(hght[has_wind][0]) if has_wind.any() else 0.0)
    north, east = frame.from_speed_direction(sknt * KNOT_MS, drct)
    h = hght - float(station_elevation_m)
    # levels without a wind (thermodynamic-only levels, or pressures below the ground whose
    # height is extrapolated) are not wind data: they are left out, not reported
    keep = has_wind
    if given is not None:
        how = "given"
    elif elevation is not None:
        how = "file's Station elevation line"
    else:
        how = "lowest level with a wind (surface observation)"
    source = {"kind": "wyoming", "path": str(path), "title": lines[0].strip(),
              "station_elevation_m": float(station_elevation_m), "altitude_reference": "MSL",
              "ground_elevation_m": float(station_elevation_m), "ground_elevation_source": how}
    return profile_from_samples(path.name, np.where(keep, h, np.nan),
                                np.where(keep, north, np.nan), np.where(keep, east, np.nan),
                                source=source, out_of_bounds=out_of_bounds,
                                drop_altitude_m=drop_altitude_m,
                                max_ground_gap_m=max_ground_gap_m, listed_levels=True)


def is_wyoming(path) -> bool:
    """Whether a text file holds a Wyoming-style ``PRES HGHT ... SKNT`` header."""
    with open(path, "rb") as fh:
        head = fh.read(4096).decode("ascii", "replace")
    return any(ln.split()[:2] == ["PRES", "HGHT"] and "SKNT" in ln.split()
               for ln in head.splitlines())
