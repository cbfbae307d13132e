"""GPS dropsondes: ASPEN-processed netCDF and raw AVAPS "D-files" -> wind-stick profile.

Both end as a :class:`~airdrop.weather.profiles.MeasuredProfile` whose ``track`` holds the
sonde's drift (time since launch, latitude, longitude, altitude) and whose ``qc`` says what was
dropped or repaired.  ASPEN netCDF altitudes are ASPEN's ``alt`` (hydrostatic, integrated up from
the surface) minus the surface elevation (``SfcAltitude``, zero over the ocean); D-file altitudes
are the GPS altitude, with the geopotential column only filling GPS gaps where it agrees, minus
the ground found from the splash (:func:`read_dfile`; record types in ``docs/weather.md``).
Samples whose altitude is missing (the 4 Hz wind records alternate with 2 Hz PTU records) take
it by linear interpolation in time between the nearest samples that have one.

D-file winds are "from" directions [deg] and speeds [m s-1]: ``u = -s sin(d)`` (east),
``v = -s cos(d)`` (north), then :func:`airdrop.frame.from_meteo_uv` gives ``(north, east)``.
"""

from __future__ import annotations

from functools import partial
from pathlib import Path

import numpy as np

from .. import frame
from ..errors import InputError
from .checks import MAX_GROUND_GAP_M, existing_file, masked_to_nan, open_netcdf, require_variables
from .despike import hampel_outliers
from .profiles import profile_from_samples

#: Seconds after launch whose D-file winds still carry the aircraft's motion (ASPEN's
#: ``WindEquilTime`` for this kind of drop).
WIND_SETTLE_S = 10.0

#: Altitudes this far above the launch altitude are discarded as glitches [m] (the D-file's GPS
#: altitude jumps to 23,874 m once in the sample drop).
LAUNCH_MARGIN_M = 300.0

#: Hampel filter of the GPS altitude: neighbours each side [samples at 2 Hz] and noise floor [m].
ALT_HALF_WINDOW, ALT_NOISE_M = 10, 10.0

#: Hampel filter of the winds: neighbours each side [samples at 4 Hz, 5 s] and noise floor
#: [m s-1] (ASPEN's ``WindErrorLow``, 1 m/s).
WIND_HALF_WINDOW, WIND_NOISE_MS = 20, 1.0

#: The geopotential altitude fills a GPS gap only between fixes at most this far apart in time
#: [s] (ASPEN's ``AltInterpSpan``) whose GPS-geopotential offsets agree within GEO_AGREE_M [m].
GEO_SPAN_S, GEO_AGREE_M = 60.0, 30.0

#: A sonde falls: its altitude drops by at least MIN_FALL_MS [m s-1] on average over
#: FALL_WINDOW_S [s] (a parachuted sonde falls at 10-25 m/s; 2 m/s leaves room for updrafts).
MIN_FALL_MS, FALL_WINDOW_S = 2.0, 20.0

#: A sonde whose data end while it falls within this height of sea level [m] splashed into the
#: sea there; its GPS altitude at that moment is the surface.
SPLASH_MSL_M = 50.0

# D-file columns (whitespace separated) and the values that mean "missing"
_D_COLUMNS = {"date": 3, "time": 4, "pressure_hpa": 5, "wdir_deg": 8, "wspd_ms": 9,
              "vvel_ms": 10, "lon_deg": 11, "lat_deg": 12, "geo_alt_m": 13, "gps_alt_m": 19}
_D_MISSING = {"pressure_hpa": 9999.0, "wdir_deg": 999.0, "wspd_ms": 999.0, "vvel_ms": 99.0,
              "lon_deg": 999.0, "lat_deg": 99.0, "geo_alt_m": 99999.0, "gps_alt_m": 99999.0}


