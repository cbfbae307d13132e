"""The planner as one call: distribution + uncertainty + wind -> slices (thesis Fig. 3.1).

The N samples are cut into fixed chunks of ``PlannerSettings.chunk_samples`` (the cut depends on
N and the chunk size only, never on where or how many workers run them).  Two passes of pure
tasks, each mapping a chunk to its result:

1. draw the chunk's samples (:meth:`~airdrop.planner.joint.SampleDesign.draw`: the numbers
   depend on the seed and the sample indices only), solve their BVPs at the slices' altitude
   step, taking the chunk's bounding box of every slice from the converging shots (no descent
   of its own), and its largest ``log phi`` per level;
2. with the bins laid over the combined boxes (min/max: exact in any order) and the masses
   normalized by the sum of the chunks' masses (added in chunk order), descend again and bin the
   chunk's probability into the slices.

With the drift guess and its Jacobian (:func:`~airdrop.planner.bvp.solve_fast`) a sample takes
about two shots and the binning descent: ``PlanResult.descents_per_sample`` counts them.

The histograms of the chunks are added in chunk order.  Every floating-point operation is thus
fixed by the seed, N and the chunk size: serial, multi-threaded and distributed runs give the
same slices bit for bit.  ``executor`` (see :func:`plan`) decides where the tasks run; by default
they run here, one after the other, each on all numba threads.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..defaults import Z_T_MAX_M, Z_T_MIN_M
from ..distributions import ImpactDistribution
from ..errors import InputError, positive
from ..executors import SerialExecutor
from ..uncertainty import Parameters, Uncertainty
from ..descent import descend_main
from .bvp import BVPResult, solve_fast
from .joint import Draw as _Draw
from .joint import GroundSamples, SampleDesign, sample_design
from .slices import (SliceLevels, Slices, bin_edges, chunk_histograms, chunk_phi_reference,
                     finish_slices, slice_levels)

#: Converged BVP starts re-flown by :func:`verify_starts` at a finer altitude step, and the
#: refinement factor and the largest miss accepted there [m]: the slices are binned on tens of
#: metres, and the RK4 error at the default 4 m step is millimetres, so a metre means the
#: solver's own integration is wrong (an unstable step, a broken miss).
VERIFY_SAMPLES = 64
VERIFY_REFINE = 8
VERIFY_MISS_M = 1.0

#: Samples per chunk (task) by default: large enough that a task's fixed costs (Python set-up of
#: the batched BVP, shipping its histograms back) are small against its descents.
CHUNK_SAMPLES = 65_536


@dataclass(frozen=True)
class PlannerSettings:
    """How the planner discretizes and propagates (thesis defaults where it gives them).

    Parameters
    ----------
    samples : int
        N, points of the ground joint PDF.
    sampling : {"importance", "sobol", "halton", "random", "grid"}
        ``"importance"`` draws from the joint PDF (equal masses; see :mod:`.joint`).
    z_min_m, z_max_m : float
        z_t,min and z_t,max (Appendix B: 240 m and 1,000 m).
    resolution_m : float
        Delta r between slices (thesis: 4 m).
    bins : (int, int)
        p x q bins (thesis: 60 x 60; 120 x 120 for roads).
    estimator : {"mass", "thesis"}
    step_m : float
        Largest RK4 altitude step [m].
    tol_m : float
        BVP convergence tolerance at the ground [m].
    smooth_bins : float
        Gaussian smoothing of each slice [bins]; 0 for none.
    seed : int
    max_iterations : int
        BVP shots per sample before it counts as not converged.
    chunk_samples : int
        Samples per chunk (see the module docstring); the slices depend on it in the last bits
        (the order of the additions), never on the number of workers.
    """

    samples: int = 200_000
    sampling: str = "importance"
    z_min_m: float = Z_T_MIN_M
    z_max_m: float = Z_T_MAX_M
    resolution_m: float = 4.0
    bins: tuple = (60, 60)
    estimator: str = "mass"
    step_m: float = 4.0
    tol_m: float = 1e-3
    smooth_bins: float = 0.0
    seed: int = 0
    max_iterations: int = 20
    chunk_samples: int = CHUNK_SAMPLES

    def __post_init__(self):
        if int(self.samples) < 1:
            raise InputError("planner.samples", self.samples, "must be >= 1")
        positive("planner.z_max_m", self.z_max_m)
        if not 0 <= self.z_min_m < self.z_max_m:
            raise InputError("planner.z_min_m", self.z_min_m,
                             f"must be >= 0 and < planner.z_max_m ({self.z_max_m:g})")
        positive("planner.resolution_m", self.resolution_m)
        positive("planner.step_m", self.step_m)
        if int(self.max_iterations) < 1:
            raise InputError("planner.max_iterations", self.max_iterations, "must be >= 1")
        if int(self.chunk_samples) < 1:
            raise InputError("planner.chunk_samples", self.chunk_samples, "must be >= 1")


@dataclass
class PlanResult:
    """What :func:`plan` returns: the slices and everything that made them."""

    slices: Slices
    samples: GroundSamples
    bvp: BVPResult
    seconds: dict
    warnings: list = field(default_factory=list)
    #: Main-canopy descents integrated for the samples: BVP shots and Jacobians and the binning
    #: pass (the :data:`VERIFY_SAMPLES` re-flights of :func:`verify_starts`, a fixed check at a
    #: finer step, are not counted).
    descents: int = 0

    @property
    def descents_per_sample(self) -> float:
        """Main-canopy descents per sample (:attr:`descents` / N)."""
        return self.descents / max(len(self.samples), 1)


@dataclass(frozen=True)
class _Job:
    """What every task of a planner run needs (shipped once to each worker)."""

    design: SampleDesign
    levels: SliceLevels
    wind: object
    vehicle: object
    atmosphere: object
    settings: PlannerSettings


@dataclass
class _Solved:
    """A chunk after pass 1 (see the module docstring)."""

    start: int
    impact_xy: np.ndarray
    parameters: Parameters
    log_density: np.ndarray
    weight: np.ndarray
    bvp: BVPResult
    bounds: np.ndarray | None
    phi_ref: np.ndarray
    seconds: dict


def _solve_chunk(job: _Job, span) -> _Solved:
    """Pass 1 on samples ``span = (start, stop)``: draw, solve the BVPs, bound the slices."""
    s = job.settings
    t0 = time.perf_counter()
    d = job.design.draw(*span)
    t1 = time.perf_counter()
    # at the slices' step, so that the binning pass re-flies the converged shots exactly and
    # their bounding boxes come from those shots
    lv = job.levels
    bvp = solve_fast(d.impact_xy, d.parameters, job.wind, s.z_max_m, job.vehicle,
                     step_m=lv.step_m, atmosphere=job.atmosphere, tol_m=s.tol_m,
                     max_iterations=s.max_iterations,
                     bounds_levels=(lv.sub, lv.n_slices, d.weight))
    t2 = time.perf_counter()
    logphi_top = np.where(bvp.converged, d.log_density - bvp.liouville_integral, -np.inf)
    bounds = bvp.slice_bounds
    phi_ref = chunk_phi_reference(job.levels, logphi_top, bvp.liouville_integral)
    seconds = {"discretize": t1 - t0, "bvp": t2 - t1, "slices": time.perf_counter() - t2}
    return _Solved(d.start, d.impact_xy, d.parameters, d.log_density, d.weight, bvp, bounds,
                   phi_ref, seconds)


@dataclass(frozen=True)
class _BinJob:
    """What every task of pass 2 needs: the common bins, the reference log-densities and the
    sum of all unnormalized masses."""

    levels: SliceLevels
    edges: tuple
    phi_ref: np.ndarray
    total_weight: float
    wind: object
    vehicle: object
    atmosphere: object


def _chunk_mass(c: _Solved, total_weight: float) -> np.ndarray:
    """A chunk's normalized masses, zero where its BVP did not converge."""
    return np.where(c.bvp.converged, c.weight / total_weight, 0.0)


