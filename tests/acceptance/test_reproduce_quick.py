"""``airdrop reproduce``: the thesis's Chapter 5 rerun end to end (issue 5).

The module fixture runs ``airdrop reproduce --quick`` once (every case at reduced N and runs;
about 2-3 minutes on the 2-core machine) and the tests read its results.json, report.md and
figures.  The physics checks here are loose on purpose: with --quick's 100 runs a 50 % CEP is
known to about +-15 % and a fraction to about +-5 points (binomial, 1 sigma), so the tests ask
for the direction of each thesis result (optimized beats fixed, the exclusion-aware optimizer
hits the zone less often, U1 gets more than U2), not its size.  The sizes the issue's checks
are stated for run in the slow test at the end.
"""

import json
import math
import re
import subprocess
import sys

import pytest

#: Keys results.json must hold (issue 5), each a number.
POLICY_KEYS = ("cep50_m", "cep90_m", "mean_along_wind_error_m", "runs")
REQUIRED = (
    [f"backprop.case1.{k}" for k in ("mean_error_m", "cov_rel_error")]
    + [f"backprop.case2.{k}" for k in ("mean_error_m", "exclusion_fraction")]
    + [f"bvp.{w}.{s}.{k}" for w in ("constant", "stick", "grid3d") for s in ("ssm", "mssm", "fast")
       for k in ("runs", "not_converged", "mean_iterations", "mean_miss_m", "seconds_per_solve")]
    + [f"dispersion.{p}.{k}" for p in ("fixed", "optimized", "reference",
                                         "optimized_no_uncertainty") for k in POLICY_KEYS]
    + [f"exclusion.case{c}.{k}" for c in (5, 6, 7, 8) for k in ("cep50_m", "hits", "runs")]
    + [f"multizone.case9.{k}" for k in ("u1", "u2", "runs")]
    + [f"multizone.case10.{k}" for k in ("u1", "u2", "outside", "runs")]
    + [f"roads.{p}.{k}" for p in ("fixed", "optimized")
       for k in ("mean_m", "median_m", "max_m", "runs")]
    + ["roads.median_reduction"]
    + [f"learning.{s}.{m}.{p}.cep50_m" for s in ("fig55", "table51")
       for m in ("uniform", "correlated") for p in ("fixed", "thesis", "learning",
                                                    "learning_prior")]
    + [f"learning.{s}.correlated.bound.{k}" for s in ("fig55", "table51")
       for k in ("causal_cep50_m", "clairvoyant_cep50_m", "causal_fraction_within_target")]
    + ["learning.table51.correlated.bound.causal_hits"]
)
FIGURES = ("fig5_1_backprop_case1", "fig5_2_backprop_case2", "fig5_3_altitude_downrange",
           "fig5_4_phi_d", "fig5_5_dispersion", "fig5_5_reference", "fig5_6_trade_study",
           "fig5_7_wind_geometry", "fig5_8_case5", "fig5_9_case6", "fig5_10_case7",
           "fig5_11_case8", "fig5_12_case9", "fig5_13_case10",
           "fig5_14_roads_line_of_control", "fig5_15_roads_costmap", "fig5_16_roads_fixed",
           "fig5_17_roads_optimized")


def get(doc, path):
    node = doc
    for part in path.split("."):
        node = node[part]
    return node


def is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "airdrop.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=1200)


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce") / "out"
    r = run_cli("reproduce", "--out", out, "--quick")
    assert r.returncode == 0, r.stderr[-3000:]
    doc = json.loads((out / "results.json").read_text())
    return out, doc, (out / "report.md").read_text(), r


def test_every_metric_is_a_number(quick):
    _, doc, _, _ = quick
    missing = [k for k in REQUIRED if not is_number(get(doc, k))]
    assert not missing, missing
    for p in ("fixed", "optimized", "reference"):
        ci = get(doc, f"dispersion.{p}.cep50_ci_m")
        assert len(ci) == 2 and all(is_number(v) for v in ci) and ci[0] <= ci[1]
    rows = doc["dispersion"]["trade_study"]
    assert len(rows) == len(doc["meta"]["sizes"]["trade_points"]) >= 3
    for row in rows:
        assert {"n", "dr_m", "cep50_m", "cep90_m"} <= set(row)
        assert all(is_number(row[k]) for k in ("n", "dr_m", "cep50_m", "cep90_m"))
        assert row["cep50_m"] <= row["cep90_m"]
    r = doc["roads"]
    for p in ("fixed", "optimized"):
        assert 0 <= r[p]["median_m"] <= r[p]["max_m"] and 0 < r[p]["mean_m"] <= r[p]["max_m"]
        assert r[p]["runs"] == doc["meta"]["sizes"]["roads_runs"]
    assert r["median_reduction"] == pytest.approx(
        1 - r["optimized"]["median_m"] / r["fixed"]["median_m"])
    lo, hi = r["median_reduction_ci"]
    assert lo <= r["median_reduction"] <= hi
    assert doc["meta"]["quick"] is True


