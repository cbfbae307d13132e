"""Parachute-package vehicle: canopies, inflation model and package mass.

Defaults are the thesis's Appendix B (Table B1): a 1,048 kg package under a 4.57 m ring-slot
drogue and a G-12E main canopy.
"""

import math
from dataclasses import dataclass, field

import numpy as np

from .atmosphere import Atmosphere, ThesisAtmosphere
from . import defaults as d
from .core.dynamics import G0
from .errors import InputError, in_range, positive


@dataclass(frozen=True)
class Canopy:
    """A parachute canopy.

    Parameters
    ----------
    drag_coefficient : float
        Drag coefficient based on ``S = pi R^2`` [-].
    radius_m : float
        Fully inflated (reference) radius R [m].
    apparent_mass_coefficient : float
        ``k_a`` of Eq. (4) [-].
    """

    drag_coefficient: float
    radius_m: float
    apparent_mass_coefficient: float = d.APPARENT_MASS_COEFFICIENT

    def __post_init__(self):
        positive("canopy.drag_coefficient", self.drag_coefficient)
        positive("canopy.radius_m", self.radius_m)
        in_range("canopy.apparent_mass_coefficient", self.apparent_mass_coefficient, 0.0, 10.0)

    @property
    def area_m2(self) -> float:
        """Reference area ``S = pi R^2`` [m2]."""
        return math.pi * self.radius_m ** 2

    def apparent_mass_kg(self, density_kg_m3):
        """Apparent mass ``m_a = 4/3 k_a rho pi R^3`` [kg], Eq. (4).

        The thesis's C++ listing writes ``(4/3)``, which C++ evaluates in integer arithmetic to 1;
        the 4/3 factor is applied in floating point here.
        """
        return (4.0 / 3.0) * self.apparent_mass_coefficient * np.asarray(density_kg_m3) * math.pi \
            * self.radius_m ** 3


#: Inflation models: ``"thesis"`` (Eq. 13-15) or ``"instant"`` (the main is fully open at the
#: transition: no opening time; for comparisons with tools that lack an inflation model).
INFLATION_MODELS = ("thesis", "instant")


@dataclass(frozen=True)
class InflationModel:
    """Main-canopy inflation, Eq. (13)-(15), or an instant opening.

    Parameters
    ----------
    effective_porosity : float
        ``C_eff`` of Eq. (14) [-], below 0.121.  The thesis gives no value for the G-12E (a solid
        flat circular canopy of low-permeability nylon).  The default 0.065, with ``eta = 0.1``,
        reproduces the thesis's inflation distance: deployed at 1,000 m from drogue descent
        (~41 m/s, no wind), the Appendix B package is within 1 % of its Eq. (31) rate 129 m
        lower, against the thesis's ``z_inf = 130 m`` (Chapter 3).  It gives an opening time
        ``t0 = 6.05 D0 / V_S`` (2.7 s at 41 m/s).
    eta : float
        Line-stretch ratio ``eta`` of Eq. (13)/(15) [-], in (0, 1).  Default 0.1: the canopy mouth
        at line stretch spans a tenth of the inflated radius.
    power : float
        1 for the radius law of Eq. (15) (default), 2 for Eq. (13); see
        :mod:`airdrop.core.inflation` for why they differ.
    model : {"thesis", "instant"}
        ``"thesis"`` (default): the radius grows over ``t0`` by Eq. (13)-(15).  ``"instant"``:
        the main is fully open (``R = R0``, its own drag coefficient) at the deployment instant,
        ``t0 = 0``, so the descent from there is the main-canopy ODE; ``effective_porosity``,
        ``eta`` and ``power`` are then unused.  RocketPy and most trajectory tools model a
        parachute this way.
    """

    effective_porosity: float = 0.065
    eta: float = 0.1
    power: float = 1.0
    model: str = "thesis"

    def __post_init__(self):
        in_range("inflation.effective_porosity", self.effective_porosity, 0.0, 0.121,
                 hi_open=True)
        in_range("inflation.eta", self.eta, 0.0, 1.0, lo_open=True, hi_open=True)
        if self.power not in (1.0, 2.0):
            raise InputError("inflation.power", self.power, "must be 1 (Eq. 15) or 2 (Eq. 13)")
        if self.model not in INFLATION_MODELS:
            raise InputError("inflation.model", self.model, f"must be one of {INFLATION_MODELS}")

    @property
    def instant(self) -> bool:
        """True for ``model = "instant"`` (no opening transient)."""
        return self.model == "instant"

    def opening_time_s(self, radius_m: float, snatch_speed_ms):
        """Opening time ``t0`` [s], Eq. (14); 0 for the instant model."""
        v = np.asarray(snatch_speed_ms, float)
        if self.instant:
            return np.zeros_like(v)
        return 0.339 / (0.121 - self.effective_porosity) * 2.0 * radius_m / v

    def radius_m(self, t_s, radius_m: float, opening_time_s: float):
        """Canopy radius [m] ``t_s`` seconds after line stretch (vectorized)."""
        if self.instant:
            return np.full_like(np.asarray(t_s, float), radius_m)
        s = np.clip(np.asarray(t_s, float) / opening_time_s, 0.0, 1.0)
        return radius_m * (self.eta + (1.0 - self.eta) * s ** 3) ** self.power


