"""NOAA IGRA2 radiosonde text (a station's ``*-data.txt``, many soundings) -> wind profile.

IGRA version 2 "data" layout (NOAA NCEI's ``igra2-data-format.txt``; fixed columns, 1-based):
a header line per sounding ``#`` + station id (2-12), year (14-17), month (19-20), day (22-23),
hour (25-26, 99 = missing), release time (28-31), number of levels (33-36), data sources,
latitude (56-62) and longitude (64-71) in 1e-4 deg; then one line per level: level type
(1: standard pressure level, 2: other pressure level, 3: wind level by height; second digit 1
= surface, 2 = tropopause), elapsed time (4-8), pressure (10-15) [Pa], geopotential height
(17-21) [m above sea level], temperature, humidity, wind direction (41-45) [deg, from] and speed
(47-51) [0.1 m s-1]; -9999 missing, -8888 removed by NOAA's QC.  (The shared Utqiagvik file,
from siphon's test data, follows it: its surface rows, level types and units were checked
against the values the same file's header and neighbours imply.)

A file holds several soundings: ``time`` picks one (an ISO time, or an index); without it a file
with more than one sounding is refused with the list of its times.  The ground is the surface
level's height (or ``station_elevation_m``).  A level with a wind and a pressure but no height
gets its height interpolated in log-pressure between the neighbouring levels that have both
(recorded as repaired).
"""

from __future__ import annotations

import re
from datetime import datetime

import numpy as np

from .. import frame
from ..errors import InputError
from ..quality import QCReport
from .checks import MAX_GROUND_GAP_M, existing_file
from .profiles import profile_from_samples

HEADER = re.compile(r"^#[A-Z0-9]{11} \d{4} \d\d \d\d \d\d ")


def read_igra2(path, *, time=None, station_elevation_m=None, out_of_bounds: str = "error",
               drop_altitude_m=None, max_ground_gap_m: float = MAX_GROUND_GAP_M):
    """Read one sounding of an IGRA2 station file as a wind profile.

    Parameters
    ----------
    path : path-like
        The station's data file (text).
    time : str, datetime or int, optional
        The sounding's nominal time (``"2010-06-01T12"``) or its index in the file; required
        when the file holds more than one.
    station_elevation_m : float, optional
        Ground elevation [m above sea level]; default the surface level's height.
    out_of_bounds, drop_altitude_m, max_ground_gap_m
        See :func:`airdrop.weather.read_wind`.
    """
    path = existing_file(path, "IGRA2 station text")
    lines = path.read_text(encoding="ascii", errors="replace").splitlines()
    heads = [i for i, ln in enumerate(lines) if HEADER.match(ln)]
    if not heads:
        raise InputError(f"{path.name}: header", lines[0][:40] if lines else "",
                         "an IGRA2 file must start each sounding with '#STATIONID YYYY MM DD "
                         "HH' (columns 1-26)")
    times = [_nominal(lines[i]) for i in heads]
    k = _pick(path.name, times, time)
    first, last = heads[k] + 1, heads[k + 1] if k + 1 < len(heads) else len(lines)
    rows = [_level(ln) for ln in lines[first:last] if ln.strip()]
    announced = _int(lines[heads[k]][32:36])
    if not rows:
        raise InputError(f"{path.name}: sounding {times[k]}", "no levels",
                         f"the sounding holds no level lines (its header announces "
                         f"{announced}: a truncated file?)")
    a = np.array(rows, float)   # type1, type2, pressure Pa, gph m, wdir deg, wspd m/s
    t2, p, gph, wdir, wspd = a[:, 1], a[:, 2], a[:, 3], a[:, 4], a[:, 5]
    qc = QCReport(path.name, "AGL")
    if announced is not None and len(rows) != announced:
        qc.add("level_count", "flagged", count=abs(announced - len(rows)),
               detail=f"the header announces {announced} levels, the file holds {len(rows)}")
    gph = _fill_heights(qc, p, gph, np.isfinite(wdir) & np.isfinite(wspd))
    if station_elevation_m is None:
        surface = np.flatnonzero((t2 == 1) & np.isfinite(gph))
        if surface.size == 0:
            raise InputError(f"{path.name}: sounding {times[k]}", "no surface level",
                             "the ground is the surface level's height: pass "
                             "station_elevation_m")
        station_elevation_m = float(gph[surface[0]])
    ground = float(station_elevation_m)
    north, east = frame.from_speed_direction(wspd, wdir)
    h = gph - ground
    head = lines[heads[k]]
    source = {"kind": "igra2", "path": str(path), "station": head[1:12], "time": times[k],
              "soundings_in_file": times, "latitude_deg": _coord(head[55:62]),
              "longitude_deg": _coord(head[63:71]), "station_elevation_m": ground,
              "ground_elevation_m": ground, "altitude_reference": "AGL"}
    prof = profile_from_samples(path.name, h, north, east, source=source,
                                out_of_bounds=out_of_bounds, drop_altitude_m=drop_altitude_m,
                                max_ground_gap_m=max_ground_gap_m, qc=qc, listed_levels=True,
                                report_windless=True)
    return prof