def test_thesis_values_verdicts_and_checks(quick):
    _, doc, _, _ = quick
    assert get(doc, "thesis.dispersion.optimized.cep50_m") == 19.0
    assert get(doc, "thesis.exclusion.case7.hits") == 9
    assert get(doc, "thesis.bvp.grid3d.mssm.not_converged") == 10
    assert doc["verdicts"] and set(doc["verdicts"].values()) <= {"better", "equal", "worse"}
    assert "dispersion.optimized.cep50_m" in doc["verdicts"]
    names = [c["check"] for c in doc["checks"]]
    for want in ("Fig. 5.5: optimized 50 % CEP", "Fig. 5.5: along-wind bias",
                 "Table 5.1: Case 7", "Case 9 split", "Case 10 outside both"):
        assert want in names
    for c in doc["checks"]:
        assert c["passed"] in (True, False, None)
        # a check that is not met says why
        assert c["passed"] is not False or c["why"], c
    road = [c for c in doc["checks"] if c["check"].startswith("Table 5.2")]
    assert len(road) == 2 and all(c["passed"] in (True, False) for c in road)
    # the same targets checked for the learning policy flown on the same draws
    beyond = [c["check"] for c in doc["checks"] if "learning policy, beyond" in c["check"]]
    assert len(beyond) == 5, beyond
    assert get(doc, "thesis.roads.optimized.median_m") == 16.0
    assert "roads.optimized.median_m" in doc["verdicts"]


def test_report_covers_every_case_and_its_figures_exist(quick):
    out, doc, report, _ = quick
    for text in ["Case 1", "Case 2", "Case 3", "Case 4", "Case 5", "Case 6", "Case 7",
                 "Case 8", "Case 9", "Case 10", "Table 3.1", "Table 3.2", "Table 3.3",
                 "Table 3.4", "Table 5.1", "Table 5.2", "Fig. 5.5", "Fig. 5.6", "Fig. 5.14",
                 "Fig. 5.17", "--quick"]:
        assert text in report, text
    linked = re.findall(r"!\[[^\]]*\]\(([^)]+\.png)\)", report)
    assert {f"figures/{f}.png" for f in FIGURES} <= set(linked)
    for rel in linked:
        assert (out / rel).stat().st_size > 10_000, rel
    # every stand-in the thesis leaves open is stated
    for text in ("exclusion rectangle", "U1/U2 geometry", "dropsonde", "half-width",
                 "WRF", "Kotka", "© OpenStreetMap contributors, ODbL"):
        assert text in report, text
    for case in ("fig5_5", "cases5-8", "case6", "case9", "case10", "roads"):
        m = json.loads((out / case / "metrics.json").read_text())
        assert "scenario_toml" in m and (out / case / "impacts.csv").stat().st_size > 1000


def test_physics_goes_the_thesis_way(quick):
    _, doc, _, _ = quick
    d = doc["dispersion"]
    # the release range is calibrated so that the fixed policy's CEP is the thesis's 81 m; in
    # a constant wind the calibration is exact up to rounding
    assert d["fixed"]["cep50_m"] == pytest.approx(81.0, abs=0.5)
    # Fig. 5.5 (81 -> 19 m): the optimizer must clearly win even at 100 runs, whose bootstrap
    # interval is ~+-6 m wide at ~30 m: its upper end below 60 % of the fixed CEP
    assert d["optimized"]["cep50_ci_m"][1] < 0.6 * d["fixed"]["cep50_m"]
    e = doc["exclusion"]
    # Table 5.1: the optimizer that ignores the zone reduces the CEP (186 -> 130 m) but hits
    # the zone more often than the one that plans for it (73 vs 9)
    assert e["case6"]["cep50_m"] < e["case5"]["cep50_m"]
    assert e["case7"]["hits"] <= e["case6"]["hits"]
    mz = doc["multizone"]
    for case in ("case9", "case10"):
        m = mz[case]
        assert m["u1"] + m["u2"] + m["outside"] == pytest.approx(1.0)
        # U1 is twice as dense: it must get more impacts (2/3 vs 1/3; 100 runs: +-5 points)
        assert m["u1"] > m["u2"]
    # Case 10: the optimizer cuts the impacts outside both zones (thesis 30 % -> 10 %)
    assert mz["case10"]["outside"] < mz["case10"]["fixed_outside"]
    bp = doc["backprop"]
    # 12,000 samples and 8,000 drops: the mean is known to ~3.5 m, the variances to ~2 %;
    # the 60 x 60 bins blur the rest (the planner issue's 10 m / 10 % hold at N = 100,000)
    assert bp["case1"]["mean_error_m"] < 20.0
    assert bp["case1"]["cov_rel_error"] < 0.2
    assert bp["case2"]["exclusion_fraction"] < 0.5 * bp["case2"][
        "exclusion_fraction_without_exclusion"]
    r = doc["roads"]
    # Table 5.2 (56 -> 16 m median distance to road): at --quick's 60 runs the optimizer must
    # still clearly pull the impacts onto the roads: the upper end of its median's 95 %
    # bootstrap interval below the fixed median (seen: 20 m [16-30] vs 60 m)
    assert r["optimized"]["median_ci_m"][1] < r["fixed"]["median_m"]
    assert r["optimized"]["mean_m"] < r["fixed"]["mean_m"]
    b = doc["bvp"]
    # Tables 3.1-3.2: the MSSM needs 2 iterations, the SSM with lambda = 0.3 needs 8-9
    assert b["constant"]["mssm"]["mean_iterations"] == pytest.approx(2.0)
    assert 8.0 <= b["stick"]["ssm"]["mean_iterations"] <= 9.0


