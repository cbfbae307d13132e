"""What a scenario runs, end to end: its simulation, its plan and its Monte Carlo study.

:mod:`airdrop.scenario` is the schema only; this module puts its sections together.
:func:`simulate_scenario` flies ``[release]`` with the fixed ``[transition]``,
:func:`plan_scenario` runs the planner on ``[planner]``, and :func:`run_study` turns a
:class:`~airdrop.scenario.Scenario` into the comparison the thesis makes (Chapter 5): slices
planned (or read) for the desired distribution, the onboard optimizer built on them, a release
box centred on the CARP, and every policy of ``[montecarlo] policies`` flown on the same seeded
draws.  ``airdrop montecarlo`` is a thin shell over it; the figures and files are written by
:func:`airdrop.outputs.write_study`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .defaults import THESIS_Z_INF_M
from .distributions import ImpactDistribution, Raster, Region
from .errors import InputError
from .model import DropModel
from .montecarlo import CampaignResult, CampaignSpec, run_campaign
from .onboard import DrogueParams, OnboardConfig, SliceTable, WindColumn
from .planner import (PlannerSettings, calibrate_inflation, carp, line_of_control, open_slices,
                      peak_of, plan)
from .policy_registry import PolicyContext, build_policies, check_names, slices_needed
from .policy import FixedAltitude
from .scenario import CostmapComponentSpec, RasterSpec, Scenario, WindErrorSpec, resolve_path
from .simulate import Release, fly
from .uncertainty import Parameters, Uncertainty


@dataclass
class MonteCarloStudy:
    """What :func:`run_study` returns.

    Attributes
    ----------
    scenario : Scenario
    campaign : CampaignResult
        Impacts and metrics per policy.
    target_xy_m : (float, float)
        Centre of the target-centred CEPs [m].
    release_centre_xy_m : (float, float)
        Centre of the release box [m].
    carp : CARP or None
        The computed release point, when ``release_centre = "carp"``.
    line_of_control : LineOfControl
        Nominal impacts for z_t over the window, from the release centre.
    distribution : ImpactDistribution
    regions : dict
        Target regions (name -> Region).
    roads : list of (K, 2) arrays
    slices : dict
        Policy name -> the planner's Slices it flies on.
    onboard : dict
        Policy name -> its OnboardConfig.
    z_inf_m, inflation_time_s : float
        Inflation compensation of the onboard optimizer (:func:`~airdrop.planner.
        inflation_equivalent` unless the scenario sets them).
    wind, vehicle, atmosphere
        The built objects the campaign flew in.
    model : DropModel
        Vehicle, atmosphere, time step, sensor rate and the calibrated inflation compensation.
    ground : Ground
        The datum, the terrain the runs land on and what the altitudes refer to.
    seconds : dict
        Wall time per stage [s].
    warnings : list of str
    policy_context : PolicyContext
        What the policies were built from (:mod:`airdrop.policy_registry`), to build them again.
    """

    scenario: Scenario
    campaign: CampaignResult
    target_xy_m: tuple
    release_centre_xy_m: tuple
    carp: object
    line_of_control: object
    distribution: object
    regions: dict
    roads: list
    slices: dict = field(default_factory=dict)
    onboard: dict = field(default_factory=dict)
    z_inf_m: float = float("nan")
    inflation_time_s: float = float("nan")
    wind: object = None
    vehicle: object = None
    atmosphere: object = None
    seconds: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)
    policy_context: object = None
    model: DropModel | None = None
    ground: Ground | None = None


@dataclass(frozen=True)
class Ground:
    """A scenario's wind, atmosphere and terrain, all on one datum (docs/terrain.md).

    Attributes
    ----------
    wind : WindField
        On altitudes above the datum: a wrfout's or met_em's levels at geopotential height
        minus the datum when the terrain comes from a file.
    atmosphere : Atmosphere
        Density taken at altitude plus ``datum_m``.
    terrain : TerrainTable or None
        Ground heights above the datum, ``None`` for a scenario without ``[terrain]`` (flat at
        the datum, exactly the flat-ground model).
    datum_m : float
        The datum [m above sea level] (:func:`airdrop.terrain.scenario_datum`).
    datum_source : str
        Where the datum comes from.
    notes : list of str
        What was assumed (a wind profile's heights taken as above the datum, ...).
    """

    wind: object
    atmosphere: object
    terrain: object
    datum_m: float
    datum_source: str
    notes: list = field(default_factory=list)

    def reference(self) -> dict:
        """What the outputs say about their altitudes (``metrics.json``, impacts attributes)."""
        return {"datum_elevation_m": self.datum_m, "datum_source": self.datum_source,
                "altitudes": "above the datum (release, transition, impact ground height); "
                             "impact_ground_elevation_m above mean sea level; "
                             "transition_height_agl_m above the ground under the package",
                "terrain_source": "flat at the datum" if self.terrain is None else
                                  "[terrain] heights above the datum"}


def scenario_ground(sc: Scenario, base: Path | None = None,
                    drop_altitude_m: float | None = None) -> Ground:
    """The scenario's wind, atmosphere and terrain on its datum.

    Without ``[terrain]`` this is today's flat-ground model (wind and atmosphere as the
    sections build them).  With ``[terrain]`` the datum is
    :func:`~airdrop.terrain.scenario_datum`'s, the table is
    :func:`~airdrop.terrain.scenario_terrain_table`'s on it, the atmosphere takes density at
    altitude plus the datum, and a wrfout's or met_em's wind is read again with its levels
    above the datum (its heights above each column's ground are wrong by that column's
    ground height over a terrain).
    """
    from .atmosphere import ThesisAtmosphere
    from .terrain import scenario_terrain_table

    base = Path(".") if base is None else base
    if sc.terrain is None:
        wind = sc.wind.build(base, drop_altitude_m)
        datum, where = sc.atmosphere.ground_for(wind)
        return Ground(wind, sc.atmosphere.build(wind), None, datum, where)
    from .terrain import scenario_datum

    on_file = sc.terrain.kind != "flat"
    placed = (sc.site.latitude_deg is not None and sc.site.longitude_deg is not None) or (
        sc.wind.origin is not None)
    if on_file and placed:  # the frame is known without the wind: read it once, on the datum
        table, terrain, datum = scenario_terrain_table(sc, base, None)
        wind = sc.wind.build(base, drop_altitude_m, datum_m=datum)
    else:
        wind = sc.wind.build(base, drop_altitude_m)
        table, terrain, datum = scenario_terrain_table(sc, base, wind)
    where = scenario_datum(sc, terrain if on_file else None, wind)[1]
    notes = []
    src = getattr(wind, "source", {}) or {}
    if on_file and src.get("altitude_reference") == "AGL":
        if src.get("kind") in ("wrfout", "met_em"):  # the frame came from the wind file
            wind = sc.wind.build(base, drop_altitude_m, datum_m=datum)
        elif src.get("ground_elevation_m") is not None:
            notes.append(f"the wind's heights are above its own ground "
                         f"({float(src['ground_elevation_m']):.0f} m above sea level) and are "
                         f"taken as above the datum ({datum:.0f} m)")
    atmosphere = (ThesisAtmosphere(datum) if sc.atmosphere.model == "thesis"
                  else sc.atmosphere.build(wind))
    return Ground(wind, atmosphere, table, datum, where, notes)


def _column(wind, x, y) -> WindColumn:
    """The wind column the flight computer is given: the profile, or a 3D grid's column at
    ``(x, y)`` (the release centre)."""
    v = np.asarray(wind.velocity_ms)
    if v.shape[:2] == (1, 1):
        return WindColumn.from_wind_field(wind)
    h = np.asarray(wind.altitude_m, float)
    w = wind.velocity(np.full(h.size, float(x)), np.full(h.size, float(y)), h)
    return WindColumn(h, w[:, 0], w[:, 1], w[:, 2])


def _drogue(vehicle) -> DrogueParams:
    d = vehicle.drogue
    return DrogueParams(vehicle.mass_kg, d.drag_coefficient, d.radius_m,
                        d.apparent_mass_coefficient)


def run_study(sc: Scenario, base: Path | None = None, *, progress=None,
              executor=None) -> MonteCarloStudy:
    """Run the scenario's ``[montecarlo]`` study.

    Parameters
    ----------
    sc : Scenario
    base : Path, optional
        Directory that relative file names in the scenario are resolved against.
    progress : callable, optional
        ``progress(stage, done, total)``: a stage name with ``done``/``total`` runs flown while
        flying (``None`` before).
    executor : optional
        Where the planner's and the campaign's chunks run (e.g.
        :class:`airdrop.cluster.DaskExecutor`); by default this machine (the campaign on
        ``[montecarlo] workers`` processes).  The numbers do not depend on it.
    """
    base = Path(".") if base is None else base
    say = progress or (lambda stage, done=None, total=None: None)
    mc = sc.montecarlo
    t0 = time.perf_counter()
    seconds, warnings = {}, []
    ground = scenario_ground(sc, base)
    wind = ground.wind
    warnings += ground.notes
    say("calibrating the inflation compensation")
    model = _study_model(sc, wind, ground.atmosphere)
    vehicle, atmosphere = model.vehicle, model.atmosphere
    uncertainty = sc.uncertainty.build(vehicle.main.drag_coefficient)
    distribution = build_distribution(sc, base)
    window = dict(z_min_m=sc.planner.z_min_m, z_max_m=sc.planner.z_max_m)
    say("placing the release point")
    target = tuple(mc.target_m) if mc.target_m is not None else tuple(peak_of(distribution))
    centre, found, loc = _release_centre(sc, wind, model, target, window, warnings)
    seconds["setup"] = time.perf_counter() - t0
    slices = _study_slices(sc, base, distribution, wind, model, say, executor, seconds,
                           warnings, ground)
    configs = _onboard_configs(sc, slices, wind, model, centre,
                               ground.terrain if _file_terrain(sc) else None)
    wind_error = mc.wind_error.build() if mc.wind_error is not None else None
    context = PolicyContext(sc, distribution, wind, vehicle, atmosphere, uncertainty,
                            model.z_inf_m, window, configs, wind_error, ground.terrain)
    policies = build_policies(mc.policies, context)
    regions = {name: r.build() for name, r in mc.regions.items()}
    roads = [np.asarray(r, float) for r in mc.roads_m]
    say("flying", 0, mc.runs * len(policies))
    t1 = time.perf_counter()
    campaign: CampaignResult = run_campaign(
        policies, wind, campaign_spec(sc, centre), target_xy=target, model=model,
        uncertainty=uncertainty, exclusions=distribution.exclusions, regions=regions or None,
        roads=roads or None, workers=mc.workers, executor=executor,
        progress=lambda done, total: say("flying", done, total), wind_error=wind_error,
        terrain=ground.terrain, min_deploy_height_m=sc.simulation.min_deploy_height_m)
    seconds["campaign"] = time.perf_counter() - t1
    seconds["total"] = time.perf_counter() - t0
    for name, ws in campaign.warnings.items():
        warnings += [f"{name}: {w}" for w in ws]
    return MonteCarloStudy(sc, campaign, target, centre, found, loc, distribution, regions,
                           roads, slices, configs, model.z_inf_m, model.inflation_time_s, wind,
                           vehicle, atmosphere, seconds, warnings, context, model, ground)


def _study_model(sc: Scenario, wind, atmosphere) -> DropModel:
    """The study's drop model with its inflation compensation calibrated once; the release
    must lie above the window's top plus z_inf (``atmosphere``: the scenario's over its
    datum, see :func:`scenario_ground`)."""
    ps, ob = sc.planner, sc.onboard
    # the calibrating drop deploys where a mid-window transition deploys: z_t + the thesis's z_inf
    model = calibrate_inflation(drop_model(sc, wind, atmosphere),
                                0.5 * (ps.z_min_m + ps.z_max_m) + THESIS_Z_INF_M,
                                z_inf_m=ob.z_inf_m, inflation_time_s=ob.inflation_time_s)
    if sc.release.altitude_m <= ps.z_max_m + model.z_inf_m:
        raise InputError("release.altitude_m", sc.release.altitude_m,
                         f"must be above planner.z_max_m + z_inf "
                         f"({ps.z_max_m + model.z_inf_m:.0f} m) for a Monte Carlo study")
    return model


def _release_centre(sc: Scenario, wind, model: DropModel, target, window, warnings) -> tuple:
    """``(centre, carp, line_of_control)``: the computed release point when ``release_centre
    = "carp"`` (its warnings join ``warnings``), else the given centre and its line of
    control (``carp`` None)."""
    mc, h = sc.montecarlo, sc.release.altitude_m
    kw = dict(vehicle=model.vehicle, atmosphere=model.atmosphere, z_inf_m=model.z_inf_m,
              **window)
    if mc.release_centre == "carp":
        found = carp(np.asarray(target), wind, h, **kw)
        warnings += list(found.warnings)
        return tuple(float(v) for v in found.release_xy_m), found, found.line_of_control
    centre = ((sc.release.x_m, sc.release.y_m) if mc.release_centre == "release"
              else tuple(mc.release_centre))
    return centre, None, line_of_control(centre, h, wind, **kw)


def _study_slices(sc: Scenario, base, distribution, wind, model: DropModel, say, executor,
                  seconds, warnings, ground) -> dict:
    """The slices the policies fly on (:func:`~airdrop.policy_registry.slices_needed`), planned
    (on ``ground``, the :class:`Ground` of :func:`scenario_ground`) or read; their wall times
    join ``seconds`` and the planner's warnings ``warnings``."""
    slices, ob = {}, sc.onboard
    wants = slices_needed(sc.montecarlo.policies)
    if "optimized" in wants:
        t1 = time.perf_counter()
        if ob.slices is not None:
            say("reading the slices")
            slices["optimized"] = open_slices(resolve_path(ob.slices, base))
        else:
            result = plan_scenario(sc, base, progress=lambda stage: say(f"planning: {stage}"),
                                   executor=executor, ground=ground)
            warnings += result.warnings
            slices["optimized"] = result.slices
        seconds["plan"] = time.perf_counter() - t1
    if "no_uncertainty" in wants:
        # thesis Case 8: the PDF propagated as if every parameter were known exactly
        t1 = time.perf_counter()
        cd = model.vehicle.main.drag_coefficient
        result = plan(distribution, wind, uncertainty=Uncertainty.none(cd),
                      vehicle=model.vehicle, atmosphere=model.atmosphere,
                      settings=planner_settings(sc),
                      progress=lambda stage: say(f"planning without uncertainty: {stage}"),
                      executor=executor)
        warnings += result.warnings
        slices["no_uncertainty"] = result.slices
        seconds["plan_no_uncertainty"] = time.perf_counter() - t1
    return slices


