"""The Hampel despiking of the profile readers (weather/despike.py) against a brute-force
reference written from its definition: windows of 2w+1 samples, the running median, the MAD of
the residuals from it (x 1.4826, at least ``floor``), a spike beyond ``n_sigma`` of those, the
series extended past each end by point reflection about a robust line (median step, median
offset) and, beyond that, by its end values (scipy's ``mode="nearest"``).  Missing samples are
skipped.  The mutation run over the module (tools/mutation.sh readers) left 34 of its mutants
alive under the integration tests alone; this reference pins every branch."""

import numpy as np
import pytest

from airdrop.weather.despike import MAD_SIGMA, hampel_outliers


def _robust_end_ref(v):
    if len(v) < 3:
        return float(v[0])
    steps = [v[k + 1] - v[k] for k in range(len(v) - 1)]
    slope = float(np.median(steps))
    return float(np.median([v[k] - slope * k for k in range(len(v))]))


def _running(values, w, fn):
    n = len(values)
    return [fn([values[min(max(j, 0), n - 1)] for j in range(i - w, i + w + 1)])
            for i in range(n)]


def _hampel_ref(x, w, n_sigma, floor):
    x = list(map(float, x))
    idx = [i for i, v in enumerate(x) if np.isfinite(v)]
    out = [False] * len(x)
    if len(idx) < 3 or w < 1:
        return np.array(out)
    v = [x[i] for i in idx]
    w = min(w, len(v) - 1)
    head = _robust_end_ref(v[:w + 1])
    tail = _robust_end_ref(v[::-1][:w + 1])
    pad = [2 * head - v[k] for k in range(w, 0, -1)] + v + \
          [2 * tail - v[len(v) - 1 - k] for k in range(1, w + 1)]
    med = _running(pad, w, np.median)
    resid = [p - m for p, m in zip(pad, med)]
    mad = _running([abs(r) for r in resid], w, np.median)
    for k, i in enumerate(idx):
        sigma = max(MAD_SIGMA * mad[w + k], floor)
        out[i] = abs(resid[w + k]) > n_sigma * sigma
    return np.array(out)


@pytest.mark.parametrize("seed", range(12))
def test_hampel_equals_the_brute_force_definition(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 80))
    x = -rng.uniform(5, 25) * np.arange(n) + rng.normal(0, rng.uniform(0.1, 3), n)
    spikes = rng.choice(n, size=int(rng.integers(0, 1 + n // 8)), replace=False)
    x[spikes] += rng.choice([-1, 1], spikes.size) * rng.uniform(20, 400, spikes.size)
    x[rng.choice(n, size=int(rng.integers(0, 1 + n // 10)), replace=False)] = np.nan
    w = int(rng.integers(1, 15))
    n_sigma = float(rng.choice([2.0, 3.0, 4.5]))
    floor = float(rng.choice([0.0, 0.5, 10.0]))
    got = hampel_outliers(x, w, n_sigma=n_sigma, floor=floor)
    assert got.dtype == bool and got.shape == x.shape
    assert np.array_equal(got, _hampel_ref(x, w, n_sigma, floor))
    assert not got[~np.isfinite(x)].any()


def test_hampel_degenerate_inputs():
    assert not hampel_outliers([1.0, np.nan, 500.0], 3).any()      # fewer than 3 samples
    assert not hampel_outliers(np.arange(10.0), 0).any()           # no window
    x = np.zeros(30)
    x[15] = 1.0
    assert np.flatnonzero(hampel_outliers(x, 3)).tolist() == [15]  # floor 0: MAD 0 flags it
    assert not hampel_outliers(x, 3, floor=1.0).any()              # the floor absorbs it


@pytest.mark.parametrize("n, w", [(3, 5), (4, 4), (6, 40)])
def test_hampel_window_longer_than_the_series(n, w):
    rng = np.random.default_rng(n * 100 + w)
    x = -12.0 * np.arange(n) + rng.normal(0, 0.5, n)
    x[n // 2] += 300.0
    assert np.array_equal(hampel_outliers(x, w), _hampel_ref(x, w, 3.0, 0.0))
