"""Quasi-steady drift of the main canopy, stepped up from a ground point (a BVP's first guess).

A target ``(x, y)`` on the ground rises to the start altitude in steps ``dh``; each step moves it
upwind by the sample's perturbed horizontal wind times the step's time, ``dh / (v_d - w_up)``,
with ``v_d`` the Eq. (31) descent rate through the air and ``w_up`` the vertical wind (rising air
slows the fall and lengthens the drift).  The canopy's horizontal velocity lags the wind it falls
through by the relaxation time ``tau = v_d (m + m_a) / (m g)`` of Eq. (12) linearized about the
steady descent (``1 / (k C_d |V|)`` with ``k C_d V^2 = m g / (m + m_a)``), so a wind change ``dW``
met on the way down shifts the impact by ``-tau dW``: the step adds ``tau (W_below - W_above)``
to the start point.  The fall speed lags the same way (time ``tau / 2``, Eq. 12's eigenvalue
along the velocity) behind the steady rate, which falls as the air thickens: the canopy falls
faster than the local rate by ``tau / 2`` times the rate's change per second.  Each step is a
midpoint (predictor-corrector) step in position.

The same march from ``(x + d, y)`` and ``(x, y + d)`` gives the forward-difference derivative of
the start point with respect to the target: the inverse of the Jacobian of the impact with
respect to the start, which the BVP's Newton step needs, without a descent.

Each sample is marched by one scalar loop; samples run in parallel (``prange``), so a sample's
result does not depend on the others or on the number of threads.
"""

import numba as nb
import numpy as np

from .wind_interp import wind_at


@nb.njit(cache=True, parallel=True)
def drift_up(tx, ty, cd, wind_cos, wind_sin, wind_scale, dh, rate_mid, tau_mid, lag_mid, wind,
             fd_m, out):
    """March N ground points up to the start altitude (see the module docstring).

    Parameters
    ----------
    tx, ty : ndarray, shape (N,)
        Ground points (targets) [m].
    cd, wind_cos, wind_sin, wind_scale : ndarray, shape (N,)
        Main drag coefficient and wind perturbation per sample (Eq. 22-26).
    dh : float
        Altitude step [m]; ``n = len(rate_mid)`` steps reach the start altitude ``n dh``.
    rate_mid : ndarray, shape (n,)
        Eq. (31) descent rate for ``C_d = 1`` at the mid-step altitudes ``(k + 1/2) dh``
        [m s-1] (a sample's rate is ``rate_mid / sqrt(C_d)``).
    tau_mid : ndarray, shape (n,)
        ``(m + m_a) / (m g)`` at the same altitudes [s2 m-1] (the lag time is ``rate * tau``).
    lag_mid : ndarray, shape (n,)
        ``tau_mid rate_mid d(rate_mid)/dh / 2`` at the same altitudes: divided by ``C_d``, the
        relative excess of the fall speed over the steady rate [1].
    wind : tuple
        Wind grid, see :mod:`airdrop.core.wind_interp` (clamped: a guess needs only a
        plausible wind).
    fd_m : float
        Offset of the two neighbouring marches [m].
    out : ndarray, shape (N, 6)
        Written: start ``x, y`` and ``d(x, y)/d(target x)``, ``d(x, y)/d(target y)``.
    """
    n = tx.shape[0]
    for p in nb.prange(n):
        x0, y0 = _march(tx[p], ty[p], cd[p], wind_cos[p], wind_sin[p], wind_scale[p], dh,
                        rate_mid, tau_mid, lag_mid, wind)
        x1, y1 = _march(tx[p] + fd_m, ty[p], cd[p], wind_cos[p], wind_sin[p], wind_scale[p],
                        dh, rate_mid, tau_mid, lag_mid, wind)
        x2, y2 = _march(tx[p], ty[p] + fd_m, cd[p], wind_cos[p], wind_sin[p], wind_scale[p],
                        dh, rate_mid, tau_mid, lag_mid, wind)
        out[p, 0] = x0
        out[p, 1] = y0
        out[p, 2] = (x1 - x0) / fd_m
        out[p, 3] = (y1 - y0) / fd_m
        out[p, 4] = (x2 - x0) / fd_m
        out[p, 5] = (y2 - y0) / fd_m


@nb.njit(cache=True)
def _march(x, y, cd, cs, sn, sc, dh, rate_mid, tau_mid, lag_mid, wind):
    inv_sqrt_cd = 1.0 / np.sqrt(cd)
    inv_cd = 1.0 / cd
    wn, we, wu, _ = wind_at(wind, x, y, 0.0)
    pn = sc * (cs * wn - sn * we)
    pe = sc * (sn * wn + cs * we)
    for k in range(rate_mid.shape[0]):
        h_mid = (k + 0.5) * dh
        rate = rate_mid[k] * inv_sqrt_cd
        fall = rate * (1.0 + lag_mid[k] * inv_cd)
        dt = dh / max(fall - wu, 0.1 * rate)
        xm = x - 0.5 * pn * dt
        ym = y - 0.5 * pe * dt
        mn, me, mu, _ = wind_at(wind, xm, ym, h_mid)
        dt = dh / max(fall - mu, 0.1 * rate)
        x -= sc * (cs * mn - sn * me) * dt
        y -= sc * (sn * mn + cs * me) * dt
        wn, we, wu, _ = wind_at(wind, x, y, (k + 1) * dh)
        qn = sc * (cs * wn - sn * we)
        qe = sc * (sn * wn + cs * we)
        tau = rate * tau_mid[k]
        x += tau * (pn - qn)
        y += tau * (pe - qe)
        pn = qn
        pe = qe
    return x, y
