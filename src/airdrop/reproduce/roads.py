"""Thesis Chapter 5, "Complex Drop Zones": the road-network case (Fig. 5.14-5.17, Table 5.2).

A desired impact point on a road of a real road network (the bundled OpenStreetMap extract of
Kotka, the scenario of ``airdrop demo``), the road-network inverse cost map of the Custom
Scenario Creator (:mod:`airdrop.costmap`), the fixed 625 m policy against the optimized one
(Eq. 35) on the same draws, released uniformly over 500 m x 500 m about the point from which
the fixed policy's nominal drop lands on A.  The metric is the distance from each impact to the
nearest road (exact, to the cost map's own road polylines): mean, median and maximum.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..costmap import OSM_CREDIT, compute_costmap, load_map, plot_costmap, road_polylines
from ..montecarlo import bootstrap_ci, paired_bootstrap_ci, road_distances
from ..outputs import write_metrics
from ..plotting import plot_campaign
from ..policy import FixedAltitude
from ..scenario import parse_scenario
from ..simulate import Release, simulate
from ..study import run_study
from .cases import ROADS_CHOICE, Sizes, roads_scenario
from .figures import save
from .part import Part


def fixed_centre(data: dict) -> np.ndarray:
    """The release point (north, east) [m] from which the scenario's nominal fixed-altitude
    drop lands on its target: the drop from (0, 0) moved by the target minus its impact
    (exact in a horizontally uniform wind)."""
    sc = parse_scenario(data, "roads")
    r = simulate(Release(0.0, 0.0, sc.release.altitude_m),
                 FixedAltitude(sc.transition.altitude_m),
                 sc.wind.build(Path("."), sc.release.altitude_m), vehicle=sc.vehicle.build(),
                 atmosphere=sc.atmosphere.build())
    return np.asarray(sc.montecarlo.target_m, float) - r.impact_xy[0]


def site_origin(sc) -> tuple:
    return (sc.site.latitude_deg, sc.site.longitude_deg)


def _distances(campaign, name, roads) -> np.ndarray:
    """Distance to the nearest road [m] per run (NaN where the run did not land)."""
    imp = campaign.impacts[name]
    return road_distances(np.column_stack([imp.impact_x_m.values, imp.impact_y_m.values]), roads)


def median_reduction_ci(d_fixed, d_opt, seed: int) -> tuple:
    """95 % paired bootstrap interval of ``1 - median(d_opt) / median(d_fixed)``: the runs
    are resampled together, since both policies fly the same draws."""
    return paired_bootstrap_ci(d_fixed, d_opt, lambda f, o: 1.0 - np.median(o) / np.median(f),
                               seed=seed)


def _policy(campaign, name, d, seed) -> dict:
    """The road metrics of the campaign (``road_*_m``) with a bootstrap interval of the median
    and the fractions near and far from a road, from the per-run distances ``d`` [m]."""
    d = d[np.isfinite(d)]
    m = campaign.metrics[name]
    return {"mean_m": m["road_mean_m"], "median_m": m["road_median_m"],
            "max_m": m["road_max_m"], "runs": int(d.size),
            "median_ci_m": list(bootstrap_ci(d, np.median, seed=seed)),
            "within_10m": float(np.mean(d <= 10.0)), "beyond_50m": float(np.mean(d > 50.0)),
            "cep50_m": m["cep50_m"], "mean_time_under_main_s": m.get("mean_time_under_main_s")}


def line_of_control_figure(cm, md, loc, target, box, path):
    """Thesis Fig. 5.14: the road network over the inverse cost map, A, the release box and
    the nominal line of control from the box centre (z_t over the window)."""
    from ..costmap.plot import costmap_figure

    fig = costmap_figure(cm, md, "cost", title="Road network (OpenStreetMap, Kotka) and the "
                         "line of control from the release-box centre (Fig. 5.14)")
    ax = fig.axes[0]
    xy, z = loc.impact_xy_m, loc.transition_altitude_m
    ax.plot(xy[:, 1], xy[:, 0], "r-", lw=2.2, label="line of control")
    for k in (0, -1):
        ax.annotate(f"z_t = {z[k]:.0f} m", (xy[k, 1], xy[k, 0]), fontsize=7, color="r",
                    textcoords="offset points", xytext=(0, 7), ha="center")
    x0, x1, y0, y1 = box
    ax.plot([y0, y1, y1, y0, y0], [x0, x0, x1, x1, x0], color="orange", lw=1.2, ls=":",
            label="release box (500 m x 500 m)")
    ax.plot(target[1], target[0], "r*", ms=11, mec="k")
    e = cm.extent
    ax.set_xlim(min(e[2], y0) - 20.0, max(e[3], y1) + 20.0)
    ax.set_ylim(min(e[0], x0) - 20.0, max(e[1], x1) + 20.0)
    ax.legend(loc="upper right", fontsize=7, framealpha=0.8)
    return save(fig, path)


def run_roads(sz: Sizes, out: Path, say) -> Part:
    """Table 5.2 at the sizes ``sz`` (roads_samples, roads_bins, roads_runs)."""
    t0 = time.perf_counter()
    data = roads_scenario(sz)
    centre = fixed_centre(data)
    data = roads_scenario(sz, release_centre=centre)
    sc0 = parse_scenario(data, "table 5.2")
    roads = road_polylines(sc0.costmap, origin=site_origin(sc0))
    data["montecarlo"]["roads_m"] = [[[float(a), float(b)] for a, b in c] for c in roads]
    sc = parse_scenario(data, "table 5.2")
    say(f"Table 5.2: N = {sz.roads_samples:,}, {sz.roads_bins} x {sz.roads_bins} bins, "
        f"{sz.roads_runs} runs x fixed 625 m, optimized")
    st = run_study(sc, progress=lambda stage, done=None, total=None:
                   say(f"Table 5.2: {stage}", done, total))
    write_metrics(st, out / "roads")
    d_fixed = _distances(st.campaign, "fixed", roads)
    d_opt = _distances(st.campaign, "optimized", roads)
    fixed = _policy(st.campaign, "fixed", d_fixed, sc.montecarlo.seed)
    opt = _policy(st.campaign, "optimized", d_opt, sc.montecarlo.seed)
    results = {"fixed": fixed, "optimized": opt,
               "median_reduction": 1.0 - opt["median_m"] / fixed["median_m"],
               "median_reduction_ci": list(median_reduction_ci(d_fixed, d_opt,
                                                               sc.montecarlo.seed)),
               "mean_reduction": 1.0 - opt["mean_m"] / fixed["mean_m"],
               "max_reduction": 1.0 - opt["max_m"] / fixed["max_m"]}
    if "learning" in st.campaign.impacts:
        # beyond the thesis (docs/learning.md): the same draws, decided on the wind posterior
        d_lrn = _distances(st.campaign, "learning", roads)
        lrn = _policy(st.campaign, "learning", d_lrn, sc.montecarlo.seed)
        results["learning"] = lrn
        results["learning_median_reduction"] = 1.0 - lrn["median_m"] / fixed["median_m"]
        results["learning_median_reduction_ci"] = list(median_reduction_ci(
            d_fixed, d_lrn, sc.montecarlo.seed))
    cm = compute_costmap(sc.costmap, origin=site_origin(sc))
    md = load_map(cm.spec.map, cm.origin)
    target = np.asarray(st.target_xy_m, float)
    cx, cy = st.release_centre_xy_m
    box = (cx - 250.0, cx + 250.0, cy - 250.0, cy + 250.0)
    figs = [("Fig. 5.14: road network and line of control (Kotka, OpenStreetMap; the cost "
             "map underneath)",
             str(line_of_control_figure(cm, md, st.line_of_control, target, box,
                                        out / "figures/fig5_14_roads_line_of_control.png")
                 .relative_to(out)))]
    path = plot_costmap(cm, out / "figures/fig5_15_roads_costmap.png", md,
                        title="Inverse cost map, road-network mode: J = R + G, maximal at A "
                              "(Fig. 5.15)")
    figs.append(("Fig. 5.15: inverse cost map of the road network", str(path.relative_to(out))))
    for k, (pol, what) in enumerate((("fixed", "fixed z_t = 625 m"),
                                     ("optimized", "optimized z_t (Eq. 35)"))):
        path = out / f"figures/fig5_{16 + k}_roads_{pol}.png"
        plot_campaign(st.campaign, target, path, distribution=st.distribution, roads=roads,
                      line_of_control=st.line_of_control, policies=[pol],
                      roads_credit=OSM_CREDIT,
                      title=f"Table 5.2: {what} ({sz.roads_runs} runs)")
        figs.append((f"Fig. 5.{16 + k}: road case, {what}", str(path.relative_to(out))))
    if "learning" in st.campaign.impacts:
        path = out / "figures/roads_learning.png"
        plot_campaign(st.campaign, target, path, distribution=st.distribution, roads=roads,
                      line_of_control=st.line_of_control, policies=["learning"],
                      roads_credit=OSM_CREDIT,
                      title=f"Road case: learning policy ({sz.roads_runs} runs)")
        figs.append(("Beyond the thesis: the road case under the learning policy "
                     "(docs/learning.md)", str(path.relative_to(out))))
    note = ROADS_CHOICE.format(n_roads=len(roads), ax=target[0], ay=target[1],
                               nx=cm.values.shape[0], ny=cm.values.shape[1],
                               cell=float(cm.x[1] - cm.x[0]), cx=cx, cy=cy)
    diag = {"release_centre_xy_m": [float(cx), float(cy)], "target_xy_m": target.tolist(),
            "road_polylines": len(roads), "costmap_shape": list(cm.values.shape),
            "z_inf_m": st.z_inf_m, "study_seconds": st.seconds,
            "warnings": list(st.warnings)}
    return Part("roads", results, figs, [note], diagnostics=diag,
                seconds=time.perf_counter() - t0)
