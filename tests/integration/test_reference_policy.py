"""The brute-force expected-value reference policy (:mod:`airdrop.montecarlo.reference`): its
yardstick against an independent simulation, the onboard optimizer's decisions against it, and
the three policies in closed loop (thesis Chapter 5, Fig. 5.5 setup in small)."""

import numpy as np
import pytest

import airdrop
from airdrop.distributions import Gaussian, ImpactDistribution, Region
from airdrop.montecarlo import CampaignSpec, ExpectedValuePolicy, run_campaign, score_candidates
from airdrop.onboard import OnboardConfig, OnboardOptimizer, OnboardPolicy, SliceTable, WindColumn
from airdrop.planner import PlannerSettings, plan

TARGET = (0.0, 1300.0)
WIND = airdrop.ConstantWind([0.0, 7.0, 0.0])
DIST = ImpactDistribution([Gaussian(TARGET, ((1e5, 0.0), (0.0, 1e5)))])
RELEASE_Y = TARGET[1] - 1016.0          # the fixed 625 m transition's nominal impact: the target
Z_INF = 130.0                           # the onboard optimizer's default z_inf
STATE_VARS = ("x_m", "y_m", "altitude_m", "vx_ms", "vy_ms", "vh_ms")


def drogue_states(offsets_m, altitudes_m):
    """(time, state) of nominal drogue descents from 4,000 m, released at ``RELEASE_Y + offset``,
    at the first sensor update at or below each altitude."""
    r = airdrop.simulate(airdrop.Release(0.0, RELEASE_Y + np.asarray(offsets_m), 4000.0),
                         airdrop.FixedAltitude(0.0), WIND, record_history=True)
    out = []
    for i in range(len(offsets_m)):
        t = r.history["time_s"].values[i]
        s = np.column_stack([r.history[v].values[i] for v in STATE_VARS])
        for alt in altitudes_m:
            row = int(np.argmax(s[:, 2] <= alt))
            out.append((float(t[row]), s[row].copy()))
    return out


@pytest.fixture(scope="module")
def onboard_config():
    slices = plan(DIST, WIND, settings=PlannerSettings(samples=200_000)).slices
    return OnboardConfig(SliceTable.from_slices(slices), WindColumn.from_wind_field(WIND))


# -- 1. the yardstick against an independent computation -----------------------------------------
def test_score_without_uncertainty_is_phi_at_the_nominal_landing():
    (_, s), = drogue_states([0.0], [2000.0])
    params = airdrop.Uncertainty.none().sample(3)           # three identical (nominal) draws
    z_t = np.array([240.0, 495.0, 870.0, 2500.0])           # 2,500 m: above the package: "now"
    scores = score_candidates(s, z_t, WIND, params, distribution=DIST, z_inf_m=Z_INF)
    hits = score_candidates(s, z_t, WIND, params, regions=[Region.rectangle(-40, 40, 1260, 1340)],
                            z_inf_m=Z_INF)
    for z, got, hit in zip(z_t, scores, hits):
        r = airdrop.simulate(airdrop.Release(s[0], s[1], s[2], velocity_ms=s[3:]),
                             airdrop.FixedAltitude(min(z + Z_INF, s[2])), WIND)
        x, y = r.impact_xy[0]
        # the same RK4 steps in the same order; only the inflation clock (t - t_deploy) is
        # formed differently, so agreement is to rounding
        np.testing.assert_allclose(got, DIST.pdf(x, y), rtol=1e-9)
        assert hit == float(abs(x) <= 40 and abs(y - 1300) <= 40)
    assert hits.tolist() == [0.0, 1.0, 0.0, 0.0]            # 495 m + z_inf = the fixed 625 m


def test_policy_window_memory_and_validation():
    ref = ExpectedValuePolicy(DIST, WIND, draws=4, candidate_step_m=40.0, z_inf_m=Z_INF)
    assert ref.candidates_m[0] == 240.0 and ref.candidates_m[-1] == 1000.0
    # the third drop starts at 300 m in drogue descent, below z_min + z_inf
    rel = airdrop.Release(0.0, [RELEASE_Y, RELEASE_Y + 150.0, 0.0], [4000.0, 4000.0, 300.0],
                          velocity_ms=[[0.0, 7.0, 0.0], [0.0, 7.0, 0.0], [0.0, 7.0, -40.0]])
    r = airdrop.simulate(rel, ref, WIND)
    dep = r.impacts.transition_altitude_m.values
    z = ref.transition_altitudes_m
    # inside the window for drops released above it; released below z_min + z_inf: at once
    assert np.all((z[:2] >= 240.0) & (z[:2] <= 1000.0))
    assert np.all(dep[:2] <= z[:2] + Z_INF + 1e-9) and np.all(dep[:2] > z[:2] + Z_INF - 6.0)
    assert z[2] == 240.0 and dep[2] == 300.0
    assert z[1] < z[0]                                      # released nearer: deploys lower
    cand, scores = ref.last_scores
    assert cand.shape == scores.shape and np.all(np.diff(cand) > 0)
    assert ref.cost["decisions"] > 0
    ref.reset()
    assert ref.transition_altitudes_m.size == 0 and ref.last_scores is None
    with pytest.raises(airdrop.InputError, match="reference.distribution"):
        ExpectedValuePolicy(DIST, WIND, regions=[Region.rectangle(0, 1, 0, 1)], z_inf_m=Z_INF)
    with pytest.raises(airdrop.InputError, match="reference.draws"):
        ExpectedValuePolicy(DIST, WIND, draws=0, z_inf_m=Z_INF)
    with pytest.raises(airdrop.InputError, match="reference.wind"):
        ExpectedValuePolicy(DIST, None, z_inf_m=Z_INF)


