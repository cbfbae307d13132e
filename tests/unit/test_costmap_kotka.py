"""The road-network cost map of the bundled OpenStreetMap extract (Kotka, Finland; map data
© OpenStreetMap contributors, ODbL), the shipped example spec ``costmap_roads.toml``.

Checks of issue 6: the maximum is at the desired impact point; every exclusion cell is 0; every
constant-probability cell is 1; cells on roads score higher than cells 100 m away.  The masks
are recomputed independently here: cell centres taken back to longitude/latitude and tested
against the drawn lon/lat polygons with shapely.  Then the netCDF round trip, the planner's
raster reader on the file, the scenario integration and the CLI.
"""

from importlib import resources
from pathlib import Path

import numpy as np
import pytest
import shapely

from airdrop.errors import InputError
from airdrop.costmap import (LocalFrame, compute_costmap, load_costmap_spec, load_map,
                             read_costmap, selected_roads, spec_map)
from airdrop.costmap.compute import build_grid

EXAMPLE = Path(str(resources.files("airdrop") / "examples" / "costmap_roads.toml"))


@pytest.fixture(scope="module")
def example():
    spec = load_costmap_spec(EXAMPLE)
    cm = compute_costmap(spec, EXAMPLE.parent)
    return spec, cm


def _lonlat_mask(cm, rings_lonlat, inner_m=1.0):
    """Cells whose centre lies inside a lon/lat polygon, at least ``inner_m`` from its edge
    (the edges are straight in lon/lat, nearly straight in metres)."""
    f = LocalFrame(cm.origin)
    X, Y = np.meshgrid(cm.x, cm.y, indexing="ij")
    lon, lat = f.to_lonlat(X.ravel(), Y.ravel())
    out = np.zeros(X.size, bool)
    for ring in rings_lonlat:
        ring_xy = f.from_crs(ring, "lonlat")
        poly = shapely.Polygon(ring_xy)
        inside = shapely.contains_xy(shapely.Polygon(ring), lon, lat)
        far = shapely.distance(poly.exterior, shapely.points(X.ravel(), Y.ravel())) > inner_m
        out |= inside & far
    return out.reshape(X.shape)


def test_example_is_a_250_grid_over_the_region(example):
    spec, cm = example
    assert cm.values.shape == (250, 250)
    assert cm.values.min() == 0.0 and cm.values.max() == 1.0
    assert cm.origin == (60.53, 26.95)


def test_every_exclusion_cell_is_zero_and_every_constant_cell_one(example):
    spec, cm = example
    excl = _lonlat_mask(cm, [r.polygon for r in spec.exclusions])
    const = _lonlat_mask(cm, [r.polygon for r in spec.constant])
    assert excl.sum() > 500 and const.sum() > 500
    assert np.all(cm.values[excl] == 0.0)
    assert np.all(cm.values[const] == 1.0)
    # outside both, nothing is pinned to 1 except the impact point's neighbourhood
    assert (cm.values[~cm.layers["constant"]] == 1.0).sum() == 1


def test_maximum_is_at_the_desired_impact_point(example):
    spec, cm = example
    f = LocalFrame(cm.origin)
    ix, iy = f.from_crs([spec.roads.impact_point], "lonlat")[0]
    const = cm.layers["constant"]
    v = np.where(const, -1.0, cm.values)
    i, j = np.unravel_index(np.argmax(v), v.shape)
    dx, dy = cm.x[1] - cm.x[0], cm.y[1] - cm.y[0]
    assert abs(cm.x[i] - ix) <= dx / 2 + 1e-9 and abs(cm.y[j] - iy) <= dy / 2 + 1e-9
    assert v[i, j] == 1.0
    # and the runner-up is clearly below: the geodesic term peaks there
    v[i, j] = -1.0
    assert v.max() < 0.95


