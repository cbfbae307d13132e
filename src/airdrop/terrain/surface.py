"""The ground surface: elevation above sea level over the local frame, bilinear on its grid.

A :class:`Terrain` holds a grid of ground elevations [m above sea level] on the grid's own
coordinates (a raster's CRS, a WRF domain's projection, or none for flat ground) and places it
in the package's local frame (x north, y east [m], :mod:`airdrop.frame`) through the one
tangent-plane frame cost maps, wind grids and exported impacts share
(:class:`airdrop.costmap.geo.LocalFrame`).  A query point ``(x, y)`` is taken to longitude and
latitude, then to the grid's coordinates (pyproj), then to fractional pixel indices (the grid's
affine transform); the elevation there is the bilinear mean of the four surrounding pixel
centres, and the gradient is the bilinear surface's derivative carried to the local frame by
the Jacobian of that chain (forward differences over 1 m, exact to ~1e-7 relative since the
chain is smooth on the scale of the Earth's radius).

Elevations are above sea level (``elevation_m``); the kernels' table
(:class:`airdrop.core.terrain.TerrainTable`) holds heights above the scenario's datum, made by
:meth:`Terrain.table`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..core.terrain import TerrainTable, flat_table
from ..errors import InputError, finite_array

#: Plausible ground elevations [m above sea level]: the Dead Sea shore (-430 m) to Everest
#: (8,849 m), with margin; a raster value outside is a fill value the file did not declare.
MIN_ELEVATION_M, MAX_ELEVATION_M = -500.0, 9000.0
#: Most nodes per side of a kernel table (the cost map's limit, airdrop.costmap.spec).
MAX_TABLE_NODES_PER_SIDE = 4000
_JACOBIAN_STEP_M = 1.0
_TABLE_CHUNK_NODES = 250_000


@dataclass(frozen=True)
class GridGeo:
    """Where a grid of pixel centres lies: the grid's coordinates to and from longitude and
    latitude, and its affine transform.

    Attributes
    ----------
    to_grid : callable
        ``(lon_deg, lat_deg) -> (a, b)``: longitude, latitude to the grid's coordinates.
    to_lonlat : callable
        ``(a, b) -> (lon_deg, lat_deg)``: the inverse.
    affine : (6,) tuple
        ``(c0, ca, cb, r0, ra, rb)``: the fractional pixel-centre index of a point is
        ``col = c0 + ca a + cb b``, ``row = r0 + ra a + rb b`` (pixel ``[row, col]`` centred
        at integer indices).
    """

    to_grid: object
    to_lonlat: object
    affine: tuple

    def pixel(self, a, b):
        c0, ca, cb, r0, ra, rb = self.affine
        return c0 + ca * a + cb * b, r0 + ra * a + rb * b

    def coords(self, col, row):
        """Pixel-centre indices -> the grid's coordinates (inverse of :meth:`pixel`)."""
        c0, ca, cb, r0, ra, rb = self.affine
        det = ca * rb - cb * ra
        dc, dr = np.asarray(col, float) - c0, np.asarray(row, float) - r0
        return (rb * dc - cb * dr) / det, (ca * dr - ra * dc) / det


