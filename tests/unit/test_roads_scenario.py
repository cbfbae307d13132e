"""The bundled road scenario (``examples/roads_kotka.toml``: the demo's, and Table 5.2 of
``airdrop reproduce``) and :func:`airdrop.costmap.road_polylines`, the roads its distance
metric is measured against.

Independent checks: the polylines are the selected drivable OSM ways clipped to the region,
recomputed here with shapely from the map's own ways; the Monte Carlo metric's distances
(numpy, :func:`airdrop.montecarlo.metrics.distance_to_polylines`) agree with the cost map's
distance layer (a numba kernel) and with shapely at the cell centres; the file's release point
is where the simulator's nominal fixed 625 m drop lands on A.
"""

from importlib import resources
from pathlib import Path

import numpy as np
import pytest
import shapely

from airdrop.costmap import compute_costmap, load_map, road_polylines
from airdrop.errors import InputError
from airdrop.montecarlo.metrics import distance_to_polylines
from airdrop.policy import FixedAltitude
from airdrop.reproduce.cases import FULL, QUICK, roads_scenario
from airdrop.scenario import load_scenario, parse_scenario
from airdrop.simulate import Release, simulate

TOML = Path(str(resources.files("airdrop") / "examples" / "roads_kotka.toml"))


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(TOML)


def site(sc):
    return (sc.site.latitude_deg, sc.site.longitude_deg)


def test_polylines_are_the_selected_ways_clipped_to_the_region(scenario):
    lines = road_polylines(scenario.costmap, TOML.parent, origin=site(scenario))
    md = load_map("builtin:kotka", site(scenario))
    region = shapely.Polygon(scenario.costmap.roads.region)       # crs = "local"
    keep = set(scenario.costmap.roads.highways)
    want = shapely.union_all([region.intersection(shapely.LineString(r.xy))
                              for r in md.roads if r.highway in keep])
    got = shapely.union_all([shapely.LineString(c) for c in lines])
    assert len(lines) > 20
    # the same network: equal total length and each within 1e-6 m of the other
    assert got.length == pytest.approx(want.length, rel=1e-9)
    assert shapely.hausdorff_distance(got, want) < 1e-6
    # footways, paths and cycleways do not count as roads (the drivable default classes)
    assert not keep & {"footway", "cycleway", "path"}
    paths = shapely.union_all([region.intersection(shapely.LineString(r.xy)) for r in md.roads
                               if r.highway in ("footway", "cycleway", "path")])
    assert paths.length > 500.0 and paths.difference(got.buffer(0.5)).length > 500.0


def test_metric_distance_matches_the_costmap_and_shapely(scenario):
    lines = road_polylines(scenario.costmap, TOML.parent, origin=site(scenario))
    cm = compute_costmap(scenario.costmap, TOML.parent, origin=site(scenario))
    rng = np.random.default_rng(7)
    i, j = rng.integers(0, cm.values.shape[0], 300), rng.integers(0, cm.values.shape[1], 300)
    pts = np.column_stack([cm.x[i], cm.y[j]])
    d = distance_to_polylines(pts, lines)
    np.testing.assert_allclose(d, cm.layers["distance_m"][i, j], atol=1e-6)
    ml = shapely.MultiLineString(lines)
    np.testing.assert_allclose(d, shapely.distance(ml, shapely.points(pts)), atol=1e-6)
    # the desired impact point is on a road and is the cost map's maximum
    a = np.asarray(scenario.costmap.roads.impact_point)
    assert distance_to_polylines(a[None], lines)[0] < 1e-6
    k = np.unravel_index(np.argmax(cm.values), cm.values.shape)
    assert np.hypot(cm.x[k[0]] - a[0], cm.y[k[1]] - a[1]) < cm.x[1] - cm.x[0]


def test_release_point_lands_the_fixed_drop_on_a(scenario):
    r = simulate(Release(scenario.release.x_m, scenario.release.y_m, scenario.release.altitude_m),
                 FixedAltitude(scenario.transition.altitude_m),
                 scenario.wind.build(TOML.parent, scenario.release.altitude_m),
                 vehicle=scenario.vehicle.build(), atmosphere=scenario.atmosphere.build())
    assert scenario.transition.altitude_m == 625.0          # the thesis's fixed comparison
    assert np.hypot(*(r.impact_xy[0] - np.asarray(scenario.montecarlo.target_m))) < 0.2
    assert list(scenario.montecarlo.target_m) == list(scenario.costmap.roads.impact_point)


def test_reproduce_builder_sizes(scenario):
    full = parse_scenario(roads_scenario(FULL, release_centre=(1.0, 2.0)), "full")
    assert full.planner.samples == 2_000_000 and tuple(full.planner.bins) == (120, 120)
    assert full.montecarlo.runs == 300 and full.montecarlo.release_centre == (1.0, 2.0)
    assert tuple(full.montecarlo.release_area_m) == (500.0, 500.0)
    assert set(full.montecarlo.perturb) == {"main_drag_coefficient", "wind_magnitude_scale",
                                            "wind_direction_offset_rad"}
    quick = parse_scenario(roads_scenario(QUICK), "quick")
    assert quick.montecarlo.runs == QUICK.roads_runs and quick.montecarlo.workers == 1
    # the same map, point and wind as the demo's scenario
    assert quick.costmap == scenario.costmap and quick.wind == scenario.wind


def test_road_polylines_needs_road_mode(scenario):
    spec = scenario.costmap.model_copy(update={"mode": "zones"})
    with pytest.raises(InputError, match="costmap.mode"):
        road_polylines(spec, origin=site(scenario))
