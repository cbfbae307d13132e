"""The one frame every position, velocity and wind in airdrop is expressed in.

Local tangent plane, right-handed, SI units:

* ``x`` points **north** [m],
* ``y`` points **east** [m],
* ``h`` (``altitude``) is the altitude **above the datum**, positive **up** [m]: the scenario's
  reference elevation (``[atmosphere] ground_elevation_m`` above mean sea level).  On flat
  ground at the datum it is the height above ground level; over terrain the ground's own height
  above the datum is a terrain table (:mod:`airdrop.core.terrain`), and outputs name the
  reference of every altitude (``altitude_reference``: the datum, mean sea level, or the ground
  below the package).

Velocities follow the same axes: ``vx`` north, ``vy`` east, ``vh`` up (negative while descending).
Winds are the velocity of the air, ``(w_north, w_east, w_up)``, and a wind *direction* in the
thesis's sense, Eq. (19), is ``atan2(w_east, w_north)``, the azimuth the air moves *towards*,
clockwise from north.

The thesis works in North-East-Down (``z = -h``, ``z_dot = -vh``); :func:`ned_to_local` and
:func:`local_to_ned` are the only conversions.  Meteorological data use ``u`` (eastward) and ``v``
(northward) components and report the direction the wind blows *from*; :func:`from_meteo_uv` and
:func:`from_speed_direction` convert those.
"""

import numpy as np


def ned_to_local(north, east, down):
    """Convert NED coordinates (thesis Eq. 1) to ``(x, y, h)``: ``h = -down``."""
    return np.asarray(north, float), np.asarray(east, float), -np.asarray(down, float)


def local_to_ned(x, y, h):
    """Convert ``(x, y, h)`` to NED ``(north, east, down)``: ``down = -h``."""
    return np.asarray(x, float), np.asarray(y, float), -np.asarray(h, float)


def from_meteo_uv(u_east, v_north):
    """Meteorological ``(u, v)`` [m s-1] to local ``(w_north, w_east)``."""
    return np.asarray(v_north, float), np.asarray(u_east, float)


def from_speed_direction(speed, direction_from_deg):
    """Wind speed [m s-1] and meteorological direction (blowing *from*, degrees clockwise from
    north) to local ``(w_north, w_east)``."""
    towards = np.deg2rad(np.asarray(direction_from_deg, float) + 180.0)
    speed = np.asarray(speed, float)
    return speed * np.cos(towards), speed * np.sin(towards)


def wind_direction(w_north, w_east):
    """Thesis wind azimuth ``atan2(w_east, w_north)`` [rad], Eq. (19) (direction blown towards)."""
    return np.arctan2(w_east, w_north)


def parse_origin(text, field: str = "--origin"):
    """``(latitude, longitude)`` [deg] from ``"LAT,LON"`` (a command-line frame origin), or
    None for None; :class:`~airdrop.errors.InputError` naming ``field`` otherwise."""
    from .errors import InputError

    if text is None:
        return None
    try:
        lat, lon = (float(v) for v in text.split(","))
    except ValueError:
        raise InputError(field, text, "must be LAT,LON in degrees, e.g. 39.70,-107.29") \
            from None
    return lat, lon