def _onboard_configs(sc: Scenario, slices: dict, wind, model: DropModel, centre,
                     terrain=None) -> dict:
    """Slices name -> the OnboardConfig of ``[onboard]`` on those slices, with the wind
    column at the release centre, the model's inflation compensation and ``terrain`` (the
    ground table under a file terrain, else None)."""
    ob = sc.onboard
    column = _column(wind, *centre)
    ground = float(getattr(model.atmosphere, "ground_elevation_m", 0.0))
    return {name: OnboardConfig(
        SliceTable.from_slices(s), column, _drogue(model.vehicle), z_inf_m=model.z_inf_m,
        inflation_time_s=model.inflation_time_s, selection=ob.selection,
        default_altitude_m=ob.default_altitude_m, candidate_step_m=ob.candidate_step_m,
        hysteresis=ob.hysteresis, smoothing_m=ob.smoothing_m, refine_m=ob.refine_m,
        predictor=ob.predictor, seed=sc.montecarlo.seed,
        update_interval_s=model.update_interval_s, ground_elevation_m=ground, terrain=terrain)
        for name, s in slices.items()}


def drop_model(sc: Scenario, wind, atmosphere=None) -> DropModel:
    """The scenario's drop model: its vehicle, ``atmosphere`` (default the atmosphere over
    ``wind``'s ground: density above the wind file's ground if it has one; a
    :class:`Ground`'s over a terrain), ``[simulation] time_step_s`` and ``[transition]
    sensor_rate_hz``."""
    atmosphere = sc.atmosphere.build(wind) if atmosphere is None else atmosphere
    return DropModel(sc.vehicle.build(), atmosphere, sc.simulation.time_step_s,
                     sc.transition.sensor_rate_hz)