@dataclass(eq=False)
class Terrain:
    """Ground elevation over the local frame: flat, or a grid read from a file.

    Build one with :meth:`flat`, :func:`airdrop.terrain.read_terrain` (a raster GDAL reads,
    WRF ``HGT``, met_em ``HGT_M``) or :meth:`from_array`.

    Attributes
    ----------
    elevation_grid_m : ndarray, shape (nrow, ncol) or None
        Elevations at the pixel centres [m above sea level], NaN where the file has no data;
        None for flat ground.
    flat_elevation_m : float
        Elevation of flat ground [m above sea level] (used when ``elevation_grid_m`` is None).
    origin : (float, float) or None
        ``(latitude, longitude)`` [deg] of the local frame's origin.
    source : dict
        What was read and what was done to it: kind, file, CRS, shape, resolution, nodata
        pixels, elevation range.

    Examples
    --------
    >>> import airdrop
    >>> t = airdrop.Terrain.flat(1500.0)
    >>> float(t.elevation_m(100.0, -20.0)), float(t.slope_deg(0.0, 0.0))
    (1500.0, 0.0)
    >>> t.table(datum_m=1400.0).height_m.tolist()
    [[100.0]]
    """

    elevation_grid_m: np.ndarray | None = None
    flat_elevation_m: float = 0.0
    origin: tuple | None = None
    geo: GridGeo | None = None
    source: dict = field(default_factory=dict)

    # -- construction ------------------------------------------------------------------------
    @classmethod
    def flat(cls, elevation_m: float = 0.0) -> "Terrain":
        """Flat ground at ``elevation_m`` [m above sea level] (default sea level: the model of
        every scenario without ``[terrain]``)."""
        from ..errors import in_range

        e = in_range("terrain.elevation_m", elevation_m, MIN_ELEVATION_M, MAX_ELEVATION_M)
        return cls(None, e, None, None, {"kind": "flat", "elevation_m": e})

    @classmethod
    def from_array(cls, elevation_m, geo: GridGeo, origin, source: dict | None = None,
                   name: str = "terrain", sea_surface: bool = False) -> "Terrain":
        """A terrain from a 2-D elevation array [m above sea level] (NaN = no data) placed by
        ``geo``, in the local frame at ``origin = (latitude, longitude)`` [deg].

        ``sea_surface``: elevations below sea level are water (a topography-bathymetry grid),
        so the surface a package meets there is the sea at 0 m (counted in
        ``source["sea_surface_pixels"]``).

        Raises
        ------
        InputError
            For an array that is not 2-D with >= 2 x 2 pixels, without any finite value, or
            with a finite value outside [-500, 9000] m (an undeclared fill value).
        """
        from ..costmap.geo import LocalFrame

        z = np.array(elevation_m, dtype=float)
        if z.ndim != 2 or min(z.shape) < 2:
            raise InputError(f"{name}: elevation", list(z.shape), "must be a 2-D grid of at "
                             "least 2 x 2 pixels")
        finite = np.isfinite(z)
        below = finite & (z < 0.0)
        if sea_surface:
            z[below] = 0.0
        if not finite.any():
            raise InputError(f"{name}: elevation", "all no-data", "must hold finite elevations "
                             "(every pixel is the no-data value or NaN)")
        lo, hi = float(z[finite].min()), float(z[finite].max())
        if lo < MIN_ELEVATION_M or hi > MAX_ELEVATION_M:
            bad = lo if lo < MIN_ELEVATION_M else hi
            hint = ("a fill value the file does not declare as no-data? set [terrain] nodata; "
                    "bathymetry? sea_surface = true lands on the sea there" if bad < 0 else
                    "a fill value the file does not declare as no-data? set [terrain] nodata")
            raise InputError(f"{name}: elevation", bad, f"must be in [{MIN_ELEVATION_M:g}, "
                             f"{MAX_ELEVATION_M:g}] m above sea level ({hint})")
        z[~finite] = np.nan
        LocalFrame(origin)  # validates the origin
        src = dict(source or {})
        src.update(shape=list(z.shape), nodata_pixels=int((~finite).sum()),
                   elevation_range_m=[lo, hi])
        if sea_surface:
            src["sea_surface_pixels"] = int(below.sum())
        return cls(np.ascontiguousarray(z), 0.0, (float(origin[0]), float(origin[1])), geo, src)

    # -- geometry ------------------------------------------------------------------------------
    @property
    def is_flat(self) -> bool:
        return self.elevation_grid_m is None

    def _frame(self):
        from ..costmap.geo import LocalFrame

        return LocalFrame(self.origin)

    def _pixel(self, x, y):
        lon, lat = self._frame().to_lonlat(x, y)
        a, b = self.geo.to_grid(lon, lat)
        return self.geo.pixel(np.asarray(a, float), np.asarray(b, float))

    def pixel_centres_local(self):
        """Local ``(x, y)`` [m] of every pixel centre, arrays of the grid's shape."""
        nr, nc = self.elevation_grid_m.shape
        row, col = np.meshgrid(np.arange(nr, dtype=float), np.arange(nc, dtype=float),
                               indexing="ij")
        a, b = self.geo.coords(col, row)
        lon, lat = self.geo.to_lonlat(a, b)
        return self._frame().to_local(lon, lat)

    def extent_m(self) -> tuple[float, float, float, float]:
        """``(x_min, x_max, y_min, y_max)`` [m]: the largest local box, aligned with north and
        east, inside the footprint of the pixel centres (where heights are defined).  Flat
        ground is unbounded (infinite extent)."""
        if self.is_flat:
            return (-np.inf, np.inf, -np.inf, np.inf)
        x, y = self.pixel_centres_local()
        edges = [(x[0], y[0]), (x[-1], y[-1]), (x[:, 0], y[:, 0]), (x[:, -1], y[:, -1])]
        by_x = sorted(edges, key=lambda e: float(np.mean(e[0])))
        by_y = sorted(edges, key=lambda e: float(np.mean(e[1])))
        return (float(np.max(by_x[0][0])), float(np.min(by_x[-1][0])),
                float(np.max(by_y[0][1])), float(np.min(by_y[-1][1])))

    def spacing_m(self) -> tuple[float, float]:
        """Median local distance [m] between neighbouring pixel centres along the grid's
        columns (row to row) and along its rows (column to column); ``(0, 0)`` for flat
        ground."""
        if self.is_flat:
            return (0.0, 0.0)
        x, y = self.pixel_centres_local()
        d_row = np.hypot(np.diff(x, axis=0), np.diff(y, axis=0))
        d_col = np.hypot(np.diff(x, axis=1), np.diff(y, axis=1))
        return float(np.median(d_row)), float(np.median(d_col))

    def resolution_m(self) -> float:
        """The finer of :meth:`spacing_m` [m]: the default node spacing of :meth:`table`."""
        return min(self.spacing_m())

    # -- evaluation ----------------------------------------------------------------------------
    def _check_points(self, x, y, field: str):
        x = finite_array(f"{field} x_m", x, min_len=0)
        y = finite_array(f"{field} y_m", y, min_len=0)
        try:
            x, y = np.broadcast_arrays(x, y)
        except ValueError:
            raise InputError(f"{field} (x_m, y_m)", [list(np.shape(x)), list(np.shape(y))],
                             "must have shapes that broadcast together") from None
        return np.array(x, float), np.array(y, float)

    def _bilinear(self, col, row, x, y, field):
        z = self.elevation_grid_m
        nr, nc = z.shape
        tol = 1e-6  # pixels: a node on the extent's edge after the frame's round trip
        out = (col < -tol) | (col > nc - 1 + tol) | (row < -tol) | (row > nr - 1 + tol)
        out |= ~(np.isfinite(col) & np.isfinite(row))
        if out.any():
            k = int(np.flatnonzero(out.ravel())[0])
            e = self.extent_m()
            raise InputError(field, [round(float(x.ravel()[k]), 1), round(float(y.ravel()[k]), 1)],
                             f"lies outside the terrain {self._name()} ({int(out.sum())} of "
                             f"{out.size} points; the terrain covers x {e[0]:.0f} to "
                             f"{e[1]:.0f} m, y {e[2]:.0f} to {e[3]:.0f} m around "
                             f"{list(self.origin)})")
        c0 = np.clip(np.floor(col), 0, nc - 2).astype(np.intp)
        r0 = np.clip(np.floor(row), 0, nr - 2).astype(np.intp)
        t, u = col - c0, row - r0
        z00, z01 = z[r0, c0], z[r0, c0 + 1]
        z10, z11 = z[r0 + 1, c0], z[r0 + 1, c0 + 1]
        h = (1 - u) * ((1 - t) * z00 + t * z01) + u * ((1 - t) * z10 + t * z11)
        bad = ~np.isfinite(h)
        if bad.any():
            k = int(np.flatnonzero(bad.ravel())[0])
            raise InputError(field, [round(float(x.ravel()[k]), 1), round(float(y.ravel()[k]), 1)],
                             f"touches no-data pixels of the terrain {self._name()} "
                             f"({int(bad.sum())} of {bad.size} points)")
        dz_dc = (1 - u) * (z01 - z00) + u * (z11 - z10)
        dz_dr = (1 - t) * (z10 - z00) + t * (z11 - z01)
        return h, dz_dc, dz_dr

    def _name(self) -> str:
        f = self.source.get("file")
        return f"'{f}'" if f else "grid"

    def elevation_m(self, x_m, y_m, *, field: str = "terrain point"):
        """Ground elevation [m above sea level] at local points (arrays broadcast).

        Raises
        ------
        InputError
            For a point outside the grid's pixel centres or next to a no-data pixel.
        """
        x, y = self._check_points(x_m, y_m, field)
        if self.is_flat:
            return np.full(x.shape, self.flat_elevation_m)
        col, row = self._pixel(x, y)
        return self._bilinear(col, row, x, y, field)[0]

    def gradient(self, x_m, y_m, *, field: str = "terrain point"):
        """``(dz/dx, dz/dy)``: the ground's rise per metre north and per metre east [m m-1]
        at local points, from the bilinear surface (continuous inside a pixel cell, a kink
        across cell edges)."""
        x, y = self._check_points(x_m, y_m, field)
        if self.is_flat:
            return np.zeros(x.shape), np.zeros(x.shape)
        col, row = self._pixel(x, y)
        _, dz_dc, dz_dr = self._bilinear(col, row, x, y, field)
        h = _JACOBIAN_STEP_M
        c_x, r_x = self._pixel(x + h, y)
        c_y, r_y = self._pixel(x, y + h)
        dzdx = dz_dc * (c_x - col) / h + dz_dr * (r_x - row) / h
        dzdy = dz_dc * (c_y - col) / h + dz_dr * (r_y - row) / h
        return dzdx, dzdy

    def slope_deg(self, x_m, y_m, *, field: str = "terrain point"):
        """Ground slope [deg] from the horizontal at local points: ``atan(|grad z|)``."""
        gx, gy = self.gradient(x_m, y_m, field=field)
        return np.degrees(np.arctan(np.hypot(gx, gy)))

    # -- the kernels' table --------------------------------------------------------------------
    def table(self, datum_m: float, box_m=None, resolution_m: float | None = None
              ) -> TerrainTable:
        """The terrain as the kernels take it: heights above ``datum_m`` on a regular local
        grid (:class:`airdrop.core.terrain.TerrainTable`).

        Parameters
        ----------
        datum_m : float
            The scenario's reference elevation [m above sea level] (``[atmosphere]
            ground_elevation_m``): table heights are ``elevation - datum_m``.
        box_m : (x_min, x_max, y_min, y_max), optional
            Local extent [m]; default the whole terrain (:meth:`extent_m`).
        resolution_m : float, optional
            Node spacing [m]; default the grid's own (:meth:`resolution_m`).

        Returns
        -------
        TerrainTable
            Flat ground: the 1 x 1 table of height ``elevation - datum_m``.  Every height is
            finite (no-data and out-of-grid nodes raise).

        Raises
        ------
        InputError
            A box outside the terrain or on no-data pixels, a bad resolution, too many nodes.
        """
        from ..errors import in_range

        datum = in_range("atmosphere.ground_elevation_m (the datum)", datum_m,
                         MIN_ELEVATION_M, MAX_ELEVATION_M)
        if self.is_flat:
            return flat_table(self.flat_elevation_m - datum)
        if box_m is None:
            box_m = self.extent_m()
        try:
            x0, x1, y0, y1 = (float(v) for v in box_m)
        except (TypeError, ValueError):
            raise InputError("terrain.box_m", box_m, "must be [x_min, x_max, y_min, y_max] "
                             "[m]") from None
        if not (np.isfinite([x0, x1, y0, y1]).all() and x1 > x0 and y1 > y0):
            raise InputError("terrain.box_m", list(box_m), "must be finite with x_min < x_max "
                             "and y_min < y_max [m]")
        res = self.resolution_m() if resolution_m is None else resolution_m
        res = in_range("terrain.resolution_m", res, 0.0, 1e5, lo_open=True)
        nx = int(np.floor((x1 - x0) / res + 1e-9)) + 1
        ny = int(np.floor((y1 - y0) / res + 1e-9)) + 1
        if max(nx, ny) > MAX_TABLE_NODES_PER_SIDE:
            raise InputError("terrain.resolution_m", res, f"gives {nx} x {ny} nodes; at most "
                             f"{MAX_TABLE_NODES_PER_SIDE} per side (a coarser resolution or a "
                             "smaller box)")
        if min(nx, ny) < 2:
            raise InputError("terrain.resolution_m", res, f"must be smaller than the box "
                             f"({x1 - x0:.0f} m x {y1 - y0:.0f} m)")
        xs, ys = x0 + res * np.arange(nx), y0 + res * np.arange(ny)
        z = np.empty((nx, ny))
        rows = max(1, _TABLE_CHUNK_NODES // ny)  # bounded memory for 4000 x 4000 tables
        for i in range(0, nx, rows):
            X, Y = np.meshgrid(xs[i:i + rows], ys, indexing="ij")
            z[i:i + rows] = self.elevation_m(X, Y, field="terrain.box_m node")
        return TerrainTable(x0, y0, res, res, np.ascontiguousarray(z - datum, dtype=float))
