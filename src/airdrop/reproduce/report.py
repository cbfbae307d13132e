"""The reproduction's verdicts, checks and report.md.

A metric with a thesis value gets a verdict, ``better``, ``equal`` or ``worse``:

* a CEP or a median distance to road with a bootstrap interval: ``equal`` when the thesis value
  lies inside our 95 % interval, else ``better`` (interval below it) or ``worse``;
* a count out of runs (exclusion hits, BVP non-convergence, fraction outside the zones): the
  same with the Wilson 95 % interval of our rate against the thesis's rate;
* a zone fraction with an ideal value (2/3, 1/3, 3/4, 1/4): ``better`` when ours is closer to the
  ideal than the thesis's by more than the half-width of our 95 % interval, ``equal`` within it;
* iterations and ground miss: lower is better, ``equal`` within 5 % (or 0.01 m);
* times (other hardware), run counts and the calibrated fixed-policy CEP get none.

The checks are the issue's "Checks that must hold" and the planner issue's BVP and
back-propagation figures; each says what it requires, what we got, and, when it fails, why as
far as the run's own diagnostics show it.
"""

from __future__ import annotations

import math

from .thesis import SOURCES, THESIS, thesis_value

#: Ideal fractions of Cases 9 and 10 (the desired distribution's masses).
IDEAL = {"multizone.case9.u1": 2 / 3, "multizone.case9.u2": 1 / 3,
         "multizone.case10.u1": 0.75, "multizone.case10.u2": 0.25}
Z95 = 1.959964


def wilson(k: float, n: float) -> tuple:
    """Wilson 95 % interval of a rate k / n."""
    if n <= 0:
        return (0.0, 1.0)
    p = k / n
    d = 1 + Z95 ** 2 / n
    c = (p + Z95 ** 2 / (2 * n)) / d
    h = Z95 * math.sqrt(p * (1 - p) / n + Z95 ** 2 / (4 * n * n)) / d
    # exact ends for 0 and n (c - h is then 0 or c + h 1 only up to rounding)
    return (0.0 if k <= 0 else max(0.0, c - h), 1.0 if k >= n else min(1.0, c + h))


def _get(tree, path):
    node = tree
    for part in path.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def _leaves(tree, prefix=""):
    for k, v in tree.items():
        p = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict):
            yield from _leaves(v, p)
        else:
            yield p, v


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def verdict(path: str, results: dict) -> str | None:
    """better / equal / worse for the metric at ``path`` (None: no verdict)."""
    ours, thesis = _get(results, path), thesis_value(path)
    if not (_number(ours) and _number(thesis)):
        return None
    parent, name = path.rsplit(".", 1)
    if name in ("runs", "seconds_per_solve") or name.startswith("fixed_"):
        return None
    if path == "dispersion.fixed.cep50_m":
        return None  # calibrated to the thesis's value
    runs = _get(results, f"{parent}.runs")
    t_runs = thesis_value(f"{parent}.runs")

    def compare_interval(lo, hi, t):
        return "equal" if lo <= t <= hi else ("better" if hi < t else "worse")

    if name in ("cep50_m", "cep90_m", "median_m"):
        ci = _get(results, f"{parent}.{name[:-2]}_ci_m")
        if isinstance(ci, list) and len(ci) == 2:
            return compare_interval(ci[0], ci[1], thesis)
    if name in ("hits", "not_converged") and _number(runs) and _number(t_runs):
        lo, hi = wilson(ours, runs)
        return compare_interval(lo, hi, thesis / t_runs)
    if name == "outside" and _number(runs):
        lo, hi = wilson(ours * runs, runs)
        return compare_interval(lo, hi, thesis)
    if path in IDEAL and _number(runs):
        ideal = IDEAL[path]
        lo, hi = wilson(ours * runs, runs)
        h = 0.5 * (hi - lo)
        d_ours, d_thesis = abs(ours - ideal), abs(thesis - ideal)
        return "equal" if abs(d_ours - d_thesis) <= h else ("better" if d_ours < d_thesis
                                                            else "worse")
    tol = max(0.05 * abs(thesis), 0.01 if name == "mean_miss_m" else 0.0)
    return "equal" if abs(ours - thesis) <= tol else ("better" if ours < thesis else "worse")


