"""Terrain input (issue 19): airdrop.Terrain from flat ground and rasters, against closed forms.

A plane ``z = a + b E + c N`` written to a GeoTIFF in an azimuthal equidistant CRS centred on
the frame origin must come back exactly: bilinear interpolation reproduces a plane, and the
local frame (tangent plane, airdrop.costmap.geo) and the aeqd plane agree to (d/R)^2 ~ 1e-6
relative over the raster's 6 km, so elevations agree to < 1 mm and gradients to 1e-5.
"""

from __future__ import annotations

import numpy as np
import pytest

import airdrop as ad
from airdrop.core.terrain import TerrainTable
from airdrop.terrain import TerrainSpec, parse_terrain, read_terrain, scenario_terrain_table

ORIGIN = (46.5, 7.9)  # lat, lon [deg]
A, B, C = 1200.0, 0.08, -0.05  # z = A + B east + C north [m]
RES = 25.0


def from_origin(west, north, dx, dy):
    """The north-up affine transform (rasterio.transform.from_origin, whose ``*`` product
    warns in affine >= 3.1)."""
    from affine import Affine

    return Affine(dx, 0.0, west, 0.0, -dy, north)


def _write_tif(path, z, transform, crs, nodata=None):
    import rasterio

    with rasterio.open(path, "w", driver="GTiff", height=z.shape[0], width=z.shape[1], count=1,
                       dtype=z.dtype, crs=crs, transform=transform, nodata=nodata) as ds:
        ds.write(z, 1)
    return path


@pytest.fixture
def plane_tif(tmp_path):
    n = 240  # 6 km
    west, north = -n / 2 * RES, n / 2 * RES
    col = np.arange(n)
    E = west + (col + 0.5) * RES
    N = north - (col + 0.5) * RES
    z = A + B * E[None, :] + C * N[:, None]
    crs = f"+proj=aeqd +lat_0={ORIGIN[0]} +lon_0={ORIGIN[1]} +datum=WGS84 +units=m"
    return _write_tif(tmp_path / "plane.tif", z.astype("float64"),
                      from_origin(west, north, RES, RES), crs)


def test_flat_is_todays_model():
    t = ad.Terrain.flat()
    assert float(t.elevation_m(1e6, -1e6)) == 0.0
    assert t.table(0.0) == TerrainTable(0.0, 0.0, 1.0, 1.0, np.zeros((1, 1)))
    tb = ad.Terrain.flat(1650.0).table(datum_m=1500.0)
    assert tb.height_m.shape == (1, 1) and tb.height_m[0, 0] == 150.0
    gx, gy = ad.Terrain.flat(300.0).gradient(np.zeros(3), np.ones(3))
    assert gx.shape == (3,) and not gx.any() and not gy.any()


def test_plane_heights_and_slopes_closed_form(plane_tif):
    t = read_terrain(plane_tif, origin=ORIGIN)
    rng = np.random.default_rng(1)
    x, y = rng.uniform(-2800, 2800, (2, 500))
    np.testing.assert_allclose(t.elevation_m(x, y), A + B * y + C * x, atol=1e-3)
    gx, gy = t.gradient(x, y)
    np.testing.assert_allclose(gx, C, atol=1e-5)
    np.testing.assert_allclose(gy, B, atol=1e-5)
    np.testing.assert_allclose(t.slope_deg(x, y), np.degrees(np.arctan(np.hypot(B, C))),
                               atol=1e-3)
    # vectorized: shapes broadcast
    assert t.elevation_m(np.zeros((4, 1)), np.zeros((1, 3))).shape == (4, 3)


