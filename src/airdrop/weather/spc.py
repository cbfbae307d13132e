"""SPC/SHARPpy text soundings (``%TITLE%`` ... ``%RAW%`` ... ``%END%``) -> wind profile.

The layout SHARPpy reads and writes (its ``spc_decoder``): a ``%TITLE%`` line followed by the
station and the time (``ABR   060728/0000`` or ``OUN 110522/1200 35.2,-97.4``), a column
header ``LEVEL HGHT TEMP DWPT WDIR WSPD``, then between ``%RAW%`` and ``%END%`` one comma
separated row per level: pressure [hPa], height [m above sea level], temperature and dew point
[deg C], direction the wind blows *from* [deg] and speed [knots]; ``-9999`` is missing.

The surface is the lowest level that reports a temperature (SHARPpy's ``Profile.get_sfc``):
its height is the station elevation unless ``station_elevation_m`` is given, and levels listed
before it (SPC files often carry a 1000 hPa level below the ground, extrapolated or all
missing) are dropped as below ground.  Heights become heights above the ground by subtracting
it (altitude reference ``"AGL"``).
"""

from __future__ import annotations

import re

import numpy as np

from .. import frame
from ..errors import InputError
from ..quality import QCReport
from .checks import MAX_GROUND_GAP_M, existing_file
from .profiles import profile_from_samples
from .wyoming import KNOT_MS

MISSING = -9999.0
COLUMNS = ("LEVEL", "HGHT", "TEMP", "DWPT", "WDIR", "WSPD")


def read_spc(path, *, station_elevation_m=None, out_of_bounds: str = "error",
             drop_altitude_m=None, max_ground_gap_m: float = MAX_GROUND_GAP_M):
    """Read an SPC/SHARPpy ``%RAW%`` sounding as a wind profile.

    Parameters
    ----------
    path : path-like
        The text file.
    station_elevation_m : float, optional
        Ground elevation [m above sea level]; default the surface level's height (the lowest
        level with a temperature).
    out_of_bounds, drop_altitude_m, max_ground_gap_m
        See :func:`airdrop.weather.read_wind`.
    """
    path = existing_file(path, "SPC/SHARPpy sounding text")
    lines = [ln.strip() for ln in path.read_text(encoding="ascii", errors="replace")
             .splitlines()]
    if "%RAW%" not in lines or "%END%" not in lines:
        raise InputError(f"{path.name}: layout", lines[0][:40] if lines else "",
                         "an SPC/SHARPpy sounding must hold a %RAW% ... %END% table")
    start, end = lines.index("%RAW%") + 1, lines.index("%END%")
    title = ""
    if "%TITLE%" in lines and lines.index("%TITLE%") + 1 < len(lines):
        title = lines[lines.index("%TITLE%") + 1]
    rows = []
    for k, ln in enumerate(lines[start:end]):
        if not ln or ln.startswith("%"):
            continue
        try:
            cells = [float(c) for c in ln.split(",")]
        except ValueError:
            cells = []
        if len(cells) != len(COLUMNS):
            raise InputError(f"{path.name}: line {start + k + 1}", ln[:60],
                             f"must hold {len(COLUMNS)} comma-separated numbers "
                             f"({', '.join(COLUMNS)})")
        rows.append(cells)
    if not rows:
        raise InputError(f"{path.name}: table", "empty", "the %RAW% table holds no levels")
    a = np.where(np.array(rows) == MISSING, np.nan, np.array(rows))
    hght, tmpc, wdir, wspd = a[:, 1], a[:, 2], a[:, 4], a[:, 5]
    # the surface: the lowest level that reports a temperature (SHARPpy's Profile.get_sfc);
    # SPC files often list a 1000 hPa level below it, extrapolated or all missing
    observed = np.flatnonzero(np.isfinite(tmpc) & np.isfinite(hght))
    if station_elevation_m is None:
        if observed.size == 0:
            raise InputError(f"{path.name}: surface height", "missing",
                             "no level reports a temperature and a height (the surface); "
                             "pass station_elevation_m")
        station_elevation_m = float(hght[observed[0]])
    sub = np.zeros(len(hght), bool)
    if observed.size:
        sub[:observed[0]] = True      # listed before the surface: below the ground
    ground = float(station_elevation_m)
    qc = QCReport(path.name, "AGL")
    north, east = frame.from_speed_direction(wspd * KNOT_MS, wdir)
    h = hght - ground
    qc.add("below_ground", "dropped", h[sub], count=int(sub.sum()),
           detail="levels listed below the surface level (extrapolated or missing)")
    h = np.where(sub, np.nan, h)
    station, when = _title(title)
    source = {"kind": "spc", "path": str(path), "title": title, "station": station,
              "time": when, "station_elevation_m": ground, "ground_elevation_m": ground,
              "altitude_reference": "AGL"}
    prof = profile_from_samples(path.name, h, north, east, source=source,
                                out_of_bounds=out_of_bounds, drop_altitude_m=drop_altitude_m,
                                max_ground_gap_m=max_ground_gap_m, qc=qc, listed_levels=True,
                                report_windless=True)
    return prof


def _title(title: str):
    """``(station, ISO time or None)`` from SPC's title line ``STN yymmdd/hhmm [lat,lon]``."""
    m = re.match(r"(\S+)\s+(\d{6})/(\d{4})", title)
    if not m:
        return (title.split()[0] if title.split() else None), None
    yy, mm, dd = int(m.group(2)[:2]), m.group(2)[2:4], m.group(2)[4:]
    year = 1900 + yy if yy >= 50 else 2000 + yy   # SHARPpy's SARS archive reaches back to 1950s
    return m.group(1), f"{year}-{mm}-{dd}T{m.group(3)[:2]}:{m.group(3)[2:]}"


def is_spc(path) -> bool:
    """Whether a text file holds SPC's ``%RAW%`` table."""
    with open(path, "rb") as fh:
        head = fh.read(65536).decode("ascii", "replace")
    return any(ln.strip() == "%RAW%" for ln in head.splitlines())
