"""Campaign impacts out to other tools: a flat CSV table and a GeoJSON map layer.

* :func:`impacts_to_csv` writes one row per (policy, run): release point, the drawn parameters,
  impact point, transition altitude, time under the main canopy and status, in the local frame
  of :mod:`airdrop.frame` (x north, y east [m]).
* :func:`impacts_to_geojson` writes an RFC 7946 FeatureCollection in WGS84 longitude/latitude,
  placing the local frame's origin at a given geodetic point (:func:`local_to_lonlat`).

Both build the whole file in memory and then write it atomically (:mod:`airdrop.io`): a failed
call leaves no file, and an existing file is either replaced whole or left as it was.
"""

from __future__ import annotations

import csv
import io as _stdio
import json
import math

import numpy as np

from ..errors import InputError, in_range
from ..io import write_text
from ..simulate import STATUS_NAMES

#: WGS84 semi-major axis [m] and flattening (NIMA TR8350.2).
WGS84_A_M = 6378137.0
WGS84_F = 1.0 / 298.257223563
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)

#: CSV columns, in order: (column, impacts variable or None for a derived one).
CSV_COLUMNS = (
    ("policy", None), ("run", None), ("status", "status"), ("status_name", None),
    ("release_x_m", "release_x_m"), ("release_y_m", "release_y_m"),
    ("release_altitude_m", "release_altitude_m"),
    ("main_drag_coefficient", "main_drag_coefficient"),
    ("wind_magnitude_scale", "wind_magnitude_scale"),
    ("wind_direction_offset_rad", "wind_direction_offset_rad"),
    ("impact_x_m", "impact_x_m"), ("impact_y_m", "impact_y_m"),
    ("impact_time_s", "impact_time_s"),
    ("impact_ground_height_m", "impact_ground_height_m"),
    ("impact_ground_elevation_m", "impact_ground_elevation_m"),
    ("transition_altitude_m", "transition_altitude_m"),
    ("transition_time_s", "transition_time_s"),
    ("time_under_main_s", None),
)


def _rows(result):
    """Per policy, the columns of :data:`CSV_COLUMNS` as arrays of one campaign's runs."""
    for policy, ds in result.impacts.items():
        n = ds.sizes["run"]
        cols = {name: (ds[var].values if var in ds else np.full(n, np.nan))
                for name, var in CSV_COLUMNS if var is not None}
        if "status" not in ds:
            cols["status"] = np.full(n, -1)
        cols["run"] = ds["run"].values if "run" in ds.coords else np.arange(n)
        cols["time_under_main_s"] = cols["impact_time_s"] - cols["transition_time_s"]
        cols["status_name"] = [STATUS_NAMES.get(int(s), "unknown") for s in cols["status"]]
        yield policy, n, cols


def _cell(v) -> str:
    """Text of one CSV cell: ``repr`` of floats, so reading back gives the same number."""
    if isinstance(v, (float, np.floating)):
        return repr(float(v))  # 'nan' for runs that did not land
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return str(v)


def impacts_to_csv(result, path):
    """Write every run of every policy of a campaign as one CSV row.

    Parameters
    ----------
    result : CampaignResult
        From :func:`airdrop.montecarlo.run_campaign`.
    path : str or path-like
        Output file; written atomically (a temporary sibling renamed over it).

    Returns
    -------
    pathlib.Path
        ``path``.

    Notes
    -----
    Columns (:data:`CSV_COLUMNS`): ``policy``, ``run``, ``status`` (code of
    :data:`airdrop.simulate.STATUS_NAMES`) and ``status_name``, the release point
    ``release_x_m``, ``release_y_m`` (north, east [m]) and ``release_altitude_m`` [m above
    the datum], the drawn parameters ``main_drag_coefficient`` [-], ``wind_magnitude_scale`` [-]
    and ``wind_direction_offset_rad`` [rad], the impact ``impact_x_m``, ``impact_y_m`` [m],
    ``impact_time_s`` [s after release], the ground there ``impact_ground_height_m`` [m above
    the datum] and ``impact_ground_elevation_m`` [m above sea level] (flat ground: 0 and the
    datum), ``transition_altitude_m`` (main deployment) [m above the datum],
    ``transition_time_s`` [s] and ``time_under_main_s`` = impact time - transition time [s].
    Floats are written with ``repr`` (shortest text that reads back to the same float64);
    runs that did not land hold ``nan``.
    """
    buf = _stdio.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([name for name, _ in CSV_COLUMNS])
    for policy, n, cols in _rows(result):
        cols["policy"] = [policy] * n
        for i in range(n):
            w.writerow([_cell(cols[name][i]) for name, _ in CSV_COLUMNS])
    return write_text(path, buf.getvalue())


# -- geodesy -----------------------------------------------------------------------------------
def _check_origin(origin_lat_deg, origin_lon_deg) -> tuple[float, float]:
    lat = in_range("origin_lat_deg", origin_lat_deg, -90.0, 90.0, lo_open=True, hi_open=True)
    lon = in_range("origin_lon_deg", origin_lon_deg, -180.0, 180.0)
    return lat, lon


