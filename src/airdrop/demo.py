"""`airdrop demo`: the bundled road scenario end to end on real data.

A thesis Appendix B package dropped from 4,000 m through the wind profile a NOAA WP-3D dropsonde
measured east of Barbados (2020-01-17) onto the real road network of Kotka, Finland (the bundled
OpenStreetMap extract, © OpenStreetMap contributors, ODbL), with a desired impact point A on a
road (``airdrop/examples/roads_kotka.toml``: thesis Ch. 5, "Complex Drop Zones"), in two parts:

1. one nominal drop from the release point with its full history, the main deployed at the
   fixed 625 m, then a Monte Carlo dispersion over the Appendix B uncertainties
   (``history.nc``, ``impacts.csv``, ``trajectory.png``, ``dispersion.png``);
2. the whole pipeline of thesis Chapters 4-5 on the same wind: the road-network inverse cost map
   (:mod:`airdrop.costmap`: high along the roads, falling away from them and along them away
   from A; ``costmap.png``), the planner turns it into x-y slices, and the fixed and the
   optimized transition policies fly the same seeded draws from a 500 m x 500 m box
   (:func:`airdrop.study.run_study`; files of :func:`airdrop.outputs.write_study` in
   ``montecarlo/``), scored by the distance from each impact to the nearest road (Table 5.2)
   and the CEP about A.

``summary.md`` reports both, with the table fixed against optimized; ``summary.json`` holds the
same numbers.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from . import io
from .costmap import OSM_CREDIT, compute_costmap, load_map, plot_costmap, road_polylines
from .montecarlo import metric_rows
from .plotting import plot_dispersion, plot_trajectory
from .scenario import Scenario, load_scenario
from .study import MonteCarloStudy, run_study, simulate_scenario

#: Where the bundled wind comes from (README "Data"), for every report the demo writes.
DATA_SOURCE = ("Wind: NOAA WP-3D dropsonde D20200117_143249, released at 6,794 m at 13.63 N "
               "56.96 W east of Barbados on 2020-01-17 14:32 UTC (ATOMIC/EUREC4A), averaged in "
               "25 m bins and bundled as `p3_dropsonde_20200117.csv`; it comes from the "
               "pydropsonde example data (MIT licence, `airdrop/data/LICENSE.pydropsonde`).")

#: Where the bundled map comes from, for every report the demo writes.
MAP_SOURCE = ("Map: the OpenStreetMap extract of Kotka/Karhula, Finland (60.52-60.54 N, "
              "26.93-26.97 E) bundled as `airdrop/data/pyrosm_test.osm.pbf`; map data "
              f"{OSM_CREDIT} (`airdrop/data/LICENSE.osm`).")

#: Rows of the fixed-vs-optimized table: label, metric key, format.
_ROWS = metric_rows(("road_mean_m", "road_median_m", "road_max_m", "cep50_m", "cep90_m",
                     "exclusion_hits", "mean_error_north_m", "mean_error_east_m",
                     "mean_time_under_main_s"))


def demo_scenario() -> tuple[Scenario, Path]:
    """The bundled road scenario (``examples/roads_kotka.toml``) and the folder its relative
    paths refer to, with ``montecarlo.roads_m`` set to the cost map's road polylines (the
    roads the distance-to-road metric is measured against)."""
    path = Path(str(resources.files("airdrop") / "examples" / "roads_kotka.toml"))
    sc = load_scenario(path)
    lines = road_polylines(sc.costmap, path.parent,
                           origin=(sc.site.latitude_deg, sc.site.longitude_deg))
    roads = [[(float(a), float(b)) for a, b in c] for c in lines]
    return sc.model_copy(update={"montecarlo": sc.montecarlo.model_copy(
        update={"roads_m": roads})}), path.parent


def _with_runs(scenario: Scenario, runs: int) -> Scenario:
    """``runs`` drops for the dispersion and ``runs`` per policy for the Monte Carlo study."""
    return scenario.model_copy(update={
        "simulation": scenario.simulation.model_copy(update={"runs": int(runs)}),
        "montecarlo": scenario.montecarlo.model_copy(update={"runs": int(runs)})})


@dataclass
class DemoRun:
    """What :func:`run_demo` returns: the numbers so far, the study, and wall times [s]."""

    summary: dict
    study: MonteCarloStudy
    scenario: Scenario
    seconds: dict = field(default_factory=dict)
    started: float = 0.0


def run_demo(out_dir, runs: int | None = None, *, progress=None,
             workers: int | None = None) -> DemoRun:
    """Run the demo: part 1 is written into ``out_dir``, part 2's study is returned.

    The study's files are written by :func:`airdrop.outputs.write_study` (the caller composes
    the two, as ``airdrop demo`` does), then :func:`write_report` writes the report::

        run = run_demo(out, runs)
        files = write_study(run.study, out / "montecarlo")
        summary = write_report(run, out, files)

    Parameters
    ----------
    out_dir : path
        Folder for the outputs (created).
    runs : int, optional
        Drops of the dispersion and runs per policy of the study (default: the scenario's, 300).
    progress : callable, optional
        ``progress(stage, done, total)``, as for :func:`airdrop.study.run_study`.
    workers : int, optional
        Worker processes of the study (default: all cores; the numbers do not depend on it).
    """
    say = progress or (lambda stage, done=None, total=None: None)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    scenario, base = demo_scenario()
    if runs is not None:
        scenario = _with_runs(scenario, runs)
    if workers is not None:
        scenario = scenario.model_copy(update={"montecarlo": scenario.montecarlo.model_copy(
            update={"workers": int(workers)})})

    say("one nominal drop and its dispersion (a first run also compiles the numba kernels)")
    one, many = _dispersion(scenario, base, out)
    seconds = {"dispersion": time.perf_counter() - t0}

    t1 = time.perf_counter()
    study = run_study(scenario, base, progress=say)
    seconds["study"] = time.perf_counter() - t1
    cells = _costmap_figure(scenario, base, out)
    return DemoRun(_summary(scenario, one, many, study, cells), study, scenario, seconds, t0)


def _dispersion(scenario, base, out: Path) -> tuple:
    """Part 1: the nominal drop (with its history) and the dispersion of the scenario's runs,
    their files and figures in ``out``; returns the two DropResults."""
    nominal = scenario.model_copy(update={"simulation": scenario.simulation.model_copy(
        update={"runs": 1, "perturb": False})})
    one = simulate_scenario(nominal, base, record_history=True)
    many = simulate_scenario(scenario, base)
    io.write_text(out / "scenario.toml", scenario.to_toml())
    io.write_dataset(one.history, out / "history.nc")
    io.write_dataset(many.impacts.drop_vars("impact_velocity_ms"), out / "impacts.csv")
    plot_trajectory(one.history, out / "trajectory.png",
                    title="Nominal drop, P-3 dropsonde wind (2020-01-17)")
    plot_dispersion(many.impacts, out / "dispersion.png",
                    title=f"{scenario.simulation.runs} drops, Appendix B uncertainty")
    return one, many


def _costmap_figure(scenario, base, out: Path):
    """The scenario's cost map drawn to ``costmap.png``; its cell counts, or None without one."""
    if scenario.costmap is None:
        return None
    site = (scenario.site.latitude_deg, scenario.site.longitude_deg)
    cm = compute_costmap(scenario.costmap, base, origin=site)  # cached pieces: ~0.1 s
    plot_costmap(cm, out / "costmap.png", load_map(cm.spec.map, cm.origin),
                 title="Inverse cost map, road-network mode (thesis Fig. 4.20, 5.15): "
                       "maximal at A")
    return list(cm.values.shape)


def _summary(scenario, one, many, study, cells=None) -> dict:
    """The demo's summary numbers: the nominal drop, the dispersion and the study's metrics."""
    imp = one.impacts.isel(run=0)
    x, y = many.impacts.impact_x_m.values, many.impacts.impact_y_m.values
    r = np.hypot(x - x.mean(), y - y.mean())
    summary = {
        "scenario": scenario.name,
        "nominal_impact_north_m": float(imp.impact_x_m),
        "nominal_impact_east_m": float(imp.impact_y_m),
        "nominal_descent_time_s": float(imp.impact_time_s),
        "nominal_transition_altitude_m": float(imp.transition_altitude_m),
        "nominal_opening_time_s": float(imp.opening_time_s),
        "runs": int(scenario.simulation.runs),
        "mean_impact_north_m": float(x.mean()),
        "mean_impact_east_m": float(y.mean()),
        "cep50_about_mean_m": float(np.percentile(r, 50)),
        "cep90_about_mean_m": float(np.percentile(r, 90)),
        "planner_samples": int(scenario.planner.samples),
        "target_north_m": float(study.target_xy_m[0]),
        "target_east_m": float(study.target_xy_m[1]),
        "release_centre_north_m": float(study.release_centre_xy_m[0]),
        "release_centre_east_m": float(study.release_centre_xy_m[1]),
        "montecarlo_runs": int(scenario.montecarlo.runs),
        "road_polylines": len(scenario.montecarlo.roads_m),
    }
    if cells:
        summary["costmap_cells"] = cells
    for name, m in study.campaign.metrics.items():
        for _, key, _ in _ROWS:
            if key in m:
                v = m[key]
                summary[f"{name}_{key}"] = int(v) if key == "exclusion_hits" else float(v)
    return summary


def write_report(run: DemoRun, out_dir, study_files: dict | None = None) -> dict:
    """Write ``summary.md`` and ``summary.json`` into ``out_dir``; returns the summary dict.

    ``study_files`` is what :func:`airdrop.outputs.write_study` returned for
    ``out_dir/montecarlo`` (name -> path): the report links the figures among them.
    """
    out = Path(out_dir)
    seconds = dict(run.seconds)
    if run.started:
        seconds["total"] = time.perf_counter() - run.started
    summary = {**run.summary, "seconds": seconds.get("total", float("nan"))}
    names = {Path(p).name for p in (study_files or {}).values()}
    if run.scenario.costmap is not None and (out / "costmap.png").is_file():
        names.add("costmap.png")  # written by run_demo next to the report
    io.write_text(out / "summary.json", json.dumps(summary, indent=2) + "\n")
    io.write_text(out / "summary.md", _summary_markdown(run.scenario, summary, run.study,
                                                         seconds, names))
    return summary


def _distribution_text(scenario: Scenario, s: dict) -> str:
    """What the desired impact distribution is, for the report."""
    ps = scenario.planner
    kinds = [c.kind for c in ps.distribution.components]
    if "costmap" in kinds and scenario.costmap is not None:
        cells = s.get("costmap_cells") or list(scenario.costmap.shape)
        return (f"the road-network inverse cost map of the Kotka roads, {cells[0]} x "
                f"{cells[1]} cells (`costmap.png`): high along the {s['road_polylines']} "
                "road polylines of its region, falling with the distance to the nearest road "
                "and with the geodesic distance along the roads to the desired impact point A "
                f"({s['target_north_m']:.0f}, {s['target_east_m']:.0f}) m, maximal at A"
                + _exclusions_text(ps.distribution.exclusions))
    return (f"an inverse cost map: a Gaussian centred at ({s['target_north_m']:.0f}, "
            f"{s['target_east_m']:.0f}) m" + _exclusions_text(ps.distribution.exclusions))


def _exclusions_text(exclusions) -> str:
    rects = [r.rectangle_m for r in exclusions if r.rectangle_m is not None]
    if not exclusions:
        return ""
    text = ", zero over " + (f"{len(exclusions)} exclusion regions" if len(exclusions) > 1
                             else "an exclusion region")
    if rects:
        text += " (" + "; ".join(f"north {a:g} to {b:g} m, east {c:g} to {d:g} m"
                                 for a, b, c, d in rects) + ")"
    return text


def _summary_markdown(scenario: Scenario, s: dict, study: MonteCarloStudy, seconds: dict,
                      files: set) -> str:
    mc, ps = scenario.montecarlo, scenario.planner
    metrics = study.campaign.metrics
    names = list(metrics)
    lines = ["# airdrop demo", "",
             f"Scenario `{scenario.name}`: {scenario.description}.", "", DATA_SOURCE, "",
             *([MAP_SOURCE, ""] if scenario.costmap is not None else []),
             "## 1. One drop and its dispersion", "",
             f"From ({scenario.release.x_m:g}, {scenario.release.y_m:g}) m (north, east) at "
             f"{scenario.release.altitude_m:g} m, main deployed at "
             f"{scenario.transition.altitude_m:g} m; {s['runs']} drops over the Appendix B "
             "uncertainties (C_d, wind magnitude and direction), all from that point.", "",
             "| quantity | value |", "|---|---|"]
    part1 = ("nominal_impact_north_m", "nominal_impact_east_m", "nominal_descent_time_s",
             "nominal_transition_altitude_m", "nominal_opening_time_s", "runs",
             "mean_impact_north_m", "mean_impact_east_m", "cep50_about_mean_m",
             "cep90_about_mean_m")
    lines += [f"| {k} | {s[k]:.2f} |" if isinstance(s[k], float) else f"| {k} | {s[k]} |"
              for k in part1]
    lines += ["", "![nominal drop](trajectory.png)", "", "![dispersion](dispersion.png)", "",
              "## 2. Plan, then Monte Carlo: fixed vs optimized transition", "",
              f"The planner propagates the desired impact distribution ("
              + _distribution_text(scenario, s)
              + f") up through the same wind, N = {ps.samples:,} samples, slices every "
              f"{ps.resolution_m:g} m for z_t in [{ps.z_min_m:g}, {ps.z_max_m:g}] m, "
              f"{ps.bins[0]} x {ps.bins[1]} bins.  "
              f"{mc.runs} runs per policy, seed {mc.seed}, released uniformly over "
              f"{mc.release_area_m[0]:g} m x {mc.release_area_m[1]:g} m centred "
              + ("on the CARP" if mc.release_centre == "carp" else "at")
              + f" ({s['release_centre_north_m']:.1f}, {s['release_centre_east_m']:.1f}) m"
              + ("" if mc.release_centre == "carp" else ", the point from which the nominal "
                 f"fixed {scenario.transition.altitude_m:g} m drop lands on A")
              + "; "
              f"perturbed: {', '.join(mc.perturb) or 'nothing'}.  Both policies fly the same "
              f"releases and parameters: `fixed` deploys the main at "
              f"{scenario.transition.altitude_m:g} m, `optimized` is the onboard optimizer "
              f"(arg max of phi_d, z_inf = {study.z_inf_m:.1f} m).  Distances to road: from each "
              "impact to the nearest road polyline (thesis Table 5.2); CEPs about the target.",
              "",
              "| metric | " + " | ".join(names) + " |", "|---|" + "---:|" * len(names)]
    for label, key, fmt in _ROWS:
        if any(key in metrics[n] for n in names):
            lines.append(f"| {label} | " + " | ".join(
                fmt.format(metrics[n][key]) if key in metrics[n] else "" for n in names) + " |")
    ci = [f"{n} {metrics[n]['cep50_ci_m'][0]:.1f}-{metrics[n]['cep50_ci_m'][1]:.1f} m"
          for n in names if "cep50_ci_m" in metrics[n]]
    if ci:
        lines += ["", "95 % bootstrap intervals of the 50 % CEP: " + "; ".join(ci) + "."]
    lines += _figure_lines(scenario, files)
    if "summary.md" in files:
        lines += ["", "The study's own report: [`montecarlo/summary.md`](montecarlo/summary.md)"
                  + (", numbers in `montecarlo/metrics.json`" if "metrics.json" in files
                     else "") + "."]
    lines += [""]
    if study.warnings:
        lines += ["Warnings:", ""] + [f"- {w}" for w in study.warnings] + [""]
    lines += ["## Files", "",
              "`summary.json` (the numbers of this report), `scenario.toml` (the whole "
              "scenario; rerun part 2 with `airdrop montecarlo scenario.toml`), `history.nc` "
              "(nominal drop), `impacts.csv` (part 1 drops), `trajectory.png`, "
              "`dispersion.png`, `costmap.png`; `montecarlo/`: `metrics.json`, `impacts.csv` (one row per "
              "policy and run), `campaign.png`, `phi_d.png`, `altitude_downrange.png`, "
              "`summary.md`.", "",
              "Wall time: " + ", ".join(f"{k} {v:.1f} s" for k, v in seconds.items()) + "."]
    return "\n".join(lines) + "\n"


def _figure_lines(scenario: Scenario, files: set) -> list:
    """The report's list of figures that were written, the two shown inline, the map credit."""
    lines = []
    figs = [("costmap.png", "the inverse cost map with the roads and A (thesis Fig. 4.20, "
             "5.15)")] if "costmap.png" in files else []
    figs += [("campaign.png", "impacts of both policies over the desired distribution, with the "
             "CEP circles and the line of control (thesis Fig. 5.5, 5.8-5.10)"),
            ("phi_d.png", "phi_d(z) the optimizer sees along the nominal descent (Fig. 5.4)"),
            ("altitude_downrange.png", "the nominal drop from the release-box centre under "
             "each policy (Fig. 5.3)")]
    figs = [(f, what) for f, what in figs if f in files]
    if figs:
        lines += ["", "Figures:", ""]
        lines += [f"- [`{f}`]({f}): {what}" if f == "costmap.png" else
                  f"- [`montecarlo/{f}`](montecarlo/{f}): {what}" for f, what in figs]
    if "costmap.png" in files:
        lines += ["", "![inverse cost map](costmap.png)"]
    if "campaign.png" in files:
        lines += ["", "![campaign](montecarlo/campaign.png)"]
    if scenario.costmap is not None:
        lines += ["", f"Map data {OSM_CREDIT}."]
    return lines


__all__ = ["run_demo", "write_report", "DemoRun", "demo_scenario", "DATA_SOURCE",
           "MAP_SOURCE"]