def verdicts(results: dict) -> dict:
    """Dotted path -> verdict for every metric with a thesis value."""
    out = {}
    for path, _ in _leaves(THESIS):
        v = verdict(path, results)
        if v is not None:
            out[path] = v
    return out


# -- checks ---------------------------------------------------------------------------------------
#: The reproduction issue's targets, shared by the thesis algorithm's rows and the learning
#: policy's.
CEP_MAX_M, ALONG_WIND_MAX_M = 25.0, 5.0
CASE7_HITS_PER_500, CASE7_CEP_MAX_M = 9, 153.0
SPLIT_POINTS, OUTSIDE_MAX, ROAD_CUT = 0.03, 0.10, 0.71


def _case7_ok(hits, runs, cep50_m) -> bool:
    return hits / runs <= CASE7_HITS_PER_500 / 500 and cep50_m <= CASE7_CEP_MAX_M


def _case9_ok(u1, u2) -> bool:
    return abs(u1 - 2 / 3) <= SPLIT_POINTS and abs(u2 - 1 / 3) <= SPLIT_POINTS


def _learning_rows(results) -> list:
    """The same checks met by the learning policy (beyond the thesis, docs/learning.md), flown
    on the same draws as the thesis policy in parts 3-6 and 7."""
    out = []
    tag = " (learning policy, beyond the thesis)"
    lf = results.get("learning", {}).get("fig55", {}).get("uniform", {}).get("learning", {})
    if _number(lf.get("mean_along_wind_error_m")):
        e, c = lf["mean_along_wind_error_m"], lf["cep50_m"]
        out.append(_check("Fig. 5.5: CEP and along-wind bias" + tag, "50 % CEP <= 25 m, mean "
                          "along-wind error within +-5 m",
                          f"CEP {c:.1f} m, {e:+.1f} m ({lf['runs']} runs of part 7's Fig. 5.5 "
                          "setup, uniform error, sensor noise)",
                          c <= CEP_MAX_M and abs(e) <= ALONG_WIND_MAX_M,
                          "see part 7"))
    c7 = results.get("exclusion", {}).get("case7_learning", {})
    if _number(c7.get("hits")):
        out.append(_check("Table 5.1: Case 7" + tag, "hits <= 9 of 500 and 50 % CEP <= 153 m",
                          f"{c7['hits']} of {c7['runs']}, CEP {c7['cep50_m']:.1f} m (Case 7's "
                          "plan and draws)", _case7_ok(c7["hits"], c7["runs"], c7["cep50_m"]),
                          "see part 4"))
    mz = results.get("multizone", {})
    c9 = mz.get("case9", {})
    if _number(c9.get("learning_u1")):
        noise = 100 * Z95 * math.sqrt(2 / 9 / max(c9["runs"], 1))
        ok = _case9_ok(c9["learning_u1"], c9["learning_u2"])
        out.append(_check("Case 9 split" + tag, "U1 within 3 points of 2/3 and U2 of 1/3",
                          f"U1 {c9['learning_u1']:.1%}, U2 {c9['learning_u2']:.1%} "
                          f"({c9['runs']} runs; Eq. 36 on its posterior)", ok,
                          f"95 % binomial noise of {c9['runs']} runs: +-{noise:.1f} points"))
    c10 = mz.get("case10", {})
    if _number(c10.get("learning_outside")):
        out.append(_check("Case 10 outside both" + tag, "<= 10 %",
                          f"{c10['learning_outside']:.1%} (U1 {c10['learning_u1']:.1%}, U2 "
                          f"{c10['learning_u2']:.1%}; {c10['runs']} runs)",
                          c10["learning_outside"] <= OUTSIDE_MAX, "see part 5"))
    rd = results.get("roads", {})
    rl, rf = rd.get("learning", {}), rd.get("fixed", {})
    if _number(rl.get("median_m")) and _number(rf.get("median_m")):
        red = 1.0 - rl["median_m"] / rf["median_m"]
        out.append(_check("Table 5.2: road median reduced by >= 71 %" + tag,
                          "median distance to road reduced by >= 71 %",
                          f"{rf['median_m']:.1f} -> {rl['median_m']:.1f} m ({red:.0%}; mean "
                          f"{rl['mean_m']:.1f} m, max {rl['max_m']:.0f} m)", red >= ROAD_CUT,
                          "see part 6"))
    return out


