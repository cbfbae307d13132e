"""The reproduction's checks as data: what each requires, where its values are, its test and
how its result reads.

The issue's "Checks that must hold", the planner issue's BVP and back-propagation figures and
the learning policy's targets (docs/learning.md) are each one :class:`Check`: named values
(dotted paths into results.json's document, ``diagnostics.*`` included), the values that must
be numbers for the check to be made at all, a test on them, and templates for what we got and,
when it fails, why.  The explanations' words are in :mod:`.prose`; the functions here only pick
the sentences that apply and the numbers that fill them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

from . import prose

#: The reproduction issue's targets, shared by the thesis algorithm's rows and the learning
#: policy's.
CEP_MAX_M, ALONG_WIND_MAX_M = 25.0, 5.0
CASE7_HITS_PER_500, CASE7_CEP_MAX_M = 9, 153.0
SPLIT_POINTS, OUTSIDE_MAX, ROAD_CUT = 0.03, 0.10, 0.71
#: The learning policy's targets: CEP50 and exclusion hits cut against the thesis policy's.
CEP_CUT, HITS_CUT = 0.30, 0.50
#: 97.5 % standard normal quantile of the binomial-noise remarks (text only).
Z95 = 1.959964
#: The tag of the learning policy's rows of the thesis checks.
BEYOND = " (learning policy, beyond the thesis)"


@dataclass(frozen=True)
class Check:
    """One check.

    Attributes
    ----------
    name : str
        As shown in the report.
    requirement : str
        Template of what the check requires (usually plain text).
    values : dict
        Template field -> dotted path in the document (missing: None).
    needs : tuple of str
        Fields that must hold a number (or a non-empty table) for the check to be made.
    test : callable
        ``test(values) -> bool``: met or not.
    ours : str
        Template of what we got.
    why : str
        Template of why, shown only when the check fails.
    derive : callable, optional
        ``derive(values) -> dict`` of further template fields (formatted numbers, sentences).
    impossible : callable, optional
        ``impossible(values) -> bool``: a bound shows the requirement out of any policy's reach.
    """

    name: str
    requirement: str
    values: dict
    needs: tuple
    test: Callable
    ours: str
    why: str = ""
    derive: Callable | None = None
    impossible: Callable | None = field(default=None)


def get(tree, path):
    """The node at a dotted ``path`` of nested dicts, or None."""
    node = tree
    for part in path.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def number(v) -> bool:
    """A finite int or float (not a bool)."""
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def fmt(v, spec="{:.1f}") -> str:
    """``spec`` of ``v``, or ``n/a`` when it is not a number."""
    return spec.format(v) if number(v) else "n/a"


def _present(v) -> bool:
    return number(v) or (isinstance(v, (dict, list)) and bool(v))


def evaluate(check: Check, doc: dict) -> dict | None:
    """The check's row (check, requirement, ours, passed, why[, impossible]) or None when the
    values it needs are not in ``doc``."""
    v = {k: get(doc, p) for k, p in check.values.items()}
    if not all(_present(v[k]) for k in check.needs):
        return None
    if check.derive is not None:
        v.update(check.derive(v))
    passed = bool(check.test(v))
    row = {"check": check.name, "requirement": check.requirement.format(**v),
           "ours": check.ours.format(**v), "passed": passed,
           "why": "" if passed else check.why.format(**v)}
    if check.impossible is not None:
        row["impossible"] = bool(not passed and check.impossible(v))
    return row


def evaluate_all(results: dict, diagnostics: dict, checks=None) -> list:
    """Every check of ``checks`` (default :data:`CHECKS`) that applies, in order."""
    doc = {**results, "diagnostics": diagnostics}
    rows = (evaluate(c, doc) for c in (CHECKS if checks is None else checks))
    return [r for r in rows if r is not None]


# -- the explanations that depend on the run ------------------------------------------------------
def _join(*parts) -> str:
    return "; ".join(p for p in parts if p)


def _range(rows, key, minus=None):
    vals = [r[key] - r[minus] if minus else r[key] for r in rows]
    return min(vals), max(vals)


def _along_wind_why(v) -> dict:
    """Fig. 5.5's along-wind bias: the nominal-drop diagnostics, the reference's own bias and
    the matched-uncertainty variant, as far as the run has them."""
    nom, nom0 = v["nominal"] or [], v["nominal0"] or []
    why = ""
    if nom and nom0:
        g, g0 = _range(nom, "deploy_altitude_m", "deploy_altitude_needed_m"), \
            _range(nom0, "deploy_altitude_m", "deploy_altitude_needed_m")
        m0 = _range(nom0, "along_wind_miss_m")
        why = prose.NOT_INFLATION.format(gap0_lo=g0[0], gap0_hi=g0[1], miss0_lo=m0[0],
                                         miss0_hi=m0[1], gap_lo=g[0], gap_hi=g[1])
        if number(v["nu_error"]):
            why += prose.NO_UNCERTAINTY_RUN.format(runs=v["nu_runs"], error=v["nu_error"],
                                                   cep50=v["nu_cep50"])
    elif nom:
        g, m = _range(nom, "deploy_altitude_m", "deploy_altitude_needed_m"), \
            _range(nom, "along_wind_miss_m")
        why = prose.DECISION_BIAS.format(gap_lo=g[0], gap_hi=g[1], miss_lo=m[0], miss_hi=m[1])
    re_, oe = v["ref_error"], v["opt_ref_error"]
    if number(re_) and number(oe) and re_ * oe > 0 and abs(re_) >= 0.5 * abs(oe):
        why = _join(why, prose.EXPECTED_VALUE_BIAS.format(reference=re_, optimized=oe,
                                                          runs=v["ref_runs"]))
    if number(v["matched_error"]):
        why = _join(why, prose.MATCHED_UNCERTAINTY.format(error=v["matched_error"]))
    return {"explanation": why}


def _side(v) -> str:
    return f"{abs(v):.0f} m {'upwind' if v < 0 else 'downwind'}"


def _case7_why(v) -> dict:
    why = prose.STAND_IN_GEOMETRY
    cases = ("case5", "case6", "case7", "case8")
    if all(number(v[f"{c}_along"]) for c in cases):
        why += prose.CASE7_ALONG_WIND.format(**{c: _side(v[f"{c}_along"]) for c in cases[1:]},
                                             case5_cep=fmt(v["case5_cep"], "{:.0f}"))
    return {"rate_per_500": 500 * (v["hits"] / v["runs"]), "explanation": why}


def _spill(v, prefix="") -> str:
    o, c, a = (v[f"{prefix}outside"], v[f"{prefix}outside_crosswind"],
               v[f"{prefix}outside_along_wind"])
    if not (number(c) and number(a)):
        return ""
    return prose.SPILL.format(outside=o, crosswind=c, along=a)


def _noise(runs) -> float:
    return 100 * Z95 * math.sqrt(2 / 9 / max(runs, 1))


def _case9_why(v) -> dict:
    why = prose.CASE9_SPLIT.format(ratio=v["u1"] / max(v["u2"], 1e-9))
    if number(v["u1_nominal"]):
        why += prose.CASE9_NOMINAL.format(runs=v["runs_nominal"], u1=v["u1_nominal"])
    why += _spill(v) + prose.BINOMIAL_NOISE.format(noise=_noise(v["runs"]))
    return {"explanation": why}


def _pct(x) -> str:
    return fmt(100 * x if number(x) else math.nan, "{:.0f}")


def _roads_derive(v) -> dict:
    ci = v["opt_ci"] or [math.nan, math.nan]
    rci = v["red_ci"] or [math.nan, math.nan]
    inside = (prose.ROADS_THESIS_INSIDE.format(lo=_pct(rci[0]), hi=_pct(rci[1]))
              if number(rci[0]) and rci[0] <= 0.71 <= rci[1] else "")
    return {"ci0": fmt(ci[0]), "ci1": fmt(ci[1]), "rci0": _pct(rci[0]), "rci1": _pct(rci[1]),
            "explanation": prose.ROADS_LINE_OF_CONTROL.format(
                beyond_opt=_pct(v["beyond_opt"]), beyond_fixed=_pct(v["beyond_fixed"]))
            + inside}


def _bvp_derive(v) -> dict:
    ok, got = True, []
    for w in ("constant", "stick"):
        for s in ("mssm", "fast"):
            r = (v["bvp"].get(w) or {}).get(s) or {}
            if not r:
                continue
            ok &= (r["not_converged"] == 0 and r["mean_iterations"] <= 2.0
                   and r["mean_miss_m"] < 0.01)
            got.append(f"{w}/{s} {r['mean_iterations']:.2f} it, {r['mean_miss_m']:.1e} m")
    return {"ok": ok, "got": "; ".join(got)}


def _case7_ok(hits, runs, cep50_m) -> bool:
    return hits / runs <= CASE7_HITS_PER_500 / 500 and cep50_m <= CASE7_CEP_MAX_M


def _case9_ok(u1, u2) -> bool:
    return abs(u1 - 2 / 3) <= SPLIT_POINTS and abs(u2 - 1 / 3) <= SPLIT_POINTS


def _paths(prefix, **names) -> dict:
    return {k: f"{prefix}.{p}" for k, p in names.items()}


_D, _X, _M, _R = "dispersion", "exclusion", "multizone", "roads"

#: The thesis's checks (parts 1-6) and their learning-policy rows, in the report's order.
THESIS_CHECKS = (
    Check("Fig. 5.5: optimized vs reference",
          "optimized 50 % CEP within 15 % of the reference policy's on identical draws",
          {"o50": f"{_D}.optimized_on_reference_draws.cep50_m", "r50": f"{_D}.reference.cep50_m",
           "runs": f"{_D}.reference.runs"}, ("o50", "r50"),
          lambda v: v["o50"] <= 1.15 * v["r50"],
          "{o50:.1f} m vs {r50:.1f} m ({runs} runs, ratio {ratio:.2f})", prose.REFERENCE_GAP,
          derive=lambda v: {"ratio": v["o50"] / v["r50"]}),
    Check("Fig. 5.5: optimized 50 % CEP", "<= 25 m (thesis 19 m from 50 runs)",
          _paths(f"{_D}.optimized", cep="cep50_m", ci="cep50_ci_m", runs="runs"), ("cep",),
          lambda v: v["cep"] <= CEP_MAX_M, "{cep:.1f} m (95 % CI {ci0}-{ci1} m, {runs} runs)",
          prose.OPTIMIZED_CEP,
          derive=lambda v: dict(zip(("ci0", "ci1"), map(fmt, v["ci"] or [math.nan] * 2)))),
    Check("Fig. 5.5: along-wind bias", "optimized mean along-wind error within +-5 m",
          {"e": f"{_D}.optimized.mean_along_wind_error_m",
           "nominal": f"diagnostics.{_D}.nominal_drops",
           "nominal0": f"diagnostics.{_D}.nominal_drops_no_uncertainty",
           "nu_error": f"{_D}.optimized_no_uncertainty.mean_along_wind_error_m",
           "nu_runs": f"{_D}.optimized_no_uncertainty.runs",
           "nu_cep50": f"{_D}.optimized_no_uncertainty.cep50_m",
           "ref_error": f"{_D}.reference.mean_along_wind_error_m",
           "opt_ref_error": f"{_D}.optimized_on_reference_draws.mean_along_wind_error_m",
           "ref_runs": f"{_D}.reference.runs",
           "matched_error": f"{_D}.optimized_matched_uncertainty.mean_along_wind_error_m"},
          ("e",), lambda v: abs(v["e"]) <= ALONG_WIND_MAX_M, "{e:+.1f} m", "{explanation}",
          derive=_along_wind_why),
    Check("Table 5.1: Case 7", "hits <= 9 of 500 and 50 % CEP <= 153 m",
          {**_paths(f"{_X}.case7", hits="hits", runs="runs", cep="cep50_m"),
           "case5_cep": f"{_X}.case5.cep50_m",
           **{f"case{c}_along": f"{_X}.case{c}.mean_along_wind_error_m" for c in (5, 6, 7, 8)}},
          ("hits",), lambda v: _case7_ok(v["hits"], v["runs"], v["cep"]),
          "{hits} of {runs} ({rate_per_500:.1f} per 500), CEP {cep:.1f} m", "{explanation}",
          derive=_case7_why),
    Check("Case 9 split", "U1 within 3 points of 2/3 and U2 of 1/3",
          _paths(f"{_M}.case9", u1="u1", u2="u2", runs="runs", u1_nominal="u1_nominal_drops",
                 runs_nominal="runs_nominal_drops", outside="outside",
                 outside_crosswind="outside_crosswind", outside_along_wind="outside_along_wind"),
          ("u1",), lambda v: _case9_ok(v["u1"], v["u2"]),
          "U1 {u1:.1%}, U2 {u2:.1%} ({runs} runs)", "{explanation}", derive=_case9_why),
    Check("Case 10 outside both", "<= 10 %",
          _paths(f"{_M}.case10", outside="outside", runs="runs",
                 outside_crosswind="outside_crosswind", outside_along_wind="outside_along_wind"),
          ("outside",), lambda v: v["outside"] <= OUTSIDE_MAX, "{outside:.1%} ({runs} runs)",
          prose.CASE10_APART + "{spill}", derive=lambda v: {"spill": _spill(v)}),
    Check("Table 5.2: road median reduced by >= 71 %",
          "median distance to road reduced by >= 71 % (thesis 56 -> 16 m)",
          {"red": f"{_R}.median_reduction", "red_ci": f"{_R}.median_reduction_ci",
           **_paths(f"{_R}.fixed", f_median="median_m", f_mean="mean_m", f_max="max_m",
                    beyond_fixed="beyond_50m"),
           **_paths(f"{_R}.optimized", o_median="median_m", o_mean="mean_m", o_max="max_m",
                    opt_ci="median_ci_m", runs="runs", beyond_opt="beyond_50m")},
          ("f_median", "o_median"), lambda v: v["red"] >= ROAD_CUT,
          "{f_median:.1f} -> {o_median:.1f} m ({red:.0%}, 95 % CI {rci0}-{rci1} %; optimized "
          "median 95 % CI {ci0}-{ci1} m, {runs} runs); mean {f_mean:.1f} -> {o_mean:.1f} m, max "
          "{f_max:.0f} -> {o_max:.0f} m", "{explanation}", derive=_roads_derive),
    Check("Fig. 5.5: CEP and along-wind bias" + BEYOND,
          "50 % CEP <= 25 m, mean along-wind error within +-5 m",
          _paths("learning.fig55.uniform.learning", e="mean_along_wind_error_m", c="cep50_m",
                 runs="runs"), ("e",),
          lambda v: v["c"] <= CEP_MAX_M and abs(v["e"]) <= ALONG_WIND_MAX_M,
          "CEP {c:.1f} m, {e:+.1f} m ({runs} runs of part 7's Fig. 5.5 setup, uniform error, "
          "sensor noise)", "see part 7"),
    Check("Table 5.1: Case 7" + BEYOND, "hits <= 9 of 500 and 50 % CEP <= 153 m",
          _paths(f"{_X}.case7_learning", hits="hits", runs="runs", cep="cep50_m"), ("hits",),
          lambda v: _case7_ok(v["hits"], v["runs"], v["cep"]),
          "{hits} of {runs}, CEP {cep:.1f} m (Case 7's plan and draws)", "see part 4"),
    Check("Case 9 split" + BEYOND, "U1 within 3 points of 2/3 and U2 of 1/3",
          _paths(f"{_M}.case9", u1="learning_u1", u2="learning_u2", runs="runs"), ("u1",),
          lambda v: _case9_ok(v["u1"], v["u2"]),
          "U1 {u1:.1%}, U2 {u2:.1%} ({runs} runs; Eq. 36 on its posterior)",
          "95 % binomial noise of {runs} runs: +-{noise:.1f} points",
          derive=lambda v: {"noise": _noise(v["runs"])}),
    Check("Case 10 outside both" + BEYOND, "<= 10 %",
          _paths(f"{_M}.case10", outside="learning_outside", u1="learning_u1",
                 u2="learning_u2", runs="runs"), ("outside",),
          lambda v: v["outside"] <= OUTSIDE_MAX,
          "{outside:.1%} (U1 {u1:.1%}, U2 {u2:.1%}; {runs} runs)", "see part 5"),
    Check("Table 5.2: road median reduced by >= 71 %" + BEYOND,
          "median distance to road reduced by >= 71 %",
          {"f_median": f"{_R}.fixed.median_m",
           **_paths(f"{_R}.learning", median="median_m", mean="mean_m", max="max_m")},
          ("median", "f_median"), lambda v: v["red"] >= ROAD_CUT,
          "{f_median:.1f} -> {median:.1f} m ({red:.0%}; mean {mean:.1f} m, max {max:.0f} m)",
          "see part 6", derive=lambda v: {"red": 1.0 - v["median"] / v["f_median"]}),
    Check("Case 1 back-propagation",
          "impact mean within 10 m, covariance within 10 % (planner issue)",
          _paths("backprop.case1", mean="mean_error_m", cov="cov_rel_error"), ("mean",),
          lambda v: v["mean"] <= 10.0 and v["cov"] <= 0.10,
          "mean error {mean:.1f} m, covariance error {cov:.1%}", prose.BACKPROP_BINS),
    Check("Case 2 exclusion avoided", "fraction of validation impacts inside the zone below a "
          "quarter of the plain Gaussian's (desired: 0; tests/acceptance/test_backprop_cases.py)",
          _paths("backprop.case2", frac="exclusion_fraction",
                 base="exclusion_fraction_without_exclusion"), ("frac",),
          lambda v: v["frac"] < 0.25 * (v["base"] if v["base"] is not None else math.nan),
          "{frac:.2%} (plain Gaussian {base_text})", prose.BACKPROP_FUZZY,
          derive=lambda v: {"base_text": fmt(v["base"], "{:.1%}")}),
    Check("BVP: constant wind and wind stick",
          "MSSM and fast solver converge in <= 2 iterations, miss < 0.01 m (planner issue)",
          {"bvp": "bvp"}, ("bvp",), lambda v: v["ok"], "{got}", "see Tables 3.1-3.2 below",
          derive=_bvp_derive),
    Check("BVP: SSM with lambda = 0.3",
          "8-9 iterations on constant wind and wind stick (as the thesis's)",
          {"c": "bvp.constant.ssm.mean_iterations", "s": "bvp.stick.ssm.mean_iterations"},
          ("c", "s"), lambda v: 8.0 <= v["c"] <= 9.0 and 8.0 <= v["s"] <= 9.0,
          "{c:.2f} and {s:.2f}", "see Tables 3.1-3.2"),
    Check("BVP: 3D wind, fast solver", "non-convergence < 0.1 %, mean miss < 0.01 m (planner "
          "issue)", {"f3": "bvp.grid3d.fast", **_paths("bvp.grid3d.fast", nc="not_converged",
                                                       runs="runs", miss="mean_miss_m")},
          ("f3",), lambda v: v["rate"] < 0.001 and v["miss"] < 0.01,
          "{nc} of {runs} ({rate:.2%}), {miss:.1e} m", "see Table 3.3 below",
          derive=lambda v: {"rate": v["nc"] / max(v["runs"], 1)}),
)


# -- the learning policy's targets (part 7) -------------------------------------------------------
def _ci(v) -> str:
    return f"[{v[0]:.1f}, {v[1]:.1f}]" if isinstance(v, list) and len(v) == 2 else "n/a"


def _ci3(v) -> str:
    return f"[{v[0]:.3f}, {v[1]:.3f}]" if isinstance(v, list) and len(v) == 2 else "n/a"


def _cep_cut(v) -> dict:
    """The Fig. 5.5 CEP50 cut and, when it falls short, why from the per-drop bounds."""
    cut, bd, th = 1.0 - v["ratio"], v["bound"] or {}, v["thesis_cep"]
    out = {"cut": cut, "ci_text": _ci3(v["ci"]), "explanation": prose.NO_BOUND}
    if bd:
        room = th - bd["causal_cep50_m"]
        gain = (th - v["learning_cep"]) / room if room > 0 else math.nan
        reach = bd["causal_cep50_m"] > bd["target_cep50_m"]
        out["explanation"] = prose.ORACLE_CEP.format(
            reach=prose.OUT_OF_REACH if reach else prose.WITHIN_REACH,
            fraction=bd["causal_fraction_within_target"],
            fraction_sd=bd["causal_fraction_within_target_sd"], target=bd["target_cep50_m"],
            causal=bd["causal_cep50_m"], causal_cut=1 - bd["causal_cep50_m"] / th,
            clairvoyant=bd["clairvoyant_cep50_m"],
            clairvoyant_cut=1 - bd["clairvoyant_cep50_m"] / th, gain=gain)
    return out


def _hits_cut(v) -> dict:
    """The Table 5.1 hits cut and why it falls short, from the per-drop bound on hits."""
    h0, bt = v["h0"], v["bound"] or {}
    if not bt:
        bound = prose.NO_BOUND
    elif not h0:
        bound = prose.NO_HITS
    elif bt["causal_hits"] > (1.0 - HITS_CUT) * h0:
        bound = prose.HITS_OUT_OF_REACH.format(hits=bt["causal_hits"])
    else:
        bound = prose.HITS_WITHIN_REACH.format(hits=bt["causal_hits"])
    return {"hcut": 1.0 - v["h1"] / h0 if h0 else math.nan, "ci3": _ci3(v["ci"]),
            "ci1": _ci(v["ci"]), "bound_text": bound,
            "out_of_reach": bool(bt and h0 and bt["causal_hits"] > (1.0 - HITS_CUT) * h0)}


def _prior_row(v) -> dict:
    plain = isinstance(v["plain"], dict)
    p, q = (v["plain"] if plain else v["prior"]), v["prior"]
    extra = (f"; with the learning policies' penalty {q['cep50_ratio']:.3f} "
             f"{_ci3(q['cep50_ratio_ci'])}, hits {v['prior_hits']} against the thesis's "
             f"{v['thesis_hits']}" if plain else "")
    return {"ratio": p["cep50_ratio"], "lo": p["cep50_ratio_ci"][0],
            "on_map": " (on the thesis's map, no exclusion penalty)" if plain else "",
            "ours_text": f"{p['cep50_ratio']:.3f} {_ci3(p['cep50_ratio_ci'])}" + extra}


def _learning_checks() -> tuple:
    fc, tc = "learning.fig55.correlated", "learning.table51.correlated"
    rows = [
        Check("learning: Fig. 5.5 CEP50 cut, correlated error",
              f">= {CEP_CUT:.0%} of the thesis policy's",
              {"ratio": f"{fc}.learning_vs_thesis.cep50_ratio",
               "ci": f"{fc}.learning_vs_thesis.cep50_ratio_ci", "bound": f"{fc}.bound",
               "thesis_cep": f"{fc}.thesis.cep50_m", "learning_cep": f"{fc}.learning.cep50_m"},
              ("ratio",), lambda v: v["cut"] >= CEP_CUT, "{cut:.1%} (ratio {ratio:.3f}, 95 % "
              "{ci_text})", "{explanation}", derive=_cep_cut,
              impossible=lambda v: (v["bound"] or {}).get("causal_cep50_m", 0.0)
              > (v["bound"] or {}).get("target_cep50_m", math.inf)),
        Check("learning: Table 5.1 exclusion hits cut, correlated error",
              f">= {HITS_CUT:.0%} of the thesis policy's",
              {"h0": f"{tc}.thesis.hits", "h1": f"{tc}.learning.hits", "runs": f"{tc}.thesis.runs",
               "diff": f"{tc}.learning_vs_thesis.hits_difference",
               "ci": f"{tc}.learning_vs_thesis.hits_difference_ci", "bound": f"{tc}.bound"},
              ("h1",), lambda v: bool(v["h0"]) and v["hcut"] >= HITS_CUT,
              "{h0} -> {h1} ({hcut:.0%}; difference 95 % {ci3})",
              "{h0} -> {h1} hits of {runs}: paired difference {diff:+.0f} (95 % {ci1}); "
              "{bound_text}", derive=_hits_cut, impossible=lambda v: v["out_of_reach"])]
    for setup in ("fig55", "table51"):
        u = f"learning.{setup}.uniform"
        rows.append(Check(
            f"learning: no loss under the uniform error ({setup})",
            "CEP50 ratio learning/thesis interval reaches <= 1",
            {"ratio": f"{u}.learning_vs_thesis.cep50_ratio",
             "ci": f"{u}.learning_vs_thesis.cep50_ratio_ci", "runs": f"{u}.thesis.runs"},
            ("ratio",), lambda v: v["ci"][0] <= 1.0, "{ratio:.3f} {ci_text}",
            prose.UNIFORM_LOSS, derive=lambda v: {"ci_text": _ci3(v["ci"])}))
        for model in ("uniform", "correlated"):
            e = f"learning.{setup}.{model}"
            rows.append(Check(
                f"learning: estimation off no worse than thesis ({setup}, {model})",
                "CEP50 ratio learning_prior/thesis interval reaches <= 1{on_map}",
                {"prior": f"{e}.prior_vs_thesis", "plain": f"{e}.prior_thesis_map_vs_thesis",
                 "prior_hits": f"{e}.learning_prior.hits", "thesis_hits": f"{e}.thesis.hits",
                 "runs": f"{e}.thesis.runs"}, ("prior",), lambda v: v["lo"] <= 1.0,
                "{ours_text}", prose.PRIOR_DRIFT_MODEL, derive=_prior_row))
    return tuple(rows)


#: The learning policy's targets (docs/learning.md), after the thesis's checks.
LEARNING_CHECKS = _learning_checks()
#: Every check, in the report's order.
CHECKS = THESIS_CHECKS + LEARNING_CHECKS