def _bin_chunk(job: _BinJob, c: _Solved) -> tuple:
    """Pass 2 on one chunk (its pass-1 result, kept where it was computed): its histograms."""
    logphi_top = np.where(c.bvp.converged, c.log_density - c.bvp.liouville_integral, -np.inf)
    mass = _chunk_mass(c, job.total_weight)
    return (chunk_histograms(job.levels, c.bvp.start_xy, c.parameters, mass, logphi_top,
                             job.phi_ref, job.edges, job.wind, vehicle=job.vehicle,
                             atmosphere=job.atmosphere), float(mass.sum()))


def chunk_spans(n: int, size: int) -> list[tuple[int, int]]:
    """``(start, stop)`` of the fixed chunks of ``n`` samples, ``size`` each (the last may be
    shorter)."""
    return [(a, min(a + int(size), int(n))) for a in range(0, int(n), int(size))]


def _join_bvp(parts: list[BVPResult]) -> BVPResult:
    cat = lambda name: np.concatenate([getattr(b, name) for b in parts])  # noqa: E731
    return BVPResult(cat("start_xy"), cat("converged"), cat("iterations"), cat("miss_m"),
                     cat("liouville_integral"), cat("left_wind"),
                     int(sum(b.evaluations for b in parts)), float(sum(b.seconds for b in parts)),
                     parts[0].solver)