def _check(name, requirement, ours, passed, why=""):
    return {"check": name, "requirement": requirement, "ours": ours,
            "passed": None if passed is None else bool(passed), "why": why if not passed else ""}


def _f(v, fmt="{:.1f}"):
    return fmt.format(v) if _number(v) else "n/a"


def checks(results: dict, diagnostics: dict) -> list:
    """The issue's checks on the results (meant for the full run; --quick reports them too)."""
    out = []
    d = results.get("dispersion", {})
    opt, ref = d.get("optimized_on_reference_draws", {}), d.get("reference", {})
    o50, r50 = opt.get("cep50_m"), ref.get("cep50_m")
    if _number(o50) and _number(r50):
        out.append(_check(
            "Fig. 5.5: optimized vs reference", "optimized 50 % CEP within 15 % of the "
            "reference policy's on identical draws",
            f"{o50:.1f} m vs {r50:.1f} m ({ref.get('runs')} runs, ratio {o50 / r50:.2f})",
            o50 <= 1.15 * r50,
            "the slices-based optimizer lands farther from the target than the brute-force "
            "policy on the same draws; see the nominal-drop diagnostic below"))
    fo = d.get("optimized", {})
    if _number(fo.get("cep50_m")):
        ci = fo.get("cep50_ci_m") or [math.nan, math.nan]
        out.append(_check("Fig. 5.5: optimized 50 % CEP", "<= 25 m (thesis 19 m from 50 runs)",
                          f"{fo['cep50_m']:.1f} m (95 % CI {_f(ci[0])}-{_f(ci[1])} m, "
                          f"{fo['runs']} runs)", fo["cep50_m"] <= CEP_MAX_M,
                          "see the along-wind bias and the nominal-drop diagnostic"))
    e = fo.get("mean_along_wind_error_m")
    if _number(e):
        nom = diagnostics.get("dispersion", {}).get("nominal_drops", [])
        nom0 = diagnostics.get("dispersion", {}).get("nominal_drops_no_uncertainty", [])
        why = ""
        if nom and nom0:
            gaps = [n["deploy_altitude_m"] - n["deploy_altitude_needed_m"] for n in nom]
            gaps0 = [n["deploy_altitude_m"] - n["deploy_altitude_needed_m"] for n in nom0]
            miss0 = [n["along_wind_miss_m"] for n in nom0]
            why = (f"not an inflation bias: on slices planned without uncertainty, unperturbed "
                   f"drops from three release points deploy {min(gaps0):+.1f} to "
                   f"{max(gaps0):+.1f} m from the altitude at which the nominal line of control "
                   f"hits the target and land {min(miss0):+.1f} to {max(miss0):+.1f} m along the "
                   "wind, so the predictor and the inflation compensation are unbiased; on the "
                   f"thesis's slices (all three uncertainties planned) they deploy "
                   f"{min(gaps):+.0f} to {max(gaps):+.0f} m low: the shift is the optimum of "
                   "the expected inverse cost under the planned uncertainty")
            nu = d.get("optimized_no_uncertainty", {})
            if _number(nu.get("mean_along_wind_error_m")):
                why += (f"; the optimizer on the slices planned without uncertainty flies the "
                        f"same {nu['runs']} draws to a mean along-wind error of "
                        f"{nu['mean_along_wind_error_m']:+.1f} m (CEP50 {nu['cep50_m']:.1f} m)")
        elif nom:
            gaps = [n["deploy_altitude_m"] - n["deploy_altitude_needed_m"] for n in nom]
            miss = [n["along_wind_miss_m"] for n in nom]
            lo, hi = min(gaps), max(gaps)
            why = (f"unperturbed drops miss too: from three release points the optimizer "
                   f"deployed the main {lo:+.0f} to {hi:+.0f} m from the altitude at which the "
                   "nominal line of control hits the target, missing by "
                   f"{min(miss):+.0f} to {max(miss):+.0f} m along the wind (so the bias is in "
                   "the decision: the z_t* it picks and its inflation compensation)")
        re_, oe = ref.get("mean_along_wind_error_m"), opt.get("mean_along_wind_error_m")
        if _number(re_) and _number(oe) and re_ * oe > 0 and abs(re_) >= 0.5 * abs(oe):
            why += (f"{'; ' if why else ''}the brute-force expected-value reference is biased "
                    f"the same way ({re_:+.1f} m against the optimizer's {oe:+.1f} m on the "
                    f"same {ref.get('runs')} draws): maximizing the "
                    "expected inverse cost when the scatter grows with the time under the main "
                    "favours lower deployments (the thesis's own remark on Fig. 5.17): "
                    "for a Gaussian of variance s^2 the optimum lies short by about "
                    "(sigma_psi^2 + sigma_w^2) d - sigma_psi^2 d / 2 for a main-canopy drift "
                    "d, i.e. ~4-5 m for d ~ 700 m with Appendix B's sigma_psi = 0.087 rad "
                    "and sigma_w = 0.05 (the crosswind and along-wind spreads grow with d; "
                    "E[cos psi] < 1 pulls the other way)")
        mv = d.get("optimized_matched_uncertainty", {}).get("mean_along_wind_error_m")
        if _number(mv):
            why += (f"{'; ' if why else ''}planned without the wind-direction uncertainty the "
                    f"Fig. 5.5 runs do not draw (the thesis plans with all three), the "
                    f"optimizer's mean along-wind error is {mv:+.1f} m")
        out.append(_check("Fig. 5.5: along-wind bias", "optimized mean along-wind error "
                          "within +-5 m", f"{e:+.1f} m", abs(e) <= ALONG_WIND_MAX_M, why))
    ex = results.get("exclusion", {})
    c7 = ex.get("case7", {})
    if _number(c7.get("hits")):
        rate = c7["hits"] / c7["runs"]
        why = ("the exclusion rectangle and the wind profile are stand-ins (the thesis gives "
               "neither), so hits and CEP depend on that geometry")
        along = {c: ex.get(c, {}).get("mean_along_wind_error_m") for c in
                 ("case5", "case6", "case7", "case8")}
        if all(_number(v) for v in along.values()):
            def side(v):
                return f"{abs(v):.0f} m {'upwind' if v < 0 else 'downwind'}"
            why += (f".  Case 7's impacts lie on average {side(along['case7'])} of the target "
                    f"(Case 6, planned without the zone: {side(along['case6'])}; Case 8, "
                    f"planned without uncertainty: {side(along['case8'])}): runs that must "
                    "avoid the zone move along the wind to one of its ends, and with "
                    "uncertainty the slices favour the upwind end (lower deployments, the "
                    "thesis's remark on Fig. 5.17); that is what raises the CEP.  The fixed "
                    f"policy (Case 5) is itself at {_f(ex['case5']['cep50_m'], '{:.0f}')} m "
                    "against the thesis's 186 m: most of every case's CEP is crosswind "
                    "scatter (the 500 m box and the wind-direction draw over the whole "
                    "drift), which no z_t changes")
        out.append(_check("Table 5.1: Case 7", "hits <= 9 of 500 and 50 % CEP <= 153 m",
                          f"{c7['hits']} of {c7['runs']} ({500 * rate:.1f} per 500), CEP "
                          f"{c7['cep50_m']:.1f} m", _case7_ok(c7["hits"], c7["runs"], c7["cep50_m"]),
                          why))
    mz = results.get("multizone", {})

    def spill(m):
        if not (_number(m.get("outside_crosswind")) and _number(m.get("outside_along_wind"))):
            return ""
        return (f"; {m['outside']:.1%} land outside both zones: "
                f"{m['outside_crosswind']:.1%} across the wind (beyond the zones' x extent, "
                f"which no z_t changes), {m['outside_along_wind']:.1%} along it (past the "
                "ends or in the gap)")

    def _nominal(m):
        if not _number(m.get("u1_nominal_drops")):
            return ""
        return (f"; with every drop nominal (no parameter drawn, {m['runs_nominal_drops']} "
                f"drops) U1 gets {m['u1_nominal_drops']:.1%}: the 2 : 1 step is blurred "
                "once in the slices (they carry the main descent's uncertainty, so phi_d "
                "falls from U1's level to U2's over ~100 m of z_t) and again in flight, where "
                "the drawn C_d, wind scale and direction move each impact after deployment, "
                "so impacts near the boundary spill from U1 into U2")

    c9 = mz.get("case9", {})
    if _number(c9.get("u1")):
        noise = 100 * Z95 * math.sqrt(2 / 9 / max(c9["runs"], 1))
        out.append(_check("Case 9 split", "U1 within 3 points of 2/3 and U2 of 1/3",
                          f"U1 {c9['u1']:.1%}, U2 {c9['u2']:.1%} ({c9['runs']} runs)",
                          _case9_ok(c9["u1"], c9["u2"]),
                          f"U1/U2 = {c9['u1'] / max(c9['u2'], 1e-9):.2f} (ideal 2): sampling "
                          "z_t* from phi_d (Eq. 36) matches the zones' masses only as well as "
                          "the slices, diffused at altitude, resolve the zones' edges"
                          + _nominal(c9) + spill(c9)
                          + f" (95 % binomial noise: +-{noise:.1f} points)"))
    c10 = mz.get("case10", {})
    if _number(c10.get("outside")):
        out.append(_check("Case 10 outside both", "<= 10 %", f"{c10['outside']:.1%} "
                          f"({c10['runs']} runs)", c10["outside"] <= OUTSIDE_MAX,
                          "the zones are smaller and apart" + spill(c10)))
    rd = results.get("roads", {})
    rf, ro = rd.get("fixed", {}), rd.get("optimized", {})
    if _number(rf.get("median_m")) and _number(ro.get("median_m")):
        red = rd["median_reduction"]
        ci = ro.get("median_ci_m") or [math.nan, math.nan]
        rci = rd.get("median_reduction_ci") or [math.nan, math.nan]
        inside = (f"; the thesis's 71 % lies inside our 95 % paired bootstrap interval of the "
                  f"reduction ({_f(100 * rci[0], '{:.0f}')}-{_f(100 * rci[1], '{:.0f}')} %)"
                  if _number(rci[0]) and rci[0] <= 0.71 <= rci[1] else "")
        out.append(_check(
            "Table 5.2: road median reduced by >= 71 %", "median distance to road reduced by "
            ">= 71 % (thesis 56 -> 16 m)",
            f"{rf['median_m']:.1f} -> {ro['median_m']:.1f} m ({red:.0%}, 95 % CI "
            f"{_f(100 * rci[0], '{:.0f}')}-{_f(100 * rci[1], '{:.0f}')} %; optimized median "
            f"95 % CI {_f(ci[0])}-{_f(ci[1])} m, {ro['runs']} runs); mean {rf['mean_m']:.1f} -> "
            f"{ro['mean_m']:.1f} m, max {rf['max_m']:.0f} -> {ro['max_m']:.0f} m",
            red >= ROAD_CUT,
            "the optimizer moves an impact only along its line of control, which the release "
            "box and the C_d, wind-scale and direction draws scatter; "
            f"{_f(100 * ro.get('beyond_50m', math.nan), '{:.0f}')} % of the optimized impacts "
            f"(fixed {_f(100 * rf.get('beyond_50m', math.nan), '{:.0f}')} %) still land more "
            "than 50 m from a road: those whose line of control crosses no road within reach, "
            "or that drift off it under the main after deployment" + inside))
    out += _learning_rows(results)
    bp = results.get("backprop", {})
    c1 = bp.get("case1", {})
    if _number(c1.get("mean_error_m")):
        out.append(_check("Case 1 back-propagation", "impact mean within 10 m, covariance "
                          "within 10 % (planner issue)", f"mean error {c1['mean_error_m']:.1f} m, "
                          f"covariance error {c1['cov_rel_error']:.1%}",
                          c1["mean_error_m"] <= 10.0 and c1["cov_rel_error"] <= 0.10,
                          "finite N and validation drops; the 60 x 60 bins of phi_xy^700"))
    c2 = bp.get("case2", {})
    if _number(c2.get("exclusion_fraction")):
        base = c2.get("exclusion_fraction_without_exclusion", math.nan)
        out.append(_check("Case 2 exclusion avoided", "fraction of validation impacts inside "
                          "the zone below a quarter of the plain Gaussian's (desired: 0; "
                          "tests/acceptance/test_backprop_cases.py)",
                          f"{c2['exclusion_fraction']:.2%} (plain Gaussian {_f(base, '{:.1%}')})",
                          c2["exclusion_fraction"] < 0.25 * base,
                          "the 60 x 60 bins blur the zone's edge (the thesis's 'fuzzy "
                          "boundary')"))
    b = results.get("bvp", {})
    if b:
        ok, got = True, []
        for w in ("constant", "stick"):
            for s in ("mssm", "fast"):
                r = b.get(w, {}).get(s, {})
                if not r:
                    continue
                ok &= r["not_converged"] == 0 and r["mean_iterations"] <= 2.0 \
                    and r["mean_miss_m"] < 0.01
                got.append(f"{w}/{s} {r['mean_iterations']:.2f} it, "
                           f"{r['mean_miss_m']:.1e} m")
        out.append(_check("BVP: constant wind and wind stick", "MSSM and fast solver converge in "
                          "<= 2 iterations, miss < 0.01 m (planner issue)", "; ".join(got), ok,
                          "see Tables 3.1-3.2 below"))
        ssm = [b.get(w, {}).get("ssm", {}).get("mean_iterations") for w in ("constant", "stick")]
        if all(_number(v) for v in ssm):
            out.append(_check("BVP: SSM with lambda = 0.3", "8-9 iterations on constant wind and "
                              "wind stick (as the thesis's)",
                              f"{ssm[0]:.2f} and {ssm[1]:.2f}",
                              all(8.0 <= v <= 9.0 for v in ssm), "see Tables 3.1-3.2"))
        f3 = b.get("grid3d", {}).get("fast", {})
        if f3:
            rate = f3["not_converged"] / max(f3["runs"], 1)
            out.append(_check("BVP: 3D wind, fast solver", "non-convergence < 0.1 %, mean miss "
                              "< 0.01 m (planner issue)",
                              f"{f3['not_converged']} of {f3['runs']} ({rate:.2%}), "
                              f"{f3['mean_miss_m']:.1e} m",
                              rate < 0.001 and f3["mean_miss_m"] < 0.01,
                              "see Table 3.3 below"))
    if results.get("learning"):
        from .learning import checks as learning_checks

        out += learning_checks(results)
    return out


