"""Terrain readers on real DEMs (issue 19), each against an independent computation.

* matplotlib's ``jacksboro_fault_dem.npz`` (matplotlib 3.x wheel, ``mpl-data/sample_data``; a
  real 3-arc-second DEM of the Jacksboro fault, Tennessee) written to a GeoTIFF with rasterio and
  read back through the raster path: elevations against scipy's RegularGridInterpolator on the
  same latitude/longitude grid, slopes against the bilinear cell's own differences carried to
  metres with the WGS84 radii of curvature in closed form.
* The same array on a UTM grid: every pixel centre placed in the local frame by pyproj directly
  (UTM -> geodetic -> cartesian -> topocentric) must read back its own value.
* The met_em ``HGT_M`` (Colorado, 60 m) and the Katrina wrfout ``HGT`` (Mercator, 10 km) against
  the same fields read with xarray at the files' own XLAT/XLONG.
"""

from __future__ import annotations

import numpy as np
import pytest

from airdrop.costmap.geo import LocalFrame
from airdrop.terrain import read_terrain

WGS84_A, WGS84_F = 6378137.0, 1 / 298.257223563


def _affine(west, north, dx, dy):
    from affine import Affine

    return Affine(dx, 0.0, west, 0.0, -dy, north)


def _write(path, z, transform, crs):
    import rasterio

    with rasterio.open(path, "w", driver="GTiff", height=z.shape[0], width=z.shape[1], count=1,
                       dtype=z.dtype, crs=crs, transform=transform) as ds:
        ds.write(z, 1)
    return path


@pytest.fixture(scope="module")
def jacksboro():
    """The DEM and its grid.  Its corner keys are mislabelled: ``ymin`` (36.7329) is the
    *northern* edge and ``ymax`` (36.4463) the southern; ``xmin``/``xmax`` are the western and
    eastern edges; rows run north to south (344 rows x 0.000833 deg = 0.2867 deg, exactly
    ``ymin - ymax``; 403 columns span ``xmax - xmin``)."""
    from matplotlib.cbook import get_sample_data

    with get_sample_data("jacksboro_fault_dem.npz") as f:  # closed: no ResourceWarning
        d = {k: f[k] for k in f.files}
    z = d["elevation"].astype("float32")
    north, south = max(d["ymin"], d["ymax"]), min(d["ymin"], d["ymax"])
    west, dx, dy = float(d["xmin"]), float(d["dx"]), float(d["dy"])
    assert z.shape == (344, 403)
    assert np.isclose(north - south, z.shape[0] * dy) and np.isclose(
        float(d["xmax"]) - west, z.shape[1] * dx)
    return z, float(west), float(north), dx, dy


@pytest.fixture(scope="module")
def jacksboro_tif(jacksboro, tmp_path_factory):
    z, west, north, dx, dy = jacksboro
    return _write(tmp_path_factory.mktemp("dem") / "jacksboro.tif", z,
                  _affine(west, north, dx, dy), "EPSG:4326")


def test_jacksboro_elevations_against_scipy(jacksboro, jacksboro_tif):
    from scipy.interpolate import RegularGridInterpolator

    z, west, north, dx, dy = jacksboro
    t = read_terrain(jacksboro_tif)
    assert t.source["kind"] == "raster" and t.source["elevation_range_m"] == [236.0, 1076.0]
    lat = north - (np.arange(z.shape[0]) + 0.5) * dy
    lon = west + (np.arange(z.shape[1]) + 0.5) * dx
    rgi = RegularGridInterpolator((lat[::-1], lon), z[::-1].astype(float))
    rng = np.random.default_rng(7)
    qlat = rng.uniform(lat[-1], lat[0], 2000)
    qlon = rng.uniform(lon[0], lon[-1], 2000)
    x, y = LocalFrame(t.origin).to_local(qlon, qlat)
    # the frame's round trip is exact to ~1e-9 m; bilinear in the same pixel space: 1e-6 m
    np.testing.assert_allclose(t.elevation_m(x, y), rgi(np.column_stack([qlat, qlon])),
                               atol=1e-6)
    tb = t.table(0.0, resolution_m=200.0)
    assert np.isfinite(tb.height_m).all()
    assert 236.0 <= tb.height_m.min() and tb.height_m.max() <= 1076.0