def test_cells_on_roads_score_higher_than_cells_100_m_away(example):
    spec, cm = example
    md = load_map("builtin:kotka", cm.origin)
    grid = build_grid(spec, md)
    lines = selected_roads(spec, md, grid)
    X, Y = np.meshgrid(cm.x, cm.y, indexing="ij")
    d = shapely.distance(shapely.MultiLineString([shapely.LineString(c) for c in lines]),
                         shapely.points(X, Y))
    free = ~cm.layers["exclusion"] & ~cm.layers["constant"] & cm.layers["inside"]
    on = free & (d < 0.5)
    far = free & (d >= 100.0)
    assert on.sum() > 100 and far.sum() > 100
    assert cm.values[on].min() > cm.values[far].max()


def test_netcdf_round_trip_and_planner_raster(example, tmp_path):
    from airdrop.distributions import Raster

    spec, cm = example
    path = cm.to_netcdf(tmp_path / "cm.nc")
    assert [p.name for p in tmp_path.iterdir()] == ["cm.nc"]  # no temporary left behind
    back = read_costmap(path)
    np.testing.assert_array_equal(back.values, cm.values)
    np.testing.assert_array_equal(back.x, cm.x)
    np.testing.assert_array_equal(back.y, cm.y)
    assert back.origin == cm.origin and back.spec == spec
    assert back.impact_xy == pytest.approx(cm.impact_xy)
    r = Raster.read(path)
    np.testing.assert_array_equal(r.values, cm.values)
    np.testing.assert_allclose(r.density(cm.x[[10, 200]], cm.y[[30, 120]]),
                               cm.values[[10, 200], [30, 120]])


def test_scenario_uses_the_costmap_in_the_site_frame(tmp_path):
    from airdrop.scenario import json_schema, load_scenario
    from airdrop.study import build_distribution

    text = EXAMPLE.read_text()
    scen = tmp_path / "s.toml"
    scen.write_text('[site]\nlatitude_deg = 60.53\nlongitude_deg = 26.95\n'
                    '[planner.distribution]\ncomponents = [{ kind = "costmap" }]\n' + text)
    sc = load_scenario(scen)
    dist = build_distribution(sc, tmp_path)
    spec = sc.costmap
    f = LocalFrame((60.53, 26.95))
    a = f.from_crs([spec.roads.impact_point], "lonlat")[0]
    ex = f.from_crs(spec.exclusions[0].polygon, "lonlat").mean(axis=0)
    assert dist.pdf(np.array([a[0]]), np.array([a[1]]))[0] > 0.0
    assert dist.pdf(np.array([ex[0]]), np.array([ex[1]]))[0] == 0.0
    assert len(dist.exclusions) == 1
    # the scenario writes the section back and reads it again unchanged
    again = tmp_path / "again.toml"
    again.write_text(sc.to_toml())
    assert load_scenario(again).costmap == spec
    assert "costmap" in json_schema()["properties"]


def test_cli_writes_netcdf_and_figure(tmp_path, capsys):
    from airdrop.cli import main

    out, png = tmp_path / "c.nc", tmp_path / "c.png"
    try:
        main(["costmap", str(EXAMPLE), "-o", str(out), "--plot", str(png)])
    except SystemExit as exc:
        assert exc.code in (0, None)
    assert out.is_file() and png.is_file() and png.stat().st_size > 10_000
    assert read_costmap(out).values.shape == (250, 250)


def test_figure_credits_openstreetmap(example):
    from airdrop.costmap.plot import costmap_figure

    spec, cm = example
    fig = costmap_figure(cm, spec_map(spec, EXAMPLE.parent, cm.origin))
    texts = [t.get_text() for t in fig.texts]
    assert "© OpenStreetMap contributors (ODbL)" in texts
    fig2 = costmap_figure(cm, None, layer="geodesic_cost")
    assert not fig2.texts  # no OSM data shown, no credit needed
    with pytest.raises(InputError, match="layer"):
        costmap_figure(cm, None, layer="nope")
