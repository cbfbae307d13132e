"""Chapter 5 figures (Fig. 5.3, 5.4, 5.5-5.17 style) and the campaign exports (CSV, GeoJSON).

Figures are checked for what can be checked without looking at them: the file is a PNG of a
plausible size that is not blank, the figure has the expected axes, and the numbers written on
it (CEP radii, hits, fractions) are the campaign's.  The GeoJSON coordinates are checked against
hand-computed WGS84 radii of curvature and against an independent inverse (geodetic -> ECEF ->
east/north).
"""

import csv
import json
import math
from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.image import imread

import airdrop
from airdrop.distributions import Gaussian, ImpactDistribution, Region
from airdrop.montecarlo import (CampaignResult, CampaignSpec, impacts_to_csv,
                                impacts_to_geojson, local_to_lonlat, run_campaign)
from airdrop.onboard.decision import Decision
from airdrop.plotting import (OSM_CREDIT, altitude_downrange_figure, campaign_figure,
                              phi_d_figure, plot_altitude_downrange, plot_campaign, plot_phi_d)
from airdrop.simulate import Release, simulate

WIND = airdrop.ConstantWind([0.0, 7.0, 0.0])
TARGET = (0.0, 1300.0)
EXCLUSION = Region.rectangle(-150.0, 150.0, 1350.0, 1500.0)
REGIONS = {"U1": Region.rectangle(-300.0, 300.0, 1000.0, 1350.0),
           "U2": Region([[-300.0, 1500.0], [300.0, 1500.0], [0.0, 1800.0]])}
ROAD = np.array([[-600.0, 900.0], [0.0, 1250.0], [600.0, 1700.0]])
DIST = ImpactDistribution([Gaussian(TARGET, ((1e5, 0.0), (0.0, 1e5)))], exclusions=[EXCLUSION],
                          resolution_m=10.0)
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"

# WGS84 (a = 6,378,137 m, f = 1/298.257223563, e2 = f (2 - f) = 0.00669437999014) at 45 deg,
# by hand: 1 - e2 sin^2 = 1 - 0.00669437999014 / 2 = 0.99665281000493.
#   M = a (1 - e2) / 0.99665281^1.5 = 6,367,381.816 m -> 1,000 m north = 1000 / M rad
#     = 1.5704867e-4 rad = 0.00899832634 deg.
#   N = a / 0.99665281^0.5 = 6,388,838.290 m, N cos 45 = 4,517,590.879 m -> 1,000 m east
#     = 2.2135683e-4 rad = 0.01268281725 deg.
# (A sphere of the mean radius, 6,371 km, gives 0.0089932 deg north: 57 cm short per km at 45.)
DLAT_1KM_45 = 0.00899832634
DLON_1KM_45 = 0.01268281725
M_45, N_45 = 6367381.816, 6388838.290


@pytest.fixture(scope="module")
def campaign():
    spec = CampaignSpec(runs=10, seed=3, release_xy_m=(0.0, 300.0),
                        release_half_width_m=(100.0, 100.0))
    return run_campaign({"fixed 625 m": airdrop.FixedAltitude(625.0),
                         "fixed 400 m": airdrop.FixedAltitude(400.0)}, WIND, spec,
                        target_xy=TARGET, exclusions=[EXCLUSION], regions=REGIONS, ci=False)


@pytest.fixture(scope="module")
def histories():
    """Fig. 5.3: drops released at y = 150 m and 350 m (Cases 3 and 4), two fixed policies."""
    rel = Release(0.0, np.array([150.0, 350.0]), 4000.0)
    return {f"z_t = {z:.0f} m": simulate(rel, airdrop.FixedAltitude(z), WIND,
                                         record_history=True) for z in (625.0, 400.0)}


