"""Desired ground impact distributions phi_PI(x, y) (thesis Chapter 3, Fig. 3.2).

Every distribution is a density on the ground plane (x north, y east [m]) with a bounded support
box, evaluated vectorized by ``pdf(x, y)`` and normalized to integrate to one.  Components:

* :class:`Gaussian` (mean, covariance), truncated to +-4 sigma for its support box;
* :class:`Uniform` over a rectangle or a polygon;
* :class:`Raster` on a regular grid (a cost map from the scenario creator, a .npy or netCDF file);
* :class:`Mixture`, a weighted sum of components, each given by its *density level* (Case 9:
  U1 with twice the density of U2) or by its *probability weight*;
* exclusion regions (rectangles or polygons) that force the density to zero.

``purpose`` says how the onboard optimizer uses the map: ``"inverse_cost"`` (take the arg max,
Eq. 35) or ``"distribution"`` (sample the transition altitude, Eq. 36).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely
import shapely.validation

from .errors import InputError, finite_array, increasing, positive

PURPOSES = ("inverse_cost", "distribution")


class Region:
    """A closed region of the ground plane: a rectangle or a polygon."""

    def __init__(self, vertices_xy):
        v = finite_array("region.vertices_xy", vertices_xy, ndim=2)
        if v.shape[1] != 2 or v.shape[0] < 3:
            raise InputError("region.vertices_xy", v, "must be at least 3 [x, y] vertices")
        self.vertices = v
        from matplotlib.path import Path  # here: matplotlib is not imported on the re-plan path

        self._path = Path(np.vstack([v, v[:1]]), closed=True)
        area = 0.5 * abs(np.dot(v[:, 0], np.roll(v[:, 1], 1)) - np.dot(v[:, 1], np.roll(v[:, 0], 1)))
        if area <= 0:
            raise InputError("region.vertices_xy", v.tolist(), "must enclose a non-zero area")
        poly = shapely.Polygon(v)
        if not poly.is_valid:
            # a self-crossing outline: the shoelace area and the point test disagree on it
            raise InputError("region.vertices_xy", v.tolist(), "must be a valid polygon "
                             f"({shapely.validation.explain_validity(poly)})")
        self.area_m2 = float(area)

    @classmethod
    def rectangle(cls, x_min, x_max, y_min, y_max) -> "Region":
        if not (x_max > x_min and y_max > y_min):
            raise InputError("rectangle", [x_min, x_max, y_min, y_max],
                             "needs x_max > x_min and y_max > y_min")
        return cls([[x_min, y_min], [x_max, y_min], [x_max, y_max], [x_min, y_max]])

    def contains(self, x, y) -> np.ndarray:
        pts = np.column_stack([np.ravel(x), np.ravel(y)])
        return self._path.contains_points(pts).reshape(np.shape(x))

    def bounds(self):
        return (float(self.vertices[:, 0].min()), float(self.vertices[:, 0].max()),
                float(self.vertices[:, 1].min()), float(self.vertices[:, 1].max()))


class Component:
    """Base of the un-normalized pieces a :class:`Mixture` sums."""

    def density(self, x, y) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    def bounds(self):  # pragma: no cover - interface
        raise NotImplementedError

    def mass(self) -> float:
        """Integral of :meth:`density` over the plane."""
        raise NotImplementedError


@dataclass(frozen=True)
class Gaussian(Component):
    """Bivariate normal density with ``mean_m`` (x, y) and ``covariance_m2`` (2 x 2)."""

    mean_m: tuple = (0.0, 0.0)
    covariance_m2: tuple = ((1e5, 0.0), (0.0, 1e5))

    def __post_init__(self):
        m = finite_array("gaussian.mean_m", self.mean_m, ndim=1)
        c = finite_array("gaussian.covariance_m2", self.covariance_m2, ndim=2)
        if m.shape != (2,) or c.shape != (2, 2):
            raise InputError("gaussian", (m.shape, c.shape), "mean is 2 numbers, covariance 2x2")
        if not np.allclose(c, c.T) or np.any(np.linalg.eigvalsh(c) <= 0):
            raise InputError("gaussian.covariance_m2", c.tolist(),
                             "must be symmetric positive definite")
        object.__setattr__(self, "_m", m)
        object.__setattr__(self, "_inv", np.linalg.inv(c))
        object.__setattr__(self, "_norm", 1.0 / (2 * np.pi * np.sqrt(np.linalg.det(c))))
        object.__setattr__(self, "_sd", np.sqrt(np.diag(c)))

    def density(self, x, y):
        dx = np.asarray(x, float) - self._m[0]
        dy = np.asarray(y, float) - self._m[1]
        q = self._inv[0, 0] * dx * dx + 2 * self._inv[0, 1] * dx * dy + self._inv[1, 1] * dy * dy
        return self._norm * np.exp(-0.5 * q)

    def bounds(self):
        return (self._m[0] - 4 * self._sd[0], self._m[0] + 4 * self._sd[0],
                self._m[1] - 4 * self._sd[1], self._m[1] + 4 * self._sd[1])

    def mass(self):
        return 1.0


@dataclass(frozen=True)
class Uniform(Component):
    """Constant density ``level`` over a :class:`Region` (1 / area when ``level`` is None)."""

    region: Region
    level: float | None = None

    def density(self, x, y):
        lvl = 1.0 / self.region.area_m2 if self.level is None else self.level
        return np.where(self.region.contains(x, y), lvl, 0.0)

    def bounds(self):
        return self.region.bounds()

    def mass(self):
        return 1.0 if self.level is None else self.level * self.region.area_m2


class Raster(Component):
    """A non-negative map on a regular grid, bilinear between cell centres, zero outside.

    Parameters
    ----------
    x_m, y_m : array_like
        Strictly increasing cell-centre coordinates [m].
    values : array_like, shape (nx, ny)
        Non-negative map values (any scale).
    """

    def __init__(self, x_m, y_m, values):
        self.x = increasing("raster.x_m", x_m)
        self.y = increasing("raster.y_m", y_m)
        v = finite_array("raster.values", values, ndim=2)
        if v.shape != (self.x.size, self.y.size):
            raise InputError("raster.values", v, f"must have shape ({self.x.size}, {self.y.size})")
        if np.any(v < 0):
            raise InputError("raster.values", float(v.min()), "must be >= 0")
        if self.x.size < 2 or self.y.size < 2:
            raise InputError("raster", v.shape, "needs at least 2 x 2 cells")
        self.values = v

    @classmethod
    def read(cls, path, x_m=None, y_m=None) -> "Raster":
        """Read a netCDF raster (coordinates ``x_m``, ``y_m``, one 2-D variable) or a ``.npy``
        array (then ``x_m`` and ``y_m`` are required)."""
        from pathlib import Path

        path = Path(path)
        if not path.is_file():
            raise InputError("raster.file", str(path), "must be an existing .npy or netCDF file")
        if path.suffix == ".npy":
            if x_m is None or y_m is None:
                raise InputError("raster.x_m", None, "a .npy raster needs x_m and y_m axes")
            return cls(x_m, y_m, np.load(path))
        import xarray as xr

        with xr.open_dataset(path) as ds:
            names = [k for k, v in ds.data_vars.items() if v.ndim == 2]
            if not names or "x_m" not in ds.coords or "y_m" not in ds.coords:
                raise InputError("raster.file", str(path),
                                 "must hold coordinates x_m, y_m and a 2-D variable on them")
            da = ds[names[0]].transpose("x_m", "y_m")
            return cls(ds.x_m.values, ds.y_m.values, da.values)

    def density(self, x, y):
        x = np.asarray(x, float)
        y = np.asarray(y, float)
        fx = np.interp(x, self.x, np.arange(self.x.size))
        fy = np.interp(y, self.y, np.arange(self.y.size))
        i = np.clip(np.floor(fx).astype(int), 0, self.x.size - 2)
        j = np.clip(np.floor(fy).astype(int), 0, self.y.size - 2)
        tx, ty = fx - i, fy - j
        v = self.values
        out = ((1 - tx) * (1 - ty) * v[i, j] + tx * (1 - ty) * v[i + 1, j]
               + (1 - tx) * ty * v[i, j + 1] + tx * ty * v[i + 1, j + 1])
        dx = 0.5 * (self.x[1] - self.x[0])
        dy = 0.5 * (self.y[1] - self.y[0])
        inside = ((x >= self.x[0] - dx) & (x <= self.x[-1] + dx) & (y >= self.y[0] - dy)
                  & (y <= self.y[-1] + dy))
        return np.where(inside, out, 0.0)

    def bounds(self):
        dx = 0.5 * (self.x[1] - self.x[0])
        dy = 0.5 * (self.y[1] - self.y[0])
        return (self.x[0] - dx, self.x[-1] + dx, self.y[0] - dy, self.y[-1] + dy)

    def mass(self):
        return None  # computed numerically by the normalization


@dataclass
class ImpactDistribution:
    """The normalized desired impact distribution phi_PI(x, y) [m-2].

    Parameters
    ----------
    components : list of Component
        Summed (a weighted union).
    weights : list of float, optional
        Multiplies each component's density (default 1); with ``Uniform(level=...)`` the levels
        already carry relative densities (Case 9).
    exclusions : list of Region
        Where the density is forced to zero.
    purpose : {"inverse_cost", "distribution"}
        How the onboard optimizer uses it (Eq. 35 or Eq. 36).
    resolution_m : float
        Cell size of the grid on which the normalization integral is computed.
    """

    components: list
    weights: list | None = None
    exclusions: list = field(default_factory=list)
    purpose: str = "inverse_cost"
    resolution_m: float = 2.0

    def __post_init__(self):
        if not self.components:
            raise InputError("distribution.components", [], "needs at least one component")
        if self.purpose not in PURPOSES:
            raise InputError("distribution.purpose", self.purpose,
                             "must be 'inverse_cost' or 'distribution'")
        self.weights = [1.0] * len(self.components) if self.weights is None else \
            [float(positive("distribution.weights", w)) for w in self.weights]
        if len(self.weights) != len(self.components):
            raise InputError("distribution.weights", self.weights, "one weight per component")
        positive("distribution.resolution_m", self.resolution_m)
        b = np.array([c.bounds() for c in self.components])
        self._bounds = (float(b[:, 0].min()), float(b[:, 1].max()), float(b[:, 2].min()),
                        float(b[:, 3].max()))
        self._norm = 1.0
        total = self.integrate_raw()
        if not total > 0:
            raise InputError("distribution", "zero everywhere",
                             "the desired impact distribution must be positive somewhere "
                             "(check exclusions cover less than the whole support)")
        self._norm = 1.0 / total

    def raw(self, x, y):
        x = np.asarray(x, float)
        y = np.asarray(y, float)
        out = np.zeros(np.broadcast_shapes(x.shape, y.shape))
        for c, w in zip(self.components, self.weights):
            out = out + w * c.density(x, y)
        for r in self.exclusions:
            out = np.where(r.contains(*np.broadcast_arrays(x, y)), 0.0, out)
        return out

    def pdf(self, x, y) -> np.ndarray:
        """Normalized density phi_PI [m-2] at points."""
        return self._norm * self.raw(x, y)

    def bounds(self):
        """Support box ``(x_min, x_max, y_min, y_max)`` [m]."""
        return self._bounds

    def integrate_raw(self) -> float:
        x0, x1, y0, y1 = self._bounds
        nx = int(min(4000, max(50, np.ceil((x1 - x0) / self.resolution_m))))
        ny = int(min(4000, max(50, np.ceil((y1 - y0) / self.resolution_m))))
        xs = x0 + (np.arange(nx) + 0.5) * (x1 - x0) / nx
        ys = y0 + (np.arange(ny) + 0.5) * (y1 - y0) / ny
        total = 0.0
        for row in np.array_split(np.arange(nx), max(1, nx // 256)):
            X, Y = np.meshgrid(xs[row], ys, indexing="ij")
            total += float(self.raw(X, Y).sum())
        return total * (x1 - x0) / nx * (y1 - y0) / ny

    def fraction_in(self, region: Region) -> float:
        """Probability mass of the distribution inside ``region``."""
        x0, x1, y0, y1 = self._bounds
        nx = ny = 800
        xs = x0 + (np.arange(nx) + 0.5) * (x1 - x0) / nx
        ys = y0 + (np.arange(ny) + 0.5) * (y1 - y0) / ny
        X, Y = np.meshgrid(xs, ys, indexing="ij")
        p = self.pdf(X, Y) * region.contains(X, Y)
        return float(p.sum() * (x1 - x0) / nx * (y1 - y0) / ny)
