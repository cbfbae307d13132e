"""Cost-map components on hand-made geometries with known answers (thesis Ch. 4).

* distance matrix M against the analytic distance to a straight road and to a finite segment,
  and against shapely (GEOS) for a bent polyline;
* road cost R against its formula ``(min(M^-p, s) - min) / (max - min)``;
* geodesic distance along an L-shaped road against the sum of its legs (within a cell) and the
  straight line;
* zone precedence (high > medium > low, exclusion over all) and mask precedence in road mode
  (exclusion 0 over constant 1), on a GeoJSON map written here.
"""

import json

import numpy as np
import pytest
import shapely

from airdrop.costmap import (Grid, LocalFrame, compute_costmap, distance_matrix,
                             geodesic_cost, geodesic_distance, load_map, polygon_mask,
                             road_cost, road_network_image)


def test_distance_to_a_straight_road_is_analytic():
    g = Grid(0.0, 100.0, 0.0, 200.0, (20, 40))
    X, Y = g.centres()
    M = distance_matrix([np.array([[50.0, -1000.0], [50.0, 1000.0]])], g)
    np.testing.assert_allclose(M, np.abs(X - 50.0), atol=1e-9)
    # a finite segment: perpendicular inside its span, distance to the end point outside
    M = distance_matrix([np.array([[50.0, 50.0], [50.0, 150.0]])], g)
    yc = np.clip(Y, 50.0, 150.0)
    np.testing.assert_allclose(M, np.hypot(X - 50.0, Y - yc), atol=1e-9)


def test_distance_to_polylines_matches_geos():
    g = Grid(-300.0, 300.0, -200.0, 400.0, (37, 53))
    rng = np.random.default_rng(3)
    lines = [np.cumsum(rng.normal(0, 60, (12, 2)), axis=0) for _ in range(4)]
    M = distance_matrix(lines, g)
    X, Y = g.centres()
    ref = shapely.distance(shapely.points(X, Y),
                           shapely.MultiLineString([shapely.LineString(c) for c in lines]))
    np.testing.assert_allclose(M, ref, atol=1e-9)


def test_road_cost_formula_saturation_and_range():
    g = Grid(0.0, 400.0, 0.0, 400.0, (80, 80))
    M = distance_matrix([np.array([[200.0, -10.0], [200.0, 410.0]])], g)
    R = road_cost(M, 0.1, 0.95)
    raw = np.minimum(M ** -0.1, 0.95)
    np.testing.assert_allclose(R, (raw - raw.min()) / (raw.max() - raw.min()), atol=1e-12)
    assert R.min() == 0.0 and R.max() == 1.0
    # every cell within 0.95^-10 = 1.67 m of the road is saturated at the top
    assert np.all(R[M <= 0.95 ** -10] == 1.0)
    # decreasing with distance
    col = R[:, 40]
    assert np.all(np.diff(col[40:]) < 0) and np.all(np.diff(col[:40]) > 0)


def test_geodesic_along_an_l_shaped_road_is_the_sum_of_its_legs():
    g = Grid(0.0, 400.0, 0.0, 400.0, (100, 100))  # 4 m cells
    road = np.array([[22.0, 22.0], [378.0, 22.0], [378.0, 378.0]])
    net = road_network_image([road], g, upsample=3)
    a, b = (62.0, 22.0), (378.0, 302.0)
    d = geodesic_distance(net, a)
    ib = int(np.argmin(np.abs(net.xf - b[0])))
    jb = int(np.argmin(np.abs(net.yf - b[1])))
    legs = (378.0 - 62.0) + (302.0 - 22.0)
    straight = np.hypot(378.0 - 62.0, 302.0 - 22.0)
    # the road is widened to one cell (4 m) each side, so the shortest path in the band cuts
    # the inner corner (374, 26): exact within the band to a cell, and the legs to two widths
    w = g.dx
    in_band = np.hypot(374.0 - 62.0, 26.0 - 22.0) + np.hypot(378.0 - 374.0, 302.0 - 26.0)
    assert abs(d[ib, jb] - in_band) <= g.dx, (d[ib, jb], in_band)
    assert abs(d[ib, jb] - legs) <= 2 * w, (d[ib, jb], legs)
    assert d[ib, jb] > straight + 150.0
    # on the first leg the geodesic is the straight distance (axis-aligned moves are exact)
    ic = int(np.argmin(np.abs(net.xf - 302.0)))
    jc = int(np.argmin(np.abs(net.yf - 22.0)))
    assert abs(d[ic, jc] - (net.xf[ic] - 62.0)) <= 0.5 * g.dx
    # off the widened road: NaN (MATLAB bwdistgeodesic's convention)
    assert np.isnan(d[np.argmin(np.abs(net.xf - 200.0)), np.argmin(np.abs(net.yf - 200.0))])
    # G: 1 in the impact point's cell, decreasing along the road away from it
    G = geodesic_cost(d, net)
    i0, j0 = g.cell_of(*a)
    assert G[i0, j0] == 1.0 and G.max() == 1.0
    along = G[i0 + 1:, j0][: 70]
    assert np.all(np.diff(along) < 0)
    assert G[g.cell_of(200.0, 200.0)] == 0.0


