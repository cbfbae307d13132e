"""Thesis Chapter 5, "Exclusion Regions": Cases 5-8 (Fig. 5.7-5.11, Table 5.1).

Case 5: fixed 625 m; Case 6: optimized, the exclusion left out of the plan; Case 7: optimized
with it; Case 8: optimized with it, but planned without parameter uncertainty (every sigma 0)
while the runs are still perturbed.  Cases 5, 7 and 8 are one study (the same draws); Case 6 is
a second study with the same seed, hence the same draws.  Hits are counted in the exclusion
rectangle for every case.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..distributions import Region
from ..montecarlo import downwind_unit, hits_in, wind_frame_errors
from ..outputs import write_metrics
from ..planner import carp
from ..policy import FixedAltitude
from ..simulate import Release, simulate
from ..plotting import plot_campaign
from ..scenario import parse_scenario
from ..study import run_study
from .cases import (EXCL_RECT, EXCL_TARGET, EXCLUSION_CHOICE, EXCLUSION_PENALTY, Sizes,
                    exclusion_scenario)
from .figures import save, wind_geometry_figure
from .part import Part


def _case(campaign, name, excl, downwind) -> dict:
    imp = campaign.impacts[name]
    xy = np.column_stack([imp.impact_x_m.values, imp.impact_y_m.values])
    xy = xy[np.all(np.isfinite(xy), axis=1)]
    m = campaign.metrics[name]
    along, cross = wind_frame_errors(xy.mean(axis=0) - np.asarray(EXCL_TARGET), downwind)
    return {"cep50_m": m["cep50_m"], "cep90_m": m["cep90_m"], "hits": int(hits_in(xy, excl)),
            "runs": m["runs"], "cep50_ci_m": list(m["cep50_ci_m"]),
            "mean_along_wind_error_m": float(along), "mean_crosswind_error_m": float(cross),
            "mean_time_under_main_s": m.get("mean_time_under_main_s")}


def fixed_release_centre(sz: Sizes) -> tuple[np.ndarray, float]:
    """The release point (north, east) [m] from which the nominal fixed 625 m drop lands on
    the target, and how far upwind of it the fixed drop from the mid-window CARP lands [m]."""
    sc = parse_scenario(exclusion_scenario(sz, with_exclusion=True, policies=["fixed"]),
                        "cases 5-8")
    wind = sc.wind.build(Path("."), sc.release.altitude_m)
    env = {"vehicle": sc.vehicle.build(), "atmosphere": sc.atmosphere.build()}
    target = np.asarray(EXCL_TARGET, float)

    def fixed_impact(xy):
        r = simulate(Release(*xy, sc.release.altitude_m),
                     FixedAltitude(sc.transition.altitude_m), wind, **env)
        return r.impact_xy[0]

    centre = target - fixed_impact((0.0, 0.0))
    found = carp(target, wind, sc.release.altitude_m, **env)
    return centre, float(np.hypot(*(fixed_impact(found.release_xy_m) - target)))


def run_exclusion(sz: Sizes, out: Path, say) -> Part:
    t0 = time.perf_counter()
    excl = Region.rectangle(*EXCL_RECT)
    centre, bias = fixed_release_centre(sz)

    def progress(tag):
        return lambda stage, done=None, total=None: say(f"{tag}: {stage}", done, total)

    say(f"Cases 5, 7, 8: {sz.exclusion_runs} runs x fixed, optimized, no-uncertainty, "
        "learning")
    d = exclusion_scenario(sz, with_exclusion=True,
                           policies=["fixed", "optimized", "no_uncertainty", "learning"],
                           release_centre=centre)
    # beyond the thesis: the learning policy on Case 7's plan (docs/learning.md)
    d["montecarlo"]["learning_exclusion_penalty"] = EXCLUSION_PENALTY
    a = run_study(parse_scenario(d, "cases 5-8"), progress=progress("Cases 5, 7, 8"))
    say(f"Case 6: {sz.exclusion_runs} runs, optimized without the exclusion")
    b = run_study(parse_scenario(exclusion_scenario(sz, with_exclusion=False,
                                                    policies=["optimized"],
                                                    release_centre=centre), "case 6"),
                  progress=progress("Case 6"))
    write_metrics(a, out / "cases5-8")
    write_metrics(b, out / "case6")
    down = downwind_unit(a.line_of_control)
    results = {"case5": _case(a.campaign, "fixed", excl, down),
               "case6": _case(b.campaign, "optimized", excl, down),
               "case7": _case(a.campaign, "optimized", excl, down),
               "case8": _case(a.campaign, "no_uncertainty", excl, down),
               "case7_learning": _case(a.campaign, "learning", excl, down)}
    same = bool(np.array_equal(a.campaign.impacts["fixed"].release_y_m.values,
                               b.campaign.impacts["optimized"].release_y_m.values))
    cx, cy = a.release_centre_xy_m
    figs = [("Fig. 5.7: wind magnitude vs altitude (left); exclusion region and line of "
             "control (right)",
             str(save(wind_geometry_figure(a.wind, EXCL_RECT, EXCL_TARGET, a.line_of_control,
                                           (cx - 250.0, cx + 250.0, cy - 250.0, cy + 250.0)),
                      out / "figures/fig5_7_wind_geometry.png").relative_to(out)))]
    spec = ((5, a, "fixed", "fixed z_t = 625 m"), (6, b, "optimized", "optimized, exclusion "
            "not planned"), (7, a, "optimized", "optimized with the exclusion"),
            (8, a, "no_uncertainty", "optimized, planned without parameter uncertainty"))
    for k, (case, st, pol, what) in enumerate(spec):
        path = out / f"figures/fig5_{8 + k}_case{case}.png"
        plot_campaign(st.campaign, EXCL_TARGET, path, distribution=st.distribution,
                      exclusions=[excl], line_of_control=st.line_of_control, policies=[pol],
                      title=f"Case {case}: {what} ({sz.exclusion_runs} runs)")
        figs.append((f"Fig. 5.{8 + k}: Case {case}, {what}", str(path.relative_to(out))))
    note = EXCLUSION_CHOICE.format(x0=EXCL_RECT[0], x1=EXCL_RECT[1], y0=EXCL_RECT[2],
                                   y1=EXCL_RECT[3], cx=centre[0], cy=centre[1], bias=bias)
    diag = {"fixed_bias_from_carp_m": bias, "release_centre_xy_m": list(a.release_centre_xy_m), "same_draws_case6": same,
            "downwind_unit_xy": down.tolist(),
            "z_inf_m": a.z_inf_m, "warnings": list(a.warnings) + list(b.warnings)}
    return Part("exclusion", results, figs, [note], diagnostics=diag,
                seconds=time.perf_counter() - t0)
