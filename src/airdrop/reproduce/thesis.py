"""The thesis's published numbers that ``airdrop reproduce`` sets ours beside, with their sources.

Every value is copied from ../shared/thesis.md (the 2016 Georgia Tech thesis): Chapter 3's
Tables 3.1-3.4 (also set beside ours by ``airdrop bvp-compare``) and Chapter 5's text, figures
and tables.  ``None`` means the thesis states the
result only in words (the source string quotes them); such a metric gets no better/worse verdict.
Counts are kept as counts with the thesis's number of runs beside them, so rates can be compared
with ours whatever our number of runs.
"""

from __future__ import annotations

from .checks import get

#: Columns of Tables 3.1-3.4, in the thesis's row order.
_BVP_COLUMNS = ("runs", "not_converged", "mean_iterations", "seconds_per_solve",
                "iterations_per_s", "mean_miss_m")


def _table(**solvers) -> dict:
    return {s: dict(zip(_BVP_COLUMNS, row)) for s, row in solvers.items()}


#: Thesis Table 3.1: constant wind BVP comparison.
THESIS_TABLE_3_1 = _table(ssm=(500, 0, 8.78, 0.09, 99.66, 0.72),
                          mssm=(500, 0, 2.0, 0.10, 20.54, 0.0))
#: Thesis Table 3.2: wind stick BVP comparison.
THESIS_TABLE_3_2 = _table(ssm=(500, 0, 8.0, 0.09, 104.19, 0.79),
                          mssm=(500, 0, 2.0, 0.11, 20.18, 0.0))
#: Thesis Table 3.3: 3D wind BVP comparison.
THESIS_TABLE_3_3 = _table(ssm=(500, 17, 13.17, 0.25, 60.34, 0.85),
                          mssm=(500, 10, 4.96, 0.32, 20.96, 0.42))
#: Thesis Table 3.4: MSSM with bounds vs without bounds, 3D wind.
THESIS_TABLE_3_4 = _table(mssm=(500, 10, 4.96, 0.32, 20.96, 0.42),
                          mssm_nobounds=(500, 10, 4.18, 0.34, 14.03, 0.47))
#: The four tables in the layout of :func:`airdrop.planner.bvp_compare.compare`'s results
#: (``{wind: {solver: row}}``), for :func:`airdrop.planner.bvp_compare.format_tables`; Table
#: 3.4's MSSM with bounds is Table 3.3's.
BVP_TABLES = {"constant": THESIS_TABLE_3_1, "stick": THESIS_TABLE_3_2,
              "field3d": {**THESIS_TABLE_3_3,
                          "mssm_nobounds": THESIS_TABLE_3_4["mssm_nobounds"]}}

_BVP_KEYS = ("runs", "not_converged", "mean_iterations", "mean_miss_m", "seconds_per_solve")


def _bvp(table: dict) -> dict:
    return {s: {k: table[s][k] for k in _BVP_KEYS} for s in table}


#: Thesis values, in the layout of results.json (leaves: numbers or None).
THESIS = {
    "backprop": {
        "case1": {"mean_error_m": None, "cov_rel_error": None},
        "case2": {"mean_error_m": None, "exclusion_fraction": None},
    },
    "bvp": {
        "constant": _bvp(THESIS_TABLE_3_1),
        "stick": _bvp(THESIS_TABLE_3_2),
        "grid3d": {**_bvp(THESIS_TABLE_3_3),
                   "mssm_nobounds": _bvp(THESIS_TABLE_3_4)["mssm_nobounds"]},
    },
    "dispersion": {
        "fixed": {"cep50_m": 81.0, "runs": 50},
        "optimized": {"cep50_m": 19.0, "runs": 50},
        "reference": {"cep50_m": None},
    },
    "exclusion": {
        "case5": {"cep50_m": 186.0, "hits": 48, "runs": 500},
        "case6": {"cep50_m": 130.0, "hits": 73, "runs": 500},
        "case7": {"cep50_m": 153.0, "hits": 9, "runs": 500},
        "case8": {"cep50_m": 136.0, "hits": 23, "runs": 500},
    },
    "multizone": {
        "case9": {"u1": 202 / 300, "u2": 98 / 300, "outside": 0.0, "runs": 300,
                  "fixed_u1": 158 / 300, "fixed_u2": 142 / 300, "fixed_outside": 0.0},
        "case10": {"u1": 166 / 250, "u2": 59 / 250, "outside": 25 / 250, "runs": 250,
                   "fixed_u1": 127 / 250, "fixed_u2": 48 / 250, "fixed_outside": 0.30},
    },
    "roads": {
        "fixed": {"mean_m": 64.0, "median_m": 56.0, "max_m": 305.0, "runs": 300},
        "optimized": {"mean_m": 24.0, "median_m": 16.0, "max_m": 131.0, "runs": 300},
    },
}

#: Where each group of values comes from.
SOURCES = {
    "backprop.case1": "Fig. 5.1 and text: the impacts are 'an approximately Gaussian "
                      "distribution with a nearly identical mean and covariance to the desired "
                      "distribution' (no number given)",
    "backprop.case2": "Fig. 5.2 and text: 'strongly resembling the overall Gaussian shape and "
                      "avoidance of the exclusion region' (no number given)",
    "bvp.constant": "Table 3.1 (500 samples, C++ one sample at a time)",
    "bvp.stick": "Table 3.2",
    "bvp.grid3d": "Table 3.3 (WRF 3D wind) and Table 3.4 (MSSM without bounds)",
    "dispersion": "Fig. 5.5 and text (two sets of 50 runs, N = 500,000, Delta r = 4 m, fixed "
                  "z_t = 625 m): 50 % CEP 81 m fixed, 19 m optimized",
    "dispersion.trade_study": "Fig. 5.6 (CEP vs Delta r and N; values only as a plot)",
    "exclusion": "Table 5.1 (500 runs each)",
    "multizone.case9": "Chapter 5, 'Probabilistic z_t* Calculation': 202/300 in U1, 98/300 in "
                       "U2; fixed z_t = 773 m: 158/300 and 142/300",
    "multizone.case10": "Same section: 166/250 in U1, 59/250 in U2, the rest (25/250) outside; "
                        "fixed 773 m: 127 (50.8 %), 48 (19.2 %), 30 % outside",
    "roads": "Table 5.2 ('Monte Carlo impact statistics for complex drop zone example': mean "
             "64 / 24 m, median 56 / 16 m, maximum 305 / 131 m, fixed / optimized) and the "
             "text above it ('Complex Drop Zones': 300 runs, N = 2,000,000, p = q = 120, "
             "median reduced by 71 %, maximum by 57 %; WRF Salinas Valley wind)",
}


def thesis_value(path: str):
    """The thesis value at a dotted ``path`` of results.json, or None."""
    node = get(THESIS, path)
    return node if not isinstance(node, dict) else None


def source_of(path: str) -> str:
    """The source of the value at ``path``: the longest matching prefix of :data:`SOURCES`."""
    parts = path.split(".")
    for k in range(len(parts), 0, -1):
        key = ".".join(parts[:k])
        if key in SOURCES:
            return SOURCES[key]
    return ""
