"""The planner reads a cost map: a scenario whose impact distribution is the bundled road cost
map (``[costmap]`` + ``{ kind = "costmap" }``) plans slices whose ground samples follow the map
(none in the exclusion, all in the road region, more of them near the roads than the area is)."""

from importlib import resources
from pathlib import Path

import numpy as np
import pytest
import shapely

from airdrop.costmap import LocalFrame
from airdrop.scenario import load_scenario
from airdrop.study import plan_scenario

EXAMPLE = Path(str(resources.files("airdrop") / "examples" / "costmap_roads.toml"))
HEAD = """
[site]
latitude_deg = 60.53
longitude_deg = 26.95
[wind]
kind = "constant"
velocity_ms = [0.0, 5.0, 0.0]
[planner]
samples = 4000
bins = [40, 40]
[planner.distribution]
components = [{ kind = "costmap" }]
"""


@pytest.mark.slow
def test_planner_samples_follow_the_costmap(tmp_path):
    text = EXAMPLE.read_text().replace("origin = [60.53, 26.95]", "")
    path = tmp_path / "s.toml"
    path.write_text(HEAD + text)
    sc = load_scenario(path)
    r = plan_scenario(sc, tmp_path)
    xy = r.samples.impact_xy[r.samples.mass > 0]
    assert len(xy) > 1000
    f = LocalFrame((60.53, 26.95))
    excl = shapely.Polygon(f.from_crs(sc.costmap.exclusions[0].polygon, "lonlat"))
    region = shapely.Polygon(f.from_crs(sc.costmap.roads.region, "lonlat"))
    pts = shapely.points(xy[:, 0], xy[:, 1])
    assert not shapely.contains(excl, pts).any()
    assert shapely.contains(region.buffer(5.0), pts).all()
    assert r.slices.density.sum() > 0
    # drawn from the map: closer to the roads than points spread evenly over the region
    from airdrop.costmap import compute_costmap, spec_map

    cm = compute_costmap(sc.costmap, tmp_path, origin=(60.53, 26.95))
    inside = cm.layers["inside"] & ~cm.layers["exclusion"] & ~cm.layers["constant"]
    md = spec_map(sc.costmap, tmp_path, cm.origin)
    roads = shapely.MultiLineString([shapely.LineString(r.xy) for r in md.select_roads(
        sc.costmap.roads.highways)])
    const = shapely.Polygon(f.from_crs(sc.costmap.constant[0].polygon, "lonlat"))
    free = pts[~shapely.contains(const, pts)]
    near_samples = np.mean(shapely.distance(roads, free) < 15.0)
    near_area = np.mean(cm.layers["distance_m"][inside] < 15.0)
    assert near_samples > near_area + 0.05, (near_samples, near_area)
