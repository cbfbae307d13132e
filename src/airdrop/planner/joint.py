"""Ground joint PDF and its discretization into samples, thesis Eq. (29).

``phi_0 = phi_PI(x, y) * prod_i phi_i(p_i)`` over the augmented vector ``(x, y, C_d, wind scale,
wind direction offset)``.  The support box is the desired distribution's support in x, y and, for
each uncertain parameter, its ``[ppf(eps), ppf(1 - eps)]`` interval (a point-mass parameter stays
fixed).  Points are laid on a grid, drawn pseudo-randomly, or drawn quasi-randomly (scrambled
Sobol or Halton, ``scipy.stats.qmc``) uniformly over the box; each carries its joint density value
``phi_0`` and its probability mass ``phi_0 * V / N``, normalized so the masses sum to one.

Uniform points over the box waste most of them: the masses of a Gaussian target with three
Gaussian parameters, each spread over ``+-3.7 sigma``, differ so much that the effective sample
size ``(sum m)^2 / sum m^2`` is about 2.5 % of N, and the slices binned from them are noisy at
the 20-40 % level in the bins that decide (N = 200,000, 60 x 60 bins).  ``"importance"`` (the
default) draws the points from the joint PDF itself, by inverse transforms of scrambled Sobol
points: the parameters through their laws' quantile functions (truncated to the same box), the
impact point through a 256 x 256 raster of ``phi_PI`` (a cell by its mass, then uniformly inside
it; 1 % of the proposal is spread uniformly over the box so that no point of positive density is
left out).  Each point's mass is ``phi_PI / q`` (``q`` the raster proposal density), normalized;
the masses are then nearly equal and the effective sample size is close to N.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from scipy.stats import qmc

from ..distributions import ImpactDistribution
from ..errors import InputError
from ..uncertainty import Parameters, Uncertainty

METHODS = ("importance", "grid", "random", "sobol", "halton")
#: Raster cells per side of the importance proposal, and its uniform share.
PROPOSAL_CELLS = 256
PROPOSAL_FLOOR = 0.01
TAIL = 1e-4


@dataclass
class GroundSamples:
    """Discretized ground joint PDF.

    Attributes
    ----------
    impact_xy : ndarray (N, 2)
        Desired impact points [m].
    parameters : Parameters
        Each sample's main C_d, wind scale and direction offset.
    log_density : ndarray (N,)
        ``log phi_0`` (``-inf`` where phi_0 = 0).
    mass : ndarray (N,)
        Probability mass, summing to 1.
    raw_mass_sum : float
        Sum of ``phi_0 V / N`` before normalization (close to 1 when the box and N suffice).
    method : str
    """

    impact_xy: np.ndarray
    parameters: Parameters
    log_density: np.ndarray
    mass: np.ndarray
    raw_mass_sum: float
    method: str

    def __len__(self):
        return self.mass.size

    def take(self, index) -> "GroundSamples":
        return GroundSamples(self.impact_xy[index], self.parameters.take(index),
                             self.log_density[index], self.mass[index], self.raw_mass_sum,
                             self.method)


def discretize(distribution: ImpactDistribution, uncertainty: Uncertainty, n: int, *,
               method: str = "importance", seed: int = 0) -> GroundSamples:
    """Discretize the ground joint PDF of Eq. (29) into about ``n`` samples.

    ``grid`` gives ``k`` points per uncertain parameter (``k ~ n^(1/5)``, 3 to 15) and a square
    x-y grid with the rest; the other methods give exactly ``n``.
    """
    if int(n) < 1:
        raise InputError("planner.samples", n, "must be >= 1")
    if method not in METHODS:
        raise InputError("planner.sampling", method, f"must be one of {', '.join(METHODS)}")
    n = int(n)
    x0, x1, y0, y1 = distribution.bounds()
    laws = [uncertainty.main_drag_coefficient, uncertainty.wind_magnitude_scale,
            uncertainty.wind_direction_offset_rad]
    frozen = [d.frozen() for d in laws]
    lo = [x0, y0]
    hi = [x1, y1]
    free = [True, True]
    for d, f in zip(laws, frozen):
        if d.is_point_mass:
            v = float(f.mean())
            lo.append(v)
            hi.append(v)
            free.append(False)
        else:
            lo.append(float(f.ppf(TAIL)))
            hi.append(float(f.ppf(1 - TAIL)))
            free.append(True)
    lo, hi, free = np.array(lo), np.array(hi), np.array(free)
    dims = int(free.sum())
    if method == "importance":
        return _importance(distribution, laws, frozen, lo, hi, free, n, seed)
    if method == "grid":
        u = _grid_unit(n, free)
    elif method == "random":
        u = np.random.default_rng(np.random.SeedSequence(seed)).random((n, dims))
    else:
        eng = (qmc.Sobol(dims, scramble=True, seed=np.random.default_rng(seed))
               if method == "sobol" else
               qmc.Halton(dims, scramble=True, seed=np.random.default_rng(seed)))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # Sobol balance note for n != 2^m
            u = eng.random(n)
    pts = np.empty((u.shape[0], 5))
    pts[:, free] = lo[free] + u * (hi[free] - lo[free])
    pts[:, ~free] = lo[~free]
    with np.errstate(divide="ignore"):
        logd = np.log(distribution.pdf(pts[:, 0], pts[:, 1]))
        for c, (d, f) in enumerate(zip(laws, frozen), start=2):
            if not d.is_point_mass:
                logd = logd + f.logpdf(pts[:, c])
    volume = float(np.prod((hi - lo)[free]))
    raw = np.exp(logd) * volume / pts.shape[0]
    total = float(raw.sum())
    if not total > 0:
        raise InputError("planner.samples", n, "no sample has positive joint density; "
                         "raise the number of samples")
    params = Parameters(pts[:, 2], pts[:, 3], pts[:, 4])
    return GroundSamples(pts[:, :2].copy(), params, logd, raw / total, total, method)


def _importance(distribution, laws, frozen, lo, hi, free, n, seed) -> GroundSamples:
    """Points drawn from the joint PDF itself (module docstring)."""
    x0, y0, x1, y1 = lo[0], lo[1], hi[0], hi[1]
    c = PROPOSAL_CELLS
    dx, dy = (x1 - x0) / c, (y1 - y0) / c
    xc = x0 + (np.arange(c) + 0.5) * dx
    yc = y0 + (np.arange(c) + 0.5) * dy
    X, Y = np.meshgrid(xc, yc, indexing="ij")
    p = np.maximum(np.nan_to_num(distribution.pdf(X, Y)), 0.0).ravel()
    if not p.sum() > 0:
        raise InputError("planner.distribution", "its density", "is zero on a 256 x 256 raster "
                         "of its support; use a finer distribution or larger regions")
    q = (1.0 - PROPOSAL_FLOOR) * p / p.sum() + PROPOSAL_FLOOR / p.size      # cell masses
    cdf = np.cumsum(q)
    cdf /= cdf[-1]
    npar = int(free[2:].sum())
    eng = qmc.Sobol(3 + npar, scramble=True, seed=np.random.default_rng(seed))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # Sobol balance note for n != 2^m
        u = eng.random(n)
    k = np.minimum(np.searchsorted(cdf, u[:, 0], side="right"), p.size - 1)
    i, j = np.divmod(k, c)
    pts = np.empty((n, 5))
    pts[:, 0] = x0 + (i + u[:, 1]) * dx
    pts[:, 1] = y0 + (j + u[:, 2]) * dy
    logd = np.full(n, 0.0)
    col = 3
    for d, f, (ci, fr) in zip(laws, frozen, enumerate(free[2:], start=2)):
        if not fr:
            pts[:, ci] = lo[ci]
            continue
        # the law truncated to the box the other methods use: [ppf(TAIL), ppf(1 - TAIL)]
        pts[:, ci] = f.ppf(TAIL + u[:, col] * (1.0 - 2.0 * TAIL))
        logd = logd + f.logpdf(pts[:, ci])
        col += 1
    with np.errstate(divide="ignore"):
        log_xy = np.log(distribution.pdf(pts[:, 0], pts[:, 1]))
    logd = logd + log_xy
    weight = np.exp(log_xy) / (q[k] / (dx * dy))                    # phi_PI / proposal
    total = float(weight.sum())
    if not total > 0:
        raise InputError("planner.samples", n, "no sample has positive joint density; "
                         "raise the number of samples")
    params = Parameters(pts[:, 2], pts[:, 3], pts[:, 4])
    return GroundSamples(pts[:, :2].copy(), params, logd, weight / total, total / n,
                         "importance")


def _grid_unit(n, free):
    npar = int(free[2:].sum())
    k = int(np.clip(round(n ** 0.2), 3, 15)) if npar else 1
    nxy = max(1, int(np.sqrt(n / k ** npar)))
    axes = []
    for c, f in enumerate(free):
        if not f:
            continue
        m = nxy if c < 2 else k
        axes.append((np.arange(m) + 0.5) / m)
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.column_stack([a.ravel() for a in mesh])
