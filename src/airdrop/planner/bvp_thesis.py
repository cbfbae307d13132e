"""The thesis's two boundary-value solvers for Eq. (30): single shooting (SSM) and the modified
simple shooting method (MSSM), batched over samples.

Both solve the problem :func:`airdrop.planner.bvp.solve_fast` solves (find the start point
``(x0, y0)`` at ``z_t,max`` whose main-canopy descent, starting at the local perturbed wind and
the Eq. (31) rate, lands on the sample's target) and return the same :class:`BVPResult`.  They are
here to rerun the thesis's method comparison (Tables 3.1-3.4, :mod:`airdrop.planner.bvp_compare`);
the planner itself uses :func:`solve_fast`.

Every trajectory is integrated by :func:`airdrop.core.shooting.shoot`, the altitude-stepped RK4 of
:func:`airdrop.descent.descend_main` (same tables, same arithmetic) that can stop each sample at
its own level and at the first violation of the MSSM's bounds.  The per-sample algorithms below
are exactly the thesis's; the batching (one kernel call for all samples at the same stage of
their algorithm) does not change any sample's sequence of guesses.

Initial guess
-------------
The thesis (Method Comparison) starts both solvers from the same "good" guess, "generated for
every sample by coarsely stepping the ground impact position backwards through time to the start
altitude using the wind x and y components".  Its listing computes ``vterm`` (Eq. 31 at the drop
altitude) just before ``CalculateGuess``, whose code is not printed; :func:`coarse_guess`
therefore steps the target up to ``z_t,max`` in 50 m altitude steps through the sample's perturbed
horizontal wind at a descent speed of ``vterm`` with the sample's C_d.  As the real descent is
slower near the ground, the guess lands about 2.5 % of the drift short of the target (~20 m
for 7 m/s), which is what makes the SSM need the thesis's ~8-9 shots at lambda_0 = 0.3.

SSM (thesis "Single Shooting Method", steps 1-8)
------------------------------------------------
Shoot to the ground, ``(dx, dy) = impact - target``, ``e = dx^2 + dy^2``; stop when ``e < eps``
(``eps = tol_m^2``, so ``tol_m`` is a distance like the other solvers'); from the second shot on
multiply lambda by 1.05 when ``e`` decreased, divide it by 1.25 when it increased (the factors
of the listing's ``ModifiedNewtonMethod``; the text only says "by a small amount"), cap 2; next
guess ``s - lambda (dx, dy)`` (zeroth order); at most ``max_iterations`` (50) shots.

MSSM (thesis "Modified Simple Shooting Method", steps 1-8, and Appendix A)
------------------------------------------------------------------------
Altitude is the independent variable, the reference path is the constant target ``(x_d, y_d)``
and the bounds shrink linearly from a half-width of 10,000 m at ``z_t,max`` to 20 m at the ground
(the text and Fig. 3.6; the listing's ``FuncRefPath`` uses 5,000 m and 50 m).  A shot is
integrated until it leaves the bounds at ``z_violate`` (checked at every level above the ground,
as the listing checks each state before stepping) and then corrected by the listing's
``ModifiedNewtonMethod``: ``s <- s - lambda DF^-1 F`` with ``F`` the position at ``z_violate``
minus the target and ``DF`` the central-difference Jacobian (+-10 m, ``dropPerturbation``; four
integrations to ``z_violate``), lambda starting at 1 and adapted as above from the second
correction on, until ``|F| <= tol_m``; then a new shot.  Following the listing, an intermediate
correction routine gives up after 10 corrections (a new shot follows), while the final correction
at the ground (``z_violate = 0``, after a shot that stayed in bounds) switches from the first-
(Eq. 32) to the zeroth-order update (Eq. 33) after 10 corrections.  Shots and corrections count
as iterations (a shot that stays in bounds plus one correction is the thesis's ideal "2"), at most
``max_iterations`` (50) in all.  ``bounds=False`` gives the "No Bounds" variant of Table 3.4: the
first shot always reaches the ground and only the final correction runs.  A singular Jacobian
(``|det| <= 1e-6``) falls back to the zeroth-order step.

Counting: ``iterations`` as the thesis counts them; ``evaluations`` every trajectory integration
(shots, Jacobian and correction integrations, and the final verification descent by
:func:`airdrop.descent.descend_main` that gives ``miss_m``, ``liouville_integral`` and
``left_wind``).  A sample whose trajectory (or Jacobian perturbation) leaves the wind data stops
there, unconverged, with ``left_wind`` set.
"""

