"""Scenario files: defaults are Appendix B, round trip through TOML, one schema."""

import math
import tomllib

import numpy as np
import pytest

from airdrop import InputError
from airdrop.scenario import Scenario, json_schema, load_scenario, parse_scenario
from airdrop.study import simulate_scenario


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
    a, b = simulate_scenario(s), simulate_scenario(s)
    np.testing.assert_array_equal(a.impact_xy, b.impact_xy)
    assert np.unique(a.impacts.main_drag_coefficient.values).size == 5
    other = s.model_copy(update={"simulation": s.simulation.model_copy(update={"seed": 12})})
    assert not np.allclose(simulate_scenario(other).impact_xy, a.impact_xy)


def test_unknown_distribution_is_named():
    with pytest.raises(InputError, match="scipy.stats"):
        parse_scenario({"uncertainty": {"wind_magnitude_scale": {"distribution": "nope"}}}) \
            .uncertainty.build(1.0)


def test_schema_exports_descriptions():
    props = json_schema()["$defs"]["VehicleSpec"]["properties"]
    assert "mass_kg" in props and "description" in props["mass_kg"]


# -- TOML written by tomli-w: every value the schema allows round-trips (issue 15) ------------
from importlib import resources  # noqa: E402

from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

TEXT = st.text(max_size=20)  # any unicode: newlines, quotes, backslashes, control characters
POS = st.floats(min_value=0.0, exclude_min=True, allow_nan=False, allow_infinity=False)
ANY = st.floats(allow_nan=False, allow_infinity=False)  # 5e-324 ... 1.8e308, -0.0
RECT = st.tuples(ANY, ANY, ANY, ANY).map(list)
POINT = st.tuples(ANY, ANY).map(list)
REGION = st.one_of(st.builds(lambda r: {"rectangle_m": r}, RECT),
                   st.builds(lambda p: {"polygon_m": p}, st.lists(POINT, min_size=3, max_size=4)))
GAUSS = st.builds(lambda m, w: {"kind": "gaussian", "mean_m": m, "weight": w}, POINT, POS)
UNIFORM = st.builds(lambda r, lv, w: {"kind": "uniform", "rectangle_m": r, "weight": w,
                                      **({"level": lv} if lv else {})}, RECT, st.none() | POS,
                    POS)
LAW = st.builds(lambda d, p: {"distribution": d, "params": p}, TEXT,
                st.dictionaries(TEXT, ANY, max_size=3))



@st.composite
def _vehicle(draw):
    """A vehicle within the schema's physical bounds (mass 1-50,000 kg, C_d <= 3, radius
    0.1-50 m, and a main that descends at least 1 m/s at sea level: Eq. (31) gives the largest
    radius, taken with a 10 % margin for the apparent mass and the density's rounding)."""
    mass = draw(st.floats(1.0, 50_000.0))
    cd = draw(st.floats(0.01, 3.0))
    r_max = min(50.0, 0.9 * math.sqrt(2.0 * mass * 9.80665 / (1.2257 * math.pi * cd)))
    return {"mass_kg": mass, "main": {"drag_coefficient": cd,
                                      "radius_m": draw(st.floats(0.1, max(0.1, r_max)))}}


VEHICLE = _vehicle()
SCENARIOS = st.fixed_dictionaries({
    "name": TEXT,
    "description": TEXT,
    "vehicle": VEHICLE,
    "wind": st.one_of(
        st.fixed_dictionaries({"kind": st.just("constant"),
                               "velocity_ms": st.tuples(ANY, ANY, ANY).map(list)}),
        st.fixed_dictionaries({"kind": st.just("file"), "file": TEXT.filter(bool),
                               "time": st.none() | st.integers(-2**63, 2**63 - 1) | TEXT,
                               "origin": st.none() | POINT})),
    "release": st.fixed_dictionaries({"altitude_m": st.floats(700, 15000),
                                      "x_m": ANY, "y_m": ANY}),
    "simulation": st.fixed_dictionaries({"perturb": st.booleans(),
                                         "seed": st.integers(0, 2**63 - 1),
                                         "max_time_s": st.none() | st.floats(
                                             0.0, 86_400.0, exclude_min=True)}),
    "uncertainty": st.fixed_dictionaries({"wind_magnitude_scale": LAW}),
    "planner": st.fixed_dictionaries({"distribution": st.fixed_dictionaries({
        "components": st.lists(GAUSS | UNIFORM, min_size=1, max_size=3),
        "exclusions": st.lists(REGION, max_size=2)})}),
    "montecarlo": st.fixed_dictionaries({
        "regions": st.dictionaries(TEXT, REGION, max_size=3),  # "drop zone A", "", "a.b"
        "roads_m": st.lists(st.lists(POINT, min_size=2, max_size=3), max_size=2),
        "release_centre": st.sampled_from(["carp", "release"]) | POINT,
        "wind_error": st.none() | st.fixed_dictionaries({"on_top_of_uniform": st.booleans()})}),
    "site": st.fixed_dictionaries({"name": TEXT, "latitude_deg": st.none() | st.floats(-90, 90)}),
})


def _drop_none(d):
    if isinstance(d, dict):
        return {k: _drop_none(v) for k, v in d.items() if v is not None}
    return [_drop_none(v) for v in d] if isinstance(d, list) else d


@settings(max_examples=40, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(SCENARIOS)
def test_to_toml_round_trips_every_schema_value(data):
    """The hand-written writer escaped neither newlines nor keys ("drop zone A"): its files no
    longer parsed.  Now the text parses and validates back to the same scenario."""
    s = parse_scenario(_drop_none(data))
    text = s.to_toml()
    assert parse_scenario(tomllib.loads(text)) == s


def test_to_toml_examples_with_special_names():
    s = parse_scenario({"name": 'drop "one"\nsecond line \\ é 🪂',
                        "montecarlo": {"regions": {"drop zone A": {"rectangle_m": [0, 1, 0, 1]},
                                                   "a.b": {"rectangle_m": [5e-324, 1e300, 0, 2]}}},
                        "release": {"x_m": -1e-300, "y_m": 1.7976931348623157e308}})
    back = tomllib.loads(s.to_toml())
    assert back["name"] == s.name
    assert set(back["montecarlo"]["regions"]) == {"drop zone A", "a.b"}
    assert back["montecarlo"]["regions"]["a.b"]["rectangle_m"][:2] == [5e-324, 1e300]
    assert back["release"]["y_m"] == 1.7976931348623157e308
    assert parse_scenario(back) == s


def _example_scenarios():
    for p in sorted((resources.files("airdrop") / "examples").iterdir(), key=lambda p: p.name):
        data = tomllib.loads(p.read_text(encoding="utf-8")) if p.name.endswith(".toml") else {}
        if set(data) - {"costmap"}:  # the others are bare cost-map specs
            yield p.name, data


@pytest.mark.parametrize("name, data", list(_example_scenarios()))
def test_bundled_examples_round_trip(name, data):
    """Every bundled example (cost-map zones as arrays of tables, roads, WRF) survives
    to_toml."""
    s = parse_scenario(data, name)
    assert parse_scenario(tomllib.loads(s.to_toml())) == s


def test_empty_scenario_file_is_refused(tmp_path):
    """An empty (0-byte) or blank file used to mean "all defaults" and ran a default drop."""
    for text in ("", " \n\n\t  \n"):
        p = tmp_path / "e.toml"
        p.write_text(text)
        with pytest.raises(InputError, match="scenario file is empty"):
            load_scenario(p)
    p.write_text('name = "defaults"\n')  # a deliberate file still means the defaults
    assert load_scenario(p) == Scenario(name="defaults")