@dataclass(frozen=True)
class Vehicle:
    """Package plus drogue and main canopies (thesis Appendix B by default)."""

    mass_kg: float = d.PACKAGE_MASS_KG
    main: Canopy = field(default_factory=lambda: Canopy(d.MAIN_DRAG_COEFFICIENT, d.MAIN_RADIUS_M))
    drogue: Canopy = field(default_factory=lambda: Canopy(d.DROGUE_DRAG_COEFFICIENT,
                                                          d.DROGUE_RADIUS_M))
    inflation: InflationModel = field(default_factory=InflationModel)

    def __post_init__(self):
        positive("vehicle.mass_kg", self.mass_kg)

    def kernel_tuple(self):
        """Parameters in the order :func:`airdrop.core.drop.run_drops` takes them.

        The instant inflation model is passed as ``power = 0``: ``R = R0 base^0 = R0`` from line
        stretch, which the kernel takes as ``t0 = 0`` (straight to the main phase).
        """
        inf = self.inflation
        return (float(self.mass_kg), float(self.drogue.drag_coefficient),
                float(self.drogue.radius_m), float(self.drogue.apparent_mass_coefficient),
                float(self.main.radius_m), float(self.main.apparent_mass_coefficient),
                float(inf.effective_porosity), float(inf.eta),
                0.0 if inf.instant else float(inf.power))


def steady_descent_rate(canopy: Canopy, mass_kg: float, altitude_m=0.0,
                        atmosphere: Atmosphere | None = None, drag_coefficient=None):
    """Quasi-steady descent speed ``sqrt(2 m g / (rho C_d S))`` [m s-1], Eq. (31).

    Parameters
    ----------
    canopy : Canopy
    mass_kg : float
    altitude_m : array_like
        Altitude above ground [m].
    atmosphere : Atmosphere, optional
        Defaults to :class:`ThesisAtmosphere`.
    drag_coefficient : array_like, optional
        Overrides ``canopy.drag_coefficient`` (e.g. perturbed samples).

    Examples
    --------
    >>> round(float(steady_descent_rate(Vehicle().main, 1048.0)), 2)
    7.32
    """
    atmosphere = atmosphere or ThesisAtmosphere()
    cd = canopy.drag_coefficient if drag_coefficient is None else np.asarray(drag_coefficient)
    rho = atmosphere.density(altitude_m)
    return np.sqrt(2.0 * mass_kg * G0 / (rho * cd * canopy.area_m2))
