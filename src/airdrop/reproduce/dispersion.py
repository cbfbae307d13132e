"""Thesis Chapter 5, "Dispersion Reduction": Cases 3-4 (Fig. 5.3), phi_d (Fig. 5.4), the
fixed / optimized / reference campaign (Fig. 5.5) and the N x Delta r trade study (Fig. 5.6).

The release range is calibrated so the fixed 625 m policy's 50 % CEP is the thesis's 81 m
(:func:`calibrate_half_width`), then every policy flies the same draws.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..montecarlo import CampaignSpec, cep
from ..onboard import OnboardOptimizer, OnboardPolicy
from ..planner import line_of_control
from ..outputs import write_metrics
from ..plotting import plot_altitude_downrange, plot_campaign, plot_phi_d
from ..policy import FixedAltitude
from ..scenario import parse_scenario
from ..simulate import Release, simulate
from ..study import run_study
from ..uncertainty import Parameters
from ..wind import ConstantWind
from .cases import (CASE3_Y, CASE4_Y, FIG54_ALTITUDE_M, FIG55_CEP50_M, FIG55_CHOICE,
                    FIG55_FIXED_M, FIG55_SMOOTH_BINS, FIG55_TARGET, FIG55_WIND,
                    REFERENCE_CHOICE, Sizes, fig55_scenario)
from .figures import save, trade_study_figure
from .part import Part

STATE_VARS = ("x_m", "y_m", "altitude_m", "vx_ms", "vy_ms", "vh_ms")


def _policy_metrics(m: dict) -> dict:
    """The results.json entry of one policy (the wind blows along +y, so along-wind = east)."""
    return {"cep50_m": m["cep50_m"], "cep90_m": m["cep90_m"],
            "mean_along_wind_error_m": m["mean_error_east_m"],
            "mean_crosswind_error_m": m["mean_error_north_m"], "runs": m["runs"],
            "cep50_ci_m": list(m["cep50_ci_m"]), "cep90_ci_m": list(m["cep90_ci_m"])}


def nominal_drift_m() -> float:
    """Along-wind drift [m] of the nominal drop from 4,000 m with the main at 625 m."""
    r = simulate(Release(0.0, 0.0, 4000.0), FixedAltitude(FIG55_FIXED_M), ConstantWind(FIG55_WIND))
    return float(r.impact_xy[0, 1])


def calibrate_half_width(sz: Sizes, centre_y_m: float, say, *, probe_m: float = 200.0,
                         target_cep_m: float = FIG55_CEP50_M) -> dict:
    """Half-width of the uniform release-y range that gives the fixed policy a 50 % CEP of
    ``target_cep_m`` on the study's own draws.

    One fixed-policy campaign is flown with half-width ``probe_m`` (the study's seed and runs).
    In a wind that is constant in space over flat ground a drop's impact is its release point
    plus a drift that depends only on its parameters, and the campaign's release y is
    ``centre + u_i * half_width`` with the same u_i for any half-width (same seed and runs); so
    the fixed policy's impacts for any half-width follow from that one campaign, and the CEP is
    solved for by bisection.  The study then flies the chosen half-width, and its fixed CEP is
    the one reported (it agrees with the prediction to rounding, which the report shows).
    """
    say("Fig. 5.5: calibrating the release range to the fixed policy's 81 m CEP")
    d = fig55_scenario(sz, centre_y_m=centre_y_m, half_width_m=probe_m, samples=1000,
                       policies=["fixed"])
    d["montecarlo"]["workers"] = 1
    probe = run_study(parse_scenario(d, "fig5.5 calibration"))
    imp = probe.campaign.impacts["fixed"]
    u = (imp.release_y_m.values - centre_y_m) / probe_m
    drift = np.column_stack([imp.impact_x_m.values - imp.release_x_m.values,
                             imp.impact_y_m.values - imp.release_y_m.values])
    ok = np.all(np.isfinite(drift), axis=1)
    u, drift = u[ok], drift[ok]

    def fixed_cep(w):
        xy = np.column_stack([drift[:, 0], centre_y_m + u * w + drift[:, 1]])
        return cep(xy, FIG55_TARGET, 50)

    lo, hi = 0.0, 2000.0
    if fixed_cep(lo) > target_cep_m:
        return {"half_width_m": 0.0, "predicted_cep50_m": fixed_cep(0.0),
                "note": "the dispersion alone exceeds the target CEP; no release spread"}
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if fixed_cep(mid) < target_cep_m else (lo, mid)
    w = 0.5 * (lo + hi)
    return {"half_width_m": w, "predicted_cep50_m": fixed_cep(w), "probe_half_width_m": probe_m}


def _study(d, name, say):
    return run_study(parse_scenario(d, name),
                     progress=lambda stage, done=None, total=None: say(f"{name}: {stage}", done,
                                                                       total))


def _history_state(history, altitude_m):
    """(time, position, velocity) of run 0 at the first drogue row at or below ``altitude_m``."""
    h = history.isel(run=0)
    alt = h.altitude_m.values
    rows = np.flatnonzero(np.isfinite(alt) & (h.phase.values == 0) & (alt <= altitude_m))
    r = int(rows[0])
    s = [float(h[v].values[r]) for v in STATE_VARS]
    return float(h.time_s.values[r]), s[:3], s[3:], float(alt[r])


def _examples(study, centre_y, half_width, params34, others=()):
    """One batched closed-loop call for the figures and the diagnostic: Cases 3 and 4 (drawn
    C_d and wind magnitude, with histories) and three unperturbed drops from the release range
    (centre and +- half of the half-width), under the study's ``optimized`` slices; the same
    three drops again under each OnboardConfig of ``others``.  Returns (histories of Cases 3
    and 4, case results, nominal-drop diagnostic, one diagnostic per config of ``others``)."""
    wind, sc = study.wind, study.scenario
    ys = np.array([centre_y - 0.5 * half_width, centre_y, centre_y + 0.5 * half_width])
    nom = Parameters.nominal(study.vehicle.main.drag_coefficient, ys.size)
    kw = dict(atmosphere=study.atmosphere, time_step_s=sc.simulation.time_step_s,
              sensor_rate_hz=sc.transition.sensor_rate_hz)
    params = Parameters(*(np.concatenate([getattr(params34, k), getattr(nom, k)])
                          for k in Parameters.names()))
    release = Release(np.zeros(2 + ys.size), np.concatenate([[CASE3_Y, CASE4_Y], ys]), 4000.0)
    r = simulate(release, OnboardPolicy(study.onboard["optimized"]), wind, study.vehicle,
                 params, record_history=True, **kw)
    imp = r.impacts
    hist, cases = {}, {}
    for k, (case, y) in enumerate(((3, CASE3_Y), (4, CASE4_Y))):
        hist[f"Case {case} (release y = {y:.0f} m)"] = r.history.isel(run=[k])
        cases[f"case{case}"] = {
            "miss_m": float(np.hypot(float(imp.impact_x_m[k]) - FIG55_TARGET[0],
                                     float(imp.impact_y_m[k]) - FIG55_TARGET[1])),
            "transition_altitude_m": float(imp.transition_altitude_m[k]),
            "main_drag_coefficient": float(params34.main_drag_coefficient[k]),
            "wind_magnitude_scale": float(params34.wind_magnitude_scale[k])}
    needed = []
    for y in ys:
        loc = line_of_control((0.0, y), 4000.0, wind, vehicle=study.vehicle,
                              atmosphere=study.atmosphere, z_inf_m=study.z_inf_m, count=96)
        # impact y grows with the deployment altitude: invert by linear interpolation (8 m
        # steps of a smooth curve)
        needed.append(float(np.interp(FIG55_TARGET[1], loc.impact_xy_m[:, 1],
                                      loc.deployment_altitude_m, left=np.nan, right=np.nan)))

    def diagnostic(deployed, impact_y):
        return [{"release_y_m": float(y), "deploy_altitude_m": float(d),
                 "deploy_altitude_needed_m": n, "along_wind_miss_m": float(iy) - FIG55_TARGET[1]}
                for y, d, n, iy in zip(ys, deployed, needed, impact_y)]

    diags = [diagnostic(imp.transition_altitude_m.values[2:], imp.impact_y_m.values[2:])]
    for config in others:
        o = simulate(Release(np.zeros(ys.size), ys, 4000.0), OnboardPolicy(config), wind,
                     study.vehicle, nom, **kw).impacts
        diags.append(diagnostic(o.transition_altitude_m.values, o.impact_y_m.values))
    return (hist, cases, *diags)


def _reference(sz, main, centre_y, hw, say, results, diag):
    """The brute-force reference (Fig. 5.5, ours): on the main campaign's draws when it flies
    as many runs, else in a campaign of its own beside the optimizer; fills ``results``
    and returns (its campaign, the policies to plot, the sentence saying where it flew)."""
    m = main.campaign.metrics
    if sz.reference_runs == sz.dispersion_runs:
        results["reference"] = _policy_metrics(m["reference"])
        results["optimized_on_reference_draws"] = results["optimized"]
        ref_campaign, ref_policies = main.campaign, ["fixed", "optimized", "reference"]
        where = (f"It flew the same {sz.dispersion_runs} draws as the other policies, with "
                 f"{sz.reference_draws} parameter draws per candidate.")
    else:
        say(f"Fig. 5.5 reference: {sz.reference_runs} runs x optimized, reference")
        ref = _study(fig55_scenario(sz, centre_y_m=centre_y, half_width_m=hw,
                                    samples=sz.dispersion_samples, runs=sz.reference_runs,
                                    policies=["optimized", "reference"]),
                     "Fig. 5.5 reference", say)
        rm = ref.campaign.metrics
        results["reference"] = _policy_metrics(rm["reference"])
        results["optimized_on_reference_draws"] = _policy_metrics(rm["optimized"])
        ref_campaign, ref_policies = ref.campaign, ["optimized", "reference"]
        where = (f"It is too slow for {sz.dispersion_runs} runs here, so it flew a separate "
                 f"campaign of {sz.reference_runs} runs (same release range and laws, seed "
                 f"{ref.scenario.montecarlo.seed}) together with the optimizer, which is "
                 f"compared with it on those identical draws "
                 f"(`optimized_on_reference_draws`), with {sz.reference_draws} parameter draws "
                 "per candidate.")
        diag["reference_seconds"] = ref.seconds.get("campaign")
    return ref_campaign, ref_policies, where


def _fig55_figures(sz, main, ref_campaign, ref_policies, out) -> list:
    """Fig. 5.5: fixed and optimized impacts; the reference against the optimizer."""
    figs = []
    figdir = out / "figures"
    path = plot_campaign(main.campaign, FIG55_TARGET, figdir / "fig5_5_dispersion.png",
                         distribution=main.distribution, line_of_control=main.line_of_control,
                         policies=["fixed", "optimized"],
                         title=f"Fig. 5.5: {sz.dispersion_runs} runs, N = "
                               f"{sz.dispersion_samples:,}, Delta r = 4 m")
    figs.append(("Fig. 5.5: fixed 625 m (left) and optimized (right) impacts",
                 str(path.relative_to(out))))
    n_ref = ref_campaign.metrics["reference"]["runs"]
    path = plot_campaign(ref_campaign, FIG55_TARGET, figdir / "fig5_5_reference.png",
                         distribution=main.distribution, policies=ref_policies,
                         title=f"Reference vs optimized on the same draws: {n_ref} runs")
    figs.append(("Fig. 5.5 (ours): the brute-force reference policy on the same draws as the "
                 "optimizer", str(path.relative_to(out))))
    return figs


def _trade_study(sz, centre_y, hw, out, say):
    """Fig. 5.6: the optimized policy for each (N, Delta r) of ``sz.trade_points`` on
    unsmoothed slices, as the thesis's (the same draws as Fig. 5.5 when the runs agree).
    Returns (rows, the OnboardConfigs of Fig. 5.4's N at 4 m, the figure entry)."""
    rows, configs = [], {}
    for j, (n, dr) in enumerate(sz.trade_points):
        say(f"Fig. 5.6 trade study {j + 1}/{len(sz.trade_points)}: N = {n:,}, "
            f"Delta r = {dr:g} m")
        s = _study(fig55_scenario(sz, centre_y_m=centre_y, half_width_m=hw, samples=n,
                                  resolution_m=dr, runs=sz.trade_runs, policies=["optimized"],
                                  smooth_bins=0.0),
                   f"Fig. 5.6 N = {n:,} dr = {dr:g}", say)
        om = s.campaign.metrics["optimized"]
        rows.append({"n": int(n), "dr_m": float(dr), "cep50_m": om["cep50_m"],
                     "cep90_m": om["cep90_m"],
                     "mean_along_wind_error_m": om["mean_error_east_m"],
                     "runs": om["runs"]})
        if dr == 4.0 and n in sz.fig54_samples:
            configs[n] = s.onboard["optimized"]
    fig = ("Fig. 5.6: CEP vs Delta r and N (optimized, unsmoothed slices)",
           str(save(trade_study_figure(rows), out / "figures/fig5_6_trade_study.png")
               .relative_to(out)))
    return rows, configs, fig


def _fig54(sz, hist, configs, out) -> list:
    """Fig. 5.4: phi_d(z) at one instant of Case 4's descent, for two N."""
    figs = []
    t, pos, vel, alt = _history_state(hist[f"Case 4 (release y = {CASE4_Y:.0f} m)"],
                                      FIG54_ALTITUDE_M)
    decisions = []
    for n in sz.fig54_samples:
        if n in configs:
            d = OnboardOptimizer(configs[n]).update(t, pos, vel)
            if d.phi_d is not None:
                decisions.append((f"N = {n:,}", d))
    if decisions:
        figs.append((f"Fig. 5.4: phi_d(z) seen at {alt:.0f} m of Case 4's drogue descent",
                     str(plot_phi_d(decisions, out / "figures/fig5_4_phi_d.png",
                                    title=f"phi_d(z), Case 4 at {alt:.0f} m")
                         .relative_to(out))))
    return figs


def run_dispersion(sz: Sizes, out: Path, say) -> Part:
    """Part 3: the calibrated Fig. 5.5 campaign (fixed, optimized, no-uncertainty slices,
    reference), Cases 3 and 4 with the nominal-drop diagnostic, the Fig. 5.6 trade study and
    Fig. 5.4."""
    t0 = time.perf_counter()
    figs, notes, diag = [], [], {}
    drift = nominal_drift_m()
    centre_y = FIG55_TARGET[1] - drift
    cal = calibrate_half_width(sz, centre_y, say)
    hw = cal["half_width_m"]
    notes.append(FIG55_CHOICE.format(drift=drift, half_width=hw, y0=centre_y - hw,
                                     y1=centre_y + hw, smooth=FIG55_SMOOTH_BINS))
    same = sz.reference_runs == sz.dispersion_runs
    # no_uncertainty: the same optimizer on slices planned as if every parameter were known
    # (Case 8's planning), which separates the decision's own bias (predictor, inflation
    # compensation) from the expected-value optimum under the planned uncertainty
    pols = ["fixed", "optimized", "no_uncertainty"] + (["reference"] if same else [])
    say(f"Fig. 5.5: {sz.dispersion_runs} runs x {', '.join(pols)}, N = "
        f"{sz.dispersion_samples:,}")
    main = _study(fig55_scenario(sz, centre_y_m=centre_y, half_width_m=hw,
                                 samples=sz.dispersion_samples, policies=pols), "Fig. 5.5", say)
    m = main.campaign.metrics
    results = {"fixed": _policy_metrics(m["fixed"]), "optimized": _policy_metrics(m["optimized"]),
               "optimized_no_uncertainty": _policy_metrics(m["no_uncertainty"])}
    results["release"] = {"centre_y_m": centre_y, "half_width_m": hw,
                          "fixed_cep50_predicted_m": cal["predicted_cep50_m"]}
    write_metrics(main, out / "fig5_5")
    ref_campaign, ref_policies, where = _reference(sz, main, centre_y, hw, say, results,
                                                   diag)
    notes.append(REFERENCE_CHOICE.format(draws=sz.reference_draws, where=where) +
                 "  Its draws are of all three Appendix B parameters (the campaign perturbs "
                 "C_d and wind magnitude only).")
    figs += _fig55_figures(sz, main, ref_campaign, ref_policies, out)
    if sz.matched_variant:
        say("Fig. 5.5 variant: optimized, planned without the direction uncertainty")
        mv = _study(fig55_scenario(sz, centre_y_m=centre_y, half_width_m=hw,
                                   samples=sz.dispersion_samples, policies=["optimized"],
                                   matched_uncertainty=True), "Fig. 5.5 variant", say)
        results["optimized_matched_uncertainty"] = _policy_metrics(mv.campaign.metrics["optimized"])
        notes.append("Variant (`optimized_matched_uncertainty`, not a thesis case): the optimizer "
                     "on slices planned for the uncertainty the runs draw (C_d and wind "
                     "magnitude; no wind-direction uncertainty), flown on the same draws.")
    diag["z_inf_m"] = main.z_inf_m
    diag["inflation_time_s"] = main.inflation_time_s

    # Fig. 5.3 (Cases 3 and 4: optimized, C_d and wind magnitude drawn) and the diagnostic
    say("Fig. 5.3: Cases 3 and 4, and unperturbed drops")
    spec = CampaignSpec(runs=2, seed=34, perturb=("main_drag_coefficient", "wind_magnitude_scale"))
    _, params34 = spec.draw(main.scenario.uncertainty.build(main.vehicle.main.drag_coefficient))
    hist, cases, diag["nominal_drops"], diag["nominal_drops_no_uncertainty"] = _examples(
        main, centre_y, hw, params34, others=[main.onboard["no_uncertainty"]])
    results.update(cases)
    figs.append(("Fig. 5.3: altitude vs downrange, Cases 3 and 4 (optimized)",
                 str(plot_altitude_downrange(hist, out / "figures/fig5_3_altitude_downrange.png",
                                             title="Cases 3 and 4: optimized transition")
                     .relative_to(out))))

    # Fig. 5.6: trade study; Fig. 5.4 from its N at 4 m
    results["trade_study"], configs, fig = _trade_study(sz, centre_y, hw, out, say)
    figs.append(fig)
    figs += _fig54(sz, hist, configs, out)
    return Part("dispersion", results, figs, notes, diagnostics=diag,
                seconds=time.perf_counter() - t0)