# -- report.md -----------------------------------------------------------------------------
def _fmt(v):
    if isinstance(v, bool) or v is None:
        return "-" if v is None else str(v)
    if isinstance(v, int):
        return f"{v:,}"
    if isinstance(v, float):
        if not math.isfinite(v):
            return "n/a"
        a = abs(v)
        if a != 0 and (a < 0.01 or a >= 1e5):
            return f"{v:.2e}"
        return f"{v:.3f}" if a < 1 else f"{v:.1f}" if a >= 10 else f"{v:.2f}"
    if isinstance(v, list):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return str(v)


_MARK = {"better": "better", "equal": "equal", "worse": "**worse**"}


def _metric_table(results, verdict_map, prefix, keys=None, judged_only=False) -> list:
    """Rows metric | thesis | ours | verdict for the leaves under ``prefix`` (only those with
    a verdict when ``judged_only``)."""
    node = _get(results, prefix)
    if not isinstance(node, dict):
        return []
    lines = ["| metric | thesis | ours | verdict |", "|---|---:|---:|---|"]
    for path, v in _leaves(node, prefix):
        name = path.rsplit(".", 1)[1]
        if keys is not None and name not in keys:
            continue
        if judged_only and path not in verdict_map:
            continue
        t = thesis_value(path)
        lines.append(f"| `{path[len(prefix) + 1:]}` | {_fmt(t)} | {_fmt(v)} | "
                     f"{_MARK.get(verdict_map.get(path), '')} |")
    return lines


