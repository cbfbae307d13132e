"""The planner's x-y marginal slices as plain numpy arrays, and phi_xy at any (x, y, z).

The planner (:mod:`airdrop.planner.slices`) bins each altitude's density on its own uniform
``p x q`` grid.  :meth:`SliceTable.density_along` evaluates a slice bilinearly between bin centres
(holding the edge bins' values out to the grid's edges, zero beyond), and interpolates linearly in
altitude between the two slices that bracket ``z`` (thesis Fig. 3.8); altitudes outside the
slices' range give zero.

:meth:`SliceTable.density_spline` evaluates the same slices as a quadratic B-spline with the bin
values as coefficients: positive weights (no overshoot next to an exclusion edge), C1, and exact
for quadratics up to a constant, so the maximum of a smooth peak lands where the peak is.  The
bilinear surface peaks only at bin centres, which puts the arg max of a broad peak up to half a
bin (tens of metres) off; the optimizer uses the spline to refine its arg max (see
:mod:`airdrop.onboard.engine`).
"""

from __future__ import annotations

import os
import tempfile
from typing import NamedTuple

import numpy as np

PURPOSES = ("inverse_cost", "distribution")
_TOL_M = 1e-6


def _frozen(a):
    a = np.ascontiguousarray(a, dtype=float)
    a.setflags(write=False)
    return a


def _uniform_edges(name, edges):
    if edges.ndim != 2 or edges.shape[1] < 2:
        raise ValueError(f"slices.{name}: must have shape (L, n + 1) with n >= 1")
    d = np.diff(edges, axis=1)
    if not np.all(d > 0):
        raise ValueError(f"slices.{name}: edges must be strictly increasing in each slice")
    if not np.allclose(d, d[:, :1], rtol=1e-6, atol=0.0):
        raise ValueError(f"slices.{name}: bins must be uniform in each slice (as the planner "
                         "writes them)")
    return edges[:, 0].copy(), (edges[:, -1] - edges[:, 0]) / d.shape[1], edges[:, -1].copy()


class FixedSlices(NamedTuple):
    """:meth:`SliceTable.fixed`: the slice look-ups at altitudes that do not change between
    calls.  ``parts`` holds ``(weight, ax, bx, ay, by, base)`` per bracketing slice, each (M,)
    (``weight`` None for 1: an altitude on a slice needs only that slice); ``inside`` (M,) is
    False for altitudes outside the slices' range, or None when all are inside."""

    altitude_m: np.ndarray
    parts: tuple
    inside: np.ndarray | None


#: Layout version of :meth:`SliceTable.to_npz` files (the ``format_version`` array; files
#: without it are version 1).
NPZ_FORMAT_VERSION = 1


