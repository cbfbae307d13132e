"""Air density models.

Any model implements :class:`Atmosphere`: ``density(altitude_m)`` vectorized over altitudes above
the datum (the ground, on flat ground at the datum; see :mod:`airdrop.frame`).  The kernels take a density *table* made by :meth:`Atmosphere.table`, so a new model needs
no numba code.
"""

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from .errors import finite_array, in_range, increasing, positive, InputError

#: Constants of Eq. (21) as the thesis's C++ listing (Appendix A) writes them.
RHO0_KG_M3 = 1.22566578494891
LAPSE_PER_M = 0.0000225696709
EXPONENT = 4.258


class Atmosphere(ABC):
    """Air density as a function of altitude above ground level."""

    @abstractmethod
    def density(self, altitude_m):
        """Air density [kg m-3] at ``altitude_m`` [m above ground], vectorized."""

    def table(self, top_m: float, step_m: float = 1.0, bottom_m: float = 0.0):
        """Density sampled on a uniform grid from ``bottom_m - step_m`` to ``top_m + step_m``
        (``bottom_m`` below 0: ground below the datum, e.g. terrain in a valley).

        Returns
        -------
        tuple
            ``(rho, h0, inv_dh)`` as :func:`airdrop.core.tables.lerp_uniform` expects.
        """
        bottom = min(0.0, float(bottom_m))
        n = int(np.ceil((top_m - bottom + 2 * step_m) / step_m)) + 1
        h = bottom - step_m + step_m * np.arange(n)
        return np.ascontiguousarray(self.density(h), dtype=float), float(h[0]), 1.0 / step_m


@dataclass(frozen=True)
class ThesisAtmosphere(Atmosphere):
    """``rho = 1.2257 (1 - 2.257e-5 (h + h_ground))^4.258`` [kg m-3], thesis Eq. (21).

    Eq. (21) is written in NED (``z`` down); with altitude up the sign inside flips.  This is the
    troposphere of the standard atmosphere, valid below about 11 km.

    Parameters
    ----------
    ground_elevation_m : float
        Elevation of the ground above mean sea level [m]; 0 for the thesis's cases.
    """

    ground_elevation_m: float = 0.0

    def __post_init__(self):
        in_range("atmosphere.ground_elevation_m", self.ground_elevation_m, -500.0, 9000.0)

    def density(self, altitude_m):
        h = np.asarray(altitude_m, float) + self.ground_elevation_m
        return RHO0_KG_M3 * (1.0 - LAPSE_PER_M * h) ** EXPONENT


@dataclass(frozen=True)
class ConstantAtmosphere(Atmosphere):
    """Uniform density [kg m-3], for tests and textbook checks."""

    density_kg_m3: float = RHO0_KG_M3

    def __post_init__(self):
        positive("atmosphere.density_kg_m3", self.density_kg_m3)

    def density(self, altitude_m):
        return np.full(np.shape(altitude_m), float(self.density_kg_m3))


class TabulatedAtmosphere(Atmosphere):
    """Density from a measured or computed profile, linear in altitude, constant beyond the ends.

    Parameters
    ----------
    altitude_m, density_kg_m3 : array_like
        Strictly increasing altitudes [m above ground] and positive densities [kg m-3].
    """

    def __init__(self, altitude_m, density_kg_m3):
        self.altitude_m = increasing("atmosphere.altitude_m", altitude_m)
        rho = finite_array("atmosphere.density_kg_m3", density_kg_m3, ndim=1)
        if rho.shape != self.altitude_m.shape:
            raise InputError("atmosphere.density_kg_m3", rho,
                             f"must have the same length as altitude_m ({self.altitude_m.size})")
        if np.any(rho <= 0):
            raise InputError("atmosphere.density_kg_m3", float(rho.min()), "must be > 0")
        self.density_kg_m3 = rho

    def density(self, altitude_m):
        return np.interp(np.asarray(altitude_m, float), self.altitude_m, self.density_kg_m3)
