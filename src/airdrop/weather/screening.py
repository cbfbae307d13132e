"""Quality control of measured sounding levels before they become a profile.

The text sounding readers (:mod:`airdrop.weather.spc`, :mod:`airdrop.weather.igra2`) hand their
levels here: a level is dropped, and the drop recorded in the reader's
:class:`~airdrop.quality.QCReport` with its count and altitudes, when its wind is missing or not
finite, when its speed is implausible (over :data:`~airdrop.quality.MAX_PLAUSIBLE_WIND_MS`) or
when it lies below the ground; levels out of altitude order are recorded (they are sorted by
:func:`airdrop.weather.profiles.profile_from_samples`).
"""

from __future__ import annotations

import numpy as np

from ..quality import MAX_PLAUSIBLE_WIND_MS


def screen_samples(qc, height_agl_m, north_ms, east_ms, *,
                   count_missing_height: bool = True) -> np.ndarray:
    """Record and drop the bad levels of a sounding; return the heights with NaN there.

    Parameters
    ----------
    qc : QCReport
    height_agl_m : array_like
        Level heights above the ground [m]; NaN where the file gives none.
    north_ms, east_ms : array_like
        Wind components [m s-1]; NaN where the file gives none.
    """
    h = np.array(height_agl_m, float)
    n, e = np.asarray(north_ms, float), np.asarray(east_ms, float)
    no_height = ~np.isfinite(h)
    if count_missing_height:
        qc.add("non_finite", "dropped", count=int(no_height.sum()),
               detail="levels without a height")
    no_wind = ~no_height & ~(np.isfinite(n) & np.isfinite(e))
    qc.add("non_finite", "dropped", h[no_wind], detail="levels without a wind")
    with np.errstate(invalid="ignore"):
        fast = ~no_height & ~no_wind & (np.hypot(n, e) > MAX_PLAUSIBLE_WIND_MS)
        below = ~no_height & ~no_wind & ~fast & (h < 0.0)
    qc.add("implausible_speed", "dropped", h[fast],
           detail=f"wind over {MAX_PLAUSIBLE_WIND_MS:g} m/s")
    qc.add("below_ground", "dropped", h[below], detail="levels below the station elevation")
    keep = ~(no_height | no_wind | fast | below)
    hk = h[keep]
    back = np.flatnonzero(np.diff(hk) <= 0) + 1
    qc.add("unordered", "repaired", hk[back],
           detail="levels not above the one before (sorted; repeated heights averaged)")
    h[~keep] = np.nan
    return h
