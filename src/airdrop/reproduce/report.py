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

The checks (:mod:`.checks`, their words in :mod:`.prose`) are the issue's "Checks that must
hold" and the planner issue's BVP and back-propagation figures; each says what it requires, what
we got, and, when it fails, why as far as the run's own diagnostics show it.
"""

from __future__ import annotations

import math

from ..montecarlo import wilson_interval
from .checks import get as _get, number as _number
from .learning import render as learning_section
from .thesis import SOURCES, THESIS, thesis_value

#: Ideal fractions of Cases 9 and 10 (the desired distribution's masses).
IDEAL = {"multizone.case9.u1": 2 / 3, "multizone.case9.u2": 1 / 3,
         "multizone.case10.u1": 0.75, "multizone.case10.u2": 0.25}


def _leaves(tree, prefix=""):
    for k, v in tree.items():
        p = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict):
            yield from _leaves(v, p)
        else:
            yield p, v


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
        lo, hi = wilson_interval(ours, runs)
        return compare_interval(lo, hi, thesis / t_runs)
    if name == "outside" and _number(runs):
        lo, hi = wilson_interval(ours * runs, runs)
        return compare_interval(lo, hi, thesis)
    if path in IDEAL and _number(runs):
        ideal = IDEAL[path]
        lo, hi = wilson_interval(ours * runs, runs)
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


def _backprop_section(results, verdict_map, p) -> list:
    """Part 1: Cases 1 and 2."""
    L = []
    L += ["## 1. PDF back-propagation: Cases 1 and 2 (Fig. 5.1, 5.2)", ""]
    L += _metric_table(results, verdict_map, "backprop") + ["", _sources("backprop"), ""]
    L += [f"Choices: {n}" for n in p.notes] + [""] + _figures(p)
    return L


def _bvp_section(results, verdict_map, p) -> list:
    """Part 2: Tables 3.1-3.4."""
    L = []
    L += ["## 2. BVP solvers: Tables 3.1-3.4", ""]
    L += ["Verdicts (every number is in the tables below):", ""]
    L += _metric_table(results, verdict_map, "bvp", judged_only=True) + [""]
    L += p.tables + ["", f"Choices: {p.notes[0]}", ""]
    return L


def _dispersion_section(results, verdict_map, p) -> list:
    """Part 3: Cases 3-4, Fig. 5.3-5.6."""
    L = []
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
    return L


def _exclusion_section(results, verdict_map, p) -> list:
    """Part 4: Cases 5-8."""
    L = []
    L += ["## 4. Exclusion regions: Cases 5-8 (Fig. 5.7-5.11, Table 5.1)", ""]
    L += _metric_table(results, verdict_map, "exclusion",
                       keys=("cep50_m", "hits", "runs")) + ["", _sources("exclusion"), ""]
    L += [f"Choices: {n}" for n in p.notes] + [""] + _figures(p)
    return L


def _multizone_section(results, verdict_map, p) -> list:
    """Part 5: Cases 9 and 10."""
    L = []
    L += ["## 5. Multiple zones, probabilistic z_t*: Cases 9 and 10 (Fig. 5.12, 5.13)", ""]
    L += _metric_table(results, verdict_map, "multizone") + ["", _sources("multizone"), ""]
    L += ["Ideal (the desired distribution's masses): Case 9 U1 2/3, U2 1/3; Case 10 U1 "
          "3/4, U2 1/4.  `fixed_*`: the fixed 773 m comparison on the same draws.", ""]
    L += [f"Choices: {n}" for n in p.notes] + [""] + _figures(p)
    return L


def _roads_section(results, verdict_map, p) -> list:
    """Part 6: Table 5.2."""
    L = []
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
    return L


def _learning_section(results, verdict_map, p) -> list:
    """Part 7: the learning policy (:func:`.learning.render`)."""
    return learning_section(results, p)


#: The report's section of each part, in the report's order.
SECTIONS = {"backprop": _backprop_section, "bvp": _bvp_section,
            "dispersion": _dispersion_section, "exclusion": _exclusion_section,
            "multizone": _multizone_section, "roads": _roads_section,
            "learning": _learning_section}


def _header(checklist: list, meta: dict) -> list:
    """The title, the run's settings and the checks table."""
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
    return L


def render(results: dict, parts: dict, checklist: list, verdict_map: dict, meta: dict) -> str:
    """The markdown report."""
    L = _header(checklist, meta)
    for name, section in SECTIONS.items():
        if parts.get(name):
            L += section(results, verdict_map, parts[name])
    L += ["## Files", "", "`results.json` (every metric, the thesis's values, verdicts, checks, "
          "diagnostics, choices); `figures/*.png`; per Monte Carlo case, `<case>/metrics.json` "
          "(metrics per policy and the case's scenario as `scenario_toml`, so it can be rerun "
          "with `airdrop montecarlo`) and `<case>/impacts.csv` (every run of every policy).", ""]
    return "\n".join(L)
