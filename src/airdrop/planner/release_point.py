"""Computed Air Release Point (CARP) and the line of control.

**Line of control.**  A HALO package falls under its drogue until the main canopy is deployed;
the only control it has is *when*.  Sweeping the transition altitude z_t over the allowed window
[z_t,min, z_t,max] (240 m to 1,000 m, thesis Appendix B, Table B1) moves the ground impact along
a curve fixed by the wind and the release point: the "line of control" (thesis Chapter 1, after
ref. [10]; Chapter 3, "Transition Altitude Optimization"; Figs. 5.7 and 5.14).  Changing z_t moves
the impact only *along* this line; cross-line errors cannot be corrected by the transition
altitude alone.  Transitioning higher means a longer time under the slow main canopy, so the
impact moves further downwind.  In horizontally uniform winds (constant, wind stick) the line
keeps its shape and translates with the release point (thesis Section "Exclusion Regions",
Fig. 5.7); in a 3D wind field (Section "Complex Drop Zones", Fig. 5.14) it does not.

Following the thesis, the transition altitude z_t is where the package is in quasi-steady main
descent; the main is *deployed* at z_t + z_inf, with the inflation distance z_inf (about 130 m,
Chapter 3; :func:`airdrop.simulate.inflation_distance`).

**CARP.**  The release point from which the nominal line of control passes through the aim point
on the ground (the highest value of the desired impact distribution phi_PI, or a given point) at a
chosen transition altitude, by default the middle of the window so that the onboard optimizer
(Eq. 35/36) can move the impact both up- and downwind.  The thesis treats choosing the CARP and
heading from the back-propagated PDF as beyond its scope (Chapter 1, ref. [12]); this module is
the deterministic, nominal-parameter version: a fixed-point iteration on the release point with
the full drop simulator (:func:`airdrop.simulate.simulate`).

Frame and units: :mod:`airdrop.frame` (x north, y east, altitude above ground, SI).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import partial

import numpy as np

from ..atmosphere import Atmosphere
from ..defaults import Z_T_MAX_M, Z_T_MIN_M
from ..errors import InputError, finite_array, in_range, positive
from ..onboard.plateau import plateau_mask
from ..simulate import STATUS_NAMES, Release, inflation_distance, simulate
from ..vehicle import Vehicle
from ..wind import WindField

__all__ = ["LineOfControl", "CARP", "line_of_control", "peak_of", "carp"]



@dataclass(frozen=True, eq=False)
class LineOfControl:
    """Nominal impact points reachable from one release by choosing the transition altitude.

    Attributes
    ----------
    transition_altitude_m : ndarray, shape (count,)
        Transition altitudes z_t [m], increasing from z_t,min to z_t,max.
    deployment_altitude_m : ndarray, shape (count,)
        Commanded main deployment altitudes z_t + z_inf [m].  The simulator checks them at its
        10 Hz sensor updates, so the main opens up to one drogue step (~4 m) lower.
    impact_xy_m : ndarray, shape (count, 2)
        Nominal ground impacts (north, east) [m].
    release_xy_m : ndarray, shape (2,)
        Release point (north, east) [m].
    release_altitude_m : float
        Release altitude above ground [m].
    z_inf_m : float
        Inflation distance z_inf [m] (thesis Chapter 3).
    warnings : tuple of str
        Notes from the simulator (e.g. a main deployed at a low snatch speed).
    """

    transition_altitude_m: np.ndarray
    deployment_altitude_m: np.ndarray
    impact_xy_m: np.ndarray
    release_xy_m: np.ndarray
    release_altitude_m: float
    z_inf_m: float
    warnings: tuple = ()

    def __post_init__(self):
        for name in ("transition_altitude_m", "deployment_altitude_m", "impact_xy_m",
                     "release_xy_m"):
            a = np.array(getattr(self, name), dtype=float)
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    @property
    def length_m(self) -> float:
        """Length of the line along its samples [m]."""
        return float(np.linalg.norm(np.diff(self.impact_xy_m, axis=0), axis=1).sum())

    def impact_at(self, transition_altitude_m):
        """Impact point [m] for transition altitude(s) z_t [m], linear between samples.

        Parameters
        ----------
        transition_altitude_m : float or array_like, shape (M,)
            Within the line's window.

        Returns
        -------
        ndarray, shape (2,) or (M, 2)
            Impact (north, east) [m].

        Notes
        -----
        Between samples this interpolates; a fresh simulation at an off-sample z_t can differ by
        a few metres, because the simulated deployment is quantized to sensor updates.
        """
        z = finite_array("transition_altitude_m", transition_altitude_m)
        lo, hi = float(self.transition_altitude_m[0]), float(self.transition_altitude_m[-1])
        bad = (z < lo) | (z > hi)
        if bad.any():
            in_range("transition_altitude_m", float(z[bad].flat[0]), lo, hi)
        zs = self.transition_altitude_m
        out = np.stack([np.interp(z, zs, self.impact_xy_m[:, 0]),
                        np.interp(z, zs, self.impact_xy_m[:, 1])], axis=-1)
        return out

    def nearest(self, point_xy_m):
        """The point of the line closest to ``point_xy_m``, as a transition altitude.

        The line is the polyline through the samples; z_t is interpolated linearly along the
        segment that holds the closest point.

        Parameters
        ----------
        point_xy_m : array_like, shape (2,) or (M, 2)
            Ground point(s) (north, east) [m].

        Returns
        -------
        z_t : float or ndarray (M,)
            Transition altitude [m] whose (interpolated) impact is closest to the point.
        distance_m : float or ndarray (M,)
            Distance from the point to the line [m] (the cross-line miss the transition altitude
            cannot correct, thesis Chapter 3).
        """
        p = finite_array("point_xy_m", point_xy_m)
        if p.shape[-1] != 2 or p.ndim > 2:
            raise InputError("point_xy_m", p, "must be [north, east] or an (M, 2) array")
        single = p.ndim == 1
        p = np.atleast_2d(p)
        a = self.impact_xy_m[:-1]                     # (S, 2) segment starts
        d = np.diff(self.impact_xy_m, axis=0)         # (S, 2) segment vectors
        dd = np.einsum("sk,sk->s", d, d)
        rel = p[:, None, :] - a[None, :, :]           # (M, S, 2)
        with np.errstate(invalid="ignore", divide="ignore"):
            s = np.where(dd > 0, np.einsum("msk,sk->ms", rel, d) / dd, 0.0)
        s = np.clip(s, 0.0, 1.0)
        foot = a[None] + s[..., None] * d[None]
        dist = np.linalg.norm(p[:, None, :] - foot, axis=-1)
        k = np.argmin(dist, axis=1)
        rows = np.arange(p.shape[0])
        zs = self.transition_altitude_m
        z = zs[k] + s[rows, k] * (zs[k + 1] - zs[k])
        dmin = dist[rows, k]
        if single:
            return float(z[0]), float(dmin[0])
        return z, dmin

    def to_dataset(self):
        """The line as an xarray Dataset along ``transition_altitude_m``."""
        import xarray as xr

        dim = "transition_altitude_m"
        return xr.Dataset(
            {"impact_x_m": (dim, self.impact_xy_m[:, 0], {"units": "m", "long_name": "north"}),
             "impact_y_m": (dim, self.impact_xy_m[:, 1], {"units": "m", "long_name": "east"}),
             "deployment_altitude_m": (dim, self.deployment_altitude_m, {"units": "m"})},
            coords={dim: (dim, self.transition_altitude_m, {"units": "m"})},
            attrs={"release_x_m": float(self.release_xy_m[0]),
                   "release_y_m": float(self.release_xy_m[1]),
                   "release_altitude_m": self.release_altitude_m, "z_inf_m": self.z_inf_m,
                   "frame": "x north, y east, altitude above ground positive up (airdrop.frame)"})


@dataclass(frozen=True, eq=False)
class CARP:
    """A computed air release point and the line of control from it.

    Attributes
    ----------
    release_xy_m : ndarray, shape (2,)
        Release point (north, east) [m].
    release_altitude_m : float
        Release altitude above ground [m].
    target_xy_m : ndarray, shape (2,)
        Aim point on the ground [m] (the peak of phi_PI or the given point).
    aim_transition_m : float
        Transition altitude z_t [m] at which the nominal drop passes through the target.
    line_of_control : LineOfControl
        The nominal line of control from ``release_xy_m``.
    iterations : int
        Release-point corrections applied (1 in horizontally uniform winds).
    miss_m : float
        Distance [m] from the target to the simulated nominal impact with the main deployed at
        ``aim_transition_m + z_inf``.
    converged : bool
        ``miss_m <= tol_m``.  When False, the best iterate is returned and ``warnings`` says so.
    warnings : tuple of str
        Structured notes (non-convergence, simulator notes).
    """

    release_xy_m: np.ndarray
    release_altitude_m: float
    target_xy_m: np.ndarray
    aim_transition_m: float
    line_of_control: LineOfControl
    iterations: int
    miss_m: float
    converged: bool = True
    warnings: tuple = ()

    def __post_init__(self):
        for name in ("release_xy_m", "target_xy_m"):
            a = np.array(getattr(self, name), dtype=float)
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    @property
    def deployment_altitude_m(self) -> float:
        """Altitude at which to deploy the main for the aim, z_t + z_inf [m]."""
        return self.aim_transition_m + self.line_of_control.z_inf_m


class _PerDropAltitude:
    """Static policy: drop ``i`` deploys its main at ``altitude_m[i]``."""

    static = True

    def __init__(self, altitude_m):
        self.altitude_m = np.asarray(altitude_m, float)

    def transition_altitude(self, time_s, state, index):
        return self.altitude_m[np.asarray(index)]


# -- validation (once, at the edge) --------------------------------------------------------------

def _window(z_min_m, z_max_m):
    lo = in_range("z_min_m", z_min_m, 0.0, math.inf)
    hi = in_range("z_max_m", z_max_m, 0.0, math.inf)
    if not lo < hi:
        raise InputError("z_min_m", z_min_m, f"must be < z_max_m = {hi:g} m")
    return lo, hi


def _setup(wind, release_altitude_m, vehicle, atmosphere, z_min_m, z_max_m, z_inf_m, count):
    if not isinstance(wind, WindField):
        raise InputError("wind", type(wind).__name__, "must be an airdrop.wind.WindField")
    if vehicle is not None and not isinstance(vehicle, Vehicle):
        raise InputError("vehicle", type(vehicle).__name__, "must be an airdrop.Vehicle")
    if atmosphere is not None and not isinstance(atmosphere, Atmosphere):
        raise InputError("atmosphere", type(atmosphere).__name__,
                         "must be an airdrop.atmosphere.Atmosphere")
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 2:
        raise InputError("count", count, "must be an integer >= 2")
    lo, hi = _window(z_min_m, z_max_m)
    vehicle = vehicle or Vehicle()
    if z_inf_m is None:
        z_inf = inflation_distance(vehicle, atmosphere=atmosphere)
    else:
        z_inf = in_range("z_inf_m", z_inf_m, 0.0, math.inf)
    h = positive("release_altitude_m", release_altitude_m)
    if not h > hi + z_inf:
        raise InputError("release_altitude_m", release_altitude_m,
                         f"must be above the highest deployment altitude z_max_m + z_inf_m = "
                         f"{hi + z_inf:g} m")
    return vehicle, lo, hi, z_inf, h


def _xy(field, value):
    a = finite_array(field, value)
    if a.shape != (2,):
        raise InputError(field, a.tolist() if a.size < 10 else a, "must be [north, east] in m")
    return a


def _impacts(release_xy, h, z_t, z_inf, wind, vehicle, atmosphere, velocity):
    """One batched nominal simulation: a drop per transition altitude in ``z_t``."""
    n = z_t.size
    release = Release(np.full(n, release_xy[0]), np.full(n, release_xy[1]), h,
                      velocity_ms=velocity)
    r = simulate(release, _PerDropAltitude(z_t + z_inf), wind, vehicle, atmosphere=atmosphere)
    status = r.impacts.status.values
    landed = np.isfinite(r.impacts.impact_x_m.values)
    if not landed.all():
        i = int(np.flatnonzero(~landed)[0])
        raise InputError("release", release_xy.tolist(),
                         f"the drop with z_t = {z_t[i]:g} m did not land "
                         f"({STATUS_NAMES.get(int(status[i]), status[i])})")
    return r.impact_xy, tuple(r.warnings)


# -- public API ----------------------------------------------------------------------------------

def line_of_control(release_xy_m, release_altitude_m, wind: WindField, *,
                    vehicle: Vehicle | None = None, atmosphere: Atmosphere | None = None,
                    z_min_m: float = Z_T_MIN_M, z_max_m: float = Z_T_MAX_M,
                    z_inf_m: float | None = None, count: int = 41,
                    release_velocity_ms=None) -> LineOfControl:
    """The nominal line of control from a release point.

    ``count`` drops with transition altitudes evenly spaced over [z_min_m, z_max_m] are simulated
    in one batched call (nominal parameters, main deployed at z_t + z_inf).

    Parameters
    ----------
    release_xy_m : array_like, shape (2,)
        Release point (north, east) [m].
    release_altitude_m : float
        Release altitude above ground [m]; must exceed ``z_max_m + z_inf_m``.
    wind : WindField
        Nominal wind.
    vehicle : Vehicle, optional
        Appendix B vehicle by default.
    atmosphere : Atmosphere, optional
        :class:`~airdrop.atmosphere.ThesisAtmosphere` by default.
    z_min_m, z_max_m : float
        Transition altitude window z_t,min, z_t,max [m] (Table B1: 240 m, 1,000 m).
    z_inf_m : float, optional
        Inflation distance [m]; computed by :func:`~airdrop.simulate.inflation_distance`
        (~128 m for the Appendix B vehicle; the thesis uses 130 m) when omitted.
    count : int
        Number of samples along the line (>= 2).
    release_velocity_ms : array_like of shape (3,), optional
        Package velocity at release (north, east, up) [m s-1]; at rest relative to the air by
        default.

    Returns
    -------
    LineOfControl

    Raises
    ------
    InputError
        For a bad window, count, altitude or release point, or a drop that leaves the wind data.

    Notes
    -----
    Thesis Chapter 3 ("Transition Altitude Optimization"): the line of control is fixed at
    release by the wind field; Figs. 5.7 (wind stick: the line translates with the release point)
    and 5.14 (3D WRF winds).  A higher z_t means longer under the main, hence more drift: the
    impact moves downwind as z_t grows.

    Examples
    --------
    >>> from airdrop import ConstantWind
    >>> loc = line_of_control((0.0, 0.0), 4000.0, ConstantWind([0.0, 7.0, 0.0]), count=3)
    >>> bool(loc.impact_xy_m[-1, 1] > loc.impact_xy_m[0, 1])   # higher z_t, further downwind
    True
    """
    vehicle, lo, hi, z_inf, h = _setup(wind, release_altitude_m, vehicle, atmosphere, z_min_m,
                                       z_max_m, z_inf_m, count)
    xy = _xy("release_xy_m", release_xy_m)
    z_t = np.linspace(lo, hi, int(count))
    imp, notes = _impacts(xy, h, z_t, z_inf, wind, vehicle, atmosphere, release_velocity_ms)
    return LineOfControl(z_t, z_t + z_inf, imp, xy, h, z_inf, notes)


def peak_of(distribution, *, resolution_m: float | None = None, refine_levels: int = 8):
    """Location of the highest value of a desired impact distribution.

    A dense grid over the distribution's support box, then a zoom: a 21 x 21 grid of +-1 cell
    around the best point, re-centred only on strictly higher values, shrunk five-fold per level.
    Deterministic.

    Parameters
    ----------
    distribution : ImpactDistribution
        Anything with ``pdf(x, y)`` (vectorized) and ``bounds() -> (x_min, x_max, y_min,
        y_max)`` [m].
    resolution_m : float, optional
        Cell size of the coarse grid [m]; by default 1/400 of the longer side of the box.
        Features narrower than a cell may be missed.
    refine_levels : int
        Zoom levels (0 keeps the grid point).

    Returns
    -------
    (x, y) : tuple of float
        North, east [m].

    Notes
    -----
    Where the maximum is a plateau (a uniform component, thesis Case 9) the coarse grid's tied
    maxima are resolved to the tied point nearest their centroid, which for a convex plateau is
    its middle; the zoom never leaves a plateau, as it moves only to strictly higher values.
    Exclusion regions are respected because ``pdf`` is zero there.
    """
    if not (hasattr(distribution, "pdf") and hasattr(distribution, "bounds")):
        raise InputError("distribution", type(distribution).__name__,
                         "must have pdf(x, y) and bounds() (an ImpactDistribution)")
    x0, x1, y0, y1 = (float(v) for v in distribution.bounds())
    span = max(x1 - x0, y1 - y0)
    res = span / 400.0 if resolution_m is None else positive("resolution_m", resolution_m)
    if isinstance(refine_levels, bool) or not isinstance(refine_levels, (int, np.integer)) \
            or refine_levels < 0:
        raise InputError("refine_levels", refine_levels, "must be an integer >= 0")
    nx = int(min(4001, max(2, math.ceil((x1 - x0) / res) + 1)))
    ny = int(min(4001, max(2, math.ceil((y1 - y0) / res) + 1)))
    xs = np.linspace(x0, x1, nx)
    ys = np.linspace(y0, y1, ny)
    vals = np.empty((nx, ny))
    for rows in np.array_split(np.arange(nx), max(1, nx * ny // 250_000)):
        X, Y = np.meshgrid(xs[rows], ys, indexing="ij")
        vals[rows] = distribution.pdf(X, Y)
    vmax = float(vals.max())
    if not vmax > 0:
        raise InputError("resolution_m", res, "the grid found no positive density; use a finer "
                         "resolution")
    ti, tj = np.nonzero(plateau_mask(vals, axis=None))
    pts = np.column_stack([xs[ti], ys[tj]])
    best = pts[np.argmin(np.linalg.norm(pts - pts.mean(axis=0), axis=1))]
    v_best = float(distribution.pdf(best[0], best[1]))
    hx, hy = (x1 - x0) / (nx - 1), (y1 - y0) / (ny - 1)
    u = np.linspace(-1.0, 1.0, 21)
    for _ in range(int(refine_levels)):
        X, Y = np.meshgrid(best[0] + hx * u, best[1] + hy * u, indexing="ij")
        v = distribution.pdf(X, Y)
        k = np.unravel_index(int(np.argmax(v)), v.shape)
        if v[k] > v_best:
            best, v_best = np.array([X[k], Y[k]]), float(v[k])
        hx, hy = hx / 5.0, hy / 5.0
    return float(best[0]), float(best[1])


def _fixed_point(target, nominal, tol: float, max_iterations: int) -> tuple:
    """``release <- release + (target - impact)`` from ``target`` (``nominal(release)``: the
    impacts of :func:`_impacts`, whose first is the aim drop's) until the miss is
    within ``tol``, ``max_iterations`` corrections or three without progress: ``(miss,
    release, iterations)`` of the best release found (see :func:`carp`)."""
    release = target.copy()
    imp = nominal(release)[0][0]
    miss = float(np.linalg.norm(target - imp))
    best = (miss, release)
    iterations, stalled = 0, 0
    while miss > tol and iterations < max_iterations and stalled < 3:
        release = release + (target - imp)
        iterations += 1
        imp = nominal(release)[0][0]
        miss = float(np.linalg.norm(target - imp))
        if miss < best[0]:
            best, stalled = (miss, release), 0
        else:
            stalled += 1
    return best[0], best[1], iterations


def carp(distribution_or_point, wind: WindField, release_altitude_m: float, *,
         vehicle: Vehicle | None = None, atmosphere: Atmosphere | None = None,
         z_min_m: float = Z_T_MIN_M, z_max_m: float = Z_T_MAX_M, z_inf_m: float | None = None,
         aim_transition_m: float | None = None, tol_m: float = 1.0, max_iterations: int = 20,
         count: int = 41, release_velocity_ms=None) -> CARP:
    """The computed air release point (CARP) for a desired impact distribution or point.

    Finds the release point from which the nominal line of control passes through the target,
    the highest value of the distribution (:func:`peak_of`) or the given point, at transition
    altitude ``aim_transition_m``.  The default aim is the middle of the window: the package then
    arrives with as much transition authority upwind (lower z_t) as downwind (higher z_t), so
    the onboard optimizer (thesis Eqs. 35-36) can correct wind and model errors both ways.

    Parameters
    ----------
    distribution_or_point : ImpactDistribution or array_like, shape (2,)
        Desired impact distribution phi_PI, or an aim point (north, east) [m].
    wind : WindField
        Nominal wind.
    release_altitude_m : float
        Release altitude above ground [m].
    vehicle, atmosphere, z_min_m, z_max_m, z_inf_m, count, release_velocity_ms
        As in :func:`line_of_control`.
    aim_transition_m : float, optional
        Transition altitude z_t [m] at which to pass through the target, in the window;
        ``(z_min_m + z_max_m) / 2`` by default.
    tol_m : float
        Allowed miss [m] of the nominal drop at the aim.
    max_iterations : int
        Most release-point corrections.

    Returns
    -------
    CARP
        With ``converged=False`` and a note in ``warnings`` (not an exception) when the iteration
        did not reach ``tol_m``; the release with the smallest miss is returned then.

    Raises
    ------
    InputError
        For bad input, or when a drop leaves the wind data.

    Notes
    -----
    Fixed-point iteration ``release <- release + (target - impact(aim))``, each step one nominal
    simulation of the aim drop (main deployed at aim + z_inf).  In horizontally uniform winds
    (constant, profile) the drift does not depend on the release point, so one correction is
    exact.  In a 3D field the error contracts by roughly (wind gradient x fall time) per step.
    The simulator deploys the main at its 10 Hz sensor updates, so in a 3D field with varying
    vertical wind the impact can jump by a few metres as the release moves; a ``tol_m`` below
    that may then be unreachable, and the iteration stops early once the miss stalls.

    The thesis picks the CARP (and heading) from the back-propagated PDF, which it leaves to
    ref. [12] (Chapter 1); this is the deterministic nominal-parameter counterpart.  Window:
    Appendix B, Table B1; z_inf: Chapter 3.
    """
    vehicle, lo, hi, z_inf, h = _setup(wind, release_altitude_m, vehicle, atmosphere, z_min_m,
                                       z_max_m, z_inf_m, count)
    aim = 0.5 * (lo + hi) if aim_transition_m is None else \
        in_range("aim_transition_m", aim_transition_m, lo, hi)
    tol = positive("tol_m", tol_m)
    if isinstance(max_iterations, bool) or not isinstance(max_iterations, (int, np.integer)) \
            or max_iterations < 1:
        raise InputError("max_iterations", max_iterations, "must be an integer >= 1")
    target = (np.array(peak_of(distribution_or_point)) if hasattr(distribution_or_point, "pdf")
              else _xy("target", distribution_or_point))
    nominal = partial(_impacts, h=h, z_t=np.array([aim]), z_inf=z_inf, wind=wind,
                      vehicle=vehicle, atmosphere=atmosphere, velocity=release_velocity_ms)
    miss, release, iterations = _fixed_point(target, nominal, tol, max_iterations)
    converged = miss <= tol
    notes = []
    if not converged:
        notes.append(f"CARP iteration stopped after {iterations} correction(s) with a miss of "
                     f"{miss:.2f} m > tol_m = {tol:g} m; the best release point is returned")
    line = line_of_control(release, h, wind, vehicle=vehicle, atmosphere=atmosphere,
                           z_min_m=lo, z_max_m=hi, z_inf_m=z_inf, count=count,
                           release_velocity_ms=release_velocity_ms)
    notes.extend(w for w in line.warnings if w not in notes)
    return CARP(release, h, target, aim, line, iterations, miss, converged, tuple(notes))
