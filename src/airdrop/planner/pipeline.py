"""The planner as one call: distribution + uncertainty + wind -> slices (thesis Fig. 3.1)."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from ..distributions import ImpactDistribution
from ..errors import InputError, positive
from ..uncertainty import Uncertainty
from .bvp import BVPResult, solve_fast
from .joint import GroundSamples, discretize
from .slices import Slices, compute_slices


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
    """

    samples: int = 200_000
    sampling: str = "importance"
    z_min_m: float = 240.0
    z_max_m: float = 1000.0
    resolution_m: float = 4.0
    bins: tuple = (60, 60)
    estimator: str = "mass"
    step_m: float = 4.0
    tol_m: float = 1e-3
    smooth_bins: float = 0.0
    seed: int = 0
    max_iterations: int = 20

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


@dataclass
class PlanResult:
    """What :func:`plan` returns: the slices and everything that made them."""

    slices: Slices
    samples: GroundSamples
    bvp: BVPResult
    seconds: dict
    warnings: list = field(default_factory=list)


def plan(distribution: ImpactDistribution, wind, *, uncertainty: Uncertainty | None = None,
         vehicle=None, atmosphere=None, settings: PlannerSettings | None = None,
         progress=None) -> PlanResult:
    """Run the offline planner.

    ``progress``, if given, is called with a short stage name before each stage.
    """
    settings = settings or PlannerSettings()
    uncertainty = uncertainty or Uncertainty()
    say = progress or (lambda stage: None)
    t = {}
    t0 = time.perf_counter()
    say("discretizing the ground joint PDF")
    samples = discretize(distribution, uncertainty, settings.samples, method=settings.sampling,
                         seed=settings.seed)
    t["discretize"] = time.perf_counter() - t0
    say("solving the boundary-value problems")
    t1 = time.perf_counter()
    bvp = solve_fast(samples.impact_xy, samples.parameters, wind, settings.z_max_m, vehicle,
                     step_m=settings.step_m, atmosphere=atmosphere, tol_m=settings.tol_m,
                     max_iterations=settings.max_iterations)
    t["bvp"] = time.perf_counter() - t1
    warnings = []
    if bvp.left_wind.any():
        i = int(bvp.left_wind.nonzero()[0][0])
        raise InputError(f"wind (sample {i}, target {samples.impact_xy[i].round(1).tolist()} m)",
                         f"{int(bvp.left_wind.sum())} of {len(samples)} samples",
                         "their trajectories leave the wind data; enlarge the wind grid or set "
                         "wind.out_of_bounds = 'clamp'")
    bad = ~bvp.converged
    if bad.any():
        lost = float(samples.mass[bad].sum())
        warnings.append(f"{int(bad.sum())} of {len(samples)} BVPs did not converge "
                        f"(probability {lost:.2e}); they are left out of the slices")
    say("back-propagating and binning the slices")
    t2 = time.perf_counter()
    slices = compute_slices(samples, bvp, wind, settings.z_max_m, settings.z_min_m,
                            vehicle=vehicle, atmosphere=atmosphere,
                            resolution_m=settings.resolution_m, bins=settings.bins,
                            estimator=settings.estimator, step_m=settings.step_m,
                            smooth_bins=settings.smooth_bins)
    t["slices"] = time.perf_counter() - t2
    t["total"] = time.perf_counter() - t0
    slices.attrs.update({"purpose": distribution.purpose, "seed": settings.seed,
                         "not_converged": int(bad.sum())})
    return PlanResult(slices, samples, bvp, t, warnings)
