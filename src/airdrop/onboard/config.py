"""Configuration of the onboard optimizer: one frozen object, validated once before flight."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .physics import DrogueParams
from .table import SliceTable
from .terrain import GroundTable
from .wind import WindColumn

SELECTIONS = ("argmax", "sample")
PREDICTORS = ("quasi_steady", "numerical")
#: The rule each slice purpose calls for: Eq. (35) for an inverse cost map, Eq. (36) for a
#: desired impact distribution.
SELECTION_FOR_PURPOSE = {"inverse_cost": "argmax", "distribution": "sample"}
_TOL_M = 1e-6
#: The fallback transition altitude when none is given [m above ground]: the thesis's fixed
#: baseline, a copy of :data:`airdrop.defaults.FIXED_TRANSITION_ALTITUDE_M` (this module imports
#: nothing of the package; ``tests/unit/test_defaults.py`` keeps the two equal).
DEFAULT_ALTITUDE_M = 625.0


def _num(name, value, lo=-math.inf, hi=math.inf, lo_open=False):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"onboard.{name} = {value!r}: must be a number") from None
    if not math.isfinite(v) or v < lo or v > hi or (lo_open and v == lo):
        raise ValueError(f"onboard.{name} = {value!r}: must be finite and in "
                         f"{'(' if lo_open else '['}{lo:g}, {hi:g}]")
    return v


@dataclass(frozen=True, eq=False)
class OnboardConfig:
    """Everything the flight computer needs, numpy arrays and floats only.

    Parameters
    ----------
    table : SliceTable
        The planner's slices.
    wind : WindColumn
        Wind forecast for the drop (altitude only), used to predict the drogue descent.
    drogue : DrogueParams
        Package and drogue (Appendix B by default).
    z_min_m, z_max_m : float, optional
        z_t,min and z_t,max [m]; default to the table's altitude range and must lie inside it.
    z_inf_m : float
        Inflation distance z_inf [m] (thesis: 130 m): the main is deployed at z_t* + z_inf so the
        package is in steady main descent by z_t*.
    inflation_time_s : float
        Time [s] the package takes to fall z_inf after deployment; during it the package keeps
        drifting with the wind, so phi_d(z) is read at the drogue position predicted at
        z + z_inf plus ``wind x inflation_time_s``.  5.8 s is what :mod:`airdrop.simulate` gives
        the Appendix B package for z_inf = 130 m (deployments at 370-1130 m: 5.7-6.0 s).
        0 reads the slice exactly at the predicted deployment point.
    selection : {"argmax", "sample"}, optional
        Eq. (35) or Eq. (36); defaults from ``table.purpose``.
    default_altitude_m : float, optional
        Transition altitude when nothing better is known (bad sensors before any decision, a
        predicted path that meets no density); defaults to 625 m (the thesis's fixed baseline)
        clipped to [z_min, z_max].
    candidate_step_m : float
        Spacing of candidate transition altitudes [m] (the current altitude minus z_inf is
        always one more candidate).
    hysteresis : float
        Arg-max rule: a held decision is replaced only by a candidate whose phi_d exceeds the
        held decision's (re-evaluated with the new prediction) by this relative margin.
    smoothing_m : float
        Standard deviation [m of altitude] of a Gaussian kernel average of phi_d(z) before the
        selection; 0 selects on the raw phi_d as the thesis does.  The planner's slices are noisy
        (Fig. 5.4: 5-15 % between neighbouring bins at N = 200,000) and the arg max of a broad
        peak follows the noise; 20 m (a few slice steps, less than one 50 m bin along the
        path) removes most of it.  Candidates above the window are evaluated along the
        backward-extended drogue path for the average, so it stays centred at the window's top.
    refine_m : float
        Arg-max rule: after the arg max on the bilinear slices, search again within this many
        metres of altitude about it on the slices' quadratic B-spline
        (:meth:`SliceTable.density_spline`), with the same smoothing.  A bilinear surface peaks
        only at bin centres, so without it the choice of a broad peak is off by up to half a bin
        (here 20-30 m on the ground, the same way for every drop: a bias).  It runs once the
        package is within ``refine_m + z_inf`` plus two updates' fall of the choice (only then
        can the refined choice fire; higher up every update re-decides anyway).  0: off.
    predictor : {"quasi_steady", "numerical"}
    lag_correction : bool
        First-order lag corrections in the quasi-steady predictor.
    seed : int
        Seed of the sampling rule's random numbers: each drop's uniform at each update is a
        hash of (seed, drop id, the drop's update count), whatever else is in the batch.
    update_interval_s : float
        Expected time between updates [s], used by the sampling rule until two updates have
        been seen.
    ground_elevation_m : float
        Ground elevation above sea level [m] (density, Eq. 21).
    min_altitude_m, max_altitude_m, max_speed_ms, max_distance_m : float
        Plausibility limits of sensor data; values outside them count as invalid.
    drift_step_m : float
        Altitude step of the precomputed drift table [m].
    terrain : GroundTable, optional
        Ground heights above the datum (:mod:`airdrop.onboard.terrain`; any object with the
        fields of :class:`airdrop.core.terrain.TerrainTable` is converted).  Positions and
        altitudes measured by the package are in the same frame: altitude above the datum,
        whose elevation is ``ground_elevation_m``.
    min_height_agl_m : float, optional
        The thesis's z_min above the **local** ground: z_t* is never below the ground under the
        package plus this [m] (so the main is deployed at least ``min_height_agl_m + z_inf_m``
        above it), even above z_max; where the ground is unknown, above the table's highest
        ground.  Defaults to ``z_min_m`` when ``terrain`` is given (the flat-ground meaning of
        z_min, now measured from the ground below); without ``terrain`` the ground is flat at
        the datum.  None without terrain: no floor beyond [z_min, z_max].
    """

    table: SliceTable
    wind: WindColumn
    drogue: DrogueParams = field(default_factory=DrogueParams)
    z_min_m: float | None = None
    z_max_m: float | None = None
    z_inf_m: float = 130.0
    inflation_time_s: float = 5.8
    selection: str | None = None
    default_altitude_m: float | None = None
    candidate_step_m: float = 4.0
    hysteresis: float = 0.0
    smoothing_m: float = 20.0
    refine_m: float = 40.0
    predictor: str = "quasi_steady"
    lag_correction: bool = True
    seed: int = 0
    update_interval_s: float = 0.1
    ground_elevation_m: float = 0.0
    min_altitude_m: float = -100.0
    max_altitude_m: float = 12000.0
    max_speed_ms: float = 200.0
    max_distance_m: float = 1.0e6
    drift_step_m: float = 1.0
    terrain: GroundTable | None = None
    min_height_agl_m: float | None = None

    def __post_init__(self):
        if not isinstance(self.table, SliceTable):
            raise ValueError("onboard.table: must be a SliceTable (SliceTable.from_slices(...))")
        if not isinstance(self.wind, WindColumn):
            raise ValueError("onboard.wind: must be a WindColumn")
        if not isinstance(self.drogue, DrogueParams):
            raise ValueError("onboard.drogue: must be DrogueParams")
        lo, hi = self.table.z_range_m
        s = object.__setattr__
        z_min = _num("z_min_m", lo if self.z_min_m is None else self.z_min_m, 0.0)
        z_max = _num("z_max_m", hi if self.z_max_m is None else self.z_max_m, 0.0)
        if not z_min < z_max:
            raise ValueError(f"onboard.z_min_m = {z_min:g}: must be below z_max_m = {z_max:g}")
        if z_min < lo - _TOL_M or z_max > hi + _TOL_M:
            raise ValueError(f"onboard: [z_min_m, z_max_m] = [{z_min:g}, {z_max:g}] must lie "
                             f"inside the slices' altitudes [{lo:g}, {hi:g}]")
        s(self, "z_min_m", z_min)
        s(self, "z_max_m", z_max)
        s(self, "z_inf_m", _num("z_inf_m", self.z_inf_m, 0.0, 5000.0))
        s(self, "inflation_time_s", _num("inflation_time_s", self.inflation_time_s, 0.0, 600.0))
        sel = SELECTION_FOR_PURPOSE[self.table.purpose] if self.selection is None \
            else str(self.selection)
        if sel not in SELECTIONS:
            raise ValueError(f"onboard.selection = {sel!r}: must be one of {SELECTIONS}")
        s(self, "selection", sel)
        default = min(max(DEFAULT_ALTITUDE_M, z_min), z_max) if self.default_altitude_m is None \
            else self.default_altitude_m
        s(self, "default_altitude_m", _num("default_altitude_m", default, z_min, z_max))
        s(self, "candidate_step_m", _num("candidate_step_m", self.candidate_step_m, 0.0,
                                         z_max - z_min, lo_open=True))
        s(self, "hysteresis", _num("hysteresis", self.hysteresis, 0.0, 10.0))
        s(self, "smoothing_m", _num("smoothing_m", self.smoothing_m, 0.0, z_max - z_min))
        s(self, "refine_m", _num("refine_m", self.refine_m, 0.0, z_max - z_min))
        if self.predictor not in PREDICTORS:
            raise ValueError(f"onboard.predictor = {self.predictor!r}: must be one of "
                             f"{PREDICTORS}")
        s(self, "lag_correction", bool(self.lag_correction))
        s(self, "seed", int(self.seed))
        s(self, "update_interval_s", _num("update_interval_s", self.update_interval_s, 0.0,
                                          60.0, lo_open=True))
        s(self, "ground_elevation_m", _num("ground_elevation_m", self.ground_elevation_m,
                                           -500.0, 9000.0))
        s(self, "min_altitude_m", _num("min_altitude_m", self.min_altitude_m))
        s(self, "max_altitude_m", _num("max_altitude_m", self.max_altitude_m,
                                       z_max + self.z_inf_m, 40000.0))
        if not self.min_altitude_m < z_min:
            raise ValueError("onboard.min_altitude_m: must be below z_min_m")
        s(self, "max_speed_ms", _num("max_speed_ms", self.max_speed_ms, 0.0, lo_open=True))
        s(self, "max_distance_m", _num("max_distance_m", self.max_distance_m, 0.0,
                                       lo_open=True))
        s(self, "drift_step_m", _num("drift_step_m", self.drift_step_m, 0.0, 100.0,
                                     lo_open=True))
        terrain = self.terrain
        if terrain is not None and not isinstance(terrain, GroundTable):
            try:
                terrain = GroundTable.from_table(terrain)
            except AttributeError:
                raise ValueError("onboard.terrain: must be a GroundTable (or a TerrainTable)") \
                    from None
        if terrain is None and self.min_height_agl_m is not None:
            terrain = GroundTable(0.0, 0.0, 1.0, 1.0, [[0.0]])     # flat at the datum
        s(self, "terrain", terrain)
        if terrain is not None:
            agl = z_min if self.min_height_agl_m is None else self.min_height_agl_m
            s(self, "min_height_agl_m", _num("min_height_agl_m", agl, 0.0, 5000.0))

    @property
    def terrain_ceiling_m(self) -> float:
        """The transition floor where the ground under the package is unknown: the table's
        highest ground plus ``min_height_agl_m`` [m above the datum]; -inf without terrain."""
        if self.terrain is None:
            return -math.inf
        return self.terrain.max_height_m + self.min_height_agl_m

    def fallback_altitude_m(self) -> float:
        """The transition altitude of a fallback with no decision to keep: the default, raised
        to :attr:`terrain_ceiling_m` [m above the datum]."""
        return max(self.default_altitude_m, self.terrain_ceiling_m)