def read_aspen_netcdf(path, *, altitude_variable: str = "alt", ground_elevation_m=None,
                      vertical: bool = False, out_of_bounds: str = "error",
                      drop_altitude_m=None, max_ground_gap_m: float = MAX_GROUND_GAP_M,
                      bin_m: float = 0.0):
    """Read an ASPEN-processed dropsonde netCDF file into a wind profile.

    Parameters
    ----------
    path : path-like
        File with ``time``, ``u_wind``, ``v_wind`` [m s-1] and ``alt`` or ``gpsalt`` [m].
    altitude_variable : {"alt", "gpsalt"}
        Geopotential (default) or GPS altitude.
    ground_elevation_m : float, optional
        Surface elevation [m above sea level]; default the file's ``SfcAltitude`` (else 0).
    vertical : bool
        Fly ASPEN's ``w_wind`` (interpolated in time onto the 4 Hz wind samples; it is given at
        the 2 Hz PTU samples only).  Off by default: ``w_wind`` is the sonde's measured fall
        minus the fall its drag model predicts, and over 0-1 km its mean is -0.7 to +0.3 m/s
        on the shared sondes, a fall-model bias rather than air motion, which moves a 1,000 m
        main descent by 5-118 m (``docs/weather.md``).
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
    if ground_elevation_m is not None:
        how = "given"
    elif np.isfinite(_float_or(attrs.get("SfcAltitude"), np.nan)):
        how = "ASPEN's SfcAltitude attribute"
    else:
        how = "sea level (no SfcAltitude attribute)"
    if ground_elevation_m is None:
        ground_elevation_m = _float_or(attrs.get("SfcAltitude"), 0.0)
    h = _altitude_in_time(t, alt) - float(ground_elevation_m)
    north, east = frame.from_meteo_uv(u, v)
    w = _altitude_in_time(t, w) if (vertical and w is not None) else None
    source = {"kind": "dropsonde_netcdf", "path": str(path), "launch": launch,
              "altitude_variable": alt_name, "altitude_reference": "MSL",
              "ground_elevation_m": float(ground_elevation_m), "ground_elevation_source": how,
              "vertical_wind": bool(vertical and w is not None),
              "description": str(attrs.get("SoundingDescription", ""))}
    return profile_from_samples(path.name, h, north, east, w, source=source,
                                track=_track(t, lat, lon, h), out_of_bounds=out_of_bounds,
                                drop_altitude_m=drop_altitude_m,
                                max_ground_gap_m=max_ground_gap_m, bin_m=bin_m)


def read_dfile(path, *, altitude_column: str = "auto", ground_elevation_m=None,
               wind_settle_s: float = WIND_SETTLE_S, out_of_bounds: str = "error",
               drop_altitude_m=None, max_ground_gap_m: float = MAX_GROUND_GAP_M,
               bin_m: float = 0.0):
    """Read a raw AVAPS D-file (text) into a wind profile, cleaned the way ASPEN would.

    What is kept (record types and columns are described in ``docs/weather.md``, inferred from
    the data and checked against ASPEN's QC files of the same sondes):

    * sonde records (``S..``) only: ``P..`` records are the sonde in the aircraft before launch
      (their wind is the aircraft's motion), ``A00`` is the aircraft's own data at launch;
    * records whose second digit is 0: ``S01`` / ``S11`` records are the ones AVAPS marked as
      received with errors, and hold the 68-294 m/s spikes of the sample drops;
    * winds from ``wind_settle_s`` seconds after launch on (ASPEN's ``WindEquilTime``);
    * samples where the sonde falls (a sonde that hangs in the launch tube, or whose GPS has
      frozen, reports the aircraft's motion as "wind");
    * winds of plausible speed (:data:`airdrop.quality.MAX_PLAUSIBLE_WIND_MS`) that are not
      spikes of a Hampel filter (:mod:`airdrop.weather.despike`) on the time-ordered samples.

    Altitude of each sample (``altitude_column="auto"``): the GPS altitude, despiked, where the
    sonde has a fix; elsewhere the geopotential altitude shifted onto the GPS one by the offset
    measured at the nearest fixes on both sides, where those offsets agree (the D-file's
    geopotential is integrated downward from the launch altitude and drifts 100-300 m by the
    ground); wind-only records take it linearly in time from their neighbours.

    Ground (``ground_elevation_m=None``): the GPS altitude where the sonde came to rest (surface
    records) or, for a sonde whose data end while it still falls within
    :data:`SPLASH_MSL_M` of sea level, the GPS altitude at the splash, extrapolated to the last
    record; else sea level, flagged in the QC report.

    Parameters
    ----------
    path : path-like
        The D-file.
    altitude_column : {"auto", "gps", "geopotential"}
        ``"auto"`` as above; ``"gps"`` or ``"geopotential"`` use that column only.
    ground_elevation_m : float, optional
        Ground (or sea surface) altitude in the altitude column's frame [m above sea level].
    wind_settle_s : float
        Seconds after launch whose winds are discarded [s].
    out_of_bounds, drop_altitude_m, max_ground_gap_m, bin_m
        As for :func:`read_aspen_netcdf`.

    Returns
    -------
    MeasuredProfile
        With ``qc`` (a :class:`~airdrop.quality.QCReport` of what was dropped) and ``source``
        entries ``altitude_reference`` ("MSL", the file's heights), ``ground_elevation_m`` and
        ``ground_elevation_source``.
    """
    from ..quality import QCReport

    path = existing_file(path, "AVAPS D-file")
    if altitude_column not in ("auto", "geopotential", "gps"):
        raise InputError("altitude_column", altitude_column,
                         "must be 'auto', 'gps' or 'geopotential'")
    rows, launch = _dfile_records(path)
    qc = QCReport(path.name, "MSL")
    t, cols, flagged = _dfile_columns(rows, launch)
    z = _dfile_altitude(t, cols, flagged, launch, altitude_column, qc)
    u_east, v_north, falling = _dfile_winds(t, z, cols, flagged, wind_settle_s, qc)
    alive = ~flagged & (np.isfinite(cols["wspd_ms"]) | np.isfinite(cols["pressure_hpa"]))
    t_end = float(t[alive][-1]) if alive.any() else float(t[-1])
    ground, ground_source = _dfile_ground(t, z, falling, t_end, ground_elevation_m, qc)
    qc = qc.rebased(ground, "AGL")  # the profile's (and the rest of the report's) reference
    h = z - ground
    north, east = frame.from_meteo_uv(u_east, v_north)
    source = {"kind": "dropsonde_dfile", "path": str(path),
              "launch": _stamp(launch[3], launch[4]), "altitude_column": altitude_column,
              "wind_settle_s": float(wind_settle_s), "altitude_reference": "MSL",
              "ground_elevation_m": float(ground), "ground_elevation_source": ground_source,
              "sonde_id": launch[2]}
    return profile_from_samples(path.name, h, north, east, None, source=source,
                                track=_track(t, cols["lat_deg"], cols["lon_deg"], h),
                                out_of_bounds=out_of_bounds, drop_altitude_m=drop_altitude_m,
                                max_ground_gap_m=max_ground_gap_m, bin_m=bin_m, qc=qc)


def _dfile_records(path):
    """The sonde (``S..``) records and the ``A00`` launch record of a D-file, split into fields;
    :class:`InputError` when either is missing."""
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
            elif kind.startswith("S"):
                rows.append(parts)
    if launch is None:
        raise InputError(f"{path.name}: records", "no A00 launch record",
                         "an AVAPS D-file must hold lines 'AVAPS-D.. A00 ...' (launch) followed "
                         "by sonde 'S' records")
    if not rows:
        raise InputError(f"{path.name}: records", "no S records after A00",
                         "the D-file holds no sonde data after launch")
    return rows, launch


def _dfile_columns(rows, launch):
    """Time since launch [s], the numeric columns (missing values as NaN) and the
    received-with-errors flags (``S01``/``S11``) of the records, in time order."""
    cols = {}
    for name, i in _D_COLUMNS.items():
        if name in ("date", "time"):
            continue
        a = np.array([_float_or(r[i], np.nan) for r in rows])
        a[np.isclose(a, _D_MISSING[name])] = np.nan
        cols[name] = a
    t = _seconds_since(launch, rows)
    order = np.argsort(t, kind="stable")
    t = t[order]
    cols = {k: v[order] for k, v in cols.items()}
    flagged = np.array([r[1][2:3] == "1" for r in rows])[order]
    return t, cols, flagged


def _dfile_altitude(t, cols, flagged, launch, altitude_column, qc):
    """Altitude of each sample [m MSL]: drops GPS altitudes above the launch, flagged records
    (their GPS, geopotential and position set to NaN in ``cols``) and GPS spikes, noting each in
    ``qc``; then the chosen column (or GPS then geopotential), filled in time."""
    gps, geo = cols["gps_alt_m"], cols["geo_alt_m"]
    top = max(_float_or(launch[_D_COLUMNS["geo_alt_m"]], np.nan),
              _float_or(launch[_D_COLUMNS["gps_alt_m"]], np.nan))
    if np.isfinite(top) and top < _D_MISSING["gps_alt_m"]:  # a falling sonde cannot climb
        glitch = gps > top + LAUNCH_MARGIN_M
        qc.add("altitude_spike", "dropped", gps[glitch],
               detail="GPS altitude far above the launch")
        gps[glitch] = np.nan
        geo[geo > top + LAUNCH_MARGIN_M] = np.nan
    # records AVAPS marked as received with errors: nothing in them is used
    z_flagged = np.interp(t[flagged], t[np.isfinite(gps)], gps[np.isfinite(gps)]) \
        if flagged.any() and np.isfinite(gps).sum() >= 2 else None
    qc.add("flagged_record", "dropped", z_flagged, count=int(flagged.sum()),
           detail="S01/S11 records (received with errors)")
    for c in (gps, geo, cols["lat_deg"], cols["lon_deg"]):
        c[flagged] = np.nan
    fix = np.isfinite(gps)
    spikes = np.zeros_like(fix)
    spikes[fix] = hampel_outliers(gps[fix], ALT_HALF_WINDOW, floor=ALT_NOISE_M)
    qc.add("altitude_spike", "dropped", gps[spikes], detail="GPS altitude (Hampel filter)")
    gps[spikes] = np.nan
    if altitude_column == "gps":
        z = gps
    elif altitude_column == "geopotential":
        z = geo
    else:
        z = _gps_then_geopotential(t, gps, geo, qc)
    return _altitude_in_time(t, z)


def _dfile_winds(t, z, cols, flagged, wind_settle_s, qc):
    """East and north wind components [m/s] (NaN east where the sample is dropped: settling,
    not falling, implausible speed or a Hampel spike, each noted in ``qc``) and the falling
    mask of the samples."""
    from ..quality import MAX_PLAUSIBLE_WIND_MS

    spd, d = cols["wspd_ms"], np.deg2rad(cols["wdir_deg"])
    u_east, v_north = -spd * np.sin(d), -spd * np.cos(d)
    wind = np.isfinite(u_east) & np.isfinite(v_north) & ~flagged
    settling = wind & (t < wind_settle_s)
    qc.add("launch_settling", "dropped", z[settling],
           detail=f"first {wind_settle_s:g} s after launch (the aircraft's motion)")
    wind &= ~settling
    falling = _falling(t, z)
    still = wind & ~falling & np.isfinite(z)
    qc.add("not_falling", "dropped", z[still],
           detail="sonde not descending (in the launch tube, on the surface or GPS frozen)")
    wind &= falling
    fast = wind & (np.hypot(u_east, v_north) > MAX_PLAUSIBLE_WIND_MS)
    qc.add("implausible_speed", "dropped", z[fast],
           detail=f"over {MAX_PLAUSIBLE_WIND_MS:g} m/s")
    wind &= ~fast
    spiky = np.zeros_like(wind)
    for c in (u_east, v_north):
        spiky[wind] |= hampel_outliers(c[wind], WIND_HALF_WINDOW, floor=WIND_NOISE_MS)
    qc.add("wind_spike", "dropped", z[spiky], detail="wind (Hampel filter)")
    wind &= ~spiky
    u_east[~wind] = np.nan
    return u_east, v_north, falling


def _gps_then_geopotential(t, gps, geo, qc):
    """GPS altitude where there is a fix; elsewhere geopotential + the GPS-geopotential offset
    interpolated in time between the nearest samples that have both, where the offsets at
    either side agree within :data:`GEO_AGREE_M` and lie within :data:`GEO_SPAN_S` [m]."""
    z = gps.copy()
    both = np.isfinite(gps) & np.isfinite(geo)
    fill = ~np.isfinite(gps) & np.isfinite(geo)
    if both.sum() < 2 or not fill.any():
        return z
    tb, off = t[both], (gps - geo)[both]
    j = np.searchsorted(tb, t[fill])
    lo, hi = np.clip(j - 1, 0, tb.size - 1), np.clip(j, 0, tb.size - 1)
    near = (np.abs(t[fill] - tb[lo]) <= GEO_SPAN_S) & (np.abs(tb[hi] - t[fill]) <= GEO_SPAN_S)
    agree = np.abs(off[hi] - off[lo]) <= GEO_AGREE_M
    ok = near & agree
    idx = np.flatnonzero(fill)
    z[idx[ok]] = geo[idx[ok]] + np.interp(t[idx[ok]], tb, off)
    used = idx[ok]
    qc.add("altitude_from_geopotential", "repaired", z[used],
           detail="no GPS fix: geopotential altitude shifted onto the GPS one")
    return z


def _falling(t, z):
    """Whether the sonde descends at each sample: its altitude falls by at least
    :data:`MIN_FALL_MS` on average over :data:`FALL_WINDOW_S` centred on the sample."""
    ok = np.isfinite(z)
    out = np.ones(t.shape, bool)
    if ok.sum() < 2:
        return out
    ta, za = t[ok], z[ok]
    half = FALL_WINDOW_S / 2
    a = np.interp(t - half, ta, za)
    b = np.interp(t + half, ta, za)
    span = np.minimum(t + half, ta[-1]) - np.maximum(t - half, ta[0])
    rate = np.where(span > 0, (b - a) / np.where(span > 0, span, 1.0), -np.inf)
    return rate <= -MIN_FALL_MS


def _dfile_ground(t, z, falling, t_end, given, qc):
    """Ground altitude [m, in the altitude's frame] and how it was found (``t_end``: time of
    the sonde's last good record [s])."""
    if given is not None:
        return float(given), "given"
    ok = np.isfinite(z)
    if not ok.any():
        return 0.0, "sea level (assumed)"
    last = np.flatnonzero(ok)[-1]
    rest = ok & ~falling & (t > t[last] - FALL_WINDOW_S)  # the last 20 s, if at rest
    fell = ok & falling
    if rest.sum() >= 4 and not falling[last] and fell.any() and \
            np.median(z[rest]) <= np.min(z[fell]) + SPLASH_MSL_M:  # at rest where it fell to
        return float(np.median(z[rest])), "surface records (sonde at rest)"
    fixes = np.flatnonzero(ok & falling)
    if fixes.size >= 2:
        i, k = fixes[-1], fixes[max(0, fixes.size - 9)]
        rate = (z[i] - z[k]) / max(t[i] - t[k], 1e-9)
        splash = z[i] + rate * max(t_end - t[i], 0.0)
        if abs(splash) <= SPLASH_MSL_M:
            return float(splash), "GPS at splash"
    qc.add("ground_unknown", "flagged", count=1,
           detail="no surface records or splash near sea level: ground taken as sea level "
                  "(give ground_elevation_m)")
    return 0.0, "sea level (assumed)"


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
    """The drift track's samples in time order, and a function that makes them a Dataset
    (:class:`~airdrop.weather.profiles.MeasuredProfile` calls it on first access)."""
    ok = np.isfinite(t) & np.isfinite(lat) & np.isfinite(lon)
    order = np.argsort(t[ok], kind="stable")
    # fancy indexing copies: later edits of the reader's arrays do not reach the track
    return partial(_track_dataset, t[ok][order], lat[ok][order], lon[ok][order], h[ok][order])


def _track_dataset(t, lat, lon, h):
    import xarray as xr

    return xr.Dataset(
        {"latitude_deg": ("time_s", lat), "longitude_deg": ("time_s", lon),
         "altitude_m": ("time_s", h, {"units": "m", "long_name": "above ground"})},
        coords={"time_s": t}, attrs={"what": "dropsonde drift track"})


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
