"""Adapter: the onboard optimizer as a transition policy of :func:`airdrop.simulate`.

The simulator asks, at every sensor update, for the deployment altitudes of the drops still under
the drogue: ``transition_altitude(time_s, state, index)`` with ``state`` (M, 6) and ``index`` (M,)
the rows' drop numbers in the batch.  This adapter returns ``z_t* + z_inf`` per row, computed
for all rows at once, with one optimizer state per drop kept under its index.

Without ``index`` (an older simulator) the adapter tracks the drops itself: rows keep their
order, and a drop leaves the set exactly when the altitude it reported was at or below the
altitude returned for it (the simulator deploys it then).  When the count does not match (a drop
left for another reason) rows are matched to the previous rows by dead reckoning.  A call at an
earlier time than the last one starts a new descent.
"""

from __future__ import annotations

import numpy as np

from .config import OnboardConfig
from .engine import STATUS_TEXT, Engine, to_float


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
        self._prev = None
        self._next_id = 0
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
                ids = self._ids(t, s, index)
                _, dep, now, code, _ = self._engine.step(ids, t, s[:, :3], s[:, 3:])
                # the simulator deploys once the altitude is at or below what it is given: the
                # current altitude when the optimizer says "now" (it anticipates half an update)
                dep = np.where(now & np.isfinite(s[:, 2]), np.maximum(dep, s[:, 2]), dep)
                self._prev = (ids, s.copy(), dep.copy(), t)
                if np.isfinite(t):
                    self._last_time = t
                self.last_status = code
                return dep
        except Exception as exc:  # noqa: BLE001 - never stop the flight loop
            self.warnings.append(f"policy error: {type(exc).__name__}: {exc}")
            return np.full(n, c.default_altitude_m + c.z_inf_m)

    # -- which drop is each row --------------------------------------------------------------
    def _fresh(self, n):
        ids = self._next_id + np.arange(n, dtype=np.int64)
        self._next_id += n
        return ids

    def _ids(self, t, s, index):
        n = len(s)
        if index is not None:
            idx = np.asarray(index).reshape(-1)
            if idx.size == n and np.all(idx >= 0) and np.issubdtype(idx.dtype, np.integer):
                idx = idx.astype(np.int64)
                self._next_id = max(self._next_id, int(idx.max()) + 1 if n else 0)
                return idx
        if self._prev is None:
            return self._fresh(n)
        pids, ps, pdep, pt = self._prev
        gone = ps[:, 2] <= pdep
        expected = pids[~gone]
        if expected.size == n:
            return expected
        dt = t - pt if np.isfinite(t) and np.isfinite(pt) else 0.0
        guess = ps[:, :3] + ps[:, 3:] * dt
        tol = 1.0 + 10.0 * dt * dt
        out = np.empty(n, dtype=np.int64)
        i = 0
        for j in range(n):
            while i < len(pids) and not (np.linalg.norm(guess[i] - s[j, :3]) <= tol):
                i += 1
            if i == len(pids):
                self.warnings.append(f"t = {t:g} s: rows could not be matched to the previous "
                                     "drops; treating them as new drops")
                return self._fresh(n)
            out[j] = pids[i]
            i += 1
        return out