def synthetic(xy, status=None):
    """A one-policy CampaignResult whose impacts are ``xy`` (K, 2), other columns plausible."""
    xy = np.asarray(xy, float)
    k = xy.shape[0]
    rel = Release(np.zeros(k), np.zeros(k), 4000.0)
    ds = simulate(rel, airdrop.FixedAltitude(625.0), airdrop.ConstantWind()).impacts.copy(deep=True)
    ds["impact_x_m"].values[:] = xy[:, 0]
    ds["impact_y_m"].values[:] = xy[:, 1]
    if status is not None:
        ds["status"].values[:] = status
    return CampaignResult({"p": ds}, {"p": {}}, rel, None)


def assert_png(path, min_bytes=15_000):
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC
    assert len(data) > min_bytes, len(data)
    img = imread(path)
    assert img.std() > 0.05, "blank image"
    return img


def no_temporaries(folder):
    assert not [p.name for p in folder.iterdir() if p.name.startswith(".")]


# -- figures -----------------------------------------------------------------------------------
LOC = SimpleNamespace(impact_xy_m=np.array([[0.0, 1050.0], [0.0, 1300.0], [0.0, 1650.0]]),
                      transition_altitude_m=np.array([300.0, 600.0, 1000.0]))


def test_campaign_figure_shows_the_campaigns_numbers(campaign):
    fig = campaign_figure(campaign, TARGET, distribution=DIST, exclusions=[EXCLUSION],
                          regions=REGIONS, roads=[ROAD], line_of_control=LOC)
    panels = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    assert len(panels) == 2 and len(fig.axes) == 3  # one per policy + the phi_PI colour bar
    for ax, name in zip(panels, campaign.impacts):
        m = campaign.metrics[name]
        title = ax.get_title()
        assert title.startswith(name)
        assert f"exclusion hits {m['exclusion_hits']} " in title
        assert f"U1 {100 * m['fraction_U1']:.0f} %" in title
        assert f"outside {100 * m['fraction_outside']:.0f} %" in title
        legend = [t.get_text() for t in ax.get_legend().get_texts()]
        assert f"CEP50 about target: {m['cep50_m']:.0f} m" in legend
        assert f"CEP90 about target: {m['cep90_m']:.0f} m" in legend
        assert {"line of control", "exclusion region", "road", "U1", "U2"} <= set(legend)
        assert ax.get_xlabel() == "east [m]"
    z_labels = [t.get_text() for t in panels[0].texts]
    assert z_labels == ["$z_t$ = 300 m", "$z_t$ = 1000 m"]
    assert panels[0].get_shared_x_axes().joined(panels[0], panels[1])
    assert OSM_CREDIT in [t.get_text() for t in fig.texts]  # roads come from OSM


def test_campaign_figure_without_roads_has_no_credit_and_picks_policies(campaign):
    fig = campaign_figure(campaign, TARGET, policies=["fixed 400 m"])
    assert len(fig.axes) == 1 and fig.axes[0].get_title().startswith("fixed 400 m")
    assert OSM_CREDIT not in [t.get_text() for t in fig.texts]


def test_plot_campaign_writes_a_png(campaign, tmp_path):
    out = tmp_path / "figs" / "campaign.png"
    got = plot_campaign(campaign, TARGET, out, distribution=DIST, exclusions=[EXCLUSION],
                        regions=REGIONS, roads=[ROAD], line_of_control=LOC, title="Fig. 5.5")
    assert got == out
    img = assert_png(out)
    assert img.shape[1] > 1.5 * img.shape[0]  # two panels side by side
    no_temporaries(out.parent)


def test_campaign_figure_bad_input_writes_nothing(campaign, tmp_path, input_error):
    out = tmp_path / "c.png"
    with input_error("policies"):
        plot_campaign(campaign, TARGET, out, policies=["optimized"])
    bad = SimpleNamespace(impact_xy_m=np.zeros((3, 3)), transition_altitude_m=np.zeros(3))
    with input_error("line_of_control.impact_xy_m"):
        plot_campaign(campaign, TARGET, out, line_of_control=bad)
    assert not out.exists()
    no_temporaries(tmp_path)


