"""Cost maps exclude ground steeper than ``slope_max_deg`` (issue 19), on the real Jacksboro DEM
(matplotlib's ``jacksboro_fault_dem.npz``, written to a GeoTIFF here)."""

from __future__ import annotations

import json

import numpy as np
import pytest

import airdrop as ad
from airdrop.costmap import LocalFrame, compute_costmap
from airdrop.study import build_distribution
from airdrop.terrain import read_terrain

ORIGIN = (36.589167, -84.245833)  # the DEM's centre pixel [deg]


@pytest.fixture(scope="module")
def dem(tmp_path_factory):
    import rasterio
    from affine import Affine
    from matplotlib.cbook import get_sample_data

    with get_sample_data("jacksboro_fault_dem.npz") as f:  # closed: no ResourceWarning
        d = {k: f[k] for k in f.files}
    folder = tmp_path_factory.mktemp("jacksboro")
    tif = folder / "jacksboro.tif"
    north = max(float(d["ymin"]), float(d["ymax"]))  # 'ymin' is the northern edge
    with rasterio.open(tif, "w", driver="GTiff", height=344, width=403, count=1,
                       dtype="float32", crs="EPSG:4326",
                       transform=Affine(float(d["dx"]), 0, float(d["xmin"]), 0,
                                        -float(d["dy"]), north)) as ds:
        ds.write(d["elevation"].astype("float32"), 1)
    lon, lat = LocalFrame(ORIGIN).to_lonlat(np.array([-2000.0, 2000.0]), np.zeros(2))
    (folder / "road.geojson").write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"highway": "primary"},
         "geometry": {"type": "LineString",
                      "coordinates": np.column_stack([lon, lat]).tolist()}}]}))
    return folder


def _spec(folder, **extra):
    sq = [[-2500, -2500], [2500, -2500], [2500, 2500], [-2500, 2500]]
    return {"map": str(folder / "road.geojson"), "origin": list(ORIGIN), "crs": "local",
            "mode": "zones", "shape": [80, 80], "extent": [[-3000, -3000], [3000, 3000]],
            "zones": [{"level": "low", "polygon": sq}],
            "constant": [{"polygon": [[-400, -400], [400, -400], [400, 400], [-400, 400]]}],
            **extra}


def test_steep_cells_are_excluded_and_nothing_else_changes(dem):
    terrain = read_terrain(dem / "jacksboro.tif", origin=ORIGIN)
    plain = compute_costmap(_spec(dem))
    cm = compute_costmap(_spec(dem, slope_max_deg=15.0), terrain=terrain)
    X, Y = np.meshgrid(cm.x, cm.y, indexing="ij")
    slope = terrain.slope_deg(X, Y)
    np.testing.assert_array_equal(cm.layers["slope_deg"], slope)
    steep = slope > 15.0
    assert 0.2 < steep.mean() < 0.8  # the Cumberland escarpment around the origin
    np.testing.assert_array_equal(cm.values, np.where(steep, 0.0, plain.values))
    assert (cm.values[steep] == 0).all() and (plain.values[steep] > 0).any()
    # a callable origin -> terrain (what scenarios pass) gives the same map
    lazy = compute_costmap(_spec(dem, slope_max_deg=15.0),
                           terrain=lambda o: read_terrain(dem / "jacksboro.tif", origin=o))
    np.testing.assert_array_equal(lazy.values, cm.values)


def test_slope_criterion_errors(dem, input_error):
    with input_error("costmap.slope_max_deg"):
        compute_costmap(_spec(dem, slope_max_deg=10.0))
    with input_error("costmap.slope_max_deg") as e:
        compute_costmap(_spec(dem, slope_max_deg=10.0), terrain=ad.Terrain.flat(300.0))
    assert "flat ground" in str(e.value)
    with input_error("terrain origin"):
        compute_costmap(_spec(dem, slope_max_deg=10.0),
                        terrain=read_terrain(dem / "jacksboro.tif"
                                             , origin=(36.6, -84.2)))
    big = _spec(dem, slope_max_deg=10.0, extent=[[-30000, -3000], [3000, 3000]])
    with input_error("costmap grid cell centre"):
        compute_costmap(big, terrain=read_terrain(dem / "jacksboro.tif", origin=ORIGIN))
    from airdrop.costmap import parse_costmap

    with input_error("costmap.slope_max_deg"):
        parse_costmap(_spec(dem, slope_max_deg=95.0))


def test_scenario_and_cli_take_the_terrain(dem, tmp_path, capsys):
    import tomli_w

    from airdrop.cli import run_command
    from airdrop.scenario import load_scenario

    sc = {"name": "steep", "site": {"latitude_deg": ORIGIN[0], "longitude_deg": ORIGIN[1]},
          "terrain": {"kind": "raster", "file": str(dem / "jacksboro.tif")},
          "costmap": {k: v for k, v in _spec(dem, slope_max_deg=15.0).items() if k != "origin"},
          "planner": {"distribution": {"components": [{"kind": "costmap"}]}}}
    path = tmp_path / "steep.toml"
    path.write_text(tomli_w.dumps(sc))
    dist = build_distribution(load_scenario(path), tmp_path)
    terrain = read_terrain(dem / "jacksboro.tif", origin=ORIGIN)
    raster = dist.components[0]
    X, Y = np.meshgrid(raster.x, raster.y, indexing="ij")
    steep = terrain.slope_deg(X, Y) > 15.0
    assert steep.any() and (raster.values[steep] == 0).all()
    direct = compute_costmap(_spec(dem, slope_max_deg=15.0), terrain=terrain)
    np.testing.assert_array_equal(raster.values, direct.values)
    assert run_command(["costmap", str(path), "-o", str(tmp_path / "c.nc")]) == 0
    from airdrop.costmap import read_costmap

    np.testing.assert_array_equal(read_costmap(tmp_path / "c.nc").values, raster.values)
    del sc["terrain"]
    path.write_text(tomli_w.dumps(sc))
    assert run_command(["costmap", str(path), "-o", str(tmp_path / "d.nc")]) == 2
    assert "costmap.slope_max_deg" in capsys.readouterr().err
    with pytest.raises(ad.InputError, match="costmap.slope_max_deg = 15 needs a .terrain."):
        load_scenario(path)  # refused as the file is read, before any work
    sc["terrain"] = {"kind": "flat", "elevation_m": 300.0}
    path.write_text(tomli_w.dumps(sc))
    with pytest.raises(ad.InputError, match="flat ground has no slope"):
        load_scenario(path)
