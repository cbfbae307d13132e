"""GPS dropsondes: ASPEN-processed netCDF and raw AVAPS "D-files" -> wind-stick profile.

Both end as a :class:`~airdrop.weather.profiles.MeasuredProfile` whose ``track`` holds the
sonde's drift (time since launch, latitude, longitude, altitude).  Altitudes are the sonde's
geopotential altitude (``alt``; the D-file's "Geopoten Altitude" column), above sea level, made
above-ground by subtracting the surface elevation (ASPEN's ``SfcAltitude``, zero over the ocean).
Samples whose altitude is missing (the 4 Hz wind records alternate with 2 Hz PTU records) take it
by linear interpolation in time between the nearest samples that have one.

D-file winds are "from" directions [deg] and speeds [m s-1]: ``u = -s sin(d)`` (east),
``v = -s cos(d)`` (north), then :func:`airdrop.frame.from_meteo_uv` gives ``(north, east)``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import frame
from ..errors import InputError
from .checks import MAX_GROUND_GAP_M, existing_file, masked_to_nan, open_netcdf, require_variables
from .profiles import profile_from_samples

#: Seconds after launch whose D-file winds still carry the aircraft's motion (ASPEN's
#: ``WindEquilTime`` for this kind of drop).
WIND_SETTLE_S = 10.0

#: Altitudes this far above the launch altitude are discarded as glitches [m] (the D-file's GPS
#: altitude jumps to 23,874 m once in the sample drop).
LAUNCH_MARGIN_M = 300.0

# D-file columns (whitespace separated) and the values that mean "missing"
_D_COLUMNS = {"date": 3, "time": 4, "pressure_hpa": 5, "wdir_deg": 8, "wspd_ms": 9,
              "vvel_ms": 10, "lon_deg": 11, "lat_deg": 12, "geo_alt_m": 13, "gps_alt_m": 19}
_D_MISSING = {"pressure_hpa": 9999.0, "wdir_deg": 999.0, "wspd_ms": 999.0, "vvel_ms": 99.0,
              "lon_deg": 999.0, "lat_deg": 99.0, "geo_alt_m": 99999.0, "gps_alt_m": 99999.0}


def read_aspen_netcdf(path, *, altitude_variable: str = "alt", ground_elevation_m=None,
                      out_of_bounds: str = "error", drop_altitude_m=None,
                      max_ground_gap_m: float = MAX_GROUND_GAP_M, bin_m: float = 0.0):
    """Read an ASPEN-processed dropsonde netCDF file into a wind profile.

    Parameters
    ----------
    path : path-like
        File with ``time``, ``u_wind``, ``v_wind`` [m s-1] and ``alt`` or ``gpsalt`` [m].
    altitude_variable : {"alt", "gpsalt"}
        Geopotential (default) or GPS altitude.
    ground_elevation_m : float, optional
        Surface elevation [m above sea level]; default the file's ``SfcAltitude`` (else 0).
    bin_m : float
        Average samples in altitude bins this deep [m]; 0 keeps every altitude (repeated
        altitudes are averaged).
    out_of_bounds, drop_altitude_m, max_ground_gap_m
        See :func:`airdrop.weather.read_wind`.

    Returns
    -------
    MeasuredProfile
        With ``track`` (time_s, latitude_deg, longitude_deg, altitude_m along ``time_s``).
    """
    path = existing_file(path, "dropsonde netCDF")
    if altitude_variable not in ("alt", "gpsalt"):
        raise InputError("altitude_variable", altitude_variable, "must be 'alt' or 'gpsalt'")
    with open_netcdf(path, "ASPEN dropsonde", ("time", "u_wind", "v_wind")) as ds:
        names = set(ds.variables)
        alt_name = altitude_variable if altitude_variable in names else \
            ("gpsalt" if "gpsalt" in names else "alt")
        require_variables(path, (alt_name,), names, "dropsonde")
        t = masked_to_nan(ds["time"][:])
        u = masked_to_nan(ds["u_wind"][:])
        v = masked_to_nan(ds["v_wind"][:])
        w = masked_to_nan(ds["w_wind"][:]) if "w_wind" in names else None
        alt = masked_to_nan(ds[alt_name][:])
        lat = masked_to_nan(ds["lat"][:]) if "lat" in names else np.full_like(t, np.nan)
        lon = masked_to_nan(ds["lon"][:]) if "lon" in names else np.full_like(t, np.nan)
        attrs = {a: ds.getncattr(a) for a in ds.ncattrs()}
        launch = str(getattr(ds["time"], "units", "")).replace("seconds since ", "")
    if ground_elevation_m is None:
        ground_elevation_m = _float_or(attrs.get("SfcAltitude"), 0.0)
    h = _altitude_in_time(t, alt) - float(ground_elevation_m)
    north, east = frame.from_meteo_uv(u, v)
    source = {"kind": "dropsonde_netcdf", "path": str(path), "launch": launch,
              "altitude_variable": alt_name, "ground_elevation_m": float(ground_elevation_m),
              "description": str(attrs.get("SoundingDescription", ""))}
    return profile_from_samples(path.name, h, north, east, w, source=source,
                                track=_track(t, lat, lon, h), out_of_bounds=out_of_bounds,
                                drop_altitude_m=drop_altitude_m,
                                max_ground_gap_m=max_ground_gap_m, bin_m=bin_m)


def read_dfile(path, *, altitude_column: str = "geopotential", ground_elevation_m: float = 0.0,
               wind_settle_s: float = WIND_SETTLE_S, out_of_bounds: str = "error",
               drop_altitude_m=None, max_ground_gap_m: float = MAX_GROUND_GAP_M,
               bin_m: float = 0.0):
    """Read a raw AVAPS D-file (text) into a wind profile.

    Only sonde records (``S..``) after the launch record ``A00`` are used; the aircraft's
    ``P..`` records before launch are dropped, and so are winds of the first ``wind_settle_s``
    seconds after launch, which still carry the aircraft's motion (over 150 m s-1 in the sample
    drop).  Missing values (9999, 999, 99999 by column) become NaN, and so do altitudes more
    than ``LAUNCH_MARGIN_M`` above the launch record's altitude (GPS glitches).

    Parameters
    ----------
    path : path-like
        The D-file.
    altitude_column : {"geopotential", "gps"}
        Which altitude column to use.
    ground_elevation_m : float
        Surface elevation [m above sea level] (0 over the ocean).
    wind_settle_s : float
        Seconds after launch whose winds are discarded [s].
    out_of_bounds, drop_altitude_m, max_ground_gap_m, bin_m
        As for :func:`read_aspen_netcdf`.
    """
    path = existing_file(path, "AVAPS D-file")
    if altitude_column not in ("geopotential", "gps"):
        raise InputError("altitude_column", altitude_column, "must be 'geopotential' or 'gps'")
    rows, launch = [], None
    with path.open("r", encoding="ascii", errors="replace") as fh:
        for line in fh:
            if not line.startswith("AVAPS-D"):
                continue
            parts = line.split()
            if len(parts) < 20:
                continue
            kind = parts[1]
            if kind == "A00":
                launch = parts
            elif launch is not None and kind.startswith("S"):
                rows.append(parts)
    if launch is None:
        raise InputError(f"{path.name}: records", "no A00 launch record",
                         "an AVAPS D-file must hold lines 'AVAPS-D.. A00 ...' (launch) followed "
                         "by sonde 'S' records")
    if not rows:
        raise InputError(f"{path.name}: records", "no S records after A00",
                         "the D-file holds no sonde data after launch")
    cols = {}
    for name, i in _D_COLUMNS.items():
        if name in ("date", "time"):
            continue
        a = np.array([float(r[i]) for r in rows])
        a[np.isclose(a, _D_MISSING[name])] = np.nan
        cols[name] = a
    t = _seconds_since(launch, rows)
    alt = cols["geo_alt_m" if altitude_column == "geopotential" else "gps_alt_m"]
    top = max(_float_or(launch[_D_COLUMNS["geo_alt_m"]], np.nan),
              _float_or(launch[_D_COLUMNS["gps_alt_m"]], np.nan))
    if np.isfinite(top) and top < _D_MISSING["gps_alt_m"]:  # a falling sonde cannot climb
        alt[alt > top + LAUNCH_MARGIN_M] = np.nan            # far above launch: GPS glitches
    h = _altitude_in_time(t, alt) - float(ground_elevation_m)
    spd, d = cols["wspd_ms"], np.deg2rad(cols["wdir_deg"])
    u_east, v_north = -spd * np.sin(d), -spd * np.cos(d)
    settled = t >= wind_settle_s
    u_east[~settled] = np.nan
    north, east = frame.from_meteo_uv(u_east, v_north)
    source = {"kind": "dropsonde_dfile", "path": str(path),
              "launch": _stamp(launch[3], launch[4]), "altitude_column": altitude_column,
              "wind_settle_s": float(wind_settle_s), "ground_elevation_m": float(ground_elevation_m),
              "sonde_id": launch[2]}
    return profile_from_samples(path.name, h, north, east, None, source=source,
                                track=_track(t, cols["lat_deg"], cols["lon_deg"], h),
                                out_of_bounds=out_of_bounds, drop_altitude_m=drop_altitude_m,
                                max_ground_gap_m=max_ground_gap_m, bin_m=bin_m)


def _altitude_in_time(t, alt):
    """Altitude at every sample: measured where present, else linear in time between the
    nearest measured samples (NaN outside them)."""
    ok = np.isfinite(t) & np.isfinite(alt)
    if ok.sum() < 2:
        return np.where(ok, alt, np.nan)
    order = np.argsort(t[ok])
    ta, aa = t[ok][order], alt[ok][order]
    out = np.interp(t, ta, aa, left=np.nan, right=np.nan)
    return np.where(ok, alt, out)


def _track(t, lat, lon, h):
    import xarray as xr

    ok = np.isfinite(t) & np.isfinite(lat) & np.isfinite(lon)
    order = np.argsort(t[ok], kind="stable")
    return xr.Dataset(
        {"latitude_deg": ("time_s", lat[ok][order]), "longitude_deg": ("time_s", lon[ok][order]),
         "altitude_m": ("time_s", h[ok][order], {"units": "m", "long_name": "above ground"})},
        coords={"time_s": t[ok][order]}, attrs={"what": "dropsonde drift track"})


def _seconds_since(launch, rows):
    t0 = _datetime(launch[3], launch[4])
    return np.array([(_datetime(r[3], r[4]) - t0) / np.timedelta64(1, "ms") / 1000.0
                     for r in rows])


def _datetime(yymmdd: str, hhmmss: str) -> np.datetime64:
    day = np.datetime64(f"20{yymmdd[:2]}-{yymmdd[2:4]}-{yymmdd[4:6]}")
    secs = int(hhmmss[:2]) * 3600 + int(hhmmss[2:4]) * 60 + float(hhmmss[4:])
    return day + np.timedelta64(int(round(secs * 1000)), "ms")


def _stamp(yymmdd, hhmmss) -> str:
    return str(_datetime(yymmdd, hhmmss)) + " UTC"


def _float_or(value, default: float) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        return default


def is_dfile(path: Path) -> bool:
    """Whether the file's first line looks like an AVAPS D-file."""
    with open(path, "rb") as fh:
        return fh.read(6) == b"AVAPS-"
