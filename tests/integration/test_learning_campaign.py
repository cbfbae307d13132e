"""The learning policy in closed-loop campaigns (docs/learning.md).

* serial and 2-worker campaigns under the correlated wind error with sensor noise give identical
  impacts (every draw derives from the seed and the run number);
* with estimation off the learning optimizer does no worse than the thesis policy within the
  paired bootstrap interval, and with estimation on it beats it under the uniform error
  (slow: 96 runs);
* ``airdrop montecarlo --policy ... --wind-error correlated`` (slow).
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from typer.testing import CliRunner

import airdrop as ad
from airdrop.distributions import Gaussian, ImpactDistribution
from airdrop.montecarlo import CampaignSpec, bootstrap_ci, cep, run_campaign
from airdrop.montecarlo.learning import learning_policy
from airdrop.montecarlo.wind_error import WindErrorModel
from airdrop.onboard import OnboardConfig, OnboardPolicy, SliceTable, WindColumn
from airdrop.planner import PlannerSettings, inflation_equivalent, plan
from airdrop.uncertainty import Uncertainty

TARGET = (0.0, 1300.0)
PERTURB = ("main_drag_coefficient", "wind_magnitude_scale")


@pytest.fixture(scope="module")
def setup():
    wind = ad.ConstantWind([0.0, 7.0, 0.0])
    dist = ImpactDistribution([Gaussian(TARGET, ((1e5, 0.0), (0.0, 1e5)))])
    vehicle = ad.Vehicle()
    z_inf, t_inf = inflation_equivalent(vehicle, 750.0)
    slices = plan(dist, wind, settings=PlannerSettings(samples=20_000, smooth_bins=2.0))
    base = OnboardConfig(SliceTable.from_slices(slices.slices), WindColumn.from_wind_field(wind),
                         z_inf_m=z_inf, inflation_time_s=t_inf)
    return wind, dist, vehicle, base


def _policy(setup, model, estimate=True):
    wind, dist, vehicle, base = setup
    return learning_policy(base, dist, vehicle, Uncertainty.appendix_b(), PERTURB, model,
                           estimate=estimate, draws=32, seed=1)


def test_serial_and_two_workers_agree(setup):
    wind = setup[0]
    model = WindErrorModel(sigma_ms=1.0, length_m=800.0, sensor_velocity_noise_ms=0.1,
                           sensor_position_noise_m=2.0)
    spec = CampaignSpec(runs=2, seed=9, release_xy_m=(0.0, 284.0),
                        release_half_width_m=(0.0, 170.0), perturb=PERTURB)
    pols = {"learning": _policy(setup, model)}
    kw = dict(target_xy=TARGET, ci=False, chunk_runs=1, wind_error=model)
    a = run_campaign(pols, wind, spec, workers=1, **kw)
    b = run_campaign(pols, wind, spec, workers=2, **kw)
    for k in ("impact_x_m", "impact_y_m", "transition_altitude_m"):
        np.testing.assert_array_equal(a.impacts["learning"][k].values,
                                      b.impacts["learning"][k].values)
    assert not a.warnings["learning"]
    assert len(set(a.impacts["learning"].impact_y_m.values)) == 2


@pytest.mark.slow
def test_estimation_off_matches_the_thesis_and_learning_beats_it(setup):
    wind, dist, vehicle, base = setup
    model = WindErrorModel("uniform", sensor_velocity_noise_ms=0.1)
    spec = CampaignSpec(runs=96, seed=2, release_xy_m=(0.0, 284.0),
                        release_half_width_m=(0.0, 170.0), perturb=PERTURB)
    pols = {"thesis": OnboardPolicy(base), "prior": _policy(setup, model, estimate=False),
            "learning": _policy(setup, model)}
    r = run_campaign(pols, wind, spec, target_xy=TARGET, ci=False, workers=2, wind_error=model)
    xy = {k: np.column_stack([r.impacts[k].impact_x_m.values, r.impacts[k].impact_y_m.values])
          for k in pols}

    def ratio_ci(name):
        both = np.column_stack([xy["thesis"], xy[name]])
        return bootstrap_ci(both, lambda s: cep(s[:, 2:], TARGET) / cep(s[:, :2], TARGET),
                            seed=2)

    lo, hi = ratio_ci("prior")
    assert lo <= 1.0, (lo, hi)                   # estimation off: no worse than the thesis
    lo, hi = ratio_ci("learning")
    assert hi < 1.0, (lo, hi)                    # learning the wind scale: better


@pytest.mark.slow
def test_montecarlo_cli_policy_and_wind_error(tmp_path):
    from airdrop.cli import app

    sc = tmp_path / "s.toml"
    sc.write_text("""
name = "learn"
[wind]
kind = "constant"
velocity_ms = [0.0, 7.0, 0.0]
[planner]
samples = 20000
smooth_bins = 2.0
[planner.distribution]
purpose = "inverse_cost"
components = [{kind = "gaussian", mean_m = [0.0, 1300.0], covariance_m2 = [[1e5, 0.0], [0.0, 1e5]]}]
[montecarlo]
runs = 6
seed = 4
workers = 1
perturb = ["main_drag_coefficient", "wind_magnitude_scale"]
wind_error = {model = "uniform", sigma_ms = 0.8, length_m = 600.0, sensor_velocity_noise_ms = 0.1}
""")
    out = tmp_path / "out"
    r = CliRunner().invoke(app, ["montecarlo", str(sc), "-o", str(out), "--no-figures",
                                 "--policy", "fixed", "--policy", "learning",
                                 "--wind-error", "correlated"])
    assert r.exit_code == 0, r.output
    m = json.loads((out / "metrics.json").read_text())
    text = json.dumps(m)
    assert "learning" in text and "fixed" in text
    bad = subprocess.run([sys.executable, "-m", "airdrop.cli", "montecarlo", str(sc), "-o",
                          str(out), "--policy", "lerning"], capture_output=True, text=True)
    assert bad.returncode == 2 and "error: --policy" in bad.stderr + bad.stdout
    assert "Traceback" not in bad.stderr
