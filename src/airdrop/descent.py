"""Main-canopy descent with altitude as the independent variable (batched).

This is the trajectory model of the planner's boundary-value problem (thesis Eq. 30): the package
starts at altitude ``h0`` in quasi-steady descent under the fully inflated main canopy and every
trajectory reaches the ground after the same number of altitude steps.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from .atmosphere import Atmosphere, ThesisAtmosphere
from .core import descent as kernel
from .core.altitude_rk4 import MainLevels, MainSamples
from .core.dynamics import G0
from .errors import InputError, finite_array, positive
from .uncertainty import Parameters
from .vehicle import Vehicle, steady_descent_rate
from .wind import WindField


@dataclass
class MainDescent:
    """Result of :func:`descend_main`.

    Attributes
    ----------
    impact_xy : ndarray, shape (N, 2)
        Ground impact north, east [m].
    impact_time_s : ndarray, shape (N,)
        Time from the start altitude to the ground [s].
    impact_velocity_ms : ndarray, shape (N, 3)
    altitude_m : ndarray, shape (n + 1,)
        The altitude levels, from the start altitude to 0.
    path : ndarray or None, shape (N, n + 1, 3)
        ``x, y, t`` at every level when recorded.
    status : ndarray of int, shape (N,)
        0 ok, 2 left the wind domain, 4 stopped descending, 8 diverged (a non-finite or runaway
        state, see :data:`airdrop.core.dynamics.RUNAWAY_SPEED_MS`): its ``impact_xy`` is NaN.
    liouville_integral : ndarray, shape (N,)
        ``-int Tr(J) / vh dh`` from the start altitude to the ground (Eq. 34), so that
        ``log phi(start) = log phi(ground) - liouville_integral``.
    """

    impact_xy: np.ndarray
    impact_time_s: np.ndarray
    impact_velocity_ms: np.ndarray
    altitude_m: np.ndarray
    path: np.ndarray | None
    status: np.ndarray
    liouville_integral: np.ndarray


#: Lane-steps (samples x altitude steps) each chunk of the kernel integrates per call: between
#: calls Python runs, so Ctrl-C (KeyboardInterrupt) is seen within a fraction of a second.
LANE_STEPS_PER_CALL = 500_000

#: Largest wind-plane stack (one plane per half-level) built for a 3D grid [bytes].
PLANES_MAX_BYTES = 512 * 2 ** 20


#: Where the classical RK4's stability interval on the negative real axis ends: the amplification
#: ``R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24`` has ``|R(z)| <= 1`` for ``-2.785... <= z <= 0``.
RK4_REAL_STABILITY = 2.785293563405282


def rk4_step_limit_m(drag_coef, cd) -> float:
    """Largest altitude step [m] at which the explicit RK4 of :func:`descend_main` is stable.

    Parameters
    ----------
    drag_coef : array_like
        ``rho S / (2 (m + m_a))`` [m-1] over the levels (its largest value is used: the
        densest air, near the ground).
    cd : array_like
        Main drag coefficients of the samples (the largest is used).

    Notes
    -----
    Linearized about steady descent (Eq. 31, relative velocity ``V`` nearly vertical, so
    ``v_h ~ -|V|``), the velocity relaxation of Eq. (12) written with the altitude as the
    independent variable, ``dV/dh = -k |V| V / v_h`` with ``k = C_d rho S / (2 (m + m_a))``, has
    the Jacobian eigenvalues ``k`` (the two components across ``V``) and ``2 k`` (along ``V``:
    ``d/dv_h (k v_h - g / v_h) = k + g / v_h^2 = 2 k`` at ``k v_h^2 = g``).  Integrating
    downwards with step ``-dh`` puts ``z = -2 k dh`` on the negative real axis, so RK4 is stable
    for ``dh <= 2.785 / (2 k)``.  For the Appendix B vehicle at sea level (k = 0.0858 m-1) that
    is 16.2 m; the planner's 4 m is well inside, 20 m diverges.
    """
    cd = np.asarray(cd, float)
    if cd.size == 0:            # no sample: nothing can diverge
        return float("inf")
    k = float(np.max(drag_coef)) * float(np.max(cd))
    return RK4_REAL_STABILITY / (2.0 * k)


def altitude_levels(start_altitude_m: float, step_m: float) -> np.ndarray:
    """Levels from ``start_altitude_m`` down to exactly 0 with steps of at most ``step_m``."""
    h0 = positive("start_altitude_m", start_altitude_m)
    dh = positive("altitude_step_m", step_m)
    n = max(1, int(np.ceil(h0 / dh - 1e-9)))
    return h0 - (h0 / n) * np.arange(n + 1)


def main_tables(levels, wind: WindField, vehicle: Vehicle, atmosphere: Atmosphere):
    """The per-half-level tables and the wind grid the altitude-stepped kernels take.

    One home for what :func:`descend_main` and the shooting BVP solvers
    (:mod:`airdrop.planner.bvp_thesis`) hand to :mod:`airdrop.core.descent` and
    :mod:`airdrop.core.shooting`, so that both kernels integrate the same numbers.

    Parameters
    ----------
    levels : ndarray, shape (n + 1,)
        Altitude levels from the start altitude down to 0 (:func:`altitude_levels`) [m].
    wind : WindField
    vehicle : Vehicle
    atmosphere : Atmosphere

    Returns
    -------
    tables : airdrop.core.altitude_rk4.MainLevels
        Step, ``rho S / (2 (m + m_a))`` and ``m g / (m + m_a)`` (Eq. 12) and the wind's altitude
        cell per half-level.
    grid : airdrop.core.wind_interp.WindGrid
        The wind; for a 3D grid whose planes fit :data:`PLANES_MAX_BYTES`, its values
        interpolated in altitude to one plane per half-level (cached, :func:`_wind_planes`),
        with ``tables.wind_fraction`` empty.
    """
    dh = levels[0] - levels[1]
    half = levels[0] - 0.5 * dh * np.arange(2 * (levels.size - 1) + 1)
    rho = atmosphere.density(half)
    ma = vehicle.main.apparent_mass_kg(rho)
    mt = vehicle.mass_kg + ma
    drag_coef = np.ascontiguousarray(rho * vehicle.main.area_m2 / (2.0 * mt))
    grav = np.ascontiguousarray(vehicle.mass_kg * G0 / mt)
    lvl_k, lvl_f = _levels_on_axis(wind, half)
    grid = wind.kernel_grid()
    if wind.x_m.size > 1 and wind.y_m.size > 1 and \
            half.size * wind.x_m.size * wind.y_m.size * 24 <= PLANES_MAX_BYTES:
        grid = grid._replace(velocity_ms=_wind_planes(wind, half, lvl_k, lvl_f))
        lvl_k, lvl_f = np.arange(half.size, dtype=np.int64), np.zeros(0)
    return MainLevels(float(dh), drag_coef, grav, lvl_k, lvl_f), grid


def descend_main(x_m, y_m, start_altitude_m: float, wind: WindField,
                 vehicle: Vehicle | None = None, parameters: Parameters | None = None, *,
                 step_m: float = 4.0, atmosphere: Atmosphere | None = None,
                 velocity_ms=None, record_path: bool = False, slices=None,
                 on_outside: str = "raise") -> MainDescent:
    """Integrate N main-canopy descents from ``start_altitude_m`` to the ground.

    Parameters
    ----------
    x_m, y_m : array_like, shape (N,)
        Start positions [m].
    start_altitude_m : float
        Common start altitude [m].
    wind : WindField
    vehicle : Vehicle, optional
    parameters : Parameters, optional
        Per-sample main C_d and wind perturbation; nominal if omitted.
    step_m : float
        Largest altitude step [m]; the thesis's slices use 4 m.
    velocity_ms : array_like (N, 3), optional
        Start velocity; by default the thesis's Eq. (30): horizontal velocity equal to the local
        (perturbed) wind and vertical speed the quasi-steady rate of Eq. (31).
    record_path : bool
        Keep ``x, y, t`` at every level.
    slices : SliceAccumulators or tuple, optional
        Slice accumulation arrays for the planner
        (:class:`airdrop.core.descent.SliceAccumulators`, or a tuple of its fields in order).
    on_outside : {"raise", "flag"}
        A sample that leaves the wind data raises :class:`~airdrop.errors.InputError` naming
        it, or is only flagged in ``status``.
    """
    vehicle = vehicle or Vehicle()
    atmosphere = atmosphere or ThesisAtmosphere()
    x = np.atleast_1d(finite_array("x_m", x_m)).astype(float).ravel()
    y = np.atleast_1d(finite_array("y_m", y_m)).astype(float).ravel()
    x, y = (np.ascontiguousarray(a) for a in np.broadcast_arrays(x, y))
    n = x.size
    if parameters is None:
        parameters = Parameters.nominal(vehicle.main.drag_coefficient, n)
    if len(parameters) != n:
        raise InputError("parameters", f"{len(parameters)} samples", f"must match {n} positions")
    levels = altitude_levels(start_altitude_m, step_m)
    tables, grid = main_tables(levels, wind, vehicle, atmosphere)
    cd = parameters.main_drag_coefficient
    _check_rk4_step(tables.drag_per_m, cd, tables.step_m, step_m)
    cosd = np.cos(parameters.wind_direction_offset_rad)
    sind = np.sin(parameters.wind_direction_offset_rad)
    scale = parameters.wind_magnitude_scale
    vx, vy, vh, inside = _start_velocity(wind, x, y, levels[0], velocity_ms, on_outside,
                                         vehicle, atmosphere, cd, cosd, sind, scale)
    out = np.empty((n, 8))
    path = np.empty((n, levels.size, 3)) if record_path else np.empty((1, 1, 3))
    # fresh writable float64 arrays: numba compiles one version per array type, and read-only
    # inputs (broadcast views) would compile the whole kernel a second time (~50 s)
    samples = MainSamples(*(np.array(a, dtype=float) for a in
                            (x, y, vx, vy, vh, cd, cosd, sind, scale)))
    slices = kernel.no_slices() if slices is None else kernel.SliceAccumulators._make(slices)
    # in parts of whole blocks per chunk, each chunk visiting its blocks in the same order: the
    # same numbers to the bit as one call, and Python sees an interrupt between the parts
    per_chunk = kernel.blocks_per_chunk(n)
    part = max(1, LANE_STEPS_PER_CALL // (kernel.BLOCK * (levels.size - 1)))
    for p0 in range(0, max(per_chunk, 1), part):
        kernel.descend_main(samples, tables, grid, out, path, record_path, slices, p0, p0 + part)
    status = out[:, 6].astype(int)
    diverged = status == kernel.DIVERGED
    out[diverged, :6] = np.nan
    status[~inside] = kernel.LEFT_WIND_DOMAIN
    if on_outside == "raise" and np.any(status == kernel.LEFT_WIND_DOMAIN):
        i = int(np.flatnonzero(status == kernel.LEFT_WIND_DOMAIN)[0])
        raise InputError(f"wind (sample {i} of {n})", f"start ({x[i]:.1f}, {y[i]:.1f}) m",
                         "its main-canopy descent leaves the wind data; enlarge the wind grid "
                         "or set wind.out_of_bounds = 'clamp'")
    return MainDescent(out[:, :2].copy(), out[:, 2].copy(), out[:, 3:6].copy(), levels,
                       path if record_path else None, status, out[:, 7].copy())


def _check_rk4_step(drag_coef, cd, dh, step_m):
    """:class:`InputError` on ``step_m`` where the altitude step ``dh`` [m] passes the
    explicit RK4 stability limit (:func:`rk4_step_limit_m`)."""
    limit = rk4_step_limit_m(drag_coef, cd)
    if dh > limit:
        raise InputError("step_m", step_m,
                         f"must be <= {limit:.3g} m, the explicit RK4 stability limit "
                         "2.785 (m + m_a) / (rho S C_d) of the main canopy's velocity relaxation "
                         f"(densest air, C_d up to {float(np.max(cd)):.4g}); larger steps "
                         "diverge")


def _start_velocity(wind, x, y, top, velocity_ms, on_outside, vehicle, atmosphere, cd,
                    cosd, sind, scale):
    """Start velocity components ``vx, vy, vh`` (N,) [m s-1] and whether each start lies in
    the wind data: the given ``velocity_ms``, or Eq. (30): the local perturbed wind at ``top``
    [m] and the Eq. (31) quasi-steady descent rate (a start outside raises with
    ``on_outside="raise"``)."""
    n = x.size
    inside = np.ones(n, dtype=bool)
    if velocity_ms is None:
        w, inside = wind.sample(x, y, np.full(n, top))
        if on_outside == "raise" and not inside.all():
            i = int(np.flatnonzero(~inside)[0])
            wind.raise_outside(x[i], y[i], top)
        vx = scale * (cosd * w[:, 0] - sind * w[:, 1])
        vy = scale * (sind * w[:, 0] + cosd * w[:, 1])
        vh = -steady_descent_rate(vehicle.main, vehicle.mass_kg, top, atmosphere, cd)
    else:
        v = np.broadcast_to(finite_array("velocity_ms", velocity_ms), (n, 3))
        vx, vy, vh = (np.ascontiguousarray(v[:, c]) for c in range(3))
    vx, vy, vh = (np.ascontiguousarray(np.broadcast_to(a, (n,)), dtype=float)
                  for a in (vx, vy, vh))
    return vx, vy, vh, inside


#: Wind object -> {level set: planes}: the altitude-interpolated planes of the last two level
#: sets per wind (up to 2 x 512 MiB for a large grid).  Held here, not on the wind, so that a
#: wind pickled into a worker's task does not carry them; an entry goes with its wind.
_PLANES_CACHE = weakref.WeakKeyDictionary()


def _wind_planes(wind: WindField, half, lvl_k, lvl_f):
    """The 3D field interpolated in altitude to each half-level, level-major (2n+1, nx, ny, 3),
    cached (:data:`_PLANES_CACHE`) for the last two level sets of each wind (the planner descends
    the same levels often)."""
    key = (float(half[0]), float(half[-1]), half.size)
    cache = _PLANES_CACHE.setdefault(wind, {})
    if key not in cache:
        w = wind.velocity_ms
        k1 = np.minimum(lvl_k + 1, w.shape[2] - 1)
        planes = ((1.0 - lvl_f)[:, None, None, None] * w[:, :, lvl_k].transpose(2, 0, 1, 3)
                  + lvl_f[:, None, None, None] * w[:, :, k1].transpose(2, 0, 1, 3))
        if len(cache) >= 2:
            cache.pop(next(iter(cache)))
        cache[key] = np.ascontiguousarray(planes)
    return cache[key]


def _levels_on_axis(wind: WindField, h: np.ndarray):
    """Cell index and fraction of each altitude on the wind's altitude axis."""
    ax = wind.altitude_m
    if ax.size == 1:
        return np.zeros(h.size, dtype=np.int64), np.zeros(h.size)
    outside = h > ax[-1] + 1e-9
    if outside.any() and wind.out_of_bounds != "clamp":
        wind.raise_outside(float("nan"), float("nan"), float(h[np.flatnonzero(outside)[0]]))
    k = np.clip(np.searchsorted(ax, h, side="right") - 1, 0, ax.size - 2).astype(np.int64)
    f = np.clip((h - ax[k]) / (ax[k + 1] - ax[k]), 0.0, 1.0)
    return k, np.ascontiguousarray(f)
