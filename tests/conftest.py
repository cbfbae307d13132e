"""Shared fixtures of the physics validation suite (tests/unit, tests/integration).

Everything is reached through fixtures (no helper module is imported), and result Datasets are
read positionally (``.values``) so the tests do not depend on the name of the drop dimension.

Reference winds
---------------
``wind_case`` builds the three wind models of the thesis's Chapter 2 ("constant winds, wind stick
data, or 3D wind fields") twice: once as the ``airdrop`` object under test and once as an
independent reference function ``fn(x, y, h) -> (w_north, w_east, w_up)`` evaluated with numpy
(``np.interp``) or scipy (``RegularGridInterpolator``) on the same node values.  The fields are
smooth analytic functions sampled on the grid, so a trilinear interpolant of them is what both
sides must agree on.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
import pytest
from scipy.interpolate import RegularGridInterpolator

import airdrop as ad

#: Columns of the state history, in the order of Eq. (16) (positions then velocities).
STATE_VARS = ("x_m", "y_m", "altitude_m", "vx_ms", "vy_ms", "vh_ms")


@dataclass(frozen=True)
class WindCase:
    """A wind under test and an independent reference evaluation of it."""

    name: str
    wind: ad.WindField
    fn: Callable  # (x, y, h) -> (w_north, w_east, w_up), scalars

    def perturbed(self, scale: float, offset_rad: float) -> Callable:
        """Reference of the Eq. (22)-(25) perturbation: horizontal wind rotated clockwise from
        north by ``offset_rad`` and scaled by ``scale``; the vertical wind is left as it is
        (documented in :mod:`airdrop.uncertainty`)."""
        c, s = np.cos(offset_rad), np.sin(offset_rad)

        def fn(x, y, h):
            wn, we, wu = self.fn(x, y, h)
            return scale * (c * wn - s * we), scale * (s * wn + c * we), wu

        return fn


# -- analytic fields ---------------------------------------------------------------------------
CONSTANT_W = (8.0, -5.0, 0.3)

PROFILE_H = np.linspace(0.0, 4500.0, 10)           # wind-stick levels every 500 m


def _profile_values(h):
    return (3.0 + 6.0 * np.sin(h / 1500.0), -4.0 + 0.002 * h, 0.2 * np.cos(h / 1000.0))


GRID_X = np.arange(-2000.0, 6001.0, 250.0)          # uniform north axis
GRID_Y = np.arange(-3000.0, 3001.0, 250.0)          # uniform east axis
GRID_H = np.array([0.0, 100.0, 300.0, 600.0, 1000.0, 1500.0, 2000.0, 2750.0, 3500.0, 4500.0])


def grid_values(x, y, h):
    """Smooth 3D field (north, east, up) [m s-1], drifting a 4 km drop ~1.2 km north."""
    n = (6.0 + 2.0 * np.sin(2 * np.pi * x / 3000.0) * np.cos(2 * np.pi * y / 4000.0)
         + 3.0 * h / 4000.0)
    e = -4.0 + 2.0 * np.cos(2 * np.pi * x / 5000.0) + 2.0 * np.sin(2 * np.pi * h / 3000.0)
    u = 0.3 * np.sin(2 * np.pi * x / 2500.0) * np.sin(2 * np.pi * y / 2500.0)
    return n, e, u


def _constant_case():
    return WindCase("constant", ad.ConstantWind(CONSTANT_W), lambda x, y, h: CONSTANT_W)


def _profile_case():
    n, e, u = _profile_values(PROFILE_H)

    def fn(x, y, h):  # np.interp holds the end values, as the kernel does below the lowest level
        return (float(np.interp(h, PROFILE_H, n)), float(np.interp(h, PROFILE_H, e)),
                float(np.interp(h, PROFILE_H, u)))

    return WindCase("profile", ad.WindProfile(PROFILE_H, n, e, u), fn)


def _grid_case():
    X, Y, H = np.meshgrid(GRID_X, GRID_Y, GRID_H, indexing="ij")
    n, e, u = grid_values(X, Y, H)
    rgi = RegularGridInterpolator((GRID_X, GRID_Y, GRID_H), np.stack([n, e, u], axis=-1),
                                  method="linear", bounds_error=True)
    lo, hi = GRID_H[0], GRID_H[-1]

    def fn(x, y, h):
        # Below the lowest level the kernel holds the lowest level's wind (RK4 stages of the last
        # step dip below the ground); clipping h reproduces that.  x, y must stay inside.
        return tuple(float(v) for v in rgi([[x, y, min(max(h, lo), hi)]])[0])

    return WindCase("grid", ad.GridWind(GRID_X, GRID_Y, GRID_H, n, e, u), fn)


_CASES = {"constant": _constant_case, "profile": _profile_case, "grid": _grid_case}


@pytest.fixture(scope="session")
def wind_case():
    """Function ``name -> WindCase`` for ``"constant"``, ``"profile"`` and ``"grid"``."""
    cache: dict[str, WindCase] = {}

    def get(name: str) -> WindCase:
        if name not in cache:
            cache[name] = _CASES[name]()
        return cache[name]

    return get


# -- reading results ---------------------------------------------------------------------------
def _history(result: ad.DropResult, i: int = 0) -> dict:
    """Finite history rows of drop ``i`` as a dict of 1-D arrays (plus ``state`` (M, 6))."""
    ds = result.history
    t = ds["time_s"].values[i]
    keep = np.isfinite(t)
    out = {name: ds[name].values[i][keep] for name in ds.data_vars}
    out["state"] = np.column_stack([out[v] for v in STATE_VARS])
    return out


@pytest.fixture(scope="session")
def history():
    """Function ``(DropResult, i=0) -> dict`` of drop ``i``'s finite history rows."""
    return _history


