"""Thesis Tables 3.1-3.4 (BVP method comparison), through :mod:`airdrop.planner.bvp_compare`,
with the thesis's numbers of :mod:`.thesis` beside ours (as ``airdrop bvp-compare`` prints
them)."""

from __future__ import annotations

import time

from ..planner.bvp_compare import compare, format_tables
from .cases import BVP_CHOICE, Sizes
from .part import Part
from .thesis import BVP_TABLES

#: results.json names of bvp_compare's winds (the issue calls the 3D field "grid3d").
WIND_KEYS = {"constant": "constant", "stick": "stick", "field3d": "grid3d"}
KEYS = ("runs", "not_converged", "mean_iterations", "mean_miss_m", "seconds_per_solve")


def thesis_tables(raw: dict) -> str:
    """Markdown Tables 3.1-3.4 of :func:`~airdrop.planner.bvp_compare.compare`'s results with
    the thesis's columns beside ours."""
    return format_tables(raw, BVP_TABLES)


def run_bvp(sz: Sizes, say) -> Part:
    t0 = time.perf_counter()
    say(f"BVP comparison: {sz.bvp_samples} samples x 3 winds x SSM, MSSM, fast")
    raw = compare(n=sz.bvp_samples, quick=False, repeats=1 if sz.quick else 3)
    results = {WIND_KEYS[w]: {s: {k: v[k] for k in KEYS} for s, v in solvers.items()}
               for w, solvers in raw.items()}
    return Part("bvp", results, tables=[thesis_tables(raw)], notes=[BVP_CHOICE],
                diagnostics={w: {s: {"evaluations_per_solve": v.get("evaluations_per_solve"),
                                     "left_wind": v.get("left_wind")}
                                 for s, v in solvers.items()} for w, solvers in raw.items()},
                seconds=time.perf_counter() - t0)
