"""Boundary-value problem of Eq. (30): the start point at z_t,max that lands on a target.

For each sample find ``(x0, y0)`` at the start altitude such that the main-canopy descent (start
velocity = local perturbed wind, vertical speed Eq. 31) with the sample's parameters lands on the
sample's desired impact point.

:func:`solve_fast` is the batched solver of this package: the first shot starts at the target and
is corrected with the identity Jacobian (exact for winds that do not vary horizontally, where the
trajectory only translates); later corrections are quasi-Newton steps with a per-sample Broyden
Jacobian (no extra descents), and after ``FD_AFTER`` shots Newton steps with a Jacobian from
batched forward differences (two extra descents per unconverged sample), all through the numba
kernel of :mod:`airdrop.core.descent`.  The Newton step is safeguarded: capped at a few times the miss,
and halved (from the last accepted point) whenever a shot misses by more than that point did or
leaves the wind data.  ``iterations`` counts shots, as the thesis's tables do; the
Jacobian's descents are counted in ``evaluations``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..descent import descend_main
from ..errors import InputError, positive
from ..uncertainty import Parameters


@dataclass
class BVPResult:
    """Per-sample BVP solution.

    Attributes
    ----------
    start_xy : ndarray (N, 2)
        Start positions at the top altitude [m].
    converged : ndarray of bool (N,)
    iterations : ndarray of int (N,)
        Shots fired for the sample.
    miss_m : ndarray (N,)
        Distance from the last shot's impact to the target [m].
    liouville_integral : ndarray (N,)
        SLE integral of the final trajectory (see :class:`airdrop.descent.MainDescent`).
    left_wind : ndarray of bool (N,)
        Samples whose descent left the wind data.
    evaluations : int
        Trajectory integrations in total (shots plus Jacobian).
    seconds : float
    solver : str
    """

    start_xy: np.ndarray
    converged: np.ndarray
    iterations: np.ndarray
    miss_m: np.ndarray
    liouville_integral: np.ndarray
    left_wind: np.ndarray
    evaluations: int
    seconds: float
    solver: str

    def summary(self) -> dict:
        n = self.converged.size
        return {"runs": n, "not_converged": int((~self.converged).sum()),
                "mean_iterations": float(self.iterations.mean()) if n else 0.0,
                "mean_miss_m": float(np.mean(self.miss_m[self.converged])) if
                self.converged.any() else float("nan"),
                "seconds_per_solve": self.seconds / max(n, 1)}


#: Shot after which the Broyden Jacobian gives way to forward differences.
FD_AFTER = 8


def _solve2(j, f):
    """Solve the 2x2 systems ``j x = f`` (falls back to ``x = f`` where ``j`` is singular)."""
    det = j[:, 0, 0] * j[:, 1, 1] - j[:, 0, 1] * j[:, 1, 0]
    bad = ~(np.abs(det) > 1e-6)
    det = np.where(bad, 1.0, det)
    x = np.column_stack([(j[:, 1, 1] * f[:, 0] - j[:, 0, 1] * f[:, 1]) / det,
                         (-j[:, 1, 0] * f[:, 0] + j[:, 0, 0] * f[:, 1]) / det])
    x[bad] = f[bad]
    return x


def self_jacobian_step(s, idx, err, base, parameters, wind, top, h, kw):
    """Newton step ``J^-1 err`` with a forward-difference Jacobian at ``s[idx]``."""
    par = parameters.take(idx)
    dx = descend_main(s[idx, 0] + h, s[idx, 1], top, wind, parameters=par, **kw)
    dy = descend_main(s[idx, 0], s[idx, 1] + h, top, wind, parameters=par, **kw)
    j11 = (dx.impact_xy[:, 0] - base[:, 0]) / h
    j21 = (dx.impact_xy[:, 1] - base[:, 1]) / h
    j12 = (dy.impact_xy[:, 0] - base[:, 0]) / h
    j22 = (dy.impact_xy[:, 1] - base[:, 1]) / h
    det = j11 * j22 - j12 * j21
    bad = ~(np.abs(det) > 1e-6) | (dx.status == 2) | (dy.status == 2)
    det = np.where(bad, 1.0, det)
    step = np.column_stack([(j22 * err[:, 0] - j12 * err[:, 1]) / det,
                            (-j21 * err[:, 0] + j11 * err[:, 1]) / det])
    step[bad] = err[bad]
    return step


def solve_fast(targets_xy, parameters: Parameters, wind, top_altitude_m: float, vehicle=None, *,
               step_m: float = 4.0, atmosphere=None, tol_m: float = 1e-3,
               max_iterations: int = 20, fd_step_m: float = 1.0) -> BVPResult:
    """Solve the BVPs of all samples at once (see the module docstring).

    Parameters
    ----------
    targets_xy : array_like (N, 2)
        Desired impact points [m].
    parameters : Parameters
        Per-sample C_d and wind perturbation.
    wind : WindField
    top_altitude_m : float
        z_t,max [m].
    tol_m : float
        Converged when the impact is within this distance of the target [m].
    """
    t0 = time.perf_counter()
    tgt = np.asarray(targets_xy, float)
    n = tgt.shape[0]
    if len(parameters) != n:
        raise InputError("parameters", len(parameters), f"must match the {n} targets")
    positive("tol_m", tol_m)
    translation_invariant = wind.x_m.size == 1 and wind.y_m.size == 1
    kw = dict(vehicle=vehicle, step_m=step_m, atmosphere=atmosphere, on_outside="flag")
    s = tgt.copy()
    iters = np.zeros(n, dtype=np.int64)
    conv = np.zeros(n, dtype=bool)
    miss = np.full(n, np.inf)
    trace = np.full(n, np.nan)
    left = np.zeros(n, dtype=bool)
    # safeguard: the last accepted point, its miss and the step taken from it; a shot that
    # misses by more than the last accepted one (or leaves the wind) halves that step
    s_ok = s.copy()
    miss_ok = np.full(n, np.inf)
    step_ok = np.zeros((n, 2))
    err_ok = np.zeros((n, 2))
    jac = np.broadcast_to(np.eye(2), (n, 2, 2)).copy()  # Broyden estimate per sample
    active = np.arange(n)
    evals = 0
    for it in range(1, max_iterations + 1):
        if active.size == 0:
            break
        par = parameters.take(active)
        d = descend_main(s[active, 0], s[active, 1], top_altitude_m, wind, parameters=par, **kw)
        evals += active.size
        iters[active] += 1
        out = d.status == 2
        err = d.impact_xy - tgt[active]
        m_new = np.where(out, np.inf, np.hypot(err[:, 0], err[:, 1]))
        worse = (m_new >= miss_ok[active]) & np.isfinite(miss_ok[active])
        if it == 1:
            left[active[out]] = True  # the target itself starts outside the wind: a real error
            keep0 = ~out
            active, err, m_new, worse, d_keep = active[keep0], err[keep0], m_new[keep0], \
                worse[keep0], keep0
        else:
            d_keep = np.ones(active.size, dtype=bool)
        good = ~worse
        ia = active[good]
        miss[ia] = m_new[good]
        trace[ia] = d.liouville_integral[d_keep][good]
        done = good & (m_new < tol_m)
        conv[active[done]] = True
        # backtrack the worse ones: halve the step from the last accepted point
        ib = active[worse]
        step_ok[ib] *= 0.5
        s[ib] = s_ok[ib] - step_ok[ib]
        # new Newton steps from the improved ones
        improve = good & ~done
        active_new = active[improve]
        err_new = err[improve]
        if it == max_iterations:
            break
        if active_new.size:
            if it > 1 and not translation_invariant:
                # Broyden's update from the secant between the last two accepted shots
                ds = s[active_new] - s_ok[active_new]
                df = err_new - err_ok[active_new]
                jd = np.einsum("nij,nj->ni", jac[active_new], ds)
                den = np.maximum((ds * ds).sum(axis=1), 1e-300)
                jac[active_new] += (df - jd)[:, :, None] * ds[:, None, :] / den[:, None, None]
            s_ok[active_new] = s[active_new]
            miss_ok[active_new] = m_new[improve]
            err_ok[active_new] = err_new
            if it == 1 or translation_invariant:
                step = err_new
            elif it < FD_AFTER:
                step = _solve2(jac[active_new], err_new)
            else:
                step = self_jacobian_step(s, active_new, err_new, d.impact_xy[d_keep][improve],
                                          parameters, wind, top_altitude_m, fd_step_m, kw)
                evals += 2 * active_new.size
            # a Newton step much longer than the miss signals a poor Jacobian: cap it
            norm = np.hypot(step[:, 0], step[:, 1])
            cap = 4.0 * m_new[improve] + 10.0
            step *= np.minimum(1.0, cap / np.maximum(norm, 1e-300))[:, None]
            step_ok[active_new] = step
            s[active_new] = s_ok[active_new] - step
        active = np.concatenate([active_new, ib])
        active.sort()
    miss[~np.isfinite(miss)] = np.inf
    return BVPResult(s, conv, iters, miss, trace, left, int(evals),
                     time.perf_counter() - t0, "fast")
