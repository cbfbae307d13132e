"""What no transition policy can beat under the correlated wind error: a per-drop bound.

Any policy, causal or not, only chooses *when* the main opens: for drop ``i`` of a campaign its
impact is ``L_i(h)`` for the deployment altitude ``h`` it fires at, with ``h`` in the window
``[z_min + z_inf, z_max + z_inf]``.  Given every drop of a campaign flown at every ``h`` of a
grid over that window (fixed triggers on the campaign's own draws: the same release points,
parameters and truth wind profiles; :func:`airdrop.reproduce.oracle.fly_window` flies them for
a study), this module derives two bounds.

**Clairvoyant** (knows the whole truth): drop ``i`` lands no closer than ``min_h |L_i(h)|``.
Every quantile of the miss distance, CEP50 included, is at least that of these minima, and the
hits are at least the drops for which every ``h`` lands in the exclusion zone.

**Causal** (decides at ``h`` on what is known at ``h``): the exponential-kernel error
(:mod:`airdrop.montecarlo.wind_error`) is Markov in altitude, so below ``h`` it is
``e(h') = exp(-(h - h') / L) e(h) + I(h')`` with an innovation ``I`` independent of everything
above ``h``.  Split the impact into ``L_i(h) = c_i(h) + D_i(h)``, ``D_i(h)`` the drift the
innovation causes (weights: the time per metre of altitude, ``1 / v_main(h', C_d)`` under the
main at the drop's own C_d, ``t_inf / z_inf`` over the inflation): ``D`` is isotropic Gaussian,
std ``s_i(h)`` per component, independent of ``c_i(h)``.  Even an oracle that knows the drop's
C_d, wind scale and direction and the error ``e(h)`` exactly lands within ``r`` of the target
with probability at most ``p_i(h, r) = P(|c_i(h) + D| < r)`` (a Rice distribution) when it
fires at ``h``.  For any stopping rule ``tau``, ``P(miss < r) = E[p_i(tau, r)] <=
E[max_h p_i(h, r)]``, so over the campaign

    F*(r) = mean_i max_h p_i(h, r)

bounds the expected fraction of impacts within ``r`` of *every* causal policy, and the radius
where ``F* = 1/2`` bounds its CEP50 (in expectation; the campaign's own fraction scatters about
that by ``sqrt(F (1 - F) / n)``).  Likewise ``sum_i min_h P(c_i(h) + D in zone)`` bounds its
expected exclusion hits.  The oracle knows more than any onboard policy (C_d, the exact wind),
so the bounds are loose in its favour; the approximations (the drift weights, the grid of
``h``) are a few metres (``D``'s weights against the simulator: the lag under the main is
~1 s).
"""

from __future__ import annotations

import numpy as np
from scipy import stats

from ..vehicle import steady_descent_rate

#: Altitude step of the deployment grid [m] (the learning policy's candidate step).
GRID_STEP_M = 8.0
#: Altitude step of the drift weights [m].
WEIGHT_STEP_M = 5.0


def deployment_grid(lo_m: float, hi_m: float, step_m: float = GRID_STEP_M) -> np.ndarray:
    """Trigger altitudes [m] from ``lo_m`` to ``hi_m`` every ``step_m``, ``hi_m`` included."""
    h = np.arange(lo_m, hi_m + 1e-9, step_m)
    if h[-1] < hi_m - 1e-9:
        h = np.append(h, hi_m)
    return h


