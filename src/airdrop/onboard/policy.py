"""Adapter: the onboard optimizer as a transition policy of :func:`airdrop.simulate`.

The simulator asks, at every sensor update, for the deployment altitudes of the drops still under
the drogue: ``transition_altitude(time_s, state, index)`` with ``state`` (M, 6) and ``index`` (M,)
the rows' drop numbers in the batch.  This adapter returns ``z_t* + z_inf`` per row, computed
for all rows at once, with one optimizer state per drop kept under its index.  Without
``index`` the rows are drops ``0 .. M-1`` (one package: its one row is drop 0).  A call at an
earlier time than the last one starts a new descent.
"""

from __future__ import annotations

import numpy as np

from .config import OnboardConfig
from .engine import Engine, to_float
from .status import STATUS_TEXT


def drop_ids(index, n: int) -> np.ndarray:
    """The drop number of each of ``n`` rows: ``index`` (non-negative integers, one per row),
    or ``0 .. n-1`` when it is None.  Anything else raises ValueError (the policies catch it
    and fall back)."""
    if index is None:
        return np.arange(n, dtype=np.int64)
    idx = np.asarray(index).reshape(-1)
    if idx.size != n or not np.issubdtype(idx.dtype, np.integer) or np.any(idx < 0):
        raise ValueError(f"index: must be {n} non-negative integers (the rows' drop numbers)")
    return idx.astype(np.int64)


class OnboardPolicy:
    """The onboard optimizer for a batch of simulated drops (``static = False``)."""

    static = False

    def __init__(self, config: OnboardConfig):
        self.config = config
        self._engine = Engine(config)
        self.warnings: list[str] = []
        self.reset()

    def reset(self):
        self._engine.reset()
        self._last_time = None
        self.last_status = np.zeros(0, dtype=np.int64)

    @property
    def transition_altitudes_m(self) -> np.ndarray:
        """Latest z_t* per drop id (NaN for ids never seen)."""
        return self._engine.last_z.copy()

    @property
    def status_counts(self) -> dict:
        """Status text -> number of rows with it, at the last call."""
        codes, counts = np.unique(self.last_status, return_counts=True)
        return {STATUS_TEXT[int(k)]: int(v) for k, v in zip(codes, counts)}

    def transition_altitude(self, time_s, state, index=None):
        """Deployment altitudes ``z_t* + z_inf`` [m], one per row of ``state`` (M, 6)."""
        c = self.config
        try:
            n = len(state)
        except TypeError:
            n = 1
        try:
            with np.errstate(all="ignore"):
                s = np.asarray(state, dtype=float).reshape(n, 6)
                t = to_float(time_s)
                if self._last_time is not None and np.isfinite(t) and t < self._last_time - 1e-9:
                    self.reset()
                ids = drop_ids(index, n)
                _, dep, now, code, _ = self._engine.step(ids, t, s[:, :3], s[:, 3:])
                # the simulator deploys once the altitude is at or below what it is given: the
                # current altitude when the optimizer says "now" (it anticipates half an update)
                dep = np.where(now & np.isfinite(s[:, 2]), np.maximum(dep, s[:, 2]), dep)
                if np.isfinite(t):
                    self._last_time = t
                self.last_status = code
                return dep
        except Exception as exc:  # noqa: BLE001 - never stop the flight loop
            self.warnings.append(f"policy error: {type(exc).__name__}: {exc}")
            return np.full(n, c.fallback_altitude_m() + c.z_inf_m)
