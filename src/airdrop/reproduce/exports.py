"""Each Monte Carlo case's data files: ``<case>/metrics.json`` (metrics per policy, the
target, the release centre and the scenario as TOML, so the case can be rerun with
``airdrop montecarlo``) and ``<case>/impacts.csv`` (one row per policy and run)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..io import write_text
from ..montecarlo import impacts_to_csv


def jsonable(v):
    """Plain JSON values: numpy scalars and arrays converted, non-finite floats as null."""
    if isinstance(v, dict):
        return {str(k): jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple, np.ndarray)):
        return [jsonable(x) for x in v]
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (np.integer, int)):
        return int(v)
    if isinstance(v, (np.floating, float)):
        return float(v) if math.isfinite(float(v)) else None
    return v


def write_case(study, folder) -> dict:
    """Write the study's metrics.json and impacts.csv into ``folder``; name -> path."""
    folder = Path(folder)
    sc = study.scenario
    meta = {"scenario": sc.name, "runs": sc.montecarlo.runs, "seed": sc.montecarlo.seed,
            "target_xy_m": study.target_xy_m, "release_centre_xy_m": study.release_centre_xy_m,
            "z_inf_m": study.z_inf_m, "inflation_time_s": study.inflation_time_s,
            "metrics": study.campaign.metrics, "seconds": study.seconds,
            "warnings": study.warnings, "scenario_toml": sc.to_toml()}
    return {"metrics": write_text(folder / "metrics.json",
                                  json.dumps(jsonable(meta), indent=2) + "\n"),
            "impacts": impacts_to_csv(study.campaign, folder / "impacts.csv")}
