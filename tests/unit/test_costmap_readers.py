"""Map readers: OpenStreetMap .osm.pbf (the bundled Kotka extract) and .osm.bz2 (West Oakland,
OSMnx test data read from ../shared/data; both © OpenStreetMap contributors, ODbL), GeoJSON,
GeoPackage and Shapefile written here with geopandas (one in a projected CRS); and the local frame against the independent
tangent-plane conversion of :func:`airdrop.montecarlo.export.local_to_lonlat`."""

import json
import numpy as np
import pytest

from airdrop.costmap import LocalFrame, load_map


def test_bundled_pbf_roads_and_areas():
    md = load_map("builtin:kotka")
    assert md.osm and len(md.roads) > 300 and len(md.areas) > 20
    assert {"motorway", "secondary", "tertiary", "residential", "track"} <= set(md.highways)
    lon0, lat0, lon1, lat1 = md.bounds
    assert 26.92 < lon0 < lon1 < 26.98 and 60.51 < lat0 < lat1 < 60.55
    names = {r.name for r in md.roads}
    assert "Hurukselantie" in names
    # the default origin is the centre of the bounds: the vertices straddle it
    xy = np.vstack([r.xy for r in md.roads])
    assert xy[:, 0].min() < -900 and xy[:, 0].max() > 900  # about 2.2 km north-south
    gj = md.to_geojson()
    assert gj["attribution"] == "© OpenStreetMap contributors (ODbL)"
    kinds = {f["geometry"]["type"] for f in gj["features"]}
    assert kinds == {"LineString", "Polygon"}
    assert len(gj["features"]) == len(md.roads) + len(md.areas)


@pytest.mark.parametrize("plain", [False, True])
def test_osm_bz2_and_xml_west_oakland(tmp_path, plain, shared_data):
    bz = shared_data / "roads" / "osmnx_West-Oakland.osm.bz2"   # OSMnx test data, not shipped
    path = bz
    if plain:  # the same data as plain OSM XML
        import bz2

        path = tmp_path / "west_oakland.osm"
        path.write_bytes(bz2.decompress(bz.read_bytes()))
    md = load_map(path)
    assert md.osm and len(md.roads) >= 20
    assert "residential" in md.highways
    assert any(a.tags.get("leisure") == "park" for a in md.areas)
    lon0, lat0, lon1, lat1 = md.bounds
    assert -122.32 < lon0 < lon1 < -122.28 and 37.80 < lat0 < lat1 < 37.82


def _features():
    roads = [[[7.000, 45.000], [7.002, 45.001], [7.004, 45.001]],
             [[7.001, 44.999], [7.001, 45.003]]]
    park = [[7.0025, 45.0015], [7.0035, 45.0015], [7.0035, 45.0025], [7.0025, 45.0025],
            [7.0025, 45.0015]]
    return roads, park


def test_geojson(tmp_path):
    roads, park = _features()
    fc = {"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"highway": "primary", "name": "A"},
         "geometry": {"type": "LineString", "coordinates": roads[0]}},
        {"type": "Feature", "properties": {"highway": "track"},
         "geometry": {"type": "LineString", "coordinates": roads[1]}},
        {"type": "Feature", "properties": {"leisure": "park"},
         "geometry": {"type": "Polygon", "coordinates": [park]}}]}
    p = tmp_path / "m.geojson"
    p.write_text(json.dumps(fc))
    md = load_map(p, (45.0, 7.0))
    assert not md.osm and "attribution" not in md.to_geojson()
    assert sorted(r.highway for r in md.roads) == ["primary", "track"]
    np.testing.assert_allclose(md.roads[0].lonlat, roads[0])
    assert md.areas[0].tags["leisure"] == "park"
    # the first vertex is the origin; 0.001 deg north is about 111.1 m at 45 deg
    np.testing.assert_allclose(md.roads[0].xy[0], [0.0, 0.0], atol=1e-6)
    x, y = md.roads[1].xy[-1]
    # 0.003 deg of the meridian at 45 N (M = 6,367 km): 333.4 m; 0.001 deg of the parallel
    # (N cos 45 deg = 4,518 km): 78.9 m
    assert 333.0 < x < 334.0 and 78.5 < y < 79.2


@pytest.mark.parametrize("suffix", [".gpkg", ".shp"])
def test_geopackage_and_shapefile_in_a_projected_crs(tmp_path, suffix):
    import geopandas as gpd
    import pyproj
    import shapely

    roads, _ = _features()
    to_utm = pyproj.Transformer.from_crs("EPSG:4326", "EPSG:32632", always_xy=True)
    lines = [shapely.LineString(np.column_stack(to_utm.transform(*np.array(r).T)))
             for r in roads]
    gdf = gpd.GeoDataFrame({"highway": ["primary", "track"]}, geometry=lines,
                           crs="EPSG:32632")
    p = tmp_path / f"roads{suffix}"
    gdf.to_file(p)
    md = load_map(p, (45.0, 7.0))
    assert sorted(r.highway for r in md.roads) == ["primary", "track"]
    got = {r.highway: r.lonlat for r in md.roads}
    np.testing.assert_allclose(got["primary"], roads[0], atol=1e-8)
    np.testing.assert_allclose(got["track"], roads[1], atol=1e-8)


def test_local_frame_agrees_with_the_tangent_plane_export():
    from airdrop.montecarlo.export import local_to_lonlat

    f = LocalFrame((60.53, 26.95))
    x = np.array([0.0, 1000.0, -2500.0, 3000.0])
    y = np.array([0.0, -700.0, 1800.0, 3000.0])
    lon, lat = local_to_lonlat(x, y, 60.53, 26.95)
    bx, by = f.to_local(lon, lat)
    # the ground point lies d^2/2R below the plane: a horizontal shift of d^3/2R^2 (< 2 mm)
    np.testing.assert_allclose(bx, x, atol=3e-3)
    np.testing.assert_allclose(by, y, atol=3e-3)
    lon2, lat2 = f.to_lonlat(x, y)
    rx, ry = f.to_local(lon2, lat2)
    np.testing.assert_allclose(rx, x, atol=1e-6)
    np.testing.assert_allclose(ry, y, atol=1e-6)


def test_projected_crs_shapes():
    import pyproj

    f = LocalFrame((45.0, 7.0))
    to_utm = pyproj.Transformer.from_crs("EPSG:4326", "EPSG:32632", always_xy=True)
    e, n = to_utm.transform(7.001, 45.002)
    a = f.from_crs([[e, n]], "EPSG:32632")[0]
    b = f.from_crs([[7.001, 45.002]], "lonlat")[0]
    np.testing.assert_allclose(a, b, atol=1e-6)
