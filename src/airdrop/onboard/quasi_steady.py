"""Quasi-steady drogue trajectory prediction (the onboard predictor).

Under the drogue the package falls at the Eq. (31) rate ``v_d(h) = sqrt(2 m g / (rho C_d S))``
relative to the air and drifts with the wind, so from the measured position at ``h0`` its
position at altitude ``z < h0`` is

    x(z) = x0 + integral_z^h0 w(h) / (v_d(h) - w_up(h)) dh                    (quasi-steady)

The integral is tabulated once (:class:`DriftTable`, cumulative trapezoid on a fine altitude
grid), so a prediction for any number of drops and altitudes costs two table look-ups each; the
solution time is deterministic, as the thesis asks of its analytical propagator (Chapter 3).

With ``lag_correction`` three first-order corrections to the quasi-steady drift are added
(the package is a first-order lag of the wind, time constant
``tau = v_d (m + m_a) / (m g)``, about 4 s):

* wind shear: the horizontal velocity lags the wind, so the package is displaced by
  ``integral tau dw`` along the path (``-tau Delta w`` for a wind step ``Delta w``);
* density: the descent speed trails the falling ``v_d(h)`` by ``(tau / 2) v_d dv_d/dh``, so the
  package spends slightly less time per metre than ``1 / v_d`` (about 0.4 %);
* a measured horizontal velocity off the local wind relaxes to it: ``+tau (v - w) (1 - e^-t/tau)``;
* a measured descent speed off ``v_d`` (e.g. just after release) changes the time to reach an
  altitude: the exact constant-density solution of ``dv/dt = g (1 - v^2 / v_d^2)`` gives the
  excess time, spent drifting with the wind at ``h0``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .physics import G0, DrogueParams, air_density
from .wind import WindColumn

#: Slowest ground descent speed used in the drift integral [m s-1] (guards strong updrafts).
MIN_DESCENT_MS = 0.5


def prediction_altitudes(h0, z_min_m, dz_m, single, altitudes_m=None):
    """Altitudes at which a prediction reports positions, shape (N, M).

    One state: from its altitude down to ``z_min_m`` in ``dz_m`` steps (``z_min_m`` included).
    A batch: a common grid from ``z_min_m`` up to the highest finite start altitude.  Given
    ``altitudes_m`` are broadcast over the batch instead.
    """
    n = h0.shape[0]
    if altitudes_m is not None:
        return np.broadcast_to(np.asarray(altitudes_m, float), (n,) + np.shape(altitudes_m)[-1:])
    if single:
        z = np.append(np.arange(h0[0], z_min_m, -dz_m), z_min_m)
        return z[z >= z_min_m][None, :]
    grid = np.arange(z_min_m, np.max(h0[np.isfinite(h0)], initial=z_min_m), dz_m)
    return np.broadcast_to(grid[None, :], (n, grid.size))


class Track(NamedTuple):
    """Predicted drogue positions: ``x_m``, ``y_m`` at ``altitude_m`` (same shapes)."""

    altitude_m: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray


class FixedAltitudes(NamedTuple):
    """Look-ups of :class:`DriftTable` at altitudes that do not change between predictions
    (:meth:`DriftTable.fixed`); everything :meth:`DriftTable.positions_fixed` needs per column.

    With ``F`` the lag memory, ``L`` the lag integral and ``D`` the drift integral at ``z``: the
    displacement from ``h0 >= z`` is ``D(h0) + L(h0) + shift - scale exp(-depth(h0)) F(h0)``
    plus the velocity terms, with ``shift = -D(z) - L(z) + tau(z) F(z) + offset`` and ``scale =
    tau(z) exp(depth(z))``; above ``h0`` it is ``D(h0) + plain``, ``plain = -D(z) + offset``.
    """

    altitude_m: np.ndarray          # (M,) [m]
    shift: np.ndarray               # (2, M): north, east [m]
    scale: np.ndarray               # (M,) [s]
    plain: np.ndarray               # (2, M): north, east [m]
    step_m: float                   # uniform spacing of altitude_m [m], or NaN


# columns of DriftTable._stack: what a prediction looks up at the start altitude h0
_DN, _DE, _LN, _LE, _DEPTH, _FN, _FE, _TAU, _WN, _WE, _WU, _VD, _GEFF = range(13)


class DriftTable:
    """Cumulative quasi-steady drift integrals on a uniform altitude grid ``0..top_m``.

    Parameters
    ----------
    wind : WindColumn
    drogue : DrogueParams
    top_m : float
        Highest altitude the table covers [m]; queries above are clamped.
    dz_m : float
        Grid step [m].
    ground_elevation_m : float
        For the density, Eq. (21).
    """

    def __init__(self, wind: WindColumn, drogue: DrogueParams, top_m: float,
                 dz_m: float = 1.0, ground_elevation_m: float = 0.0):
        if not (np.isfinite(top_m) and top_m > 0 and np.isfinite(dz_m) and dz_m > 0):
            raise ValueError("drift table: top_m and dz_m must be finite and > 0")
        n = int(np.ceil(top_m / dz_m)) + 1
        h = dz_m * np.arange(n)
        wn, we, wu = wind.at(h)
        vd = drogue.descent_rate(h, ground_elevation_m)
        tau = drogue.time_constant_s(h, ground_elevation_m)
        vz = np.maximum(vd - wu, MIN_DESCENT_MS)
        self.dz_m = float(dz_m)
        self.top_m = float(h[-1])
        self.h = h
        self.wind = (wn, we, wu)
        self.vd, self.tau = vd, tau
        m_a = drogue.apparent_mass_kg(air_density(h, ground_elevation_m))
        self.g_eff = G0 * drogue.mass_kg / (drogue.mass_kg + m_a)
        self.drift = (_cumtrapz(wn / vz, dz_m), _cumtrapz(we / vz, dz_m))
        tau_mid = 0.5 * (tau[1:] + tau[:-1])
        # horizontal lag: integral of tau dw along the path; vertical lag: the descent speed
        # trails the falling v_d(h) by (tau / 2) v_d dv_d/dh, which shortens the time per metre
        slow = -0.5 * tau * np.gradient(vd, dz_m)
        self.lag = tuple(np.concatenate([[0.0], np.cumsum(tau_mid * np.diff(w))])
                         + _cumtrapz(w * slow / vz, dz_m) for w in (wn, we))
        # memory of the lag: F(z) = integral exp(-(t - s) / tau) dw(s) along the path from h0,
        # = G(z) - exp(-(Lambda(h0) - Lambda(z))) G(h0) with G filtered from the table top down
        # and Lambda the cumulative altitude over the relaxation length v_d tau
        decay = np.exp(-dz_m / (0.5 * (vd[1:] * tau[1:] + vd[:-1] * tau[:-1])))
        self.depth = np.concatenate([[0.0], np.cumsum(-np.log(decay))])
        self.memory = tuple(_filter_down(w[:-1] - w[1:], decay) for w in (wn, we))
        # every table a prediction reads at its start altitude, side by side: one look-up
        self._stack = np.stack([self.drift[0], self.drift[1], self.lag[0], self.lag[1],
                                self.depth, self.memory[0], self.memory[1], tau, wn, we, wu, vd,
                                self.g_eff], axis=1)

    def _locate(self, h):
        """Grid cell and fraction of altitudes ``h`` (clamped to the table)."""
        u = np.clip(np.asarray(h, float) / self.dz_m, 0.0, self.h.size - 1.0)
        i = np.minimum(np.nan_to_num(u).astype(np.intp), self.h.size - 2)
        return i, u - i                                  # NaN altitudes give NaN

    @staticmethod
    def _take(table, at):
        i, f = at
        lo = table[i]
        return lo + f * (table[i + 1] - lo)

    def _at(self, table, h):
        return self._take(table, self._locate(h))

    def _locate_finite(self, h):
        """:meth:`_locate` for finite altitudes ``h`` (an array), with cheaper calls."""
        u = np.maximum(h / self.dz_m, 0.0)
        np.minimum(u, self.h.size - 1.0, out=u)
        i = u.astype(np.intp)
        np.minimum(i, self.h.size - 2, out=i)
        return i, u - i

    def start(self, h0):
        """The tables at finite start altitudes ``h0`` (N,), side by side (N, 13) (for
        :meth:`positions_fixed`; the same interpolation as every other look-up)."""
        if h0.size == 1:                                 # one drop: scalar arithmetic
            u = min(max(float(h0[0]) / self.dz_m, 0.0), self.h.size - 1.0)
            i = min(int(u), self.h.size - 2)
            lo = self._stack[i]
            return (lo + (u - i) * (self._stack[i + 1] - lo))[None, :]
        i, f = self._locate_finite(h0)
        lo = self._stack[i]
        return lo + f[:, None] * (self._stack[i + 1] - lo)

    def fixed(self, z, offset=(0.0, 0.0)) -> FixedAltitudes:
        """Precompute the look-ups at altitudes ``z`` (M,) [m] that every prediction to them
        repeats; ``offset`` (north, east) [m] (scalars or (M,)) is added to the positions."""
        z = np.asarray(z, float).reshape(-1)
        at = self._locate(z)
        take = self._take
        d = [take(t, at) for t in self.drift]
        lag = [take(t, at) for t in self.lag]
        mem = [take(t, at) for t in self.memory]
        tau = take(self.tau, at)
        off = [np.broadcast_to(np.asarray(o, float), z.shape) for o in offset]
        shift = np.stack([-d[i] - lag[i] + tau * mem[i] + off[i] for i in range(2)])
        plain = np.stack([-d[i] + off[i] for i in range(2)])
        step = float("nan")
        if z.size > 1:
            dz = np.diff(z)
            if np.all(np.abs(dz - dz[0]) <= 1e-9 * max(abs(dz[0]), 1.0)) and dz[0] > 0:
                step = float(dz[0])
        return FixedAltitudes(z, shift, tau * np.exp(take(self.depth, at)), plain, step)

    def positions_fixed(self, x0, y0, h0, start, fixed: FixedAltitudes, velocity,
                        lag_correction: bool = True):
        """Positions ``(x, y)`` (N, M) [m] predicted from ``(x0, y0, h0)`` (N,) at the fixed
        altitudes: :meth:`displacement` (same terms, to rounding) without repeating the
        look-ups at ``fixed.altitude_m``.

        ``start`` is :meth:`start` at ``h0``; ``velocity`` (N, 3) the measured velocity.  The
        exponentials along a uniformly spaced ``fixed`` are products of two short tables.
        """
        xy = self.positions_fixed_xy(np.stack([x0, y0]), h0, start, fixed, velocity,
                                     lag_correction)
        return xy[0], xy[1]

    def positions_fixed_xy(self, xy0, h0, start, fixed: FixedAltitudes, velocity,
                           lag_correction: bool = True):
        """:meth:`positions_fixed` with north and east stacked: ``xy0`` (2, N) -> (2, N, M)."""
        st = start
        z = fixed.altitude_m
        rc = slice(None), slice(None), None              # (2, N) -> (2, N, 1)
        if not lag_correction:
            return (xy0 + st[:, _DN:_DE + 1].T)[rc] + fixed.plain[:, None, :]
        above = bool(np.min(h0) < z[-1]) if z.size else False
        row = xy0 + st[:, _DN:_DE + 1].T                 # start position + drift integral
        if velocity is not None:
            v = np.asarray(velocity, float)
            w0 = st[:, _WN:_WE + 1]
            vd0, tau0, g0 = st[:, _VD], st[:, _TAU], st[:, _GEFF]
            # e[0] = exp(-fallen / (vd0 tau0)), e[1] = exp(-2 s) with s = g0 fallen / vd0^2,
            # fallen = max(h0 - z, 0)
            e = _exp_fallen(h0, z, fixed.step_m, np.stack([1.0 / (vd0 * tau0),
                                                           2.0 * g0 / (vd0 * vd0)]))
            if above:
                np.minimum(e, 1.0, out=e)
            offset, scale = _excess_coefficients((st[:, _WU] - v[:, 2]) / vd0)
            # the velocity terms (v - w0) relax + w0 extra, relax = tau0 (1 - e[0]) and extra
            # = (vd0 / g0) (offset + log(1 + sqrt(1 + scale e[1]))) (_excess_fall_time, with
            # exp(-2 (ln_c + s)) = exp(-2 ln_c) exp(-2 s)); the per-drop parts go into row
            relax_c = (v[:, :2] - w0) * tau0[:, None]
            extra_c = w0 * (vd0 / g0)[:, None]
            row = row + (relax_c + extra_c * offset[:, None]).T
        xy = (row + st[:, _LN:_LE + 1].T)[rc] + fixed.shift[:, None, :]
        xy -= fixed.scale * (np.exp(-st[:, _DEPTH])[:, None] * st[:, _FN:_FE + 1]).T[rc]
        if above:
            # z above h0: the plain quasi-steady path extended backwards, lag terms held
            xy = np.where(z > h0[:, None], row[rc] + fixed.plain[:, None, :], xy)
        if velocity is None:
            return xy
        e2 = e[1]
        e2 *= scale[:, None]
        e2 += 1.0
        np.maximum(e2, 0.0, out=e2)
        np.sqrt(e2, out=e2)
        e2 += 1.0                                     # log(1 + y), y >= 0: as exact as log1p
        np.log(e2, out=e2)                            # in absolute terms, at half the cost
        xy -= relax_c.T[rc] * e[0]
        xy += extra_c.T[rc] * e2
        return xy

    def positions(self, x0, y0, h0, start, z, velocity, lag_correction: bool = True):
        """Positions ``(x, y)`` (N, M) [m] predicted from ``(x0, y0, h0)`` (N,) at finite
        altitudes ``z`` (N, M): ``x0 + displacement(h0, z, velocity)`` (the same terms in the
        same order), reusing ``start`` (:meth:`start` at ``h0``); few calls for small M."""
        st = start[:, None, :]
        col = slice(None), None
        h0c = h0[col]
        zc = np.minimum(z, h0c)
        i, f = self._locate_finite(zc)
        lo = self._stack[i]
        at = lo + f[..., None] * (self._stack[i + 1] - lo)
        dx = st[..., _DN] - at[..., _DN]
        dy = st[..., _DE] - at[..., _DE]
        if np.any(z > zc):
            # above h0: the quasi-steady path extended backwards (where the package came from)
            j, g = self._locate_finite(z)
            lo = self._stack[j, :2]
            back = lo + g[..., None] * (self._stack[j + 1, :2] - lo)
            dx = dx + at[..., _DN] - back[..., 0]
            dy = dy + at[..., _DE] - back[..., 1]
        if lag_correction:
            dx = dx + st[..., _LN] - at[..., _LN]
            dy = dy + st[..., _LE] - at[..., _LE]
            fade = np.exp(at[..., _DEPTH] - st[..., _DEPTH])
            tau_z = at[..., _TAU]
            dx = dx + tau_z * (at[..., _FN] - fade * st[..., _FN])
            dy = dy + tau_z * (at[..., _FE] - fade * st[..., _FE])
            if velocity is not None:
                v = np.asarray(velocity, float)
                wn0, we0, wu0, vd0, tau0, g0 = (start[:, j][col] for j in
                                                (_WN, _WE, _WU, _VD, _TAU, _GEFF))
                fallen = np.maximum(h0c - zc, 0.0)
                relax = tau0 * (1.0 - np.exp(-fallen / (vd0 * tau0)))
                dx = dx + (v[:, :1] - wn0) * relax
                dy = dy + (v[:, 1:2] - we0) * relax
                extra = _excess_fall_time(np.clip((wu0 - v[:, 2:3]) / vd0, 0.0, 3.0), vd0, g0,
                                          fallen)
                dx = dx + wn0 * extra
                dy = dy + we0 * extra
        return x0[col] + dx, y0[col] + dy

    def displacement(self, h0, z, velocity=None, lag_correction: bool = True):
        """Horizontal displacement ``(dx, dy)`` [m] from altitude ``h0`` down to ``z``.

        For ``z > h0`` the plain quasi-steady path is extended backwards (lag terms held at
        their ``h0`` values); the optimizer's phi_d smoothing uses that to stay centred at the top
        of its window.

        ``h0`` has shape (N,) (or scalar), ``z`` (N, M) (or broadcastable); ``velocity`` (N, 3)
        is the measured velocity (north, east, up), needed only for the lag correction.
        """
        h0 = np.asarray(h0, float)
        h0c = h0[..., None] if h0.ndim else h0
        z_in = np.asarray(z, float)
        z = np.minimum(z_in, h0c)
        at0, atz = self._locate(h0c), self._locate(z)
        take = self._take
        dx = take(self.drift[0], at0) - take(self.drift[0], atz)
        dy = take(self.drift[1], at0) - take(self.drift[1], atz)
        if np.any(z_in > z):
            # above h0: the quasi-steady path extended backwards (where the package came from)
            back = self._locate(z_in)
            dx = dx + take(self.drift[0], atz) - take(self.drift[0], back)
            dy = dy + take(self.drift[1], atz) - take(self.drift[1], back)
        if not lag_correction:
            return dx, dy
        dx = dx + take(self.lag[0], at0) - take(self.lag[0], atz)
        dy = dy + take(self.lag[1], at0) - take(self.lag[1], atz)
        fade = np.exp(take(self.depth, atz) - take(self.depth, at0))
        tau_z = take(self.tau, atz)
        dx = dx + tau_z * (take(self.memory[0], atz) - fade * take(self.memory[0], at0))
        dy = dy + tau_z * (take(self.memory[1], atz) - fade * take(self.memory[1], at0))
        if velocity is None:
            return dx, dy
        v = np.asarray(velocity, float)
        vn, ve, vh = (v[..., i][..., None] if h0.ndim else v[..., i] for i in range(3))
        wn0, we0, wu0 = (take(w, at0) for w in self.wind)
        vd0, tau0, g0 = (take(a, at0) for a in (self.vd, self.tau, self.g_eff))
        fallen = np.maximum(h0c - z, 0.0)
        relax = tau0 * (1.0 - np.exp(-fallen / (vd0 * tau0)))
        dx = dx + (vn - wn0) * relax
        dy = dy + (ve - we0) * relax
        extra = _excess_fall_time(np.clip((wu0 - vh) / vd0, 0.0, 3.0), vd0, g0, fallen)
        return dx + wn0 * extra, dy + we0 * extra


def _filter_down(dw, decay):
    """``G[i] = decay[i] G[i + 1] + dw[i]`` from the top (``G[-1] = 0``), length ``dw + 1``."""
    g = np.zeros(dw.size + 1)
    acc = 0.0
    for i in range(dw.size - 1, -1, -1):
        acc = acc * decay[i] + dw[i]
        g[i] = acc
    return g


def _cumtrapz(f, dz):
    return np.concatenate([[0.0], np.cumsum(0.5 * dz * (f[1:] + f[:-1]))])


def _exp_fallen(h0, z, step, rate):
    """``exp(-(h0 - z) rate)`` (R, N, M) for start altitudes ``h0`` (N,), altitudes ``z`` (M,)
    and rates (R, N) [m-1].  With ``z`` uniformly spaced by ``step`` (not NaN) the exponentials
    are products of two short tables (``exp`` costs as much as 30 multiplications), else one
    ``exp`` per element.  Not clamped: above ``h0`` the values exceed 1."""
    n, m = h0.size, z.size
    b = math.isqrt(max(m - 1, 0)) + 1                # b * b >= m
    a = -(-m // b)
    if n < 4 or m < 16 or not math.isfinite(step):
        return np.exp((z - h0[:, None]) * rate[..., None])
    inc = step * rate                                # per step of z
    if not float(np.abs(inc).max()) * b < 300.0:    # (NaN too) products could overflow
        return np.exp((z - h0[:, None]) * rate[..., None])
    base = (z[0] - h0) * rate                        # exponent at z[0]
    lo = np.exp(inc[..., None] * np.arange(b))
    hi = np.exp(base[..., None] + inc[..., None] * (b * np.arange(a)))
    return (hi[..., :, None] * lo[..., None, :]).reshape(rate.shape + (a * b,))[..., :m]


def _excess_coefficients(u):
    """``(ln c(a) - a, sign exp(-2 ln c(a)))`` of :func:`_excess_fall_time` for descent
    speeds over terminal ``u`` (N,) (clipped to [0, 3] first, as there)."""
    if u.size == 1 and math.isfinite(u[0]):        # one drop: scalar math costs far less
        a, ln_c, sign = _excess_scalar(min(max(float(u[0]), 0.0), 3.0))
        return np.array([ln_c - a]), np.array([sign * math.exp(-2.0 * ln_c)])
    a, ln_c, sign = _excess_setup(np.minimum(np.maximum(u, 0.0), 3.0))
    return ln_c - a, sign * np.exp(-2.0 * ln_c)


def _excess_scalar(x):
    """:func:`_excess_setup` for one float."""
    if x < 1.0:
        a = math.atanh(min(x, 1.0 - 1e-9))
        return a, math.log(math.cosh(a)), -1.0
    a = math.atanh(1.0 / max(x, 1.0 + 1e-9))
    return a, math.log(math.sinh(max(a, 1e-300))), 1.0


def _excess_setup(u):
    """The per-start part of :func:`_excess_fall_time`: ``(a, ln c(a), sign)``."""
    u = np.asarray(u, float)
    below = u < 1.0
    uu = np.where(below, np.minimum(u, 1.0 - 1e-9), 1.0 / np.maximum(u, 1.0 + 1e-9))
    a = np.arctanh(uu)
    ln_c = np.where(below, np.log(np.cosh(a)), np.log(np.sinh(np.maximum(a, 1e-300))))
    return a, ln_c, np.where(below, -1.0, 1.0)


def _excess_fall_time(u, v, g, fallen):
    """Time to fall ``fallen`` [m] from descent speed ``u v`` minus ``fallen / v`` [s], for
    ``dv/dt = g (1 - v^2 / v_t^2)`` (constant density); ``u`` is the speed over terminal.

    With ``s = g fallen / v^2``: for ``u < 1``, ``fallen = (v^2 / g) ln(cosh(g t / v + a) /
    cosh a)``, ``a = atanh u``; for ``u > 1`` the same with sinh and ``a = atanh(1 / u)``.
    Solved for ``t`` and written in logs: ``g (t - fallen / v) / v = ln(c(a)) - a +
    log1p(sqrt(1 -+ exp(-2 (ln c(a) + s))))``, ``c = cosh`` or ``sinh``.
    """
    a, ln_c, sign = _excess_setup(u)
    if np.ndim(fallen) > np.ndim(u):
        a, ln_c, sign = a[..., None], ln_c[..., None], sign[..., None]
    s = g * fallen / (v * v)
    tail = np.log1p(np.sqrt(np.maximum(1.0 + sign * np.exp(-2.0 * (ln_c + s)), 0.0)))
    return (ln_c - a + tail) * v / g


def predict_quasi_steady(state, wind: WindColumn, drogue: DrogueParams | None = None,
                         z_min_m: float = 0.0, dz_m: float = 4.0, *, altitudes_m=None,
                         lag_correction: bool = True, ground_elevation_m: float = 0.0,
                         table: DriftTable | None = None) -> Track:
    """Predict the drogue descent from measured ``state`` down to ``z_min_m``.

    Parameters
    ----------
    state : array (6,) or (N, 6)
        Measured ``x, y, h, vx, vy, vh`` [m, m s-1].
    wind : WindColumn
    drogue : DrogueParams, optional
        Appendix B drogue by default.
    z_min_m, dz_m : float
        Without ``altitudes_m``: predict at ``h, h - dz, ..., z_min`` (one state) or, for a
        batch, on the common grid ``z_min, z_min + dz, ... < max h`` (NaN above a drop's ``h``).
    altitudes_m : array, optional
        Altitudes to predict at, (M,) or (N, M); values above a drop's ``h`` are NaN.
    lag_correction : bool
        Add the first-order lag corrections (module docstring); False is the plain quasi-steady
        drift.
    table : DriftTable, optional
        A prebuilt table (the optimizer keeps one); built here otherwise.

    Returns
    -------
    Track
        ``altitude_m, x_m, y_m`` of shape (M,) for one state, (N, M) for a batch.
    """
    drogue = drogue or DrogueParams()
    s = np.asarray(state, float)
    single = s.ndim == 1
    s = np.atleast_2d(s)
    h0 = s[:, 2]
    z = prediction_altitudes(h0, z_min_m, dz_m, single, altitudes_m)
    if table is None:
        top = float(np.max(h0[np.isfinite(h0)], initial=1.0))
        table = DriftTable(wind, drogue, top + 2.0, min(dz_m, 1.0), ground_elevation_m)
    dx, dy = table.displacement(h0, z, s[:, 3:], lag_correction)
    above = z > h0[:, None]
    x = np.where(above, np.nan, s[:, :1] + dx)
    y = np.where(above, np.nan, s[:, 1:2] + dy)
    z = np.array(z, float)
    if single:
        return Track(z[0], x[0], y[0])
    return Track(z, x, y)
