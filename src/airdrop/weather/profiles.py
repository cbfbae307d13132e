"""Wind profiles from measured samples: cleaning, sorting, averaging repeated altitudes.

A sonde or a radiosonde reports winds at the altitudes it passed, not on a grid.  Every reader
of measured profiles ends here: samples with a missing component are dropped, the rest sorted
by altitude, and samples at the same altitude averaged, which gives the strictly increasing
levels :class:`~airdrop.wind.WindProfile` needs.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..wind import WindProfile
from .checks import MAX_GROUND_GAP_M, altitude_reach, some_valid


#: A sonde's samples (4 Hz, 2-6 m apart) further apart than this [m] leave a gap worth
#: flagging: 10-25 s of fall without a wind.
MAX_GAP_SAMPLES_M = 250.0

#: A table's levels (a sounding, a CSV) further apart than this [m]: coarser than the mandatory
#: pressure levels below 10 km (at most about 1.6 km apart, 500 to 400 hPa).
MAX_GAP_LEVELS_M = 2000.0


class MeasuredProfile(WindProfile):
    """A :class:`~airdrop.wind.WindProfile` that remembers where it came from.

    Attributes
    ----------
    source : dict
        What was read: ``kind``, ``path`` and reader-specific entries (launch time, station...).
    track : xarray.Dataset or None
        The sonde's drift track (``time_s`` since launch, ``latitude_deg``, ``longitude_deg``,
        ``altitude_m``) for dropsondes; ``None`` otherwise.  A reader may pass a function that
        builds it: it is then built on first access (a process's first xarray object imports
        dask.array, ~0.7 s, which a re-plan from a fresh sonde never needs).
    """

    def __init__(self, altitude_m, north_ms, east_ms, up_ms=None, out_of_bounds="error",
                 source=None, track=None):
        super().__init__(altitude_m, north_ms, east_ms, up_ms, out_of_bounds)
        self.source = dict(source or {})
        self._track = track

    @property
    def track(self):
        """The drift track (see the class docstring), built on first access."""
        if callable(self._track):
            self._track = self._track()
        return self._track


def profile_from_samples(name, altitude_m, north_ms, east_ms, up_ms=None, *, source=None,
                         track=None, out_of_bounds="error", drop_altitude_m=None,
                         max_ground_gap_m=MAX_GROUND_GAP_M, bin_m: float = 0.0,
                         qc=None, listed_levels: bool = False,
                         report_windless: bool = False) -> MeasuredProfile:
    """Build a profile from scattered samples, recording what was dropped in its QC report.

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
    qc : QCReport, optional
        The reader's report so far; the checks here are appended to it (a new one is made when
        it is omitted).
    listed_levels : bool
        The samples are a table's levels (a sounding, a CSV), expected in altitude order: levels
        out of order are reported.  A sonde's samples are in time order and need no such check.
    report_windless : bool
        With ``listed_levels``: also report levels that have a height and no wind at all (a
        sounding's mandatory levels aloft; a Wyoming table leaves them out by design).

    Returns
    -------
    MeasuredProfile
        With ``qc``: non-finite samples (a missing component, or no altitude), samples below the
        ground, implausible speeds (over :data:`~airdrop.quality.MAX_PLAUSIBLE_WIND_MS`) and
        vertical winds, and levels merged because they repeat an altitude, each with its count
        and altitudes.  Nothing non-finite or implausible is in the profile.
    """
    from ..quality import MAX_PLAUSIBLE_VERTICAL_WIND_MS, MAX_PLAUSIBLE_WIND_MS, QCReport

    qc = QCReport(str(name), "AGL") if qc is None else qc
    h = np.asarray(altitude_m, float).ravel()
    n = np.asarray(north_ms, float).ravel()
    e = np.asarray(east_ms, float).ravel()
    u = _vertical_wind(qc, h, up_ms)
    wind = np.isfinite(n) & np.isfinite(e)
    if listed_levels:  # a table's levels: a half-missing wind or an out-of-order level is news
        _check_listed_levels(qc, h, n, e, report_windless)
    no_alt = wind & ~np.isfinite(h)
    qc.add("non_finite", "dropped", count=int(no_alt.sum()),
           detail="wind without an altitude")
    ok = wind & np.isfinite(h)
    _explained(qc, some_valid, name, ok)
    below = ok & (h < 0.0)
    qc.add("below_ground", "dropped", h[below], detail="altitude below the ground")
    ok &= ~below
    fast = ok & (np.hypot(n, e) > MAX_PLAUSIBLE_WIND_MS)
    qc.add("implausible_speed", "dropped", h[fast],
           detail=f"over {MAX_PLAUSIBLE_WIND_MS:g} m/s")
    ok &= ~fast
    updraft = ok & (np.abs(u) > MAX_PLAUSIBLE_VERTICAL_WIND_MS)
    qc.add("implausible_vertical_wind", "repaired", h[updraft],
           detail=f"over {MAX_PLAUSIBLE_VERTICAL_WIND_MS:g} m/s: taken as zero")
    u = np.where(updraft, 0.0, u)
    _explained(qc, some_valid, name, ok)
    h, n, e, u = h[ok], n[ok], e[ok], u[ok]
    levels, mean = _merge_levels(qc, h, n, e, u, bin_m)
    limit = MAX_GAP_LEVELS_M if listed_levels else MAX_GAP_SAMPLES_M
    wide = np.flatnonzero(np.diff(levels) > limit)
    for i in wide:
        qc.add("gap", "flagged", levels[[i, i + 1]], count=1,
               detail=f"{levels[i + 1] - levels[i]:.0f} m without wind (over {limit:g} m): "
                      "interpolated linearly")
    _explained(qc, altitude_reach, name, float(levels[0]), float(levels[-1]), drop_altitude_m,
               max_ground_gap_m)
    src = {"levels": int(levels.size), "samples": int(h.size), **(source or {})}
    prof = MeasuredProfile(levels, *mean, out_of_bounds=out_of_bounds, source=src, track=track)
    prof.qc = qc
    return prof


def _vertical_wind(qc, h, up_ms):
    """The vertical wind samples [m s-1], zero where missing (noted in ``qc`` when some are
    given) or not given at all."""
    if up_ms is None:
        return np.zeros_like(h)
    u = np.asarray(up_ms, float).ravel()
    if np.isfinite(u).any():
        qc.add("non_finite", "repaired", h[~np.isfinite(u) & np.isfinite(h)],
               detail="vertical wind missing: taken as zero")
    return np.nan_to_num(u, nan=0.0, posinf=0.0, neginf=0.0)


def _check_listed_levels(qc, h, n, e, report_windless):
    """Note in ``qc`` a table's levels with one wind component missing, without a wind (with
    ``report_windless``) and out of altitude order."""
    half = np.isfinite(h) & (np.isfinite(n) != np.isfinite(e))
    qc.add("non_finite", "dropped", h[half], detail="level with one wind component missing")
    if report_windless:
        none = np.isfinite(h) & ~np.isfinite(n) & ~np.isfinite(e)
        qc.add("non_finite", "dropped", h[none], detail="level without a wind")
    hl = h[np.isfinite(h)]
    if hl.size > 2:
        step = np.sign(np.diff(hl))
        main = 1.0 if (step > 0).sum() >= (step < 0).sum() else -1.0
        back = np.flatnonzero(step == -main) + 1
        qc.add("unordered", "repaired", hl[back],
               detail="levels out of altitude order: sorted")


def _merge_levels(qc, h, n, e, u, bin_m):
    """The profile's levels [m] and the mean north, east and up wind at each [m s-1]: samples
    at one altitude (or in one ``bin_m`` bin, at the bin's mean altitude) averaged, repeats
    noted in ``qc``."""
    key = np.round(h / bin_m) * bin_m if bin_m > 0 else h
    levels, inverse, counts = np.unique(key, return_inverse=True, return_counts=True)
    if bin_m > 0:  # the level is the mean altitude of the bin's samples
        levels = np.bincount(inverse, h) / counts
    elif (counts > 1).any():
        qc.add("duplicate_level", "repaired", levels[counts > 1],
               count=int((counts[counts > 1] - 1).sum()),
               detail="samples at the same altitude averaged")
    mean = [np.bincount(inverse, c) / counts for c in (n, e, u)]
    return levels, mean


def _explained(qc, check, *args):
    """Run ``check(*args)``; a refusal it raises says what QC had dropped before it."""
    try:
        check(*args)
    except InputError as err:
        if qc.clean:
            raise
        dropped = "; ".join(f"{it.count} {it.check.replace('_', ' ')} {it.action} at {it.span()}"
                            for it in qc.items)
        raise InputError(err.field, err.value, f"{err.allowed}; before that, QC found: "
                         f"{dropped}") from None
