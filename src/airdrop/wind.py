"""Wind fields: constant, wind-stick profile and 3D grid, behind one :class:`WindField` interface.

All three are rectilinear grids underneath (see :mod:`airdrop.core.wind_interp`): a constant wind
is a 1x1x1 grid, a profile varies along altitude only, a 3D field along x (north), y (east) and
altitude.  Interpolation is linear along each varying axis.  Components are
``(w_north, w_east, w_up)`` [m s-1] in the frame of :mod:`airdrop.frame`.

Points outside a grid raise :class:`~airdrop.errors.InputError` by default; with
``out_of_bounds="clamp"`` they take the value at the nearest edge (e.g. a profile measured up to
3,500 m used for a drop from 4,000 m keeps its top value above 3,500 m).  Below the lowest
altitude level the lowest level's wind is always held.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from . import frame
from .core.wind_interp import WindGrid, wind_at_points
from .errors import InputError, finite_array, increasing

OUT_OF_BOUNDS = ("error", "clamp")


class WindField:
    """A wind field on a rectilinear (x, y, altitude) grid, linearly interpolated.

    Parameters
    ----------
    x_m, y_m, altitude_m : array_like
        Strictly increasing axes [m]; an axis of length one means no variation along it.
    velocity_ms : array_like, shape (nx, ny, nh, 3)
        ``(w_north, w_east, w_up)`` at the grid nodes [m s-1].
    out_of_bounds : {"error", "clamp"}
        What happens to points outside the grid.
    """

    kind = "grid"

    def __init__(self, x_m, y_m, altitude_m, velocity_ms, out_of_bounds: str = "error"):
        self.x_m = increasing("wind.x_m", np.atleast_1d(x_m))
        self.y_m = increasing("wind.y_m", np.atleast_1d(y_m))
        self.altitude_m = increasing("wind.altitude_m", np.atleast_1d(altitude_m))
        shape = (self.x_m.size, self.y_m.size, self.altitude_m.size, 3)
        w = finite_array("wind.velocity_ms", velocity_ms)
        if w.shape != shape:
            raise InputError("wind.velocity_ms", w, f"must have shape {shape}, got {w.shape}")
        if out_of_bounds not in OUT_OF_BOUNDS:
            raise InputError("wind.out_of_bounds", out_of_bounds, "must be 'error' or 'clamp'")
        self.velocity_ms = np.ascontiguousarray(w)
        self.out_of_bounds = out_of_bounds
        self._pack = None

    # -- the interface -------------------------------------------------------------------------
    def velocity(self, x_m, y_m, altitude_m) -> np.ndarray:
        """Wind ``(w_north, w_east, w_up)`` [m s-1] at points, shape ``(N, 3)``.

        Raises
        ------
        InputError
            For a point outside the grid when ``out_of_bounds == "error"``.
        """
        w, ok = self.sample(x_m, y_m, altitude_m)
        if not ok.all():
            i = int(np.flatnonzero(~ok)[0])
            x, y, h = (np.broadcast_to(a, ok.shape) for a in (x_m, y_m, altitude_m))
            self.raise_outside(float(np.ravel(x)[i]), float(np.ravel(y)[i]),
                               float(np.ravel(h)[i]))
        return w

    def sample(self, x_m, y_m, altitude_m):
        """Like :meth:`velocity`, but never raises: returns ``(w[N, 3], inside[N])``."""
        x, y, h = (np.ascontiguousarray(np.broadcast_to(a, np.broadcast_shapes(
            np.shape(x_m), np.shape(y_m), np.shape(altitude_m))), dtype=float).ravel()
            for a in (x_m, y_m, altitude_m))
        return wind_at_points(self.kernel_grid(), x, y, h)

    def kernel_grid(self) -> WindGrid:
        """The :class:`~airdrop.core.wind_interp.WindGrid` the kernels take."""
        if self._pack is None:
            axes = (self.x_m, self.y_m, self.altitude_m)
            uniform = np.array([_is_uniform(a) for a in axes], dtype=np.bool_)
            origin = np.array([a[0] for a in axes])
            inv = np.array([1.0 / (a[1] - a[0]) if a.size > 1 else 0.0 for a in axes])
            self._pack = WindGrid(self.x_m, self.y_m, self.altitude_m, self.velocity_ms, uniform,
                                  origin, inv, self.out_of_bounds == "clamp")
        return self._pack

    def bounds(self) -> dict:
        """Extent of each varying axis, ``{"x_m": (lo, hi), ...}``; unbounded axes are omitted."""
        return {name: (float(a[0]), float(a[-1])) for name, a in
                (("x_m", self.x_m), ("y_m", self.y_m), ("altitude_m", self.altitude_m))
                if a.size > 1}

    def raise_outside(self, x, y, h):
        """Raise the out-of-grid error for point ``(x, y, h)``."""
        extent = ", ".join(f"{k[:-2]} in [{lo:g}, {hi:g}]" for k, (lo, hi) in self.bounds().items())
        raise InputError("wind", f"point (x={x:.1f} m, y={y:.1f} m, altitude={h:.1f} m)",
                         f"lies outside the {self.kind} wind ({extent}); move the drop inside it "
                         "or set wind.out_of_bounds = 'clamp' to hold the edge values")

    def __repr__(self):
        return (f"{type(self).__name__}(nx={self.x_m.size}, ny={self.y_m.size}, "
                f"nh={self.altitude_m.size}, out_of_bounds={self.out_of_bounds!r})")


class ConstantWind(WindField):
    """The same wind everywhere.

    Parameters
    ----------
    velocity_ms : sequence of 3 floats
        ``(w_north, w_east, w_up)`` [m s-1].
    """

    kind = "constant"

    def __init__(self, velocity_ms=(0.0, 0.0, 0.0)):
        v = finite_array("wind.velocity_ms", velocity_ms, ndim=1)
        if v.size != 3:
            raise InputError("wind.velocity_ms", list(v), "must be [north, east, up] (3 numbers)")
        super().__init__([0.0], [0.0], [0.0], v.reshape(1, 1, 1, 3), "clamp")


class WindProfile(WindField):
    """Wind that varies with altitude only ("wind stick"), linear between levels.

    Parameters
    ----------
    altitude_m : array_like
        Strictly increasing levels [m above ground].
    north_ms, east_ms : array_like
        Wind components at the levels [m s-1].
    up_ms : array_like, optional
        Vertical wind [m s-1]; zero by default.
    out_of_bounds : {"error", "clamp"}
        For altitudes beyond the first or last level.
    """

    kind = "profile"

    def __init__(self, altitude_m, north_ms, east_ms, up_ms=None, out_of_bounds="error"):
        h = np.atleast_1d(np.asarray(altitude_m, float))
        comps = []
        for name, c in (("north_ms", north_ms), ("east_ms", east_ms),
                        ("up_ms", np.zeros_like(h) if up_ms is None else up_ms)):
            a = finite_array(f"wind.{name}", np.atleast_1d(c), ndim=1)
            if a.shape != h.shape:
                raise InputError(f"wind.{name}", a,
                                 f"must have one value per altitude level ({h.size})")
            comps.append(a)
        super().__init__([0.0], [0.0], h, np.stack(comps, axis=-1)[None, None], out_of_bounds)

    @classmethod
    def read_csv(cls, path, out_of_bounds="error") -> "WindProfile":
        """Read a profile from a CSV file with a header row.

        Columns: ``altitude_m`` and either ``north_ms, east_ms`` (optionally ``up_ms``) or
        ``speed_ms, direction_deg`` (meteorological direction, blowing *from*, degrees clockwise
        from north).  Rows may come in any altitude order; they are sorted.
        """
        h, n, e, up = read_profile_columns(path)
        order = np.argsort(h, kind="stable")
        return cls(h[order], n[order], e[order], None if up is None else up[order], out_of_bounds)


def read_profile_columns(path):
    """The columns of a profile CSV (see :meth:`WindProfile.read_csv`) in file order:
    ``(altitude_m, north_ms, east_ms, up_ms or None)``, unchecked (NaN stays NaN)."""
    path = Path(path)
    if not path.is_file():
        raise InputError("wind.file", str(path), "must be an existing CSV file")
    with path.open(newline="") as fh:
        rows = list(csv.DictReader(_skip_comments(fh)))
    if not rows:
        raise InputError("wind.file", str(path), "must hold a header row and data rows")
    for i, r in enumerate(rows):
        if None in r:  # csv.DictReader keeps a row's surplus entries under the key None
            raise InputError(f"{path.name}: data row {i + 1}", ",".join(map(str, r[None])),
                             f"has more entries than the header's {len(r) - 1} columns")
    cols = set(rows[0])

    def column(name):
        try:
            return np.array([float(r[name]) for r in rows])
        except (TypeError, ValueError):
            raise InputError(f"{path.name}:{name}", "non-numeric entry",
                             "every entry must be a number") from None

    if "altitude_m" not in cols:
        raise InputError(f"{path.name}: columns", sorted(cols), "must include altitude_m")
    h = column("altitude_m")
    if {"north_ms", "east_ms"} <= cols:
        n, e = column("north_ms"), column("east_ms")
    elif {"speed_ms", "direction_deg"} <= cols:
        n, e = frame.from_speed_direction(column("speed_ms"), column("direction_deg"))
    else:
        raise InputError(f"{path.name}: columns", sorted(cols),
                         "must include north_ms,east_ms or speed_ms,direction_deg")
    up = column("up_ms") if "up_ms" in cols else None
    return h, n, e, up


class GridWind(WindField):
    """A 3D wind field on a rectilinear x (north), y (east), altitude grid, trilinear.

    Parameters
    ----------
    x_m, y_m, altitude_m : array_like
        Strictly increasing axes [m].
    north_ms, east_ms : array_like, shape (nx, ny, nh)
        Horizontal components [m s-1].
    up_ms : array_like, optional
        Vertical component [m s-1]; zero by default.
    out_of_bounds : {"error", "clamp"}
    """

    kind = "3D grid"

    def __init__(self, x_m, y_m, altitude_m, north_ms, east_ms, up_ms=None,
                 out_of_bounds="error"):
        n = finite_array("wind.north_ms", north_ms)
        e = finite_array("wind.east_ms", east_ms)
        u = np.zeros_like(n) if up_ms is None else finite_array("wind.up_ms", up_ms)
        if not (n.shape == e.shape == u.shape):
            raise InputError("wind.east_ms", e, f"must have the shape of north_ms {n.shape}")
        super().__init__(x_m, y_m, altitude_m, np.stack([n, e, u], axis=-1), out_of_bounds)

    @classmethod
    def from_dataset(cls, ds, out_of_bounds="error") -> "GridWind":
        """Build from an xarray Dataset with coordinates ``x_m``, ``y_m``, ``altitude_m`` and
        variables ``north_ms``, ``east_ms`` (and optionally ``up_ms``)."""
        need = ("north_ms", "east_ms")
        for name in need + ("x_m", "y_m", "altitude_m"):
            if name not in ds.variables:
                raise InputError("wind dataset", sorted(map(str, ds.variables)),
                                 f"must contain {name!r} (coordinates x_m, y_m, altitude_m; "
                                 "variables north_ms, east_ms, optional up_ms)")
        order = ("x_m", "y_m", "altitude_m")
        arr = {k: ds[k].transpose(*order).values for k in need + ("up_ms",) if k in ds}
        return cls(ds["x_m"].values, ds["y_m"].values, ds["altitude_m"].values,
                   arr["north_ms"], arr["east_ms"], arr.get("up_ms"), out_of_bounds)

    @classmethod
    def open_netcdf(cls, path, out_of_bounds="error") -> "GridWind":
        """Read a netCDF file laid out as :meth:`from_dataset` expects."""
        import xarray as xr

        path = Path(path)
        if not path.is_file():
            raise InputError("wind.file", str(path), "must be an existing netCDF file")
        try:
            with xr.open_dataset(path) as ds:
                return cls.from_dataset(ds.load(), out_of_bounds)
        except (OSError, ValueError) as exc:
            if isinstance(exc, InputError):
                raise
            raise InputError("wind.file", str(path), f"must be a readable netCDF file ({exc})") \
                from None

    def to_dataset(self):
        """The field as an xarray Dataset (the layout :meth:`from_dataset` reads)."""
        import xarray as xr

        dims = ("x_m", "y_m", "altitude_m")
        return xr.Dataset(
            {name: (dims, self.velocity_ms[..., c], {"units": "m s-1"})
             for c, name in enumerate(("north_ms", "east_ms", "up_ms"))},
            coords={"x_m": self.x_m, "y_m": self.y_m, "altitude_m": self.altitude_m},
            attrs={"frame": "x north, y east, altitude above ground (positive up)"})


def _is_uniform(a: np.ndarray) -> bool:
    if a.size < 2:
        return False
    d = np.diff(a)
    return bool(np.allclose(d, d[0], rtol=1e-12, atol=0.0))


def _skip_comments(lines):
    for line in lines:
        if not line.lstrip().startswith("#"):
            yield line