def radii_of_curvature(lat_deg):
    """WGS84 meridional and prime-vertical radii of curvature ``(M, N)`` [m] at ``lat_deg``.

    ``M = a (1 - e2) / (1 - e2 sin^2 phi)^1.5`` and ``N = a / (1 - e2 sin^2 phi)^0.5``.
    """
    s2 = np.sin(np.deg2rad(lat_deg)) ** 2
    w = 1.0 - WGS84_E2 * s2
    return WGS84_A_M * (1.0 - WGS84_E2) / w ** 1.5, WGS84_A_M / np.sqrt(w)


def local_to_lonlat(x_m, y_m, origin_lat_deg, origin_lon_deg):
    """Longitude and latitude [deg, WGS84] of local-frame ground points.

    Parameters
    ----------
    x_m, y_m : array_like
        North and east [m] in the local tangent plane whose origin is the ground point
        (``origin_lat_deg``, ``origin_lon_deg``) on the WGS84 ellipsoid.
    origin_lat_deg : float
        Geodetic latitude of the origin, in (-90, 90) [deg].
    origin_lon_deg : float
        Longitude of the origin, in [-180, 180] [deg].

    Returns
    -------
    lon_deg, lat_deg : ndarray
        Longitudes wrapped to [-180, 180) and geodetic latitudes [deg].

    Raises
    ------
    InputError
        For an origin outside the ranges above (field ``origin_lat_deg`` / ``origin_lon_deg``).

    Notes
    -----
    The point ``(x, y)`` is placed on the tangent plane of the ellipsoid at the origin
    (east-north-up with up = 0), converted to Earth-centred Cartesian coordinates and back to
    geodetic latitude and longitude (the normal's foot on the ellipsoid; the height the plane
    rises above the ellipsoid, ``d^2 / 2R``, 2 m at 5 km, is dropped).  The inverse iteration
    runs to machine precision, so the conversion is exact for that plane, at any distance and
    across a pole or the antimeridian.  To first order it is ``dlat = x / M`` and
    ``dlon = y / (N cos lat)`` with the radii at the origin (:func:`radii_of_curvature`).  That
    first-order formula alone is good to about a millimetre northward at 1 km (2 cm at 5 km)
    but not eastward: a straight eastward line in the plane leaves the parallel towards the
    equator by ``y^2 tan(lat) / 2N``, 8 cm at 1 km and 2 m at 5 km at 45 deg, which this
    conversion keeps.  The simulation's ground is flat; mapped this way, its distances differ
    from those on the ellipsoid by about ``(d / R)^2 / 3`` relative (1 mm over 5 km).
    """
    lat0, lon0 = _check_origin(origin_lat_deg, origin_lon_deg)
    x = np.asarray(x_m, float)
    y = np.asarray(y_m, float)
    p0, l0 = np.deg2rad(lat0), np.deg2rad(lon0)
    sp, cp, sl, cl = np.sin(p0), np.cos(p0), np.sin(l0), np.cos(l0)
    n0 = WGS84_A_M / math.sqrt(1.0 - WGS84_E2 * sp * sp)
    # origin (height 0) plus north and east along the tangent plane, ECEF [m]
    X = n0 * cp * cl - sp * cl * x - sl * y
    Y = n0 * cp * sl - sp * sl * x + cl * y
    Z = n0 * (1.0 - WGS84_E2) * sp + cp * x
    p = np.hypot(X, Y)
    lat = np.arctan2(Z, p * (1.0 - WGS84_E2))
    for _ in range(8):  # contracts by ~e2 h / N per step: converged after 3 near the ground
        s = np.sin(lat)
        lat = np.arctan2(Z + WGS84_E2 * WGS84_A_M * s / np.sqrt(1.0 - WGS84_E2 * s * s), p)
    lon = np.rad2deg(np.arctan2(Y, X))
    lon = (lon + 180.0) % 360.0 - 180.0
    return lon, np.rad2deg(lat)


# -- GeoJSON -----------------------------------------------------------------------------------
def _num(v, digits=None):
    """A JSON number, or None (null) for NaN / infinity."""
    v = float(v)
    if not math.isfinite(v):
        return None
    return round(v, digits) if digits is not None else v


def _ring(region, field, origin, digits):
    """Closed, counter-clockwise [lon, lat] ring of a Region (RFC 7946 section 3.1.6)."""
    v = np.asarray(getattr(region, "vertices", region), float)
    if v.ndim != 2 or v.shape[1] != 2 or v.shape[0] < 3 or not np.all(np.isfinite(v)):
        raise InputError(field, v, "must be a Region or at least 3 finite [x, y] vertices")
    lon, lat = local_to_lonlat(v[:, 0], v[:, 1], *origin)
    if lon.max() - lon.min() > 180.0:
        raise InputError(field, v.tolist(), "crosses the antimeridian: split it in two")
    # shoelace area in the (lon, lat) plane: positive when counter-clockwise
    if np.dot(lon, np.roll(lat, -1)) - np.dot(lat, np.roll(lon, -1)) < 0:
        lon, lat = lon[::-1], lat[::-1]
    ring = [[round(float(a), digits), round(float(b), digits)] for a, b in zip(lon, lat)]
    return ring + [ring[0]]