# -- 2. the onboard optimizer's decisions against the reference ------------------------------------
def test_onboard_decisions_score_close_to_the_reference_best(onboard_config):
    cases = drogue_states([-150.0, 0.0, 150.0], [3000.0, 1500.0])
    states = np.array([s for _, s in cases])
    ref = ExpectedValuePolicy(DIST, WIND, draws=64, candidate_step_m=20.0, z_inf_m=Z_INF)
    best = np.max(ref.score(states, ref.candidates_m), axis=1)          # one batched call
    z_on = np.array([OnboardOptimizer(onboard_config).update(t, s[:3], s[3:])
                     .transition_altitude_m for t, s in cases])
    ratio = ref.score(states, z_on[:, None])[:, 0] / best
    fixed = ref.score(states, np.full((len(states), 1), 625.0 - Z_INF))[:, 0] / best
    # Tolerance 0.98.  phi_PI is broad (sigma 316 m) and the landings of the 64 draws spread
    # ~40 m, so the expected score falls as exp(-d^2 / (2 (316^2 + 40^2))) with the distance d
    # of the mean landing from the best one: 0.98 allows d ~ 64 m.  The reference's 20 m grid
    # costs it at most ~8 m of landing (z_t -> landing ~0.77 m/m here), < 0.1 %; the onboard's
    # 4 m grid nothing; the planner's slices at N = 200,000 are noisy (5-15 % between bins), which
    # moves the smoothed arg max by a few tens of metres of landing (docs/onboard.md).  Common
    # random numbers make the ratio itself nearly noise-free.  Seen: 0.995-0.999 (onboard z_t*
    # 604 / 424 / 240 m against the reference's 640 / 460 / 260 m: 20-36 m lower, so nominally
    # ~28 m short of the target).
    assert np.all(ratio >= 0.98), ratio
    # ... and the tolerance discriminates: the fixed 625 m deployment, 110-150 m off for the
    # offset releases, fails it (seen 0.93 and 0.85)
    assert np.all(fixed[[0, 1, 4, 5]] < 0.95), fixed


# -- 3. closed loop ----------------------------------------------------------------------------
def test_closed_loop_reference_beats_fixed_and_onboard_comes_close(onboard_config):
    # Fig. 5.5 in small: 20 runs, y uniform over 340 m about the fixed policy's aim point, C_d and
    # wind magnitude perturbed.  16 draws and 1 s between decisions keep the reference at ~300
    # drop decisions x ~400 simulations (20-35 s here); 64 draws give CEP50 20.3 m, not 22.6 m.
    spec = CampaignSpec(runs=20, seed=5, release_xy_m=(0.0, RELEASE_Y),
                        release_half_width_m=(0.0, 170.0),
                        perturb=("main_drag_coefficient", "wind_magnitude_scale"))
    ref = ExpectedValuePolicy(DIST, WIND, draws=16, candidate_step_m=20.0)
    r = run_campaign({"fixed": airdrop.FixedAltitude(625.0), "reference": ref,
                      "optimized": OnboardPolicy(onboard_config)}, WIND, spec, target_xy=TARGET)
    fixed, best, opt = (r.metrics[k]["cep50_m"] for k in ("fixed", "reference", "optimized"))
    # seen: fixed 112.6 m, reference 22.6 m, optimized 29.0 m (seeds 6 and 7: 92.7 / 21.4 / 24.4
    # and 83.4 / 24.1 / 40.9 m)
    assert best < 0.5 * fixed and r.metrics["reference"]["cep50_ci_m"][1] < fixed
    # the onboard optimizer within 20 m of the reference's CEP50 (about the uncertainty's own
    # floor, ~20 m, docs/onboard.md), and closing at least 3/4 of the fixed-to-reference gap
    assert opt <= best + 20.0
    assert (fixed - opt) >= 0.75 * (fixed - best)
    for name in ("reference", "optimized"):
        assert not r.warnings[name]


@pytest.mark.slow
def test_closed_loop_hundred_runs(onboard_config):
    # The benchmark's Fig. 5.5 campaign (100 runs, seed 1) with 32 draws: ~1,500 drop decisions
    # at ~0.2 s each, 4-5 min here.  Seen: fixed 85.8 m, reference 17.3 m, optimized 23.0 m.
    # 100 runs halve the CEP's sampling noise of the 20-run test: margin 10 m instead of 20 m.
    spec = CampaignSpec(runs=100, seed=1, release_xy_m=(0.0, RELEASE_Y),
                        release_half_width_m=(0.0, 170.0),
                        perturb=("main_drag_coefficient", "wind_magnitude_scale"))
    ref = ExpectedValuePolicy(DIST, WIND, draws=32, candidate_step_m=20.0)
    r = run_campaign({"fixed": airdrop.FixedAltitude(625.0), "reference": ref,
                      "optimized": OnboardPolicy(onboard_config)}, WIND, spec, target_xy=TARGET,
                     ci=False)
    fixed, best, opt = (r.metrics[k]["cep50_m"] for k in ("fixed", "reference", "optimized"))
    assert best < 0.3 * fixed
    assert opt <= best + 10.0
    assert (fixed - opt) >= 0.75 * (fixed - best)
