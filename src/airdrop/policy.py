"""Transition policies: who decides the altitude at which the main canopy opens.

The simulator queries a policy at every sensor update (default 10 Hz) with the measured state of
all drops still under the drogue, and deploys the main for each drop whose altitude is at or below
the altitude the policy returned.

What a policy measures.  The state's altitude is above the **datum** (the scenario's reference
elevation, ``[atmosphere] ground_elevation_m`` above sea level; on flat ground at the datum it is
the height above the ground): what a GPS gives, less the datum's elevation.  Policies return
altitudes in the same reference.  :class:`FixedAltitude` is the thesis's baseline: a fixed
altitude above the datum, whatever the ground below.  :class:`FixedHeightAboveGround` deploys at
a fixed height above the ground under the package, from the measured position and a terrain
table (a radar altimeter, or GPS against the table).  Whatever the policy,
``simulate(..., min_deploy_height_m=...)`` enforces a floor above the local ground, and the
onboard optimizer has its own (:attr:`airdrop.onboard.OnboardConfig.min_height_agl_m`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from .core import terrain as _terrain
from .errors import InputError, in_range


@runtime_checkable
class TransitionPolicy(Protocol):
    """What the simulator asks at each sensor update.

    ``static`` policies return the same altitudes whatever the state; the simulator then asks
    once and runs the whole descent in one kernel call.
    """

    static: bool

    def transition_altitude(self, time_s: float, state: np.ndarray,
                            index: np.ndarray) -> np.ndarray:
        """Deployment altitudes [m] for drops with measured ``state`` (M, 6) at ``time_s``.

        ``state`` columns are ``x, y, h, vx, vy, vh`` (frame of :mod:`airdrop.frame`); ``index``
        (M,) gives each row's drop number in the batch (stable over the descent), so a policy
        can keep per-drop memory.
        """


@dataclass(frozen=True)
class FixedAltitude:
    """Deploy the main at a fixed altitude above the datum (the thesis's baseline, e.g. 625 m;
    above the ground on flat ground at the datum)."""

    altitude_m: float
    static = True

    def __post_init__(self):
        in_range("transition.altitude_m", self.altitude_m, 0.0, 1e5)

    def transition_altitude(self, time_s, state, index=None):
        return np.full(len(state), float(self.altitude_m))


@dataclass(frozen=True, eq=False)
class FixedHeightAboveGround:
    """Deploy the main at a fixed height above the ground under the package.

    Parameters
    ----------
    height_m : float
        Deployment height above the local ground [m].
    terrain : TerrainTable
        Ground heights above the datum (:mod:`airdrop.core.terrain`); where the package is off
        the table the ground is taken as the table's highest (deploying higher is the safe
        side).
    """

    height_m: float
    terrain: _terrain.TerrainTable
    static = False

    def __post_init__(self):
        in_range("transition.height_agl_m", self.height_m, 0.0, 1e5)
        if not isinstance(self.terrain, _terrain.TerrainTable):
            raise InputError("transition.terrain", type(self.terrain).__name__,
                             "must be an airdrop.core.terrain.TerrainTable")
        object.__setattr__(self, "_table", _terrain.kernel_tuple(self.terrain))

    def transition_altitude(self, time_s, state, index=None):
        s = np.asarray(state, float).reshape(-1, 6)
        g, _, _, inside = _terrain.heights(self._table, np.ascontiguousarray(s[:, 0]),
                                           np.ascontiguousarray(s[:, 1]))
        g = np.where(inside, g, self._table[5])
        return g + float(self.height_m)