def _file_terrain(sc: Scenario) -> bool:
    return sc.terrain is not None and sc.terrain.kind != "flat"


def campaign_spec(sc: Scenario, centre) -> CampaignSpec:
    """What the scenario's campaign draws, released about ``centre`` (north, east) [m]."""
    mc = sc.montecarlo
    return CampaignSpec(runs=mc.runs, seed=mc.seed, release_xy_m=tuple(centre),
                        release_half_width_m=(0.5 * mc.release_area_m[0],
                                              0.5 * mc.release_area_m[1]),
                        release_altitude_m=sc.release.altitude_m, perturb=tuple(mc.perturb))


def fly_on_study_draws(study: MonteCarloStudy, policies: dict, *, workers=None,
                       ci: bool = False) -> CampaignResult:
    """Fly more ``policies`` (name -> TransitionPolicy) on a finished study's own draws: the
    same release points, parameters and truth winds as its campaign (bootstrap intervals of
    the CEPs with ``ci``).  ``workers`` defaults to the scenario's."""
    sc = study.scenario
    mc = sc.montecarlo
    return run_campaign(
        policies, study.wind, campaign_spec(sc, study.release_centre_xy_m),
        target_xy=study.target_xy_m, model=study.model,
        uncertainty=sc.uncertainty.build(study.vehicle.main.drag_coefficient),
        ci=ci, workers=mc.workers if workers is None else workers,
        wind_error=mc.wind_error.build() if mc.wind_error is not None else None,
        terrain=None if study.ground is None else study.ground.terrain,
        min_deploy_height_m=sc.simulation.min_deploy_height_m)


