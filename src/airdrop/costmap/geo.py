"""Map coordinates to the package's local frame (x north, y east [m], :mod:`airdrop.frame`).

The frame is the tangent plane of the WGS84 ellipsoid at an origin ``(latitude, longitude)``,
the same plane :func:`airdrop.montecarlo.export.local_to_lonlat` maps back to longitude and
latitude, so cost maps, wind grids, simulations and exported impacts line up.  A ground point
(height 0 on the ellipsoid) is converted with pyproj's ``cart`` + ``topocentric`` pipeline and
its east/north components are kept; the point lies ``d^2 / 2R`` below the plane (8 cm at 1 km),
which shifts it horizontally by about ``d^3 / 2R^2`` (1.5 mm at 5 km): negligible at drop-zone
scale.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..errors import InputError


@lru_cache(maxsize=32)
def _topocentric(lat0: float, lon0: float):
    import pyproj

    return pyproj.Transformer.from_pipeline(
        "+proj=pipeline +step +proj=unitconvert +xy_in=deg +xy_out=rad "
        "+step +proj=cart +ellps=WGS84 "
        f"+step +proj=topocentric +ellps=WGS84 +lat_0={lat0!r} +lon_0={lon0!r}")


@lru_cache(maxsize=32)
def _to_lonlat(crs: str):
    import pyproj

    return pyproj.Transformer.from_crs(pyproj.CRS.from_user_input(crs), "EPSG:4326",
                                       always_xy=True)


class LocalFrame:
    """The tangent-plane frame at ``origin = (latitude, longitude)`` [deg].

    Examples
    --------
    >>> f = LocalFrame((60.53, 26.95))
    >>> x, y = f.to_local([26.95], [60.54])   # 0.01 deg north: about 1.1 km
    >>> round(float(x[0])), round(float(y[0]))
    (1114, 0)
    """

    def __init__(self, origin):
        lat0, lon0 = float(origin[0]), float(origin[1])
        if not (-90 < lat0 < 90 and -180 <= lon0 <= 180):
            raise InputError("costmap.origin", [lat0, lon0],
                             "must be [latitude in (-90, 90), longitude in [-180, 180]] deg")
        self.origin = (lat0, lon0)
        self._t = _topocentric(lat0, lon0)

    def to_local(self, lon_deg, lat_deg):
        """Longitude, latitude [deg] -> ``(x_north_m, y_east_m)`` arrays."""
        lon = np.asarray(lon_deg, float)
        lat = np.asarray(lat_deg, float)
        e, n, _ = self._t.transform(lon, lat, np.zeros_like(lon))
        return np.asarray(n, float), np.asarray(e, float)

    def to_lonlat(self, x_m, y_m):
        """``(x_north_m, y_east_m)`` -> longitude, latitude [deg] (inverse of
        :meth:`to_local` for ground points)."""
        x = np.asarray(x_m, float)
        y = np.asarray(y_m, float)
        # the ground point straight below/above the plane point along the origin's up axis:
        # Newton on the height above the ellipsoid (dh/dup = 1 to within (d/R)^2)
        up = np.zeros_like(x)
        for _ in range(4):
            lon, lat, h = self._t.transform(y, x, up, direction="INVERSE")
            up = up - np.asarray(h, float)
        lon, lat, _ = self._t.transform(y, x, up, direction="INVERSE")
        return np.asarray(lon, float), np.asarray(lat, float)

    def from_crs(self, points, crs: str, field: str = "costmap"):
        """Points ``[[a, b], ...]`` in ``crs`` ('lonlat', 'local' or a pyproj CRS) ->
        ``(n, 2)`` array of ``[x_north_m, y_east_m]``."""
        p = np.asarray(points, float).reshape(-1, 2)
        if crs == "local":
            return p.copy()
        if crs == "lonlat":
            lon, lat = p[:, 0], p[:, 1]
        else:
            lon, lat = _to_lonlat(crs).transform(p[:, 0], p[:, 1])
            if not np.all(np.isfinite(lon)):
                raise InputError(field, points, f"must be valid coordinates of {crs}")
        x, y = self.to_local(lon, lat)
        return np.column_stack([x, y])


def lonlat_from_crs(points, crs: str) -> np.ndarray:
    """Points in a pyproj CRS (x, y order) -> ``(n, 2)`` ``[lon, lat]`` [deg]."""
    p = np.asarray(points, float).reshape(-1, 2)
    if crs == "lonlat":
        return p.copy()
    lon, lat = _to_lonlat(crs).transform(p[:, 0], p[:, 1])
    return np.column_stack([lon, lat])
