"""What the studio's "Run" button does: cost map -> plan -> closed-loop Monte Carlo -> files.

:func:`run_scenario` computes the scenario's ``[costmap]``, writes it as ``costmap.nc`` (and a
figure) into the run's folder, makes it the planner's desired distribution (an inverse cost map,
thesis Eq. (35), whose exclusion polygons count as exclusion hits and whose roads give the road
distance metrics), then runs :func:`airdrop.study.run_study` and :func:`airdrop.outputs.
write_study` exactly as ``airdrop montecarlo`` does.  :func:`default_scenario` is the small,
quick scenario the page starts from.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from ..costmap import compute_costmap, parse_costmap, plot_costmap
from ..costmap.geo import LocalFrame
from ..io import jsonable, write_text
from ..outputs import write_study
from ..scenario import CostmapComponentSpec, RegionSpec, Scenario, parse_scenario
from ..study import run_study
from .layers import study_layers
from .maps import COMPUTE_LOCK, MapStore

#: Sizes of the studio's default scenario: a run finishes in tens of seconds on two cores.
STUDIO_SAMPLES = 20_000
STUDIO_RUNS = 20
STUDIO_BINS = (40, 40)


def default_costmap(default_map: str, maps: MapStore) -> dict:
    """The ``[costmap]`` table the page starts from: the default map in road mode with all
    roads equal (valid before anything is drawn), 250 x 250 cells."""
    info = maps.describe(default_map)
    spec = parse_costmap({"map": default_map, "origin": info["origin"], "mode": "roads",
                          "roads": {"all_roads_equal": True}})
    return spec.model_dump(mode="json", exclude_none=True)


def default_scenario(default_map: str, maps: MapStore) -> Scenario:
    """The page's starting scenario: the Appendix B vehicle from 4,000 m in a 5 m/s easterly
    wind over the default map, with planner and Monte Carlo sizes small enough for a
    tens-of-seconds run (``STUDIO_SAMPLES``, ``STUDIO_RUNS``, one worker)."""
    cm = default_costmap(default_map, maps)
    data = {"name": "studio", "description": "made with airdrop studio",
            "wind": {"kind": "constant", "velocity_ms": [0.0, 5.0, 0.0]},
            "planner": {"samples": STUDIO_SAMPLES, "bins": list(STUDIO_BINS),
                        "distribution": {"purpose": "inverse_cost",
                                         "components": [{"kind": "costmap"}]}},
            "montecarlo": {"runs": STUDIO_RUNS, "workers": 1, "policies": ["fixed", "optimized"],
                           "release_area_m": [200.0, 200.0]},
            "site": {"latitude_deg": cm["origin"][0], "longitude_deg": cm["origin"][1]},
            "costmap": cm}
    return parse_scenario(data, "studio defaults")


def _costmap_table(sc: Scenario):
    cm = getattr(sc, "costmap", None)
    if cm is None:
        from ..errors import InputError

        raise InputError("scenario.costmap", None, "a [costmap] table is needed to run from "
                         "the studio (draw zones or pick a road network)")
    return cm


def study_scenario(sc: Scenario, costmap, costmap_file: Path) -> Scenario:
    """``sc`` with the computed cost map as the planner's desired distribution.

    Components of kind ``"costmap"`` read ``costmap_file`` (the same values the scenario's
    ``[costmap]`` gives; their exclusion polygons join the distribution's exclusions, forced to
    zero and counted as hits); a scenario without such a component gets one in place of its
    components.  In road mode the selected roads become ``montecarlo.roads_m`` (distance-to-
    road metrics) and, with an impact point, the CEPs are centred on it; constant-probability
    regions are reported as target regions.
    """
    spec = costmap.spec
    frame = LocalFrame(costmap.origin)
    dist = sc.planner.distribution
    comp = CostmapComponentSpec(kind="costmap", file=str(costmap_file))
    comps = [comp if c.kind == "costmap" and c.file is None else c for c in dist.components]
    if not any(c.kind == "costmap" for c in comps):
        comps = [comp]
    dist = dist.model_copy(update={"components": comps})
    mc = {}
    regions = {f"constant_{i + 1}": RegionSpec(polygon_m=[tuple(p) for p in
                                                          frame.from_crs(z.polygon, spec.crs)])
               for i, z in enumerate(spec.constant)}
    if regions:
        mc["regions"] = {**sc.montecarlo.regions, **regions}
    if costmap.impact_xy is not None and sc.montecarlo.target_m is None:
        mc["target_m"] = tuple(float(v) for v in costmap.impact_xy)
    if spec.mode == "roads" and not sc.montecarlo.roads_m:
        from ..costmap import load_map

        x0, x1, y0, y1 = costmap.extent
        with COMPUTE_LOCK:
            md = load_map(spec.map, costmap.origin)
        roads = []
        for r in md.select_roads(spec.roads.highways):
            xy = np.asarray(r.xy, float)
            near = ((xy[:, 0] > x0 - 200) & (xy[:, 0] < x1 + 200) & (xy[:, 1] > y0 - 200)
                    & (xy[:, 1] < y1 + 200))
            if near.any() and len(xy) >= 2:
                roads.append([tuple(p) for p in np.round(xy, 2)])
        mc["roads_m"] = roads
    update = {"planner": sc.planner.model_copy(update={"distribution": dist})}
    if mc:
        update["montecarlo"] = sc.montecarlo.model_copy(update=mc)
    if sc.site.latitude_deg is None or sc.site.longitude_deg is None:
        update["site"] = sc.site.model_copy(update={"latitude_deg": costmap.origin[0],
                                                    "longitude_deg": costmap.origin[1]})
    return sc.model_copy(update=update)


def run_scenario(sc: Scenario, workdir: Path, folder: Path, maps: MapStore, progress):
    """Run the studio's plan + Monte Carlo for ``sc`` into ``folder``.

    Parameters
    ----------
    sc : Scenario
        With a ``[costmap]`` table; relative files are resolved against ``workdir``.
    workdir : Path
    folder : Path
        Output folder of this run (created).
    maps : MapStore
        Confines the cost map's map file to the working folder.
    progress : callable
        ``progress(stage, done=None, total=None)``.

    Returns
    -------
    metrics : dict
        Per policy (as in ``metrics.json``), plus ``mean_costmap_value``: the cost map's mean
        value at the impacts.
    files : dict
        Name -> file name inside ``folder``.
    """
    folder = Path(folder)
    progress("costmap")
    spec = _costmap_table(sc)
    spec = spec.model_copy(update={"map": str(maps.path(spec.map))})
    with COMPUTE_LOCK:
        costmap = compute_costmap(spec, workdir)
    folder.mkdir(parents=True, exist_ok=True)  # only once the cost map is known to be good
    nc = costmap.to_netcdf(folder / "costmap.nc")
    plot_costmap(costmap, folder / "costmap.png", title=f"{sc.name}: cost map")
    # relative to the working folder: no server path in the files the page is served
    nc_name = Path(os.path.relpath(nc, Path(workdir))).as_posix()
    run = study_scenario(sc.model_copy(update={"costmap": spec}), costmap, nc_name)
    study = run_study(run, workdir, progress=progress)
    progress("writing")
    paths = write_study(study, folder)
    paths["scenario"] = write_text(folder / "scenario.toml", sc.to_toml())
    site = run.site
    paths["layers"] = write_text(folder / "layers.geojson", json.dumps(
        study_layers(study, (site.latitude_deg, site.longitude_deg)), allow_nan=False,
        separators=(",", ":")) + "\n")
    metrics = jsonable(study.campaign.metrics)
    from ..distributions import Raster

    raster = Raster(costmap.x, costmap.y, costmap.values)
    for name, ds in study.campaign.impacts.items():
        x, y = ds.impact_x_m.values, ds.impact_y_m.values
        ok = np.isfinite(x) & np.isfinite(y)
        metrics[name]["mean_costmap_value"] = (float(np.mean(raster.density(x[ok], y[ok])))
                                               if ok.any() else None)
    files = {"costmap": "costmap.png", "costmap_nc": "costmap.nc"}
    files.update({k: Path(p).name for k, p in paths.items()})
    return metrics, files
