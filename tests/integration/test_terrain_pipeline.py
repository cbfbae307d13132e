"""A scenario with ``[terrain]`` through the pipeline (issue 19): ``simulate_scenario``,
``run_study`` and its files land on the terrain, on the datum of
:func:`airdrop.terrain.scenario_datum`; the example ``terrain_colorado.toml`` on the real
Colorado met_em file (terrain and wind), checked against that file read with xarray."""

import json
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from airdrop.outputs import write_study
from airdrop.policy_registry import REGISTRY
from airdrop.scenario import parse_scenario
from airdrop.study import run_study, scenario_ground, simulate_scenario

EXAMPLE = Path(str(resources.files("airdrop") / "examples" / "terrain_colorado.toml"))


def _scenario(met_em, **changes):
    data = tomllib.loads(EXAMPLE.read_text())
    data["wind"]["file"] = str(met_em)
    data["terrain"]["file"] = str(met_em)
    for section, values in changes.items():
        if values is None:
            data.pop(section, None)
        else:
            data.setdefault(section, {}).update(values)
    return parse_scenario(data)


@pytest.fixture(scope="module")
def hgt(met_em):
    with xr.open_dataset(met_em) as ds:
        return ds.HGT_M.isel(Time=0).values.astype(float)


def test_datum_is_the_terrain_at_the_frame_origin(met_em, hgt):
    """The origin [39.7056, -107.2903] is next to the grid's centre point (21, 21): the datum
    is the bilinear HGT_M there, within the range of the 3 x 3 points around it."""
    g = scenario_ground(_scenario(met_em))
    cell = hgt[20:23, 20:23]
    assert cell.min() <= g.datum_m <= cell.max()
    assert g.datum_source == "the terrain's elevation at the frame origin"
    assert g.atmosphere.ground_elevation_m == g.datum_m
    assert g.wind.source["altitude_reference"] == "datum"
    assert g.wind.source["datum_elevation_m"] == g.datum_m
    # heights above the datum: inside the file's relief (the table is the largest north-east
    # box inside the grid's footprint, so it may miss the corner extremes), most of it
    t = g.terrain.height_m
    assert hgt.min() - g.datum_m - 1e-6 <= t.min() < -150.0
    assert 60.0 < t.max() <= hgt.max() - g.datum_m + 1e-6
    # an explicit [atmosphere] ground_elevation_m is the datum
    g2 = scenario_ground(_scenario(met_em, atmosphere={"ground_elevation_m": 3000.0}))
    assert g2.datum_m == 3000.0 and g2.wind.source["datum_elevation_m"] == 3000.0
    np.testing.assert_allclose(g2.terrain.height_m, t + g.datum_m - 3000.0, atol=1e-9)


def test_flat_terrain_is_todays_model(met_em):
    """[terrain] kind = "flat" at the datum flies exactly the scenario without [terrain]."""
    sim = {"runs": 3}
    none = simulate_scenario(_scenario(met_em, terrain=None, simulation=sim))
    sc = _scenario(met_em, simulation=sim)
    flat = simulate_scenario(sc.model_copy(update={"terrain": sc.terrain.model_copy(
        update={"kind": "flat", "file": None})}))
    for v in ("impact_x_m", "impact_y_m", "impact_time_s", "transition_altitude_m"):
        np.testing.assert_array_equal(none.impacts[v].values, flat.impacts[v].values)
    assert none.impacts.attrs["terrain"] == "flat at the datum"
    assert none.impacts.attrs["terrain_source"] == "flat at the datum"


def test_simulate_scenario_lands_on_the_terrain(met_em, hgt):
    res = simulate_scenario(_scenario(met_em, simulation={"runs": 6}))
    ds = res.impacts
    assert np.all(ds.status.values == 1)
    datum = ds.attrs["datum_elevation_m"]
    np.testing.assert_allclose(ds.impact_ground_elevation_m - ds.impact_ground_height_m, datum)
    assert np.all((ds.impact_ground_elevation_m >= hgt.min())
                  & (ds.impact_ground_elevation_m <= hgt.max()))
    # the release is 3,000 m above the datum and the floor (300 m above the ground) is below
    # the fixed 600 m: nobody deploys at the floor, every height AGL is 600 m minus the ground
    assert not ds.transition_by_floor.values.any()
    assert "above the datum" in ds.attrs["altitudes"]
    assert ds.attrs["terrain_source"] == "[terrain] heights above the datum"
    assert ds.attrs["terrain"] != "flat at the datum"  # simulate's extent of the table


def test_min_deploy_height_floor_and_fixed_agl_policy(met_em):
    res = simulate_scenario(_scenario(met_em, transition={"altitude_m": 100.0},
                                      simulation={"runs": 3, "min_deploy_height_m": 450.0}))
    ds = res.impacts
    assert ds.transition_by_floor.values.all()
    # deployed at the first 10 Hz update at or below 450 m above the ground: the drogue falls
    # at most ~6 m in 0.1 s at these altitudes
    assert np.all((ds.transition_height_agl_m <= 450.0) & (ds.transition_height_agl_m > 440.0))
    assert "fixed_agl" in REGISTRY


def test_study_over_terrain_writes_its_files(met_em, tmp_path):
    sc = _scenario(met_em, montecarlo={"runs": 8, "workers": 1})
    study = run_study(sc)
    assert study.ground.terrain is not None
    d = study.campaign.impacts["fixed_agl"]
    # fixed_agl deploys 600 m above the ground under the package (one 10 Hz update: ~6 m)
    np.testing.assert_allclose(d.transition_height_agl_m.values, 600.0, atol=8.0)
    paths = write_study(study, tmp_path / "mc")
    assert Path(paths["terrain_impacts"]).is_file()
    doc = json.loads((tmp_path / "mc" / "metrics.json").read_text())
    assert doc["altitude_reference"]["datum_elevation_m"] == study.ground.datum_m
    head = (tmp_path / "mc" / "impacts.csv").read_text().splitlines()[0].split(",")
    assert {"impact_ground_height_m", "impact_ground_elevation_m"} <= set(head)
