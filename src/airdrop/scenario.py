"""Declarative scenario files (TOML), validated by one pydantic schema.

The CLI reads these files and every later front end writes them; ``airdrop schema`` prints the
JSON Schema.  A scenario is pure data (no callables): a section's ``build`` makes the library
object of its own fields (``VehicleSpec.build() -> Vehicle``), and :mod:`airdrop.study` puts the
sections together (a simulation, a plan, a study).  See ``docs/scenario.md`` for the format.

File references (``wind.file``) are relative to the scenario file; ``bundled:NAME`` names a file
shipped in ``airdrop/data``.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from . import atmosphere as atm
from . import defaults as dflt
from . import uncertainty as unc
from .costmap.spec import CostmapSpec, parse_costmap
from .errors import InputError
from .io import resolve_path
from .policy_registry import NAMES as POLICY_NAMES, REGISTRY as POLICY_REGISTRY
from .terrain.spec import TerrainSpec, parse_terrain
from .vehicle import INFLATION_MODELS, Canopy, InflationModel, Vehicle, steady_descent_rate
from .wind import ConstantWind, GridWind, WindField, WindProfile



class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class CanopySpec(_Model):
    # physical bounds (issue 15): cargo canopies have C_d 0.4-1.5 and radii up to ~18 m (G-11:
    # 30 m across); outside these no real drop is described and the descent can take for ever
    drag_coefficient: float = Field(gt=0, le=3.0, description="C_d based on S = pi R^2 [-]")
    radius_m: float = Field(ge=0.1, le=50.0, description="fully inflated radius [m]")
    apparent_mass_coefficient: float = Field(dflt.APPARENT_MASS_COEFFICIENT, ge=0, le=10,
                                             description="k_a of Eq. (4)")


class InflationSpec(_Model):
    effective_porosity: float = Field(0.065, ge=0, lt=0.121, description="C_eff of Eq. (14)")
    eta: float = Field(0.1, gt=0, lt=1, description="line-stretch ratio of Eq. (13)/(15)")
    power: Literal[1, 2] = Field(1, description="1: radius law of Eq. (15); 2: Eq. (13)")
    model: Literal[INFLATION_MODELS] = Field(
        "thesis", description="'thesis': the main inflates over t0, Eq. (13)-(15); 'instant': "
        "fully open at the transition (t0 = 0; the other inflation keys are then unused)")


#: Slowest steady main-canopy descent at sea level a scenario may describe [m s-1], Eq. (31):
#: real cargo canopies land at 5-10 m s-1; slower than this a drop from 15 km needs hours of
#: simulated time (a 1e-9 kg package ran for minutes).
MIN_MAIN_DESCENT_RATE_MS = 1.0


class VehicleSpec(_Model):
    mass_kg: float = Field(dflt.PACKAGE_MASS_KG, ge=1.0, le=50_000.0, description="package mass [kg]")
    main: CanopySpec = CanopySpec(drag_coefficient=dflt.MAIN_DRAG_COEFFICIENT,
                                  radius_m=dflt.MAIN_RADIUS_M)
    drogue: CanopySpec = CanopySpec(drag_coefficient=dflt.DROGUE_DRAG_COEFFICIENT,
                                    radius_m=dflt.DROGUE_RADIUS_M)
    inflation: InflationSpec = InflationSpec()

    @model_validator(mode="after")
    def _descends(self):
        v = float(steady_descent_rate(Canopy(**self.main.model_dump()), self.mass_kg, 0.0,
                                      atm.ThesisAtmosphere()))
        if v < MIN_MAIN_DESCENT_RATE_MS:
            raise ValueError(f"vehicle.mass_kg = {self.mass_kg:g} is not allowed: with this main "
                             f"canopy it descends at {v:.3g} m/s at sea level (Eq. 31); must "
                             f"be >= {MIN_MAIN_DESCENT_RATE_MS:g} m/s (a heavier package or a "
                             "smaller canopy)")
        return self

    def build(self) -> Vehicle:
        i = self.inflation
        return Vehicle(self.mass_kg, Canopy(**self.main.model_dump()),
                       Canopy(**self.drogue.model_dump()),
                       InflationModel(i.effective_porosity, i.eta, float(i.power), i.model))


class AtmosphereSpec(_Model):
    model: Literal["thesis", "constant"] = Field(
        "thesis", description="'thesis': Eq. (21); 'constant': uniform density")
    ground_elevation_m: float | None = Field(
        None, ge=-500, le=9000, description="ground above sea level [m] (thesis model); "
        "default: the wind file's ground elevation where it has one (Wyoming station "
        "elevation, dropsonde surface), else 0")
    density_kg_m3: float = Field(atm.RHO0_KG_M3, gt=0, description="for model = 'constant'")

    def ground_for(self, wind=None) -> tuple[float, str]:
        """The ground elevation the density is taken at [m above sea level] and where it comes
        from: this section's ``ground_elevation_m``, else the wind file's (its
        ``source["ground_elevation_m"]``), else sea level."""
        if self.ground_elevation_m is not None:
            return float(self.ground_elevation_m), "[atmosphere] ground_elevation_m"
        g = getattr(wind, "source", {}).get("ground_elevation_m") if wind is not None else None
        if g is not None and np.isfinite(g) and -500.0 <= g <= 9000.0:
            return float(g), "the wind file's ground elevation"
        return 0.0, "sea level (default)"

    def build(self, wind=None) -> atm.Atmosphere:
        """The atmosphere; ``wind`` (the scenario's wind field) supplies the ground elevation
        when this section does not give one."""
        if self.model == "constant":
            return atm.ConstantAtmosphere(self.density_kg_m3)
        return atm.ThesisAtmosphere(self.ground_for(wind)[0])


class WindSpec(_Model):
    kind: Literal["constant", "profile", "grid", "file"] = Field(
        "constant", description="constant wind, altitude profile (CSV), 3D grid (netCDF), or "
        "'file': any weather file airdrop.weather reads (dropsonde, sounding, wrfout, ...)")
    velocity_ms: tuple[float, float, float] = Field(
        (0.0, 0.0, 0.0), description="[north, east, up] for kind = 'constant' [m s-1]")
    file: str | None = Field(None, description="profile CSV or grid netCDF; 'bundled:NAME' "
                             "for a file shipped with airdrop")
    out_of_bounds: Literal["error", "clamp"] = Field(
        "error", description="points outside the data: error, or hold the edge value")
    format: Literal["auto", "dropsonde", "dfile", "wyoming", "spc", "igra2", "csv", "wrfout",
                    "met_em", "cf", "grib", "grid"] = Field("auto", description="kind = 'file': the reader "
                                            "(auto: from the content; docs/weather.md)")
    time: int | str | None = Field(None, description="kind = 'file', gridded data: output "
                                   "index or ISO time (linear between outputs)")
    origin: tuple[float, float] | None = Field(
        None, description="kind = 'file', gridded data: [latitude, longitude] of the frame "
        "origin [deg]; default the model grid's centre")
    box_m: tuple[float, float, float, float] | None = Field(
        None, description="kind = 'file', gridded data: [x_min, x_max, y_min, y_max] [m]")
    resolution_m: float | None = Field(None, gt=0, description="kind = 'file', gridded data: "
                                       "horizontal spacing [m]; default the model's")
    altitude_step_m: float = Field(100.0, gt=0, description="kind = 'file', gridded data: "
                                   "vertical spacing [m]")
    qc: Literal["repair", "strict"] = Field(
        "repair", description="kind = 'file': 'repair' keeps data the reader repaired (and "
        "warns), 'strict' refuses a file with any QC problem (docs/weather.md)")
    vertical: bool | None = Field(
        None, description="kind = 'file': fly the file's vertical wind (true) or not (false); "
        "default: the reader's (grids yes, ASPEN dropsonde w_wind no)")

    @model_validator(mode="after")
    def _needs_file(self):
        if self.kind != "constant" and not self.file:
            raise ValueError(f"wind.file is required for wind.kind = '{self.kind}'")
        return self

    def build(self, base: Path, drop_altitude_m: float | None = None,
              datum_m: float | None = None) -> WindField:
        """The wind field; ``datum_m`` [m above sea level] puts a wrfout's or met_em's heights
        above that datum instead of above each column's ground (a scenario with a terrain,
        docs/terrain.md)."""
        if self.kind == "constant":
            return ConstantWind(self.velocity_ms)
        path = resolve_path(self.file, base)
        if self.kind == "file":
            from .weather import read_wind

            gridded = {"time": self.time, "origin": self.origin, "box_m": self.box_m,
                       "resolution_m": self.resolution_m,
                       "altitude_step_m": self.altitude_step_m}
            fmt = self.format
            if fmt == "auto":
                from .weather import detect_kind

                fmt = detect_kind(path)
            if fmt not in ("wrfout", "met_em", "cf", "grib"):
                gridded = {k: v for k, v in gridded.items() if k != "altitude_step_m"}
            if datum_m is not None and fmt in ("wrfout", "met_em"):
                gridded["datum_m"] = float(datum_m)
            return read_wind(path, fmt, qc=self.qc, vertical=self.vertical,
                             out_of_bounds=self.out_of_bounds,
                             drop_altitude_m=drop_altitude_m, **gridded)
        if self.kind == "profile":
            return WindProfile.read_csv(path, self.out_of_bounds)
        return GridWind.open_netcdf(path, self.out_of_bounds)


class ReleaseSpec(_Model):
    x_m: float = Field(0.0, description="release north [m]")
    y_m: float = Field(0.0, description="release east [m]")
    altitude_m: float = Field(4000.0, gt=0, le=15000, description="release altitude AGL [m]")
    velocity_ms: tuple[float, float, float] | None = Field(
        None, description="[north, east, up] [m s-1]; omit to start at rest relative to the air")
    spread_m: tuple[float, float] = Field(
        (0.0, 0.0), description="half-widths [north, east] of a uniform box of release points "
        "for runs > 1 [m]")


class TransitionSpec(_Model):
    altitude_m: float = Field(dflt.FIXED_TRANSITION_ALTITUDE_M, ge=0,
                              description="fixed main deployment altitude AGL [m]")
    sensor_rate_hz: float = Field(10.0, gt=0, le=1000, description="policy query rate [Hz]")


class LawSpec(_Model):
    distribution: str = Field("norm", description="a scipy.stats distribution name")
    params: dict[str, float] = Field(default_factory=dict,
                                     description="its keyword parameters (loc, scale, ...)")

    def build(self) -> unc.Distribution:
        d = unc.Distribution(self.distribution, dict(self.params))
        d.frozen()  # validate the name and parameters now
        return d


class UncertaintySpec(_Model):
    main_drag_coefficient: LawSpec | None = Field(
        None, description="default: normal around vehicle.main.drag_coefficient, sigma "
        f"{dflt.SIGMA_MAIN_CD:g}")
    wind_magnitude_scale: LawSpec = LawSpec(
        params={"loc": 1.0, "scale": dflt.SIGMA_WIND_SCALE})
    wind_direction_offset_rad: LawSpec = LawSpec(
        params={"loc": 0.0, "scale": dflt.SIGMA_WIND_DIRECTION_RAD})

    def build(self, main_cd: float) -> unc.Uncertainty:
        cd = (self.main_drag_coefficient.build() if self.main_drag_coefficient
              else unc.normal(main_cd, dflt.SIGMA_MAIN_CD))
        return unc.Uncertainty(cd, self.wind_magnitude_scale.build(),
                               self.wind_direction_offset_rad.build())


class RegionSpec(_Model):
    rectangle_m: tuple[float, float, float, float] | None = Field(
        None, description="[x_min, x_max, y_min, y_max] [m]")
    polygon_m: list[tuple[float, float]] | None = Field(None, description="[[x, y], ...] [m]")

    @model_validator(mode="after")
    def _one_shape(self):
        if (self.rectangle_m is None) == (self.polygon_m is None):
            raise ValueError("a region needs exactly one of rectangle_m or polygon_m")
        return self

    def build(self):
        from .distributions import Region

        if self.rectangle_m is not None:
            return Region.rectangle(*self.rectangle_m)
        return Region(self.polygon_m)


class GaussianSpec(_Model):
    kind: Literal["gaussian"]
    mean_m: tuple[float, float] = Field(description="[x, y] [m]")
    covariance_m2: tuple[tuple[float, float], tuple[float, float]] = Field(
        ((1e5, 0.0), (0.0, 1e5)), description="2x2 covariance [m2]")
    weight: float = Field(1.0, gt=0, description="multiplies the density")

    def build(self):
        from .distributions import Gaussian

        return Gaussian(self.mean_m, self.covariance_m2)


class UniformSpec(RegionSpec):
    kind: Literal["uniform"]
    level: float | None = Field(None, gt=0, description="density level (relative); default "
                                "1/area, i.e. unit probability")
    weight: float = Field(1.0, gt=0, description="multiplies the density")

    def build(self):
        from .distributions import Uniform

        return Uniform(RegionSpec.build(self), self.level)


class RasterSpec(_Model):
    kind: Literal["raster"]
    file: str = Field(description="netCDF (x_m, y_m, one 2-D variable) or .npy raster")
    x_m: list[float] | None = Field(None, description="cell centres north, for .npy")
    y_m: list[float] | None = Field(None, description="cell centres east, for .npy")
    weight: float = Field(1.0, gt=0, description="multiplies the density")

    def build(self, base: Path):
        from .distributions import Raster

        return Raster.read(resolve_path(self.file, base), self.x_m, self.y_m)


class CostmapComponentSpec(_Model):
    kind: Literal["costmap"]
    file: str | None = Field(None, description="cost map from `airdrop costmap` (.nc); omit "
                             "to compute the scenario's [costmap] section")
    weight: float = Field(1.0, gt=0, description="multiplies the density")



class ImpactDistributionSpec(_Model):
    purpose: Literal["inverse_cost", "distribution"] = Field(
        "inverse_cost", description="inverse cost map (arg max, Eq. 35) or desired statistical "
        "distribution (sampling, Eq. 36)")
    components: list[GaussianSpec | UniformSpec | RasterSpec | CostmapComponentSpec] = Field(
        default_factory=lambda: [GaussianSpec(kind="gaussian", mean_m=(0.0, 0.0))],
        description="summed: a weighted union")
    exclusions: list[RegionSpec] = Field(default_factory=list,
                                         description="regions forced to zero density")



class PlannerSpec(_Model):
    samples: int = Field(200_000, ge=1, le=50_000_000, description="N, joint-PDF samples")
    sampling: Literal["importance", "sobol", "halton", "random", "grid"] = Field(
        "importance", description="how the joint PDF is discretized: drawn from it "
        "(importance) or spread over its support box")
    z_min_m: float = Field(dflt.Z_T_MIN_M, ge=0, description="z_t,min [m] (Appendix B)")
    z_max_m: float = Field(dflt.Z_T_MAX_M, gt=0, description="z_t,max [m] (Appendix B)")
    resolution_m: float = Field(4.0, gt=0, description="altitude between slices, Delta r [m]")
    bins: tuple[int, int] = Field((60, 60), description="p x q bins per slice")
    estimator: Literal["mass", "thesis"] = Field("mass", description="marginal estimator")
    step_m: float = Field(4.0, gt=0, description="largest RK4 altitude step [m]")
    tol_m: float = Field(1e-3, gt=0, description="BVP tolerance at the ground [m]")
    smooth_bins: float = Field(0.0, ge=0, description="Gaussian smoothing of slices [bins]")
    distribution: ImpactDistributionSpec = ImpactDistributionSpec()

    @model_validator(mode="after")
    def _order(self):
        if self.z_min_m >= self.z_max_m:
            raise ValueError(f"planner.z_min_m = {self.z_min_m:g} is not allowed: must be < "
                             f"planner.z_max_m ({self.z_max_m:g})")
        if min(self.bins) < 1:
            raise ValueError(f"planner.bins = {list(self.bins)} is not allowed: both >= 1")
        return self


class SimulationSpec(_Model):
    time_step_s: float = Field(0.1, ge=0.001, le=1.0,
                               description="RK4 step [s] (thesis: 0.1 s)")
    runs: int = Field(1, ge=1, le=10_000_000, description="number of drops")
    seed: int = Field(0, ge=0, description="root seed of every random draw")
    perturb: bool = Field(False, description="draw uncertain parameters (else nominal)")
    max_time_s: float | None = Field(None, gt=0, le=86_400.0, description="time limit [s]")
    min_deploy_height_m: float | None = Field(
        None, ge=0, le=1e5, description="deployment floor [m above the ground under the "
        "package]: the main opens at the first sensor update this low, whatever the policy "
        "asked (the thesis's z_min + z_inf over a terrain; docs/terrain.md); default none")


class SiteSpec(_Model):
    name: str = Field("", description="drop zone name")
    latitude_deg: float | None = Field(None, ge=-90, le=90,
                                       description="latitude of the frame origin (WGS84) [deg]")
    longitude_deg: float | None = Field(None, ge=-180, le=180,
                                        description="longitude of the frame origin (WGS84) [deg]")


class OnboardSpec(_Model):
    slices: str | None = Field(None, description="slices file from `airdrop plan` (.nc); "
                               "omit to plan them from [planner] at run time")
    selection: Literal["argmax", "sample"] | None = Field(
        None, description="Eq. (35) or Eq. (36); default from planner.distribution.purpose")
    predictor: Literal["quasi_steady", "numerical"] = Field(
        "quasi_steady", description="drogue path predictor")
    z_inf_m: float | None = Field(None, ge=0, le=2000, description="inflation distance z_inf "
                                  "[m]; default: simulated from the inflation model (thesis: "
                                  "130 m)")
    inflation_time_s: float | None = Field(None, ge=0, le=600, description="wind drift during "
                                           "inflation [s]; default: matched to the simulated "
                                           "transient")
    smoothing_m: float = Field(20.0, ge=0, description="Gaussian average of phi_d over altitude "
                               "[m]")
    refine_m: float = Field(40.0, ge=0, description="arg max: re-search this far [m of "
                            "altitude] on the slices' B-spline; 0 = off")
    candidate_step_m: float = Field(4.0, gt=0, description="spacing of candidate z_t [m]")
    hysteresis: float = Field(0.0, ge=0, le=10, description="arg max: relative margin to "
                              "replace a held decision")
    default_altitude_m: float | None = Field(None, ge=0, description="fallback z_t [m]; "
                                             "default 625 m clipped to the window")


PERTURBABLE = ("main_drag_coefficient", "wind_magnitude_scale", "wind_direction_offset_rad")
POLICIES = POLICY_NAMES  # the registry's names (airdrop.policy_registry)


class WindErrorSpec(_Model):
    model: Literal["uniform", "correlated"] = Field(
        "correlated", description='truth wind: "uniform" = the thesis\'s scale/offset only; '
        '"correlated" adds per-run u/v error profiles, Gaussian processes in altitude with the '
        "exponential kernel sigma^2 exp(-|dh|/L) (docs/learning.md)")
    sigma_ms: float = Field(1.0, ge=0, le=50, description="std of each error component "
                             "[m s-1]")
    length_m: float = Field(1000.0, ge=10, le=1e6, description="correlation length L [m]")
    on_top_of_uniform: bool = Field(True, description="keep the uniform scale/offset too")
    sensor_velocity_noise_ms: float = Field(0.0, ge=0, le=20, description="white noise on "
                                             "each measured velocity component [m s-1]")
    sensor_position_noise_m: float = Field(0.0, ge=0, le=1000, description="white noise on "
                                           "each measured position component [m]")

    def build(self):
        from .montecarlo.wind_error import WindErrorModel

        return WindErrorModel(**self.model_dump())


class MonteCarloSpec(_Model):
    runs: int = Field(500, ge=1, le=10_000_000, description="number of runs R")
    seed: int = Field(0, ge=0, description="root seed of the campaign's draws")
    release_area_m: tuple[float, float] = Field(
        (500.0, 500.0), description="[north, east] sides of the uniform box of release points "
        "[m] (thesis: 500 m x 500 m); [0, 0] releases every run at the centre")
    release_centre: Literal["carp", "release"] | tuple[float, float] = Field(
        "carp", description='"carp": the release point whose line of control passes through '
        'the desired distribution\'s highest value; "release": [release] x_m, y_m; or [x, y] [m]')
    perturb: list[Literal[PERTURBABLE]] = Field(
        list(PERTURBABLE), description="parameters drawn per run (Appendix B laws of "
        "[uncertainty]); the others stay nominal")
    policies: list[Literal[POLICIES]] = Field(
        ["fixed", "optimized"], description="; ".join(
            f'"{e.name}": {e.description}' for e in POLICY_REGISTRY.values()))
    target_m: tuple[float, float] | None = Field(
        None, description="centre of the CEPs [x, y] [m]; default: the distribution's highest "
        "value")
    regions: dict[str, RegionSpec] = Field(default_factory=dict,
                                           description="named target regions: fraction of "
                                           "impacts in each")
    roads_m: list[list[tuple[float, float]]] = Field(
        default_factory=list, description="road polylines [[x, y], ...] [m]: distance from "
        "each impact to the nearest")
    workers: int | None = Field(None, ge=1, le=1024, description="worker processes; default "
                                "all cores (the numbers do not depend on it)")
    reference_draws: int = Field(64, ge=1, le=10_000, description="parameter draws per "
                                 "candidate of the reference policy")
    wind_error: WindErrorSpec | None = Field(None, description="truth-wind error model; "
                                             "default the thesis's uniform scale/offset")
    learning_draws: int = Field(64, ge=1, le=4096, description="posterior draws per decision "
                                "of the learning policy")
    learning_exclusion_penalty: float = Field(
        0.0, ge=0.0, le=100.0, description="value of the learning policy's ground map inside "
        "the exclusion zones, as a negative fraction of its peak (0: phi_PI = 0 there)")

    @model_validator(mode="after")
    def _checks(self):
        if min(self.release_area_m) < 0:
            raise ValueError(f"montecarlo.release_area_m = {list(self.release_area_m)} is not "
                             "allowed: both sides must be >= 0")
        if len(set(self.policies)) != len(self.policies) or not self.policies:
            raise ValueError(f"montecarlo.policies = {self.policies} is not allowed: one or "
                             "more distinct policies")
        return self


class Scenario(_Model):
    """A complete drop scenario (the schema of scenario TOML files)."""

    name: str = "scenario"
    description: str = ""
    vehicle: VehicleSpec = VehicleSpec()
    atmosphere: AtmosphereSpec = AtmosphereSpec()
    wind: WindSpec = WindSpec()
    release: ReleaseSpec = ReleaseSpec()
    transition: TransitionSpec = TransitionSpec()
    uncertainty: UncertaintySpec = UncertaintySpec()
    simulation: SimulationSpec = SimulationSpec()
    planner: PlannerSpec = PlannerSpec()
    onboard: OnboardSpec = OnboardSpec()
    montecarlo: MonteCarloSpec = MonteCarloSpec()
    site: SiteSpec = SiteSpec()
    costmap: CostmapSpec | None = Field(None, description="cost map (thesis Ch. 4; "
                                        "docs/costmap.md), used by components of kind "
                                        "'costmap'; its frame origin is [site]'s")
    terrain: TerrainSpec | None = Field(None, description="the ground (docs/terrain.md); "
                                        "default flat at the datum, [atmosphere] "
                                        "ground_elevation_m")

    @model_validator(mode="after")
    def _transition_below_release(self):
        if self.transition.altitude_m > self.release.altitude_m:
            raise ValueError(
                f"transition.altitude_m = {self.transition.altitude_m:g} is not allowed: must be "
                f"<= release.altitude_m ({self.release.altitude_m:g})")
        return self

    @model_validator(mode="after")
    def _costmap_present(self):
        for i, c in enumerate(self.planner.distribution.components):
            if c.kind == "costmap" and c.file is None and self.costmap is None:
                raise ValueError(f"planner.distribution.components[{i}]: kind = 'costmap' "
                                 "without file needs a [costmap] section")
        return self

    @model_validator(mode="after")
    def _terrain_for_slope(self):
        if self.costmap is not None and self.costmap.slope_max_deg is not None and (
                self.terrain is None or self.terrain.kind == "flat"):
            raise ValueError(f"costmap.slope_max_deg = {self.costmap.slope_max_deg:g} needs a "
                             "[terrain] read from a file (kind = 'raster' or 'wrf'): flat "
                             "ground has no slope to exclude")
        return self

    def to_toml(self) -> str:
        """The scenario as TOML text (round-trips through :func:`load_scenario`).

        Written by tomli-w, which quotes and escapes every string and key (names with quotes
        or newlines, a region called ``"drop zone A"``, unicode); unset optional fields are
        left out, so they keep their defaults when the text is read back.
        """
        import tomli_w

        return tomli_w.dumps(self.model_dump(mode="json", exclude_none=True))


def parse_scenario(data: dict, source: str = "scenario") -> Scenario:
    """Validate a dict (parsed TOML) into a :class:`Scenario`; bad input raises
    :class:`~airdrop.errors.InputError` naming the first offending field."""
    if isinstance(data, dict) and isinstance(data.get("costmap"), dict):
        parse_costmap(data["costmap"], source)  # its own one-line messages ([i] indices)
    if isinstance(data, dict) and isinstance(data.get("terrain"), dict):
        parse_terrain(data["terrain"], source)
    try:
        return Scenario.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        field = ".".join(str(p) for p in err["loc"]) or "scenario"
        msg = err["msg"]
        if err["type"] == "extra_forbidden":
            raise InputError(f"{source}: {field}", err.get("input"),
                             "unknown key (see `airdrop schema` for the allowed keys)") from None
        if msg.startswith("Value error, "):  # a cross-field check: its text names the fields
            text = msg[len("Value error, "):]
            raise InputError(field or "scenario", None, text,
                             message=f"{source}: {text}") from None
        raise InputError(f"{source}: {field}", err.get("input"), msg) from None


def load_scenario(path) -> Scenario:
    """Read and validate a scenario TOML file."""
    path = Path(path)
    if not path.is_file():
        raise InputError("scenario file", str(path), "must be an existing TOML file")
    try:
        text = path.read_text(encoding="utf-8")
        data = tomllib.loads(text)
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError("scenario file", str(path), f"must be valid TOML ({exc})") from None
    except OSError as exc:
        raise InputError("scenario file", str(path), f"must be readable ({exc.strerror})") \
            from None
    if not text.strip():
        # an empty file is a mistake (a failed save, a wrong name), not "all defaults": a file
        # that means the defaults says so, e.g. with only ``name = ...``
        raise InputError("scenario file", str(path), "not empty",
                         message=f"scenario file is empty: {path} (write at least name = "
                                 "\"...\" to mean the documented defaults)")
    return parse_scenario(data, path.name)


def json_schema() -> dict:
    """The JSON Schema of scenario files."""
    return Scenario.model_json_schema()