def test_cli_prints_the_checks(quick):
    _, _, _, r = quick
    assert "checks" in r.stdout and "report written to" in r.stdout


def test_bad_out_is_one_line_and_exit_2(tmp_path):
    f = tmp_path / "a-file"
    f.write_text("x")
    r = run_cli("reproduce", "--out", f, "--quick")
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and "--out" in lines[0]
    assert "Traceback" not in r.stderr


def test_verdict_rules():
    """The better / equal / worse rules of airdrop.reproduce.report, on made-up numbers."""
    from airdrop.montecarlo import wilson_interval as wilson
    from airdrop.reproduce.report import verdict

    def opt(cep, lo, hi):
        return {"dispersion": {"optimized": {"cep50_m": cep, "cep50_ci_m": [lo, hi],
                                             "runs": 500}}}
    # a CEP: the thesis's 19 m against our bootstrap interval
    assert verdict("dispersion.optimized.cep50_m", opt(20.0, 17.0, 23.0)) == "equal"
    assert verdict("dispersion.optimized.cep50_m", opt(15.0, 13.0, 17.0)) == "better"
    assert verdict("dispersion.optimized.cep50_m", opt(30.0, 26.0, 34.0)) == "worse"
    # a count: 9 of 500 in the thesis, against the Wilson interval of our rate
    lo, hi = wilson(9, 500)
    assert lo < 6 / 500 < 9 / 500 < 12 / 500 < hi
    hits = {"exclusion": {"case7": {"hits": 9, "runs": 500, "cep50_m": 150.0}}}
    assert verdict("exclusion.case7.hits", hits) == "equal"
    hits["exclusion"]["case7"]["hits"] = 40
    assert verdict("exclusion.case7.hits", hits) == "worse"
    # a zone fraction, judged by its distance to the ideal 2/3 (thesis: 67.3 %)
    mz = {"multizone": {"case9": {"u1": 0.50, "u2": 0.5, "runs": 300}}}
    assert verdict("multizone.case9.u1", mz) == "worse"
    mz["multizone"]["case9"]["u1"] = 0.665
    assert verdict("multizone.case9.u1", mz) == "equal"
    # a median distance to road: the thesis's 16 m against our bootstrap interval
    road = {"roads": {"optimized": {"median_m": 17.0, "median_ci_m": [15.8, 19.9],
                                    "runs": 300}}}
    assert verdict("roads.optimized.median_m", road) == "equal"
    road["roads"]["optimized"]["median_ci_m"] = [16.5, 19.9]
    assert verdict("roads.optimized.median_m", road) == "worse"
    # no verdict: run counts, times, the calibrated fixed CEP, metrics without thesis values
    assert verdict("dispersion.fixed.cep50_m",
                   {"dispersion": {"fixed": {"cep50_m": 81.0, "runs": 500}}}) is None
    assert verdict("exclusion.case7.runs", hits) is None
    assert verdict("backprop.case1.mean_error_m",
                   {"backprop": {"case1": {"mean_error_m": 3.0}}}) is None


@pytest.mark.slow
def test_full_reproduction_meets_the_issue_checks(tmp_path):
    """The issue's checks on the full-size run (tens of minutes on 2 cores): Fig. 5.5
    optimized CEP within 15 % of the reference and <= 25 m with |mean along-wind error| <= 5 m;
    Case 7 <= 9 hits per 500 with CEP <= 153 m; Case 9 within 3 points of 2/3 and 1/3; Case 10
    outside <= 10 %; Table 5.2 median distance to road reduced by >= 71 %; the planner issue's
    BVP and back-propagation figures."""
    from airdrop.reproduce import run

    doc = run(tmp_path / "full", quick=False)
    failed = [c for c in doc["checks"] if c["passed"] is False]
    assert not failed, json.dumps(failed, indent=1)