def test_table_is_heights_above_the_datum_on_the_nodes(plane_tif):
    t = read_terrain(plane_tif, origin=ORIGIN)
    tb = t.table(1000.0, box_m=(-1000, 1000, -500, 1500), resolution_m=50.0)
    assert (tb.x0_m, tb.y0_m, tb.dx_m, tb.dy_m) == (-1000.0, -500.0, 50.0, 50.0)
    assert tb.height_m.shape == (41, 41) and tb.height_m.flags.c_contiguous
    X, Y = np.meshgrid(-1000 + 50 * np.arange(41), -500 + 50 * np.arange(41), indexing="ij")
    np.testing.assert_allclose(tb.height_m, A + B * Y + C * X - 1000.0, atol=1e-3)
    e = t.extent_m()  # pixel-centre footprint: +-(3000 - 12.5) m, to the frame's 1e-6
    np.testing.assert_allclose(e, [-2987.5, 2987.5, -2987.5, 2987.5], atol=0.05)
    assert np.isfinite(t.table(A).height_m).all()
    import airdrop.terrain.surface as surface

    chunked = surface._TABLE_CHUNK_NODES
    try:  # the table is filled in row chunks: the same numbers with one-row chunks
        surface._TABLE_CHUNK_NODES = 1
        np.testing.assert_array_equal(
            t.table(1000.0, box_m=(-1000, 1000, -500, 1500), resolution_m=50.0).height_m,
            tb.height_m)
    finally:
        surface._TABLE_CHUNK_NODES = chunked


def test_outside_and_nodata_are_one_line_errors(tmp_path, plane_tif, input_error):
    t = read_terrain(plane_tif, origin=ORIGIN)
    with input_error("terrain point") as e:
        t.elevation_m([0.0, 5000.0], [0.0, 0.0])
    assert "[5000.0, 0.0]" in str(e.value) and "outside the terrain" in str(e.value)
    with input_error("terrain.box_m node"):
        t.table(0.0, box_m=(-4000, 0, 0, 100), resolution_m=100.0)
    z = np.full((20, 20), 500.0, dtype="float32")
    z[5, 5] = -9999.0
    p = _write_tif(tmp_path / "hole.tif", z, from_origin(7.9, 46.5, 1e-3, 1e-3), "EPSG:4326",
                   nodata=-9999.0)
    h = read_terrain(p)
    assert h.source["nodata_pixels"] == 1
    x, y = h.pixel_centres_local()
    with input_error("terrain point") as e:
        h.elevation_m(x[5, 5], y[5, 5])
    assert "no-data" in str(e.value)
    assert float(h.elevation_m(x[12, 12], y[12, 12])) == pytest.approx(500.0)


def test_undeclared_fill_value_and_bad_files(tmp_path, input_error):
    z = np.full((10, 10), 300.0, dtype="float32")
    z[0, 0] = -32767.0  # a DTED void the file does not declare
    p = _write_tif(tmp_path / "void.tif", z, from_origin(7.9, 46.5, 1e-3, 1e-3), "EPSG:4326")
    with input_error("void.tif: elevation") as e:
        read_terrain(p)
    assert "-32767" in str(e.value) and "nodata" in str(e.value)
    assert read_terrain(p, nodata=-32767).source["nodata_pixels"] == 1
    with input_error("terrain.file"):
        read_terrain(tmp_path / "missing.tif")
    (tmp_path / "junk.tif").write_text("not a raster")
    with input_error("terrain.file"):
        read_terrain(tmp_path / "junk.tif")
    nocrs = tmp_path / "nocrs.tif"
    import rasterio

    with rasterio.open(nocrs, "w", driver="GTiff", height=4, width=4, count=1,
                       dtype="float32", transform=from_origin(0, 0, 10, 10)) as ds:
        ds.write(np.ones((4, 4), "float32"), 1)
    with input_error("nocrs.tif: CRS"):
        read_terrain(nocrs)
    import warnings

    bare = tmp_path / "bare.tif"  # no geotransform at all
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rasterio.errors.NotGeoreferencedWarning)
        with rasterio.open(bare, "w", driver="GTiff", height=4, width=4, count=1,
                           dtype="float32") as ds:
            ds.write(np.ones((4, 4), "float32"), 1)
    with input_error("bare.tif: CRS"):
        read_terrain(bare)
    with input_error("terrain.elevation_m"):
        ad.Terrain.flat(12000.0)