def verify_starts(bvp: BVPResult, targets_xy, parameters: Parameters, wind, top_altitude_m,
                  *, vehicle=None, atmosphere=None, step_m: float = 4.0,
                  samples: int = VERIFY_SAMPLES, refine: int = VERIFY_REFINE) -> np.ndarray:
    """Re-fly a sample of the converged starts at ``step_m / refine`` and return their full
    (north and east) ground miss [m] from the targets.

    The sample is every k-th converged start (fixed by N, no random draw), so a run and its
    repetition check the same samples.  The finer integration is independent of the solver's
    own step: an explicit RK4 that is unstable or inaccurate at ``step_m`` shows here.
    """
    idx = np.flatnonzero(bvp.converged)
    if idx.size == 0:
        return np.zeros(0)
    idx = idx[np.unique(np.linspace(0, idx.size - 1, min(int(samples), idx.size)).astype(int))]
    d = descend_main(bvp.start_xy[idx, 0], bvp.start_xy[idx, 1], top_altitude_m, wind,
                     vehicle, parameters.take(idx), step_m=step_m / refine,
                     atmosphere=atmosphere, on_outside="flag")
    miss = np.hypot(*(d.impact_xy - np.asarray(targets_xy, float)[idx]).T)
    return np.where(np.isfinite(miss), miss, np.inf)