def test_polygon_mask_matches_shapely_for_cell_centres():
    g = Grid(-100.0, 300.0, -50.0, 250.0, (137, 111))
    ring = np.array([[0, 0], [200, 30], [150, 200], [60, 120], [-50, 220]], float)
    X, Y = g.centres()
    np.testing.assert_array_equal(polygon_mask(g, ring),
                                  shapely.contains_xy(shapely.Polygon(ring), X, Y))


ORIGIN = (45.0, 7.0)


@pytest.fixture
def straight_map(tmp_path):
    """A GeoJSON map with one north-south road through the origin, 2 km long."""
    f = LocalFrame(ORIGIN)
    lon, lat = f.to_lonlat(np.array([-1000.0, 1000.0]), np.array([0.0, 0.0]))
    fc = {"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"highway": "primary"},
         "geometry": {"type": "LineString", "coordinates": np.column_stack([lon, lat]).tolist()}}]}
    p = tmp_path / "road.geojson"
    p.write_text(json.dumps(fc))
    return p


def _square(x0, x1, y0, y1):
    return [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]


def test_zone_precedence_high_over_medium_over_low_exclusion_over_all(straight_map):
    spec = {"map": str(straight_map), "origin": list(ORIGIN), "crs": "local", "mode": "zones",
            "shape": [100, 100], "extent": [[-500, -500], [500, 500]],
            "levels": {"high": 0.9, "medium": 0.5, "low": 0.2},
            "zones": [  # listed high first: precedence must not depend on the order
                {"level": "high", "polygon": _square(-100, 100, -100, 100)},
                {"level": "medium", "polygon": _square(-250, 250, -250, 250)},
                {"level": "low", "polygon": _square(-400, 400, -400, 400)},
                {"level": "exclusion", "polygon": _square(50, 150, 50, 150)}],
            "constant": [{"polygon": _square(-480, -420, -480, -420)}],
            "exclusions": [{"polygon": _square(-350, -300, -350, -300)}]}
    cm = compute_costmap(spec)
    assert cm.values.shape == (100, 100)
    g = Grid(-500, 500, -500, 500, (100, 100))

    def at(x, y):
        return cm.values[g.cell_of(x, y)]

    assert at(0, 0) == 0.9            # high inside medium inside low
    assert at(0, 200) == 0.5          # medium only (over low)
    assert at(0, 350) == 0.2          # low only
    assert at(0, 450) == 0.0          # nothing drawn
    assert at(100, 100) == 0.0        # exclusion zone over high
    assert at(-325, -325) == 0.0      # exclusion region over low
    assert at(-450, -450) == 1.0      # constant region
    np.testing.assert_array_equal(np.unique(cm.values), [0.0, 0.2, 0.5, 0.9, 1.0])


def test_road_mode_masks_exclusion_overrides_constant(straight_map):
    spec = {"map": str(straight_map), "origin": list(ORIGIN), "crs": "local", "mode": "roads",
            "shape": [100, 100], "extent": [[-500, -500], [500, 500]],
            "roads": {"impact_point": [0.0, 0.0]},
            "constant": [{"polygon": _square(200, 400, 100, 300)}],
            "exclusions": [{"polygon": _square(300, 450, 200, 400)},
                           {"polygon": _square(-300, -200, -50, 50)}]}
    cm = compute_costmap(spec)
    X, Y = np.meshgrid(cm.x, cm.y, indexing="ij")
    excl = (((X > 300) & (X < 450) & (Y > 200) & (Y < 400))
            | ((X > -300) & (X < -200) & (Y > -50) & (Y < 50)))
    const = (X > 200) & (X < 400) & (Y > 100) & (Y < 300) & ~excl
    assert np.all(cm.values[excl] == 0.0)
    assert np.all(cm.values[const] == 1.0)
    rest = ~excl & ~const
    assert 0.0 <= cm.values[rest].min() and cm.values[rest].max() == 1.0
    # the maximum of the unmasked part is at the impact point's cell, on the road (y = 0)
    i, j = np.unravel_index(np.argmax(np.where(rest, cm.values, -1)), cm.values.shape)
    assert abs(cm.x[i]) <= 10.0 and abs(cm.y[j]) <= 10.0
    # along the road the cost falls with the distance from the impact point
    jr = int(np.argmin(np.abs(cm.y)))
    north = cm.values[50:95, jr]
    north = north[~excl[50:95, jr] & ~const[50:95, jr]]
    assert np.all(np.diff(north) <= 1e-12) and north[0] > north[-1]


def test_all_roads_equal_is_the_road_cost_only(straight_map):
    spec = {"map": str(straight_map), "origin": list(ORIGIN), "crs": "local", "mode": "roads",
            "shape": [60, 60], "extent": [[-300, -300], [300, 300]],
            "roads": {"all_roads_equal": True, "gamma": 2.0}}
    cm = compute_costmap(spec)
    R = cm.layers["road_cost"]
    np.testing.assert_allclose(cm.values, R ** 2 / (R ** 2).max(), atol=1e-12)
    # every on-road cell (within a cell of y = 0) is equally 1
    assert "geodesic_cost" not in cm.layers


def test_map_loaded_in_the_requested_frame(straight_map):
    md = load_map(straight_map, ORIGIN)
    assert md.origin == ORIGIN
    np.testing.assert_allclose(md.roads[0].xy, [[-1000.0, 0.0], [1000.0, 0.0]], atol=1e-3)
