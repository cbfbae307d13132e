"""A brute-force forward expected-value transition policy: the yardstick of the onboard optimizer.

At a decision the package's measured state is carried forward under the drogue with the simulator
itself (nominal parameters, as the onboard predictor does) to every candidate deployment
altitude; from each predicted state a fixed set of parameter draws is flown under the main canopy
to the ground, and the candidate whose landings score best is taken.  The score is the mean of
the desired impact density phi_PI at the landings, or the fraction of landings inside target
regions.  This is what the available information allows a transition policy to do, at the cost
of thousands of simulations per decision; the slices-based onboard optimizer (thesis Chapter 3,
Eq. 35) should come close to it for a few table look-ups.

Common random numbers: the parameter draws are made once and reused for every candidate and every
decision, so the differences between candidates are not buried in sampling noise.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..atmosphere import Atmosphere, ThesisAtmosphere
from ..defaults import Z_T_MAX_M, Z_T_MIN_M
from ..distributions import ImpactDistribution, Region
from ..onboard.plateau import plateau_middle
from ..errors import InputError, in_range, positive
from ..policy import FixedAltitude
from ..simulate import Release, inflation_distance, simulate
from ..uncertainty import Parameters, Uncertainty
from ..vehicle import Vehicle, steady_descent_rate
from ..wind import WindField

_TOL_M = 1e-9


class _DeployAtOnce:
    """Static policy deploying the main at the first step: each drop's own start altitude."""

    static = True

    def transition_altitude(self, time_s, state, index=None):
        return np.asarray(state, float)[:, 2].copy()


def _regions(regions):
    if regions is None:
        return None
    regs = [regions] if isinstance(regions, Region) else list(regions)
    if not regs or not all(isinstance(r, Region) for r in regs):
        raise InputError("reference.regions", regions, "must be a Region or a list of Regions")
    return regs


def _target(distribution, regions):
    if (distribution is None) == (regions is None):
        raise InputError("reference.distribution", distribution,
                         "give exactly one of distribution (score: mean phi_PI at the landings) "
                         "or regions (score: fraction of landings inside them)")
    if distribution is not None and not isinstance(distribution, ImpactDistribution):
        raise InputError("reference.distribution", distribution, "must be an ImpactDistribution")
    return _regions(regions)


def _sensor_steps(time_step_s, sensor_rate_hz):
    dt = positive("reference.time_step_s", time_step_s)
    sps = (1.0 / positive("reference.sensor_rate_hz", sensor_rate_hz)) / dt
    if abs(sps - round(sps)) > 1e-9 or round(sps) < 1:
        raise InputError("reference.sensor_rate_hz", sensor_rate_hz,
                         f"its period must be a whole number of time steps ({dt:g} s)")
    return dt, int(round(sps))


def _predict_deploy_states(states, deploy_m, wind, vehicle, atmosphere, dt, sps, rate):
    """Nominal drogue prediction from ``states`` (M, 6): the state (M, K, 6) at the first sensor
    update at or below each deployment altitude ``deploy_m`` (M, K), where the simulator would
    deploy the main; NaN where the path does not get there (or ``deploy_m`` is NaN)."""
    m = len(states)
    low = np.nanmin(np.where(np.isfinite(deploy_m), deploy_m, np.inf), axis=1)
    low = np.where(np.isfinite(low), low, states[:, 2])
    v_min = float(steady_descent_rate(vehicle.drogue, vehicle.mass_kg, 0.0, atmosphere))
    fall = float(np.max(states[:, 2] - low, initial=0.0))
    max_time = 1.5 * fall / v_min + 30.0 + 2 * dt * sps
    r = simulate(Release(states[:, 0], states[:, 1], states[:, 2], velocity_ms=states[:, 3:]),
                 FixedAltitude(0.0), wind, vehicle, atmosphere=atmosphere, time_step_s=dt,
                 sensor_rate_hz=rate, max_time_s=max_time, record_history=True)
    hist = r.history
    cols = ("x_m", "y_m", "altitude_m", "vx_ms", "vy_ms", "vh_ms")
    path = np.stack([hist[c].values for c in cols], axis=-1)          # (M, S, 6)
    alt = path[:, :, 2]
    row_ok = np.isfinite(alt) & (alt > 0.0)                            # not the ground row
    row_ok[:, np.arange(alt.shape[1]) % sps != 0] = False              # sensor updates only
    below = row_ok[:, None, :] & (alt[:, None, :] <= deploy_m[:, :, None] + _TOL_M)
    j = np.argmax(below, axis=2)                                       # first such row
    reached = below.any(axis=2) & np.isfinite(deploy_m)
    out = path[np.arange(m)[:, None], j]                               # (M, K, 6)
    out[~reached] = np.nan
    return out


