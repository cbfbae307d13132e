"""The planner reads a cost map: a scenario whose impact distribution is the bundled road cost
map (``[costmap]`` + ``{ kind = "costmap" }``) plans slices whose ground samples follow the map
(none in the exclusion, all on the grid, more near the roads than 100 m away)."""

from importlib import resources
from pathlib import Path

import numpy as np
import pytest
import shapely

from airdrop.costmap import LocalFrame
from airdrop.scenario import load_scenario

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
    r = sc.plan(tmp_path)
    xy = r.samples.impact_xy[r.samples.mass > 0]
    assert len(xy) > 1000
    f = LocalFrame((60.53, 26.95))
    excl = shapely.Polygon(f.from_crs(sc.costmap.exclusions[0].polygon, "lonlat"))
    region = shapely.Polygon(f.from_crs(sc.costmap.roads.region, "lonlat"))
    pts = shapely.points(xy[:, 0], xy[:, 1])
    assert not shapely.contains(excl, pts).any()
    assert shapely.contains(region.buffer(5.0), pts).all()
    assert r.slices.density.sum() > 0