def montecarlo_overrides(spec, policies=None, wind_error=None) -> dict:
    """``[montecarlo]`` fields changed by ``airdrop montecarlo --policy ... --wind-error ...``.

    ``spec`` is the scenario's ``MonteCarloSpec`` (duck-typed: ``wind_error`` and
    ``model_copy``); names are checked here so a typo is one ``InputError`` line.
    """
    out = {}
    if policies:
        out["policies"] = check_names("--policy", policies)
    if wind_error is not None:
        if wind_error not in ("uniform", "correlated"):
            raise InputError("--wind-error", wind_error, "must be 'uniform' or 'correlated'")
        base = spec.wind_error or WindErrorSpec()
        out["wind_error"] = base.model_copy(update={"model": wind_error})
    return out


def simulate_scenario(sc: Scenario, base: Path | None = None, record_history: bool = False):
    """Build everything and fly the scenario's drops with its fixed ``[transition]`` altitude
    (:func:`airdrop.simulate.fly`); the impacts carry the scenario's TOML."""
    base = Path(".") if base is None else base
    ground = scenario_ground(sc, base, sc.release.altitude_m)
    model = drop_model(sc, ground.wind, ground.atmosphere)
    result = fly(_release(sc), FixedAltitude(sc.transition.altitude_m), ground.wind, model,
                 _parameters(sc, model.vehicle), max_time_s=sc.simulation.max_time_s,
                 record_history=record_history, terrain=ground.terrain,
                 min_deploy_height_m=sc.simulation.min_deploy_height_m)
    result.warnings[:0] = ground.notes
    result.impacts.attrs.update(ground.reference())  # beside simulate's own "terrain" extent
    result.impacts.attrs["scenario"] = sc.to_toml()
    result.impacts.attrs["scenario_name"] = sc.name
    return result