@pytest.fixture(scope="session")
def col():
    """Function ``(DropResult, name) -> ndarray``: one impacts variable, positionally."""
    return lambda result, name: np.asarray(result.impacts[name].values)


@pytest.fixture(scope="session")
def vehicle():
    """The thesis's Appendix B vehicle (Table B1)."""
    return ad.Vehicle()


@pytest.fixture
def input_error():
    """Context manager asserting :class:`airdrop.InputError` naming ``field`` in one line."""

    class _Check:
        def __init__(self, field):
            self.field = field

        def __enter__(self):
            self._raises = pytest.raises(ad.InputError)
            self.info = self._raises.__enter__()
            return self.info

        def __exit__(self, *exc):
            suppressed = self._raises.__exit__(*exc)
            err = self.info.value
            msg = str(err)
            assert "\n" not in msg, f"message is not one line: {msg!r}"
            assert err.field == self.field, f"field {err.field!r}, expected {self.field!r}"
            assert self.field in msg, f"message does not name {self.field!r}: {msg!r}"
            return suppressed

    return _Check


#: The project's shared real data (``../shared/data`` beside the clone; README there gives the
#: provenance and licence of every file).  CI has it; elsewhere the tests that need it skip.
SHARED_DATA = (Path(__file__).resolve().parents[1] / ".." / "shared" / "data").resolve()


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """``../shared/data`` (real files read in place, never copied into the repository)."""
    if not SHARED_DATA.is_dir():
        pytest.skip(f"the shared real data folder ../shared/data is absent ({SHARED_DATA})")
    return SHARED_DATA


@pytest.fixture(scope="session")
def wrf(shared_data) -> Path:
    """The WRF Katrina sample wrfout (xwrf-data; from no package distribution, so read here)."""
    return shared_data / "wind3d" / "mercator_sample_wrfout.nc"


@pytest.fixture(scope="session")
def met_em(shared_data) -> Path:
    """The WPS met_em sample, Colorado (xwrf-data; read from ../shared/data, not shipped)."""
    return shared_data / "wind3d" / "met_em.d01.2005-08-28_12-00-00.nc"


@pytest.fixture(scope="session")
def wyoming(shared_data) -> Path:
    """MetPy's Wyoming sounding, Norman 2011-05-22 12Z (read from ../shared/data)."""
    return shared_data / "sounding" / "metpy_20110522_OUN_12Z.txt"


@pytest.fixture(scope="session")
def one_line():
    """``one_line(exc_info, *parts)``: the raised error's text is one line holding every part
    (the brief's one-line message naming the field, the value and what is allowed)."""
    def check(exc_info, *parts):
        text = str(exc_info.value)
        assert "\n" not in text
        for p in parts:
            assert p in text, text
        return text
    return check