def _nominal(head: str) -> str:
    hour = head[24:26]
    hh = "00" if hour == "99" else hour
    return f"{head[13:17]}-{head[18:20]}-{head[21:23]}T{hh}:00"


def _pick(name, times, time) -> int:
    listing = ", ".join(times[:12]) + (", ..." if len(times) > 12 else "")
    if time is None:
        if len(times) == 1:
            return 0
        raise InputError(f"{name}: time", "not given", f"the file holds {len(times)} "
                         f"soundings: choose one with time (one of {listing})")
    if isinstance(time, (int, np.integer)) and not isinstance(time, bool):
        if not -len(times) <= time < len(times):
            raise InputError("time", int(time), f"must be an index in [0, {len(times) - 1}]")
        return int(time) % len(times)
    try:
        t = np.datetime64(time.isoformat() if isinstance(time, datetime) else
                          str(time).replace(" ", "T").rstrip("Z"), "m")
    except ValueError:
        raise InputError("time", str(time), f"must be an ISO time, one of {listing}") from None
    hits = [i for i, s in enumerate(times) if np.datetime64(s, "m") == t]
    if not hits:
        raise InputError("time", str(time), f"is not a sounding of {name} (its soundings: "
                         f"{listing})")
    return hits[0]


def _level(ln: str):
    def num(a, b):
        s = ln[a:b].strip()
        v = float(s) if s else -9999.0
        return np.nan if v in (-9999.0, -8888.0) else v

    try:
        spd = num(46, 51)
        return (float(ln[0]), float(ln[1]), num(9, 15), num(16, 21), num(40, 45),
                spd / 10.0)
    except ValueError:
        raise InputError("IGRA2 level line", ln[:52], "must follow the IGRA2 data columns "
                         "(pressure 10-15, height 17-21, direction 41-45, speed 47-51)") \
            from None


def _fill_heights(qc, p, gph, has_wind):
    """Heights of wind levels that give a pressure but no height: linear in ln(p) between the
    neighbouring levels that give both (``repaired`` in ``qc``)."""
    gph = gph.copy()
    both = np.isfinite(p) & np.isfinite(gph) & (p > 0)
    need = has_wind & ~np.isfinite(gph) & np.isfinite(p) & (p > 0)
    if need.any() and both.sum() >= 2:
        lp = np.log(p[both])
        order = np.argsort(lp)
        x = np.log(p[need])
        inside = (x >= lp.min()) & (x <= lp.max())
        idx = np.flatnonzero(need)[inside]
        gph[idx] = np.interp(np.log(p[idx]), lp[order], gph[both][order])
        qc.add("missing_height", "repaired", gph[idx],
               detail="height interpolated in log-pressure between neighbouring levels")
    return gph


def _int(text: str):
    try:
        return int(text)
    except ValueError:
        return None


def _coord(text: str):
    try:
        v = float(text)
    except ValueError:
        return None
    return None if v in (-99999.0, -9999.0) else v / 1e4


def is_igra2(path) -> bool:
    """Whether a text file starts with an IGRA2 sounding header."""
    with open(path, "rb") as fh:
        first = fh.readline(200).decode("ascii", "replace")
    return bool(HEADER.match(first))