def drift_weights(vehicle, atmosphere, z_inf_m, inflation_time_s, deployed, cd, grid):
    """Time per metre of altitude [s m-1] on ``grid`` (G,) [m] below each deployment altitude
    ``deployed`` (n, K) [m], times the grid step: ``(n, K, G)``.

    The main's steady rate (Eq. (31)) at the drop's own C_d ``cd`` (n,) below ``deployed -
    z_inf_m``, ``inflation_time_s / z_inf_m`` over the inflation, 0 above.
    """
    inv_main = 1.0 / steady_descent_rate(vehicle.main, vehicle.mass_kg, grid[None, :],
                                         atmosphere, np.asarray(cd)[:, None])     # (n, G)
    below = grid[None, None, :] <= (deployed[..., None] - z_inf_m)
    infl = (~below) & (grid[None, None, :] <= deployed[..., None])
    w = (np.where(below, inv_main[:, None, :], 0.0)
         + np.where(infl, inflation_time_s / z_inf_m, 0.0))
    return w * (grid[1] - grid[0])


def unseen_drift(model, release_altitude_m, seed, deployed, cd, *, vehicle, atmosphere,
                 z_inf_m, inflation_time_s, step_m: float = WEIGHT_STEP_M):
    """The innovation's drift ``D_i(h)`` as flown and its std per component ``s_i(h)``.

    Parameters
    ----------
    model : WindErrorModel
        The campaign's correlated error (exponential kernel, ``length_m``, ``sigma_ms``).
    release_altitude_m : float
        Top of its profiles [m].
    seed : int
        The campaign's seed (the profiles of runs ``0 .. n-1``).
    deployed : (n, K) ndarray
        Deployment altitudes as flown [m].
    cd : (n,) ndarray
        The drops' main C_d.
    vehicle, atmosphere, z_inf_m, inflation_time_s
        The drop model: the drift weights (:func:`drift_weights`).
    step_m : float
        Altitude step of the weights [m].

    Returns
    -------
    D : (n, K, 2) ndarray
        Drift [m] the error below each deployment altitude causes beyond what its value there
        predicts (module docstring).
    s : (n, K) ndarray
        Std of each component of ``D`` [m] over the innovation.
    """
    n = deployed.shape[0]
    lv = model.levels(release_altitude_m)
    prof = model.profiles(np.arange(n), release_altitude_m, seed)               # (n, nh, 2)
    grid = np.arange(0.5 * step_m, float(np.nanmax(deployed)) + step_m, step_m)
    L, s2 = model.length_m, model.sigma_ms ** 2
    e = np.stack([np.stack([np.interp(grid, lv, p[:, c]) for c in range(2)], axis=-1)
                  for p in prof])                                                # (n, G, 2)
    e_dep = np.stack([np.stack([np.interp(deployed[i], lv, prof[i, :, c]) for c in range(2)],
                               axis=-1) for i in range(n)])                     # (n, K, 2)
    w = drift_weights(vehicle, atmosphere, z_inf_m, inflation_time_s, deployed, cd, grid)
    a = np.exp(-np.clip(deployed[..., None] - grid[None, None, :], 0.0, None) / L)
    D = np.einsum("nkg,ngc->nkc", w, e) - np.einsum("nkg,nkg->nk", w, a)[..., None] * e_dep
    K = np.exp(-np.abs(grid[:, None] - grid[None, :]) / L)
    wK = np.einsum("nkg,gh->nkh", w, K)
    var = s2 * (np.einsum("nkh,nkh->nk", wK, w) - np.einsum("nkg,nkg->nk", w, a) ** 2)
    return D, np.sqrt(np.maximum(var, 0.0))


def within_probability(c, s, r):
    """``P(|c + D| < r)`` for ``D`` isotropic normal of std ``s`` per component (Rice CDF)."""
    nu = np.hypot(c[..., 0], c[..., 1])
    return stats.rice.cdf(r / s, nu / s)


def zone_probability(c, s, bounds):
    """``P(c + D in rectangle)``, ``bounds = (x_min, x_max, y_min, y_max)``."""
    x0, x1, y0, y1 = bounds
    px = stats.norm.cdf((x1 - c[..., 0]) / s) - stats.norm.cdf((x0 - c[..., 0]) / s)
    py = stats.norm.cdf((y1 - c[..., 1]) / s) - stats.norm.cdf((y0 - c[..., 1]) / s)
    return px * py


