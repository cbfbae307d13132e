"""The files of a Monte Carlo study: tables, exports, figures and a summary.

:func:`write_study` writes, into one directory, every file atomically:

``metrics.json``
    Metrics per policy, the target, the release centre, z_inf, the datum and what each
    altitude refers to (``altitude_reference``), and the scenario.
``impacts.csv``
    One row per policy and run (:func:`airdrop.montecarlo.impacts_to_csv`).
``impacts.geojson``
    The same as WGS84 points, when ``[site]`` gives the frame origin.
``campaign.png``
    Impacts over the desired distribution per policy (thesis Fig. 5.5, 5.8-5.13).
``phi_d.png``
    phi_d(z) seen by the optimizer at a few altitudes of the nominal descent (Fig. 5.4).
``terrain_impacts.png``
    The terrain with the impacts of every policy, when the scenario has a ``[terrain]``.
``altitude_downrange.png``
    Altitude against downrange of the nominal drop under each policy (Fig. 5.3).
``summary.md``
    The metrics as a table, with the run settings.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .io import write_json, write_text
from .montecarlo import impacts_to_csv, impacts_to_geojson, metric_rows
from .onboard import OnboardOptimizer
from .plotting import plot_altitude_downrange, plot_campaign, plot_phi_d, plot_terrain_impacts
from .policy_registry import REGISTRY, label as policy_label
from .simulate import Release, simulate
from .study import MonteCarloStudy

#: Altitudes [m] of the nominal descent at which phi_d(z) is shown.
PHI_D_ALTITUDES_M = (3000.0, 2000.0, 1400.0)


def _nominal_histories(study: MonteCarloStudy) -> dict:
    """The nominal drop from the release centre under each policy, with its history."""
    sc = study.scenario
    vehicle, atmosphere, wind = study.vehicle, study.atmosphere, study.wind
    out = {}
    for name in study.campaign.impacts:
        entry = REGISTRY.get(name)
        if entry is None or not entry.nominal:
            continue
        policy = entry.build(study.policy_context)
        ground = study.ground
        r = simulate(Release(*study.release_centre_xy_m, sc.release.altitude_m), policy, wind,
                     vehicle, atmosphere=atmosphere, time_step_s=sc.simulation.time_step_s,
                     sensor_rate_hz=sc.transition.sensor_rate_hz, record_history=True,
                     terrain=None if ground is None else ground.terrain,
                     min_deploy_height_m=sc.simulation.min_deploy_height_m)
        out[name] = r.history
    return out


def _decisions(study: MonteCarloStudy, history) -> list:
    """Decisions of a fresh optimizer fed the nominal drogue descent at PHI_D_ALTITUDES_M."""
    h = history.isel(run=0)
    alt = h.altitude_m.values
    drogue = np.flatnonzero(np.isfinite(alt) & (h.phase.values == 0))
    opt = OnboardOptimizer(study.onboard["optimized"])
    out = []
    for a in PHI_D_ALTITUDES_M:
        rows = drogue[alt[drogue] >= a]
        if rows.size == 0:
            continue
        r = rows[-1]
        state = [float(h[v].values[r]) for v in ("x_m", "y_m", "altitude_m", "vx_ms", "vy_ms",
                                                   "vh_ms")]
        opt.reset()
        d = opt.update(float(h.time_s.values[r]), state[:3], state[3:])
        if d.phi_d is not None:
            out.append((f"at {alt[r]:.0f} m", d))
    return out


def metrics_document(study: MonteCarloStudy) -> dict:
    """The content of ``metrics.json``: the run settings, metrics per policy, timings,
    warnings and the scenario as TOML (``scenario_toml``, so the study can be rerun)."""
    sc, camp = study.scenario, study.campaign
    return {"scenario": sc.name, "runs": sc.montecarlo.runs, "seed": sc.montecarlo.seed,
            "target_xy_m": study.target_xy_m, "release_centre_xy_m": study.release_centre_xy_m,
            "release_area_m": sc.montecarlo.release_area_m, "perturb": sc.montecarlo.perturb,
            "z_inf_m": study.z_inf_m, "inflation_time_s": study.inflation_time_s,
            "fixed_transition_altitude_m": sc.transition.altitude_m,
            "altitude_reference": (None if study.ground is None
                                   else study.ground.reference()),
            "metrics": camp.metrics, "seconds": {**study.seconds, **camp.seconds},
            "warnings": study.warnings, "scenario_toml": sc.to_toml()}


def write_metrics(study: MonteCarloStudy, out_dir) -> dict:
    """Write the study's data files into ``out_dir``: ``metrics.json``
    (:func:`metrics_document`), ``impacts.csv`` and, when ``[site]`` places the frame,
    ``impacts.geojson``; returns name -> path."""
    out = Path(out_dir)
    sc, camp = study.scenario, study.campaign
    paths = {"metrics": write_json(out / "metrics.json", metrics_document(study)),
             "impacts_csv": impacts_to_csv(camp, out / "impacts.csv")}
    if sc.site.latitude_deg is not None and sc.site.longitude_deg is not None:
        paths["impacts_geojson"] = impacts_to_geojson(
            camp, out / "impacts.geojson", sc.site.latitude_deg, sc.site.longitude_deg,
            target_xy=study.target_xy_m, exclusions=study.distribution.exclusions,
            regions=study.regions or None)
    return paths


def write_study(study: MonteCarloStudy, out_dir, *, figures: bool = True) -> dict:
    """Write the study's files into ``out_dir``: :func:`write_metrics`, then the figures and
    ``summary.md``; returns name -> path."""
    out = Path(out_dir)
    sc, camp = study.scenario, study.campaign
    paths = write_metrics(study, out)
    if figures:
        paths["campaign"] = plot_campaign(
            camp, study.target_xy_m, out / "campaign.png", distribution=study.distribution,
            exclusions=study.distribution.exclusions, regions=study.regions,
            roads=study.roads, line_of_control=study.line_of_control,
            title=f"{sc.name}: {sc.montecarlo.runs} runs")
        if study.ground is not None and study.ground.terrain is not None:
            paths["terrain_impacts"] = plot_terrain_impacts(
                study.ground.terrain, camp.impacts, out / "terrain_impacts.png",
                target_xy=study.target_xy_m, datum_m=study.ground.datum_m,
                title=f"{sc.name}: impacts on the terrain")
        hist = _nominal_histories(study)
        if hist:
            paths["altitude_downrange"] = plot_altitude_downrange(
                {policy_label(k): v for k, v in hist.items()}, out / "altitude_downrange.png",
                title=f"{sc.name}: nominal drop from the release centre")
        if "optimized" in hist:
            decisions = _decisions(study, hist["optimized"])
            if decisions:
                paths["phi_d"] = plot_phi_d(decisions, out / "phi_d.png",
                                            title=f"{sc.name}: phi_d(z) along the nominal "
                                                  "descent")
    paths["summary"] = write_text(out / "summary.md", summary_markdown(study))
    return paths


def summary_markdown(study: MonteCarloStudy) -> str:
    """The study's metrics as a Markdown report."""
    sc, m = study.scenario, study.campaign.metrics
    names = list(m)
    rows = metric_rows(("runs", "cep50_m", "cep90_m", "mean_error_north_m",
                        "mean_error_east_m", "exclusion_hits", "mean_time_under_main_s",
                        "road_mean_m", "road_median_m", "road_max_m"), m)
    lines = [f"# {sc.name}: closed-loop Monte Carlo", "",
             f"{sc.montecarlo.runs} runs, seed {sc.montecarlo.seed}; release at "
             f"{sc.release.altitude_m:g} m, uniform over {sc.montecarlo.release_area_m[0]:g} m x "
             f"{sc.montecarlo.release_area_m[1]:g} m about ({study.release_centre_xy_m[0]:.1f}, "
             f"{study.release_centre_xy_m[1]:.1f}) m; perturbed: "
             f"{', '.join(sc.montecarlo.perturb) or 'nothing'}.  Target "
             f"({study.target_xy_m[0]:.1f}, {study.target_xy_m[1]:.1f}) m; fixed policy deploys "
             f"at {sc.transition.altitude_m:g} m; optimizer z_inf = {study.z_inf_m:.1f} m, "
             f"inflation drift {study.inflation_time_s:.2f} s.", "",
             "| metric | " + " | ".join(policy_label(n) for n in names) + " |",
             "|---|" + "---:|" * len(names)]
    for label, key, fmt in rows:
        if not any(key in m[n] for n in names):
            continue
        cells = []
        for n in names:
            v = m[n].get(key)
            cells.append("" if v is None else fmt.format(v))
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    if any("cep50_ci_m" in m[n] for n in names):
        lines += ["", "95 % bootstrap intervals of the 50 % CEP: " + "; ".join(
            f"{policy_label(n)} {m[n]['cep50_ci_m'][0]:.1f}-{m[n]['cep50_ci_m'][1]:.1f} m"
            for n in names if "cep50_ci_m" in m[n]) + "."]
    if study.warnings:
        lines += ["", "Warnings:", ""] + [f"- {w}" for w in study.warnings]
    if study.roads:
        lines += ["", "Road data © OpenStreetMap contributors (ODbL)."]
    return "\n".join(lines) + "\n"
