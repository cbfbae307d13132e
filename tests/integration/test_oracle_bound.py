"""The per-drop bounds of :mod:`airdrop.montecarlo.bounds`, flown for a study by
``airdrop.reproduce.oracle`` (what no transition policy can beat under the correlated wind
error, docs/learning.md).

Independent checks (the Rice and rectangle probabilities against direct sampling are in
tests/unit/test_bounds.py): the unseen
drift ``D`` (quasi-steady weights on the truth profile) against the simulator's own impacts,
whose crosswind component must move one for one with ``D`` (regression slope 1) while ``D``'s
stated std matches its spread; the bounds' ordering against policies flown on the same draws.
"""

from __future__ import annotations

import numpy as np
import pytest

from airdrop.reproduce import learning as RL
from airdrop.reproduce import oracle
from airdrop.reproduce.cases import FIG55_TARGET, FULL, fig55_scenario
from airdrop.reproduce.dispersion import nominal_drift_m
from airdrop.scenario import parse_scenario
from airdrop.study import run_study

RUNS = 300


@pytest.fixture(scope="module")
def study():
    """The Fig. 5.5 setup under the correlated error (sigma 1 m/s, L 1,000 m), fixed policy
    only (no planning), RUNS runs."""
    d = fig55_scenario(FULL, centre_y_m=FIG55_TARGET[1] - nominal_drift_m(), half_width_m=154.0,
                       samples=20_000)
    d["montecarlo"]["wind_error"] = RL._wind_error_dict(RL.models()["correlated"])
    d["montecarlo"]["policies"] = ["fixed"]
    d["montecarlo"]["runs"] = RUNS
    d["montecarlo"]["workers"] = 1
    return run_study(parse_scenario(d, "oracle test"))


@pytest.fixture(scope="module")
def window(study):
    return oracle.fly_window(study, step_m=120.0, workers=1)


def test_unseen_drift_moves_the_simulated_impacts_one_for_one(study, window):
    """Fig. 5.5 releases all lie on x = 0 with no direction draw, so the crosswind (north)
    impact is the drift of the wind error: regressed on the unseen drift ``D_x`` it has slope 1
    (the rest, ``c``, is independent of ``D`` by the kernel's Markov property).  Pooled over the
    deployments at 800 m and above, where ``D`` is largest against ``c`` (1,000 runs gave
    0.94-0.99 at every altitude, standard error 0.04-0.1), within 0.15 (~3 standard errors at
    300 runs).  ``D / s`` has unit spread within 0.1."""
    h, dep, xy, cd = window
    D, s = oracle.unseen_drift(study, dep, cd)
    x = xy[..., 0] - study.target_xy_m[0]
    k = h >= 800.0
    dx, lx = D[:, k, 0].ravel(), x[:, k].ravel()
    slope = np.cov(lx, dx)[0, 1] / np.var(dx, ddof=1)
    assert abs(slope - 1.0) < 0.15, slope
    z = (D / s[..., None]).reshape(-1)
    assert abs(np.std(z) - 1.0) < 0.1
    # more altitude under the main: more unseen drift
    assert np.all(np.diff(np.median(s, axis=0)) > 0)


def test_bounds_are_ordered_against_policies_on_the_same_draws(study, window):
    """clairvoyant <= causal bound (within the campaign's scatter) <= every fixed deployment
    altitude's CEP50 (fixed altitudes are causal policies)."""
    b = oracle.bounds(study, step_m=120.0, workers=1, reference_cep50_m=100.0, cut=0.3)
    h, dep, xy, cd = window
    miss = np.hypot(xy[..., 0] - study.target_xy_m[0], xy[..., 1] - study.target_xy_m[1])
    fixed_best = float(np.median(miss, axis=0).min())
    assert b["clairvoyant_cep50_m"] <= b["causal_cep50_m"] + 5.0
    assert b["causal_cep50_m"] < fixed_best
    assert 0.0 < b["causal_fraction_within_target"] < 1.0
    assert b["runs"] == RUNS
