"""Uncertain parameters, thesis Eq. (22)-(26), and reproducible sampling.

Three parameters are uncertain (``n_p = 3``): the main-canopy drag coefficient (Eq. 26), a wind
magnitude scale factor (Eq. 22, 24) and a wind direction offset (Eq. 23, 25), the last two uniform
over the whole field.  Each may follow any ``scipy.stats`` distribution; the defaults are the
normal laws of Appendix B.  The wind perturbation scales and rotates the horizontal wind; the
vertical wind is left as it is, as in the thesis's listing.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.stats

from .defaults import (MAIN_DRAG_COEFFICIENT, SIGMA_MAIN_CD, SIGMA_WIND_DIRECTION_RAD,
                       SIGMA_WIND_SCALE)
from .errors import InputError



@dataclass(frozen=True)
class Distribution:
    """A ``scipy.stats`` distribution by name and keyword parameters.

    Examples
    --------
    >>> Distribution("norm", {"loc": 1.0, "scale": 0.05}).frozen().mean()
    1.0
    """

    name: str = "norm"
    params: dict = field(default_factory=lambda: {"loc": 0.0, "scale": 1.0})

    def frozen(self):
        """The frozen ``scipy.stats`` distribution (``scale = 0`` gives a point mass)."""
        if self.is_point_mass:
            return _PointMass(float(self.params.get("loc", 0.0)))
        law = getattr(scipy.stats, self.name, None)
        if not isinstance(law, (scipy.stats.rv_continuous, scipy.stats.rv_discrete)):
            raise InputError("distribution.name", self.name,
                             "must name a scipy.stats distribution, e.g. 'norm' or 'uniform'")
        try:
            return law(**self.params)
        except TypeError as exc:
            raise InputError(f"distribution {self.name!r} parameters", self.params,
                             f"must be valid for scipy.stats.{self.name} ({exc})") from None

    @property
    def is_point_mass(self) -> bool:
        return float(self.params.get("scale", 1.0)) == 0.0

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` independent draws using ``rng``."""
        return np.asarray(self.frozen().rvs(size=n, random_state=rng), dtype=float)


class _PointMass:
    def __init__(self, value):
        self.value = value

    def rvs(self, size, random_state=None):
        return np.full(size, self.value)

    def mean(self):
        return self.value

    def std(self):
        return 0.0


def normal(loc: float, scale: float) -> Distribution:
    """Shorthand for ``Distribution("norm", {"loc": loc, "scale": scale})``."""
    return Distribution("norm", {"loc": float(loc), "scale": float(scale)})


@dataclass(frozen=True)
class Parameters:
    """Per-drop realizations of the uncertain parameters (arrays of equal length N)."""

    main_drag_coefficient: np.ndarray
    wind_magnitude_scale: np.ndarray
    wind_direction_offset_rad: np.ndarray

    def __post_init__(self):
        arrays = [np.atleast_1d(np.asarray(getattr(self, k), float)) for k in self.names()]
        n = max(a.size for a in arrays)
        for k, a in zip(self.names(), arrays):
            if a.size not in (1, n):
                raise InputError(f"parameters.{k}", a, f"must have length 1 or {n}")
            if not np.all(np.isfinite(a)):
                raise InputError(f"parameters.{k}", a, "must be finite")
            object.__setattr__(self, k, np.ascontiguousarray(np.broadcast_to(a, (n,))))
        if np.any(self.main_drag_coefficient <= 0):
            raise InputError("parameters.main_drag_coefficient",
                             float(self.main_drag_coefficient.min()), "must be > 0")
        if np.any(self.wind_magnitude_scale < 0):
            raise InputError("parameters.wind_magnitude_scale",
                             float(self.wind_magnitude_scale.min()), "must be >= 0")

    @staticmethod
    def names():
        return ("main_drag_coefficient", "wind_magnitude_scale", "wind_direction_offset_rad")

    def __len__(self):
        return self.main_drag_coefficient.size

    @classmethod
    def nominal(cls, main_drag_coefficient: float, n: int = 1) -> "Parameters":
        """Unperturbed parameters: the nominal C_d, scale 1, offset 0."""
        return cls(np.full(n, float(main_drag_coefficient)), np.ones(n), np.zeros(n))

    def take(self, index) -> "Parameters":
        """A subset of drops."""
        return Parameters(*(getattr(self, k)[index] for k in self.names()))


@dataclass(frozen=True)
class Uncertainty:
    """Distributions of the three uncertain parameters (Appendix B by default)."""

    main_drag_coefficient: Distribution = field(
        default_factory=lambda: normal(MAIN_DRAG_COEFFICIENT, SIGMA_MAIN_CD))
    wind_magnitude_scale: Distribution = field(
        default_factory=lambda: normal(1.0, SIGMA_WIND_SCALE))
    wind_direction_offset_rad: Distribution = field(
        default_factory=lambda: normal(0.0, SIGMA_WIND_DIRECTION_RAD))

    @classmethod
    def appendix_b(cls, main_drag_coefficient: float = MAIN_DRAG_COEFFICIENT) -> "Uncertainty":
        """Appendix B laws around a given nominal main C_d."""
        return cls(normal(main_drag_coefficient, SIGMA_MAIN_CD))

    @classmethod
    def none(cls, main_drag_coefficient: float = MAIN_DRAG_COEFFICIENT) -> "Uncertainty":
        """No uncertainty: every draw is the nominal value."""
        return cls(normal(main_drag_coefficient, 0.0), normal(1.0, 0.0), normal(0.0, 0.0))

    def sample(self, n: int, seed: int | np.random.SeedSequence = 0) -> Parameters:
        """Draw ``n`` parameter sets reproducibly.

        Each parameter gets its own stream, spawned from ``numpy.random.SeedSequence(seed)``, so
        a parameter's draws do not change when another distribution changes, and drop ``i`` gets
        the same values however a run is later split across workers (split the arrays, never the
        streams).
        """
        if int(n) < 1:
            raise InputError("runs", n, "must be >= 1")
        if isinstance(seed, np.random.SeedSequence):
            # spawn from a copy: spawning advances the caller's sequence, and the same seed
            # object must give the same draws every time
            ss = np.random.SeedSequence(seed.entropy, spawn_key=seed.spawn_key,
                                        pool_size=seed.pool_size)
        else:
            ss = np.random.SeedSequence(seed)
        streams = [np.random.default_rng(s) for s in ss.spawn(3)]
        values = [getattr(self, k).sample(int(n), rng) for k, rng in
                  zip(Parameters.names(), streams)]
        for k, v in zip(Parameters.names(), values):
            if k == "main_drag_coefficient" and np.any(v <= 0):
                raise InputError("uncertainty.main_drag_coefficient", getattr(self, k),
                                 "draws must be > 0; narrow or truncate the distribution")
            if k == "wind_magnitude_scale" and np.any(v < 0):
                raise InputError("uncertainty.wind_magnitude_scale", getattr(self, k),
                                 "draws must be >= 0; narrow or truncate the distribution")
        return Parameters(*values)
