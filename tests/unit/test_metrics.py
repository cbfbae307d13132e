"""Chapter 5 metrics against hand-computed cases."""

import numpy as np
import pytest

from airdrop import InputError
from airdrop.distributions import Region
from airdrop.montecarlo import (bootstrap_ci, cep, distance_to_polylines, fraction_in, hits_in,
                                impact_metrics)


def test_cep_is_target_centred():
    # four impacts 10, 20, 30, 40 m east of the target at (100, 200)
    imp = np.array([[100, 210], [100, 220], [100, 230], [100, 240]], float)
    assert cep(imp, (100, 200), 50) == pytest.approx(25.0)   # median of 10..40
    assert cep(imp, (100, 200), 100) == pytest.approx(40.0)
    # about their own mean (100, 225) the spread would be 5..15: target-centred is not that
    assert cep(imp, (100, 225), 50) == pytest.approx(10.0)


def test_hits_fractions_and_outside():
    box = Region.rectangle(0, 10, 0, 10)
    other = Region.rectangle(20, 30, 0, 10)
    imp = np.array([[5, 5], [6, 6], [25, 5], [50, 50]], float)
    assert hits_in(imp, box) == 2 and fraction_in(imp, box) == 0.5
    m = impact_metrics(imp, (5, 5), exclusions=[other], regions={"u1": box, "u2": other},
                       ci=False)
    assert m["exclusion_hits"] == 1
    assert (m["fraction_u1"], m["fraction_u2"], m["fraction_outside"]) == (0.5, 0.25, 0.25)


def test_distance_to_roads_by_hand():
    roads = [np.array([[0, 0], [100, 0]], float),          # a road along x (north) at y = 0
             np.array([[50, 50], [50, 80], [80, 80]], float)]
    imp = np.array([[50, 10], [200, 0], [60, 79], [50, 65], [-30, -40]], float)
    d = distance_to_polylines(imp, roads)
    np.testing.assert_allclose(d, [10.0, 100.0, 1.0, 0.0, 50.0], atol=1e-12)
    m = impact_metrics(imp, (0, 0), roads=roads, ci=False)
    assert m["road_median_m"] == pytest.approx(10.0) and m["road_max_m"] == pytest.approx(100.0)


def test_bootstrap_is_reproducible_and_brackets_the_estimate():
    rng = np.random.default_rng(1)
    imp = rng.normal(0, 50, (500, 2))
    lo, hi = bootstrap_ci(imp, lambda s: cep(s, (0, 0), 50), seed=3)
    assert (lo, hi) == bootstrap_ci(imp, lambda s: cep(s, (0, 0), 50), seed=3)
    est = cep(imp, (0, 0), 50)
    # Rayleigh median for sigma 50: 50 sqrt(2 ln 2) = 58.9 m
    assert lo < est < hi and lo < 58.9 < hi and hi - lo < 15


def test_bad_input():
    with pytest.raises(InputError, match="impacts_xy"):
        cep(np.zeros((3, 3)), (0, 0))
    with pytest.raises(InputError, match="roads"):
        distance_to_polylines(np.zeros((2, 2)), [])


def test_every_metric_has_one_label():
    """One label table (METRIC_LABELS) for the CLI, the demo and the study's outputs: every
    scalar metric impact_metrics writes has a label and a format that formats its value."""
    from airdrop.montecarlo import METRIC_LABELS, metric_rows

    a = np.array([[0.0, 10.0], [5.0, -5.0], [20.0, 3.0]])
    m = impact_metrics(a, (0.0, 0.0), exclusions=[Region.rectangle(-1, 1, 9, 11)],
                       regions={"A": Region.rectangle(-10, 10, -10, 10)},
                       roads=[[(0.0, -50.0), (0.0, 50.0)]], ci=False)
    m["mean_time_under_main_s"] = 81.5                 # added by the campaign
    scalars = [k for k in m if not k.startswith("fraction_")]
    assert set(scalars) <= set(METRIC_LABELS)
    rows = metric_rows(scalars, {"fixed": m})
    assert [key for _, key, _ in rows] == scalars + ["fraction_A", "fraction_outside"]
    for label, key, fmt in rows:
        assert label and fmt.format(m[key])
    assert dict((k, (lab, f)) for lab, k, f in rows)["cep50_m"] == METRIC_LABELS["cep50_m"]
    assert rows[-2][0] == "fraction A" and rows[-2][2].format(m["fraction_A"]) == "66.7%"