def test_jacksboro_slopes_against_closed_form_metric(jacksboro, jacksboro_tif):
    z, west, north, dx, dy = jacksboro
    t = read_terrain(jacksboro_tif)
    rng = np.random.default_rng(3)
    r = rng.integers(0, z.shape[0] - 1, 3000)
    c = rng.integers(0, z.shape[1] - 1, 3000)
    zz = z.astype(float)
    # at a cell's centre the bilinear surface's derivative is the mean of its edge differences
    dz_dlon = 0.5 * (zz[r, c + 1] - zz[r, c] + zz[r + 1, c + 1] - zz[r + 1, c]) / dx
    dz_dlat = -0.5 * (zz[r + 1, c] - zz[r, c] + zz[r + 1, c + 1] - zz[r, c + 1]) / dy
    lat = north - (r + 1.0) * dy
    lon = west + (c + 1.0) * dx
    phi = np.radians(lat)
    e2 = WGS84_F * (2 - WGS84_F)
    w = 1 - e2 * np.sin(phi) ** 2
    m_rad = WGS84_A * (1 - e2) / w ** 1.5  # meridional radius of curvature [m]
    n_rad = WGS84_A / np.sqrt(w)  # prime vertical radius [m]
    g_north = dz_dlat / np.radians(1.0) / m_rad
    g_east = dz_dlon / np.radians(1.0) / (n_rad * np.cos(phi))
    expect = np.degrees(np.arctan(np.hypot(g_north, g_east)))
    x, y = LocalFrame(t.origin).to_local(lon, lat)
    got = t.slope_deg(x, y)
    # the tangent plane's scale departs from the ground's by < (d/R)^2 ~ 5e-6 at 15 km
    np.testing.assert_allclose(got, expect, rtol=2e-5, atol=1e-6)
    assert 20.0 < got.max() < 60.0  # a real ridge-and-valley DEM at 90 m


def test_reprojection_against_pyproj(jacksboro, tmp_path):
    import pyproj

    z = jacksboro[0]
    e0, n0, res = 740_000.0, 4_070_000.0, 90.0  # UTM 16N, near Jacksboro
    p = _write(tmp_path / "utm.tif", z, _affine(e0, n0, res, res), "EPSG:32616")
    origin = (36.6, -84.2)
    t = read_terrain(p, origin=origin)
    rows = np.arange(2, z.shape[0] - 2, 17)
    cols = np.arange(2, z.shape[1] - 2, 19)
    R, C = np.meshgrid(rows, cols, indexing="ij")
    E, N = e0 + (C + 0.5) * res, n0 - (R + 0.5) * res
    lon, lat = pyproj.Transformer.from_crs("EPSG:32616", "EPSG:4326",
                                           always_xy=True).transform(E, N)
    topo = pyproj.Transformer.from_pipeline(
        "+proj=pipeline +step +proj=unitconvert +xy_in=deg +xy_out=rad +step +proj=cart "
        f"+ellps=WGS84 +step +proj=topocentric +ellps=WGS84 +lat_0={origin[0]} "
        f"+lon_0={origin[1]}")
    east, north_, _ = topo.transform(lon, lat, np.zeros_like(lon))
    np.testing.assert_allclose(t.elevation_m(north_, east), z[R, C], atol=1e-3)


def _model_fields(path, h, la, lo):
    import xarray as xr

    with xr.open_dataset(path) as ds:
        return (ds[h].isel(Time=0).values.astype(float), ds[la].isel(Time=0).values.astype(float),
                ds[lo].isel(Time=0).values.astype(float))


def test_met_em_hgt_m_against_xarray(met_em):
    from airdrop.weather.metgrid import read_met_em

    t = read_terrain(met_em)
    assert t.source["kind"] == "wrf" and t.source["variable"] == "HGT_M"
    assert t.source["grid_fit_max_m"] < 2.0  # float32 XLAT/XLONG: ~1e-5 deg = ~1 m
    hgt, lat, lon = _model_fields(met_em, "HGT_M", "XLAT_M", "XLONG_M")
    assert t.origin == (lat[21, 21], lon[21, 21])  # the wind reader's default origin
    assert read_met_em(met_em).source["origin"] == t.origin
    x, y = LocalFrame(t.origin).to_local(lon[1:-1, 1:-1], lat[1:-1, 1:-1])
    diff = t.elevation_m(x, y) - hgt[1:-1, 1:-1]
    # a grid point read at its float32 coordinates misses the node by the fit's <= 1.4 m, at
    # slopes up to ~0.4: a few decimetres at most
    assert np.abs(diff).max() < 0.6 and np.median(np.abs(diff)) < 0.1
    tb = t.table(3000.0)
    assert np.isfinite(tb.height_m).all() and tb.dx_m == pytest.approx(60.0, abs=0.2)
    assert -6.0 < tb.height_m.min() < 30.0 and 240.0 < tb.height_m.max() < 267.4
    s = t.slope_deg(x, y)
    assert 3.0 < np.median(s) < 20.0 and s.max() > 10.0  # mountain terrain at 60 m (6.8, 14.7 deg)