def _release(sc: Scenario) -> Release:
    """``[release]``, spread over ``[simulation] runs`` from the simulation's seed."""
    r, n = sc.release, sc.simulation.runs
    if n > 1 and any(r.spread_m):
        rng = np.random.default_rng(np.random.SeedSequence(sc.simulation.seed).spawn(2)[1])
        x = r.x_m + rng.uniform(-1, 1, n) * r.spread_m[0]
        y = r.y_m + rng.uniform(-1, 1, n) * r.spread_m[1]
        return Release(x, y, r.altitude_m, r.velocity_ms)
    return Release(r.x_m, r.y_m, r.altitude_m, r.velocity_ms)


def _parameters(sc: Scenario, vehicle) -> Parameters:
    """The runs' parameters: nominal, or drawn from ``[uncertainty]`` with the seed."""
    n = sc.simulation.runs
    if not sc.simulation.perturb:
        return Parameters.nominal(vehicle.main.drag_coefficient, n)
    seed = np.random.SeedSequence(sc.simulation.seed).spawn(2)[0]
    return sc.uncertainty.build(vehicle.main.drag_coefficient).sample(n, seed)


def plan_scenario(sc: Scenario, base: Path | None = None, progress=None, executor=None,
                  ground: Ground | None = None):
    """Build everything and run the offline planner (:func:`airdrop.planner.plan`;
    ``executor``: where its chunks run, e.g. :class:`airdrop.cluster.DaskExecutor`); the slices
    carry the scenario's TOML.  The planner plans over flat ground at the datum (the
    scenario's :class:`Ground`: with a ``[terrain]``, the wind and density on its datum)."""
    base = Path(".") if base is None else base
    vehicle = sc.vehicle.build()
    ground = scenario_ground(sc, base) if ground is None else ground
    result = plan(build_distribution(sc, base), ground.wind,
                  uncertainty=sc.uncertainty.build(vehicle.main.drag_coefficient),
                  vehicle=vehicle, atmosphere=ground.atmosphere,
                  settings=planner_settings(sc), progress=progress, executor=executor)
    result.slices.attrs["scenario"] = sc.to_toml()
    result.slices.attrs["scenario_name"] = sc.name
    return result