def plan(distribution: ImpactDistribution, wind, *, uncertainty: Uncertainty | None = None,
         vehicle=None, atmosphere=None, settings: PlannerSettings | None = None,
         progress=None, executor=None) -> PlanResult:
    """Run the offline planner (see the module docstring for how the work is cut).

    Parameters
    ----------
    distribution : ImpactDistribution
        The desired impact distribution.
    wind, uncertainty, vehicle, atmosphere
        The models the samples descend through.
    settings : PlannerSettings
    progress : callable, optional
        Called with a short stage name before each stage.
    executor : object, optional
        Where the chunks' tasks run: any executor of :mod:`airdrop.executors` (``map(fn,
        items, shared, keep=...)``; e.g. :class:`airdrop.cluster.DaskExecutor`).  By default
        they run in this process (:class:`~airdrop.executors.SerialExecutor`).  The slices do
        not depend on it.  Pass 2 runs on the pass-1 results where they are (``keep=True``).

    ``seconds`` holds the wall time of the run (``total``) and, per stage, the time summed over
    the chunks' tasks (``discretize``, ``bvp``, ``slices``): equal to the wall time when the
    chunks run here.
    """
    settings = settings or PlannerSettings()
    uncertainty = uncertainty or Uncertainty()
    say = progress or (lambda stage: None)
    run = (executor or SerialExecutor()).map
    t0 = time.perf_counter()
    say("discretizing the ground joint PDF")
    levels = slice_levels(settings.z_max_m, settings.z_min_m, resolution_m=settings.resolution_m,
                          bins=settings.bins, estimator=settings.estimator,
                          step_m=settings.step_m)
    design = sample_design(distribution, uncertainty, settings.samples,
                           method=settings.sampling, seed=settings.seed)
    spans = chunk_spans(design.count, settings.chunk_samples)
    t = {"discretize": time.perf_counter() - t0, "bvp": 0.0, "slices": 0.0}
    job = _Job(design, levels, wind, vehicle, atmosphere, settings)
    solved, handles = _solve_chunks(run, spans, job, say, settings.step_m, t)
    bvp = _join_bvp([c.bvp for c in solved])
    n = design.count
    _refuse_left_wind(bvp, solved, n)
    samples, total = _joined_samples(design, solved)
    warnings = []
    bad = ~bvp.converged
    if bad.any():
        lost = float(samples.mass[bad].sum())
        warnings.append(f"{int(bad.sum())} of {n} BVPs did not converge "
                        f"(probability {lost:.2e}); they are left out of the slices")
    if not bvp.converged.any() or not np.isfinite(np.stack([c.phi_ref for c in solved])).any():
        raise InputError("planner", "no converged sample", "every BVP failed; nothing to bin")
    check_miss = _verified_miss(bvp, samples, wind, settings, vehicle, atmosphere,
                                levels.step_m)
    say("back-propagating and binning the slices")
    t2 = time.perf_counter()
    bounds = np.stack([c.bounds for c in solved])
    bounds = np.stack([bounds[:, :, 0].min(axis=0), bounds[:, :, 1].max(axis=0),
                       bounds[:, :, 2].min(axis=0), bounds[:, :, 3].max(axis=0)], axis=1)
    edges = bin_edges(levels, bounds)
    phi_ref = np.max(np.stack([c.phi_ref for c in solved]), axis=0)
    del solved
    bin_job = _BinJob(levels, edges, phi_ref, total, wind, vehicle, atmosphere)
    hist, total_mass = _bin_chunks(run, handles, bin_job, say, len(spans), levels)
    del handles
    slices = finish_slices(levels, edges, hist, total_mass, smooth_bins=settings.smooth_bins,
                           attrs={"samples": n, "converged": int(bvp.converged.sum()),
                                  "sampling": design.method})
    t["slices"] += time.perf_counter() - t2
    t["total"] = time.perf_counter() - t0
    slices.attrs.update({"purpose": distribution.purpose, "seed": settings.seed,
                         "not_converged": int(bad.sum()),
                         "bvp_check_miss_m": check_miss,
                         "chunk_samples": int(settings.chunk_samples)})
    descents = bvp.evaluations + n           # the BVPs' descents and the binning pass
    slices.attrs["descents_per_sample"] = descents / n
    return PlanResult(slices, samples, bvp, t, warnings, descents)


