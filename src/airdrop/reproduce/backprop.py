"""Thesis Chapter 5, "PDF Back-Propagation Examples": Cases 1 and 2 (Fig. 5.1, 5.2).

Static wind w_y = 2 m/s with a w_x = 5 m/s jet between y = 700 and 800 m; desired Gaussian at
(1000, 700) m, variances 1e5 m2; back-propagated to 700 m; drop points drawn from phi_xy^700
with fresh parameter draws and flown to the ground under the main canopy.  Thesis: N = 500,000
and 100,000 validation drops.  The approach is that of tests/acceptance/test_backprop_cases.py.
"""

from __future__ import annotations

import time

import numpy as np

from ..descent import descend_main
from ..distributions import Gaussian, ImpactDistribution, Region
from ..planner import PlannerSettings, plan
from ..uncertainty import Uncertainty
from ..wind import GridWind
from .cases import BACKPROP_CHOICE, BP_ALTITUDE_M, BP_EXCL_RECT, BP_TARGET, Sizes
from .figures import backprop_figure, save
from .part import Part

COV = ((1e5, 0.0), (0.0, 1e5))


def jet_wind() -> GridWind:
    """w_y = 2 m/s everywhere; w_x = 5 m/s for y in [700, 800] m (Case 1 and 2)."""
    y = np.array([-6000.0, 699.999, 700.0, 800.0, 800.001, 8000.0])
    wx = np.array([0.0, 0.0, 5.0, 5.0, 0.0, 0.0])
    north = np.broadcast_to(wx[None, :, None], (2, 6, 2))
    return GridWind([-6000.0, 8000.0], y, [0.0, 2000.0], north, np.full((2, 6, 2), 2.0))


def _desired_mean(distribution, half_width_m=2000.0, step_m=5.0) -> np.ndarray:
    """Mean of the desired distribution [m] (Case 2: the Gaussian less the exclusion zone), by
    the midpoint rule on a 5 m grid over +-2 km (6.3 sigma) about the Gaussian's mean."""
    c = np.arange(-half_width_m, half_width_m, step_m) + 0.5 * step_m
    x, y = np.meshgrid(BP_TARGET[0] + c, BP_TARGET[1] + c, indexing="ij")
    p = distribution.pdf(x, y)
    return np.array([(p * x).sum(), (p * y).sum()]) / p.sum()


def _validate(distribution, sz: Sizes, seed: int):
    wind = jet_wind()
    # 2 m steps: the jet's 1 mm edges are discontinuities, and a 4 m RK4 step across one lands
    # up to ~1.5 m off, past the planner's 1 m re-fly check for ~0.8 % of the starts (which
    # of them the check's 64 samples hit is luck; tests/acceptance/test_backprop_cases.py)
    settings = PlannerSettings(samples=sz.backprop_samples, z_max_m=BP_ALTITUDE_M,
                               z_min_m=BP_ALTITUDE_M - 100.0, bins=(60, 60), seed=seed,
                               step_m=2.0)
    r = plan(distribution, wind, settings=settings)
    rng = np.random.default_rng(seed + 100)
    n = sz.backprop_validation
    start = r.slices.sample_positions(BP_ALTITUDE_M, n, rng)
    params = Uncertainty().sample(n, seed + 200)
    d = descend_main(start[:, 0], start[:, 1], BP_ALTITUDE_M, wind, parameters=params)
    return r, start, d.impact_xy


def run_backprop(sz: Sizes, out, say) -> Part:
    """Cases 1 and 2; figures into ``out/figures``."""
    t0 = time.perf_counter()
    excl = Region.rectangle(*BP_EXCL_RECT)
    plain = ImpactDistribution([Gaussian(BP_TARGET, COV)])
    results, figures, diag = {}, [], {}
    for case, dist in ((1, plain), (2, ImpactDistribution([Gaussian(BP_TARGET, COV)],
                                                          exclusions=[excl]))):
        say(f"back-propagation Case {case}: planning N = {sz.backprop_samples:,} and flying "
            f"{sz.backprop_validation:,} drops")
        r, start, imp = _validate(dist, sz, seed=case)
        ok = np.all(np.isfinite(imp), axis=1)
        imp = imp[ok]
        mean = imp.mean(axis=0)
        want = _desired_mean(dist)
        err = float(np.hypot(*(mean - want)))
        cov = np.cov(imp.T)
        # the impacts' mean against the desired distribution's (Case 2: the exclusion moves it)
        res = {"mean_error_m": err, "runs": int(ok.sum())}
        if case == 1:
            # the largest error of the three covariance entries, relative to the desired 1e5 m2
            res["cov_rel_error"] = float(max(abs(cov[0, 0] - 1e5), abs(cov[1, 1] - 1e5),
                                             abs(cov[0, 1])) / 1e5)
        else:
            res["exclusion_fraction"] = float(excl.contains(imp[:, 0], imp[:, 1]).mean())
            res["exclusion_fraction_without_exclusion"] = float(plain.fraction_in(excl))
        results[f"case{case}"] = res
        diag[f"case{case}"] = {"impact_mean_m": mean.tolist(), "desired_mean_m": want.tolist(),
                               "impact_covariance_m2": cov.tolist(),
                               "planner_seconds": r.seconds.get("total"),
                               "not_converged": int(r.slices.attrs.get("not_converged", 0))}
        path = f"figures/fig5_{case}_backprop_case{case}.png"
        save(backprop_figure(r.samples.impact_xy, r.samples.mass, r.slices, BP_ALTITUDE_M,
                             start, imp, exclusion=BP_EXCL_RECT if case == 2 else None,
                             title=f"Case {case}: N = {sz.backprop_samples:,}, "
                                   f"{sz.backprop_validation:,} validation drops"),
             out / path)
        figures.append((f"Fig. 5.{case}: Case {case}", path))
    return Part("backprop", results, figures, [BACKPROP_CHOICE], diagnostics=diag,
                seconds=time.perf_counter() - t0)
