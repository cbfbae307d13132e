"""Monte Carlo campaigns and figures over terrain (issue 19), on the real Colorado terrain
(met_em ``HGT_M``, read here with xarray and built into a TerrainTable directly)."""

import math

import numpy as np
import pytest
import xarray as xr
from scipy.interpolate import RegularGridInterpolator

import airdrop as ad
from airdrop.core.terrain import TerrainTable
from airdrop.model import DropModel
from airdrop.montecarlo import CampaignSpec, run_campaign
from airdrop.montecarlo.wind_error import WindErrorModel
from airdrop.plotting import altitude_downrange_figure, plot_terrain_impacts, \
    terrain_impacts_figure

WIND = ad.ConstantWind((4.0, 3.0, 0.0))
TARGET = (1300.0, 1200.0)


@pytest.fixture(scope="module")
def colorado(met_em):
    with xr.open_dataset(met_em) as ds:
        hgt = ds["HGT_M"].isel(Time=0).values.astype(float)
        dx, dy = float(ds.attrs["DY"]), float(ds.attrs["DX"])
    datum = math.floor(hgt.min())
    return datum, TerrainTable(0.0, 0.0, dx, dy, hgt - datum)


@pytest.fixture(scope="module")
def campaigns(colorado):
    datum, table = colorado
    spec = CampaignSpec(runs=40, seed=3, release_xy_m=(700.0, 800.0),
                        release_half_width_m=(150.0, 150.0), release_altitude_m=3000.0)
    kw = dict(target_xy=TARGET, model=DropModel(atmosphere=ad.ThesisAtmosphere(datum)),
              ci=False)
    policies = {"fixed 900 m": ad.FixedAltitude(900.0)}
    return (run_campaign(policies, WIND, spec, terrain=table, **kw),
            run_campaign(policies, WIND, spec, **kw))


def test_campaign_lands_on_the_terrain_and_measures_horizontally(colorado, campaigns):
    """Every run lands on scipy's bilinear surface of HGT_M; the CEP is the horizontal
    distance percentile of the impact points; the terrain (155-230 m above the datum here)
    shortens the fall, so the impacts move about 130 m upwind of the flat-datum ones."""
    datum, table = colorado
    on, flat = campaigns
    ds = on.impacts["fixed 900 m"]
    assert np.all(ds.status.values == 1)
    xs = table.dx_m * np.arange(table.height_m.shape[0])
    ys = table.dy_m * np.arange(table.height_m.shape[1])
    surface = RegularGridInterpolator((xs, ys), table.height_m)
    xy = np.column_stack([ds.impact_x_m.values, ds.impact_y_m.values])
    np.testing.assert_allclose(ds.impact_ground_height_m.values, surface(xy), atol=1e-6)
    np.testing.assert_allclose(ds.impact_ground_elevation_m.values, surface(xy) + datum,
                               atol=1e-6)
    horizontal = np.hypot(xy[:, 0] - TARGET[0], xy[:, 1] - TARGET[1])
    assert on.metrics["fixed 900 m"]["cep50_m"] == pytest.approx(np.percentile(horizontal, 50))
    flat_ds = flat.impacts["fixed 900 m"]
    shift = np.column_stack([flat_ds.impact_x_m.values, flat_ds.impact_y_m.values]) - xy
    along = shift @ (np.array(WIND.velocity(0.0, 0.0, 0.0)).ravel()[:2] / 5.0)
    assert np.all((along > 80.0) & (along < 180.0)), along


def test_terrain_refused_with_a_banded_wind_error(colorado):
    _, table = colorado
    with pytest.raises(ad.InputError, match="montecarlo.terrain"):
        run_campaign({"f": ad.FixedAltitude(900.0)}, WIND, CampaignSpec(runs=2),
                     target_xy=TARGET, terrain=table, wind_error=WindErrorModel())


def test_terrain_figure_shows_the_impacts(colorado, campaigns, tmp_path):
    datum, table = colorado
    on, _ = campaigns
    fig = terrain_impacts_figure(table, on.impacts, target_xy=TARGET)
    ax = fig.axes[0]
    pts = [ln for ln in ax.get_lines() if ln.get_marker() == "."]
    assert len(pts) == 1 and len(pts[0].get_xdata()) == 40
    # east horizontal, north vertical; the colour bar in metres above sea level
    np.testing.assert_allclose(pts[0].get_xdata(), on.impacts["fixed 900 m"].impact_y_m.values)
    assert "above sea level" in fig.axes[1].get_ylabel()
    lo, hi = fig.axes[0].collections[0].get_clim()
    assert lo == pytest.approx(table.height_m.min() + datum)
    assert hi == pytest.approx(table.height_m.max() + datum)
    out = plot_terrain_impacts(table, on.impacts, tmp_path / "terrain.png", target_xy=TARGET)
    assert out.stat().st_size > 20_000


def test_altitude_plot_shows_the_ground_profile(colorado):
    datum, table = colorado
    res = ad.simulate(ad.Release(700.0, 800.0, 3000.0), ad.FixedAltitude(900.0), WIND,
                      atmosphere=ad.ThesisAtmosphere(datum), terrain=table, record_history=True)
    fig = altitude_downrange_figure(res.history)
    ax = fig.axes[0]
    ground = [ln for ln in ax.get_lines() if ln.get_color() == "saddlebrown"
              and len(ln.get_xdata()) > 10]
    assert len(ground) == 1
    h = res.history.isel(run=0)
    ok = np.isfinite(h.altitude_m.values)
    np.testing.assert_allclose(ground[0].get_ydata(), h.ground_height_m.values[ok])
    # the track ends on the profile
    track = [ln for ln in ax.get_lines() if ln.get_linestyle() == "-" and len(ln.get_xdata()) > 10]
    assert track[0].get_ydata()[-1] == pytest.approx(ground[0].get_ydata()[-1], abs=1e-9)
    assert ax.get_ylabel() == f"altitude above the datum ({datum:.0f} m above sea level) [m]"