def _solve_chunks(run, spans, job, say, step_m, t):
    """Pass 1: the chunks' BVPs and slice bounds (in chunk order) and the handles of their
    results where they ran; adds each chunk's stage times to ``t``.  The descent's RK4
    stability limit is named ``planner.step_m`` (as set there, ``step_m``)."""
    solved, handles = [], []
    try:
        for i, (part, handle) in enumerate(run(_solve_chunk, spans, job, keep=True)):
            say(f"solving the boundary-value problems (chunk {i + 1} of {len(spans)})")
            solved.append(part)
            handles.append(handle)
            for k in ("discretize", "bvp", "slices"):
                t[k] += part.seconds[k]
    except InputError as exc:
        if exc.field != "step_m":   # the descent's RK4 stability limit, named as set here
            raise
        raise InputError("planner.step_m", step_m, exc.allowed) from None
    return solved, handles


def _refuse_left_wind(bvp, solved, n):
    """:class:`InputError` naming the first of the ``n`` samples whose trajectory left the
    wind data, if any did."""
    if bvp.left_wind.any():
        i = int(bvp.left_wind.nonzero()[0][0])
        target = np.concatenate([c.impact_xy for c in solved])[i]
        raise InputError(f"wind (sample {i}, target {target.round(1).tolist()} m)",
                         f"{int(bvp.left_wind.sum())} of {n} samples",
                         "their trajectories leave the wind data; enlarge the wind grid or set "
                         "wind.out_of_bounds = 'clamp'")


def _joined_samples(design, solved):
    """The design's samples joined over the chunks (in chunk order) and their total weight
    (summed in chunk order: the same sum wherever the chunks ran)."""
    total = 0.0
    for c in solved:                     # in chunk order: the same sum wherever chunks ran
        total += float(c.weight.sum())
    cat = lambda name: np.concatenate([getattr(c, name) for c in solved])  # noqa: E731
    samples = design.samples(_Draw(0, cat("impact_xy"),
                                   Parameters(*(np.concatenate(
                                       [getattr(c.parameters, k) for c in solved])
                                       for k in Parameters.names())),
                                   cat("log_density"), cat("weight")), total)
    return samples, total


def _verified_miss(bvp, samples, wind, settings, vehicle, atmosphere, step_m):
    """The largest miss [m] of the BVP starts re-flown at a finer step
    (:func:`verify_starts`); :class:`InputError` on ``planner.step_m`` over
    :data:`VERIFY_MISS_M`."""
    check = verify_starts(bvp, samples.impact_xy, samples.parameters, wind, settings.z_max_m,
                          vehicle=vehicle, atmosphere=atmosphere, step_m=step_m)
    check_miss = float(check.max()) if check.size else 0.0
    if check_miss > VERIFY_MISS_M:
        raise InputError("planner.step_m", settings.step_m,
                         f"the BVP starts miss their targets by up to {check_miss:.3g} m when "
                         f"re-flown at a {VERIFY_REFINE}x finer step (allowed "
                         f"{VERIFY_MISS_M:g} m): use a smaller step")
    return check_miss


def _bin_chunks(run, handles, bin_job, say, chunks, levels):
    """Pass 2: the slices' histograms summed over the chunks (in chunk order, whatever order
    the tasks finished in) and the total converged mass; :class:`RuntimeError` where mass fell
    outside the bins of a level (lose nothing)."""
    hist, total_mass = None, 0.0
    for i, (h, m) in enumerate(run(_bin_chunk, handles, bin_job)):
        say(f"back-propagating and binning the slices (chunk {i + 1} of {chunks})")
        # added in chunk order, whatever order the tasks finished in
        hist = h if hist is None else tuple(None if x is None else x + y
                                            for x, y in zip(hist, h))
        total_mass += m
    # lose nothing: every converged sample's mass lies in the bins of every level
    lost = total_mass - hist[0].sum(axis=(1, 2))
    if np.max(np.abs(lost)) > 1e-9 * max(total_mass, 1e-300):
        k = int(np.argmax(np.abs(lost)))
        raise RuntimeError(f"planner: probability {lost[k]:.3g} of {total_mass:.3g} fell outside "
                           f"the bins of the slice at {levels.altitudes_m[k]:g} m (a bounding "
                           "box that misses a converged trajectory)")
    return hist, total_mass