def _score_starts(starts, parameters, wind, vehicle, atmosphere, distribution, regions, dt,
                  rate):
    """Score (P,) of deploying the main at each start state (P, 6) for every parameter draw:
    one batched simulation of P x D drops."""
    p, d = len(starts), len(parameters)
    if p == 0:
        return np.zeros(0)
    rel = Release(np.repeat(starts[:, 0], d), np.repeat(starts[:, 1], d),
                  np.repeat(starts[:, 2], d), velocity_ms=np.repeat(starts[:, 3:], d, axis=0))
    params = Parameters(*(np.tile(getattr(parameters, k), p) for k in Parameters.names()))
    r = simulate(rel, _DeployAtOnce(), wind, vehicle, params, atmosphere=atmosphere,
                 time_step_s=dt, sensor_rate_hz=rate)
    x = r.impacts.impact_x_m.values.reshape(p, d)
    y = r.impacts.impact_y_m.values.reshape(p, d)
    landed = np.isfinite(x) & np.isfinite(y)
    xs, ys = np.where(landed, x, 0.0), np.where(landed, y, 0.0)
    if distribution is not None:
        s = distribution.pdf(xs, ys)
    else:
        s = np.zeros((p, d), dtype=bool)
        for reg in regions:
            s |= reg.contains(xs, ys)
        s = s.astype(float)
    return np.mean(np.where(landed, s, 0.0), axis=1)


def _score_batch(states, cand_z, wind, parameters, distribution, regions, z_inf_m, vehicle,
                 atmosphere, dt, sps, rate):
    """Scores (M, K) of candidate transition altitudes ``cand_z`` (M, K; NaN: skip) for drops
    with measured ``states`` (M, 6): one prediction call and one scoring call."""
    deploy = cand_z + z_inf_m
    starts = _predict_deploy_states(states, deploy, wind, vehicle, atmosphere, dt, sps, rate)
    ok = np.all(np.isfinite(starts), axis=2)
    scores = np.full(cand_z.shape, np.nan)
    scores[ok] = _score_starts(starts[ok], parameters, wind, vehicle, atmosphere, distribution,
                               regions, dt, rate)
    return scores


def score_candidates(state, candidates_z_t, wind: WindField, parameters: Parameters, *,
                     distribution: ImpactDistribution | None = None, regions=None,
                     z_inf_m: float | None = None, vehicle: Vehicle | None = None,
                     atmosphere: Atmosphere | None = None, time_step_s: float = 0.1,
                     sensor_rate_hz: float = 10.0) -> np.ndarray:
    """Expected landing score of deploying the main at each candidate transition altitude.

    The yardstick of :class:`ExpectedValuePolicy`, usable on any decision (e.g. the onboard
    optimizer's): the drogue descent from ``state`` is predicted with :func:`airdrop.simulate`
    and nominal parameters to the first sensor update at or below ``z_t + z_inf`` (where the
    simulator would deploy the main); from there every parameter draw is flown to the ground
    with the main deployed at once.

    Parameters
    ----------
    state : array_like, shape (6,) or (M, 6)
        Measured ``x, y, h, vx, vy, vh`` [m, m s-1] (frame of :mod:`airdrop.frame`).
    candidates_z_t : array_like, shape (K,) or (M, K)
        Candidate transition altitudes z_t [m]; the main is deployed at ``z_t + z_inf``.  A
        deployment altitude at or above the current altitude means "deploy now"; NaN entries
        are skipped (score NaN).
    wind : WindField
        Nominal wind; each draw scales and rotates it (Eq. 22-25).
    parameters : Parameters
        The D parameter draws every candidate is flown with (common random numbers).
    distribution : ImpactDistribution, optional
        Score = mean phi_PI [m-2] at the D landings.
    regions : Region or list of Region, optional
        Score = fraction of the D landings inside any of the regions (give this or
        ``distribution``).
    z_inf_m : float, optional
        Inflation distance [m]; :func:`airdrop.inflation_distance` of ``vehicle`` by default.
    vehicle, atmosphere, time_step_s, sensor_rate_hz
        As :func:`airdrop.simulate`; they should be the ones the scored drops are flown with.

    Returns
    -------
    ndarray, shape (K,) or (M, K)
        Scores; NaN where the predicted path does not reach the deployment altitude.

    Notes
    -----
    Cost: one simulation of M drogue descents plus one of M x K x D drops under the main.
    Landings of draws that do not reach the ground within the simulator's time limit score 0.
    """
    regions = _target(distribution, regions)
    vehicle = vehicle or Vehicle()
    atmosphere = atmosphere or ThesisAtmosphere()
    dt, sps = _sensor_steps(time_step_s, sensor_rate_hz)
    z_inf = inflation_distance(vehicle, atmosphere=atmosphere) if z_inf_m is None else \
        in_range("reference.z_inf_m", z_inf_m, 0.0, 5000.0)
    s = np.asarray(state, float)
    single = s.ndim == 1
    s = np.atleast_2d(s)
    if s.shape[1] != 6 or not np.all(np.isfinite(s)):
        raise InputError("state", s, "must be finite [x, y, h, vx, vy, vh] per drop")
    c = np.asarray(candidates_z_t, float)
    flat = c.ndim == 1
    c = np.broadcast_to(np.atleast_2d(c), (len(s), c.shape[-1])).astype(float)
    out = _score_batch(s, c, wind, parameters, distribution, regions, z_inf, vehicle,
                       atmosphere, dt, sps, 1.0 / (dt * sps))
    return out[0] if single and flat else out


