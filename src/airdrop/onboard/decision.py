"""What the optimizer tells the flight computer after each sensor update."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class Decision:
    """One update's decision.

    Attributes
    ----------
    transition_altitude_m : float
        z_t* [m above the datum], always within [z_min, z_max]; with terrain
        (:attr:`OnboardConfig.terrain`) never below ``min_height_agl_m`` above the ground under
        the package, which may raise it above z_max.
    deploy_altitude_m : float
        z_t* + z_inf: the altitude at or below which the main is deployed [m].
    deploy_now : bool
        Deploy the main now: the measured altitude is at or below ``deploy_altitude_m`` plus
        half the altitude the package falls before the next update (so the update nearest to
        ``deploy_altitude_m`` fires).  Once True it stays True (the optimizer latches it).
    status : str
        ``"ok"`` or ``"fallback: <why>"``.
    phi_d : ndarray or None
        phi_d(z) at ``candidates_m`` (arg-max/sampling input), when it was computed.
    candidates_m : ndarray or None
        Candidate transition altitudes [m], ascending.
    time_s : float
        Time of the update (NaN if the time given was not finite).
    """

    transition_altitude_m: float
    deploy_altitude_m: float
    deploy_now: bool
    status: str
    phi_d: np.ndarray | None = None
    candidates_m: np.ndarray | None = None
    time_s: float = math.nan

    @property
    def ok(self) -> bool:
        return self.status == "ok"