class SliceTable:
    """Slices ``phi_xy^i`` [m-2] on per-altitude uniform grids.

    Parameters
    ----------
    altitude_m : array (L,)
        Slice altitudes [m], strictly monotonic (the planner writes them from z_t,max down).
    x_edges_m : array (L, p + 1), y_edges_m : array (L, q + 1)
        Uniform bin edges per slice, north and east [m].
    density : array (L, p, q)
        Finite, non-negative densities.
    purpose : {"inverse_cost", "distribution"}
        How the onboard optimizer uses the map: arg max (Eq. 35) or sampling (Eq. 36).
    """

    def __init__(self, altitude_m, x_edges_m, y_edges_m, density, purpose="inverse_cost"):
        alt = np.asarray(altitude_m, float).reshape(-1)
        xe = np.asarray(x_edges_m, float)
        ye = np.asarray(y_edges_m, float)
        d = np.asarray(density, float)
        n = alt.size
        if n == 0:
            raise ValueError("slices.altitude_m: needs at least one slice")
        for name, a in (("altitude_m", alt), ("x_edges_m", xe), ("y_edges_m", ye),
                        ("density", d)):
            if not np.all(np.isfinite(a)):
                raise ValueError(f"slices.{name}: must be finite")
        if d.ndim != 3 or d.shape[0] != n or xe.shape != (n, d.shape[1] + 1) or \
                ye.shape != (n, d.shape[2] + 1):
            raise ValueError(f"slices: shapes altitude {alt.shape}, x_edges {xe.shape}, y_edges "
                             f"{ye.shape}, density {d.shape} do not agree: expected (L,), "
                             "(L, p + 1), (L, q + 1), (L, p, q)")
        if np.any(d < 0):
            raise ValueError("slices.density: must be >= 0")
        if not np.any(d > 0):
            raise ValueError("slices.density: zero everywhere; must carry some probability "
                             "(re-run airdrop plan)")
        if n > 1:
            step = np.diff(alt)
            if not (np.all(step > 0) or np.all(step < 0)):
                raise ValueError("slices.altitude_m: must be strictly monotonic")
        purpose = str(purpose)
        if purpose not in PURPOSES:
            raise ValueError(f"slices.purpose = {purpose!r}: must be one of {PURPOSES}")
        self.altitude_m, self.x_edges_m, self.y_edges_m, self.density = (
            _frozen(alt), _frozen(xe), _frozen(ye), _frozen(d))
        self.purpose = purpose
        self._x0, self._dx, self._x1 = _uniform_edges("x_edges_m", xe)
        self._y0, self._dy, self._y1 = _uniform_edges("y_edges_m", ye)
        self._p, self._q = d.shape[1], d.shape[2]
        # fractional bin-centre coordinate u = x / dx - x0 / dx - 1/2 per slice
        self._ax, self._bx = 1.0 / self._dx, -self._x0 / self._dx - 0.5
        self._ay, self._by = 1.0 / self._dy, -self._y0 / self._dy - 0.5
        order = np.argsort(alt)
        self._asc = alt[order]
        self._order = order
        self._flat = self.density.reshape(-1)
        # for _bilinear_uv: the largest u, v (bin centres), cell corners' flat offsets
        shape = (2,) + (1,) * 2
        self._uv_top = np.array([self._p - 1.0, self._q - 1.0]).reshape(shape)
        self._ij_top = np.array([max(self._p - 2, 0), max(self._q - 2, 0)]).reshape(shape)
        di, dj = (self._q if self._p > 1 else 0), (1 if self._q > 1 else 0)
        self._corner = np.array([0, dj, di, di + dj])

    # -- construction / storage ----------------------------------------------------------------
    @classmethod
    def from_slices(cls, slices) -> "SliceTable":
        """From the planner's :class:`~airdrop.planner.Slices` (duck-typed: ``altitude_m``,
        ``x_edges_m``, ``y_edges_m``, ``density`` and ``attrs["purpose"]``)."""
        attrs = getattr(slices, "attrs", None) or {}
        return cls(np.asarray(slices.altitude_m), np.asarray(slices.x_edges_m),
                   np.asarray(slices.y_edges_m), np.asarray(slices.density),
                   attrs.get("purpose", "inverse_cost"))

    @classmethod
    def from_npz(cls, path) -> "SliceTable":
        """Read a table written by :meth:`to_npz` (no pickles are loaded), validated: a file
        that is missing, unreadable, lacks an array, has another ``format_version`` or holds
        bad arrays raises ``ValueError`` with one line saying which."""
        name = os.fspath(path)
        if not os.path.isfile(name):
            raise ValueError(f"slices = {name!r}: must be an existing .npz slice table")
        with open(name, "rb") as fh:   # ours to close, whatever np.load makes of it
            try:
                f = np.load(fh, allow_pickle=False)
                files = f.files
            except Exception as exc:  # noqa: BLE001 - any unreadable file: the same one line
                raise ValueError(f"slices = {name!r}: must be a .npz slice table (cannot read "
                                 f"it: {type(exc).__name__})") from None
            keys = ("altitude_m", "x_edges_m", "y_edges_m", "density")
            missing = [k for k in keys if k not in files]
            if missing:
                raise ValueError(f"slices = {name!r}: must be a slice table from airdrop plan "
                                 f"--onboard: it has no {', '.join(missing)}")
            try:
                version = int(f["format_version"][()]) if "format_version" in files else 1
                purpose = str(f["purpose"][()]) if "purpose" in files else "inverse_cost"
                arrays = [f[k] for k in keys]
            except Exception as exc:  # noqa: BLE001 - a truncated member
                raise ValueError(f"slices = {name!r}: a damaged .npz slice table "
                                 f"({type(exc).__name__})") from None
            finally:
                f.close()
        if version != NPZ_FORMAT_VERSION:
            raise ValueError(f"slices.format_version = {version}: this airdrop reads version "
                             f"{NPZ_FORMAT_VERSION}")
        return cls(*arrays, purpose)

    def to_npz(self, path) -> str:
        """Write ``altitude_m, x_edges_m, y_edges_m, density, purpose`` to ``path`` (.npz),
        atomically (temporary file, then rename)."""
        path = os.fspath(path)
        folder = os.path.dirname(os.path.abspath(path))
        fd, tmp = tempfile.mkstemp(prefix=".slices-", suffix=".npz", dir=folder)
        try:
            with os.fdopen(fd, "wb") as fh:
                np.savez(fh, altitude_m=self.altitude_m, x_edges_m=self.x_edges_m,
                         y_edges_m=self.y_edges_m, density=self.density,
                         purpose=np.array(self.purpose),
                         format_version=np.array(NPZ_FORMAT_VERSION))
            os.replace(tmp, path)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise
        return path

    # -- queries ---------------------------------------------------------------------------------
    @property
    def z_range_m(self):
        """``(lowest, highest)`` slice altitude [m]."""
        return float(self._asc[0]), float(self._asc[-1])

    def __len__(self):
        return self.altitude_m.size

    def __repr__(self):
        lo, hi = self.z_range_m
        return (f"SliceTable({len(self)} slices, {lo:g}..{hi:g} m, {self._p}x{self._q} bins, "
                f"purpose={self.purpose!r})")

    def density_along(self, x, y, z):
        """phi_xy [m-2] at points ``(x, y)`` on the slice surface at altitude ``z``.

        Arrays broadcast; the result has their broadcast shape.  Bilinear between bin centres in
        each slice, linear in altitude between the two bracketing slices; 0 outside a slice's
        extent, outside the slices' altitude range and at non-finite points.
        """
        x, y, z, ok = self._finite_points(x, y, z)
        a = self._asc
        if a.size == 1:
            lo = np.zeros(z.shape, dtype=np.intp)
            return np.where(ok, self._bilinear(self._order[lo], x, y), 0.0)
        k = np.clip(np.searchsorted(a, z, side="right") - 1, 0, a.size - 2)
        t = np.clip((z - a[k]) / (a[k + 1] - a[k]), 0.0, 1.0)
        v = (1.0 - t) * self._bilinear(self._order[k], x, y) \
            + t * self._bilinear(self._order[k + 1], x, y)
        return np.where(ok, v, 0.0)

    def _finite_points(self, x, y, z):
        """Broadcast ``x, y, z``; points that are not finite or outside the slices' altitudes
        are moved to a harmless place and flagged False in ``ok``."""
        x, y, z = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float),
                                      np.asarray(z, float))
        ok = np.isfinite(x) & np.isfinite(y) & np.isfinite(z)
        a = self._asc
        ok &= (z >= a[0] - _TOL_M) & (z <= a[-1] + _TOL_M)
        return np.where(ok, x, 0.0), np.where(ok, y, 0.0), np.where(ok, z, a[0]), ok

    def density_spline(self, x, y, z):
        """phi_xy [m-2] as a quadratic B-spline in x-y (bin values as coefficients, edge bins
        held out to the grid's edges, zero beyond), linear in altitude between the bracketing
        slices; 0 outside the slices' altitude range and at non-finite points."""
        x, y, z, ok = self._finite_points(x, y, z)
        a = self._asc
        if a.size == 1:
            return np.where(ok, self._spline(self._order[np.zeros(z.shape, np.intp)], x, y), 0.0)
        k = np.minimum(np.maximum(np.searchsorted(a, z, side="right") - 1, 0), a.size - 2)
        t = np.minimum(np.maximum((z - a[k]) / (a[k + 1] - a[k]), 0.0), 1.0)
        v = self._spline(self._order[k], x, y)
        if np.any(t > 0.0):
            v = (1.0 - t) * v + t * self._spline(self._order[k + 1], x, y)
        return np.where(ok, v, 0.0)

    def slice_index(self, z):
        """Index into ``density`` of the slice at each altitude ``z`` (array), or None unless
        every ``z`` is a slice altitude (to 1e-6 m)."""
        z = np.asarray(z, float)
        a = self._asc
        k = np.minimum(np.searchsorted(a, z - _TOL_M), a.size - 1)
        if not np.all(np.abs(a[k] - z) <= _TOL_M):
            return None
        return self._order[k]

    def spline_on_slices(self, s, x, y):
        """:meth:`density_spline` at points ``x, y`` on slices ``s`` (from :meth:`slice_index`,
        broadcast against them); 0 at non-finite points."""
        ok = np.isfinite(x) & np.isfinite(y)
        if ok.all():
            return self._spline(s, x, y)
        return self._spline(s, np.where(ok, x, 0.0), np.where(ok, y, 0.0)) * ok

    def _spline(self, s, x, y):
        """Quadratic B-spline value of slice(s) ``s`` (int array) at finite points ``x, y``."""
        p, q = self._p, self._q
        u = x * self._ax[s] + self._bx[s]
        v = y * self._ay[s] + self._by[s]
        inside = (u >= -0.5) & (u <= p - 0.5) & (v >= -0.5) & (v <= q - 0.5)
        u = np.minimum(np.maximum(u, -0.5), p - 0.5)
        v = np.minimum(np.maximum(v, -0.5), q - 0.5)
        i = np.floor(u + 0.5)
        j = np.floor(v + 0.5)
        tu, tv = u - i, v - j                                   # in [-1/2, 1/2]
        # weights and clamped node indices of the three nodes on each axis, stacked first
        wu = np.stack([(0.5 - tu) ** 2 * 0.5, 0.75 - tu * tu, (0.5 + tu) ** 2 * 0.5])
        wv = np.stack([(0.5 - tv) ** 2 * 0.5, 0.75 - tv * tv, (0.5 + tv) ** 2 * 0.5])
        off = np.array([-1, 0, 1]).reshape((3,) + (1,) * np.ndim(u))
        iu = np.minimum(np.maximum(i.astype(np.intp) + off, 0), p - 1) * q + s * (p * q)
        jv = np.minimum(np.maximum(j.astype(np.intp) + off, 0), q - 1)
        f = self._flat.take(iu[:, None] + jv[None, :])         # (3, 3, ...)
        return ((f * wv[None]).sum(axis=1) * wu).sum(axis=0) * inside

    def fixed(self, z) -> FixedSlices:
        """Precompute :meth:`density_along` at altitudes ``z`` (M,) [m] that do not change
        between calls (the optimizer's candidate grid), for :meth:`density_fixed`."""
        z = np.asarray(z, float).reshape(-1)
        a = self._asc
        ok = np.isfinite(z) & (z >= a[0] - _TOL_M) & (z <= a[-1] + _TOL_M)
        zz = np.where(ok, z, a[0])
        if a.size == 1:
            sl = [(None, self._order[np.zeros(z.shape, dtype=np.intp)])]
        else:
            k = np.clip(np.searchsorted(a, zz, side="right") - 1, 0, a.size - 2)
            t = np.clip((zz - a[k]) / (a[k + 1] - a[k]), 0.0, 1.0)
            if np.all((t == 0.0) | (t == 1.0)):
                # on the slices: (1 - t) A + t B is exactly A or B
                sl = [(None, self._order[np.where(t == 1.0, k + 1, k)])]
            else:
                sl = [(1.0 - t, self._order[k]), (t, self._order[k + 1])]
        parts = tuple((w, np.stack([self._ax[s], self._ay[s]]),
                       np.stack([self._bx[s], self._by[s]]), s * (self._p * self._q))
                      for w, s in sl)
        return FixedSlices(z, parts, None if ok.all() else ok)

    def density_fixed(self, x, y, fixed: FixedSlices):
        """:meth:`density_along` at finite points ``x, y`` (N, M) on the slice surface at the
        precomputed altitudes ``fixed`` (:meth:`fixed`, M altitudes) [m-2]; the same value."""
        return self.density_fixed_xy(np.stack([x, y]), fixed)

    def density_fixed_xy(self, xy, fixed: FixedSlices):
        """:meth:`density_fixed` with the points stacked: ``xy`` (2, N, M) (north, east)."""
        out = None
        for w, a, b, base in fixed.parts:
            v = self._bilinear_uv(base, xy * a[:, None, :] + b[:, None, :])
            if w is not None:
                v *= w
            out = v if out is None else out + v
        if fixed.inside is not None:
            out *= fixed.inside
        return out

    def _bilinear_uv(self, base, uv):
        """Bilinear value (N, M) at fractional bin-centre coordinates ``uv`` (2, N, M) (finite;
        overwritten) of the slices starting at flat index ``base`` (M,): :meth:`_bilinear`
        from ``u, v`` on, with the same arithmetic."""
        q = self._q
        top = self._uv_top
        inside = ((uv >= -0.5) & (uv <= top + 0.5)).all(axis=0)
        np.maximum(uv, 0.0, out=uv)
        np.minimum(uv, top, out=uv)
        ij = uv.astype(np.intp)
        np.minimum(ij, self._ij_top, out=ij)
        uv -= ij                                        # fractions
        idx = ij[0] * q
        idx += ij[1]
        idx += base
        u, v = uv
        dj, di = self._corner[1], self._corner[2]
        flat = self._flat
        f00 = flat.take(idx)
        f01 = flat.take(idx + dj)
        idx += di
        f10 = flat.take(idx)
        f11 = flat.take(idx + dj)
        # f00 + u (f10 - f00) + v (f01 - f00) + u v (f00 - f01 - f10 + f11), as _bilinear
        c = f00 - f01
        c -= f10
        c += f11
        f10 -= f00
        f10 *= u
        f01 -= f00
        f01 *= v
        u *= v
        u *= c
        f00 += f10
        f00 += f01
        f00 += u
        f00 *= inside
        return f00

    def _bilinear(self, s, x, y):
        """Bilinear value of slice(s) ``s`` (int array) at finite points ``x, y``."""
        p, q = self._p, self._q
        u = x * self._ax[s] + self._bx[s]
        v = y * self._ay[s] + self._by[s]
        inside = (u >= -0.5) & (u <= p - 0.5) & (v >= -0.5) & (v <= q - 0.5)
        u = np.clip(u, 0.0, p - 1.0)
        v = np.clip(v, 0.0, q - 1.0)
        i0 = np.minimum(u.astype(np.intp), max(p - 2, 0))
        j0 = np.minimum(v.astype(np.intp), max(q - 2, 0))
        u = u - i0
        v = v - j0
        di, dj = (q if p > 1 else 0), (1 if q > 1 else 0)
        b = s * (p * q) + i0 * q + j0
        f = self._flat
        f00, f01, f10, f11 = f[b], f[b + dj], f[b + di], f[b + (di + dj)]
        val = f00 + u * (f10 - f00) + v * (f01 - f00) + (u * v) * (f00 - f01 - f10 + f11)
        return val * inside
