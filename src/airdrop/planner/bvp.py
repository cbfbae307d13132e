"""Boundary-value problem of Eq. (30): the start point at z_t,max that lands on a target.

For each sample find ``(x0, y0)`` at the start altitude such that the main-canopy descent (start
velocity = local perturbed wind, vertical speed Eq. 31) with the sample's parameters lands on the
sample's desired impact point.

:func:`solve_fast` is the batched solver of this package.  In a translation-invariant wind the
first shot starts at the target and
is corrected with the identity Jacobian, which is exact for winds that do not vary horizontally
(the trajectory only translates: 2 shots).  Elsewhere the first shot starts from
:func:`drift_guess` (the quasi-steady drift with the vertical wind and the canopy's lag behind
the wind, :mod:`airdrop.core.drift`), and the first correction is a quasi-Newton step with that
march's own Jacobian (no extra descent; on smooth fields it is within about 1e-3 of the
descent's, so the second shot usually converges); later ones are quasi-Newton steps with the
Jacobian updated by Broyden's rule.  Safeguards: a step is capped at a few times the miss; a
quasi-Newton step that makes the miss worse is replaced by a Newton step with a fresh
forward-difference Jacobian (two extra descents) from the last accepted point, and a fresh Newton
step that does is halved.  All descents run batched through the numba kernel of
:mod:`airdrop.core.descent`.  ``iterations`` counts shots, as the thesis's tables do; the
Jacobian's descents are counted in ``evaluations``.

A sample converges on the shot that lands within ``tol_m`` of its target; that shot's trajectory
is the one the slices bin, so :func:`solve_fast` can also take the slices' bounding boxes from
the converging shots (``bounds_levels``) instead of a separate descent.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..atmosphere import ThesisAtmosphere
from ..core import descent as kernel
from ..core.drift import drift_up
from ..core.dynamics import G0
from ..core.wind_interp import wind_at_points
from ..descent import descend_main
from ..errors import InputError, positive
from ..uncertainty import Parameters
from ..vehicle import Vehicle, steady_descent_rate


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
    slice_bounds : ndarray (L, 4) or None
        With ``bounds_levels`` (:func:`solve_fast`): per slice level the bounding box
        ``(x min, x max, y min, y max)`` of the converged trajectories with positive mass [m]
        (``+-inf`` where there are none).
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
    slice_bounds: np.ndarray | None = None

    def summary(self) -> dict:
        n = self.converged.size
        return {"runs": n, "not_converged": int((~self.converged).sum()),
                "mean_iterations": float(self.iterations.mean()) if n else 0.0,
                "mean_miss_m": float(np.mean(self.miss_m[self.converged])) if
                self.converged.any() else float("nan"),
                "seconds_per_solve": self.seconds / max(n, 1)}


def _rise_steps(top_altitude_m, step_m):
    """The top altitude ``h0`` [m], the number of equal steps of at most ``step_m`` [m] that
    rise to it from the ground and their height ``dh`` [m] (the guesses' upward march)."""
    h0 = positive("top_altitude_m", top_altitude_m)
    n_up = max(1, int(np.ceil(h0 / positive("guess_step_m", step_m) - 1e-9)))
    return h0, n_up, h0 / n_up


def quasi_steady_guess(targets_xy, parameters: Parameters, wind, top_altitude_m: float,
                       vehicle=None, *, atmosphere=None, step_m: float = 50.0,
                       local_rate: bool = True) -> np.ndarray:
    """Start points from stepping each target back up through its perturbed wind, (N, 2).

    The target rises to ``top_altitude_m`` in ``step_m`` steps, each moving it upwind by the
    horizontal wind (at the current point, mid-step altitude, edge values outside the data) times
    the step's time at the Eq. (31) descent rate: the local rate (``local_rate``), or the rate at
    the top altitude as the thesis's listing computes it before ``CalculateGuess``.
    """
    vehicle = vehicle or Vehicle()
    atmosphere = atmosphere or ThesisAtmosphere()
    tgt = np.asarray(targets_xy, float)
    h0, n_up, dh = _rise_steps(top_altitude_m, step_m)
    cd = parameters.main_drag_coefficient
    grid = wind.kernel_grid()._replace(clamp=True)  # a guess only needs a plausible wind
    cs = np.cos(parameters.wind_direction_offset_rad)
    sn = np.sin(parameters.wind_direction_offset_rad)
    sc = parameters.wind_magnitude_scale
    x = np.array(tgt[:, 0], dtype=float, order="C")
    y = np.array(tgt[:, 1], dtype=float, order="C")
    for k in range(n_up):
        h_mid = (k + 0.5) * dh
        rate = steady_descent_rate(vehicle.main, vehicle.mass_kg, h_mid if local_rate else h0,
                                   atmosphere, cd)
        w, _ = wind_at_points(grid, x, y, np.full(x.size, h_mid))
        dt = dh / np.asarray(rate, float)
        x = np.ascontiguousarray(x - sc * (cs * w[:, 0] - sn * w[:, 1]) * dt)
        y = np.ascontiguousarray(y - sc * (sn * w[:, 0] + cs * w[:, 1]) * dt)
    return np.column_stack([x, y])


#: Altitude step of :func:`drift_guess` [m] and the offset of its derivative marches [m].
DRIFT_STEP_M = 50.0
DRIFT_FD_M = 1.0


def drift_guess(targets_xy, parameters: Parameters, wind, top_altitude_m: float, vehicle=None, *,
                atmosphere=None, step_m: float = DRIFT_STEP_M) -> tuple:
    """Start points from the lagged quasi-steady drift, (N, 2), and their derivatives with
    respect to the targets, (N, 2, 2) (``[n, i, j] = d start_i / d target_j``).

    See :mod:`airdrop.core.drift`: the target rises in ``step_m`` steps through the sample's
    perturbed wind at the Eq. (31) rate less the vertical wind, and the canopy's lag behind the
    wind, ``tau = v_d (m + m_a) / (m g)`` (Eq. 12 linearized about the steady descent), shifts
    it by ``tau`` times each wind change met; the fall speed's lag behind the steady rate
    shortens the fall.  On the benchmark's 3D field the first shot from here lands within
    0.2 m (from the plain drift of :func:`quasi_steady_guess`: up to 31 m).
    """
    vehicle = vehicle or Vehicle()
    atmosphere = atmosphere or ThesisAtmosphere()
    tgt = np.asarray(targets_xy, float)
    h0, n_up, dh = _rise_steps(top_altitude_m, step_m)
    h_mid = (np.arange(n_up) + 0.5) * dh

    def unit_rate(h):            # Eq. (31) for C_d = 1 [m s-1]
        return np.asarray(steady_descent_rate(vehicle.main, vehicle.mass_kg, h, atmosphere, 1.0),
                          dtype=float)

    rate = np.ascontiguousarray(unit_rate(h_mid))
    m_a = vehicle.main.apparent_mass_kg(atmosphere.density(h_mid))
    tau = np.ascontiguousarray((vehicle.mass_kg + m_a) / (vehicle.mass_kg * G0), dtype=float)
    d_rate = (unit_rate(h_mid + 1.0) - unit_rate(h_mid - 1.0)) / 2.0     # per metre
    lag = np.ascontiguousarray(0.5 * tau * rate * d_rate)
    grid = wind.kernel_grid()._replace(clamp=True)  # a guess only needs a plausible wind
    lane = lambda a: np.array(a, dtype=float, order="C")  # noqa: E731 - one numba signature
    out = np.empty((tgt.shape[0], 6))
    drift_up(lane(tgt[:, 0]), lane(tgt[:, 1]), lane(parameters.main_drag_coefficient),
             lane(np.cos(parameters.wind_direction_offset_rad)),
             lane(np.sin(parameters.wind_direction_offset_rad)),
             lane(parameters.wind_magnitude_scale), float(dh), rate, tau, lag, grid,
             float(DRIFT_FD_M), out)
    return out[:, :2].copy(), out[:, 2:].reshape(-1, 2, 2).transpose(0, 2, 1).copy()


def _inverse2(g):
    """Inverses of the 2x2 matrices ``g`` (the identity where ``g`` is singular)."""
    det = g[:, 0, 0] * g[:, 1, 1] - g[:, 0, 1] * g[:, 1, 0]
    bad = ~(np.abs(det) > 1e-6)
    det = np.where(bad, 1.0, det)
    inv = np.stack([np.stack([g[:, 1, 1], -g[:, 0, 1]], axis=1),
                    np.stack([-g[:, 1, 0], g[:, 0, 0]], axis=1)], axis=1) / det[:, None, None]
    inv[bad] = np.eye(2)
    return inv


def _solve2(j, f):
    """Solve the 2x2 systems ``j x = f`` (falls back to ``x = f`` where ``j`` is singular)."""
    det = j[:, 0, 0] * j[:, 1, 1] - j[:, 0, 1] * j[:, 1, 0]
    bad = ~(np.abs(det) > 1e-6)
    det = np.where(bad, 1.0, det)
    x = np.column_stack([(j[:, 1, 1] * f[:, 0] - j[:, 0, 1] * f[:, 1]) / det,
                         (-j[:, 1, 0] * f[:, 0] + j[:, 0, 0] * f[:, 1]) / det])
    x[bad] = f[bad]
    return x


def _fd_jacobian(s, idx, base, parameters, wind, top, h, kw):
    """Forward-difference Jacobian d(impact)/d(start) at ``s[idx]`` (base impacts given)."""
    par = parameters.take(idx)
    dx = descend_main(s[idx, 0] + h, s[idx, 1], top, wind, parameters=par, **kw)
    dy = descend_main(s[idx, 0], s[idx, 1] + h, top, wind, parameters=par, **kw)
    j = np.empty((idx.size, 2, 2))
    j[:, :, 0] = (dx.impact_xy - base) / h
    j[:, :, 1] = (dy.impact_xy - base) / h
    bad = (dx.status == 2) | (dy.status == 2)
    j[bad] = np.eye(2)
    return j


def solve_fast(targets_xy, parameters: Parameters, wind, top_altitude_m: float, vehicle=None, *,
               step_m: float = 4.0, atmosphere=None, tol_m: float = 1e-3,
               max_iterations: int = 20, fd_step_m: float = 1.0,
               bounds_levels: tuple | None = None) -> BVPResult:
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
    bounds_levels : (int, int, array_like (N,)), optional
        ``(stride, n_slices, mass)``: also collect, on every ``stride``-th altitude step from the
        top, ``n_slices`` levels, the bounding box of the converging shots of the samples with
        ``mass > 0`` (``BVPResult.slice_bounds``; exact, as a separate descent of the converged
        starts at the same ``step_m`` would give).
    """
    t0 = time.perf_counter()
    tgt = np.asarray(targets_xy, float)
    n = tgt.shape[0]
    if len(parameters) != n:
        raise InputError("parameters", len(parameters), f"must match the {n} targets")
    positive("tol_m", tol_m)
    tol2 = float(tol_m) * float(tol_m)
    translation_invariant = wind.x_m.size == 1 and wind.y_m.size == 1
    kw = dict(vehicle=vehicle, step_m=step_m, atmosphere=atmosphere, on_outside="flag")
    jac = np.broadcast_to(np.eye(2), (n, 2, 2)).copy()
    if translation_invariant:
        s = tgt.copy()
    else:
        s, g = drift_guess(tgt, parameters, wind, top_altitude_m, vehicle, atmosphere=atmosphere)
        jac = _inverse2(g)
    bounds, slices_of = _bounds_collector(bounds_levels, tgt, tol2)
    st = _Shots.start(s, jac)
    active = np.arange(n)

    def fd_newton(idx):
        return _fd_newton(st, idx, parameters, wind, top_altitude_m, fd_step_m, kw)

    for it in range(1, max_iterations + 1):
        if active.size == 0:
            break
        d = descend_main(st.s[active, 0], st.s[active, 1], top_altitude_m, wind,
                         parameters=parameters.take(active), slices=slices_of(active), **kw)
        st.evals += active.size
        st.iters[active] += 1
        acc, better = _accept_shots(st, active, d, tgt, tol2, it, translation_invariant)
        if it == max_iterations:
            break
        active = _next_starts(st, active, acc, better, it, translation_invariant, fd_newton)
    s = np.where(np.isfinite(st.miss_ok)[:, None], st.s_ok, st.s)
    if bounds is not None:
        bounds = np.stack([bounds[..., 0].min(axis=0), bounds[..., 1].max(axis=0),
                           bounds[..., 2].min(axis=0), bounds[..., 3].max(axis=0)], axis=1)
    return BVPResult(s, st.conv, st.iters, st.miss, st.trace, st.left, int(st.evals),
                     time.perf_counter() - t0, "fast", bounds)


def _bounds_collector(bounds_levels, tgt, tol2):
    """``(bounds, slices_of)`` for :func:`solve_fast`: the per-chunk bounding boxes (NCHUNK,
    n_slices, 4) the kernel fills (None without ``bounds_levels``) and the function giving the
    kernel's ``slices`` argument for the lanes ``idx`` (the converged-lanes bounds mode)."""
    if bounds_levels is None:
        def slices_of(idx):
            return None
        return None, slices_of
    stride, n_slices, mass = bounds_levels
    mass = np.asarray(mass, float)
    bounds = np.empty((kernel.NCHUNK, int(n_slices), 4))
    bounds[..., 0::2] = np.inf
    bounds[..., 1::2] = -np.inf
    z1 = np.zeros(1)
    dummy = np.zeros((1, 1, 1, 1))
    limit = np.array([tol2])

    def slices_of(idx):
        # the converged-lanes bounds mode: targets in the x_lo / y_lo slots, tol^2 in inv_dx
        return (kernel.MODE_BOUNDS_ACCEPTED, int(stride), int(n_slices),
                np.ascontiguousarray(mass[idx]), z1, z1,
                np.ascontiguousarray(tgt[idx, 0]), limit,
                np.ascontiguousarray(tgt[idx, 1]), z1, bounds, dummy, dummy, dummy)
    return bounds, slices_of


@dataclass
class _Shots:
    """Per-sample state of :func:`solve_fast`'s safeguarded quasi-Newton iteration.

    ``s`` (N, 2) the next starts to fly [m] and ``jac`` (N, 2, 2) the Jacobian estimates; the
    safeguards: the last accepted point ``s_ok`` (its miss [m], error and impact [m]), the last
    step taken from it and whether ``jac`` there is a fresh forward difference; the results:
    iterations, converged, miss [m], Liouville trace, left the wind data, descents flown.
    """

    s: np.ndarray
    jac: np.ndarray
    s_ok: np.ndarray
    miss_ok: np.ndarray
    err_ok: np.ndarray
    imp_ok: np.ndarray
    step_ok: np.ndarray
    fresh: np.ndarray
    iters: np.ndarray
    conv: np.ndarray
    miss: np.ndarray
    trace: np.ndarray
    left: np.ndarray
    evals: int = 0

    @classmethod
    def start(cls, s, jac):
        """Nothing flown yet from the starts ``s`` (N, 2) with Jacobians ``jac``."""
        n = s.shape[0]
        return cls(s=s, jac=jac, s_ok=s.copy(), miss_ok=np.full(n, np.inf),
                   err_ok=np.zeros((n, 2)), imp_ok=np.zeros((n, 2)), step_ok=np.zeros((n, 2)),
                   fresh=np.zeros(n, dtype=bool), iters=np.zeros(n, dtype=np.int64),
                   conv=np.zeros(n, dtype=bool), miss=np.full(n, np.inf),
                   trace=np.full(n, np.nan), left=np.zeros(n, dtype=bool))


def _fd_newton(st, idx, parameters, wind, top_altitude_m, fd_step_m, kw):
    """Forward-difference Jacobian at s_ok[idx] and the Newton step from there."""
    j = _fd_jacobian(st.s_ok, idx, st.imp_ok[idx], parameters, wind, top_altitude_m,
                     fd_step_m, kw)
    st.evals += 2 * idx.size
    st.jac[idx] = j
    st.fresh[idx] = True
    return _solve2(j, st.err_ok[idx])


def _accept_shots(st, active, d, tgt, tol2, it, translation_invariant):
    """Judge iteration ``it``'s shots ``d`` of the lanes ``active``: accept those that miss
    less than at their last accepted point (or converge), updating the Jacobian (Broyden) and
    the safeguards there; returns the accepted lanes and the mask ``better`` over ``active``."""
    out = d.status == 2
    if it == 1:
        st.left[active[out]] = True  # the start itself leaves the wind data: a real error
    err = d.impact_xy - tgt[active]
    m_new = np.where(out, np.inf, np.hypot(err[:, 0], err[:, 1]))
    # converged: the kernel's test of MODE_BOUNDS_ACCEPTED, term by term (NaN fails it)
    done = (err[:, 0] * err[:, 0] + err[:, 1] * err[:, 1] < tol2) & ~out
    better = (m_new < st.miss_ok[active]) | done
    if it == 1:
        better &= ~out
    acc = active[better]
    if not translation_invariant and it > 1:
        # Broyden's update of the Jacobian from the secant to the accepted shot
        ds = st.s[acc] - st.s_ok[acc]
        df = err[better] - st.err_ok[acc]
        jd = np.einsum("nij,nj->ni", st.jac[acc], ds)
        den = np.maximum((ds * ds).sum(axis=1), 1e-300)
        st.jac[acc] += (df - jd)[:, :, None] * ds[:, None, :] / den[:, None, None]
        st.fresh[acc] = False
    st.s_ok[acc] = st.s[acc]
    st.miss_ok[acc] = st.miss[acc] = m_new[better]
    st.err_ok[acc] = err[better]
    st.imp_ok[acc] = d.impact_xy[better]
    st.trace[acc] = d.liouville_integral[better]
    st.conv[active[done]] = True
    return acc, better


def _next_starts(st, active, acc, better, it, translation_invariant, fd_newton):
    """Set the next starts ``st.s``: a (capped) quasi-Newton step from each accepted lane not
    yet converged; for a rejected lane a fresh Newton step (``fd_newton``) in place of a
    quasi-Newton one, or half of a fresh one.  Returns the lanes to fly next, sorted."""
    go = acc[~st.conv[acc]]                   # accepted, not yet converged: next step
    worse = active[~better & (it > 1)]        # rejected: retreat towards s_ok
    if translation_invariant:
        step = st.err_ok[go]
    else:
        step = _solve2(st.jac[go], st.err_ok[go])
    # a quasi-Newton step that made things worse is replaced by a fresh Newton step; a
    # fresh Newton step that did is halved (a descent direction for the squared miss)
    redo = worse[~st.fresh[worse]] if worse.size else worse
    halve = worse[st.fresh[worse]] if worse.size else worse
    if redo.size:
        step_redo = fd_newton(redo)
    else:
        step_redo = np.zeros((0, 2))
    idx = np.concatenate([go, redo])
    steps = np.concatenate([step, step_redo])
    # a step much longer than the miss signals a poor Jacobian: cap it
    norm = np.hypot(steps[:, 0], steps[:, 1])
    cap = 4.0 * st.miss_ok[idx] + 10.0
    steps *= np.minimum(1.0, cap / np.maximum(norm, 1e-300))[:, None]
    st.step_ok[idx] = steps
    st.step_ok[halve] *= 0.5
    st.s[idx] = st.s_ok[idx] - st.step_ok[idx]
    st.s[halve] = st.s_ok[halve] - st.step_ok[halve]
    return np.sort(np.concatenate([idx, halve]))