from __future__ import annotations

import time

import numpy as np

from ..atmosphere import ThesisAtmosphere
from ..core import shooting as kernel
from ..core.altitude_rk4 import MainSamples
from ..core.wind_interp import wind_at_points
from ..descent import altitude_levels, descend_main, main_tables, rk4_step_limit_m
from ..errors import InputError, positive
from ..uncertainty import Parameters
from ..vehicle import Vehicle, steady_descent_rate
from .bvp import BVPResult, quasi_steady_guess

#: MSSM bound half-width at z_t,max and at the ground [m] (thesis text, Fig. 3.6).
BOUND_TOP_M = 10_000.0
BOUND_GROUND_M = 20.0
#: The listing's FuncRefPath values (a, b), for reference.
LISTING_BOUND_TOP_M = 5_000.0
LISTING_BOUND_GROUND_M = 50.0
#: Corrections before the MSSM's correction routine gives up (intermediate) or drops the
#: Jacobian (final), listing ``totalAllowedNewtonIterations``.
NEWTON_FIRST_ORDER = 10
#: lambda adaptation of the listing.
LAMBDA_UP, LAMBDA_DOWN, LAMBDA_MAX = 1.05, 1.25, 2.0

_SHOOT, _CORRECT, _FINAL, _DONE = 0, 1, 2, 3

#: Sample-steps per kernel call (see :meth:`_Shooter.run`).
SAMPLE_STEPS_PER_CALL = 1_000_000


