"""Transition policies: who decides the altitude at which the main canopy opens.

The simulator queries a policy at every sensor update (default 10 Hz) with the measured state of
all drops still under the drogue, and deploys the main for each drop whose altitude is at or below
the altitude the policy returned.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from .errors import in_range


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
    """Deploy the main at a fixed altitude above ground (the thesis's baseline, e.g. 625 m)."""

    altitude_m: float
    static = True

    def __post_init__(self):
        in_range("transition.altitude_m", self.altitude_m, 0.0, 1e5)

    def transition_altitude(self, time_s, state, index=None):
        return np.full(len(state), float(self.altitude_m))