def planner_settings(sc: Scenario) -> PlannerSettings:
    """The ``[planner]`` section, with ``[simulation] seed``, as PlannerSettings."""
    ps = sc.planner
    return PlannerSettings(ps.samples, ps.sampling, ps.z_min_m, ps.z_max_m, ps.resolution_m,
                           ps.bins, ps.estimator, ps.step_m, ps.tol_m, ps.smooth_bins,
                           sc.simulation.seed)


def build_distribution(sc: Scenario, base: Path | None = None) -> ImpactDistribution:
    """The desired impact distribution of ``[planner.distribution]``: cost-map components
    computed from ``[costmap]`` in the frame of ``[site]``, whose exclusion polygons join the
    section's ``exclusions``."""
    base = Path(".") if base is None else base
    spec, s = sc.planner.distribution, sc.site
    site = ((s.latitude_deg, s.longitude_deg)
            if s.latitude_deg is not None and s.longitude_deg is not None else None)
    terrain = None
    if sc.terrain is not None and sc.costmap is not None and (
            sc.costmap.slope_max_deg is not None):
        tspec = sc.terrain
        terrain = lambda origin: tspec.build(base, origin=origin)  # noqa: E731
    comps, excl = [], [r.build() for r in spec.exclusions]
    for c in spec.components:
        if isinstance(c, CostmapComponentSpec):
            raster, cm = costmap_raster(c, base, sc.costmap, site, terrain)
            comps.append(raster)
            excl += [Region(r) for r in cm.exclusion_rings()]
        else:
            comps.append(c.build(base) if isinstance(c, RasterSpec) else c.build())
    return ImpactDistribution(comps, [c.weight for c in spec.components], excl, spec.purpose)


def costmap_raster(component: CostmapComponentSpec, base: Path, costmap=None, site=None,
                   terrain=None):
    """A cost-map component as ``(Raster, CostMap)`` (values as density): read from its
    ``file`` or computed from the scenario's ``[costmap]`` section in the frame of ``site``
    (``(lat, lon)``), whose origin it must share; ``terrain`` (``origin -> Terrain``) serves
    ``costmap.slope_max_deg``."""
    from .costmap import compute_costmap, read_costmap

    if component.file is not None:
        cm = read_costmap(resolve_path(component.file, base))
    elif costmap is None:
        raise InputError("planner.distribution.components", "costmap",
                         "kind = 'costmap' without file needs a [costmap] section")
    else:
        cm = compute_costmap(costmap, base, origin=site if costmap.origin is None else None,
                             terrain=terrain)
    if site is not None and max(abs(cm.origin[0] - site[0]),
                                abs(cm.origin[1] - site[1])) > 1e-9:
        raise InputError("costmap.origin", list(cm.origin), f"must equal [site] "
                         f"{list(site)} (or be left out): one frame for map and drop")
    return Raster(cm.x, cm.y, cm.values), cm
