"""Confidence intervals for campaign metrics: Wilson intervals of rates, seeded bootstraps.

* :func:`wilson_interval`: the Wilson score interval of a binomial rate ``k / n`` (exclusion
  hits, non-converged solves, fractions of impacts in a zone);
* :func:`bootstrap_ci`: the percentile bootstrap interval of any statistic of one campaign's
  rows (a CEP, a median distance to road);
* :func:`paired_bootstrap_ci`: the same for a statistic of two policies flown on the same
  draws (a CEP ratio, a hit difference), resampling the runs jointly.

Every bootstrap draws its resamples from ``numpy.random.SeedSequence(seed)``, so an interval is
reproducible from its seed, and two bootstraps with the same seed and row count resample the
same rows.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import stats

from ..errors import InputError


def wilson_interval(k: float, n: float, level: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of the rate ``k / n``.

    Parameters
    ----------
    k : float
        Successes (hits), ``0 <= k <= n``; a float is allowed (a fraction times ``n``).
    n : float
        Trials (runs); ``n <= 0`` gives ``(0, 1)``, nothing being known.
    level : float
        Confidence level in (0, 1).

    Returns
    -------
    (low, high) : tuple of float
        In [0, 1]; exactly 0 for ``k = 0`` and exactly 1 for ``k = n``.

    Notes
    -----
    With ``p = k / n`` and ``z`` the ``(1 + level) / 2`` standard normal quantile, the interval
    is ``(p + z^2 / 2n -+ z sqrt(p (1 - p) / n + z^2 / 4n^2)) / (1 + z^2 / n)`` (Wilson 1927,
    J. Am. Stat. Assoc. 22, 209).  Unlike the normal (Wald) interval it stays inside [0, 1] and
    keeps its coverage for rates near 0 or 1, such as a handful of exclusion hits in 500 runs.
    """
    if not 0.0 < level < 1.0:
        raise InputError("level", level, "must be in (0, 1)")
    if n <= 0:
        return (0.0, 1.0)
    z = float(stats.norm.ppf(0.5 + 0.5 * level))
    p = k / n
    d = 1 + z ** 2 / n
    c = (p + z ** 2 / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z ** 2 / (4 * n * n)) / d
    # exact ends for 0 and n (c - h is then 0 or c + h 1 only up to rounding)
    return (0.0 if k <= 0 else max(0.0, c - h), 1.0 if k >= n else min(1.0, c + h))


def bootstrap_ci(values, statistic, *, n_boot: int = 2000, level: float = 0.95,
                 seed: int = 0) -> tuple[float, float]:
    """Percentile bootstrap interval of ``statistic(values[idx])``, resampling rows.

    Parameters
    ----------
    values : array_like, (N, ...)
        One row per run; ``N >= 2``.
    statistic : callable
        ``statistic(rows) -> float`` on a resample of the rows (same shape as ``values``).
    n_boot : int
        Resamples.
    level : float
        Confidence level.
    seed : int
        Root of the resampling generator (``SeedSequence(seed)``).

    Returns
    -------
    (low, high) : tuple of float
        The ``(1 - level) / 2`` and ``(1 + level) / 2`` quantiles of the resampled statistic.
    """
    v = np.asarray(values)
    if v.shape[0] < 2:
        raise InputError("values", v.shape[0], "needs at least 2 rows to bootstrap")
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    draws = np.array([statistic(v[rng.integers(0, v.shape[0], v.shape[0])])
                      for _ in range(int(n_boot))])
    a = (1.0 - level) / 2.0
    return float(np.quantile(draws, a)), float(np.quantile(draws, 1.0 - a))


def _columns(x) -> np.ndarray:
    x = np.asarray(x, float)
    return x[:, None] if x.ndim == 1 else x.reshape(x.shape[0], -1)


def paired_bootstrap_ci(a, b, statistic, *, n_boot: int = 2000, level: float = 0.95,
                        seed: int = 0) -> tuple[float, float]:
    """Percentile bootstrap interval of ``statistic(a, b)`` for two policies on the same runs.

    Parameters
    ----------
    a, b : array_like, (N,) or (N, C)
        Per-run values of two policies flown on identical draws (impacts (N, 2) [m], distances
        to road (N,) [m], ...).  Runs where either holds a non-finite value are left out.
    statistic : callable
        ``statistic(a_rows, b_rows) -> float`` on one joint resample, each argument of its
        input's shape (rows resampled).
    n_boot, level, seed
        As :func:`bootstrap_ci`.

    Returns
    -------
    (low, high) : tuple of float

    Notes
    -----
    Row ``i`` of ``a`` and row ``i`` of ``b`` are the same draw (release point, parameters,
    wind), so they are resampled together: the interval then reflects the difference the
    policies make, not the scatter of the draws, which both share.  The resamples are those of
    :func:`bootstrap_ci` on the runs with the same ``seed``.
    """
    ca, cb = _columns(a), _columns(b)
    if ca.shape[0] != cb.shape[0]:
        raise InputError("b", cb.shape[0], f"must have as many runs as a ({ca.shape[0]})")
    both = np.column_stack([ca, cb])
    both = both[np.all(np.isfinite(both), axis=1)]
    k = ca.shape[1]
    flat_a, flat_b = np.ndim(a) == 1, np.ndim(b) == 1

    def joint(s):
        return statistic(s[:, 0] if flat_a else s[:, :k], s[:, k] if flat_b else s[:, k:])

    return bootstrap_ci(both, joint, n_boot=n_boot, level=level, seed=seed)


__all__ = ["wilson_interval", "bootstrap_ci", "paired_bootstrap_ci"]
