"""The drop model's settings, in one frozen object: what every simulated drop shares.

A :class:`DropModel` holds the vehicle, the atmosphere, the RK4 time step, the rate at which a
transition policy is asked, and the inflation compensation of the onboard optimizer once it is
calibrated (:func:`airdrop.planner.calibrate_inflation`).  It is built once where the inputs
enter (a scenario, the keyword arguments of :func:`airdrop.simulate`) and passed whole through
the layers above :mod:`airdrop.core` (:func:`airdrop.simulate.fly`, the Monte Carlo campaigns,
the study), instead of four or six loose arguments each.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from .atmosphere import Atmosphere, ThesisAtmosphere
from .errors import InputError, positive
from .vehicle import Vehicle


@dataclass(frozen=True)
class DropModel:
    """The models and discretization a drop is flown with.

    Parameters
    ----------
    vehicle : Vehicle
        Package and canopies (Appendix B by default).
    atmosphere : Atmosphere
        :class:`~airdrop.atmosphere.ThesisAtmosphere` (Eq. 21) by default.
    time_step_s : float
        RK4 time step [s]; the thesis uses 0.1 s.
    sensor_rate_hz : float
        Rate at which a transition policy is queried [Hz]; its period must be a whole number of
        time steps.
    z_inf_m, inflation_time_s : float or None
        The inflation compensation (``z_inf`` [m], ``t_inf`` [s]) of the onboard optimizer,
        once calibrated (:func:`airdrop.planner.calibrate_inflation`); ``None`` before.
    """

    vehicle: Vehicle = field(default_factory=Vehicle)
    atmosphere: Atmosphere = field(default_factory=ThesisAtmosphere)
    time_step_s: float = 0.1
    sensor_rate_hz: float = 10.0
    z_inf_m: float | None = None
    inflation_time_s: float | None = None

    def __post_init__(self):
        if self.vehicle is None:
            object.__setattr__(self, "vehicle", Vehicle())
        if self.atmosphere is None:
            object.__setattr__(self, "atmosphere", ThesisAtmosphere())
        dt = positive("simulation.time_step_s", self.time_step_s)
        rate = positive("simulation.sensor_rate_hz", self.sensor_rate_hz)
        steps = (1.0 / rate) / dt
        if abs(steps - round(steps)) > 1e-9 or round(steps) < 1:
            raise InputError("simulation.sensor_rate_hz", self.sensor_rate_hz,
                             f"its period must be a whole number of time steps ({dt:g} s)")
        object.__setattr__(self, "time_step_s", dt)
        object.__setattr__(self, "sensor_rate_hz", rate)

    @property
    def steps_per_update(self) -> int:
        """Time steps between two queries of the transition policy."""
        return int(round((1.0 / self.sensor_rate_hz) / self.time_step_s))

    @property
    def update_interval_s(self) -> float:
        """Seconds between two queries of the transition policy."""
        return 1.0 / self.sensor_rate_hz

    def replace(self, **changes) -> "DropModel":
        """A copy with ``changes`` (e.g. the calibrated inflation compensation)."""
        return dataclasses.replace(self, **changes)
