"""Reference drogue predictor: RK4 integration of the point-mass dynamics, numpy only.

Eq. (11) with a fully inflated drogue (``dR/dt = 0``):

    dv/dt = -(rho S C_d |V_rel|) / (2 (m + m_a)) V_rel + m / (m + m_a) (0, 0, -g),
    V_rel = v - w(h),   m_a = 4/3 k_a rho pi R^3 (Eq. 4),   rho from Eq. (21),

with the wind from the onboard :class:`~airdrop.onboard.wind.WindColumn`.  It is vectorized over
drops and much slower than :mod:`~airdrop.onboard.quasi_steady`; it is the yardstick the
quasi-steady predictor is checked against, and an optional predictor of the optimizer.
"""

from __future__ import annotations

import numpy as np

from .physics import G0, DrogueParams, air_density
from .quasi_steady import Track, prediction_altitudes
from .wind import WindColumn


def drogue_derivative(state, wind: WindColumn, drogue: DrogueParams,
                      ground_elevation_m: float = 0.0):
    """``d/dt (x, y, h, vx, vy, vh)`` for states (N, 6) under the drogue."""
    h = state[:, 2]
    wn, we, wu = wind.at(h)
    rho = air_density(h, ground_elevation_m)
    m = drogue.mass_kg
    mt = m + drogue.apparent_mass_kg(rho)
    rel = state[:, 3:] - np.stack([wn, we, wu], axis=1)
    speed = np.sqrt(np.sum(rel * rel, axis=1))
    k = rho * drogue.area_m2 * drogue.drag_coefficient * speed / (2.0 * mt)
    acc = -k[:, None] * rel
    acc[:, 2] -= (m / mt) * G0
    return np.concatenate([state[:, 3:], acc], axis=1)


def drogue_rk4_step(state, dt_s: float, wind: WindColumn, drogue: DrogueParams,
                    ground_elevation_m: float = 0.0):
    """One classical RK4 step of :func:`drogue_derivative` (states (N, 6), returns a new array)."""
    f = lambda s: drogue_derivative(s, wind, drogue, ground_elevation_m)  # noqa: E731
    k1 = f(state)
    k2 = f(state + 0.5 * dt_s * k1)
    k3 = f(state + 0.5 * dt_s * k2)
    k4 = f(state + dt_s * k3)
    return state + (dt_s / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def predict_numerical(state, wind: WindColumn, drogue: DrogueParams | None = None,
                      z_min_m: float = 0.0, dz_m: float = 4.0, *, altitudes_m=None,
                      dt_s: float = 0.05, max_time_s: float = 3600.0,
                      ground_elevation_m: float = 0.0) -> Track:
    """Integrate the drogue descent from ``state`` and report positions at altitudes.

    Arguments as :func:`~airdrop.onboard.quasi_steady.predict_quasi_steady`; ``dt_s`` is the RK4
    step [s].  Positions between steps are linear in altitude; altitudes the drop never reaches
    within ``max_time_s`` (or above its start) are NaN.
    """
    drogue = drogue or DrogueParams()
    s = np.asarray(state, float)
    single = s.ndim == 1
    s = np.atleast_2d(s).copy()
    n = len(s)
    h0 = s[:, 2]
    z = prediction_altitudes(h0, z_min_m, dz_m, single, altitudes_m)
    lowest = np.nanmin(z) if np.isfinite(z).any() else 0.0
    path = [s[:, :3].copy()]
    steps = int(np.ceil(max_time_s / dt_s))
    for _ in range(steps):
        s = drogue_rk4_step(s, dt_s, wind, drogue, ground_elevation_m)
        path.append(s[:, :3].copy())
        if np.all(s[:, 2] < lowest):
            break
    path = np.stack(path, axis=1)                     # (N, K, 3)
    x = np.full(z.shape, np.nan)
    y = np.full(z.shape, np.nan)
    for i in range(n):
        h = path[i, :, 2]
        if not np.all(np.diff(h) < 0):                # keep the monotonic descending part
            stop = int(np.argmax(np.diff(h) >= 0)) + 1
            h = h[:stop]
        else:
            stop = h.size
        rev = slice(None, None, -1)
        reach = (z[i] <= h[0]) & (z[i] >= h[-1])
        x[i] = np.where(reach, np.interp(z[i], h[rev], path[i, :stop, 0][rev]), np.nan)
        y[i] = np.where(reach, np.interp(z[i], h[rev], path[i, :stop, 1][rev]), np.nan)
    z = np.array(z, float)
    if single:
        return Track(z[0], x[0], y[0])
    return Track(z, x, y)
