"""One registry of transition policies (issue 17 item 1): the schema, the CLI override and the
study read the same names, and each entry builds the class it names."""

import pytest

from airdrop.errors import InputError
from airdrop.policy_registry import NAMES, REGISTRY, check_names, label, slices_needed
from airdrop.scenario import Scenario, parse_scenario


def test_the_schema_offers_exactly_the_registered_names():
    schema = Scenario.model_json_schema()
    enum = schema["$defs"]["MonteCarloSpec"]["properties"]["policies"]["items"]["enum"]
    assert tuple(enum) == NAMES
    sc = parse_scenario({"montecarlo": {"policies": list(NAMES)}})
    assert tuple(sc.montecarlo.policies) == NAMES
    with pytest.raises(InputError, match="montecarlo.policies"):
        parse_scenario({"montecarlo": {"policies": ["fixed", "clairvoyant"]}})


def test_names_are_checked_once_with_one_line():
    assert check_names("--policy", ("fixed", "learning")) == ["fixed", "learning"]
    for bad in (["fixed", "fixed"], ["optimised"]):
        with pytest.raises(InputError, match=r"^--policy = .* must be distinct names among "
                                             r"fixed, fixed_agl, optimized"):
            check_names("--policy", bad)


def test_labels_and_slices():
    assert label("fixed") == "fixed z_t" and label("not registered") == "not registered"
    assert slices_needed(["fixed"]) == set()
    assert slices_needed(["fixed", "learning", "no_uncertainty"]) == {"optimized",
                                                                       "no_uncertainty"}
    assert all(REGISTRY[n].slices in (None, "optimized", "no_uncertainty") for n in NAMES)


def test_fixed_entry_builds_the_scenario_altitude():
    import numpy as np

    from airdrop.policy import FixedAltitude
    from airdrop.policy_registry import PolicyContext

    sc = parse_scenario({"transition": {"altitude_m": 700.0}})
    ctx = PolicyContext(sc, None, None, None, None, None, 130.0, {}, {})
    p = REGISTRY["fixed"].build(ctx)
    assert isinstance(p, FixedAltitude)
    assert np.array_equal(p.transition_altitude(0.0, np.zeros((3, 6))), [700.0] * 3)