def _figures(part) -> list:
    out = []
    for caption, path in part.figures:
        out += [f"![{caption}]({path})", "", f"*{caption}*", ""]
    return out


def _sources(prefix) -> str:
    s = [f"{k}: {v}" for k, v in SOURCES.items() if k.startswith(prefix)]
    return "Thesis values: " + "; ".join(s) + "." if s else ""


def render(results: dict, parts: dict, checklist: list, verdict_map: dict, meta: dict) -> str:
    """The markdown report."""
    quick = meta.get("quick")
    L = ["# Thesis Chapter 5, rerun: `airdrop reproduce`", ""]
    mode = ("**--quick** (reduced sizes, for CI: the numbers below are not the comparison; "
            "run without --quick for it)" if quick else "full run")
    secs = ", ".join(f"{k} {v:.0f} s" for k, v in meta.get("part_seconds", {}).items())
    L += [f"airdrop {meta.get('version')}, {mode}; {meta.get('cpu_count')} CPU cores; "
          f"{meta.get('seconds', 0.0):.0f} s in all ({secs}).",
          "", "Every number below was computed by this run; `results.json` holds them with the "
          "thesis's values beside them (`thesis`), the verdicts and the checks.  Verdicts: "
          "*better*, *equal* or *worse* than the thesis (CEPs: the thesis value against our "
          "95 % bootstrap interval; counts and fractions: against our Wilson 95 % interval; "
          "see `airdrop/reproduce/report.py`).", ""]
    L += ["## Checks", "", "| check | requirement | ours | result | why (when not met) |",
          "|---|---|---|---|---|"]
    for c in checklist:
        res = {True: "met", False: "**NOT met**", None: "blocked"}[c["passed"]]
        if c.get("impossible"):
            res = "**NOT met: out of reach** (bound)"
        L.append(f"| {c['check']} | {c['requirement']} | {c['ours']} | {res} | {c['why']} |")
    if quick:
        L += ["", "(--quick: the checks are meant for the full run; with these sizes they show "
              "only that every path works.)"]
    L.append("")

    p = parts.get("backprop")
    if p:
        L += ["## 1. PDF back-propagation: Cases 1 and 2 (Fig. 5.1, 5.2)", ""]
        L += _metric_table(results, verdict_map, "backprop") + ["", _sources("backprop"), ""]
        L += [f"Choices: {n}" for n in p.notes] + [""] + _figures(p)
    p = parts.get("bvp")
    if p:
        L += ["## 2. BVP solvers: Tables 3.1-3.4", ""]
        L += ["Verdicts (every number is in the tables below):", ""]
        L += _metric_table(results, verdict_map, "bvp", judged_only=True) + [""]
        L += p.tables + ["", f"Choices: {p.notes[0]}", ""]
    p = parts.get("dispersion")
    if p:
        d = results["dispersion"]
        L += ["## 3. Dispersion reduction: Cases 3-4, Fig. 5.3-5.6", ""]
        for pol in ("fixed", "optimized", "reference", "optimized_on_reference_draws",
                    "optimized_matched_uncertainty"):
            if pol == "optimized_on_reference_draws" and d.get(pol) == d.get("optimized"):
                L += ["(The reference flew the optimizer's draws: `optimized_on_reference_draws`"
                      " is `optimized`.)", ""]
                continue
            if pol in d:
                L += [f"**{pol}**", ""]
                L += _metric_table(results, verdict_map, f"dispersion.{pol}") + [""]
        L += [_sources("dispersion"), ""]
        rel = d.get("release", {})
        L += [f"Calibration: the fixed policy's 50 % CEP predicted "
              f"{_fmt(rel.get('fixed_cep50_predicted_m'))} m for the chosen range, flown "
              f"{_fmt(d['fixed']['cep50_m'])} m.", ""]
        for c in ("case3", "case4"):
            if c in d:
                L.append(f"Case {c[-1]} (thesis: 'impacts very near the center'): miss "
                         f"{d[c]['miss_m']:.1f} m, main deployed at "
                         f"{d[c]['transition_altitude_m']:.0f} m, drawn C_d "
                         f"{d[c].get('main_drag_coefficient', math.nan):.3f} and wind scale "
                         f"{d[c].get('wind_magnitude_scale', math.nan):.3f} (a wind scale away "
                         "from 1 moves the impact after the main opens, which no z_t can undo: 7 m "
                         "per percent of scale over 100 s under the main in this 7 m/s wind).")
        L += ["", "**Fig. 5.6 trade study** (optimized policy, the Fig. 5.5 draws, unsmoothed "
              "slices as the thesis's)", "",
              "| N | Delta r [m] | 50 % CEP [m] | 90 % CEP [m] | mean along-wind error [m] |",
              "|---:|---:|---:|---:|---:|"]
        for r in d.get("trade_study", []):
            L.append(f"| {r['n']:,} | {r['dr_m']:g} | {r['cep50_m']:.1f} | {r['cep90_m']:.1f} | "
                     f"{r['mean_along_wind_error_m']:+.1f} |")
        nom = p.diagnostics.get("nominal_drops", [])
        nom0 = p.diagnostics.get("nominal_drops_no_uncertainty") or [{}] * len(nom)
        if nom:
            L += ["", "**Diagnostic: unperturbed drops under the optimizer** (z_inf = "
                  f"{p.diagnostics.get('z_inf_m', math.nan):.1f} m, inflation drift "
                  f"{p.diagnostics.get('inflation_time_s', math.nan):.2f} s), on the thesis's "
                  "slices and on slices planned without uncertainty", "",
                  "| release y [m] | needed (line of control) [m] | main deployed at [m] | "
                  "along-wind miss [m] | without uncertainty: deployed at [m] | miss [m] |",
                  "|---:|---:|---:|---:|---:|---:|"]
            for n, n0 in zip(nom, nom0):
                L.append(f"| {n['release_y_m']:.1f} | {n['deploy_altitude_needed_m']:.1f} | "
                         f"{n['deploy_altitude_m']:.1f} | {n['along_wind_miss_m']:+.1f} | "
                         f"{n0.get('deploy_altitude_m', math.nan):.1f} | "
                         f"{n0.get('along_wind_miss_m', math.nan):+.1f} |")
        L += [""] + [f"Choices: {n}" for n in p.notes] + [""] + _figures(p)
    p = parts.get("exclusion")
    if p:
        L += ["## 4. Exclusion regions: Cases 5-8 (Fig. 5.7-5.11, Table 5.1)", ""]
        L += _metric_table(results, verdict_map, "exclusion",
                           keys=("cep50_m", "hits", "runs")) + ["", _sources("exclusion"), ""]
        L += [f"Choices: {n}" for n in p.notes] + [""] + _figures(p)
    p = parts.get("multizone")
    if p:
        L += ["## 5. Multiple zones, probabilistic z_t*: Cases 9 and 10 (Fig. 5.12, 5.13)", ""]
        L += _metric_table(results, verdict_map, "multizone") + ["", _sources("multizone"), ""]
        L += ["Ideal (the desired distribution's masses): Case 9 U1 2/3, U2 1/3; Case 10 U1 "
              "3/4, U2 1/4.  `fixed_*`: the fixed 773 m comparison on the same draws.", ""]
        L += [f"Choices: {n}" for n in p.notes] + [""] + _figures(p)
    p = parts.get("roads")
    if p:
        rd = results["roads"]
        L += ["## 6. Complex drop zone on a road network: Fig. 5.14-5.17, Table 5.2", ""]
        L += ["Distance from each impact to the nearest road [m], fixed z_t = 625 m against "
              "the optimized z_t (Eq. 35), the same draws:", ""]
        L += _metric_table(results, verdict_map, "roads",
                           keys=("mean_m", "median_m", "max_m", "runs", "median_ci_m",
                                 "within_10m", "beyond_50m", "cep50_m")) + [""]
        L += [f"Reduction by the optimizer: median {rd['median_reduction']:.0%} (thesis 71 %), "
              f"mean {rd['mean_reduction']:.0%} (thesis 63 %), max "
              f"{rd['max_reduction']:.0%} (thesis 57 %); 95 % paired bootstrap interval of the "
              f"median's reduction {_fmt(rd.get('median_reduction_ci'))}.  `within_10m` / `beyond_50m`: fraction "
              "of impacts within 10 m of a road / farther than 50 m; `cep50_m`: about A (no thesis value: the optimizer aims "
              "at the roads, not at A alone).", "", _sources("roads"), ""]
        L += [f"Choices: {n}" for n in p.notes] + [""] + _figures(p)
    if parts.get("learning"):
        from .learning import render as learning_section

        L += learning_section(results, parts["learning"])
    L += ["## Files", "", "`results.json` (every metric, the thesis's values, verdicts, checks, "
          "diagnostics, choices); `figures/*.png`; per Monte Carlo case, `<case>/metrics.json` "
          "(metrics per policy and the case's scenario as `scenario_toml`, so it can be rerun "
          "with `airdrop montecarlo`) and `<case>/impacts.csv` (every run of every policy).", ""]
    return "\n".join(L)
