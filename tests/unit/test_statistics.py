"""Confidence intervals of :mod:`airdrop.montecarlo.statistics` against independent
references: the Wilson interval against scipy's (``scipy.stats.binomtest(...).proportion_ci``,
method "wilson") and against its definition (the rates whose score test is exactly at ``z``);
the bootstraps against a brute-force resampling written out here with the same seeded
generator."""

import numpy as np
import pytest
from scipy import stats

from airdrop.montecarlo import bootstrap_ci, cep, paired_bootstrap_ci, wilson_interval


@pytest.mark.parametrize("k,n", [(0, 50), (1, 50), (3, 50), (9, 500), (48, 500), (250, 500),
                                 (499, 500), (500, 500), (7, 13)])
@pytest.mark.parametrize("level", [0.9, 0.95, 0.99])
def test_wilson_matches_scipy(k, n, level):
    """Same formula, same normal quantile: equal to rounding (1e-12)."""
    ref = stats.binomtest(k, n).proportion_ci(level, method="wilson")
    lo, hi = wilson_interval(k, n, level)
    assert lo == pytest.approx(ref.low, abs=1e-12)
    assert hi == pytest.approx(ref.high, abs=1e-12)


@pytest.mark.parametrize("k,n", [(1, 20), (9, 500), (150, 300), (0.3 * 250, 250)])
def test_wilson_ends_are_where_the_score_test_is_at_z(k, n):
    """Wilson's interval is the set of rates p0 with |k/n - p0| <= z sqrt(p0 (1 - p0) / n): at
    each end the score statistic equals z (1e-9); a fractional k (a fraction times n) works."""
    z = stats.norm.ppf(0.975)
    p = k / n
    for p0 in wilson_interval(k, n):
        assert abs(p - p0) / np.sqrt(p0 * (1 - p0) / n) == pytest.approx(z, rel=1e-9)


def test_wilson_edges_and_bad_level(input_error):
    assert wilson_interval(0, 0) == (0.0, 1.0)
    assert wilson_interval(0, 40)[0] == 0.0 and wilson_interval(40, 40)[1] == 1.0
    with input_error("level"):
        wilson_interval(3, 10, level=1.0)


def _brute(rows, statistic, n_boot, seed, level=0.95):
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    vals = []
    for _ in range(n_boot):
        idx = rng.integers(0, len(rows), len(rows))
        vals.append(statistic(rows[idx]))
    return np.quantile(vals, (1 - level) / 2), np.quantile(vals, (1 + level) / 2)


def test_bootstrap_equals_a_seeded_brute_force():
    rng = np.random.default_rng(1)
    xy = rng.normal(0.0, 30.0, (80, 2))

    def stat(s):
        return cep(s, (0.0, 0.0), 50)

    assert bootstrap_ci(xy, stat, n_boot=300, seed=7) == pytest.approx(
        _brute(xy, stat, 300, 7), abs=0.0)
    # a different seed resamples differently
    assert bootstrap_ci(xy, stat, n_boot=300, seed=8) != bootstrap_ci(xy, stat, n_boot=300,
                                                                      seed=7)


def test_paired_bootstrap_resamples_runs_jointly():
    """Two policies sharing each run's scatter (b = a + 2 m): the paired interval of the
    difference of means is [2, 2] exactly, and equals the brute force over joint rows;
    resampling them independently would spread it by the scatter.  Runs where either policy
    has a NaN are left out of both."""
    rng = np.random.default_rng(2)
    a = rng.normal(50.0, 20.0, 60)
    b = a + 2.0
    a[5] = np.nan
    lo, hi = paired_bootstrap_ci(a, b, lambda x, y: np.mean(y) - np.mean(x), n_boot=400, seed=3)
    assert lo == pytest.approx(2.0, abs=1e-9) and hi == pytest.approx(2.0, abs=1e-9)

    def ratio(s):
        return np.median(s[:, 1]) / np.median(s[:, 0])

    rows = np.column_stack([a, rng.normal(40.0, 20.0, 60)])
    keep = rows[np.all(np.isfinite(rows), axis=1)]
    got = paired_bootstrap_ci(rows[:, 0], rows[:, 1],
                              lambda x, y: np.median(y) / np.median(x), n_boot=400, seed=4)
    assert got == pytest.approx(_brute(keep, ratio, 400, 4), abs=0.0)
    # (N, 2) inputs reach the statistic as (M, 2) rows of each policy
    xa, xb = rng.normal(0, 10, (30, 2)), rng.normal(0, 10, (30, 2))
    lo, hi = paired_bootstrap_ci(xa, xb, lambda p, q: cep(q, (0, 0)) / cep(p, (0, 0)),
                                 n_boot=200, seed=5)
    assert lo < cep(xb, (0, 0)) / cep(xa, (0, 0)) < hi


def test_paired_bootstrap_rejects_unequal_runs(input_error):
    with input_error("b"):
        paired_bootstrap_ci(np.zeros(5), np.zeros(4), lambda x, y: 0.0)
