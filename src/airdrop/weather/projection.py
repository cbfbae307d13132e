"""Map coordinates: latitude/longitude to the local frame, and grid-relative winds to earth.

The local frame is :mod:`airdrop.frame`'s (x north, y east [m]) on an azimuthal equidistant
projection (WGS84) centred on a chosen origin: distances and azimuths from the origin are exact,
and over the few tens of kilometres of a drop the axes stay aligned with north and east to
better than 0.01 deg.

Model winds on a projected grid (WRF, WPS) are *grid-relative*: ``u`` along the grid's x axis,
``v`` along its y axis.  Where the projection's grid north differs from true north (Lambert
conformal, polar stereographic) they are rotated to earth-relative components by the angle

    alpha = cone * (lon - stand_lon)   (sign flipped in the southern hemisphere)

with ``cone = sin(|truelat1|)`` (tangent Lambert), the secant-cone formula for two true
latitudes, 1 for polar stereographic and 0 for Mercator (no rotation needed)::

    u_earth = u cos(alpha) + v sin(alpha)
    v_earth = v cos(alpha) - u sin(alpha)

WRF's own ``COSALPHA``/``SINALPHA`` fields use ``sinalpha = -sin(alpha)``; they are used only for
projections without a formula (rotated latitude-longitude, ``MAP_PROJ = 6``), because WPS stores
them in single precision (in the bundled met_em file ``SINALPHA`` is quantized to 0 or 0.011
where the formula gives 0.0052-0.0055).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError

MERCATOR, LAMBERT, POLAR, LATLON = 3, 1, 2, 6


def to_local(lat_deg, lon_deg, origin) -> tuple[np.ndarray, np.ndarray]:
    """Latitude/longitude [deg] to local ``(x north, y east)`` [m] around ``origin``.

    Parameters
    ----------
    lat_deg, lon_deg : array_like
        WGS84 coordinates [deg].
    origin : (float, float)
        ``(latitude, longitude)`` of the frame origin [deg].
    """
    from pyproj import CRS, Transformer

    lat0, lon0 = _origin(origin)
    crs = CRS.from_proj4(f"+proj=aeqd +lat_0={lat0} +lon_0={lon0} +datum=WGS84 +units=m")
    tr = Transformer.from_crs("EPSG:4326", crs, always_xy=True)
    east, north = tr.transform(np.asarray(lon_deg, float), np.asarray(lat_deg, float))
    return np.asarray(north), np.asarray(east)


def _origin(origin) -> tuple[float, float]:
    try:
        lat0, lon0 = (float(v) for v in origin)
    except (TypeError, ValueError):
        raise InputError("origin", origin, "must be [latitude, longitude] in degrees") from None
    if not (-90 <= lat0 <= 90 and -180 <= lon0 <= 360):
        raise InputError("origin", list(origin), "latitude must be in [-90, 90] and longitude "
                         "in [-180, 360] degrees")
    return lat0, lon0


def cone_factor(map_proj: int, truelat1: float, truelat2: float) -> float:
    """Cone factor of a WRF projection (``MAP_PROJ`` 1, 2, 3; 0 for no rotation)."""
    if map_proj == MERCATOR:
        return 0.0
    if map_proj == POLAR:
        return 1.0
    if map_proj == LAMBERT:
        t1, t2 = np.radians(abs(truelat1)), np.radians(abs(truelat2))
        if abs(truelat1 - truelat2) > 0.1:
            return float((np.log10(np.cos(t1)) - np.log10(np.cos(t2)))
                         / (np.log10(np.tan(np.pi / 4 - t1 / 2))
                            - np.log10(np.tan(np.pi / 4 - t2 / 2))))
        return float(np.sin(t1))
    raise InputError("MAP_PROJ", int(map_proj), "has no rotation formula (1 Lambert, 2 polar "
                     "stereographic, 3 Mercator); the file must hold COSALPHA and SINALPHA")


def rotation_angle(lon_deg, map_proj: int, truelat1: float, truelat2: float,
                   stand_lon: float) -> np.ndarray:
    """Angle ``alpha`` [rad] from grid-relative to earth-relative winds (module docstring)."""
    cone = cone_factor(map_proj, truelat1, truelat2)
    d = (np.asarray(lon_deg, float) - stand_lon + 180.0) % 360.0 - 180.0
    sign = -1.0 if truelat1 < 0 else 1.0
    return sign * np.radians(d) * cone


def earth_relative(u_grid, v_grid, alpha_rad) -> tuple[np.ndarray, np.ndarray]:
    """Rotate grid-relative ``(u, v)`` by ``alpha`` to earth-relative ``(u_east, v_north)``."""
    c, s = np.cos(alpha_rad), np.sin(alpha_rad)
    return u_grid * c + v_grid * s, v_grid * c - u_grid * s


def earth_relative_cos_sin(u_grid, v_grid, cosalpha, sinalpha):
    """The same rotation with WRF's ``COSALPHA``/``SINALPHA`` fields."""
    return u_grid * cosalpha - v_grid * sinalpha, v_grid * cosalpha + u_grid * sinalpha


def grid_angle(lat_deg, lon_deg) -> np.ndarray:
    """Rotation angle ``alpha`` [rad] of a structured grid, measured on its own coordinates.

    The grid's rows (``west_east``, the last axis) point along the local direction of the
    chord between the points about 2 km either side (one-sided at the edges); ``alpha`` is the
    angle from that direction clockwise to east, the convention of :func:`earth_relative`
    (positive where grid north lies east of true north).  It needs no projection formula, so it serves grids that
    have none here (rotated latitude-longitude, ``MAP_PROJ = 6``, without ``COSALPHA``); on a
    Lambert grid it agrees with :func:`rotation_angle` (tested).

    Parameters
    ----------
    lat_deg, lon_deg : ndarray, shape (nj, ni)
        Grid point coordinates [deg], ``ni >= 2``.
    """
    lat = np.asarray(lat_deg, float)
    lon = np.asarray(lon_deg, float)
    if lat.ndim != 2 or lat.shape[1] < 2:
        raise InputError("XLAT/XLONG shape", list(lat.shape), "must be 2-D with >= 2 columns "
                         "to measure the grid's rotation")
    lam, phi = np.unwrap(np.radians(lon), axis=1), np.radians(lat)
    ni = lat.shape[1]
    step = np.hypot(np.diff(lam, axis=1) * np.cos(phi[:, 1:]), np.diff(phi, axis=1))
    dx = float(np.median(step)) * 6.371e6
    # chords over ~2 km either side: single-precision coordinates (0.4-0.7 m steps) then blur
    # the angle by < 2e-4 rad, and the chord's tilt from the tangent stays below ~1e-4 rad
    k = int(np.clip(round(_GRID_ANGLE_BASE_M / max(dx, 1e-3)), 1, max(1, (ni - 1) // 2)))
    i = np.arange(ni)
    lo, hi = np.clip(i - k, 0, ni - 1), np.clip(i + k, 0, ni - 1)
    east = (lam[:, hi] - lam[:, lo]) * np.cos(0.5 * (phi[:, hi] + phi[:, lo]))
    north = phi[:, hi] - phi[:, lo]
    return -np.arctan2(north, east)


_GRID_ANGLE_BASE_M = 2000.0  # m, half-length of the chords grid_angle measures on
