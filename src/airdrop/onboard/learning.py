"""A transition policy that learns the wind on the way down: forward expected value on the
wind posterior of :mod:`.estimator`, with the thesis optimizer as fallback.

At a decision, for every candidate ``z_t`` (``z_min, z_min + step, ... <= h - z_inf`` and "now"),
``D`` posterior draws of the wind below the package and of the main canopy's drag coefficient are
carried to the ground with a cheap drift model, and the candidate with the largest mean
``phi_PI`` at the landings is taken (ties: middle of the plateau).  Where the thesis samples
(``selection = "sample"``, Eq. (36): a desired statistical distribution), z_t is instead drawn
from the density proportional to that mean on ``[z_min, top]`` at every decision, held until the
next (a hazard process whose deployment altitude has that density, as the thesis engine's
sampling rule), the uniform a hash of ``(seed, drop, decision count)``.  The drift model, per
draw:

* drogue, from the measured state ``(x, h, v)`` to the deployment altitude ``h_d = z_t + z_inf``:
  ``x + int_{h_d}^{h} w(h') / v_d(h') dh' + tau(h) (v - w(h_d))`` (quasi-steady descent at the
  Eq. (31) rate ``v_d``; the last term is the first-order lag: ``int v dt = int w dt -
  tau (v(T) - v(0))`` with ``v(T) ~ w(h_d)``);
* inflation: ``w(h_d) t_inf`` (the engine's ``inflation_time_s``);
* main: ``sqrt(C_d / C_d,nom) int_0^{z_t} w(h') / v_m(h') dh'`` (steady main descent, Eq. (31)
  with the main canopy; the rate scales as ``C_d^-1/2``).

Every draw's wind is ``(1 + a) w_f + b J w_f + e(h')`` (the estimator's model) with ``e`` below
the current altitude continued by the exponential kernel from the posterior at ``h``:
``e(h') = rho (e(h) - u(h)) + u(h')``, ``rho = exp(-(h - h') / L)``, ``u`` a fixed set of
stationary paths drawn once from the seed (common random numbers for every candidate, decision
and drop).  Because ``e`` enters linearly, every integral is a difference of cumulative tables
computed at start-up (``int w_f / v``, ``int exp(h'/L) / v``, ``int u / v``), so a decision costs
``O(D x K)`` numbers per drop whatever the altitude grid.

Safety, as the thesis policy's: the choice never leaves ``[z_min, z_max]``; sensor data that are
not finite or plausible, too few assimilated updates (``min_updates``), a rejected innovation or
any internal error give the thesis optimizer's answer (:class:`.policy.OnboardPolicy`, run for
every drop at every update so it is warm); :meth:`LearningPolicy.transition_altitude` never
raises.  ``estimate=False`` runs the same optimizer on the prior (no measurement assimilated),
so a gain over the thesis policy with estimation on and none with it off comes from learning.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .config import OnboardConfig
from .engine import counter_uniform, to_float
from .estimator import EstimatorConfig, WindEstimator
from .physics import DrogueParams
from .plateau import plateau_middle
from .policy import OnboardPolicy, drop_ids

#: Tie tolerance of this policy's arg max [-], with the *upper* middle of an even plateau.  The
#: other optimizers take the lower middle within :data:`~airdrop.onboard.plateau.PLATEAU_TOLERANCE`
#: (1e-12); this policy keeps its own choice because unifying it could move the learning results
#: of ``airdrop reproduce`` (a plateau of phi_PI means with an even number of candidates).
LEARNING_TIE_TOLERANCE = 1e-9


@dataclass(frozen=True, eq=False)
class GroundMap:
    """phi_PI [m-2] (or any score) on a regular grid, bilinear, zero outside.

    ``values[i, j]`` at ``(x0 + i dx, y0 + j dy)`` (x north, y east) [m].
    """

    x0_m: float
    y0_m: float
    dx_m: float
    dy_m: float
    values: np.ndarray

    def __post_init__(self):
        v = np.array(self.values, dtype=float, copy=True)
        if v.ndim != 2 or min(v.shape) < 2 or not np.all(np.isfinite(v)):
            raise ValueError("ground.values: must be a finite 2-D array, at least 2 x 2")
        for name in ("dx_m", "dy_m"):
            if not float(getattr(self, name)) > 0:
                raise ValueError(f"ground.{name}: must be > 0")
        v.setflags(write=False)
        object.__setattr__(self, "values", v)

    @classmethod
    def from_function(cls, fn, x_range_m, y_range_m, step_m: float = 5.0) -> "GroundMap":
        """Sample ``fn(x, y)`` (vectorized) over ``[x0, x1] x [y0, y1]`` every ``step_m``."""
        x = np.arange(x_range_m[0], x_range_m[1] + step_m, step_m)
        y = np.arange(y_range_m[0], y_range_m[1] + step_m, step_m)
        X, Y = np.meshgrid(x, y, indexing="ij")
        return cls(float(x[0]), float(y[0]), float(step_m), float(step_m), fn(X, Y))

    def at(self, x, y):
        v = self.values
        fx = (np.asarray(x, float) - self.x0_m) / self.dx_m
        fy = (np.asarray(y, float) - self.y0_m) / self.dy_m
        inside = (fx >= 0) & (fy >= 0) & (fx <= v.shape[0] - 1) & (fy <= v.shape[1] - 1)
        fx = np.where(inside, fx, 0.0)
        fy = np.where(inside, fy, 0.0)
        i = np.minimum(fx.astype(np.int64), v.shape[0] - 2)
        j = np.minimum(fy.astype(np.int64), v.shape[1] - 2)
        tx, ty = fx - i, fy - j
        out = ((1 - tx) * ((1 - ty) * v[i, j] + ty * v[i, j + 1])
               + tx * ((1 - ty) * v[i + 1, j] + ty * v[i + 1, j + 1]))
        return np.where(inside, out, 0.0)


@dataclass(frozen=True, eq=False)
class LearningConfig:
    """Settings of :class:`LearningPolicy`.

    Parameters
    ----------
    base : OnboardConfig
        The thesis optimizer's config: fallback, window ``[z_min, z_max]``, ``z_inf``,
        ``inflation_time_s``, forecast wind, drogue.
    ground : GroundMap
        phi_PI at the ground (the planner's desired distribution / inverse cost map).
    main : DrogueParams
        The package under the main canopy (mass, nominal main C_d, radius) for Eq. (31).
    sigma_main_cd : float
        Standard deviation of the main C_d (Appendix B: 0.0422).
    estimator : EstimatorConfig
        Prior and sensor model.
    estimate : bool
        Assimilate measurements (``False``: decide on the prior).
    draws : int
        Posterior draws per decision ``D``.
    candidate_step_m : float
    decide_every_s : float
        Time between decisions of a drop [s]; near its deployment (within two intervals' fall)
        a drop decides at every update.
    grid_step_m, grid_top_m : float
        Altitude grid of the cumulative tables [m]; above ``grid_top_m`` the thesis decides.
    seed : int
        Seed of the common random numbers.
    """

    base: OnboardConfig
    ground: GroundMap
    main: DrogueParams = field(default_factory=lambda: DrogueParams(1048.0, 1.0487, 9.75, 0.0))
    sigma_main_cd: float = 0.0422
    estimator: EstimatorConfig = field(default_factory=EstimatorConfig)
    estimate: bool = True
    draws: int = 64
    candidate_step_m: float = 8.0
    decide_every_s: float = 0.5
    grid_step_m: float = 10.0
    grid_top_m: float = 8000.0
    seed: int = 0

    def __post_init__(self):
        if not isinstance(self.base, OnboardConfig):
            raise ValueError("learning.base: must be an OnboardConfig")
        if not isinstance(self.ground, GroundMap):
            raise ValueError("learning.ground: must be a GroundMap")
        if not isinstance(self.estimator, EstimatorConfig):
            raise ValueError("learning.estimator: must be an EstimatorConfig")
        for name, lo, hi in (("sigma_main_cd", 0.0, 1.0), ("candidate_step_m", 0.5, 200.0),
                             ("decide_every_s", 0.0, 60.0), ("grid_step_m", 1.0, 100.0),
                             ("grid_top_m", 100.0, 40000.0)):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and lo <= v <= hi):
                raise ValueError(f"learning.{name} = {v!r}: must be in [{lo:g}, {hi:g}]")
        if not 1 <= int(self.draws) <= 4096:
            raise ValueError(f"learning.draws = {self.draws!r}: must be in [1, 4096]")
        object.__setattr__(self, "draws", int(self.draws))
        object.__setattr__(self, "estimate", bool(self.estimate))


def _cumtrapz(f, dz):
    """Cumulative trapezoid of ``f`` along axis -2 (altitude) with step ``dz``, 0 at index 0."""
    out = np.zeros_like(f)
    out[..., 1:, :] = np.cumsum(0.5 * (f[..., 1:, :] + f[..., :-1, :]) * dz, axis=-2)
    return out


def _draw(z, score, z_min, top, u):
    """Eq. (36) on the posterior: a draw from the density proportional to ``score`` on
    ``[z_min, top]``, piecewise constant on cells about the ascending candidates ``z`` (cell
    edges halfway between them, cut at ``top``), by inversion of the uniform ``u``."""
    if not top > z_min:
        return float(z_min)
    mid = 0.5 * (z[1:] + z[:-1])
    lo = np.concatenate([[z_min], mid])
    hi = np.minimum(np.concatenate([mid, [max(top, z[-1])]]), top)
    mass = np.maximum(score, 0.0) * np.maximum(hi - lo, 0.0)
    cdf = np.cumsum(mass)
    total = cdf[-1]
    if not total > 0:
        return float(z[int(np.argmax(score))])
    x = u * total
    k = min(int(np.searchsorted(cdf, x, side="right")), z.size - 1)
    before = cdf[k] - mass[k]
    frac = (x - before) / mass[k] if mass[k] > 0 else 0.5
    return float(lo[k] + min(max(frac, 0.0), 1.0) * (hi[k] - lo[k]))


class LearningPolicy:
    """The learning optimizer as a transition policy of ``airdrop.simulate`` (``static =
    False``), vectorized over drops keyed by the simulator's drop index."""

    static = False

    def __init__(self, config: LearningConfig):
        self.config = config
        b = config.base
        self.fallback = OnboardPolicy(b)
        self.estimator = WindEstimator(config.estimator, b.wind, b.drogue,
                                       b.ground_elevation_m, b.max_altitude_m, b.max_speed_ms)
        self._prepare()
        self.warnings: list[str] = []
        self.reset()

    # -- start-up tables -------------------------------------------------------------------------
    def _prepare(self):
        c, b = self.config, self.config.base
        dz = c.grid_step_m
        g = np.arange(int(math.ceil(c.grid_top_m / dz)) + 1) * dz
        self.g, self.dz = g, dz
        wn, we, _ = b.wind.at(g)
        w = np.stack([wn, we], axis=-1)                                   # (G, 2)
        jw = np.stack([-we, wn], axis=-1)
        inv_d = 1.0 / b.drogue.descent_rate(g, b.ground_elevation_m)
        inv_m = 1.0 / c.main.descent_rate(g, b.ground_elevation_m)
        L = c.estimator.length_m
        ex = np.exp((g - g[-1]) / L)                                      # <= 1
        self.w, self.jw, self.ex = w, jw, ex
        self.A_d = _cumtrapz(w * inv_d[:, None], dz)
        self.A_m = _cumtrapz(w * inv_m[:, None], dz)
        self.J_d = _cumtrapz(jw * inv_d[:, None], dz)
        self.J_m = _cumtrapz(jw * inv_m[:, None], dz)
        self.B_d = _cumtrapz((ex * inv_d)[:, None], dz)[:, 0]
        self.B_m = _cumtrapz((ex * inv_m)[:, None], dz)[:, 0]
        rng = np.random.default_rng(np.random.SeedSequence(c.seed, spawn_key=(11,)))
        D = c.draws
        s = c.estimator.sigma_ms
        rho = math.exp(-dz / L)
        xi = rng.standard_normal((D, g.size, 2))
        u = np.zeros((D, g.size, 2))
        q = s * math.sqrt(1.0 - rho * rho)
        u[:, -1] = s * xi[:, -1]
        for j in range(g.size - 2, -1, -1):
            u[:, j] = rho * u[:, j + 1] + q * xi[:, j]
        self.u = u
        self.U_d = _cumtrapz(u * inv_d[None, :, None], dz)
        self.U_m = _cumtrapz(u * inv_m[None, :, None], dz)
        # the per-draw tables also altitude-major (G, D, 2), so a look-up gathers contiguous rows
        self.u_T, self.U_d_T, self.U_m_T = (np.ascontiguousarray(np.swapaxes(t, 0, 1))
                                            for t in (self.u, self.U_d, self.U_m))
        self.xi0 = rng.standard_normal((D, 4))
        cd = c.main.drag_coefficient + c.sigma_main_cd * rng.standard_normal(D)
        self.cd_factor = np.sqrt(np.maximum(cd, 1e-3) / c.main.drag_coefficient)    # (D,)
        self.cand = np.arange(b.z_min_m, b.z_max_m + 1e-9, c.candidate_step_m)
        if self.cand[-1] < b.z_max_m - 1e-9:
            self.cand = np.append(self.cand, b.z_max_m)

    def reset(self):
        self.fallback.reset()
        self.estimator.reset()
        self.z = np.zeros(0)
        self.t_dec = np.zeros(0)
        self.n_dec = np.zeros(0, dtype=np.int64)
        self.used = np.zeros(0, dtype=bool)
        self.decisions = 0
        self.learned_rows = 0
        self.fallback_rows = 0

    def _ensure(self, n):
        k = self.z.size
        if n <= k:
            return
        m = max(n, 2 * k)
        self.z = np.concatenate([self.z, np.full(m - k, np.nan)])
        self.t_dec = np.concatenate([self.t_dec, np.full(m - k, -np.inf)])
        self.n_dec = np.concatenate([self.n_dec, np.zeros(m - k, dtype=np.int64)])
        self.used = np.concatenate([self.used, np.zeros(m - k, dtype=bool)])

    # -- interpolation on the altitude grid -----------------------------------------------------
    def _loc(self, alt):
        f = np.clip(np.asarray(alt, float) / self.dz, 0.0, self.g.size - 1 - 1e-9)
        i = f.astype(np.int64)
        return i, f - i

    @staticmethod
    def _at(table, i, t):
        """``table`` (G,), (G, C) or, altitude-major per draw, (G, D, C) at grid fractions
        ``i + t``: shapes ``i.shape``, ``i.shape + (C,)`` and ``(M, D[, K], C)`` for ``i``
        (M[, K])."""
        if table.ndim == 1:
            return table[i] * (1 - t) + table[i + 1] * t
        if table.ndim == 2:
            return table[i] * (1 - t)[..., None] + table[i + 1] * t[..., None]
        out = table[i] * (1 - t)[..., None, None] + table[i + 1] * t[..., None, None]
        return out if i.ndim == 1 else np.swapaxes(out, 1, 2)

    def unseen_drift(self, z_t_m: float, z_inf_m: float) -> np.ndarray:
        """Per prior draw, the drift [m] under the main that the wind error at the deployment
        altitude does not predict, ``(draws, 2)`` (north, east).

        For a transition at ``z_t_m`` (main deployed ``z_inf_m`` higher), each draw of the
        prior's error profile ``u`` is split at the deployment altitude ``h_d = z_t + z_inf``:
        the exponential kernel continues ``u(h_d)`` below it as ``u(h_d) exp(-(h_d - h) / L)``,
        and what is left, drifted over the main's descent from ``z_t_m`` at the nominal C_d,
        is what no policy can see when it decides.  Its spread is the floor below which no
        transition decision brings the correlated error's scatter.
        """
        i, t = self._loc(np.array([z_t_m + z_inf_m]))
        iz, tz = self._loc(np.array([z_t_m]))
        u_hd = self._at(self.u_T, i, t)[0]                                  # (D, 2)
        ex_hd = float(self._at(self.ex, i, t)[0])
        B = float(self._at(self.B_m, iz, tz)[0])
        U = self._at(self.U_m_T, iz, tz)[0]
        return (-u_hd / ex_hd) * B + U

    # -- the decision ----------------------------------------------------------------------------
    def scores(self, pos, vel, mean, cov, cand):
        """Mean phi_PI (M, K) of deploying at candidates ``cand`` (M, K) (NaN: not a candidate)
        for drops at ``pos`` (M, 3), measured velocity ``vel`` (M, 2), posterior ``mean`` (M, 4)
        / ``cov`` (M, 4, 4) of ``(a, b, e_n, e_e)`` at the current altitude."""
        c, b = self.config, self.config.base
        m, k = cand.shape
        h = pos[:, 2]
        valid = np.isfinite(cand)
        z = np.where(valid, cand, b.z_min_m)
        hd = z + b.z_inf_m
        # posterior draws of (a, b, e_n, e_e): (M, D, 4)
        cov = 0.5 * (cov + np.transpose(cov, (0, 2, 1)))
        Lc = np.linalg.cholesky(cov + np.eye(4) * 1e-10)
        th = mean[:, None, :] + np.einsum("mij,dj->mdi", Lc, self.xi0)
        a, bb, eh = th[:, :, 0], th[:, :, 1], th[:, :, 2:]
        ih, th_ = self._loc(h)                                             # (M,)
        idd, tdd = self._loc(hd)                                           # (M, K)
        iz, tz = self._loc(z)
        exh = self._at(self.ex, ih, th_)                                   # (M,)
        uh = self._at(self.u_T, ih, th_)                                     # (M, D, 2)
        coef = (eh - uh) / exh[:, None, None]                              # (M, D, 2)

        def seg(A, J, B, U, i1, t1, i0, t0):
            """Drift over [alt0, alt1] per (M, D, K, 2)."""
            dA = self._at(A, i1, t1)[:, None, None, :] - self._at(A, i0, t0)[:, None, :, :] \
                if i1.ndim == 1 else self._at(A, i1, t1)[:, None] - self._at(A, i0, t0)[:, None]
            dJ = self._at(J, i1, t1)[:, None, None, :] - self._at(J, i0, t0)[:, None, :, :] \
                if i1.ndim == 1 else self._at(J, i1, t1)[:, None] - self._at(J, i0, t0)[:, None]
            B1 = self._at(B, i1, t1)
            dB = (B1[:, None] if i1.ndim == 1 else B1) - self._at(B, i0, t0)          # (M, K)
            U1 = self._at(U, i1, t1)                                       # (M, D, [K,] 2)
            U0 = self._at(U, i0, t0)                                       # (M, D, K, 2)
            dU = (U1[:, :, None] if i1.ndim == 1 else U1) - U0
            return ((1 + a)[:, :, None, None] * dA + bb[:, :, None, None] * dJ
                    + coef[:, :, None, :] * dB[:, None, :, None] + dU)

        drogue = seg(self.A_d, self.J_d, self.B_d, self.U_d_T, ih, th_, idd, tdd)
        zero_i = np.zeros_like(iz)
        zero_t = np.zeros_like(tz)
        main = seg(self.A_m, self.J_m, self.B_m, self.U_m_T, iz, tz, zero_i, zero_t)
        main = main * self.cd_factor[None, :, None, None]
        # wind at the deployment altitude, per draw
        w_hd = self._at(self.w, idd, tdd)[:, None]                          # (M, 1, K, 2)
        jw_hd = self._at(self.jw, idd, tdd)[:, None]
        ex_hd = self._at(self.ex, idd, tdd)                                # (M, K)
        u_hd = self._at(self.u_T, idd, tdd)                                  # (M, D, K, 2)
        e_hd = coef[:, :, None, :] * ex_hd[:, None, :, None] + u_hd
        wd = (1 + a)[:, :, None, None] * w_hd + bb[:, :, None, None] * jw_hd + e_hd
        tau = np.asarray(b.drogue.time_constant_s(h, b.ground_elevation_m), float)
        lag = tau[:, None, None, None] * (vel[:, None, None, :] - wd)
        land = (pos[:, None, None, :2] + drogue + lag + wd * b.inflation_time_s + main)
        phi = c.ground.at(land[..., 0], land[..., 1]).mean(axis=1)       # (M, K)
        return np.where(valid, phi, np.nan)

    def _decide(self, ids, pos, vel):
        b = self.config.base
        h = pos[:, 2]
        top = np.minimum(b.z_max_m, h - b.z_inf_m)
        grid = np.where(self.cand[None, :] <= top[:, None] + 1e-9, self.cand[None, :], np.nan)
        now = np.where(top >= b.z_min_m, top, np.nan)
        cand = np.concatenate([grid, now[:, None]], axis=1)
        if self.config.estimate:
            mean, cov, _ = self.estimator.posterior(ids)
        else:
            e = self.config.estimator
            mean = np.zeros((ids.size, 4))
            cov = np.broadcast_to(np.diag([e.sigma_scale ** 2, e.sigma_direction_rad ** 2,
                                           e.sigma_ms ** 2, e.sigma_ms ** 2]),
                                  (ids.size, 4, 4)).copy()
        sc = self.scores(pos, vel[:, :2], mean, cov, cand)
        out = np.full(ids.size, np.nan)
        sample = b.selection == "sample"
        if sample:
            # this drop's own uniform for this decision (as the thesis engine's sampling rule)
            u = counter_uniform(self.config.seed, ids, self.n_dec[ids])
            self.n_dec[ids] += 1
        for r in range(ids.size):
            s = sc[r]
            ok = np.isfinite(s)
            if not ok.any():
                continue
            zc = cand[r][ok]
            sv = s[ok]
            order = np.argsort(zc)
            zc, sv = zc[order], sv[order]
            best = sv.max()
            if not best > 0:
                continue
            if sample:
                # drawn below the half update's fall at which a held draw fires early: each
                # decision then covers the altitudes down to the next one's, no gap, no overlap
                half = 0.5 * abs(vel[r, 2]) * b.update_interval_s
                out[r] = _draw(zc, sv, b.z_min_m, top[r] - half, u[r])
                continue
            # kept as it was (upper middle, 1e-9) so the learning results do not move
            out[r] = zc[plateau_middle(sv, LEARNING_TIE_TOLERANCE, upper=True)]
        self.decisions += ids.size
        return np.clip(out, b.z_min_m, b.z_max_m)

    def transition_altitude(self, time_s, state, index=None):
        """Deployment altitudes ``z_t* + z_inf`` [m], one per row of ``state`` (M, 6)."""
        b, c = self.config.base, self.config
        try:
            n = len(state)
        except TypeError:
            n = 1
        default = np.full(n, b.default_altitude_m + b.z_inf_m)
        try:
            with np.errstate(all="ignore"):
                s = np.asarray(state, dtype=float).reshape(n, 6)
                thesis = np.asarray(self.fallback.transition_altitude(time_s, s, index), float)
                ids = drop_ids(index, n)
                t = to_float(time_s)
                # with estimate=False the filter still runs for its fault checks; its
                # posterior is not used
                self.estimator.update(ids, t, s[:, 2], s[:, 3:5])
                self._ensure(int(ids.max()) + 1 if n else 0)
                sane = np.all(np.isfinite(s), axis=1) & (s[:, 2] > b.min_altitude_m) & \
                    (s[:, 2] < min(b.max_altitude_m, c.grid_top_m))
                trusted = sane & self.estimator.trusted(ids)
                out = thesis.copy()
                h = s[:, 2]
                fall = np.abs(s[:, 5]) * c.decide_every_s
                zc = self.z[ids]
                near = trusted & (h - b.z_inf_m <= b.z_max_m + 2.0 * fall + 1e-9)
                # arg max refines its choice at every update near the deployment; a draw
                # (Eq. 36) is held until the next decision, or the redraws would replace it
                # before it is reached and the hazard would no longer follow the density
                # (nor redrawn at the update at which it fires)
                half = 0.5 * np.abs(s[:, 5]) * b.update_interval_s
                sample = b.selection == "sample"
                close = (h - b.z_inf_m - zc <= 2.0 * fall) if not sample \
                    else np.zeros(zc.shape, bool)
                firing = np.isfinite(zc) & (h <= zc + b.z_inf_m + half) if sample \
                    else np.zeros(zc.shape, bool)
                due = near & ~firing & ((t - self.t_dec[ids] >= c.decide_every_s - 1e-9)
                                        | ~np.isfinite(zc) | close)
                if due.any():
                    r = np.flatnonzero(due)
                    znew = self._decide(ids[r], s[r, :3], s[r, 3:])
                    good = np.isfinite(znew)
                    self.z[ids[r[good]]] = znew[good]
                    self.t_dec[ids[r[good]]] = t
                zc = self.z[ids]
                use = near & np.isfinite(zc)
                dep = zc + b.z_inf_m
                # fire at the update nearest to z_t* + z_inf (half an update's fall early)
                fire = use & (h <= dep + half)
                dep = np.where(fire, np.maximum(dep, h), dep)
                out[use] = dep[use]
                self.used[ids[use]] = True
                self.learned_rows += int(use.sum())
                self.fallback_rows += int((~use).sum())
                bad = ~np.isfinite(out)
                out[bad] = default[bad]
                return out
        except Exception as exc:  # noqa: BLE001 - never stop the flight loop
            self.warnings.append(f"learning policy error: {type(exc).__name__}: {exc}")
            try:
                return np.asarray(self.fallback.transition_altitude(time_s, state, index), float)
            except Exception:  # noqa: BLE001
                return default
