"""Despiking of ordered samples: a Hampel filter that tolerates a trend.

A sonde's samples are ordered in time (and so in altitude); a spike is a sample far from the
running median of its neighbours, "far" measured in units of the neighbours' own scatter (the
median absolute deviation, MAD).  The classic Hampel filter takes the MAD of the window's values;
on a falling sonde's altitude (a ramp of 10-25 m/s) that is the ramp's own spread and hides any
spike smaller than the window's altitude span.  Here the MAD is taken of the *residuals* from the
running median, which are zero on a straight ramp, and the series is extended past its ends by
point reflection (``2 x0 - x[k]``, ``x0`` the end value of a robust line through the first
samples, so that a spike at the end is not mirrored), which keeps a ramp straight, so the first
and last samples are judged like the others.

Hampel, F. R. (1974), *J. Amer. Stat. Assoc.* 69, 383-393; Pearson et al. (2016), "Generalized
Hampel filters", *EURASIP J. Adv. Signal Process.* 2016:87.
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import median_filter

#: Gaussian consistency factor of the MAD (MAD * 1.4826 estimates a normal sigma).
MAD_SIGMA = 1.4826


def hampel_outliers(x, half_window: int, n_sigma: float = 3.0, floor: float = 0.0) -> np.ndarray:
    """Mask of the samples of ``x`` that are spikes.

    Parameters
    ----------
    x : array_like, shape (n,)
        Ordered samples (NaN marks a missing one; missing samples are never outliers and do not
        count as neighbours).
    half_window : int
        Neighbours on each side of a sample [samples].
    n_sigma : float
        A sample is a spike when it lies more than ``n_sigma`` robust sigmas from the running
        median (3, Hampel's choice).
    floor : float
        Smallest sigma [units of ``x``]: the instrument's own noise, so that a locally perfectly
        smooth series does not turn its ordinary scatter into spikes.

    Returns
    -------
    ndarray of bool, shape (n,)
    """
    x = np.asarray(x, float)
    out = np.zeros(x.shape, bool)
    ok = np.flatnonzero(np.isfinite(x))
    w = int(half_window)
    if ok.size < 3 or w < 1:
        return out
    v = x[ok]
    w = min(w, v.size - 1)
    pad = np.concatenate([2 * _robust_end(v[:w + 1]) - v[w:0:-1], v,
                          2 * _robust_end(v[::-1][:w + 1]) - v[-2:-w - 2:-1]])
    size = 2 * w + 1
    med = median_filter(pad, size=size, mode="nearest")
    resid = pad - med
    sigma = MAD_SIGMA * median_filter(np.abs(resid), size=size, mode="nearest")
    sigma = np.maximum(sigma, floor)
    bad = np.abs(resid) > n_sigma * sigma
    out[ok] = bad[w:w + v.size]
    return out


def _robust_end(v) -> float:
    """Value at ``v[0]`` of a robust line through ``v`` (slope: median step; offset: median)."""
    if v.size < 3:
        return float(v[0])
    slope = np.median(np.diff(v))
    return float(np.median(v - slope * np.arange(v.size)))
