"""A per-sample ``scipy.integrate.solve_ivp`` shooting solver: the speed baseline for the BVP.

Each sample is solved on its own: the main-canopy dynamics of Eq. (12) in time (RK45,
``rtol=1e-8``) to a ground event, Newton on the start point with a forward-difference Jacobian.
This is what a straightforward Python implementation of the thesis's planner does; the batched
solver is benchmarked against it (``bvp_scipy_baseline_per_s``).
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from ..atmosphere import ThesisAtmosphere
from ..core.dynamics import G0
from ..vehicle import Vehicle, steady_descent_rate


def solve_scipy(targets_xy, parameters, wind, top_altitude_m, vehicle=None, *, tol_m=1e-3,
                max_iterations=20, fd_step_m=1.0):
    """Solve the BVPs one sample at a time; returns ``(start_xy, converged, iterations)``."""
    vehicle = vehicle or Vehicle()
    atm = ThesisAtmosphere()
    m, radius = vehicle.mass_kg, vehicle.main.radius_m
    ka, area = vehicle.main.apparent_mass_coefficient, vehicle.main.area_m2
    tgt = np.asarray(targets_xy, float)
    n = tgt.shape[0]
    start = np.empty((n, 2))
    conv = np.zeros(n, dtype=bool)
    iters = np.zeros(n, dtype=int)
    for i in range(n):
        cd = parameters.main_drag_coefficient[i]
        c, s = np.cos(parameters.wind_direction_offset_rad[i]), \
            np.sin(parameters.wind_direction_offset_rad[i])
        k = parameters.wind_magnitude_scale[i]

        def w_at(x, y, h):
            w = wind.velocity(np.array([x]), np.array([y]), np.array([max(h, 0.0)]))[0]
            return np.array([k * (c * w[0] - s * w[1]), k * (s * w[0] + c * w[1]), w[2]])

        def rhs(t, z):
            rho = float(atm.density(z[2]))
            r = z[3:] - w_at(*z[:3])
            ma = 4.0 / 3.0 * ka * rho * np.pi * radius ** 3
            a = -rho * area * cd * np.linalg.norm(r) / (2 * (m + ma)) * r
            a[2] -= m * G0 / (m + ma)
            return np.concatenate([z[3:], a])

        def ground(t, z):
            return z[2]

        ground.terminal = True
        vss = float(steady_descent_rate(vehicle.main, m, top_altitude_m, atm, cd))

        def shoot(p):
            w = w_at(p[0], p[1], top_altitude_m)
            z0 = np.array([p[0], p[1], top_altitude_m, w[0], w[1], -vss])
            sol = solve_ivp(rhs, (0.0, 1e4), z0, rtol=1e-8, atol=1e-6, events=ground)
            return sol.y_events[0][0][:2]

        p = tgt[i].copy()
        for it in range(1, max_iterations + 1):
            f = shoot(p) - tgt[i]
            iters[i] = it
            if np.hypot(*f) < tol_m:
                conv[i] = True
                break
            jac = np.empty((2, 2))
            for d in range(2):
                e = np.zeros(2)
                e[d] = fd_step_m
                jac[:, d] = (shoot(p + e) - tgt[i] - f) / fd_step_m
            p = p - np.linalg.solve(jac, f)
        start[i] = p
    return start, conv, iters
