"""Closed-loop Monte Carlo campaigns: policies compared on identical random draws.

Every random draw of a campaign derives from one seed: ``SeedSequence(seed).spawn(2)`` gives the
release points (uniform over a box about the release centre, thesis: 500 m x 500 m) and the
uncertain parameters (Appendix B laws; parameters left out of ``perturb`` stay nominal).  Every
policy flies the same releases with the same parameters, and the batched simulator gives the
same numbers however many threads run it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError, positive
from ..simulate import Release, simulate
from ..uncertainty import Parameters, Uncertainty, normal
from ..vehicle import Vehicle
from .metrics import impact_metrics

PARAMETERS = ("main_drag_coefficient", "wind_magnitude_scale", "wind_direction_offset_rad")


@dataclass(frozen=True)
class CampaignSpec:
    """What a campaign draws.

    Parameters
    ----------
    runs : int
    seed : int
    release_xy_m : (float, float)
        Centre of the release box, north and east [m].
    release_half_width_m : (float, float)
        Half-widths of the uniform release box [m]; (0, 0) releases every run at the centre.
    release_altitude_m : float
    perturb : tuple of str
        Which of ``PARAMETERS`` are drawn; the others stay nominal (Fig. 5.5 perturbs C_d and
        the wind magnitude only).
    """

    runs: int = 500
    seed: int = 0
    release_xy_m: tuple = (0.0, 0.0)
    release_half_width_m: tuple = (250.0, 250.0)
    release_altitude_m: float = 4000.0
    perturb: tuple = PARAMETERS

    def __post_init__(self):
        if int(self.runs) < 1:
            raise InputError("montecarlo.runs", self.runs, "must be >= 1")
        positive("montecarlo.release_altitude_m", self.release_altitude_m)
        bad = [p for p in self.perturb if p not in PARAMETERS]
        if bad:
            raise InputError("montecarlo.perturb", bad, f"must be among {', '.join(PARAMETERS)}")
        if any(w < 0 for w in self.release_half_width_m):
            raise InputError("montecarlo.release_half_width_m", self.release_half_width_m,
                             "must be >= 0")

    def draw(self, uncertainty: Uncertainty) -> tuple[Release, Parameters]:
        """The campaign's release points and parameters (the same for every policy)."""
        ss_release, ss_params = np.random.SeedSequence(self.seed).spawn(2)
        rng = np.random.default_rng(ss_release)
        n = int(self.runs)
        x = self.release_xy_m[0] + rng.uniform(-1, 1, n) * self.release_half_width_m[0]
        y = self.release_xy_m[1] + rng.uniform(-1, 1, n) * self.release_half_width_m[1]
        fixed = {}
        for name in PARAMETERS:
            if name not in self.perturb:
                fixed[name] = normal(float(getattr(uncertainty, name).frozen().mean()), 0.0)
        laws = Uncertainty(**{name: fixed.get(name, getattr(uncertainty, name))
                              for name in PARAMETERS})
        return Release(x, y, self.release_altitude_m), laws.sample(n, ss_params)


@dataclass
class CampaignResult:
    """Per policy: the impacts Dataset of :func:`airdrop.simulate` and the metrics dict."""

    impacts: dict
    metrics: dict
    release: Release
    parameters: Parameters
    warnings: dict = field(default_factory=dict)


def run_campaign(policies: dict, wind, spec: CampaignSpec | None = None, *, target_xy,
                 vehicle: Vehicle | None = None, uncertainty: Uncertainty | None = None,
                 atmosphere=None, exclusions=(), regions=None, roads=None,
                 ci: bool = True) -> CampaignResult:
    """Fly every policy of ``policies`` (name -> TransitionPolicy) on the same draws.

    Policies with memory (``reset()``) are reset first.  Metrics per policy: see
    :func:`airdrop.montecarlo.impact_metrics` (target-centred CEPs about ``target_xy``).
    """
    spec = spec or CampaignSpec()
    vehicle = vehicle or Vehicle()
    uncertainty = uncertainty or Uncertainty.appendix_b(vehicle.main.drag_coefficient)
    release, params = spec.draw(uncertainty)
    impacts, metrics, warns = {}, {}, {}
    for name, policy in policies.items():
        if hasattr(policy, "reset"):
            policy.reset()
        r = simulate(release, policy, wind, vehicle, params, atmosphere=atmosphere)
        impacts[name] = r.impacts
        warns[name] = list(r.warnings) + list(getattr(policy, "warnings", []))
        xy = np.column_stack([r.impacts.impact_x_m.values, r.impacts.impact_y_m.values])
        m = impact_metrics(xy, target_xy, exclusions=exclusions, regions=regions, roads=roads,
                           ci=ci, seed=spec.seed)
        m["mean_time_under_main_s"] = float(np.nanmean(r.impacts.impact_time_s.values
                                                       - r.impacts.transition_time_s.values))
        metrics[name] = m
    return CampaignResult(impacts, metrics, release, params, warns)
