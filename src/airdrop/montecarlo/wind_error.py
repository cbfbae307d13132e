"""Wind-error models for Monte Carlo truth: the thesis's uniform scale/offset, or profiles that
vary with altitude.

The thesis perturbs the whole wind field with one magnitude scale and one direction offset per
drop (Eq. 22-25, :mod:`airdrop.uncertainty`): a forecast error that is the same at every
altitude.  Real forecast errors decorrelate with height.  The ``"correlated"`` model adds to each
drop's wind an error profile ``(e_north(h), e_east(h))`` whose two components are independent
zero-mean Gaussian processes in altitude with the **exponential** (Ornstein-Uhlenbeck) kernel

    k(h, h') = sigma^2 exp(-|h - h'| / L),

``sigma`` [m s-1] the standard deviation of each component and ``L`` [m] the correlation
length.  The exponential kernel is Markov in altitude: sampled on a grid of step ``dh`` it is
exactly the AR(1) recursion ``e[j+1] = rho e[j] + sqrt(1 - rho^2) sigma xi``,
``rho = exp(-dh / L)``, so the onboard estimator (:mod:`airdrop.onboard.estimator`) can be an
exact Kalman filter with the same prior.  With ``on_top_of_uniform`` the drop's uniform scale
and offset are applied to the nominal wind as well (truth = scale x rotation x nominal + e).

Reproducible: the profile of run ``r`` comes from ``SeedSequence(seed, spawn_key=(2, r))``
(the campaign's first two children, keys ``(0,)`` and ``(1,)``, draw the release points and the
parameters), so a run's profile does not depend on which chunk or process flies it.

How the simulator flies per-drop winds: its kernel takes one wind grid for a batch.  For a
chunk of ``n`` drops :func:`banded_wind` builds a 3D grid whose north axis has ``2 n`` nodes
``BAND_M`` apart; drop ``i`` holds its own truth profile at nodes ``2 i`` and ``2 i + 1`` and is
flown with its north coordinate moved to the middle of that band, ``(2 i + 0.5) BAND_M``.
Interpolation between two equal nodes gives exactly that profile, and no drop drifts
``BAND_M / 2`` (500 km).  :class:`BandedPolicy` hands policies the true coordinates back.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..onboard.engine import counter_uniform
from ..wind import WindField

MODELS = ("uniform", "correlated")
#: Spacing of the per-drop bands along the north axis [m].
BAND_M = 1.0e6


@dataclass(frozen=True)
class WindErrorModel:
    """What the campaign's truth wind is.

    Parameters
    ----------
    model : {"uniform", "correlated"}
        ``"uniform"``: the thesis's scale and offset only (nothing added).  ``"correlated"``:
        add an exponential-kernel Gaussian-process error profile per drop.
    sigma_ms : float
        Standard deviation of each horizontal error component [m s-1] (e.g. 0.5-2).
    length_m : float
        Correlation length ``L`` of the exponential kernel [m] (e.g. 300-2,000).
    on_top_of_uniform : bool
        Keep the drop's uniform scale/offset as well (``False``: nominal wind + profile only).
    step_m : float
        Altitude step of the sampled profile [m] (linear in between).
    sensor_velocity_noise_ms : float
        Standard deviation of white noise added to each measured velocity component handed to
        the policies [m s-1] (0: perfect sensors).
    sensor_position_noise_m : float
        The same for each measured position component [m].
    """

    model: str = "correlated"
    sigma_ms: float = 1.0
    length_m: float = 1000.0
    on_top_of_uniform: bool = True
    step_m: float = 20.0
    sensor_velocity_noise_ms: float = 0.0
    sensor_position_noise_m: float = 0.0

    def __post_init__(self):
        if self.model not in MODELS:
            raise InputError("montecarlo.wind_error.model", self.model,
                             f"must be one of {', '.join(MODELS)}")
        for name, lo, hi in (("sigma_ms", 0.0, 50.0), ("length_m", 10.0, 1e6),
                             ("step_m", 1.0, 500.0), ("sensor_velocity_noise_ms", 0.0, 20.0),
                             ("sensor_position_noise_m", 0.0, 1000.0)):
            v = getattr(self, name)
            try:
                ok = lo <= float(v) <= hi
            except (TypeError, ValueError):
                ok = False
            if not ok:
                raise InputError(f"montecarlo.wind_error.{name}", v, f"must be in [{lo:g}, {hi:g}]")

    @property
    def adds_profile(self) -> bool:
        return self.model == "correlated" and self.sigma_ms > 0.0

    @property
    def noisy(self) -> bool:
        return self.sensor_velocity_noise_ms > 0 or self.sensor_position_noise_m > 0

    @property
    def active(self) -> bool:
        """Whether flying needs the banded wind / wrapper at all."""
        return self.adds_profile or self.noisy or not self.on_top_of_uniform

    def levels(self, top_m: float) -> np.ndarray:
        """Altitudes [m] of the sampled profile, 0 to at least ``top_m``."""
        n = int(np.ceil(float(top_m) / self.step_m)) + 1
        return np.arange(n) * float(self.step_m)

    def profiles(self, runs, top_m: float, seed: int) -> np.ndarray:
        """Error profiles ``(len(runs), len(levels(top_m)), 2)`` [m s-1] (north, east) of the
        given run numbers: AR(1) from the top down, stationary, exact for the exponential
        kernel on the grid."""
        runs = np.atleast_1d(np.asarray(runs, dtype=np.int64))
        nh = self.levels(top_m).size
        out = np.zeros((runs.size, nh, 2))
        if not self.adds_profile:
            return out
        rho = float(np.exp(-self.step_m / self.length_m))
        s = float(self.sigma_ms)
        xi = np.stack([np.random.default_rng(np.random.SeedSequence(int(seed),
                                                                    spawn_key=(2, int(r))))
                       .standard_normal((nh, 2)) for r in runs])
        out[:, -1] = s * xi[:, -1]
        q = s * np.sqrt(1.0 - rho * rho)
        for j in range(nh - 2, -1, -1):
            out[:, j] = rho * out[:, j + 1] + q * xi[:, j]
        return out


def _altitude_only(wind: WindField):
    v = np.asarray(wind.velocity_ms)
    if v.shape[:2] != (1, 1):
        raise InputError("montecarlo.wind_error", "a wind that varies with x or y",
                         "the correlated error model needs a constant wind or a wind profile")


def banded_wind(wind: WindField, model: WindErrorModel, scale, offset_rad, errors,
                top_m: float) -> WindField:
    """The chunk's truth winds as one grid: drop ``i``'s in the band about
    ``(2 i + 0.5) BAND_M`` north (module docstring).

    Parameters
    ----------
    wind : WindField
        Nominal wind (varies with altitude only).
    scale, offset_rad : (n,) arrays
        Uniform magnitude scale and direction offset (Eq. 22-25) per drop.
    errors : (n, nh, 2) array
        Error profiles on ``model.levels(top_m)`` [m s-1].
    """
    _altitude_only(wind)
    n = len(scale)
    lv = model.levels(top_m)
    nominal_h = np.asarray(wind.altitude_m, float)
    h = np.union1d(lv, nominal_h[(nominal_h > 0) & (nominal_h < lv[-1])])
    ha = np.clip(h, nominal_h[0], nominal_h[-1]) if wind.out_of_bounds == "error" else h
    w0 = wind.velocity(np.zeros(h.size), np.zeros(h.size), ha)         # (nh, 3)
    c, s = np.cos(offset_rad)[:, None], np.sin(offset_rad)[:, None]
    k = np.asarray(scale, float)[:, None]
    wn = k * (c * w0[None, :, 0] - s * w0[None, :, 1])
    we = k * (s * w0[None, :, 0] + c * w0[None, :, 1])
    en = np.stack([np.interp(h, lv, e[:, 0]) for e in errors])
    ee = np.stack([np.interp(h, lv, e[:, 1]) for e in errors])
    v = np.empty((2 * n, 1, h.size, 3))
    for col, comp in enumerate((wn + en, we + ee, np.broadcast_to(w0[None, :, 2], (n, h.size)))):
        v[0::2, 0, :, col] = comp
        v[1::2, 0, :, col] = comp
    x = np.arange(2 * n) * BAND_M
    return WindField(x, [0.0], h, v, out_of_bounds="clamp")


def band_offsets(n: int) -> np.ndarray:
    """North shift [m] of row ``i`` of a banded chunk: ``(2 i + 0.5) BAND_M``."""
    return (2.0 * np.arange(n) + 0.5) * BAND_M


def _normal(seed, ids, counter):
    """Standard normals keyed by (seed, id, counter): Box-Muller on two counter-based
    uniforms (the onboard sampling rule's hash), independent of batch composition."""
    u1 = counter_uniform(seed, ids, 2 * counter)
    u2 = counter_uniform(seed, ids, 2 * counter + 1)
    return np.sqrt(-2.0 * np.log1p(-u1)) * np.cos(2.0 * np.pi * u2)


class BandedPolicy:
    """A policy flown in a banded chunk: it sees each drop's true north coordinate (the band
    shift removed) and, optionally, noisy sensors; ``index`` is passed on unchanged."""

    def __init__(self, policy, offsets, model: WindErrorModel, seed: int, first: int,
                 sensor_period_s: float):
        self.policy, self.offsets = policy, np.asarray(offsets, float)
        self.static = policy.static
        self.model, self.seed, self.first = model, int(seed), int(first)
        self.period = float(sensor_period_s)

    def transition_altitude(self, time_s, state, index=None):
        s = np.array(state, dtype=float, copy=True)
        rows = np.arange(len(s)) if index is None else np.asarray(index)
        s[:, 0] -= self.offsets[rows]
        if self.model.noisy and not self.static:
            k = np.full(len(s), int(round(float(time_s) / self.period)), dtype=np.int64)
            ids = (rows + self.first).astype(np.int64)
            for c in range(6):
                sig = (self.model.sensor_position_noise_m if c < 3
                       else self.model.sensor_velocity_noise_ms)
                if sig > 0:
                    s[:, c] += sig * _normal(self.seed * 7 + c + 1, ids, k)
        return self.policy.transition_altitude(time_s, s, index)