class _Shooter:
    """Tables and kernel calls for one BVP set (wind, vehicle, atmosphere, z_t,max, step)."""

    def __init__(self, targets, parameters, wind, top_altitude_m, vehicle, atmosphere, step_m,
                 bound_top_m, bound_ground_m):
        self.levels = altitude_levels(top_altitude_m, step_m)
        levels = self.levels
        self.nsteps = levels.size - 1
        # the tables and wind (planes for a 3D grid) descend_main takes: the same numbers
        self.tables, self.grid = main_tables(levels, wind, vehicle, atmosphere)
        self.point_grid = wind.kernel_grid()  # the start wind, at points
        self.dh = self.tables.step_m
        self.tgt = targets
        self.cd = parameters.main_drag_coefficient
        self.cos = np.cos(parameters.wind_direction_offset_rad)
        self.sin = np.sin(parameters.wind_direction_offset_rad)
        self.scale = parameters.wind_magnitude_scale
        limit = rk4_step_limit_m(self.tables.drag_per_m, self.cd)
        if self.dh > limit:
            raise InputError("step_m", step_m, f"must be <= {limit:.3g} m, the explicit RK4 "
                             "stability limit of the main canopy's velocity relaxation (see "
                             "airdrop.descent.rk4_step_limit_m)")
        self.vh0 = -np.asarray(steady_descent_rate(vehicle.main, vehicle.mass_kg, levels[0],
                                                   atmosphere, self.cd), float)
        self.bound_half = np.ascontiguousarray(
            bound_ground_m + (bound_top_m - bound_ground_m) * levels / levels[0])
        self.evaluations = 0

    def run(self, idx, xy, stop_level, check_bounds):
        """Integrate samples ``idx`` from start points ``xy`` (M, 2); returns ``out`` (M, 9)."""
        m = idx.size
        out = np.zeros((m, 9))
        if m == 0:
            return out
        self.evaluations += m
        x = _lane(xy[:, 0])
        y = _lane(xy[:, 1])
        w, inside = wind_at_points(self.point_grid, x, y, np.full(m, self.levels[0]))
        sc, cs, sn = self.scale[idx], self.cos[idx], self.sin[idx]
        vx = _lane(sc * (cs * w[:, 0] - sn * w[:, 1]))
        vy = _lane(sc * (sn * w[:, 0] + cs * w[:, 1]))
        vh0, cd = _lane(self.vh0[idx]), _lane(self.cd[idx])
        stop = _lane(np.broadcast_to(stop_level, (m,)), np.int64)
        check = _lane(np.broadcast_to(check_bounds, (m,)), np.bool_)
        rx, ry = _lane(self.tgt[idx, 0]), _lane(self.tgt[idx, 1])
        cs, sn, sc = _lane(cs), _lane(sn), _lane(sc)
        # in parts (samples are independent): Python sees Ctrl-C between the calls
        part = max(1, SAMPLE_STEPS_PER_CALL // max(1, self.nsteps))
        for a in range(0, m, part):
            b = min(m, a + part)
            kernel.shoot(MainSamples(x[a:b], y[a:b], vx[a:b], vy[a:b], vh0[a:b], cd[a:b],
                                     cs[a:b], sn[a:b], sc[a:b]), self.tables, self.grid,
                         kernel.ShootingStops(stop[a:b], check[a:b], rx[a:b], ry[a:b],
                                              self.bound_half), out[a:b])
        out[~inside, kernel.STATUS] = kernel.LEFT_WIND_DOMAIN
        # a runaway's last state is no position: NaN, so no solver step trusts it
        out[out[:, kernel.STATUS] == kernel.DIVERGED, :kernel.STATUS] = np.nan
        return out


def _lane(a, dtype=float):
    """A fresh, writable, contiguous copy: one numba signature for every call (a read-only or
    strided argument would compile the kernel again)."""
    return np.array(a, dtype=dtype, order="C", copy=True)


def coarse_guess(targets_xy, parameters: Parameters, wind, top_altitude_m: float,
                 vehicle: Vehicle | None = None, *, atmosphere=None,
                 step_m: float = 50.0) -> np.ndarray:
    """The thesis's "good" initial guess (see the module docstring), shape (N, 2): the target
    stepped up through the sample's perturbed wind at the Eq. (31) rate of the top altitude."""
    return quasi_steady_guess(targets_xy, parameters, wind, top_altitude_m, vehicle,
                              atmosphere=atmosphere, step_m=step_m, local_rate=False)


def _prepare(targets_xy, parameters, wind, top_altitude_m, vehicle, atmosphere, tol_m,
             max_iterations, initial_xy, guess_step_m):
    tgt = np.ascontiguousarray(np.asarray(targets_xy, float).reshape(-1, 2))
    n = tgt.shape[0]
    if len(parameters) != n:
        raise InputError("parameters", len(parameters), f"must match the {n} targets")
    positive("tol_m", tol_m)
    if int(max_iterations) < 1:
        raise InputError("max_iterations", max_iterations, "must be >= 1")
    vehicle = vehicle or Vehicle()
    atmosphere = atmosphere or ThesisAtmosphere()
    if initial_xy is None:
        s = coarse_guess(tgt, parameters, wind, top_altitude_m, vehicle, atmosphere=atmosphere,
                         step_m=guess_step_m)
    else:
        s = np.array(np.broadcast_to(np.asarray(initial_xy, float), (n, 2)))
    return tgt, n, vehicle, atmosphere, s


def _finish(s, tgt, conv, iters, left, evals, parameters, wind, top_altitude_m, vehicle,
            atmosphere, step_m, t0, solver):
    """Verification descent of the final start points (descend_main), then the result."""
    n = tgt.shape[0]
    miss = np.full(n, np.inf)
    sle = np.full(n, np.nan)
    _, inside = wind_at_points(wind.kernel_grid(), _lane(s[:, 0]),
                               _lane(s[:, 1]), np.full(n, float(top_altitude_m)))
    idx = np.flatnonzero(inside & np.all(np.isfinite(s), axis=1))
    left = left | ~inside
    if idx.size:
        d = descend_main(s[idx, 0], s[idx, 1], top_altitude_m, wind, vehicle,
                         parameters.take(idx), step_m=step_m, atmosphere=atmosphere,
                         on_outside="flag")
        evals += idx.size
        miss[idx] = np.hypot(*(d.impact_xy - tgt[idx]).T)
        sle[idx] = d.liouville_integral
        left[idx[d.status == kernel.LEFT_WIND_DOMAIN]] = True
    conv = conv & ~left & np.isfinite(miss)
    return BVPResult(s, conv, iters, miss, sle, left, int(evals), time.perf_counter() - t0,
                     solver)


def solve_ssm(targets_xy, parameters: Parameters, wind, top_altitude_m: float, vehicle=None, *,
              step_m: float = 4.0, atmosphere=None, tol_m: float = 1.0,
              max_iterations: int = 50, lam0: float = 0.3, initial_xy=None,
              guess_step_m: float = 50.0) -> BVPResult:
    """The thesis's single shooting method for all samples at once (see the module docstring).

    Parameters
    ----------
    targets_xy : array_like (N, 2)
        Desired impact points [m].
    parameters : Parameters
        Per-sample C_d and wind perturbation.
    wind : WindField
    top_altitude_m : float
        z_t,max [m].
    step_m : float
        Largest RK4 altitude step [m] (as :func:`airdrop.descent.descend_main`).
    tol_m : float
        Converged when ``dx^2 + dy^2 < tol_m^2`` at the ground.  The thesis does not print its
        epsilon; its average misses (0.72-0.85 m SSM) point to 1 m, the default.
    max_iterations : int
        Shots per sample (thesis: 50).
    lam0 : float
        Initial damping factor (thesis: 0.3).
    initial_xy : array_like (N, 2), optional
        First guesses; :func:`coarse_guess` by default.
    """
    t0 = time.perf_counter()
    tgt, n, vehicle, atmosphere, s = _prepare(targets_xy, parameters, wind, top_altitude_m,
                                              vehicle, atmosphere, tol_m, max_iterations,
                                              initial_xy, guess_step_m)
    positive("lam0", lam0)
    sh = _Shooter(tgt, parameters, wind, top_altitude_m, vehicle, atmosphere, step_m, 0.0, 0.0)
    eps = tol_m * tol_m
    lam = np.full(n, float(lam0))
    eprev = np.full(n, np.nan)
    iters = np.zeros(n, dtype=np.int64)
    conv = np.zeros(n, dtype=bool)
    left = np.zeros(n, dtype=bool)
    active = np.arange(n)
    for k in range(int(max_iterations)):
        if active.size == 0:
            break
        out = sh.run(active, s[active], sh.nsteps, False)
        iters[active] += 1
        gone = out[:, kernel.STATUS] == kernel.LEFT_WIND_DOMAIN
        left[active[gone]] = True
        d = out[:, :2] - tgt[active]
        e = d[:, 0] ** 2 + d[:, 1] ** 2
        done = (e < eps) & ~gone
        conv[active[done]] = True
        keep = ~done & ~gone
        if k == int(max_iterations) - 1:
            break
        a, d, e = active[keep], d[keep], e[keep]
        if k > 0:
            lam[a] = np.where(e > eprev[a], lam[a] / LAMBDA_DOWN,
                              np.where(e < eprev[a], lam[a] * LAMBDA_UP, lam[a]))
            lam[a] = np.minimum(lam[a], LAMBDA_MAX)
        eprev[a] = e
        s[a] -= lam[a, None] * d
        active = a
    return _finish(s, tgt, conv, iters, left, sh.evaluations, parameters, wind, top_altitude_m,
                   vehicle, atmosphere, step_m, t0, "ssm")


class _MssmState:
    """Per-sample state of the MSSM (the listing's variables, one lane per sample).

    Parameters
    ----------
    tgt : ndarray (N, 2)
        Targets [m].
    ground : int
        Level index of the ground (``_Shooter.nsteps``).
    lam0 : float
        Damping factor at the start of every correction routine.
    tol_m : float
        Distance [m] that ends a correction routine.
    """

    def __init__(self, tgt, ground, lam0, tol_m):
        n = tgt.shape[0]
        self.tgt, self.lam0, self.tol_m = tgt, lam0, tol_m
        self.phase = np.full(n, _SHOOT)
        self.stop = np.full(n, ground, dtype=np.int64)  # z_violate's level while correcting
        self.xf = np.zeros((n, 2))                      # position there for the current guess
        self.lam = np.full(n, float(lam0))
        self.eprev = np.zeros(n)
        self.cnt = np.zeros(n, dtype=np.int64)          # mNMCount of the correction routine
        self.dojac = np.ones(n, dtype=bool)
        self.first_order_phase = np.ones(n, dtype=bool)  # the listing's haveNotHitCheck
        self.total = np.zeros(n, dtype=np.int64)
        self.conv = np.zeros(n, dtype=bool)
        self.left = np.zeros(n, dtype=bool)

    def enter_correction(self, i, out_xy, level, final):
        """Start a correction routine at ``level`` (the final one at the ground where
        ``final``) for samples ``i`` whose shot reached ``out_xy`` there."""
        self.phase[i] = np.where(final, _FINAL, _CORRECT)
        self.stop[i] = level
        self.xf[i] = out_xy
        self.lam[i] = self.lam0
        self.cnt[i] = 0
        self.dojac[i] = True
        self.first_order_phase[i] = True
        # the routine's while test, before any step
        ok = np.hypot(*(out_xy - self.tgt[i]).T) <= self.tol_m
        self.conv[i[ok & final]] = True
        self.phase[i[ok & final]] = _DONE
        self.phase[i[ok & ~final]] = _SHOOT

    def drop_left(self, i, gone):
        """Samples ``i[gone]`` left the wind data: flag them and stop them."""
        self.left[i[gone]] = True
        self.phase[i[gone]] = _DONE


def _mssm_select(st, cap):
    """This round's samples: count the correction routines (give up / drop the Jacobian after
    10), stop those at ``cap`` iterations; returns the shooting and the correcting indices."""
    phase, total, cnt = st.phase, st.total, st.cnt
    cor = np.flatnonzero((phase == _CORRECT) | (phase == _FINAL))
    capped = cor[total[cor] >= cap]
    phase[capped] = _DONE
    cor = cor[total[cor] < cap]
    cnt[cor] += 1
    hit = cor[(cnt[cor] > NEWTON_FIRST_ORDER) & st.first_order_phase[cor]]
    st.first_order_phase[hit] = False
    st.dojac[hit[phase[hit] == _FINAL]] = False
    back = hit[phase[hit] == _CORRECT]
    cnt[back] = NEWTON_FIRST_ORDER
    phase[back] = _SHOOT
    cor = cor[phase[cor] != _SHOOT]
    sho = np.flatnonzero(phase == _SHOOT)
    capped = sho[total[sho] >= cap]
    phase[capped] = _DONE
    sho = sho[total[sho] < cap]
    return sho, cor


def _mssm_shoot(sh, st, s, sho, jac, offsets, bounds):
    """One kernel call: the shots ``sho`` (bounded, to the ground) and the four Jacobian
    integrations (start point +- ``offsets``, to z_violate) of ``jac``; returns their ends,
    (len(sho), 9) and (len(jac), 4, 9)."""
    ground = sh.nsteps
    lanes = np.concatenate([sho, np.repeat(jac, 4)])
    start = np.concatenate([s[sho], (s[jac][:, None, :] + offsets[None]).reshape(-1, 2)])
    stops = np.concatenate([np.full(sho.size, ground), np.repeat(st.stop[jac], 4)])
    checks = np.concatenate([np.full(sho.size, bounds), np.zeros(4 * jac.size, bool)])
    out = sh.run(lanes, start, stops, checks)
    return out[:sho.size], out[sho.size:].reshape(jac.size, 4, 9)


def _mssm_after_shots(st, sho, osh, ground):
    """Shots ``sho`` ended at ``osh``: a violation starts a correction routine at z_violate,
    the ground the final one."""
    st.total[sho] += 1
    gone = osh[:, kernel.STATUS] == kernel.LEFT_WIND_DOMAIN
    st.drop_left(sho, gone)
    viol = ~gone & (osh[:, kernel.STATUS] == kernel.OUT_OF_BOUNDS)
    if viol.any():
        st.enter_correction(sho[viol], osh[viol, :2],
                            osh[viol, kernel.LEVEL].astype(np.int64), np.zeros(viol.sum(), bool))
    landed = ~gone & ~viol
    if landed.any():
        st.enter_correction(sho[landed], osh[landed, :2], np.full(landed.sum(), ground),
                            np.ones(landed.sum(), bool))


def _jacobian(n, jac, ojac, h):
    """Central-difference DF (entries j11, j12, j21, j22, each (N,)) of samples ``jac`` from
    their four integrations ``ojac`` at +-``h`` [m]; the identity for every other sample."""
    j11 = np.ones(n)
    j12 = np.zeros(n)
    j21 = np.zeros(n)
    j22 = np.ones(n)
    inv2h = 1.0 / (2.0 * h)
    j11[jac] = (ojac[:, 0, 0] - ojac[:, 1, 0]) * inv2h
    j12[jac] = (ojac[:, 2, 0] - ojac[:, 3, 0]) * inv2h
    j21[jac] = (ojac[:, 0, 1] - ojac[:, 1, 1]) * inv2h
    j22[jac] = (ojac[:, 2, 1] - ojac[:, 3, 1]) * inv2h
    return j11, j12, j21, j22


def _newton_update(st, s, cor, jmat):
    """Adapt lambda from the second correction on and apply ``s <- s - lambda DF^-1 F`` to the
    samples ``cor`` (the zeroth-order step where ``|det DF| <= 1e-6``)."""
    lam, eprev = st.lam, st.eprev
    f = st.xf[cor] - st.tgt[cor]
    err = f[:, 0] ** 2 + f[:, 1] ** 2
    later = st.cnt[cor] != 1
    new_lam = np.where(err > eprev[cor], lam[cor] / LAMBDA_DOWN,
                       np.where(err < eprev[cor], lam[cor] * LAMBDA_UP, lam[cor]))
    lam[cor] = np.where(later, np.minimum(new_lam, LAMBDA_MAX), lam[cor])
    eprev[cor] = err
    a, b, c, d = (j[cor] for j in jmat)
    det = a * d - b * c
    singular = ~(np.abs(det) > 1e-6)
    det = np.where(singular, 1.0, det)
    step = np.column_stack([(d * f[:, 0] - b * f[:, 1]) / det,
                            (a * f[:, 1] - c * f[:, 0]) / det])
    step[singular] = f[singular]
    s[cor] -= lam[cor, None] * step


def _mssm_correct(sh, st, s, cor, jac, ojac, h):
    """One correction of the samples ``cor`` (Jacobians of ``jac`` in ``ojac``): the Newton
    step, then the integration to z_violate and the routine's end test."""
    jgone = np.any(ojac[:, :, kernel.STATUS] == kernel.LEFT_WIND_DOMAIN, axis=1)
    st.drop_left(jac, jgone)
    cor = cor[st.phase[cor] != _DONE]
    _newton_update(st, s, cor, _jacobian(s.shape[0], jac, ojac, h))
    out = sh.run(cor, s[cor], st.stop[cor], False)
    st.total[cor] += 1
    gone = out[:, kernel.STATUS] == kernel.LEFT_WIND_DOMAIN
    st.drop_left(cor, gone)
    st.xf[cor] = out[:, :2]
    ok = ~gone & (np.hypot(*(out[:, :2] - st.tgt[cor]).T) <= st.tol_m)
    fin = ok & (st.phase[cor] == _FINAL)
    st.conv[cor[fin]] = True
    st.phase[cor[fin]] = _DONE
    st.phase[cor[ok & (st.phase[cor] == _CORRECT)]] = _SHOOT


def solve_mssm(targets_xy, parameters: Parameters, wind, top_altitude_m: float, vehicle=None, *,
               step_m: float = 4.0, atmosphere=None, tol_m: float = 1.0,
               max_iterations: int = 50, lam0: float = 1.0, bounds: bool = True,
               bound_top_m: float = BOUND_TOP_M, bound_ground_m: float = BOUND_GROUND_M,
               fd_step_m: float = 10.0, initial_xy=None,
               guess_step_m: float = 50.0) -> BVPResult:
    """The thesis's modified simple shooting method for all samples at once (module docstring).

    Parameters as :func:`solve_ssm`, and

    tol_m : float
        ``e_tol = |position - target| <= tol_m`` ends a correction routine, at ``z_violate`` and
        at the ground (the listing's ``tar_tol``).
    max_iterations : int
        Shots plus corrections per sample (thesis: 50).
    lam0 : float
        Damping factor at the start of every correction routine (listing: 1).
    bounds : bool
        False for the "No Bounds" variant of Table 3.4.
    bound_top_m, bound_ground_m : float
        Half-width of the bounds at z_t,max and at the ground (text: 10,000 m and 20 m).
    fd_step_m : float
        Central-difference perturbation of the start point (listing: 10 m).
    """
    t0 = time.perf_counter()
    tgt, n, vehicle, atmosphere, s = _prepare(targets_xy, parameters, wind, top_altitude_m,
                                              vehicle, atmosphere, tol_m, max_iterations,
                                              initial_xy, guess_step_m)
    positive("lam0", lam0)
    h = positive("fd_step_m", fd_step_m)
    cap = int(max_iterations)
    sh = _Shooter(tgt, parameters, wind, top_altitude_m, vehicle, atmosphere, step_m,
                  positive("bound_top_m", bound_top_m), positive("bound_ground_m", bound_ground_m))
    st = _MssmState(tgt, sh.nsteps, lam0, tol_m)
    offsets = np.array([[h, 0.0], [-h, 0.0], [0.0, h], [0.0, -h]])
    while True:
        sho, cor = _mssm_select(st, cap)
        if sho.size == 0 and cor.size == 0:
            break
        jac = cor[st.dojac[cor]]
        osh, ojac = _mssm_shoot(sh, st, s, sho, jac, offsets, bounds)
        _mssm_after_shots(st, sho, osh, sh.nsteps)
        if cor.size:
            _mssm_correct(sh, st, s, cor, jac, ojac, h)
    return _finish(s, tgt, st.conv, st.total, st.left, sh.evaluations, parameters, wind,
                   top_altitude_m, vehicle, atmosphere, step_m, t0,
                   "mssm" if bounds else "mssm-nobounds")
