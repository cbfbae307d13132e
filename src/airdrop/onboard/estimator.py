"""Online wind estimation from the measured drogue velocity: a Kalman filter in altitude.

Under the drogue the package's horizontal velocity relaxes to the wind with the time constant
``tau(h)`` of :meth:`DrogueParams.time_constant_s` (4.5-5.5 s for Appendix B), so the measured
velocity is a lagged, noisy measurement of the wind at the altitudes flown.  The filter's wind
error model is the Monte Carlo truth's (:mod:`airdrop.montecarlo.wind_error`), for each drop:

    w(h) = (1 + a) w_f(h) + b J w_f(h) + e(h),     J (n, e) = (-e, n),

``w_f`` the forecast (:class:`WindColumn`); ``(1 + a, b) = s (cos theta, sin theta)`` is the
thesis's uniform magnitude scale ``s`` and direction offset ``theta`` (Eq. 22-25), exactly linear
in ``(a, b)``, prior ``a ~ N(0, sigma_scale^2)``, ``b ~ N(0, sigma_direction^2)``; ``e(h)``
(north, east) are independent Gaussian processes with the exponential kernel
``sigma^2 exp(-|h - h'| / L)``.  That kernel is Markov in altitude, so with the state

    x = (a, b, e_n(h), e_e(h), v_n, v_e)

the filter is exact for the prior: between two updates the package falls ``dh`` and
``e <- rho e + N(0, sigma^2 (1 - rho^2))``, ``rho = exp(-dh / L)``; the velocity follows the
first-order lag ``v <- phi v + (1 - phi) w(h)``, ``phi = exp(-dt / tau)``, with a small process
noise for what the lag model leaves out; the measurement is ``v + N(0, r^2)`` per component.
Below the altitudes flown the posterior extrapolates with the same kernel:
``E[e(h')] = rho(h - h') E[e(h)]`` and the variance grows back to ``sigma^2``
(:meth:`WindEstimator.error_at`).

Vectorized over drops (6 x 6 matrices per drop): one update costs a fixed few dozen numpy calls
whatever the descent so far.  Faults: a row with non-finite or implausible sensors, a time step
out of order or too long is not assimilated and restarts the drop's count of good updates; an
innovation beyond the chi-square gate is not assimilated, and ``reject_limit`` of them in a row
restart the count; :meth:`trusted` asks for ``min_updates`` good updates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .physics import DrogueParams
from .wind import WindColumn


def _pos(name, v, allow_zero=True, hi=math.inf):
    x = float(v)
    if not math.isfinite(x) or x < 0 or (x == 0 and not allow_zero) or x > hi:
        raise ValueError(f"estimator.{name} = {v!r}: must be finite, "
                         f"{'>= 0' if allow_zero else '> 0'} and <= {hi:g}")
    return x


@dataclass(frozen=True)
class EstimatorConfig:
    """Prior and sensor model of :class:`WindEstimator`.

    Parameters
    ----------
    sigma_scale : float
        Prior standard deviation of ``a`` (wind magnitude scale - 1) [-]; Appendix B: 0.05.
    sigma_direction_rad : float
        Prior standard deviation of ``b`` (~ direction offset) [rad]; Appendix B: 0.0873.
    sigma_ms : float
        Standard deviation of each component of the correlated error ``e(h)`` [m s-1].
    length_m : float
        Correlation length ``L`` of its exponential kernel [m].
    velocity_noise_ms : float
        Measurement noise of each horizontal velocity component [m s-1].
    model_noise_ms : float
        Process noise of the lag model [m s-1 per sqrt(s)].
    gate : float
        Chi-square (2 degrees of freedom) threshold of the innovation; beyond it the measurement
        is rejected as a fault (18.4: 1e-4 false alarms).
    min_updates : int
        Consecutive good updates before :meth:`WindEstimator.trusted` (30: 3 s at 10 Hz).
    max_gap_s : float
        Longest time between updates that is still propagated [s]; longer restarts the count.
    reject_limit : int
        Gated-out measurements in a row that restart the count (a lone one does not).
    """

    sigma_scale: float = 0.05
    sigma_direction_rad: float = 0.0873
    sigma_ms: float = 1.0
    length_m: float = 1000.0
    velocity_noise_ms: float = 0.1
    model_noise_ms: float = 0.003
    gate: float = 18.4
    min_updates: int = 30
    max_gap_s: float = 2.0
    reject_limit: int = 3

    def __post_init__(self):
        s = object.__setattr__
        for name in ("sigma_scale", "sigma_direction_rad", "sigma_ms"):
            s(self, name, _pos(name, getattr(self, name), hi=100.0))
        s(self, "length_m", _pos("length_m", self.length_m, False, 1e7))
        s(self, "velocity_noise_ms", _pos("velocity_noise_ms", self.velocity_noise_ms, False,
                                           100.0))
        s(self, "model_noise_ms", _pos("model_noise_ms", self.model_noise_ms, False, 100.0))
        s(self, "gate", _pos("gate", self.gate, False))
        s(self, "max_gap_s", _pos("max_gap_s", self.max_gap_s, False, 3600.0))
        if int(self.min_updates) < 1:
            raise ValueError(f"estimator.min_updates = {self.min_updates!r}: must be >= 1")
        s(self, "min_updates", int(self.min_updates))
        if int(self.reject_limit) < 1:
            raise ValueError(f"estimator.reject_limit = {self.reject_limit!r}: must be >= 1")
        s(self, "reject_limit", int(self.reject_limit))


class WindEstimator:
    """The filter for many drops at once, keyed by integer drop id.

    Parameters
    ----------
    config : EstimatorConfig
    wind : WindColumn
        The forecast ``w_f(h)``.
    drogue : DrogueParams
        For the velocity time constant ``tau(h)``.
    ground_elevation_m : float
    """

    def __init__(self, config: EstimatorConfig, wind: WindColumn,
                 drogue: DrogueParams | None = None, ground_elevation_m: float = 0.0,
                 max_altitude_m: float = 12000.0, max_speed_ms: float = 200.0):
        self.config, self.wind = config, wind
        self.drogue = drogue or DrogueParams()
        self.ground = float(ground_elevation_m)
        self.max_altitude, self.max_speed = float(max_altitude_m), float(max_speed_ms)
        c = config
        self._p0 = np.diag([c.sigma_scale ** 2, c.sigma_direction_rad ** 2, c.sigma_ms ** 2,
                            c.sigma_ms ** 2, c.velocity_noise_ms ** 2,
                            c.velocity_noise_ms ** 2])
        self.reset()

    def reset(self):
        self.mean = np.zeros((0, 6))
        self.cov = np.zeros((0, 6, 6))
        self.t = np.zeros(0)
        self.h = np.zeros(0)
        self.good = np.zeros(0, dtype=np.int64)
        self.samples = np.zeros(0, dtype=np.int64)
        self.faults = np.zeros(0, dtype=np.int64)
        self.rejects = np.zeros(0, dtype=np.int64)

    def _ensure(self, n):
        k = self.t.size
        if n <= k:
            return
        m = max(n, 2 * k)
        self.mean = np.concatenate([self.mean, np.zeros((m - k, 6))])
        self.cov = np.concatenate([self.cov, np.zeros((m - k, 6, 6))])
        self.t = np.concatenate([self.t, np.full(m - k, np.nan)])
        self.h = np.concatenate([self.h, np.full(m - k, np.nan)])
        for name in ("good", "samples", "faults", "rejects"):
            setattr(self, name, np.concatenate([getattr(self, name),
                                                np.zeros(m - k, dtype=np.int64)]))

    def _forecast(self, h):
        n, e, _ = self.wind.at(h)
        return n, e

    # -- the update ------------------------------------------------------------------------------
    def update(self, ids, time_s, altitude_m, velocity_ne) -> np.ndarray:
        """Assimilate one measurement per row; returns a bool per row: assimilated.

        Parameters
        ----------
        ids : (M,) int
        time_s : float
        altitude_m : (M,) measured altitude above ground [m]
        velocity_ne : (M, 2) measured horizontal velocity (north, east) [m s-1]
        """
        c = self.config
        ids = np.asarray(ids, dtype=np.int64).reshape(-1)
        m = ids.size
        if m == 0:
            return np.zeros(0, dtype=bool)
        self._ensure(int(ids.max()) + 1)
        with np.errstate(all="ignore"):
            t = float(time_s)
            h = np.asarray(altitude_m, float).reshape(m)
            v = np.asarray(velocity_ne, float).reshape(m, 2)
            sane = (np.isfinite(h) & np.all(np.isfinite(v), axis=1) & math.isfinite(t)
                    & (h > -100.0) & (h < self.max_altitude)
                    & (np.hypot(v[:, 0], v[:, 1]) < self.max_speed))
            new = self.samples[ids] == 0
            dt = t - self.t[ids]
            dh = np.abs(self.h[ids] - h)
            step = sane & ~new & (dt > 0) & (dt <= c.max_gap_s)
            restart = sane & (new | ~((dt > 0) & (dt <= c.max_gap_s)))
            ok = np.zeros(m, dtype=bool)
            self.good[ids[~sane]] = 0
            # a fresh (or restarted) drop: prior for a, b, e kept (restart keeps the posterior of
            # a, b and e and re-seeds the velocity at the measurement)
            if restart.any():
                r = ids[restart]
                fresh = new[restart]
                mu = self.mean[r]
                P = self.cov[r]
                mu[fresh] = 0.0
                P[fresh] = self._p0
                mu[:, 4:] = v[restart]
                P[:, 4:, :] = 0.0
                P[:, :, 4:] = 0.0
                P[:, 4, 4] = P[:, 5, 5] = c.velocity_noise_ms ** 2
                self.mean[r], self.cov[r] = mu, P
                self.t[r], self.h[r] = t, h[restart]
                self.samples[r] += 1
                self.good[r] = np.where(fresh, 1, 0)
                ok[restart] = True
            if step.any():
                ok[step] = self._step(ids[step], t, dt[step], dh[step], h[step], v[step])
            self.faults[ids[~ok]] += 1
        return ok

    def _step(self, r, t, dt, dh, h, v):
        c = self.config
        hm = 0.5 * (self.h[r] + h)
        tau = np.maximum(np.asarray(self.drogue.time_constant_s(hm, self.ground), float), 1e-3)
        phi = np.exp(-dt / tau)
        rho = np.exp(-dh / c.length_m)
        wn, we = self._forecast(hm)
        k = 1.0 - phi
        n = r.size
        F = np.zeros((n, 6, 6))
        F[:, 0, 0] = F[:, 1, 1] = 1.0
        F[:, 2, 2] = F[:, 3, 3] = rho
        F[:, 4, 0], F[:, 4, 1], F[:, 4, 2], F[:, 4, 4] = k * wn, -k * we, k, phi
        F[:, 5, 0], F[:, 5, 1], F[:, 5, 3], F[:, 5, 5] = k * we, k * wn, k, phi
        u = np.zeros((n, 6))
        u[:, 4], u[:, 5] = k * wn, k * we
        Q = np.zeros((n, 6, 6))
        Q[:, 2, 2] = Q[:, 3, 3] = c.sigma_ms ** 2 * (1.0 - rho * rho)
        Q[:, 4, 4] = Q[:, 5, 5] = c.model_noise_ms ** 2 * dt
        mu = np.einsum("nij,nj->ni", F, self.mean[r]) + u
        P = F @ self.cov[r] @ np.transpose(F, (0, 2, 1)) + Q
        S = P[:, 4:, 4:] + np.eye(2) * c.velocity_noise_ms ** 2
        nu = v - mu[:, 4:]
        det = S[:, 0, 0] * S[:, 1, 1] - S[:, 0, 1] * S[:, 1, 0]
        Si = np.empty_like(S)
        Si[:, 0, 0], Si[:, 1, 1] = S[:, 1, 1] / det, S[:, 0, 0] / det
        Si[:, 0, 1], Si[:, 1, 0] = -S[:, 0, 1] / det, -S[:, 1, 0] / det
        d2 = np.einsum("ni,nij,nj->n", nu, Si, nu)
        accept = np.isfinite(d2) & (d2 <= c.gate)
        K = P[:, :, 4:] @ Si                                      # (n, 6, 2)
        mu_u = mu + np.einsum("nij,nj->ni", K, nu)
        P_u = P - K @ P[:, 4:, :]
        P_u = 0.5 * (P_u + np.transpose(P_u, (0, 2, 1)))
        # a rejected measurement still moves the drop on (prediction only)
        self.mean[r] = np.where(accept[:, None], mu_u, mu)
        self.cov[r] = np.where(accept[:, None, None], P_u, P)
        self.t[r], self.h[r] = t, h
        self.samples[r] += 1
        # a lone gated-out measurement (1e-4 false alarms) keeps the trust count;
        # ``reject_limit`` of them in a row restart it
        self.rejects[r] = np.where(accept, 0, self.rejects[r] + 1)
        self.good[r] = np.where(accept, self.good[r] + 1,
                                np.where(self.rejects[r] >= c.reject_limit, 0, self.good[r]))
        return accept

    # -- what it knows ---------------------------------------------------------------------------
    def trusted(self, ids) -> np.ndarray:
        """Rows whose last ``min_updates`` updates were all assimilated."""
        ids = np.asarray(ids, dtype=np.int64).reshape(-1)
        if ids.size == 0:
            return np.zeros(0, dtype=bool)
        self._ensure(int(ids.max()) + 1)
        return self.good[ids] >= self.config.min_updates

    def posterior(self, ids):
        """Mean (M, 4) and covariance (M, 4, 4) of ``(a, b, e_n, e_e)`` at each drop's last
        altitude, and that altitude (M,)."""
        ids = np.asarray(ids, dtype=np.int64).reshape(-1)
        return self.mean[ids, :4].copy(), self.cov[ids, :4, :4].copy(), self.h[ids].copy()

    def error_at(self, ids, altitude_m):
        """Posterior mean (M, Q, 2) and standard deviation (M, Q, 2) of the wind error
        ``w(h') - w_f(h')`` (north, east) [m s-1] at altitudes ``h'`` (Q,) at or below each
        drop's last altitude (above it: the value at that altitude's side of the kernel, the
        filter only carries the error at the current altitude)."""
        mu, P, h = self.posterior(ids)
        hq = np.asarray(altitude_m, float).reshape(-1)
        wn, we = self._forecast(hq)
        rho = np.exp(-np.abs(h[:, None] - hq[None, :]) / self.config.length_m)   # (M, Q)
        # coefficients of (a, b, e_n, e_e) for each component: (M, Q, 2, 4)
        C = np.zeros((mu.shape[0], hq.size, 2, 4))
        C[:, :, 0, 0], C[:, :, 0, 1], C[:, :, 0, 2] = wn, -we, rho
        C[:, :, 1, 0], C[:, :, 1, 1], C[:, :, 1, 3] = we, wn, rho
        mean = np.einsum("mqcj,mj->mqc", C, mu)
        var = np.einsum("mqcj,mjk,mqck->mqc", C, P, C)
        var = var + (self.config.sigma_ms ** 2 * (1.0 - rho ** 2))[:, :, None]
        return mean, np.sqrt(np.maximum(var, 0.0))
