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
    x-y grid with the rest; the other methods give exactly ``n``.  The same as drawing every
    sample of :func:`sample_design` at once and normalizing the masses.
    """
    design = sample_design(distribution, uncertainty, n, method=method, seed=seed)
    draw = design.draw(0, design.count)
    total = float(draw.weight.sum())
    return design.samples(draw, total)


@dataclass
class Draw:
    """Samples ``start`` to ``start + len`` of a :class:`SampleDesign`, masses not yet
    normalized (the normalization needs the sum over all samples).

    Attributes
    ----------
    start : int
        Index of the first sample in the whole set.
    impact_xy : ndarray (M, 2)
        Desired impact points [m].
    parameters : Parameters
    log_density : ndarray (M,)
        ``log phi_0``.
    weight : ndarray (M,)
        Unnormalized probability mass (``phi_0 V / N``, or ``phi_PI / q`` for importance).
    """

    start: int
    impact_xy: np.ndarray
    parameters: Parameters
    log_density: np.ndarray
    weight: np.ndarray

    def __len__(self):
        return self.weight.size


@dataclass(frozen=True)
class SampleDesign:
    """Everything global about how the N samples are laid (the support box, the importance
    proposal raster, the seed), so that any range of samples can be drawn on its own.

    A range draws exactly the numbers that drawing all N at once gives for it: the quasi-random
    engines (scrambled Sobol, Halton) are fast-forwarded to the range's first point, the
    pseudo-random stream (PCG64) is advanced past the earlier draws, and the grid's points are
    addressed by their index.  The draws of a range therefore depend on the seed and the range
    only, never on how the samples are cut into chunks or where a chunk is drawn.

    Attributes
    ----------
    distribution : ImpactDistribution
    laws : tuple of Distribution
        Main C_d, wind scale and direction offset laws.
    lo, hi : ndarray (5,)
        Support box of ``(x, y, C_d, scale, offset)``.
    free : ndarray of bool (5,)
        Which coordinates vary (a point-mass parameter stays at its value).
    method : str
    seed : int
    count : int
        Number of samples (``n``, or the grid's point count).
    grid_shape : tuple of int
        Points per free coordinate (``"grid"`` only).
    cdf : ndarray or None
        Cumulative cell masses of the importance proposal (``"importance"`` only).
    cell_mass : ndarray or None
        The proposal's cell masses ``q``.
    """

    distribution: ImpactDistribution
    laws: tuple
    lo: np.ndarray
    hi: np.ndarray
    free: np.ndarray
    method: str
    seed: int
    count: int
    grid_shape: tuple = ()
    cdf: np.ndarray | None = None
    cell_mass: np.ndarray | None = None

    def draw(self, start: int, stop: int) -> Draw:
        """Draw samples ``start`` to ``stop - 1`` (unnormalized masses)."""
        start, stop = int(start), int(stop)
        if not 0 <= start <= stop <= self.count:
            raise InputError("planner.chunk", (start, stop), f"must lie in [0, {self.count}]")
        if self.method == "importance":
            return self._importance(start, stop)
        m = stop - start
        dims = int(self.free.sum())
        lo, hi, free = self.lo, self.hi, self.free
        if self.method == "grid":
            idx = np.unravel_index(np.arange(start, stop), self.grid_shape)
            u = np.column_stack([(i + 0.5) / k for i, k in zip(idx, self.grid_shape)]) \
                if dims else np.zeros((m, 0))
        elif self.method == "random":
            bits = np.random.PCG64(np.random.SeedSequence(self.seed))
            bits.advance(start * dims)          # one 64-bit draw per double
            u = np.random.Generator(bits).random((m, dims))
        else:
            u = _qmc_points(self.method, dims, self.seed, start, m)
        pts = np.empty((m, 5))
        pts[:, free] = lo[free] + u * (hi[free] - lo[free])
        pts[:, ~free] = lo[~free]
        with np.errstate(divide="ignore"):
            logd = np.log(self.distribution.pdf(pts[:, 0], pts[:, 1]))
            for c, d in enumerate(self.laws, start=2):
                if not d.is_point_mass:
                    logd = logd + d.frozen().logpdf(pts[:, c])
        volume = float(np.prod((hi - lo)[free]))
        weight = np.exp(logd) * volume / self.count
        return Draw(start, pts[:, :2].copy(), Parameters(pts[:, 2], pts[:, 3], pts[:, 4]), logd,
                    weight)

    def _importance(self, start, stop) -> Draw:
        """Points drawn from the joint PDF itself (module docstring)."""
        lo, hi, free = self.lo, self.hi, self.free
        x0, y0, x1, y1 = lo[0], lo[1], hi[0], hi[1]
        c = PROPOSAL_CELLS
        dx, dy = (x1 - x0) / c, (y1 - y0) / c
        m = stop - start
        npar = int(free[2:].sum())
        u = _qmc_points("sobol", 3 + npar, self.seed, start, m)
        q = self.cell_mass
        k = np.minimum(np.searchsorted(self.cdf, u[:, 0], side="right"), q.size - 1)
        i, j = np.divmod(k, c)
        pts = np.empty((m, 5))
        pts[:, 0] = x0 + (i + u[:, 1]) * dx
        pts[:, 1] = y0 + (j + u[:, 2]) * dy
        logd = np.full(m, 0.0)
        col = 3
        for d, (ci, fr) in zip(self.laws, enumerate(free[2:], start=2)):
            if not fr:
                pts[:, ci] = lo[ci]
                continue
            f = d.frozen()
            # the law truncated to the box the other methods use: [ppf(TAIL), ppf(1 - TAIL)]
            pts[:, ci] = f.ppf(TAIL + u[:, col] * (1.0 - 2.0 * TAIL))
            logd = logd + f.logpdf(pts[:, ci])
            col += 1
        with np.errstate(divide="ignore"):
            log_xy = np.log(self.distribution.pdf(pts[:, 0], pts[:, 1]))
        logd = logd + log_xy
        weight = np.exp(log_xy) / (q[k] / (dx * dy))                    # phi_PI / proposal
        return Draw(start, pts[:, :2].copy(), Parameters(pts[:, 2], pts[:, 3], pts[:, 4]), logd,
                    weight)

    def samples(self, draw: Draw, total: float) -> GroundSamples:
        """``draw`` as :class:`GroundSamples`, its masses divided by ``total`` (the sum of the
        unnormalized masses of all samples)."""
        if not total > 0:
            raise InputError("planner.samples", self.count, "no sample has positive joint "
                             "density; raise the number of samples")
        raw = total / self.count if self.method == "importance" else total
        return GroundSamples(draw.impact_xy, draw.parameters, draw.log_density,
                             draw.weight / total, raw, self.method)


def _qmc_points(method, dims, seed, start, m):
    """Points ``start`` to ``start + m - 1`` of the scrambled Sobol or Halton sequence."""
    eng = (qmc.Sobol(dims, scramble=True, seed=np.random.default_rng(seed))
           if method == "sobol" else
           qmc.Halton(dims, scramble=True, seed=np.random.default_rng(seed)))
    if start:
        eng.fast_forward(start)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # Sobol balance note for n != 2^m
        return eng.random(m)


def sample_design(distribution: ImpactDistribution, uncertainty: Uncertainty, n: int, *,
                  method: str = "importance", seed: int = 0) -> SampleDesign:
    """The global part of :func:`discretize`: the support box and, for ``"importance"``, the
    proposal raster (built once, then shipped with every chunk)."""
    if int(n) < 1:
        raise InputError("planner.samples", n, "must be >= 1")
    if method not in METHODS:
        raise InputError("planner.sampling", method, f"must be one of {', '.join(METHODS)}")
    n = int(n)
    x0, x1, y0, y1 = distribution.bounds()
    laws = (uncertainty.main_drag_coefficient, uncertainty.wind_magnitude_scale,
            uncertainty.wind_direction_offset_rad)
    lo = [x0, y0]
    hi = [x1, y1]
    free = [True, True]
    for d in laws:
        f = d.frozen()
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
    kw = dict(distribution=distribution, laws=laws, lo=lo, hi=hi, free=free, method=method,
              seed=int(seed))
    if method == "grid":
        shape = _grid_shape(n, free)
        return SampleDesign(count=int(np.prod(shape)), grid_shape=shape, **kw)
    if method != "importance":
        return SampleDesign(count=n, **kw)
    c = PROPOSAL_CELLS
    dx, dy = (x1 - x0) / c, (y1 - y0) / c
    X, Y = np.meshgrid(x0 + (np.arange(c) + 0.5) * dx, y0 + (np.arange(c) + 0.5) * dy,
                       indexing="ij")
    p = np.maximum(np.nan_to_num(distribution.pdf(X, Y)), 0.0).ravel()
    if not p.sum() > 0:
        raise InputError("planner.distribution", "its density", "is zero on a 256 x 256 raster "
                         "of its support; use a finer distribution or larger regions")
    q = (1.0 - PROPOSAL_FLOOR) * p / p.sum() + PROPOSAL_FLOOR / p.size      # cell masses
    cdf = np.cumsum(q)
    cdf /= cdf[-1]
    return SampleDesign(count=n, cdf=cdf, cell_mass=q, **kw)


def _grid_shape(n, free):
    """Points per free coordinate of the ``"grid"`` method."""
    npar = int(free[2:].sum())
    k = int(np.clip(round(n ** 0.2), 3, 15)) if npar else 1
    nxy = max(1, int(np.sqrt(n / k ** npar)))
    return tuple(nxy if c < 2 else k for c, f in enumerate(free) if f)
