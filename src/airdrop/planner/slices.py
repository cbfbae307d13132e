"""x-y marginal "slices" of the back-propagated joint PDF (thesis Chapter 3, Fig. 3.7).

At altitudes ``z_t,max, z_t,max - dr, ..., >= z_t,min`` the positions of all converged BVP
trajectories are binned on ``p x q`` bins spanning that altitude's samples.  Two estimators:

``"mass"`` (default)
    Each sample carries its probability mass along its trajectory (the Liouville flow conserves
    it); a bin's density is the mass in it divided by its area.  This is the marginal of the
    transported distribution, whatever the joint-PDF values.
``"thesis"``
    The thesis's estimator: the mean of the joint-PDF values (Eq. 34) of the samples in a bin,
    normalized by bin area and the total over all bins.  The SLE values of different samples
    differ by many orders of magnitude at altitude: the main canopy contracts velocity space at a
    rate ``4 c |V|`` that grows with C_d, so ``log phi`` falls by about 13 per standard deviation of
    C_d over 1,000 m.  A bin's mean is then set by its lowest-C_d sample, not by how much
    probability is there, and the slice follows the C_d sampling rather than the marginal.

Both are computed by the numba kernel in two passes (bounding boxes, then histograms), in fixed
chunks, so results do not depend on the thread count.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._version import __version__
from ..core import descent as kernel
from ..descent import descend_main
from ..errors import InputError, positive
from ..io import write_dataset
from .bvp import BVPResult
from .joint import GroundSamples

ESTIMATORS = ("mass", "thesis")

#: Version of the slices file layout, written as the ``slices_format_version`` attribute and
#: checked by :func:`open_slices` (files from before the attribute, which carry
#: ``airdrop_version``, are version 1).
SLICES_FORMAT_VERSION = 1

#: The variables of a slices file and their dimensions.
_LAYOUT = {"density": ("altitude_m", "i", "j"), "x_edges_m": ("altitude_m", "i_edge"),
           "y_edges_m": ("altitude_m", "j_edge")}


@dataclass
class Slices:
    """Marginal densities phi_xy on per-altitude bin grids.

    Attributes
    ----------
    altitude_m : ndarray (L,)
        Slice altitudes, from z_t,max down.
    x_edges_m : ndarray (L, p + 1), y_edges_m : ndarray (L, q + 1)
        Bin edges per altitude [m].
    density : ndarray (L, p, q)
        phi_xy [m-2]; each slice integrates to the probability carried by converged samples.
    attrs : dict
        Scenario, estimator, purpose, N, ... (written to the netCDF file).
    """

    altitude_m: np.ndarray
    x_edges_m: np.ndarray
    y_edges_m: np.ndarray
    density: np.ndarray
    attrs: dict = field(default_factory=dict)

    @property
    def x_centers_m(self):
        return 0.5 * (self.x_edges_m[:, 1:] + self.x_edges_m[:, :-1])

    @property
    def y_centers_m(self):
        return 0.5 * (self.y_edges_m[:, 1:] + self.y_edges_m[:, :-1])

    def level(self, altitude_m: float) -> int:
        """Index of the slice nearest ``altitude_m``."""
        return int(np.argmin(np.abs(self.altitude_m - altitude_m)))

    def to_dataset(self):
        import xarray as xr

        ds = xr.Dataset(
            {"density": (("altitude_m", "i", "j"), self.density,
                         {"units": "m-2", "long_name": "x-y marginal density phi_xy"}),
             "x_edges_m": (("altitude_m", "i_edge"), self.x_edges_m, {"units": "m"}),
             "y_edges_m": (("altitude_m", "j_edge"), self.y_edges_m, {"units": "m"}),
             "x_m": (("altitude_m", "i"), self.x_centers_m, {"units": "m",
                                                             "long_name": "bin centre north"}),
             "y_m": (("altitude_m", "j"), self.y_centers_m, {"units": "m",
                                                             "long_name": "bin centre east"})},
            coords={"altitude_m": self.altitude_m},
            attrs={**{k: _attr(v) for k, v in self.attrs.items()},
                   "airdrop_version": __version__,
                   "slices_format_version": SLICES_FORMAT_VERSION,
                   "frame": "x north, y east, altitude above ground positive up"})
        return ds

    def save(self, path):
        """Write the slices to netCDF atomically."""
        return write_dataset(self.to_dataset(), path)

    def sample_positions(self, altitude_m: float, n: int, rng) -> np.ndarray:
        """Draw ``n`` points from the slice nearest ``altitude_m`` (rejection-free: pick a bin by
        its probability, then a uniform point in it)."""
        lv = self.level(altitude_m)
        d = self.density[lv]
        xe, ye = self.x_edges_m[lv], self.y_edges_m[lv]
        area = np.outer(np.diff(xe), np.diff(ye))
        p = (d * area).ravel()
        p = p / p.sum()
        k = rng.choice(p.size, size=n, p=p)
        i, j = np.unravel_index(k, d.shape)
        x = xe[i] + rng.random(n) * (xe[i + 1] - xe[i])
        y = ye[j] + rng.random(n) * (ye[j + 1] - ye[j])
        return np.column_stack([x, y])


def _attr(v):
    return v if isinstance(v, (str, int, float, np.integer, np.floating)) else str(v)


def open_slices(path) -> Slices:
    """Read slices written by :meth:`Slices.save`, validated.

    Raises
    ------
    InputError
        One line naming what is wrong: no such file, not a readable netCDF file, not a slices
        file (missing variables, e.g. a cost map), an unknown ``slices_format_version``,
        transposed or mis-shaped arrays, non-finite or negative densities, edges or altitudes
        out of order, or densities that are zero everywhere (no probability to fly to).
    """
    import os

    import xarray as xr

    name = os.fspath(path)
    if not os.path.isfile(name):
        raise InputError("slices", name, "must be an existing slices file from airdrop plan "
                         "(.nc)")
    try:
        with xr.open_dataset(name) as ds:
            ds = ds.load()
    except Exception as exc:  # noqa: BLE001 - any unreadable file gets the same one line
        raise InputError("slices", name, "must be a netCDF slices file from airdrop plan "
                         f"(cannot read it: {type(exc).__name__})") from None
    missing = [v for v in (*_LAYOUT, "altitude_m") if v not in ds.variables]
    if missing:
        hint = " (this looks like a cost map)" if "cost" in ds.variables else ""
        raise InputError("slices", name, "must be a slices file from airdrop plan: it has no "
                         f"{', '.join(missing)}{hint}")
    version = ds.attrs.get("slices_format_version")
    if version is None and "airdrop_version" not in ds.attrs:
        raise InputError("slices", name, "must be a slices file from airdrop plan: it has no "
                         "slices_format_version (or airdrop_version) attribute")
    if version is not None and str(version) != str(SLICES_FORMAT_VERSION):
        raise InputError("slices.slices_format_version", version,
                         f"this airdrop reads version {SLICES_FORMAT_VERSION}; re-run airdrop "
                         "plan")
    for var, dims in _LAYOUT.items():
        if ds[var].dims != dims:
            raise InputError(f"slices.{var}", f"dimensions {ds[var].dims}",
                             f"must be {dims} (transposed or not written by airdrop plan)")
    s = Slices(np.asarray(ds.altitude_m.values, float), np.asarray(ds.x_edges_m.values, float),
               np.asarray(ds.y_edges_m.values, float), np.asarray(ds.density.values, float),
               dict(ds.attrs))
    check_slices(s)
    return s


def check_slices(s: Slices) -> Slices:
    """Validate the arrays of a slice set (shapes, finite values, order); see
    :func:`open_slices`.  Returns ``s``."""
    alt, xe, ye, d = s.altitude_m, s.x_edges_m, s.y_edges_m, s.density
    n = alt.size
    if alt.ndim != 1 or n == 0:
        raise InputError("slices.altitude_m", f"shape {alt.shape}", "must be (L,) with L >= 1")
    if d.ndim != 3 or d.shape[0] != n or xe.shape != (n, d.shape[1] + 1) or \
            ye.shape != (n, d.shape[2] + 1) or min(d.shape[1:]) < 1:
        raise InputError("slices", f"altitude {alt.shape}, x_edges {xe.shape}, y_edges "
                         f"{ye.shape}, density {d.shape}",
                         "shapes must be (L,), (L, p + 1), (L, q + 1), (L, p, q)")
    for field_name, a in (("altitude_m", alt), ("x_edges_m", xe), ("y_edges_m", ye),
                          ("density", d)):
        bad = ~np.isfinite(a)
        if bad.any():
            raise InputError(f"slices.{field_name}", f"{int(bad.sum())} non-finite values",
                             "must all be finite")
    if np.any(d < 0):
        raise InputError("slices.density", float(d.min()), "must be >= 0 [m-2]")
    for field_name, e in (("x_edges_m", xe), ("y_edges_m", ye)):
        if np.any(np.diff(e, axis=1) <= 0):
            raise InputError(f"slices.{field_name}", "edges out of order",
                             "must increase strictly along each slice")
    if n > 1:
        step = np.diff(alt)
        if not (np.all(step > 0) or np.all(step < 0)):
            raise InputError("slices.altitude_m", "not monotonic", "must be strictly monotonic")
    if not np.any(d > 0):
        raise InputError("slices.density", "zero everywhere",
                         "must carry some probability: re-run airdrop plan (an optimized "
                         "policy has nothing to aim at)")
    return s


@dataclass(frozen=True)
class SliceLevels:
    """The altitudes and bin counts of a slice set (validated), shared by every chunk.

    Attributes
    ----------
    top_m, bottom_m, resolution_m : float
        z_t,max, z_t,min and Delta r [m].
    altitudes_m : ndarray (L,)
        Slice altitudes from the top down [m].
    sub : int
        RK4 steps per slice (each ``resolution_m / sub`` high).
    bins : (int, int)
    estimator : str
    """

    top_m: float
    bottom_m: float
    resolution_m: float
    altitudes_m: np.ndarray
    sub: int
    bins: tuple
    estimator: str

    @property
    def n_slices(self) -> int:
        return self.altitudes_m.size

    @property
    def step_m(self) -> float:
        return self.resolution_m / self.sub


def slice_levels(top_altitude_m: float, bottom_altitude_m: float, *, resolution_m: float = 4.0,
                 bins=(60, 60), estimator: str = "mass", step_m: float = 4.0) -> SliceLevels:
    """Check the slice settings and lay the levels (see :func:`compute_slices`)."""
    if estimator not in ESTIMATORS:
        raise InputError("planner.estimator", estimator, "must be 'mass' or 'thesis'")
    dr = positive("planner.resolution_m", resolution_m)
    z_top = positive("planner.z_max_m", top_altitude_m)
    if not 0 <= bottom_altitude_m < z_top:
        raise InputError("planner.z_min_m", bottom_altitude_m,
                         f"must be >= 0 and < z_max_m ({z_top:g})")
    ratio = z_top / dr
    if abs(ratio - round(ratio)) > 1e-9:
        raise InputError("planner.resolution_m", resolution_m,
                         f"z_max_m ({z_top:g}) must be a whole number of slice resolutions")
    p, q = (int(b) for b in bins)
    if p < 1 or q < 1:
        raise InputError("planner.bins", bins, "must be two positive integers")
    sub = int(math.ceil(dr / positive("planner.step_m", step_m) - 1e-9))
    n_slices = int(math.floor((z_top - bottom_altitude_m) / dr + 1e-9)) + 1
    return SliceLevels(float(z_top), float(bottom_altitude_m), float(dr),
                       z_top - dr * np.arange(n_slices), sub, (p, q), estimator)


def _kernel_arrays(lv, mode, mass, logphi_top, phi_ref, x_lo, inv_dx, y_lo, inv_dy, bounds, hm,
                   hp, hc):
    return (mode, lv.sub, lv.n_slices, mass, logphi_top, phi_ref, x_lo, inv_dx, y_lo, inv_dy,
            bounds, hm, hp, hc)


def chunk_phi_reference(lv: SliceLevels, logphi_top, liouville_integral) -> np.ndarray:
    """Per level, the largest ``log phi`` of a chunk's samples (``-inf`` where it has none): the
    reference that keeps ``exp()`` in range; the SLE integral grows roughly linearly with the
    altitude fallen.  The maximum over chunks is exact whatever their order."""
    good = np.isfinite(logphi_top)
    if not good.any():
        return np.full(lv.n_slices, -np.inf)
    frac = (lv.top_m - lv.altitudes_m) / lv.top_m
    lp, li = logphi_top[good], liouville_integral[good]
    return np.array([np.max(lp + li * f) for f in frac])


def chunk_bounds(lv: SliceLevels, start_xy, parameters, mass, wind, *, vehicle=None,
                 atmosphere=None) -> np.ndarray:
    """Per level, the bounding box ``(x min, x max, y min, y max)`` of a chunk's samples with
    positive mass, (L, 4) [m] (``+-inf`` where there are none); min and max combine exactly."""
    z1 = np.zeros(lv.n_slices)
    bounds = np.empty((kernel.NCHUNK, lv.n_slices, 4))
    bounds[..., 0::2] = np.inf
    bounds[..., 1::2] = -np.inf
    dummy = np.zeros((1, 1, 1, 1))
    descend_main(start_xy[:, 0], start_xy[:, 1], lv.top_m, wind, parameters=parameters,
                 slices=_kernel_arrays(lv, kernel.MODE_BOUNDS, mass, np.zeros(mass.size), z1,
                                       z1, z1, z1, z1, bounds, dummy, dummy, dummy),
                 vehicle=vehicle, step_m=lv.step_m, atmosphere=atmosphere)
    return np.stack([bounds[..., 0].min(axis=0), bounds[..., 1].max(axis=0),
                     bounds[..., 2].min(axis=0), bounds[..., 3].max(axis=0)], axis=1)


def bin_edges(lv: SliceLevels, bounds) -> tuple:
    """``(x_lo, x_hi, y_lo, y_hi)`` per level from the combined bounding boxes, padded so that
    the outermost samples fall inside."""
    lo_x, hi_x, lo_y, hi_y = (bounds[:, c] for c in range(4))
    pad_x = np.maximum(1e-6 * (hi_x - lo_x), 1e-3)
    pad_y = np.maximum(1e-6 * (hi_y - lo_y), 1e-3)
    return lo_x - pad_x, hi_x + pad_x, lo_y - pad_y, hi_y + pad_y


def chunk_histograms(lv: SliceLevels, start_xy, parameters, mass, logphi_top, phi_ref, edges,
                     wind, *, vehicle=None, atmosphere=None) -> tuple:
    """A chunk's histograms on the common bins: probability mass, (L, p, q), and for the
    ``"thesis"`` estimator the sums of ``exp(log phi - phi_ref)`` and the sample counts (else
    ``None``).  ``logphi_top`` is ``-inf`` for samples left out."""
    p, q = lv.bins
    lo_x, hi_x, lo_y, hi_y = edges
    good = np.isfinite(logphi_top)
    dummy = np.zeros((1, 1, 1, 1))
    hm = np.zeros((kernel.NCHUNK, lv.n_slices, p, q))
    thesis = lv.estimator == "thesis"
    hp = np.zeros_like(hm) if thesis else dummy
    hc = np.zeros_like(hm) if thesis else dummy
    descend_main(start_xy[:, 0], start_xy[:, 1], lv.top_m, wind, parameters=parameters,
                 slices=_kernel_arrays(lv, kernel.MODE_BIN, mass, np.where(good, logphi_top, 0.0),
                                       phi_ref, lo_x, p / (hi_x - lo_x), lo_y, q / (hi_y - lo_y),
                                       np.zeros((kernel.NCHUNK, lv.n_slices, 4)), hm, hp, hc),
                 vehicle=vehicle, step_m=lv.step_m, atmosphere=atmosphere)
    return (hm.sum(axis=0), hp.sum(axis=0) if thesis else None,
            hc.sum(axis=0) if thesis else None)


def finish_slices(lv: SliceLevels, edges, histograms, total_mass: float, *,
                  smooth_bins: float = 0.0, attrs=None) -> Slices:
    """Densities from the summed histograms (see the module docstring), optionally smoothed."""
    p, q = lv.bins
    lo_x, hi_x, lo_y, hi_y = edges
    hm, hp, hc = histograms
    x_edges = lo_x[:, None] + (hi_x - lo_x)[:, None] * np.linspace(0, 1, p + 1)[None]
    y_edges = lo_y[:, None] + (hi_y - lo_y)[:, None] * np.linspace(0, 1, q + 1)[None]
    area = ((hi_x - lo_x) / p * (hi_y - lo_y) / q)[:, None, None]
    if lv.estimator == "mass":
        dens = hm / area
    else:
        mean = np.divide(hp, hc, out=np.zeros_like(hp), where=hc > 0)
        norm = (mean * area).sum(axis=(1, 2), keepdims=True)
        dens = total_mass * mean / np.where(norm > 0, norm, 1.0)
    if smooth_bins > 0:
        from scipy.ndimage import gaussian_filter

        # the same length in metres in every slice (bins of the lowest slice): a kernel fixed in
        # bins would be wider in the higher, wider slices and lower their peaks more, which
        # pulls the optimizer's arg max down in altitude
        bx, by = (hi_x - lo_x) / p, (hi_y - lo_y) / q
        sx, sy = smooth_bins * bx[-1] / bx, smooth_bins * by[-1] / by
        dens = np.stack([gaussian_filter(d, (a, b), mode="constant")
                         for d, a, b in zip(dens, sx, sy)])
        norm = (dens * area).sum(axis=(1, 2), keepdims=True)
        dens = total_mass * dens / np.where(norm > 0, norm, 1.0)
    base = {"estimator": lv.estimator, "z_max_m": lv.top_m, "z_min_m": lv.bottom_m,
            "resolution_m": lv.resolution_m, "bins": f"{p}x{q}",
            "probability_in_slices": total_mass, "smooth_bins": float(smooth_bins)}
    return Slices(lv.altitudes_m, x_edges, y_edges, dens, {**base, **(attrs or {})})


def compute_slices(samples: GroundSamples, bvp: BVPResult, wind, top_altitude_m: float,
                   bottom_altitude_m: float, *, vehicle=None, atmosphere=None,
                   resolution_m: float = 4.0, bins=(60, 60), estimator: str = "mass",
                   step_m: float = 4.0, smooth_bins: float = 0.0) -> Slices:
    """Back-propagate the ground joint PDF along the BVP trajectories and bin it into slices.

    All samples form one chunk here; :func:`airdrop.planner.plan` runs the same steps
    (:func:`chunk_bounds`, :func:`chunk_histograms`, :func:`finish_slices`) on fixed chunks.

    Parameters
    ----------
    samples, bvp
        The discretized ground PDF and its BVP solutions (non-converged samples are excluded).
    top_altitude_m, bottom_altitude_m : float
        z_t,max and z_t,min [m]; ``top_altitude_m`` must be a multiple of ``resolution_m``.
    resolution_m : float
        Altitude between slices, Delta r [m].
    bins : (int, int)
        p x q bins per slice.
    estimator : {"mass", "thesis"}
    smooth_bins : float
        Optional Gaussian smoothing of each slice: standard deviation in bins of the lowest slice,
        the same length in metres in every slice; 0 for none.
    """
    lv = slice_levels(top_altitude_m, bottom_altitude_m, resolution_m=resolution_m, bins=bins,
                      estimator=estimator, step_m=step_m)
    mass = np.where(bvp.converged, samples.mass, 0.0)
    logphi_top = np.where(bvp.converged, samples.log_density - bvp.liouville_integral, -np.inf)
    if not np.isfinite(logphi_top).any():
        raise InputError("planner", "no converged sample", "every BVP failed; nothing to bin")
    phi_ref = chunk_phi_reference(lv, logphi_top, bvp.liouville_integral)
    kw = dict(vehicle=vehicle, atmosphere=atmosphere)
    edges = bin_edges(lv, chunk_bounds(lv, bvp.start_xy, samples.parameters, mass, wind, **kw))
    hist = chunk_histograms(lv, bvp.start_xy, samples.parameters, mass, logphi_top, phi_ref,
                            edges, wind, **kw)
    return finish_slices(lv, edges, hist, float(mass.sum()), smooth_bins=smooth_bins,
                         attrs={"samples": len(samples), "converged": int(bvp.converged.sum()),
                                "sampling": samples.method})