class ExpectedValuePolicy:
    """Brute-force forward expected-value transition policy (a reference, not a flight algorithm).

    At each decision, for every drop that needs one, every candidate transition altitude z_t
    (``z_min, z_min + step, ... <= top`` and ``top = min(z_max, h - z_inf)``, i.e. "deploy now"
    whenever the package is inside the window) is scored by :func:`score_candidates`: the
    drogue path is predicted from the measured state with the simulator and nominal
    parameters, ``draws`` parameter draws are flown under the main from the predicted state at
    ``z_t + z_inf``, and the mean phi_PI at their landings (or the fraction inside the target
    regions) is the score.  The best candidate is taken (ties: the middle of the plateau) and
    its deployment altitude ``z_t + z_inf`` is returned until the next decision,
    ``decide_every_s`` later.

    It shows what the information available at the decision allows; the onboard optimizer
    (:mod:`airdrop.onboard`, slices and Eq. 35) should come close to it at a tiny fraction of
    the cost.

    Parameters
    ----------
    distribution : ImpactDistribution, optional
        Desired impact distribution phi_PI; score = mean density [m-2] at the landings.
    wind : WindField
        Nominal wind (the forecast the policy believes).
    regions : Region or list of Region, optional
        Target regions; score = fraction of landings inside any of them.  Give this or
        ``distribution``.
    vehicle : Vehicle, optional
        Appendix B by default.
    atmosphere : Atmosphere, optional
        :class:`~airdrop.atmosphere.ThesisAtmosphere` by default.
    uncertainty : Uncertainty, optional
        Laws of the draws; Appendix B around the vehicle's main C_d by default.
    draws : int
        Parameter draws D, drawn once from ``seed`` and reused for every candidate and decision
        (common random numbers).
    z_min_m, z_max_m : float
        Transition-altitude window [m] (Appendix B: 240 m and 1,000 m).
    z_inf_m : float, optional
        Inflation distance [m]; :func:`airdrop.inflation_distance` of the vehicle by default
        (128 m for Appendix B; the onboard optimizer's default is 130 m).
    candidate_step_m : float
        Spacing of the candidate z_t [m].
    decide_every_s : float
        Time between decisions of one drop [s]; the decision is held in between.
    seed : int
        Root seed of the draws (:meth:`airdrop.Uncertainty.sample`).
    time_step_s, sensor_rate_hz : float
        The simulator's settings, used for the predictions; keep them equal to the ones the
        policy is flown with (defaults of :func:`airdrop.simulate`).

    Attributes
    ----------
    parameters : Parameters
        The ``draws`` parameter sets.
    candidates_m : ndarray
        The candidate grid of z_t [m] (the "now" candidate comes on top of it).
    last_scores : tuple of ndarray or None
        ``(candidates z_t [m], scores)`` of the first drop of the latest decision, for plots.
    cost : dict
        Decisions made, simulations flown and wall time spent [s] since the last reset.
    warnings : list of str

    Notes
    -----
    Cost: one decision of one drop flies ``K x draws`` complete main descents (K <= 1 +
    (z_max - z_min) / step + 1 candidates; 40 x 64 = 2,560 for the defaults), in one batched
    :func:`airdrop.simulate` call per update for all drops deciding then, plus one nominal
    drogue prediction.  A drop still more than one decision interval (with a margin) above
    ``z_max + z_inf`` could not deploy before its next decision whatever is decided, so it is not
    decided yet (it is answered ``z_min + z_inf``, which cannot fire up there); this alone
    makes closed-loop campaigns affordable.  Below ``z_min + z_inf`` it deploys at once
    (reported transition altitude: z_min), as the onboard optimizer does.

    The draws are flown from the nominal prediction of the drogue state: the policy does not
    learn a drop's wind scale or direction from its drogue descent, nor does it anticipate that
    the real drogue path drifts off the prediction under perturbed winds (later decisions see
    the measured state).  The score is a Monte Carlo mean of D draws; with common random
    numbers its noise largely cancels between candidates, but the absolute scores carry a
    relative error of about ``std / sqrt(D)``.

    Examples
    --------
    >>> ref = ExpectedValuePolicy(dist, wind, draws=32)                     # doctest: +SKIP
    >>> r = airdrop.simulate(release, ref, wind, parameters=params)         # doctest: +SKIP
    >>> z, s = ref.last_scores                                              # doctest: +SKIP
    """

    static = False

    def __init__(self, distribution: ImpactDistribution | None = None,
                 wind: WindField | None = None, *, regions=None, vehicle: Vehicle | None = None,
                 atmosphere: Atmosphere | None = None, uncertainty: Uncertainty | None = None,
                 draws: int = 64, z_min_m: float = Z_T_MIN_M, z_max_m: float = Z_T_MAX_M,
                 z_inf_m: float | None = None, candidate_step_m: float = 20.0,
                 decide_every_s: float = 1.0, seed: int = 0, time_step_s: float = 0.1,
                 sensor_rate_hz: float = 10.0):
        self.regions = _target(distribution, regions)
        self.distribution = distribution
        if not isinstance(wind, WindField):
            raise InputError("reference.wind", wind, "must be a WindField")
        self.wind = wind
        self.vehicle = vehicle or Vehicle()
        self.atmosphere = atmosphere or ThesisAtmosphere()
        self.uncertainty = uncertainty or Uncertainty.appendix_b(
            self.vehicle.main.drag_coefficient)
        if isinstance(draws, bool) or int(draws) != draws or int(draws) < 1:
            raise InputError("reference.draws", draws, "must be a whole number >= 1")
        self.draws = int(draws)
        self.z_min_m = in_range("reference.z_min_m", z_min_m, 0.0, 1e5)
        self.z_max_m = in_range("reference.z_max_m", z_max_m, self.z_min_m, 1e5, lo_open=True)
        self.z_inf_m = (inflation_distance(self.vehicle, atmosphere=self.atmosphere)
                        if z_inf_m is None else in_range("reference.z_inf_m", z_inf_m, 0.0,
                                                         5000.0))
        self.candidate_step_m = in_range("reference.candidate_step_m", candidate_step_m, 0.0,
                                         self.z_max_m - self.z_min_m, lo_open=True)
        self.decide_every_s = positive("reference.decide_every_s", decide_every_s)
        self.seed = int(seed)
        self.time_step_s, self._sps = _sensor_steps(time_step_s, sensor_rate_hz)
        self.sensor_rate_hz = 1.0 / (self.time_step_s * self._sps)
        self.parameters = self.uncertainty.sample(self.draws, self.seed)
        k = int(math.floor((self.z_max_m - self.z_min_m) / self.candidate_step_m + 1e-9))
        self.candidates_m = self.z_min_m + self.candidate_step_m * np.arange(k + 1)
        self.reset()

    # -- memory ----------------------------------------------------------------------------------
    def reset(self):
        """Forget every drop (a new descent) and the cost counters."""
        self._held = np.full(0, np.nan)            # deployment altitude per drop id [m]
        self._zt = np.full(0, np.nan)              # transition altitude per drop id [m]
        self._next = np.full(0, -np.inf)           # time of the next decision per drop id [s]
        self._last_time = None
        self.last_scores = None
        self.warnings: list[str] = []
        self.cost = {"decisions": 0, "simulations": 0, "seconds": 0.0}

    def _ensure(self, size):
        extra = size - self._held.size
        if extra > 0:
            self._held = np.concatenate([self._held, np.full(extra, np.nan)])
            self._zt = np.concatenate([self._zt, np.full(extra, np.nan)])
            self._next = np.concatenate([self._next, np.full(extra, -np.inf)])

    @property
    def transition_altitudes_m(self) -> np.ndarray:
        """Latest z_t per drop id [m] (NaN for drops not decided yet)."""
        return self._zt.copy()

    @property
    def seconds_per_decision(self) -> float:
        """Mean wall time per drop decision [s] since the last reset (NaN before any)."""
        n = self.cost["decisions"]
        return self.cost["seconds"] / n if n else math.nan

    # -- scoring ---------------------------------------------------------------------------------
    def score(self, state, candidates_z_t) -> np.ndarray:
        """:func:`score_candidates` with this policy's target, wind, draws and settings."""
        return score_candidates(state, candidates_z_t, self.wind, self.parameters,
                                distribution=self.distribution, regions=self.regions,
                                z_inf_m=self.z_inf_m, vehicle=self.vehicle,
                                atmosphere=self.atmosphere, time_step_s=self.time_step_s,
                                sensor_rate_hz=self.sensor_rate_hz)

    def _candidates(self, h):
        """Candidates (M, K + 1), ascending, NaN where not allowed: the grid up to ``top`` and
        ``top`` itself unless it is a grid point."""
        g = self.candidates_m
        top = np.minimum(self.z_max_m, h - self.z_inf_m)
        cand = np.empty((h.size, g.size + 1))
        cand[:, :-1] = np.where(g[None, :] <= top[:, None] + _TOL_M, g[None, :], np.nan)
        on_grid = np.any(np.abs(g[None, :] - top[:, None]) <= 1e-6, axis=1)
        cand[:, -1] = np.where(on_grid, np.nan, top)
        return cand

    @staticmethod
    def _best(cand, scores):
        """Index of the best score per row; a plateau of equal maxima gives its middle."""
        s = np.where(np.isfinite(scores), scores, -np.inf)
        return plateau_middle(s), np.isfinite(np.max(s, axis=1))

    # -- the policy ------------------------------------------------------------------------------
    def transition_altitude(self, time_s, state, index=None):
        """Deployment altitudes ``z_t + z_inf`` [m] for the rows of ``state`` (M, 6).

        ``index`` (the simulator's drop numbers) keys the per-drop memory; without it the rows
        are taken as drops ``0 .. M-1``.
        """
        s = np.asarray(state, float).reshape(-1, 6)
        n = len(s)
        ids = np.arange(n) if index is None else np.asarray(index, dtype=np.int64).reshape(n)
        t = float(time_s)
        if self._last_time is not None and t < self._last_time - 1e-9:
            self.reset()                           # a new simulate call: a new descent
        self._last_time = t
        self._ensure(int(ids.max()) + 1 if n else 0)
        h, lo = s[:, 2], self.z_min_m + self.z_inf_m
        top_dep = self.z_max_m + self.z_inf_m
        low = h - self.z_inf_m < self.z_min_m - _TOL_M
        self._held[ids[low]] = lo
        self._zt[ids[low]] = self.z_min_m
        # farther above the window than it falls before the next decision: nothing decided now
        # could fire before then
        ahead = (1.25 * np.abs(s[:, 5]) * (self.decide_every_s + 1.0 / self.sensor_rate_hz)
                 + 10.0)
        due = (~low & (h <= top_dep + ahead) & (t >= self._next[ids] - 1e-9)
               & np.all(np.isfinite(s), axis=1))
        if due.any():
            self._decide(t, s[due], ids[due])
        dep = self._held[ids]
        return np.where(np.isfinite(dep), dep, lo)

    def _decide(self, t, s, ids):
        t0 = time.perf_counter()
        cand = self._candidates(s[:, 2])
        scores = _score_batch(s, cand, self.wind, self.parameters, self.distribution,
                              self.regions, self.z_inf_m, self.vehicle, self.atmosphere,
                              self.time_step_s, self._sps, self.sensor_rate_hz)
        j, found = self._best(cand, scores)
        rows = np.arange(len(s))
        z = cand[rows, j]
        if not found.all():
            self.warnings.append(f"t = {t:g} s: {int((~found).sum())} drop(s) had no candidate "
                                 "that could be scored; keeping the held decision or the "
                                 "middle of the window")
            held_z = self._zt[ids]
            mid = 0.5 * (self.z_min_m + self.z_max_m)
            z = np.where(found, z, np.where(np.isfinite(held_z), held_z, mid))
        self._zt[ids] = z
        self._held[ids] = z + self.z_inf_m
        self._next[ids] = t + self.decide_every_s
        keep = np.isfinite(cand[0]) & np.isfinite(scores[0])
        self.last_scores = (cand[0][keep].copy(), scores[0][keep].copy())
        self.cost["decisions"] += len(s)
        self.cost["simulations"] += int(np.isfinite(scores).sum()) * self.draws + len(s)
        self.cost["seconds"] += time.perf_counter() - t0
