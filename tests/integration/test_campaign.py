"""Closed-loop campaigns: identical draws across policies, reproducibility, and the Fig. 5.5
setup in small (the full study is the reproduction issue's)."""

import numpy as np
import pytest

import airdrop
from airdrop.distributions import Gaussian, ImpactDistribution
from airdrop.montecarlo import CampaignSpec, run_campaign
from airdrop.onboard import OnboardConfig, OnboardPolicy, SliceTable, WindColumn
from airdrop.planner import PlannerSettings, plan
from airdrop.uncertainty import normal

TARGET = (0.0, 1300.0)
WIND = airdrop.ConstantWind([0.0, 7.0, 0.0])


@pytest.fixture(scope="module")
def onboard_policy():
    dist = ImpactDistribution([Gaussian(TARGET, ((1e5, 0.0), (0.0, 1e5)))])
    # planned for the uncertainty the campaign draws (Fig. 5.5 perturbs C_d and the wind
    # magnitude, not its direction): slices that also hedge against a direction error that
    # never comes open the main ~2 m lower on average (measured: mean along-wind error -3.6 m
    # over 500 runs with all three, -1 m nominal without the direction)
    unc = airdrop.Uncertainty(wind_direction_offset_rad=normal(0.0, 0.0))
    slices = plan(dist, WIND, uncertainty=unc,
                  settings=PlannerSettings(samples=200_000, smooth_bins=2.0)).slices
    return OnboardPolicy(OnboardConfig(SliceTable.from_slices(slices),
                                       WindColumn.from_wind_field(WIND)))


def spec(**kw):
    # Fig. 5.5: release y uniform so the fixed 625 m transition misses by ~80 m; C_d and wind
    # magnitude perturbed.  Centre: the fixed policy's nominal impact is 1,016 m downwind.
    base = dict(runs=60, seed=5, release_xy_m=(0.0, TARGET[1] - 1016.0),
                release_half_width_m=(0.0, 170.0),
                perturb=("main_drag_coefficient", "wind_magnitude_scale"))
    return CampaignSpec(**{**base, **kw})


def test_policies_fly_identical_draws_and_optimized_wins(onboard_policy):
    r = run_campaign({"fixed": airdrop.FixedAltitude(625.0), "optimized": onboard_policy},
                     WIND, spec(runs=200), target_xy=TARGET, workers=2)
    a, b = r.impacts["fixed"], r.impacts["optimized"]
    for var in ("release_x_m", "release_y_m", "main_drag_coefficient", "wind_magnitude_scale",
                "wind_direction_offset_rad"):
        np.testing.assert_array_equal(a[var].values, b[var].values)
    assert np.all(a.wind_direction_offset_rad.values == 0.0)  # not perturbed in Fig. 5.5
    fixed, opt = r.metrics["fixed"], r.metrics["optimized"]
    assert 50.0 < fixed["cep50_m"] < 110.0
    # thesis Fig. 5.5: 81 m -> 19 m.  200 runs: the optimized CEP below a third of the fixed
    # one, and its bootstrap interval's upper end below half the fixed estimate
    assert opt["cep50_m"] < fixed["cep50_m"] / 3.0
    assert opt["cep50_ci_m"][1] < 0.5 * fixed["cep50_m"]
    # no systematic along-wind (east) bias: the issue's |mean error| <= 5 m.  The optimized
    # impacts scatter by ~20 m along the wind, so the mean of 200 is known to ~1.5 m; what is
    # left is the decision's own bias (inflation compensation, arg max, deployment timing)
    assert abs(opt["mean_error_east_m"]) <= 5.0, opt["mean_error_east_m"]


def test_same_seed_same_impacts():
    p = {"fixed": airdrop.FixedAltitude(625.0)}
    a = run_campaign(p, WIND, spec(runs=20), target_xy=TARGET, ci=False)
    b = run_campaign(p, WIND, spec(runs=20), target_xy=TARGET, ci=False)
    np.testing.assert_array_equal(a.impacts["fixed"].impact_y_m.values,
                                  b.impacts["fixed"].impact_y_m.values)
    c = run_campaign(p, WIND, spec(runs=20, seed=6), target_xy=TARGET, ci=False)
    assert not np.array_equal(a.impacts["fixed"].impact_y_m.values,
                              c.impacts["fixed"].impact_y_m.values)


def test_bad_spec():
    with pytest.raises(airdrop.InputError, match="montecarlo.perturb"):
        CampaignSpec(perturb=("gusts",))
    with pytest.raises(airdrop.InputError, match="montecarlo.runs"):
        CampaignSpec(runs=0)


def test_serial_equals_parallel_and_progress(onboard_policy):
    # the same chunks of runs flown in this process and in two spawned workers: identical
    # numbers, whatever the order chunks finish in
    policies = {"fixed": airdrop.FixedAltitude(625.0), "optimized": onboard_policy}
    seen = []
    kw = dict(target_xy=TARGET, ci=False, chunk_runs=7)
    a = run_campaign(policies, WIND, spec(runs=24), workers=1, **kw)
    b = run_campaign(policies, WIND, spec(runs=24), workers=2,
                     progress=lambda done, total: seen.append((done, total)), **kw)
    for name in policies:
        for var in ("impact_x_m", "impact_y_m", "transition_altitude_m", "impact_time_s"):
            np.testing.assert_array_equal(a.impacts[name][var].values,
                                          b.impacts[name][var].values)
        np.testing.assert_array_equal(a.impacts[name].run.values, np.arange(24))
        assert a.metrics[name] == b.metrics[name]
    assert [d for d, _ in seen] == sorted(d for d, _ in seen) and seen[-1] == (48, 48)
    assert len(seen) == 2 * 4                                 # 24 runs in chunks of 6-7, x 2


def test_bad_workers():
    with pytest.raises(airdrop.InputError, match="montecarlo.workers"):
        run_campaign({"fixed": airdrop.FixedAltitude(625.0)}, WIND, spec(runs=2),
                     target_xy=TARGET, workers=0)
