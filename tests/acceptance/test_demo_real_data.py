"""`airdrop demo` on real data, end to end: the bundled dropsonde wind profile and the bundled
OpenStreetMap road network of Kotka (issue 6): one drop, its dispersion, then the road-network
cost map, the planner and the Monte Carlo comparison of the fixed and the optimized transition,
scored by the distance from each impact to the nearest road (thesis Table 5.2)."""

import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
import shapely

from airdrop.costmap import load_map
from airdrop.scenario import resolve_path
from airdrop.wind import WindProfile

RUNS = 100  # as .ci/run; the default is 300


def test_bundled_profile_is_the_p3_dropsonde():
    p = WindProfile.read_csv(resolve_path("bundled:p3_dropsonde_20200117.csv", None))
    # ../shared/data/README.md: the sonde fell from 6,794 m with winds of 1-10 m/s
    assert 6000 < p.altitude_m[-1] < 6800
    speed = np.hypot(p.velocity_ms[0, 0, :, 0], p.velocity_ms[0, 0, :, 1])
    assert 0.5 < speed.min() and speed.max() < 12.0


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    """The command itself, as the README and .ci/run run it (a fresh process, all cores)."""
    out = tmp_path_factory.mktemp("demo") / "airdrop-demo"
    r = subprocess.run([sys.executable, "-m", "airdrop.cli", "demo", "--out", str(out),
                        "--runs", str(RUNS)], capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    return out, r


def test_demo_writes_its_report_and_figures(demo):
    out, r = demo
    for name in ("summary.md", "summary.json", "trajectory.png", "dispersion.png", "history.nc",
                 "impacts.csv", "scenario.toml", "costmap.png"):
        assert (out / name).stat().st_size > 0, name
    for name in ("metrics.json", "impacts.csv", "campaign.png", "phi_d.png",
                 "altitude_downrange.png", "summary.md"):
        assert (out / "montecarlo" / name).stat().st_size > 100, name
    report = (out / "summary.md").read_text()
    # the data source, the fixed-vs-optimized table and links to the figures
    for text in ("NOAA WP-3D dropsonde", "pydropsonde", "MIT licence", "Kotka",
                 "© OpenStreetMap contributors (ODbL)", "road-network inverse cost map",
                 "| metric | fixed | optimized |", "| median distance to road [m] |",
                 "| mean distance to road [m] |", "| max distance to road [m] |",
                 "| 50 % CEP about the target [m] |", "| 90 % CEP about the target [m] |",
                 "| mean error north [m] |", "| mean error east [m] |", "(costmap.png)",
                 "(montecarlo/campaign.png)", "(montecarlo/phi_d.png)",
                 "(montecarlo/altitude_downrange.png)"):
        assert text in report, text
    assert "exclusion-zone hits" not in report  # the road scenario has no exclusion
    assert "optimized" in r.stdout and "median distance to road [m]" in r.stdout
    assert "OpenStreetMap" in r.stdout


def test_demo_nominal_drop(demo):
    s = json.loads((demo[0] / "summary.json").read_text())
    # A fixed 625 m deployment happens at the first 10 Hz sensor update at or below 625 m:
    # at ~41 m/s the package falls ~4 m between updates.
    assert 620.0 < s["nominal_transition_altitude_m"] <= 625.0
    # The release point is the one from which the nominal fixed drop lands on A (on the road)
    assert np.hypot(s["nominal_impact_north_m"] - s["target_north_m"],
                    s["nominal_impact_east_m"] - s["target_east_m"]) < 0.5
    # The easterly trade winds of the profile (~8 m/s from the east) carry it west.
    assert s["nominal_impact_east_m"] < s["release_centre_east_m"] - 500
    assert s["runs"] == RUNS and s["cep50_about_mean_m"] > 0


def _road_distances(out, policy):
    """Distance from each impact of ``policy`` to the nearest drivable road, recomputed here
    with shapely from the OSM ways of the map (not with the package's metric)."""
    sc = (out / "scenario.toml").read_text()
    assert 'map = "builtin:kotka"' in sc
    md = load_map("builtin:kotka", (60.53, 26.95))
    region = shapely.box(-700.0, -1150.0, 700.0, 250.0)   # roads_kotka.toml's region
    drivable = {"motorway", "motorway_link", "trunk", "trunk_link", "primary", "primary_link",
                "secondary", "secondary_link", "tertiary", "tertiary_link", "unclassified",
                "residential", "living_street", "service", "track", "road"}
    roads = shapely.union_all([region.intersection(shapely.LineString(r.xy))
                               for r in md.roads if r.highway in drivable])
    imp = pd.read_csv(out / "montecarlo" / "impacts.csv")
    imp = imp[imp["policy"] == policy]
    return shapely.distance(roads, shapely.points(imp["impact_x_m"], imp["impact_y_m"]))


def test_optimized_lands_nearer_the_roads_on_the_same_draws(demo):
    out = demo[0]
    meta = json.loads((out / "montecarlo" / "metrics.json").read_text())
    s = json.loads((out / "summary.json").read_text())
    fixed, opt = meta["metrics"]["fixed"], meta["metrics"]["optimized"]
    assert fixed["runs"] == opt["runs"] == RUNS
    assert s["fixed_road_median_m"] == fixed["road_median_m"]
    assert s["optimized_road_median_m"] == opt["road_median_m"]
    # The target is A on Hurukselantie; the release box is upwind (east) of it.
    assert meta["target_xy_m"] == pytest.approx([-2.52, -562.88], abs=0.01)
    assert meta["release_centre_xy_m"][1] > meta["target_xy_m"][1] + 500
    # the package's distances agree with shapely's on the map's own ways
    for name, m in (("fixed", fixed), ("optimized", opt)):
        d = _road_distances(out, name)
        assert len(d) == RUNS
        assert m["road_median_m"] == pytest.approx(np.median(d), abs=1e-6)
        assert m["road_mean_m"] == pytest.approx(d.mean(), abs=1e-6)
        assert m["road_max_m"] == pytest.approx(d.max(), abs=1e-6)
    # Table 5.2 (median 56 -> 16 m, thesis).  Seen (seed 52, N = 100,000): 100 runs, median
    # distance to road fixed 54.3 m, optimized 18.0 m (ratio 0.33), mean 59.7 vs 22.2 m; 20
    # runs 53 vs 22 m; reproduce (N = 2,000,000, 300 runs) 55.4 vs 17.0 m.  0.6 leaves room for
    # changes to the optimizer without letting a tie pass.
    assert opt["road_median_m"] < 0.6 * fixed["road_median_m"]
    assert opt["road_mean_m"] < 0.75 * fixed["road_mean_m"]
