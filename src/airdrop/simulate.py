"""Simulate complete HALO drops: release -> drogue -> main inflation -> main -> ground.

One call simulates a batch of drops (different release points and parameter draws) through the
numba kernel of :mod:`airdrop.core.drop`; a single drop is a batch of one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .atmosphere import Atmosphere, ThesisAtmosphere
from .core import drop as kernel
from .core import terrain as ground
from .errors import InputError, finite_array, in_range, positive
from .model import DropModel
from .policy import TransitionPolicy
from .uncertainty import Parameters
from .vehicle import Vehicle, steady_descent_rate
from .wind import WindField

if TYPE_CHECKING:  # xarray is imported where results are built: ~0.4 s that the re-plan
    import xarray as xr  # path (airdrop plan --onboard) does without

STATUS_NAMES = {kernel.RUNNING: "running", kernel.LANDED: "landed",
                kernel.LEFT_WIND_DOMAIN: "left wind domain", kernel.TIME_LIMIT: "time limit",
                kernel.OFF_TERRAIN: "off terrain", kernel.DIVERGED: "diverged"}

#: The ``altitude_reference`` attribute of every altitude in the outputs.
DATUM = "datum"
MSL = "mean sea level"
GROUND_BELOW = "ground below the package"


#: Drop-steps the kernel integrates per call: between calls Python runs, so Ctrl-C
#: (KeyboardInterrupt) is seen within a fraction of a second however long the drops take.  The
#: drops are independent and the kernel restarts exactly where it stopped (state, phase and the
#: global step index), so the numbers do not depend on it.
DROP_STEPS_PER_CALL = 500_000

#: Most time steps one drop may take (a fall of 10^6 s at 0.1 s): beyond it a scenario is not
#: a drop (a package that hardly descends, a tiny step) and would run for hours.
MAX_STEPS = 10_000_000
PHASE_NAMES = {kernel.DROGUE: "drogue", kernel.INFLATING: "inflating", kernel.MAIN: "main"}


@dataclass(frozen=True)
class Release:
    """Where and how drops leave the aircraft (arrays broadcast over the batch).

    Parameters
    ----------
    x_m, y_m : array_like
        Release position, north and east [m].
    altitude_m : array_like
        Release altitude above the datum [m] (the ground, on flat ground at the datum); with
        terrain it must be above the ground under the release point.
    velocity_ms : array_like of shape (3,) or (N, 3), optional
        Initial velocity ``(north, east, up)`` [m s-1], e.g. the aircraft's; ``None`` starts the
        package at rest relative to the air (velocity equal to the local wind).
    """

    x_m: np.ndarray | float = 0.0
    y_m: np.ndarray | float = 0.0
    altitude_m: np.ndarray | float = 4000.0
    velocity_ms: np.ndarray | None = None

    def __post_init__(self):
        for k in ("x_m", "y_m", "altitude_m"):
            object.__setattr__(self, k, np.atleast_1d(finite_array(f"release.{k}",
                                                                   getattr(self, k))))
        if np.any(self.altitude_m <= 0):
            raise InputError("release.altitude_m", float(self.altitude_m.min()), "must be > 0")
        if self.velocity_ms is not None:
            v = finite_array("release.velocity_ms", self.velocity_ms)
            if v.shape[-1] != 3 or v.ndim > 2:
                raise InputError("release.velocity_ms", v, "must be [north, east, up] per drop")
            object.__setattr__(self, "velocity_ms", np.atleast_2d(v))

    def size(self) -> int:
        shapes = [self.x_m.shape, self.y_m.shape, self.altitude_m.shape]
        if self.velocity_ms is not None:
            shapes.append(self.velocity_ms.shape[:1])
        try:
            return int(np.prod(np.broadcast_shapes(*shapes)))
        except ValueError:
            raise InputError("release", [s for s in shapes],
                             "x_m, y_m, altitude_m and velocity_ms must broadcast to one length") \
                from None


@dataclass
class DropResult:
    """What :func:`simulate` returns.

    Attributes
    ----------
    impacts : xarray.Dataset
        One row per drop (dimension ``run``): impact point and time, the ground's height and
        elevation there, transition altitude (above the datum and above the ground below) and
        time, main opening time, status, and the parameters used; every altitude names its
        reference in ``altitude_reference``.
    history : xarray.Dataset or None
        Full state history (dimensions ``run``, ``step``) when requested.
    warnings : list of str
        Structured notes about the run (drops that never deployed, ...).
    """

    impacts: xr.Dataset
    history: xr.Dataset | None = None
    warnings: list[str] = field(default_factory=list)

    @property
    def impact_xy(self) -> np.ndarray:
        """Impact points ``(N, 2)`` [m] (north, east)."""
        return np.column_stack([self.impacts.impact_x_m.values, self.impacts.impact_y_m.values])


def simulate(release: Release, policy: TransitionPolicy, wind: WindField,
             vehicle: Vehicle | None = None, parameters: Parameters | None = None, *,
             atmosphere: Atmosphere | None = None, time_step_s: float = 0.1,
             sensor_rate_hz: float = 10.0, max_time_s: float | None = None,
             record_history: bool = False, terrain: ground.TerrainTable | None = None,
             min_deploy_height_m: float | None = None) -> DropResult:
    """Simulate a batch of complete HALO drops (:func:`fly` with the model built from the
    keyword arguments).

    Parameters
    ----------
    release : Release
        Release points (broadcast against ``parameters``).
    policy : TransitionPolicy
        Queried at ``sensor_rate_hz`` with the measured state of drops still under the drogue.
    wind : WindField
        Nominal wind; each drop's wind is scaled and rotated by its parameters (Eq. 22-25).
    vehicle : Vehicle, optional
        Appendix B vehicle by default.
    parameters : Parameters, optional
        Per-drop uncertain parameters; nominal if omitted.
    atmosphere : Atmosphere, optional
        :class:`~airdrop.atmosphere.ThesisAtmosphere` (Eq. 21) by default.
    time_step_s : float
        RK4 step [s]; the thesis uses 0.1 s.
    sensor_rate_hz : float
        Policy query rate [Hz]; its period must be a whole number of steps.
    max_time_s : float, optional
        Time limit [s]; by default three times the fall time at the main's sea-level rate.
    record_history : bool
        Keep the full state history.
    terrain : TerrainTable or Terrain, optional
        Ground heights above the datum (:mod:`airdrop.core.terrain`; an ``airdrop.Terrain`` is
        sampled at the datum with its ``table`` method); drops land where their trajectory
        meets its surface.  ``None``: flat ground at the datum, exactly the
        flat-ground model.  The datum is ``atmosphere.ground_elevation_m`` above mean sea level
        (0 for an atmosphere without one); density is taken at altitude plus that elevation.
    min_deploy_height_m : float, optional
        Deployment floor [m above the ground under the package]: the main is deployed at the
        first sensor update at which the package is this low above the ground, whatever the
        policy asked (the thesis's z_min + z_inf, now above the local ground).  ``None``: none.

    Returns
    -------
    DropResult
        Altitudes in it say their reference in an ``altitude_reference`` attribute: the datum
        (state, release, transition, impact ground height), mean sea level
        (``impact_ground_elevation_m``) or the ground below the package
        (``transition_height_agl_m``).
    """
    model = DropModel(vehicle, atmosphere, time_step_s, sensor_rate_hz)
    return fly(release, policy, wind, model, parameters, max_time_s=max_time_s,
               record_history=record_history, terrain=terrain,
               min_deploy_height_m=min_deploy_height_m)


def fly(release: Release, policy: TransitionPolicy, wind: WindField, model: DropModel,
        parameters: Parameters | None = None, *, max_time_s: float | None = None,
        record_history: bool = False, terrain: ground.TerrainTable | None = None,
        min_deploy_height_m: float | None = None) -> DropResult:
    """Simulate a batch of complete HALO drops with the settings of ``model``.

    Parameters
    ----------
    release, policy, wind, parameters, max_time_s, record_history, terrain, min_deploy_height_m
        As for :func:`simulate`.
    model : DropModel
        Vehicle, atmosphere, time step and sensor rate.

    Returns
    -------
    DropResult
    """
    vehicle, atmosphere = model.vehicle, model.atmosphere
    dt = model.time_step_s
    n, parameters, x, y, h = _batch(release, parameters, vehicle)
    top = float(h.max())
    datum_m = float(getattr(atmosphere, "ground_elevation_m", 0.0))
    table = _checked_terrain(terrain, datum_m)
    tt = ground.kernel_tuple(table)
    floor = -math.inf if min_deploy_height_m is None else \
        in_range("simulation.min_deploy_height_m", min_deploy_height_m, 0.0, 1e5)
    _check_release_above_ground(tt, x, y, h)
    bottom = min(0.0, float(table.height_m.min()))
    max_time_s, kmax = _step_limit(max_time_s, model, top, bottom)

    wgrid = wind.kernel_grid()
    drops = _Drops.start(release, wind, parameters, x, y, h, kmax, vehicle, record_history)
    atmos = atmosphere.table(top + 200.0, bottom_m=bottom)
    args = (vehicle.kernel_tuple(), atmos, wgrid, tt, floor, dt)
    _run_policy(drops, policy, args, dt, kmax, model.steps_per_update, h, record_history)
    status, state = drops.status, drops.state
    status[status == kernel.RUNNING] = kernel.TIME_LIMIT

    if np.any(status == kernel.LEFT_WIND_DOMAIN):
        i = int(np.flatnonzero(status == kernel.LEFT_WIND_DOMAIN)[0])
        wind.raise_outside(*state[i, :3])
    warnings = _run_warnings(drops, table, floor, max_time_s)
    impacts = _impacts_dataset(drops, x, y, h, parameters, datum_m, model, {
        "terrain": "flat at the datum" if terrain is None else _extent_text(table),
        "min_deploy_height_m": "none" if min_deploy_height_m is None else floor})
    history = _history_dataset(drops.hist, status, tt) if record_history else None
    if history is not None:
        history.attrs["datum_elevation_m"] = datum_m
    return DropResult(impacts, history, warnings)


def _batch(release: Release, parameters: Parameters | None, vehicle: Vehicle):
    """The batch size, its parameters (nominal when None) and the release points broadcast to it.

    Returns
    -------
    n : int
        Number of drops (the release points', or the parameters' for a single release point).
    parameters : Parameters
    x, y, h : ndarray of shape (n,)
        Release north, east [m] and altitude [m above the datum], as float copies.
    """
    n = release.size()
    if parameters is None:
        parameters = Parameters.nominal(vehicle.main.drag_coefficient, n)
    elif len(parameters) != n:
        if n != 1:
            raise InputError("parameters", f"{len(parameters)} drops",
                             f"must match the {n} release points")
        n = len(parameters)
    x = np.broadcast_to(release.x_m, (n,)).astype(float)
    y = np.broadcast_to(release.y_m, (n,)).astype(float)
    h = np.broadcast_to(release.altitude_m, (n,)).astype(float)
    return n, parameters, x, y, h


def _check_release_above_ground(tt, x, y, h):
    """Raise :class:`~airdrop.errors.InputError` for the release point deepest at or below the
    ground of the kernel terrain tuple ``tt`` (altitudes ``h`` [m above the datum])."""
    g_release = ground.heights(tt, x, y)[0]
    if np.any(h <= g_release):
        i = int(np.argmax(g_release - h))
        raise InputError("release.altitude_m", float(h[i]),
                         f"must be above the ground under the release point ({x[i]:.0f}, "
                         f"{y[i]:.0f}) m: {g_release[i]:.1f} m above the datum")


def _step_limit(max_time_s: float | None, model: DropModel, top: float, bottom: float):
    """The time limit [s] (by default three times the fall from ``top`` to ``bottom`` [m] at the
    main's sea-level rate, Eq. 31, plus 60 s) and the number of steps it takes, checked against
    :data:`MAX_STEPS`."""
    dt = model.time_step_s
    if max_time_s is None:
        vehicle = model.vehicle
        v_main = float(steady_descent_rate(vehicle.main, vehicle.mass_kg, 0.0, model.atmosphere))
        max_time_s = 3.0 * (top - bottom) / v_main + 60.0
    positive("simulation.max_time_s", max_time_s)
    kmax = int(math.ceil(max_time_s / dt))
    if kmax > MAX_STEPS:
        raise InputError("simulation.max_time_s", max_time_s,
                         f"with time_step_s = {dt:g} s it needs {kmax:.3g} steps per drop; must "
                         f"be <= {MAX_STEPS:.0e} steps (a longer step, a shorter limit, or a "
                         "package that descends faster)")
    return max_time_s, kmax


@dataclass
class _Drops:
    """The arrays that :func:`airdrop.core.drop.run_drops` updates in place, one row per drop
    (state ``x, y, h, vx, vy, vh``, phase, status, transition and opening times, transition
    altitude above the datum and above the ground, floor flag, impact row, history), and the
    per-drop main drag coefficient and wind rotation/scale (Eq. 22-25)."""

    state: np.ndarray
    phase: np.ndarray
    status: np.ndarray
    t_dep: np.ndarray
    t_open: np.ndarray
    dep_alt: np.ndarray
    dep_agl: np.ndarray
    floor_hit: np.ndarray
    impact: np.ndarray
    hist: np.ndarray
    cd: np.ndarray
    cosd: np.ndarray
    sind: np.ndarray
    scale: np.ndarray

    @classmethod
    def start(cls, release, wind, parameters, x, y, h, kmax, vehicle, record_history):
        """Drops at their release points under the drogue: velocity the release's, or the local
        wind scaled and rotated by each drop's parameters (at rest relative to the air)."""
        n = len(x)
        cosd = np.cos(parameters.wind_direction_offset_rad)
        sind = np.sin(parameters.wind_direction_offset_rad)
        scale = parameters.wind_magnitude_scale.astype(float)
        w0 = wind.velocity(x, y, h)  # raises for release points outside the wind field
        wn = scale * (cosd * w0[:, 0] - sind * w0[:, 1])
        we = scale * (sind * w0[:, 0] + cosd * w0[:, 1])
        state = np.empty((n, 6))
        state[:, 0], state[:, 1], state[:, 2] = x, y, h
        if release.velocity_ms is None:
            state[:, 3], state[:, 4], state[:, 5] = wn, we, w0[:, 2]
        else:
            state[:, 3:] = np.broadcast_to(release.velocity_ms, (n, 3))
        if record_history:
            hist = np.full((n, kmax + 1, 9), np.nan)
            hist[:, 0, 0] = 0.0
            hist[:, 0, 1:7] = state
            hist[:, 0, 7] = kernel.DROGUE
            hist[:, 0, 8] = vehicle.drogue.radius_m
        else:
            hist = kernel.empty_history()
        return cls(state, np.full(n, kernel.DROGUE, dtype=np.int64),
                   np.full(n, kernel.RUNNING, dtype=np.int64), np.full(n, np.nan),
                   np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan),
                   np.zeros(n, dtype=np.int64), np.full((n, 7), np.nan), hist,
                   parameters.main_drag_coefficient.astype(float), cosd, sind, scale)

    def advance(self, z_dep, k0, k1, args, sps, record_history):
        """Integrate the running drops from global step ``k0`` to ``k1``, in kernel calls of
        about :data:`DROP_STEPS_PER_CALL` drop-steps (so Ctrl-C is seen between them)."""
        status = self.status
        step = max(1, DROP_STEPS_PER_CALL // max(1, int(np.sum(status == kernel.RUNNING))))
        for a in range(k0, k1, step):
            if not np.any(status == kernel.RUNNING):
                break
            kernel.run_drops(self.state, self.phase, status, self.t_dep, self.t_open,
                             self.dep_alt, self.dep_agl, self.floor_hit, self.impact, z_dep,
                             self.cd, self.cosd, self.sind, self.scale, *args, a,
                             min(a + step, k1), sps, self.hist, record_history)


def _run_policy(drops: _Drops, policy: TransitionPolicy, args, dt, kmax, sps, h,
                record_history):
    """Fly ``drops`` for up to ``kmax`` steps of ``dt`` [s] (``args``: the kernel's vehicle,
    atmosphere, wind, terrain, floor and step), asking ``policy`` for the transition altitudes:
    once for a static policy (checked within ``[0, h]``), else every ``sps`` steps for the drops
    still under the drogue (a non-finite answer means not yet)."""
    n = len(h)
    state, phase, status = drops.state, drops.phase, drops.status
    z_dep = np.full(n, -np.inf)
    if policy.static:
        z_dep[:] = _checked_altitudes(policy.transition_altitude(0.0, state.copy(),
                                                                 np.arange(n)), n, h)
        drops.advance(z_dep, 0, kmax, args, sps, record_history)
        return
    k = 0
    while k < kmax:
        deciding = (phase == kernel.DROGUE) & (status == kernel.RUNNING)
        if not deciding.any():
            break
        idx = np.flatnonzero(deciding)
        z = policy.transition_altitude(k * dt, state[idx], idx)
        z = np.asarray(z, float)
        if z.shape != (int(deciding.sum()),):
            raise InputError("policy.transition_altitude", z,
                             f"must return one altitude per drop ({int(deciding.sum())})")
        z_dep[deciding] = np.where(np.isfinite(z), z, -np.inf)
        drops.advance(z_dep, k, min(k + sps, kmax), args, sps, record_history)
        k += sps
    if k < kmax:
        drops.advance(z_dep, k, kmax, args, sps, record_history)


def _run_warnings(drops: _Drops, table: ground.TerrainTable, floor: float,
                  max_time_s: float) -> list[str]:
    """The notes of :attr:`DropResult.warnings` for the flown ``drops``: never deployed, slow
    opening (Eq. 14), diverged, off the terrain ``table``, deployed by the ``floor`` [m above
    the ground], not landed within ``max_time_s`` [s]."""
    status, state, t_open = drops.status, drops.state, drops.t_open
    warnings: list[str] = []
    never = (status == kernel.LANDED) & np.isnan(drops.dep_alt)
    if never.any():
        warnings.append(f"{int(never.sum())} drop(s) landed under the drogue: the main was "
                        "never deployed")
    slow = np.isfinite(t_open) & (t_open > 60.0)
    if slow.any():
        warnings.append(f"{int(slow.sum())} drop(s) deployed the main at a snatch speed so low "
                        f"that it takes {np.nanmax(t_open[slow]):.0f} s to open (Eq. 14); "
                        "deploy after the package has gathered speed")
    diverged = status == kernel.DIVERGED
    if diverged.any():
        warnings.append(f"{int(diverged.sum())} drop(s) diverged (a non-finite or runaway state "
                        f"at altitude {np.nanmax(state[diverged, 2]):.0f} m or below): no impact "
                        "is reported for them (NaN, status 'diverged')")
    off = status == kernel.OFF_TERRAIN
    if off.any():
        i = int(np.flatnonzero(off)[0])
        warnings.append(f"{int(off.sum())} drop(s) reached the ground outside the terrain table "
                        f"(first at x = {state[i, 0]:.0f} m, y = {state[i, 1]:.0f} m; the table "
                        f"covers {_extent_text(table)}): no impact is reported for them (NaN, "
                        "status 'off terrain')")
    by_floor = drops.floor_hit.astype(bool)
    if by_floor.any():
        warnings.append(f"{int(by_floor.sum())} drop(s) deployed the main at the deployment floor "
                        f"({floor:g} m above the ground under the package), higher than "
                        "the policy asked")
    if np.any(status == kernel.TIME_LIMIT):
        warnings.append(f"{int(np.sum(status == kernel.TIME_LIMIT))} drop(s) had not landed "
                        f"after {max_time_s:g} s")
    return warnings


def _impacts_dataset(drops: _Drops, x, y, h, parameters: Parameters, datum_m: float,
                     model: DropModel, ground_attrs: dict) -> xr.Dataset:
    """:attr:`DropResult.impacts` for the flown ``drops`` released at ``x, y, h``; the datum is
    ``datum_m`` [m above mean sea level]; ``ground_attrs`` are the ``terrain`` and
    ``min_deploy_height_m`` attributes."""
    import xarray as xr

    impact, floor_hit = drops.impact, drops.floor_hit
    ref = {"altitude_reference": DATUM}
    return xr.Dataset(
        {
            "impact_x_m": ("run", impact[:, 0], {"units": "m", "long_name": "impact north"}),
            "impact_y_m": ("run", impact[:, 1], {"units": "m", "long_name": "impact east"}),
            "impact_time_s": ("run", impact[:, 2], {"units": "s"}),
            "impact_velocity_ms": (("run", "component"), impact[:, 3:6], {"units": "m s-1"}),
            "impact_ground_height_m": ("run", impact[:, 6], {
                "units": "m", "long_name": "ground height at the impact", **ref}),
            "impact_ground_elevation_m": ("run", impact[:, 6] + datum_m, {
                "units": "m", "long_name": "ground elevation at the impact",
                "altitude_reference": MSL}),
            "transition_altitude_m": ("run", drops.dep_alt, {
                "units": "m", "long_name": "main deployment altitude", **ref}),
            "transition_height_agl_m": ("run", drops.dep_agl, {
                "units": "m", "long_name": "main deployment height above the ground under "
                "the package", "altitude_reference": GROUND_BELOW}),
            "transition_by_floor": ("run", floor_hit.astype(bool), {
                "long_name": "the main was deployed by the deployment floor "
                "(min_deploy_height_m), not the policy"}),
            "transition_time_s": ("run", drops.t_dep, {"units": "s"}),
            "opening_time_s": ("run", drops.t_open, {"units": "s", "long_name": "t0, Eq. (14)"}),
            "status": ("run", drops.status, {"flag_meanings": str(STATUS_NAMES)}),
            "release_x_m": ("run", x, {"units": "m"}),
            "release_y_m": ("run", y, {"units": "m"}),
            "release_altitude_m": ("run", h, {"units": "m", **ref}),
            "main_drag_coefficient": ("run", drops.cd),
            "wind_magnitude_scale": ("run", drops.scale),
            "wind_direction_offset_rad": ("run", parameters.wind_direction_offset_rad),
        },
        coords={"run": np.arange(len(x)), "component": ["north", "east", "up"]},
        attrs={"frame": "x north, y east, altitude above the datum positive up (airdrop.frame)",
               "datum_elevation_m": datum_m,
               "datum": f"altitudes are above the datum, {datum_m:g} m above mean sea level "
                        "(the atmosphere's ground_elevation_m)",
               **ground_attrs,
               "time_step_s": model.time_step_s, "sensor_rate_hz": model.sensor_rate_hz},
    )


def _checked_altitudes(z, n, release_alt):
    z = np.broadcast_to(np.asarray(z, float), (n,))
    bad = ~np.isfinite(z) | (z < 0.0) | (z > release_alt)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        in_range("transition.altitude_m", z[i], 0.0, float(release_alt[i]))
    return z


def _history_dataset(hist, status, terrain):
    import xarray as xr

    rows = np.isfinite(hist[:, :, 0])
    last = int(rows.sum(axis=1).max())
    hist = hist[:, :last]
    data = {name: (("run", "step"), hist[:, :, c]) for c, name in
            enumerate(kernel.HISTORY_COLUMNS)}
    ds = xr.Dataset(data, coords={"run": np.arange(hist.shape[0]), "step": np.arange(last)})
    ds["phase"].attrs["flag_meanings"] = str(PHASE_NAMES)
    for name in ("x_m", "y_m", "altitude_m", "canopy_radius_m"):
        ds[name].attrs["units"] = "m"
    ds["altitude_m"].attrs["altitude_reference"] = DATUM
    # the ground profile under the track (Fig. 5.3 with terrain)
    xs, ys = hist[:, :, 1].ravel(), hist[:, :, 2].ravel()
    ok = np.isfinite(xs) & np.isfinite(ys)
    g = np.full(xs.shape, np.nan)
    g[ok] = ground.heights(terrain, np.ascontiguousarray(xs[ok]), np.ascontiguousarray(ys[ok]))[0]
    ds["ground_height_m"] = (("run", "step"), g.reshape(hist.shape[:2]), {
        "units": "m", "long_name": "ground height under the package", "altitude_reference": DATUM})
    ds.attrs["note"] = ("Rows past a drop's landing are NaN; the last finite row of a landed drop "
                        "is the interpolated ground impact (altitude = ground_height_m there).")
    return ds


def _checked_terrain(terrain, datum_m: float) -> ground.TerrainTable:
    """``terrain`` as a validated :class:`~airdrop.core.terrain.TerrainTable` (flat at the datum
    for None; a terrain object with a ``table(datum_m)`` method, :class:`airdrop.Terrain`, is
    sampled at the datum ``datum_m`` [m above sea level])."""
    if terrain is None:
        return ground.flat_table()
    if not isinstance(terrain, ground.TerrainTable) and callable(getattr(terrain, "table", None)):
        terrain = terrain.table(datum_m)
    if not isinstance(terrain, ground.TerrainTable):
        raise InputError("terrain", type(terrain).__name__,
                         "must be an airdrop.core.terrain.TerrainTable (or None: flat ground)")
    for k in ("x0_m", "y0_m", "dx_m", "dy_m"):
        finite_array(f"terrain.{k}", getattr(terrain, k))
    positive("terrain.dx_m", terrain.dx_m)
    positive("terrain.dy_m", terrain.dy_m)
    hgt = finite_array("terrain.height_m", terrain.height_m, ndim=2)
    if hgt.min() < -12000.0 or hgt.max() > 12000.0:
        raise InputError("terrain.height_m", f"[{hgt.min():g}, {hgt.max():g}]",
                         "must lie within 12 km of the datum (heights above the datum [m])")
    return ground.TerrainTable(float(terrain.x0_m), float(terrain.y0_m), float(terrain.dx_m),
                               float(terrain.dy_m), np.ascontiguousarray(hgt, dtype=np.float64))


def _extent_text(table: ground.TerrainTable) -> str:
    nx, ny = table.height_m.shape
    if nx == ny == 1:
        return f"flat at {table.height_m[0, 0]:g} m above the datum"
    return (f"x {table.x0_m:.0f} to {table.x0_m + (nx - 1) * table.dx_m:.0f} m, "
            f"y {table.y0_m:.0f} to {table.y0_m + (ny - 1) * table.dy_m:.0f} m "
            f"({nx} x {ny} nodes at {table.dx_m:g} x {table.dy_m:g} m, heights "
            f"{table.height_m.min():.0f} to {table.height_m.max():.0f} m above the datum)")


def inflation_distance(vehicle: Vehicle | None = None, deploy_altitude_m: float = 1000.0, *,
                       atmosphere: Atmosphere | None = None, tolerance: float = 0.01,
                       time_step_s: float = 0.1) -> float:
    """Altitude [m] lost from main deployment until the descent speed is within ``tolerance``
    of the quasi-steady rate of Eq. (31) (the thesis's ``z_inf``, Chapter 3).

    The package is released 1,500 m above ``deploy_altitude_m`` in still air, so it arrives in
    quasi-steady drogue descent, and the main is deployed at ``deploy_altitude_m``.
    """
    from .policy import FixedAltitude
    from .wind import ConstantWind

    vehicle = vehicle or Vehicle()
    atmosphere = atmosphere or ThesisAtmosphere()
    h_dep = positive("deploy_altitude_m", deploy_altitude_m)
    r = simulate(Release(0.0, 0.0, h_dep + 1500.0), FixedAltitude(h_dep), ConstantWind(),
                 vehicle, atmosphere=atmosphere, time_step_s=time_step_s, record_history=True)
    hist = r.history.isel(run=0)
    alt, vh, ph = hist.altitude_m.values, hist.vh_ms.values, hist.phase.values
    ok = np.isfinite(alt)
    alt, vh, ph = alt[ok], vh[ok], ph[ok]
    v_ss = steady_descent_rate(vehicle.main, vehicle.mass_kg, alt, atmosphere)
    settled = np.flatnonzero((ph != kernel.DROGUE) & (np.abs(-vh - v_ss) <= tolerance * v_ss))
    if settled.size == 0:
        raise InputError("deploy_altitude_m", deploy_altitude_m,
                         "too low: the main does not reach steady descent before the ground")
    return float(r.impacts.transition_altitude_m.values[0] - alt[settled[0]])
