"""Beyond the thesis: transition decisions that learn the wind on the way down
(docs/learning.md), judged under the thesis's uniform wind error and under errors that vary
with altitude.

Two setups, the thesis's Fig. 5.5 (constant 7 m/s wind, inverse-cost Gaussian, release range
calibrated as in :mod:`.dispersion`) and Table 5.1 (wind stick, the Case 7 exclusion plan; the
fixed policy is Case 5), each flown under two truth models on identical draws per model:

* ``uniform``: the thesis's per-drop magnitude scale / direction offset only;
* ``correlated``: the same plus per-drop u/v error profiles, exponential-kernel Gaussian
  processes in altitude (``SIGMA_MPS``, ``LENGTH_M``).

Both with the same sensor noise.  Policies: ``fixed``, ``thesis`` (the onboard optimizer),
``learning`` and ``learning_prior`` (the learning optimizer with estimation off).  The slices are
planned once per setup and reused for both models.  Differences are judged with paired
bootstrap intervals (the same runs resampled for both policies).
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from ..distributions import Region
from ..montecarlo import (cep, downwind_unit, paired_bootstrap_ci, wilson_interval,
                          wind_frame_errors)
from ..montecarlo.learning import learning_policy
from ..montecarlo.wind_error import WindErrorModel
from ..plotting import plot_campaign
from ..scenario import parse_scenario
from ..study import fly_on_study_draws, run_study
from .cases import (EXCL_RECT, EXCL_TARGET, EXCLUSION_PENALTY, FIG55_TARGET, Sizes,
                    exclusion_scenario, fig55_scenario)
from .dispersion import calibrate_half_width, nominal_drift_m
from ..outputs import write_metrics
from . import oracle
from .checks import CEP_CUT
from .part import Part

#: The correlated truth model of the comparison.
SIGMA_MPS = 1.0
LENGTH_M = 1000.0
#: Sensor noise of every policy's measurements (white, per component at 10 Hz).
VELOCITY_NOISE_MPS = 0.1
POSITION_NOISE_M = 2.0
#: Runs per campaign (full, --quick).  --quick keeps 6: the learning policy's updates cost ~5 ms
#: each at 10 Hz, and this part runs beside all the others in --quick's 3-minute budget.
RUNS = {False: 500, True: 6}
#: Planner samples (full, --quick): the benchmark's N, enough for smooth slices with
#: ``smooth_bins``; the full reproduction's 500,000 would double the part's planning time.
SAMPLES = {False: 200_000, True: 20_000}
POLICIES = ("fixed", "optimized", "learning", "learning_prior")
#: Names in results.json (``optimized`` is the thesis policy).
NAMES = {"fixed": "fixed", "optimized": "thesis", "learning": "learning",
         "learning_prior": "learning_prior"}
#: Name of the estimation-off policy flown on the thesis's map (no exclusion penalty).
PLAIN_PRIOR = "learning_prior_thesis_map"


def models() -> dict:
    kw = dict(sensor_velocity_noise_ms=VELOCITY_NOISE_MPS,
              sensor_position_noise_m=POSITION_NOISE_M)
    return {"uniform": WindErrorModel("uniform", 0.0, LENGTH_M, **kw),
            "correlated": WindErrorModel("correlated", SIGMA_MPS, LENGTH_M, **kw)}


def _wind_error_dict(m: WindErrorModel) -> dict:
    return {"model": m.model, "sigma_ms": m.sigma_ms, "length_m": m.length_m,
            "on_top_of_uniform": m.on_top_of_uniform,
            "sensor_velocity_noise_ms": m.sensor_velocity_noise_ms,
            "sensor_position_noise_m": m.sensor_position_noise_m}


def _xy(campaign, name):
    imp = campaign.impacts[name]
    return np.column_stack([imp.impact_x_m.values, imp.impact_y_m.values])


def _policy_entry(campaign, name, target, excl, downwind) -> dict:
    m = campaign.metrics[name]
    xy = _xy(campaign, name)
    along, cross = wind_frame_errors(xy - np.asarray(target), downwind)
    out = {"cep50_m": m["cep50_m"], "cep50_ci_m": list(m["cep50_ci_m"]),
           "cep90_m": m["cep90_m"], "cep90_ci_m": list(m["cep90_ci_m"]), "runs": m["runs"],
           "mean_along_wind_error_m": float(np.nanmean(along)),
           "median_abs_along_wind_m": float(np.nanmedian(np.abs(along))),
           "median_abs_crosswind_m": float(np.nanmedian(np.abs(cross)))}
    if excl is not None:
        hits = int(excl.contains(xy[:, 0], xy[:, 1]).sum())
        out["hits"] = hits
        out["hits_ci"] = list(wilson_interval(hits, m["runs"]))
    return out


def _paired(campaign, a, b, target, excl, seed) -> dict:
    """Policy ``b`` against ``a`` on the same runs: CEP50 ratio b/a with a paired bootstrap
    interval (runs resampled jointly), and the hit difference b - a."""
    xa, xb = _xy(campaign, a), _xy(campaign, b)
    ok = np.all(np.isfinite(xa), axis=1) & np.all(np.isfinite(xb), axis=1)
    t = np.asarray(target)

    def ratio(sa, sb):
        return cep(sb, t, 50) / cep(sa, t, 50)

    out = {"cep50_ratio": float(ratio(xa[ok], xb[ok])),
           "cep50_ratio_ci": list(paired_bootstrap_ci(xa, xb, ratio, seed=seed))}
    if excl is not None:
        def hit_diff(sa, sb):
            return float(excl.contains(sb[:, 0], sb[:, 1]).sum()
                         - excl.contains(sa[:, 0], sa[:, 1]).sum())
        out["hits_difference"] = hit_diff(xa[ok], xb[ok])
        out["hits_difference_ci"] = list(paired_bootstrap_ci(xa, xb, hit_diff, seed=seed))
    return out


def irreducible_floor(config_policy, z_t_m: float, z_inf_m: float, *, draws: int = 4000
                      ) -> float:
    """Std [m] of each horizontal component of the wind drift after a deployment at
    ``z_t_m + z_inf_m`` that no transition policy can see: the correlated error below the
    deployment altitude, given its value there exactly (exponential kernel continued from the
    deployment altitude; main descent at the nominal C_d).  For an isotropic Gaussian error of
    that std the 50 % CEP is ``1.1774`` times it."""
    from ..onboard.learning import LearningConfig, LearningPolicy

    c = config_policy.config
    big = LearningPolicy(LearningConfig(c.base, c.ground, c.main, 0.0, c.estimator,
                                        draws=draws, seed=c.seed + 1,
                                        grid_top_m=c.grid_top_m))
    drift = big.unseen_drift(z_t_m, z_inf_m)                              # (D, 2)
    return float(np.sqrt(np.mean(np.var(drift, axis=0))))


def _run_setup(name, scenario_of, target, excl, downwind_of, sz, out, say, seed):
    """Both truth models for one setup; the slices are planned once."""
    res, figs, diag = {}, [], {}
    slices_path = None
    tmp = tempfile.TemporaryDirectory()
    study = None
    for model_name, model in models().items():
        d = scenario_of()
        d["planner"]["samples"] = SAMPLES[sz.quick]
        d["montecarlo"]["wind_error"] = _wind_error_dict(model)
        d["montecarlo"]["policies"] = list(POLICIES)
        d["montecarlo"]["runs"] = RUNS[sz.quick]
        if slices_path is not None:
            d["onboard"] = {**d.get("onboard", {}), "slices": str(slices_path)}
        say(f"learning, {name}, {model_name}: {RUNS[sz.quick]} runs x {', '.join(POLICIES)}")
        study = run_study(parse_scenario(d, f"learning {name} {model_name}"),
                          progress=lambda stage, done=None, total=None:
                          say(f"learning {name} {model_name}: {stage}", done, total))
        if slices_path is None:
            slices_path = Path(tmp.name) / "slices.nc"
            study.slices["optimized"].save(slices_path)
        camp = study.campaign
        down = downwind_of(study)
        names = list(POLICIES)
        if d["montecarlo"].get("learning_exclusion_penalty", 0.0) > 0.0:
            # estimation off on the thesis's own map as well: the only difference from the
            # thesis policy is then the optimizer
            say(f"learning, {name}, {model_name}: estimation off on the thesis's map")
            mc = study.scenario.montecarlo
            plain = learning_policy(
                study.onboard["optimized"], study.distribution, study.vehicle,
                study.scenario.uncertainty.build(study.vehicle.main.drag_coefficient),
                mc.perturb, mc.wind_error.build(), estimate=False, draws=mc.learning_draws,
                seed=mc.seed, exclusion_penalty=0.0)
            extra = fly_on_study_draws(study, {"learning_prior": plain}, ci=True)
            camp.impacts[PLAIN_PRIOR] = extra.impacts["learning_prior"]
            camp.metrics[PLAIN_PRIOR] = extra.metrics["learning_prior"]
            names.append(PLAIN_PRIOR)
        entry = {NAMES.get(p, p): _policy_entry(camp, p, target, excl, down) for p in names}
        entry["learning_vs_thesis"] = _paired(camp, "optimized", "learning", target, excl, seed)
        entry["prior_vs_thesis"] = _paired(camp, "optimized", "learning_prior", target, excl,
                                           seed)
        entry["learning_vs_prior"] = _paired(camp, "learning_prior", "learning", target, excl,
                                             seed)
        if PLAIN_PRIOR in names:
            entry["prior_thesis_map_vs_thesis"] = _paired(camp, "optimized", PLAIN_PRIOR,
                                                          target, excl, seed)
        entry["model"] = _wind_error_dict(model)
        res[model_name] = entry
        write_metrics(study, out / f"learning_{name}_{model_name}")
        path = out / f"figures/learning_{name}_{model_name}.png"
        plot_campaign(camp, target, path, distribution=study.distribution,
                      exclusions=[excl] if excl is not None else (),
                      line_of_control=study.line_of_control,
                      policies=["optimized", "learning"],
                      title=f"{name}, {model_name} wind error: thesis (left) vs learning "
                            f"({RUNS[sz.quick]} runs)")
        figs.append((f"Learning, {name} setup, {model_name} wind error: thesis policy (left) and "
                     "learning policy (right)", str(path.relative_to(out))))
        dep = camp.impacts["learning"].transition_altitude_m.values
        diag[f"{model_name}_median_deployment_m"] = float(np.nanmedian(dep))
    # what no policy can see: the error below the deployment altitude
    lp = learning_policy(study.onboard["optimized"], study.distribution, study.vehicle,
                         study.scenario.uncertainty.build(study.vehicle.main.drag_coefficient),
                         study.scenario.montecarlo.perturb, models()["correlated"],
                         seed=seed)
    z_dep = diag["correlated_median_deployment_m"] - study.z_inf_m
    s = irreducible_floor(lp, z_dep, study.z_inf_m)
    res["correlated"]["floor"] = {
        "deployment_z_t_m": z_dep, "unseen_drift_std_m": s,
        "cep50_floor_m": 1.1774 * s,
        "note": "correlated error below the deployment altitude, known exactly at it"}
    say(f"learning, {name}: the per-drop bounds (every drop flown at every deployment "
        "altitude of the window)")
    res["correlated"]["bound"] = oracle.bounds(
        study, exclusion=EXCL_RECT if excl is not None else None,
        reference_cep50_m=res["correlated"]["thesis"]["cep50_m"], cut=CEP_CUT)
    tmp.cleanup()
    return res, figs, diag


def _fig55_downwind(study):
    return np.array([0.0, 1.0])


def _loc_downwind(study):
    return downwind_unit(study.line_of_control)


def _table51_scenario(sz: Sizes) -> dict:
    d = exclusion_scenario(sz, with_exclusion=True, policies=["fixed"])
    d["montecarlo"]["learning_exclusion_penalty"] = EXCLUSION_PENALTY
    return d


def run_learning(sz: Sizes, out: Path, say) -> Part:
    t0 = time.perf_counter()
    drift = nominal_drift_m()
    centre_y = FIG55_TARGET[1] - drift
    cal = calibrate_half_width(sz, centre_y, say)
    hw = cal["half_width_m"]
    excl = Region.rectangle(*EXCL_RECT)
    results, figs, diag = {}, [], {}
    results["fig55"], f, diag["fig55"] = _run_setup(
        "fig55", lambda: fig55_scenario(sz, centre_y_m=centre_y, half_width_m=hw,
                                        samples=SAMPLES[sz.quick]),
        FIG55_TARGET, None, _fig55_downwind, sz, out, say, 55)
    figs += f
    results["table51"], f, diag["table51"] = _run_setup(
        "table51", lambda: _table51_scenario(sz),
        EXCL_TARGET, excl, _loc_downwind, sz, out, say, 58)
    figs += f
    results["release_half_width_m"] = hw
    notes = [
        f"Truth models: `uniform` = the thesis's per-drop scale/offset (Appendix B laws of the "
        f"setup); `correlated` = the same plus u/v error profiles, exponential kernel, sigma = "
        f"{SIGMA_MPS:g} m/s, L = {LENGTH_M:g} m.  Sensors: white noise "
        f"{VELOCITY_NOISE_MPS:g} m/s per velocity component and {POSITION_NOISE_M:g} m per "
        "position component at 10 Hz, for every policy.  `thesis` = the onboard optimizer "
        "(`optimized`), `learning_prior` = the learning optimizer with estimation off.  The "
        "Fig. 5.5 setup uses the release range calibrated as in part 3; Table 5.1 the Case 7 "
        "plan (exclusion planned) with the release box about the mid-window CARP (the box "
        "this comparison was measured on; Cases 5-8 now centre it where the fixed drop lands "
        "on the target), `fixed` at 625 m.  Ratios and hit differences: paired "
        "bootstrap over the same runs.",
        f"Table 5.1 setup: the learning policies value a landing in the exclusion zone at "
        f"{-EXCLUSION_PENALTY:g} times the map's peak (`learning_exclusion_penalty` = "
        f"{EXCLUSION_PENALTY:g}; the thesis's map has 0 there), chosen before these runs on "
        "tuning campaigns of other seeds (1234, 4321; 500 runs each, correlated error) as the "
        "smallest of 0, 1, 2, 4 that halved the thesis policy's hits there (thesis 35, "
        "learning 22 / 14 / 10 for 0 / 1 / 2) at no CEP50 cost against the thesis (192 m "
        "against 193 m); `learning_prior` flies the same map, so learning against "
        "estimation off isolates what the filter learns."]
    return Part("learning", results, figs, notes, diagnostics=diag,
                seconds=time.perf_counter() - t0)


# -- the report -----------------------------------------------------------------------------------
def _ci(v):
    return f"[{v[0]:.1f}, {v[1]:.1f}]" if isinstance(v, list) and len(v) == 2 else "n/a"


def _ci2(v):
    return f"[{v[0]:.3f}, {v[1]:.3f}]" if isinstance(v, list) and len(v) == 2 else "n/a"


def render(results: dict, part) -> list:
    """The report's section on the learning comparison (markdown lines)."""
    r = results["learning"]
    L = ["## 7. Beyond the thesis: decisions that learn the wind (docs/learning.md)", ""]
    for setup, title in (("fig55", "Fig. 5.5 setup"), ("table51", "Table 5.1 setup (Case 5 "
                                                                    "fixed, Case 7 plan)")):
        L += [f"**{title}**", "",
              "| truth | policy | 50 % CEP [m] | 95 % CI | 90 % CEP [m] | hits | "
              "median abs crosswind [m] | mean along-wind [m] |",
              "|---|---|---:|---|---:|---:|---:|---:|"]
        for model in ("uniform", "correlated"):
            for pol in ("fixed", "thesis", "learning", "learning_prior", PLAIN_PRIOR):
                if pol not in r[setup][model]:
                    continue
                e = r[setup][model][pol]
                L.append(f"| {model} | {pol} | {e['cep50_m']:.1f} | {_ci(e['cep50_ci_m'])} | "
                         f"{e['cep90_m']:.1f} | {e.get('hits', '')} | "
                         f"{e['median_abs_crosswind_m']:.1f} | "
                         f"{e['mean_along_wind_error_m']:+.1f} |")
        L.append("")
        for model in ("uniform", "correlated"):
            p, q = r[setup][model]["learning_vs_thesis"], r[setup][model]["prior_vs_thesis"]
            L.append(f"- {model}: CEP50 learning/thesis {p['cep50_ratio']:.3f} "
                     f"{_ci2(p['cep50_ratio_ci'])}, estimation off/thesis "
                     f"{q['cep50_ratio']:.3f} {_ci2(q['cep50_ratio_ci'])}"
                     + (f"; hits learning - thesis {p['hits_difference']:+.0f} "
                        f"{_ci(p['hits_difference_ci'])}" if "hits_difference" in p else ""))
            lp = r[setup][model].get("learning_vs_prior")
            if lp:
                L.append(f"- {model}: learning against estimation off (same map): CEP50 ratio "
                         f"{lp['cep50_ratio']:.3f} {_ci2(lp['cep50_ratio_ci'])}"
                         + (f", hits {lp['hits_difference']:+.0f} "
                            f"{_ci(lp['hits_difference_ci'])}" if "hits_difference" in lp
                            else ""))
            pm = r[setup][model].get("prior_thesis_map_vs_thesis")
            if pm:
                L.append(f"- {model}: estimation off on the thesis's map (no penalty) / thesis: "
                         f"CEP50 {pm['cep50_ratio']:.3f} {_ci2(pm['cep50_ratio_ci'])}, hits "
                         f"{pm['hits_difference']:+.0f} {_ci(pm['hits_difference_ci'])}")
        fl = r[setup]["correlated"].get("floor")
        if fl:
            L.append(f"- unseen drift below the deployment (z_t ~ {fl['deployment_z_t_m']:.0f} m)"
                     f": {fl['unseen_drift_std_m']:.1f} m per component, CEP50 floor "
                     f"{fl['cep50_floor_m']:.1f} m")
        bd = r[setup]["correlated"].get("bound")
        if bd:
            L.append(
                f"- per-drop bounds (`reproduce.oracle`: the {bd['runs']} drops flown at every "
                f"deployment altitude of the window, every {bd['deployment_grid_m'][2]:g} m): "
                f"causal oracle (C_d, wind scale/direction and the error at the deployment "
                f"known) CEP50 >= {bd['causal_cep50_m']:.1f} m, expected fraction within the "
                f"30 % target ({bd['target_cep50_m']:.1f} m) "
                f"{bd['causal_fraction_within_target']:.1%} +- "
                f"{bd['causal_fraction_within_target_sd']:.1%}; clairvoyant (the whole "
                f"truth) CEP50 {bd['clairvoyant_cep50_m']:.1f} m"
                + (f"; hits: causal oracle {bd['causal_hits']:.2f} expected, clairvoyant "
                   f"{bd['clairvoyant_hits']}" if "causal_hits" in bd else ""))
        L.append("")
    L += [f"Choices: {n}" for n in part.notes] + [""]
    L += [f"![{c}]({p})" for c, p in part.figures] + [""]
    return L
