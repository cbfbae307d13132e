"""Quality control of input data: what a reader dropped, repaired or flagged, and a verdict.

Every wind reader returns its data *and* a :class:`QCReport` (attribute ``qc`` of the wind
field), the way ASPEN writes its QC comments into every file it processes.  The caller decides
whether a repaired profile is good enough: ``qc = "strict"`` refuses data with any problem,
``qc = "repair"`` (the default) keeps the repaired data and warns.

A report is a list of :class:`QCItem` rows, one per kind of problem found, each with a count and
the altitude span it covers.  This module holds only the bookkeeping; the checks themselves live
with the readers (:mod:`airdrop.weather.checks`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import InputError

#: QC modes a scenario (``[wind] qc``) or :func:`airdrop.weather.read_wind` accepts.
QC_MODES = ("repair", "strict")

#: What a reader did about a problem.
ACTIONS = ("dropped", "repaired", "flagged", "refused")

#: Largest plausible horizontal wind [m s-1]: faster samples are dropped by every reader
#: (the strongest jet-stream cores measured are about 110 m/s near 10 km; none of the drop
#: altitudes airdrop flies comes close to 100 m/s).
MAX_PLAUSIBLE_WIND_MS = 100.0

#: Largest plausible vertical wind [m s-1] outside convective cores.
MAX_PLAUSIBLE_VERTICAL_WIND_MS = 30.0


@dataclass(frozen=True)
class QCItem:
    """One kind of problem a reader found.

    Attributes
    ----------
    check : str
        Short name of the check, e.g. ``"spike"``, ``"gap"``, ``"below_ground"``,
        ``"duplicate_level"``, ``"unordered"``, ``"implausible_speed"``, ``"non_finite"``.
    action : str
        One of :data:`ACTIONS`.
    count : int
        Samples (or levels, or grid nodes) concerned.
    altitude_lo_m, altitude_hi_m : float or None
        Altitude span of the samples concerned [m, in the report's altitude reference];
        ``None`` where the problem has no altitude.
    detail : str
        One human sentence (no file contents, no server paths).
    """

    check: str
    action: str
    count: int
    altitude_lo_m: float | None = None
    altitude_hi_m: float | None = None
    detail: str = ""

    def __post_init__(self):
        if self.action not in ACTIONS:
            raise ValueError(f"QCItem.action must be one of {ACTIONS}, got {self.action!r}")

    def span(self) -> str:
        """The altitude span as text, ``"-"`` when there is none."""
        if self.altitude_lo_m is None:
            return "-"
        if self.altitude_hi_m is None or self.altitude_hi_m == self.altitude_lo_m:
            return f"{self.altitude_lo_m:.0f} m"
        return f"{self.altitude_lo_m:.0f} to {self.altitude_hi_m:.0f} m"


@dataclass
class QCReport:
    """What a reader did to its data.

    Parameters
    ----------
    source : str
        The file (its name only) or source the report is about.
    altitude_reference : str
        ``"AGL"`` (above the ground below) or ``"MSL"`` (above mean sea level): the reference of
        the altitudes in the items.
    items : list of QCItem
    """

    source: str
    altitude_reference: str = "AGL"
    items: list[QCItem] = field(default_factory=list)

    def add(self, check: str, action: str, altitudes_m=None, *, count: int | None = None,
            detail: str = "") -> None:
        """Record a problem; nothing is recorded when the count is zero.

        Parameters
        ----------
        altitudes_m : array_like, optional
            Altitudes of the samples concerned [m]; their number is the count unless ``count``
            is given.  Non-finite altitudes are ignored for the span.
        """
        h = None if altitudes_m is None else np.asarray(altitudes_m, float).ravel()
        n = int(count if count is not None else (0 if h is None else h.size))
        if n <= 0:
            return
        lo = hi = None
        if h is not None and np.isfinite(h).any():
            lo, hi = float(np.nanmin(h)), float(np.nanmax(h))
        self.items.append(QCItem(check, action, n, lo, hi, detail))

    def extend(self, other: "QCReport") -> None:
        """Append the items of another report (e.g. of a reader this one called)."""
        self.items.extend(other.items)

    def rebased(self, offset_m: float, altitude_reference: str) -> "QCReport":
        """The same report with every altitude moved by ``-offset_m`` into another reference
        (e.g. from above sea level to above the ground at ``offset_m`` [m])."""
        def move(h):
            return None if h is None else h - offset_m

        items = [QCItem(it.check, it.action, it.count, move(it.altitude_lo_m),
                        move(it.altitude_hi_m), it.detail) for it in self.items]
        return QCReport(self.source, altitude_reference, items)

    @property
    def clean(self) -> bool:
        """True when no problem was found."""
        return not self.items

    def verdict(self) -> str:
        """One line: ``"clean"``, or what was done, e.g. ``"repaired: 3 spikes dropped ..."``."""
        if self.clean:
            return "clean: no problems found"
        parts = [f"{it.count} {it.check.replace('_', ' ')} {it.action}" for it in self.items]
        worst = "refused" if any(it.action == "refused" for it in self.items) else "repaired"
        return f"{worst}: " + "; ".join(parts)

    def rows(self) -> list[tuple[str, str, str, str, str]]:
        """Table rows ``(check, action, count, altitudes, detail)`` for printing."""
        return [(it.check, it.action, str(it.count), it.span(), it.detail) for it in self.items]

    def enforce(self, mode: str = "repair") -> None:
        """Raise :class:`~airdrop.errors.InputError` under ``mode="strict"`` if any problem was
        found; under ``"repair"`` do nothing (the caller warns)."""
        if mode not in QC_MODES:
            raise InputError("wind.qc", mode, f"must be one of {', '.join(QC_MODES)}")
        if mode == "strict" and not self.clean:
            first = self.items[0]
            raise InputError(f"{self.source}: qc", "strict",
                             f"refuses data with problems ({self.verdict()}; first: "
                             f"{first.check} at {first.span()}); use qc = \"repair\" to keep the "
                             "repaired data")

    def to_dict(self) -> dict:
        """A JSON-ready form (for metrics files and the studio)."""
        return {"source": self.source, "altitude_reference": self.altitude_reference,
                "verdict": self.verdict(),
                "items": [{"check": it.check, "action": it.action, "count": it.count,
                           "altitude_lo_m": it.altitude_lo_m, "altitude_hi_m": it.altitude_hi_m,
                           "detail": it.detail} for it in self.items]}