def test_katrina_wrfout_hgt_not_developed_on(wrf):
    """The Mercator Katrina wrfout (open Gulf of Mexico): HGT is sea level (0-0.18 m)."""
    t = read_terrain(wrf)
    assert t.source["map_proj"] == 3 and t.source["grid_fit_max_m"] < 5.0
    hgt, lat, lon = _model_fields(wrf, "HGT", "XLAT", "XLONG")
    x, y = LocalFrame(t.origin).to_local(lon[1:-1, 1:-1], lat[1:-1, 1:-1])
    np.testing.assert_allclose(t.elevation_m(x, y), hgt[1:-1, 1:-1], atol=1e-3)
    assert t.resolution_m() == pytest.approx(10_000 * np.cos(np.radians(lat.mean())), rel=0.01)
    tb = t.table(0.0)
    assert np.isfinite(tb.height_m).all() and tb.height_m.max() < 0.2
    assert t.slope_deg(x, y).max() < 1e-3


def test_docs_met_em_scenario_gives_its_table(met_em, tmp_path):
    """The ``[terrain]`` example of docs/terrain.md, with the file from ../shared/data."""
    import tomllib

    from airdrop.scenario import parse_scenario
    from airdrop.terrain import scenario_terrain_table

    text = (__import__("pathlib").Path(__file__).parents[2] / "docs" / "terrain.md").read_text()
    block = text.split("```toml fragment\n", 1)[1].split("```", 1)[0]
    data = tomllib.loads(block)
    data["terrain"]["file"] = str(met_em)
    tb, t, datum = scenario_terrain_table(parse_scenario(data), tmp_path)
    assert datum == 3100.0 and t.origin == (39.7056, -107.2904)
    assert (tb.x0_m, tb.y0_m, tb.dx_m) == (-1200.0, -1200.0, 30.0)
    assert tb.height_m.shape == (79, 79)
    X, Y = np.meshgrid(-1200 + 30.0 * np.arange(79), -1200 + 30.0 * np.arange(79),
                       indexing="ij")
    np.testing.assert_allclose(tb.height_m, t.elevation_m(X, Y) - 3100.0, atol=1e-9)
    assert -110.0 < tb.height_m.min() and tb.height_m.max() < 170.0


def test_topobathy_mercator_grid_not_developed_on(tmp_path, input_error):
    """matplotlib's ``topobathy.npz`` (the wheel's sample data; not developed on): a real
    topography-bathymetry grid of the Salish Sea, 91 x 120, -1,437 to 2,205 m, whose latitude
    axis is regular in *spherical Mercator* (square ~3.7 km cells; its float32 axes miss that
    grid by < 3.5 m) and whose longitudes count 234-238 deg east.  Written as a Mercator
    GeoTIFF; read back at the file's own coordinates."""
    import pyproj
    from matplotlib.cbook import get_sample_data

    with get_sample_data("topobathy.npz") as f:  # closed: no ResourceWarning
        d = {k: f[k] for k in f.files}
    lon, lat = d["longitude"].astype(float), d["latitude"].astype(float)
    z = d["topo"].astype(float)
    r = 6_371_000.0
    x = r * np.radians(lon - 360.0)
    y = r * np.log(np.tan(np.pi / 4 + np.radians(lat) / 2))
    dx, dy = (x[-1] - x[0]) / (lon.size - 1), (y[-1] - y[0]) / (lat.size - 1)
    assert abs(dx - dy) < 1.0  # square cells on the sphere
    p = _write(tmp_path / "topobathy.tif", z[::-1].astype("float32"),
               _affine(x[0] - dx / 2, y[-1] + dy / 2, dx, dy),
               pyproj.CRS.from_proj4(f"+proj=merc +R={r:.0f} +units=m +no_defs").to_wkt())
    with input_error("topobathy.tif: elevation") as e:  # -1,437 m: the sea floor
        read_terrain(p)
    assert "sea_surface" in str(e.value)
    t = read_terrain(p, sea_surface=True)
    assert t.source["sea_surface_pixels"] == int((z < 0).sum()) == 4841
    LON, LAT = np.meshgrid(lon - 360.0, lat)
    qx, qy = LocalFrame(t.origin).to_local(LON[1:-1, 1:-1], LAT[1:-1, 1:-1])
    diff = t.elevation_m(qx, qy) - np.maximum(z[1:-1, 1:-1], 0.0)
    assert np.median(np.abs(diff)) < 0.05 and np.abs(diff).max() < 6.0
    assert np.isfinite(t.table(0.0, resolution_m=5000.0).height_m).all()


def test_geographic_raster_counting_longitudes_0_to_360(jacksboro, tmp_path):
    z, west, north, dx, dy = jacksboro
    a = read_terrain(_write(tmp_path / "a.tif", z, _affine(west, north, dx, dy), "EPSG:4326"))
    b = read_terrain(_write(tmp_path / "b.tif", z, _affine(west + 360.0, north, dx, dy),
                            "EPSG:4326"))
    assert b.origin == pytest.approx(a.origin, abs=1e-9)
    x, y = np.random.default_rng(5).uniform(-9000, 9000, (2, 300))
    np.testing.assert_allclose(b.elevation_m(x, y), a.elevation_m(x, y), atol=1e-6)
