"""Scenario files: defaults are Appendix B, round trip through TOML, one schema."""

import tomllib

import numpy as np
import pytest

from airdrop import InputError
from airdrop.scenario import Scenario, json_schema, load_scenario, parse_scenario


def test_defaults_are_appendix_b():
    v = Scenario().vehicle.build()
    # Thesis Appendix B, Table B1
    assert v.mass_kg == 1048.0
    assert (v.main.drag_coefficient, v.main.radius_m) == (1.0487, 9.75)
    assert (v.drogue.drag_coefficient, v.drogue.radius_m) == (0.6, 2.3)
    assert v.main.apparent_mass_coefficient == v.drogue.apparent_mass_coefficient == 0.25
    u = Scenario().uncertainty.build(v.main.drag_coefficient)
    assert u.main_drag_coefficient.params == {"loc": 1.0487, "scale": 0.0422}
    assert u.wind_magnitude_scale.params["scale"] == 0.05
    assert u.wind_direction_offset_rad.params["scale"] == 0.0873


def test_toml_round_trip(tmp_path):
    s = parse_scenario({"name": "x", "wind": {"kind": "constant", "velocity_ms": [1, 2, 0]},
                        "simulation": {"runs": 7, "perturb": True, "seed": 3},
                        "uncertainty": {"wind_magnitude_scale": {
                            "distribution": "uniform", "params": {"loc": 0.9, "scale": 0.2}}}})
    p = tmp_path / "x.toml"
    p.write_text(s.to_toml())
    assert load_scenario(p) == s
    assert tomllib.loads(s.to_toml())["simulation"]["runs"] == 7


def test_same_seed_same_numbers_and_runs_use_distinct_draws():
    s = parse_scenario({"wind": {"kind": "constant", "velocity_ms": [0, 7, 0]},
                        "release": {"altitude_m": 1500, "spread_m": [100, 100]},
                        "simulation": {"runs": 5, "perturb": True, "seed": 11}})
    a, b = s.simulate(), s.simulate()
    np.testing.assert_array_equal(a.impact_xy, b.impact_xy)
    assert np.unique(a.impacts.main_drag_coefficient.values).size == 5
    other = s.model_copy(update={"simulation": s.simulation.model_copy(update={"seed": 12})})
    assert not np.allclose(other.simulate().impact_xy, a.impact_xy)


def test_unknown_distribution_is_named():
    with pytest.raises(InputError, match="scipy.stats"):
        parse_scenario({"uncertainty": {"wind_magnitude_scale": {"distribution": "nope"}}}) \
            .uncertainty.build(1.0)


def test_schema_exports_descriptions():
    props = json_schema()["$defs"]["VehicleSpec"]["properties"]
    assert "mass_kg" in props and "description" in props["mass_kg"]
