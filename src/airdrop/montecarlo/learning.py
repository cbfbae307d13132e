"""Build the learning transition policy (:mod:`airdrop.onboard.learning`) for a campaign: its
prior is the campaign's own error model, its ground map the planner's desired distribution."""

from __future__ import annotations

import numpy as np

from ..distributions import ImpactDistribution
from ..errors import InputError
from ..onboard import DrogueParams, OnboardConfig
from ..onboard.estimator import EstimatorConfig
from ..onboard.learning import GroundMap, LearningConfig, LearningPolicy
from ..uncertainty import Uncertainty
from ..vehicle import Vehicle

#: Measurement noise the filter assumes when the campaign's sensors are perfect [m s-1].
MIN_VELOCITY_NOISE_MPS = 0.05


def _std(law) -> float:
    return float(law.frozen().std())


def ground_map(distribution: ImpactDistribution, step_m: float = 5.0,
               exclusion_penalty: float = 0.0) -> GroundMap:
    """phi_PI on a grid over the distribution's support box (plus one step).

    ``exclusion_penalty`` (>= 0, a fraction of the map's peak): the value inside the
    distribution's exclusion zones is ``-exclusion_penalty * max(phi_PI)`` instead of 0, so an
    expected-value decision weighs a landing in a zone as worse than one outside the support
    (0: the thesis's phi_PI = 0 there)."""
    if not float(exclusion_penalty) >= 0.0:
        raise InputError("montecarlo.learning_exclusion_penalty", exclusion_penalty,
                         "must be >= 0")
    x0, x1, y0, y1 = distribution.bounds()
    gm = GroundMap.from_function(distribution.pdf, (x0 - step_m, x1 + step_m),
                                 (y0 - step_m, y1 + step_m), step_m)
    if not exclusion_penalty or not distribution.exclusions:
        return gm
    nx, ny = gm.values.shape
    X, Y = np.meshgrid(gm.x0_m + gm.dx_m * np.arange(nx), gm.y0_m + gm.dy_m * np.arange(ny),
                       indexing="ij")
    inside = np.zeros(X.shape, bool)
    for r in distribution.exclusions:
        inside |= r.contains(X.ravel(), Y.ravel()).reshape(X.shape)
    v = np.where(inside, -float(exclusion_penalty) * float(gm.values.max()), gm.values)
    return GroundMap(gm.x0_m, gm.y0_m, gm.dx_m, gm.dy_m, v)


def learning_config(base: OnboardConfig, distribution: ImpactDistribution, vehicle: Vehicle,
                    uncertainty: Uncertainty, perturb, wind_error=None, *,
                    estimate: bool = True, draws: int = 64, seed: int = 0,
                    exclusion_penalty: float = 0.0) -> LearningConfig:
    """A :class:`LearningConfig` whose prior matches what the campaign draws.

    Parameters
    ----------
    base : OnboardConfig
        The thesis optimizer's config (fallback, window, z_inf, forecast wind).
    distribution : ImpactDistribution
    vehicle : Vehicle
    uncertainty : Uncertainty
        The campaign's laws; only the parameters in ``perturb`` are uncertain to the policy.
    perturb : sequence of str
    wind_error : WindErrorModel, optional
        The truth model: its ``sigma_ms``/``length_m`` (correlated), whether the uniform part is
        kept, and its sensor noise.
    exclusion_penalty : float
        See :func:`ground_map` (0: phi_PI = 0 in the exclusion zones, as the thesis).
    """
    perturb = set(perturb)
    uniform = wind_error is None or wind_error.on_top_of_uniform
    correlated = wind_error is not None and wind_error.adds_profile
    noise = max(MIN_VELOCITY_NOISE_MPS,
                wind_error.sensor_velocity_noise_ms if wind_error is not None else 0.0)
    est = EstimatorConfig(
        sigma_scale=_std(uncertainty.wind_magnitude_scale)
        if uniform and "wind_magnitude_scale" in perturb else 0.0,
        sigma_direction_rad=_std(uncertainty.wind_direction_offset_rad)
        if uniform and "wind_direction_offset_rad" in perturb else 0.0,
        sigma_ms=wind_error.sigma_ms if correlated else 0.0,
        length_m=wind_error.length_m if correlated else 1000.0,
        velocity_noise_ms=noise)
    main = DrogueParams(vehicle.mass_kg, vehicle.main.drag_coefficient, vehicle.main.radius_m,
                        0.0)
    sigma_cd = _std(uncertainty.main_drag_coefficient) if "main_drag_coefficient" in perturb \
        else 0.0
    top = float(np.clip(base.max_altitude_m, base.z_max_m + base.z_inf_m + 100.0, 12000.0))
    return LearningConfig(base, ground_map(distribution, exclusion_penalty=exclusion_penalty),
                          main, sigma_cd, est,
                          estimate=estimate, draws=draws, grid_top_m=min(top, 8000.0),
                          seed=seed)


def learning_policy(*args, **kwargs) -> LearningPolicy:
    """:class:`LearningPolicy` on :func:`learning_config` (same arguments)."""
    return LearningPolicy(learning_config(*args, **kwargs))


def time_learning_update(base: OnboardConfig, distribution: ImpactDistribution, history,
                         vehicle: Vehicle | None = None) -> dict:
    """Wall time of one :class:`LearningPolicy` update of one drop (estimation, and a decision
    at every update: ``decide_every_s = 0``, the worst case) along a simulated drogue descent
    ``history`` (one run of ``simulate(..., record_history=True).history`` at 0.1 s steps, every
    row an update).

    Returns ``{"median_ms", "max_ms", "cpu_median_ms", "updates"}`` over the updates at which
    it decides (wall time, and this thread's CPU time: on a shared, loaded machine the wall
    time includes waiting for a core).
    """
    import time
    from dataclasses import replace

    vehicle = vehicle or Vehicle()
    cfg = replace(learning_config(base, distribution, vehicle, Uncertainty.appendix_b(),
                                  ("main_drag_coefficient", "wind_magnitude_scale")),
                  decide_every_s=0.0)
    pol = LearningPolicy(cfg)
    ok = np.isfinite(history.time_s.values) & (history.phase.values == 0)
    rows = np.flatnonzero(ok)
    cols = ("x_m", "y_m", "altitude_m", "vx_ms", "vy_ms", "vh_ms")
    data = {c: history[c].values for c in cols + ("time_s",)}
    times, cpu = [], []
    for r in rows:
        s = np.array([[float(data[c][r]) for c in cols]])
        before = pol.decisions
        t0, c0 = time.perf_counter(), time.thread_time()
        pol.transition_altitude(float(data["time_s"][r]), s, np.zeros(1, np.int64))
        dt, dc = time.perf_counter() - t0, time.thread_time() - c0
        if pol.decisions > before:
            times.append(dt)
            cpu.append(dc)
    times, cpu = np.asarray(times) * 1e3, np.asarray(cpu) * 1e3
    nan = float("nan")
    return {"median_ms": float(np.median(times)) if times.size else nan,
            "max_ms": float(times.max()) if times.size else nan,
            "cpu_median_ms": float(np.median(cpu)) if cpu.size else nan,
            "updates": int(times.size)}

