"""Drogue-descent physics for the flight computer: Eq. (4), (21), (31), numpy only.

The constants are those of the thesis's C++ listing (Appendix A), as :mod:`airdrop.atmosphere`
uses them; this module repeats them so that :mod:`airdrop.onboard` imports nothing of the
package (it runs on its own on the flight computer).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Standard gravity [m s-2].
G0 = 9.80665
#: Eq. (21): ``rho = RHO0 (1 - LAPSE h)^EXPONENT`` with ``h`` the altitude above sea level, up.
RHO0_KG_M3 = 1.22566578494891
LAPSE_PER_M = 0.0000225696709
EXPONENT = 4.258


def air_density(altitude_m, ground_elevation_m: float = 0.0):
    """Air density [kg m-3] at altitudes above ground [m], Eq. (21), vectorized.

    Eq. (21) is written with NED ``z`` (down); with altitude up the sign inside flips.  The base
    is floored at 1e-6 so a wild altitude cannot produce NaN.
    """
    h = np.asarray(altitude_m, float) + ground_elevation_m
    return RHO0_KG_M3 * np.maximum(1.0 - LAPSE_PER_M * h, 1e-6) ** EXPONENT


def _finite_positive(name, value, allow_zero=False):
    v = float(value)
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise ValueError(f"{name} = {value!r}: must be a finite number "
                         f"{'>= 0' if allow_zero else '> 0'}")
    return v


@dataclass(frozen=True)
class DrogueParams:
    """Package under the drogue (thesis Appendix B by default).

    Parameters
    ----------
    mass_kg : float
        Package mass ``m`` [kg].
    drag_coefficient : float
        Drogue ``C_d`` on ``S = pi R^2`` [-].
    radius_m : float
        Drogue radius ``R`` [m].
    apparent_mass_coefficient : float
        ``k_a`` of Eq. (4) [-].
    """

    mass_kg: float = 1048.0
    drag_coefficient: float = 0.6
    radius_m: float = 2.3
    apparent_mass_coefficient: float = 0.25

    def __post_init__(self):
        for name in ("mass_kg", "drag_coefficient", "radius_m"):
            object.__setattr__(self, name, _finite_positive(f"drogue.{name}",
                                                            getattr(self, name)))
        object.__setattr__(self, "apparent_mass_coefficient", _finite_positive(
            "drogue.apparent_mass_coefficient", self.apparent_mass_coefficient, True))

    @classmethod
    def from_vehicle(cls, vehicle) -> "DrogueParams":
        """From an object with ``mass_kg`` and ``drogue.{drag_coefficient, radius_m,
        apparent_mass_coefficient}`` (e.g. :class:`airdrop.Vehicle`; duck-typed, not imported)."""
        d = vehicle.drogue
        return cls(float(vehicle.mass_kg), float(d.drag_coefficient), float(d.radius_m),
                   float(d.apparent_mass_coefficient))

    @property
    def area_m2(self) -> float:
        """Reference area ``S = pi R^2`` [m2]."""
        return math.pi * self.radius_m ** 2

    def apparent_mass_kg(self, density_kg_m3):
        """``m_a = 4/3 k_a rho pi R^3`` [kg], Eq. (4)."""
        return (4.0 / 3.0) * self.apparent_mass_coefficient * np.asarray(density_kg_m3) \
            * math.pi * self.radius_m ** 3

    def descent_rate(self, altitude_m, ground_elevation_m: float = 0.0):
        """Quasi-steady drogue descent speed ``sqrt(2 m g / (rho C_d S))`` [m s-1], Eq. (31)."""
        rho = air_density(altitude_m, ground_elevation_m)
        return np.sqrt(2.0 * self.mass_kg * G0 / (rho * self.drag_coefficient * self.area_m2))

    def time_constant_s(self, altitude_m, ground_elevation_m: float = 0.0):
        """Horizontal velocity time constant about quasi-steady descent [s].

        Linearizing Eq. (11) (``dR/dt = 0``) about ``|V_rel| = v_d``:
        ``tau = 2 (m + m_a) / (rho S C_d v_d) = v_d (m + m_a) / (m g)``.
        """
        rho = air_density(altitude_m, ground_elevation_m)
        vd = np.sqrt(2.0 * self.mass_kg * G0 / (rho * self.drag_coefficient * self.area_m2))
        return vd * (self.mass_kg + self.apparent_mass_kg(rho)) / (self.mass_kg * G0)