def _feature(geometry, properties):
    return {"type": "Feature", "geometry": geometry, "properties": properties}


def _impact_features(result, origin, digits):
    for policy, n, cols in _rows(result):
        lon, lat = local_to_lonlat(cols["impact_x_m"], cols["impact_y_m"], *origin)
        for i in range(n):
            ok = np.isfinite(lon[i]) and np.isfinite(lat[i])
            geom = ({"type": "Point", "coordinates": [round(float(lon[i]), digits),
                                                      round(float(lat[i]), digits)]}
                    if ok else None)  # RFC 7946 3.2: an unlocated feature has null geometry
            props = {"kind": "impact", "policy": policy, "run": int(cols["run"][i]),
                     "status": int(cols["status"][i]), "status_name": cols["status_name"][i]}
            for name, var in CSV_COLUMNS[4:]:
                props[name] = _num(cols[name][i])
            yield _feature(geom, props)


def _named_regions(regions):
    if regions is None:
        return []
    if isinstance(regions, dict):
        return list(regions.items())
    return [(f"region_{k}", r) for k, r in enumerate(regions)]


def impacts_to_geojson(result, path, origin_lat_deg, origin_lon_deg, *, target_xy=None,
                       exclusions=(), regions=None, digits: int = 9):
    """Write a campaign's impacts as an RFC 7946 GeoJSON FeatureCollection (WGS84).

    Parameters
    ----------
    result : CampaignResult
        From :func:`airdrop.montecarlo.run_campaign`.
    path : str or path-like
        Output file (``.geojson``); written atomically.
    origin_lat_deg, origin_lon_deg : float
        Geodetic latitude in (-90, 90) and longitude in [-180, 180] [deg] of the local frame's
        origin (x = y = 0) on the ground.
    target_xy : (float, float), optional
        Target point, north and east [m]: adds a Point feature of ``kind`` ``"target"``.
    exclusions : sequence of Region
        Each adds a Polygon feature of ``kind`` ``"exclusion"``.
    regions : dict name -> Region or sequence of Region, optional
        Each adds a Polygon feature of ``kind`` ``"region"`` with its ``name``.
    digits : int
        Decimal places of the coordinates [deg]; 9 is 0.1 mm.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    InputError
        For an origin out of range (field ``origin_lat_deg`` / ``origin_lon_deg``), or a
        polygon that is not one or crosses the antimeridian; nothing is written then.

    Notes
    -----
    One Point feature per run and policy (``kind`` ``"impact"``), with properties ``policy``,
    ``run``, ``status``, ``status_name`` and the CSV columns of :func:`impacts_to_csv` (local
    frame [m], times [s]); a run that did not land has ``"geometry": null`` and NaN values
    are written as ``null``.  Coordinates are ``[longitude, latitude]`` (RFC 7946 section
    3.1.1) from :func:`local_to_lonlat`; polygons are closed rings wound counter-clockwise
    (section 3.1.6).  No ``crs`` member is written (section 4: WGS84 is implied).  The
    foreign member ``"airdrop"`` records the origin and the frame.
    """
    origin = _check_origin(origin_lat_deg, origin_lon_deg)
    features = list(_impact_features(result, origin, digits))
    if target_xy is not None:
        t = np.asarray(target_xy, float)
        if t.shape != (2,) or not np.all(np.isfinite(t)):
            raise InputError("target_xy", target_xy, "must be two finite numbers (north, east) [m]")
        lon, lat = local_to_lonlat(t[0], t[1], *origin)
        features.append(_feature({"type": "Point", "coordinates": [round(float(lon), digits),
                                                                   round(float(lat), digits)]},
                                 {"kind": "target", "x_m": float(t[0]), "y_m": float(t[1])}))
    for k, r in enumerate(exclusions):
        ring = _ring(r, f"exclusions[{k}]", origin, digits)
        features.append(_feature({"type": "Polygon", "coordinates": [ring]},
                                 {"kind": "exclusion", "index": k}))
    for name, r in _named_regions(regions):
        ring = _ring(r, f"regions[{name!r}]", origin, digits)
        features.append(_feature({"type": "Polygon", "coordinates": [ring]},
                                 {"kind": "region", "name": str(name)}))
    doc = {"type": "FeatureCollection",
           "airdrop": {"origin_lat_deg": origin[0], "origin_lon_deg": origin[1],
                       "frame": "local tangent plane at the origin: x north, y east [m]"},
           "features": features}
    return write_text(path, json.dumps(doc, allow_nan=False, separators=(",", ":")) + "\n")
