"""The middle of a plateau: the one tie-break of every transition-altitude optimizer.

Where several candidates share the maximum score (a uniform component of the desired impact
distribution gives a plateau of phi_d(z), thesis Case 9), the arg max of Eq. (35) is not unique;
every optimizer (the onboard engine, the learning policy, the expected-value reference policy
of :mod:`airdrop.montecarlo.reference`) then takes the middle of the tied candidates, and the
CARP search (:mod:`airdrop.planner.release_point`) the tied point nearest their centroid.
Scores within a relative :data:`PLATEAU_TOLERANCE` of the maximum count as tied.

numpy only, like the rest of :mod:`airdrop.onboard`, so that every layer can import it.
"""

from __future__ import annotations

import numpy as np

#: Relative tolerance [-] within which a score ties with the maximum: ``s >= best (1 - tol)``.
PLATEAU_TOLERANCE = 1e-12


def plateau_mask(scores, tolerance: float = PLATEAU_TOLERANCE, axis=-1):
    """Which scores tie with the maximum along ``axis`` (None: the whole array).

    Parameters
    ----------
    scores : array_like
        Scores [any unit]; NaN and -inf (not a candidate) never tie, and a row whose maximum
        is NaN or negative has no ties.
    tolerance : float
        Relative tolerance: ``scores >= max (1 - tolerance)``.
    axis : int or None

    Returns
    -------
    ndarray of bool, the shape of ``scores``.
    """
    s = np.asarray(scores, float)
    best = np.max(s, axis=axis, keepdims=True)
    return (s > -np.inf) & (s >= best * (1.0 - tolerance))


def plateau_middle(scores, tolerance: float = PLATEAU_TOLERANCE, *, upper: bool = False):
    """Index of the middle of the tied maxima along the last axis.

    Parameters
    ----------
    scores : array_like, shape (..., k)
    tolerance : float
        See :func:`plateau_mask`.
    upper : bool
        Of an even number of ties, take the upper middle (index ``n // 2`` among the ties)
        instead of the lower (``(n - 1) // 2``).

    Returns
    -------
    ndarray of int, shape (...) (an int for 1-D ``scores``).  A row with no ties (see
    :func:`plateau_mask`) gives 0.

    Examples
    --------
    >>> int(plateau_middle([0.1, 0.5, 0.5, 0.5, 0.5, 0.2]))
    2
    >>> int(plateau_middle([0.1, 0.5, 0.5, 0.5, 0.5, 0.2], upper=True))
    3
    """
    return middle_of(plateau_mask(scores, tolerance), upper=upper)


def middle_of(tie, *, upper: bool = False):
    """Index of the middle True along the last axis of a boolean ``tie`` (0 where none);
    ``upper`` as in :func:`plateau_middle`."""
    count = np.cumsum(np.asarray(tie, bool), axis=-1)
    n = count[..., -1:]
    want = n // 2 + 1 if upper else (n + 1) // 2
    best = np.argmax(count >= want, axis=-1)
    return int(best) if best.ndim == 0 else best
