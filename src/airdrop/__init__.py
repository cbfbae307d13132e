"""airdrop: plan unguided HALO cargo airdrops under uncertainty.

The frame is documented once, in :mod:`airdrop.frame`: x north, y east, altitude above ground
positive up, SI units.
"""

from .atmosphere import Atmosphere, ConstantAtmosphere, TabulatedAtmosphere, ThesisAtmosphere
from .descent import MainDescent, descend_main
from .errors import InputError
from .policy import FixedAltitude, TransitionPolicy
from .simulate import DropResult, Release, inflation_distance, simulate
from .uncertainty import Distribution, Parameters, Uncertainty, normal
from .vehicle import Canopy, InflationModel, Vehicle, steady_descent_rate
from .wind import ConstantWind, GridWind, WindField, WindProfile

from ._version import __version__

__all__ = [
    "Atmosphere", "ConstantAtmosphere", "TabulatedAtmosphere", "ThesisAtmosphere",
    "MainDescent", "descend_main", "InputError", "FixedAltitude", "TransitionPolicy",
    "DropResult", "Release", "simulate", "inflation_distance", "Distribution", "Parameters", "Uncertainty", "normal",
    "Canopy", "InflationModel", "Vehicle", "steady_descent_rate", "ConstantWind", "GridWind",
    "WindField", "WindProfile", "__version__",
]
