"""Wind profiles from measured samples: cleaning, sorting, averaging repeated altitudes.

A sonde or a radiosonde reports winds at the altitudes it passed, not on a grid.  Every reader
of measured profiles ends here: samples with a missing component are dropped, the rest sorted
by altitude, and samples at the same altitude averaged, which gives the strictly increasing
levels :class:`~airdrop.wind.WindProfile` needs.
"""

from __future__ import annotations

import numpy as np

from ..wind import WindProfile
from .checks import MAX_GROUND_GAP_M, altitude_reach, some_valid


class MeasuredProfile(WindProfile):
    """A :class:`~airdrop.wind.WindProfile` that remembers where it came from.

    Attributes
    ----------
    source : dict
        What was read: ``kind``, ``path`` and reader-specific entries (launch time, station...).
    track : xarray.Dataset or None
        The sonde's drift track (``time_s`` since launch, ``latitude_deg``, ``longitude_deg``,
        ``altitude_m``) for dropsondes; ``None`` otherwise.
    """

    def __init__(self, altitude_m, north_ms, east_ms, up_ms=None, out_of_bounds="error",
                 source=None, track=None):
        super().__init__(altitude_m, north_ms, east_ms, up_ms, out_of_bounds)
        self.source = dict(source or {})
        self.track = track


def profile_from_samples(name, altitude_m, north_ms, east_ms, up_ms=None, *, source=None,
                         track=None, out_of_bounds="error", drop_altitude_m=None,
                         max_ground_gap_m=MAX_GROUND_GAP_M,
                         bin_m: float = 0.0) -> MeasuredProfile:
    """Build a profile from scattered samples.

    Parameters
    ----------
    name : str
        Source named in error messages.
    altitude_m, north_ms, east_ms : array_like
        Samples [m above ground], [m s-1]; NaN marks a missing value.
    up_ms : array_like, optional
        Vertical wind [m s-1]; a missing value there counts as zero (the sonde measures its
        fall, not the air's vertical motion, reliably).
    bin_m : float
        Average the samples in altitude bins this deep [m] (0: only identical altitudes).
    drop_altitude_m, max_ground_gap_m
        See :func:`airdrop.weather.checks.altitude_reach`.
    """
    h = np.asarray(altitude_m, float)
    n = np.asarray(north_ms, float)
    e = np.asarray(east_ms, float)
    u = np.zeros_like(h) if up_ms is None else np.nan_to_num(np.asarray(up_ms, float), nan=0.0)
    ok = np.isfinite(h) & np.isfinite(n) & np.isfinite(e)
    some_valid(name, ok)
    h, n, e, u = h[ok], n[ok], e[ok], u[ok]
    key = np.round(h / bin_m) * bin_m if bin_m > 0 else h
    levels, inverse, counts = np.unique(key, return_inverse=True, return_counts=True)
    if bin_m > 0:  # the level is the mean altitude of the bin's samples
        levels = np.bincount(inverse, h) / counts
    mean = [np.bincount(inverse, c) / counts for c in (n, e, u)]
    altitude_reach(name, float(levels[0]), float(levels[-1]), drop_altitude_m, max_ground_gap_m)
    src = {"levels": int(levels.size), "samples": int(h.size), **(source or {})}
    return MeasuredProfile(levels, *mean, out_of_bounds=out_of_bounds, source=src, track=track)