def test_campaign_figure_counts_runs_that_did_not_land():
    r = synthetic([[0.0, 1300.0], [20.0, 1290.0], [np.nan, np.nan]], status=[1, 1, 3])
    title = campaign_figure(r, TARGET).axes[0].get_title()
    assert "2 impacts" in title and "1 not landed" in title


def test_phi_d_figure_marks_the_chosen_altitude(tmp_path, input_error):
    z = np.linspace(300.0, 1000.0, 141)
    coarse = np.exp(-0.5 * ((z - 640.0) / 60.0) ** 2) * 1e-6
    fine = np.exp(-0.5 * ((z - 655.0) / 50.0) ** 2) * 1.2e-6
    d = Decision(transition_altitude_m=650.0, deploy_altitude_m=760.0, deploy_now=False,
                 status="ok", phi_d=fine, candidates_m=z)
    fig = phi_d_figure([("N = 250,000", z, coarse), ("N = 1,250,000", d)])
    assert len(fig.axes) == 1
    legend = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert "$z_t^*$ = 640 m (arg max, Eq. (35))" in legend    # arg max of the tuple's curve
    assert "$z_t^*$ = 650 m (chosen)" in legend               # the Decision's z_t*
    out = plot_phi_d([("given", z, coarse, 700.0)], tmp_path / "phi_d.png")
    assert_png(out, min_bytes=10_000)
    fallback = Decision(800.0, 900.0, False, "fallback: no slice", None, None)
    with input_error("decisions[0]"):
        phi_d_figure([fallback])
    with input_error("decisions[0]"):
        phi_d_figure([("short", z, coarse[:-1])])


def test_altitude_downrange_marks_the_transition(histories, tmp_path, input_error):
    fig = altitude_downrange_figure({k: v.history for k, v in histories.items()}, runs=(0, 1))
    (ax,) = fig.axes
    curves = [ln for ln in ax.get_lines() if ln.get_linestyle() in ("-", "--")
              and len(ln.get_xdata()) > 10]
    assert len(curves) == 4                     # 2 policies x 2 runs
    deploy = [ln for ln in ax.get_lines() if ln.get_marker() == "o" and len(ln.get_xdata()) == 1]
    z_marked = np.sort([float(ln.get_ydata()[0]) for ln in deploy])
    z_true = np.sort(np.concatenate([v.impacts.transition_altitude_m.values
                                     for v in histories.values()]))
    # the marker sits on the history row at which the main was deployed
    np.testing.assert_allclose(z_marked, z_true, rtol=1e-12)
    assert ax.get_ylabel() == "altitude above ground [m]"
    out = plot_altitude_downrange(histories["z_t = 625 m"].history, tmp_path / "alt.png",
                                  runs=1, labels=["Case 4"])
    assert_png(out, min_bytes=10_000)
    with input_error("runs"):
        altitude_downrange_figure(histories["z_t = 625 m"].history, runs=(2,))


