"""The onboard transition-altitude optimizer for one package (thesis Chapter 3, Eq. 35-36)."""

from __future__ import annotations

import numpy as np

from .config import OnboardConfig
from .decision import Decision
from .engine import Engine, to_float
from .status import STATUS_TEXT, Status


def _vector3(value):
    try:
        v = np.asarray(value, dtype=float).reshape(3)
    except Exception:  # noqa: BLE001 - anything that is not three numbers is invalid data
        v = np.full(3, np.nan)
    return v


class OnboardOptimizer:
    """Recompute z_t* at every sensor update from the measured state.

    Parameters
    ----------
    config : OnboardConfig

    Examples
    --------
    >>> opt = OnboardOptimizer(config)                                   # doctest: +SKIP
    >>> d = opt.update(12.3, (0.0, 250.0, 1500.0), (0.0, 7.0, -43.0))    # doctest: +SKIP
    >>> d.transition_altitude_m, d.deploy_now                            # doctest: +SKIP
    """

    def __init__(self, config: OnboardConfig):
        self.config = config
        self._engine = Engine(config)
        self._ids = np.zeros(1, dtype=np.int64)
        self.last_decision: Decision | None = None

    def reset(self):
        """Forget the held decision and the deployment latch (a new descent)."""
        self._engine.reset()
        self.last_decision = None

    @property
    def last_error(self):
        """Text of the last internal error caught by :meth:`update` (None if none)."""
        return self._engine.last_error

    def update(self, time_s, position_xyz, velocity_xyz) -> Decision:
        """One sensor update: measured time [s], position ``(x, y, h)`` [m] and velocity
        ``(vx, vy, vh)`` [m s-1] (x north, y east, h altitude up).  Never raises."""
        c = self.config
        t = to_float(time_s)
        try:
            pos, vel = _vector3(position_xyz), _vector3(velocity_xyz)
            if self.last_decision is not None and self.last_decision.deploy_now:
                return self.last_decision
            z, dep, now, code, info = self._engine.step(self._ids, t, pos[None], vel[None],
                                                        detail=True)
            d = Decision(float(z[0]), float(dep[0]), bool(now[0]), STATUS_TEXT[int(code[0])],
                         None if info is None else info[1], None if info is None else info[0],
                         t)
        except Exception as exc:  # noqa: BLE001 - last resort; Engine.step already guards
            self._engine.last_error = f"{type(exc).__name__}: {exc}"
            zt = c.fallback_altitude_m()
            if self.last_decision is not None:
                zt = self.last_decision.transition_altitude_m
            d = Decision(zt, zt + c.z_inf_m, False, STATUS_TEXT[
                Status.INTERNAL_ERROR_DEFAULT if self.last_decision is None
                else Status.INTERNAL_ERROR_HELD], None, None, t)
        self.last_decision = d
        return d
