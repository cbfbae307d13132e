"""airdrop: plan unguided HALO cargo airdrops under uncertainty.

The frame is documented once, in :mod:`airdrop.frame`: x north, y east, altitude above ground
positive up, SI units.

The top-level names are loaded on first use (module ``__getattr__``, PEP 562), so that
``import airdrop.onboard`` on a flight computer loads numpy and nothing else of the package's
heavy dependencies (numba, scipy, xarray, pandas).
"""

from __future__ import annotations

import importlib
import sys
import types

from ._version import __version__

#: Public name -> the module that holds it (one home each).
_NAMES = {
    "Atmosphere": "atmosphere", "ConstantAtmosphere": "atmosphere",
    "TabulatedAtmosphere": "atmosphere", "ThesisAtmosphere": "atmosphere",
    "MainDescent": "descent", "descend_main": "descent",
    "InputError": "errors",
    "FixedAltitude": "policy", "FixedHeightAboveGround": "policy", "TransitionPolicy": "policy",
    "DropResult": "simulate", "Release": "simulate", "inflation_distance": "simulate",
    "simulate": "simulate",
    "Distribution": "uncertainty", "Parameters": "uncertainty", "Uncertainty": "uncertainty",
    "normal": "uncertainty",
    "Terrain": "terrain",
    "Canopy": "vehicle", "InflationModel": "vehicle", "Vehicle": "vehicle",
    "steady_descent_rate": "vehicle",
    "ConstantWind": "wind", "GridWind": "wind", "WindField": "wind", "WindProfile": "wind",
}

__all__ = [*_NAMES, "__version__"]

#: Public names that are also the names of submodules (``airdrop.simulate`` the function and
#: ``airdrop/simulate.py``): importing the submodule must not bind the module over the name.
_SHADOWED = frozenset(name for name, module in _NAMES.items() if name == module)


class _Package(types.ModuleType):
    """The package module: keeps ``airdrop.simulate`` the function, as the eager imports did."""

    def __setattr__(self, name, value):
        if name in _SHADOWED and isinstance(value, types.ModuleType):
            return  # the submodule stays reachable as sys.modules["airdrop.simulate"]
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package


def __getattr__(name: str):
    if name in _NAMES:
        value = getattr(importlib.import_module(f".{_NAMES[name]}", __name__), name)
        globals()[name] = value  # later look-ups skip this function
        return value
    try:  # a subpackage used as an attribute (``airdrop.weather.read_wind``)
        return importlib.import_module(f".{name}", __name__)
    except ModuleNotFoundError as exc:
        if exc.name != f"{__name__}.{name}":
            raise
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
