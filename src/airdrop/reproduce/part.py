"""What each part of the reproduction hands to the report."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class Part:
    """One part (a group of thesis cases) of the reproduction.

    Attributes
    ----------
    key : str
        Its top-level key in results.json (``"backprop"``, ``"bvp"``, ...).
    results : dict
        Its metrics, nested, with numbers (or lists of numbers) as leaves.
    figures : list of (str, str)
        ``(caption, path relative to the output folder)``.
    notes : list of str
        The stand-ins chosen where the thesis leaves a setting out, and other remarks.
    tables : list of str
        Extra markdown blocks (e.g. the BVP tables).
    diagnostics : dict
        Numbers that explain the results (not compared with the thesis).
    seconds : float
        Wall time of the part [s].
    """

    key: str
    results: dict
    figures: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    tables: list = field(default_factory=list)
    diagnostics: dict = field(default_factory=dict)
    seconds: float = 0.0
