"""Thesis Chapter 5, "Probabilistic z_t* Calculation": Cases 9 and 10 (Fig. 5.12, 5.13).

Two uniform zones, U1 twice as dense as U2, as a desired statistical distribution: z_t* is
sampled from phi_d(z) (Eq. 36).  Every run is released from (0, 1016) m; the thesis's fixed
773 m comparison flies the same draws.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from ..planner import line_of_control
from ..outputs import write_metrics
from ..plotting import plot_campaign
from ..policy import FixedAltitude
from ..scenario import parse_scenario
from ..simulate import Release, simulate
from ..study import run_study
from ..wind import ConstantWind
from .cases import (MULTIZONE_CHOICE, MZ9_MARGIN_M, MZ10_GAP_M, MZ10_MARGIN_M, MZ_FIXED_M,
                    MZ_HALF_WIDTH_M, MZ_RELEASE, Sizes, multizone_geometry, multizone_scenario)
from .part import Part


def boundary_y_m() -> float:
    """y_b: the nominal impact of the fixed 773 m drop from the thesis's release point [m]."""
    r = simulate(Release(*MZ_RELEASE, 4000.0), FixedAltitude(MZ_FIXED_M),
                 ConstantWind([0.0, 7.0, 0.0]))
    return float(r.impact_xy[0, 1])


def reachable_span_y_m() -> tuple[float, float]:
    """The y extent of the nominal line of control from the thesis's release point [m]."""
    loc = line_of_control(MZ_RELEASE, 4000.0, ConstantWind([0.0, 7.0, 0.0]))
    y = loc.impact_xy_m[:, 1]
    return float(y.min()), float(y.max())


def run_multizone(sz: Sizes, out: Path, say) -> Part:
    t0 = time.perf_counter()
    yb = boundary_y_m()
    span = reachable_span_y_m()
    results, figs, diag = {}, [], {}
    for case in (9, 10):
        runs = sz.case9_runs if case == 9 else sz.case10_runs
        say(f"Case {case}: {runs} runs x fixed {MZ_FIXED_M:g} m, optimized (Eq. 36), learning")
        st = run_study(parse_scenario(multizone_scenario(sz, case, span, yb), f"case {case}"),
                       progress=lambda stage, done=None, total=None, c=case:
                       say(f"Case {c}: {stage}", done, total))
        write_metrics(st, out / f"case{case}")
        m = st.campaign.metrics
        o, f, lr = m["optimized"], m["fixed"], m["learning"]
        results[f"case{case}"] = {"u1": o["fraction_U1"], "u2": o["fraction_U2"],
                                  "outside": o["fraction_outside"], "runs": o["runs"],
                                  "fixed_u1": f["fraction_U1"], "fixed_u2": f["fraction_U2"],
                                  "fixed_outside": f["fraction_outside"],
                                  # beyond the thesis: Eq. 36 on the learning policy's
                                  # posterior (docs/learning.md)
                                  "learning_u1": lr["fraction_U1"],
                                  "learning_u2": lr["fraction_U2"],
                                  "learning_outside": lr["fraction_outside"]}
        if case == 9:
            # the same plan and sampler with every drop nominal (no parameter drawn): how much
            # of the split's shortfall is the flight's own scatter after deployment
            d = multizone_scenario(sz, case, span, yb)
            d["montecarlo"].update(policies=["optimized"], perturb=[],
                                   runs=sz.case9_nominal_runs)
            say(f"Case 9: {sz.case9_nominal_runs} nominal drops (no parameter drawn)")
            with tempfile.TemporaryDirectory() as tmp:     # the plan just made, not a new one
                st.slices["optimized"].save(Path(tmp) / "slices.nc")
                d["onboard"] = {**d.get("onboard", {}), "slices": str(Path(tmp) / "slices.nc")}
                nom = run_study(parse_scenario(d, "case 9, nominal drops")).campaign.metrics
            results["case9"].update(u1_nominal_drops=nom["optimized"]["fraction_U1"],
                                    u2_nominal_drops=nom["optimized"]["fraction_U2"],
                                    runs_nominal_drops=nom["optimized"]["runs"])
        # where the impacts outside both zones went: across the wind (beyond the zones'
        # x extent, which no z_t can change) or along it (past the ends or into the gap)
        imp = st.campaign.impacts["optimized"]
        x, y = imp.impact_x_m.values, imp.impact_y_m.values
        ok = np.isfinite(x) & np.isfinite(y)
        x, y = x[ok], y[ok]
        inside = np.zeros(x.size, bool)
        for r in st.regions.values():
            inside |= r.contains(x, y)
        w = MZ_HALF_WIDTH_M
        results[f"case{case}"]["outside_crosswind"] = float((~inside & (np.abs(x) > w)).mean())
        results[f"case{case}"]["outside_along_wind"] = float((~inside & (np.abs(x) <= w)).mean())
        loc = st.line_of_control
        diag[f"case{case}"] = {"line_of_control_y_m": [float(loc.impact_xy_m[:, 1].min()),
                                                       float(loc.impact_xy_m[:, 1].max())],
                               "regions": {k: list(r.bounds()) for k, r in st.regions.items()}}
        path = out / f"figures/fig5_{12 + case - 9}_case{case}.png"
        plot_campaign(st.campaign, st.target_xy_m, path, distribution=st.distribution,
                      regions=st.regions, line_of_control=loc, policies=["fixed", "optimized"],
                      title=f"Case {case}: U1 (level 2) and U2 (level 1), {runs} runs")
        figs.append((f"Fig. 5.{12 + case - 9}: Case {case}, fixed {MZ_FIXED_M:g} m (left) and "
                     "optimized with Eq. 36 (right)", str(path.relative_to(out))))
        path = out / f"figures/case{case}_learning.png"
        plot_campaign(st.campaign, st.target_xy_m, path, distribution=st.distribution,
                      regions=st.regions, line_of_control=loc, policies=["learning"],
                      title=f"Case {case}: learning policy, Eq. 36 on its posterior ({runs} runs)")
        figs.append((f"Beyond the thesis: Case {case} under the learning policy "
                     "(docs/learning.md)", str(path.relative_to(out))))
    g10 = multizone_geometry(10, span)
    note = MULTIZONE_CHOICE.format(zmin=240, zmax=1000, lo=span[0], hi=span[1],
                                   w=MZ_HALF_WIDTH_M, b9=0.5 * (span[0] + span[1]),
                                   m9=MZ9_MARGIN_M, gap=MZ10_GAP_M, g0=g10["U1"][3],
                                   g1=g10["U2"][2], m10a=1.5 * MZ10_MARGIN_M,
                                   m10b=MZ10_MARGIN_M, fixed=MZ_FIXED_M, yb=yb)
    diag["boundary_y_m"] = yb
    return Part("multizone", results, figs, [note], diagnostics=diag,
                seconds=time.perf_counter() - t0)