# -- CSV ---------------------------------------------------------------------------------------
def test_csv_round_trip_equals_the_result(campaign, tmp_path):
    out = impacts_to_csv(campaign, tmp_path / "impacts.csv")
    with open(out, newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 20
    for name, ds in campaign.impacts.items():
        mine = [r for r in rows if r["policy"] == name]
        assert [int(r["run"]) for r in mine] == list(range(10))
        for col in ("release_x_m", "release_y_m", "release_altitude_m", "main_drag_coefficient",
                    "wind_magnitude_scale", "wind_direction_offset_rad", "impact_x_m",
                    "impact_y_m", "impact_time_s", "transition_altitude_m",
                    "transition_time_s"):
            got = np.array([float(r[col]) for r in mine])
            np.testing.assert_array_equal(got, ds[col].values, err_msg=col)  # exact: repr
        under = np.array([float(r["time_under_main_s"]) for r in mine])
        np.testing.assert_array_equal(under, ds.impact_time_s.values - ds.transition_time_s.values)
        assert np.isclose(under.mean(), campaign.metrics[name]["mean_time_under_main_s"])
        assert {r["status_name"] for r in mine} == {"landed"}


def test_csv_writes_nan_for_runs_that_did_not_land(tmp_path):
    r = synthetic([[0.0, 1.0], [np.nan, np.nan]], status=[1, 3])
    with open(impacts_to_csv(r, tmp_path / "i.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    assert rows[1]["impact_x_m"] == "nan" and rows[1]["status_name"] == "time limit"


def test_csv_failure_leaves_the_old_file(campaign, tmp_path):
    out = tmp_path / "impacts.csv"
    out.write_text("old\n")
    broken = CampaignResult({**campaign.impacts, "broken": object()}, {}, None, None)
    with pytest.raises(AttributeError):
        impacts_to_csv(broken, out)
    assert out.read_text() == "old\n"
    no_temporaries(tmp_path)


# -- GeoJSON -----------------------------------------------------------------------------------
def ccw(ring):
    a = np.asarray(ring)
    return np.dot(a[:-1, 0], a[1:, 1]) - np.dot(a[:-1, 1], a[1:, 0]) > 0


def test_geojson_is_an_rfc7946_feature_collection(campaign, tmp_path):
    out = impacts_to_geojson(campaign, tmp_path / "impacts.geojson", 36.6, -121.6,
                             target_xy=TARGET, exclusions=[EXCLUSION], regions=REGIONS)
    doc = json.loads(out.read_text())
    assert doc["type"] == "FeatureCollection" and "crs" not in doc
    feats = doc["features"]
    kinds = [f["properties"]["kind"] for f in feats]
    assert kinds.count("impact") == 20 and kinds.count("target") == 1
    assert kinds.count("exclusion") == 1 and kinds.count("region") == 2
    for f in feats:
        assert f["type"] == "Feature" and set(f) == {"type", "geometry", "properties"}
        g = f["geometry"]
        if g["type"] == "Point":
            lon, lat = g["coordinates"]
            assert -121.7 < lon < -121.5 and 36.5 < lat < 36.7  # [lon, lat] order
        else:
            assert g["type"] == "Polygon" and len(g["coordinates"]) == 1
            ring = g["coordinates"][0]
            assert ring[0] == ring[-1] and len(ring) >= 4 and ccw(ring)
    for name, ds in campaign.impacts.items():
        mine = [f["properties"] for f in feats if f["properties"].get("policy") == name]
        assert [p["run"] for p in mine] == list(range(10))
        np.testing.assert_array_equal([p["transition_altitude_m"] for p in mine],
                                      ds.transition_altitude_m.values)
        np.testing.assert_array_equal([p["impact_y_m"] for p in mine], ds.impact_y_m.values)


def test_geojson_coordinates_match_the_radii_of_curvature(tmp_path):
    r = synthetic([[0.0, 0.0], [1000.0, 0.0], [0.0, 1000.0]])
    doc = json.loads(impacts_to_geojson(r, tmp_path / "g.geojson", 45.0, 10.0).read_text())
    (lon0, lat0), (lon_n, lat_n), (lon_e, lat_e) = [f["geometry"]["coordinates"]
                                                    for f in doc["features"]]
    assert (lon0, lat0) == (10.0, 45.0)
    # north: first order dlat = x / M(45); M grows northward, so the exact value is 0.8 mm
    # (7e-9 deg) short of it at 1 km: tolerance 1e-8 deg = 1.1 mm
    assert lat_n - 45.0 == pytest.approx(DLAT_1KM_45, abs=1e-8)
    assert lon_n == pytest.approx(10.0, abs=1e-9)
    # east: first order dlon = y / (N cos 45) ...
    assert lon_e - 10.0 == pytest.approx(DLON_1KM_45, abs=1e-8)
    # ... and the tangent plane's east line falls y^2 tan(45) / 2N = 7.83 cm south of the
    # parallel, i.e. 0.0783 / M = 7.04e-7 deg (a first-order formula would put it on the parallel)
    drop_deg = math.degrees(1000.0 ** 2 / (2 * N_45) / M_45)
    assert lat_e - 45.0 == pytest.approx(-drop_deg, abs=2e-9)


def ecef(lat_deg, lon_deg):
    p, l = np.deg2rad(lat_deg), np.deg2rad(lon_deg)
    e2 = 0.00669437999014
    n = 6378137.0 / np.sqrt(1 - e2 * np.sin(p) ** 2)
    return np.array([n * np.cos(p) * np.cos(l), n * np.cos(p) * np.sin(l),
                     n * (1 - e2) * np.sin(p)])


@pytest.mark.parametrize("lat0, lon0", [(45.0, 10.0), (-33.9, 151.2), (0.0, 0.0),
                                        (70.0, 179.99)])
def test_local_to_lonlat_inverts_back_to_east_north(lat0, lon0):
    x = np.array([0.0, 5000.0, -5000.0, 3000.0, -2000.0])
    y = np.array([0.0, 0.0, 2000.0, -5000.0, 5000.0])
    lon, lat = local_to_lonlat(x, y, lat0, lon0)
    assert np.all((lon >= -180.0) & (lon < 180.0))
    d = ecef(lat, lon) - ecef(lat0, lon0)[:, None]
    p, l = np.deg2rad(lat0), np.deg2rad(lon0)
    east = -np.sin(l) * d[0] + np.cos(l) * d[1]
    north = -np.sin(p) * np.cos(l) * d[0] - np.sin(p) * np.sin(l) * d[1] + np.cos(p) * d[2]
    # the ground point lies below the plane point along the ellipsoid's normal, which tilts by
    # d / R: east/north come back short by about d^3 / 2R^2, 1.5 mm at 5 km
    np.testing.assert_allclose(north, x, atol=3e-3)
    np.testing.assert_allclose(east, y, atol=3e-3)


def test_geojson_writes_null_geometry_for_runs_that_did_not_land(tmp_path):
    r = synthetic([[0.0, 1.0], [np.nan, np.nan]], status=[1, 3])
    feats = json.loads(impacts_to_geojson(r, tmp_path / "g.geojson", 10.0, 20.0)
                       .read_text())["features"]
    assert feats[1]["geometry"] is None
    assert feats[1]["properties"]["impact_x_m"] is None
    assert feats[1]["properties"]["status_name"] == "time limit"


@pytest.mark.parametrize("lat, lon, field", [(90.0, 0.0, "origin_lat_deg"),
                                             (-91.0, 0.0, "origin_lat_deg"),
                                             (float("nan"), 0.0, "origin_lat_deg"),
                                             ("north", 0.0, "origin_lat_deg"),
                                             (45.0, 180.5, "origin_lon_deg"),
                                             (45.0, None, "origin_lon_deg")])
def test_bad_origin_raises_and_writes_nothing(campaign, tmp_path, input_error, lat, lon, field):
    out = tmp_path / "g.geojson"
    with input_error(field):
        impacts_to_geojson(campaign, out, lat, lon)
    assert not out.exists()
    no_temporaries(tmp_path)


def test_geojson_rejects_a_polygon_across_the_antimeridian(campaign, tmp_path, input_error):
    wide = Region.rectangle(-100.0, 100.0, -5000.0, 5000.0)
    with input_error("exclusions[0]"):
        impacts_to_geojson(campaign, tmp_path / "g.geojson", 0.0, 180.0, exclusions=[wide])
    assert not (tmp_path / "g.geojson").exists()


def test_campaign_figure_draws_the_planners_line_of_control(campaign):
    from airdrop.planner import line_of_control

    loc = line_of_control((0.0, 300.0), 4000.0, WIND, count=9)
    ax = campaign_figure(campaign, TARGET, line_of_control=loc).axes[0]
    (line,) = [ln for ln in ax.get_lines() if ln.get_label() == "line of control"]
    np.testing.assert_array_equal(line.get_xdata(), loc.impact_xy_m[:, 1])  # east horizontal
    assert [t.get_text() for t in ax.texts] == ["$z_t$ = 240 m", "$z_t$ = 1000 m"]