def test_spec_keys_and_messages(one_line):
    assert parse_terrain({}).kind == "flat"
    assert parse_terrain({"kind": "raster", "file": "dem.tif", "nodata": -32767}).nodata == -32767
    bad = [({"kind": "raster"}, "terrain.file is required"),
           ({"kind": "flat", "file": "x.tif"}, "terrain.file is not allowed"),
           ({"kind": "wrf", "file": "w.nc", "elevation_m": 3}, "terrain.elevation_m is only"),
           ({"kind": "flat", "slope": 3}, "terrain.slope"),
           ({"kind": "flat", "elevation_m": 1e5}, "terrain.elevation_m"),
           ({"kind": "flat", "sea_surface": True}, "terrain.sea_surface"),
           ({"kind": "raster", "file": "d.tif", "box_m": [1, 0, 0, 1]}, "terrain.box_m")]
    for data, part in bad:
        with pytest.raises(ad.InputError) as e:
            parse_terrain(data)
        one_line(e, part)


def test_scenario_terrain_table(plane_tif, tmp_path):
    from airdrop.scenario import parse_scenario

    sc = parse_scenario({"name": "t"})
    assert sc.terrain is None and "terrain" not in sc.to_toml()
    tb, t, datum = scenario_terrain_table(sc)
    assert t.is_flat and datum == 0.0 and tb == ad.Terrain.flat().table(0.0)
    sc = parse_scenario({"atmosphere": {"ground_elevation_m": 800.0},
                         "terrain": {"kind": "flat"}})
    assert scenario_terrain_table(sc)[0].height_m[0, 0] == 0.0  # flat at the datum
    sc = parse_scenario({"atmosphere": {"ground_elevation_m": 1100.0},
                         "site": {"latitude_deg": ORIGIN[0], "longitude_deg": ORIGIN[1]},
                         "terrain": {"kind": "raster", "file": plane_tif.name,
                                     "box_m": [-100, 100, -200, 200], "resolution_m": 100}})
    tb, t, datum = scenario_terrain_table(sc, tmp_path)
    assert datum == 1100.0 and t.origin == ORIGIN and tb.height_m.shape == (3, 5)
    np.testing.assert_allclose(tb.height_m[1, 2], A - 1100.0, atol=1e-3)
    np.testing.assert_allclose(scenario_terrain_table(sc, tmp_path, datum_m=A)[0].height_m,
                               tb.height_m + 1100.0 - A, atol=1e-9)
    with pytest.raises(ad.InputError, match="terrain.kind"):
        parse_scenario({"terrain": {"kind": "lidar"}})
    assert parse_scenario(__import__("tomllib").loads(sc.to_toml())) == sc
    assert isinstance(TerrainSpec.model_json_schema(), dict)


def test_rotated_raster_and_feet(tmp_path, input_error):
    """A plane on a raster whose pixel axes are rotated 30 deg from east/north (a general
    affine transform), its band in feet: the same closed form, in metres."""
    import rasterio
    from affine import Affine

    n, th = 200, np.radians(30.0)
    c, s = np.cos(th), np.sin(th)
    # pixel (col, row) -> E = -2500 + RES (c col + s row), N = 2500 + RES (s col - c row)
    tr = Affine(RES * c, RES * s, -2500.0, RES * s, -RES * c, 2500.0)
    col, row = np.meshgrid(np.arange(n) + 0.5, np.arange(n) + 0.5)
    E, N = -2500.0 + RES * (c * col + s * row), 2500.0 + RES * (s * col - c * row)
    z_m = A + B * E + C * N
    crs = f"+proj=aeqd +lat_0={ORIGIN[0]} +lon_0={ORIGIN[1]} +datum=WGS84 +units=m"
    p = tmp_path / "rot.tif"
    with rasterio.open(p, "w", driver="GTiff", height=n, width=n, count=1, dtype="float64",
                       crs=crs, transform=tr) as ds:
        ds.write(z_m / 0.3048, 1)
        ds.units = ("ft",)
    t = read_terrain(p, origin=ORIGIN)
    assert t.source["vertical_unit"] == "ft"
    x, y = N[60:140:7, 60:140:7].ravel(), E[60:140:7, 60:140:7].ravel()
    np.testing.assert_allclose(t.elevation_m(x, y), A + B * y + C * x, atol=1e-3)
    gx, gy = t.gradient(x + 3.0, y - 4.0)
    np.testing.assert_allclose(gx, C, atol=1e-5)
    np.testing.assert_allclose(gy, B, atol=1e-5)
    with rasterio.open(p, "r+") as ds:
        ds.units = ("furlong",)
    with input_error("rot.tif: band 1 unit"):
        read_terrain(p, origin=ORIGIN)