def causal_fraction_within(c, s, r) -> float:
    """``F*(r)``: bound on the expected fraction of impacts within ``r`` [m]."""
    return float(np.mean(np.max(within_probability(c, s, r), axis=1)))


def causal_cep50(c, s, *, tol_m: float = 0.05) -> float:
    """The radius [m] where ``F*`` reaches 1/2 (bisection): no causal policy's expected
    fraction within a smaller radius reaches one half."""
    lo, hi = 0.0, float(np.max(np.hypot(c[..., 0], c[..., 1])) + 10.0 * np.max(s))
    while hi - lo > tol_m:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if causal_fraction_within(c, s, mid) < 0.5 else (lo, mid)
    return 0.5 * (lo + hi)


def per_drop_bounds(grid_m, impacts_xy, target_xy, D, s, *, step_m: float = GRID_STEP_M,
                    exclusion=None, reference_cep50_m=None, cut=None) -> dict:
    """Both bounds from a campaign flown at every deployment altitude (module docstring).

    Parameters
    ----------
    grid_m : (K,) ndarray
        The trigger altitudes [m] (:func:`deployment_grid`), every ``step_m`` [m].
    impacts_xy : (n, K, 2) ndarray
        Each drop's impact at each trigger altitude [m].
    target_xy : (2,)
        Target [m].
    D, s : ndarray
        :func:`unseen_drift` of the same flights.
    exclusion : (x_min, x_max, y_min, y_max), optional
        A rectangular exclusion zone [m]: the hit bounds too.
    reference_cep50_m, cut : float, optional
        The thesis policy's CEP50 [m] and a target cut: ``F*`` at ``(1 - cut) * reference``
        is reported, with its binomial scatter over the campaign's runs.

    Returns
    -------
    dict
        ``runs``, ``deployment_grid_m`` (first, last, step), ``unseen_drift_std_m`` (min,
        median, max), ``clairvoyant_cep50_m``, ``causal_cep50_m``; with the reference,
        ``target_cep50_m``, ``causal_fraction_within_target`` and its ``_sd``; with the
        exclusion, ``clairvoyant_hits`` and ``causal_hits`` (expected).
    """
    h, xy = np.asarray(grid_m, float), np.asarray(impacts_xy, float)
    t = np.asarray(target_xy, float)
    miss = xy - t
    c = miss - D
    n = miss.shape[0]
    dist = np.hypot(miss[..., 0], miss[..., 1])
    out = {"runs": int(n), "deployment_grid_m": [float(h[0]), float(h[-1]), float(step_m)],
           "unseen_drift_std_m": {"min": float(s.min()), "median": float(np.median(s)),
                                  "max": float(s.max())},
           "clairvoyant_cep50_m": float(np.median(dist.min(axis=1))),
           "causal_cep50_m": causal_cep50(c, s)}
    if reference_cep50_m is not None and cut is not None:
        r = (1.0 - cut) * float(reference_cep50_m)
        f = causal_fraction_within(c, s, r)
        out["target_cep50_m"] = r
        out["causal_fraction_within_target"] = f
        out["causal_fraction_within_target_sd"] = float(np.sqrt(f * (1.0 - f) / n))
    if exclusion is not None:
        x0, x1, y0, y1 = exclusion
        inside = (xy[..., 0] >= x0) & (xy[..., 0] <= x1) & (xy[..., 1] >= y0) & (xy[..., 1] <= y1)
        out["clairvoyant_hits"] = int(np.all(inside, axis=1).sum())
        out["causal_hits"] = float(np.sum(np.min(zone_probability(c + t, s, exclusion),
                                                 axis=1)))
    return out


__all__ = ["GRID_STEP_M", "WEIGHT_STEP_M", "deployment_grid", "drift_weights", "unseen_drift",
           "within_probability", "zone_probability", "causal_fraction_within", "causal_cep50",
           "per_drop_bounds"]
