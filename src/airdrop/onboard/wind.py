"""The wind column the flight computer carries: wind as a function of altitude only.

Components ``(north, east, up)`` [m s-1] (frame: x north, y east, altitude up), linear between
levels and held constant beyond the first and last level.  The thesis's analytical drogue solver
makes the same assumption (winds that do not vary with x, y, Chapter 3).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def _column(name, values, n=None):
    a = np.array(values, dtype=float, copy=True).reshape(-1)
    if a.size == 0 or not np.all(np.isfinite(a)):
        raise ValueError(f"wind.{name}: must be a non-empty array of finite numbers")
    if n is not None and a.size != n:
        raise ValueError(f"wind.{name}: has {a.size} values, expected one per level ({n})")
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class WindColumn:
    """Wind profile ``(north, east, up)`` [m s-1] at strictly increasing ``altitude_m`` [m].

    ``up_ms`` defaults to zero.  A single level is a constant wind.
    """

    altitude_m: np.ndarray
    north_ms: np.ndarray
    east_ms: np.ndarray
    up_ms: np.ndarray | None = None

    def __post_init__(self):
        h = _column("altitude_m", self.altitude_m)
        if h.size > 1 and not np.all(np.diff(h) > 0):
            raise ValueError("wind.altitude_m: must be strictly increasing")
        object.__setattr__(self, "altitude_m", h)
        object.__setattr__(self, "north_ms", _column("north_ms", self.north_ms, h.size))
        object.__setattr__(self, "east_ms", _column("east_ms", self.east_ms, h.size))
        up = np.zeros(h.size) if self.up_ms is None else self.up_ms
        object.__setattr__(self, "up_ms", _column("up_ms", up, h.size))

    @classmethod
    def constant(cls, north_ms: float = 0.0, east_ms: float = 0.0, up_ms: float = 0.0):
        return cls([0.0], [north_ms], [east_ms], [up_ms])

    @classmethod
    def from_wind_field(cls, wind) -> "WindColumn":
        """From an object with ``altitude_m`` (nh,) and ``velocity_ms`` (1, 1, nh, 3), such as
        :class:`airdrop.ConstantWind` or :class:`airdrop.WindProfile` (duck-typed)."""
        v = np.asarray(wind.velocity_ms, float)
        if v.ndim != 4 or v.shape[:2] != (1, 1):
            raise ValueError("wind: a column needs a wind that varies with altitude only")
        return cls(np.asarray(wind.altitude_m, float), v[0, 0, :, 0], v[0, 0, :, 1],
                   v[0, 0, :, 2])

    def at(self, altitude_m):
        """``(north, east, up)`` [m s-1] at ``altitude_m`` (any shape), clamped at the ends."""
        h = np.asarray(altitude_m, float)
        if self.altitude_m.size == 1:
            return tuple(np.full(h.shape, float(c[0])) for c in
                         (self.north_ms, self.east_ms, self.up_ms))
        return tuple(np.interp(h, self.altitude_m, c) for c in
                     (self.north_ms, self.east_ms, self.up_ms))
