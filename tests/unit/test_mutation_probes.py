"""Tests that kill the single-line bugs a hand-made mutation probe found surviving (issue 15):
slice bin areas with the x bin count on both axes (every test had square bins), exclusion hits
counting only the last region (every test had one), the onboard inflation drift taking the wind
at ``g + z_inf`` instead of ``g + z_inf / 2`` (no sheared-wind check).  The BVP's 2-D miss is in
``test_guards.py`` (a 3D-wind re-descent of the returned starts)."""

import numpy as np
import pytest

import airdrop as ad
from airdrop.distributions import Gaussian, ImpactDistribution, Region
from airdrop.montecarlo import impact_metrics
from airdrop.onboard import OnboardConfig, SliceTable, WindColumn
from airdrop.onboard.engine import Engine
from airdrop.planner import PlannerSettings, plan


def test_non_square_bins_integrate_to_the_probability_in_the_slices():
    """Mass estimator: a slice's density times each bin's area (from its own edges, north bins
    times east bins of different sizes) sums to the probability carried by the converged samples
    (the Liouville flow conserves it, thesis Eq. 34), on every slice."""
    dist = ImpactDistribution([Gaussian((0.0, 1300.0), ((4e4, 0.0), (0.0, 1e5)))])
    r = plan(dist, ad.ConstantWind((1.0, 6.0, 0.0)),
             settings=PlannerSettings(samples=4000, z_max_m=600.0, z_min_m=520.0, bins=(24, 7),
                                      seed=2))
    s = r.slices
    assert s.density.shape[1:] == (24, 7)
    area = np.diff(s.x_edges_m, axis=1)[:, :, None] * np.diff(s.y_edges_m, axis=1)[:, None, :]
    # the bins are not square: the east bins are much wider than the north ones
    assert np.all(np.diff(s.y_edges_m, axis=1).mean(1) > 2 * np.diff(s.x_edges_m, axis=1).mean(1))
    total = (s.density * area).sum(axis=(1, 2))
    np.testing.assert_allclose(total, s.attrs["probability_in_slices"], rtol=1e-9)


def test_exclusion_hits_count_impacts_in_any_of_several_regions():
    """Table 5.1's "hits in exclusion regions" with two regions (one overlapping a third): an
    impact counts once, in whichever region it falls."""
    a = Region.rectangle(0, 10, 0, 10)
    b = Region.rectangle(100, 110, 0, 10)
    c = Region.rectangle(5, 15, 0, 10)                  # overlaps a
    imp = np.array([[1, 1], [2, 2], [3, 3],             # in a
                    [101, 1], [105, 5],                 # in b
                    [7, 5],                             # in a and c
                    [50, 50], [-5, 0]], float)          # nowhere
    assert impact_metrics(imp, (0, 0), exclusions=[a, b], ci=False)["exclusion_hits"] == 6
    assert impact_metrics(imp, (0, 0), exclusions=[b, a], ci=False)["exclusion_hits"] == 6
    assert impact_metrics(imp, (0, 0), exclusions=[a, b, c], ci=False)["exclusion_hits"] == 6
    assert impact_metrics(imp, (0, 0), exclusions=[c], ci=False)["exclusion_hits"] == 1


def _table():
    alt = np.arange(1000.0, 239.0, -4.0)
    xe = np.repeat(np.linspace(-1500.0, 1500.0, 31)[None], alt.size, 0)
    ye = np.repeat(np.linspace(-1500.0, 1500.0, 31)[None], alt.size, 0)
    return SliceTable(alt, xe, ye, np.ones((alt.size, 30, 30)) * 1e-7)


@pytest.mark.parametrize("predictor", ["quasi_steady", "numerical"])
def test_inflation_drift_takes_the_wind_half_way_through_the_inflation(predictor):
    """During the inflation the package falls ``z_inf`` in ``t_inf`` (thesis Ch. 3): in a wind
    linear in altitude, ``w(h) = a + b h``, the mean wind over the layer ``[g, g + z_inf]`` is
    exactly ``w(g + z_inf / 2)``, and the predicted position moves by that times ``t_inf``."""
    h = np.array([0.0, 3000.0])
    a_n, b_n, a_e, b_e = 1.0, 0.004, 3.0, 0.01          # 12 and 30 m/s of shear over 3 km
    wind = WindColumn(h, a_n + b_n * h, a_e + b_e * h)
    kw = dict(table=_table(), wind=wind, z_inf_m=130.0, predictor=predictor)
    with_inf = Engine(OnboardConfig(inflation_time_s=5.8, **kw))
    without = Engine(OnboardConfig(inflation_time_s=0.0, **kw))
    pos = np.array([[0.0, 0.0, 2500.0], [200.0, -100.0, 1800.0]])
    vel = np.array([[1.0, 3.0, -30.0], [1.5, 4.0, -25.0]])
    g = with_inf.grid
    mid = g + 0.5 * 130.0
    expect_n, expect_e = (a_n + b_n * mid) * 5.8, (a_e + b_e * mid) * 5.8
    d = with_inf._grid_positions(pos, vel, True) - without._grid_positions(pos, vel, True)
    np.testing.assert_allclose(d[0], np.broadcast_to(expect_n, d[0].shape), atol=1e-9)
    np.testing.assert_allclose(d[1], np.broadcast_to(expect_e, d[1].shape), atol=1e-9)
    zc = np.broadcast_to(g[::7], (2, g[::7].size))
    x1, y1 = with_inf._positions(pos, vel, zc, True)
    x0, y0 = without._positions(pos, vel, zc, True)
    np.testing.assert_allclose(x1 - x0, (a_n + b_n * (zc + 65.0)) * 5.8, atol=1e-9)
    np.testing.assert_allclose(y1 - y0, (a_e + b_e * (zc + 65.0)) * 5.8, atol=1e-9)


# -- survivors of the mutmut run (tools/mutation.sh) over montecarlo/metrics -------------------
def test_impact_metrics_every_value_by_hand():
    """Every number impact_metrics returns, against a hand computation (Table 5.1 columns):
    target-centred CEP50/90 (numpy percentiles of the distances to the target, not to the
    mean), mean errors north and east, and the seeded bootstrap intervals (default on, seed 0)."""
    from airdrop.montecarlo import bootstrap_ci, cep

    rng = np.random.default_rng(8)
    imp = np.column_stack([rng.normal(30.0, 40.0, 301), rng.normal(-20.0, 70.0, 301)])
    tgt = (10.0, 5.0)
    r = np.hypot(imp[:, 0] - 10.0, imp[:, 1] - 5.0)
    m = impact_metrics(imp, tgt)
    assert m["runs"] == 301
    assert m["cep50_m"] == pytest.approx(np.percentile(r, 50), rel=1e-12)
    assert m["cep90_m"] == pytest.approx(np.percentile(r, 90), rel=1e-12)
    assert m["cep90_m"] > m["cep50_m"]
    assert m["mean_error_north_m"] == pytest.approx(imp[:, 0].mean() - 10.0, rel=1e-12)
    assert m["mean_error_east_m"] == pytest.approx(imp[:, 1].mean() - 5.0, rel=1e-12)
    for q in (50, 90):
        ci = m[f"cep{q}_ci_m"]
        assert ci == bootstrap_ci(imp, lambda s: cep(s, np.array(tgt), q), seed=0)
        assert ci[0] < m[f"cep{q}_m"] < ci[1]
    assert impact_metrics(imp, tgt, seed=4)["cep50_ci_m"] != m["cep50_ci_m"]
    assert "cep50_ci_m" not in impact_metrics(imp, tgt, ci=False)


@pytest.mark.parametrize("roads, field", [
    ([np.array([[0.0, 0.0], [1.0, 1.0]]), np.array([[5.0, 5.0]])], "roads[1]"),
    ([np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])], "roads[0]"),
    ([np.array([[0.0, 0.0], [np.nan, 1.0]])], "roads[0]"),
    ([np.array([0.0, 1.0, 2.0])], "roads[0]"),
])
def test_bad_road_polylines_name_the_road(roads, field):
    from airdrop.errors import InputError
    from airdrop.montecarlo import distance_to_polylines

    with pytest.raises(InputError) as e:
        distance_to_polylines(np.zeros((3, 2)), roads)
    assert str(e.value).startswith(field)
    with pytest.raises(InputError) as e:
        distance_to_polylines(np.zeros((3, 2)), [])
    assert str(e.value) == "roads = [] is not allowed: needs at least one polyline"


def test_distance_to_many_segments_is_exact():
    """More segments than one block of the vectorized search (512): a zig-zag road of 1,500
    segments, against the distance computed segment by segment."""
    from airdrop.montecarlo import distance_to_polylines

    x = np.arange(1501.0) * 10.0
    road = np.column_stack([x, np.where(np.arange(1501) % 2 == 0, 0.0, 10.0)])
    rng = np.random.default_rng(2)
    imp = np.column_stack([rng.uniform(-100, 15100, 50), rng.uniform(-200, 200, 50)])
    d = distance_to_polylines(imp, [road[:700], road[699:]])
    ref = np.full(50, np.inf)
    for a, b in zip(road[:-1], road[1:]):
        t = np.clip(((imp - a) @ (b - a)) / ((b - a) @ (b - a)), 0, 1)
        ref = np.minimum(ref, np.hypot(*(imp - a - t[:, None] * (b - a)).T))
    np.testing.assert_allclose(d, ref, atol=1e-9)


# -- survivors ("no tests") of mutmut over planner/slices ------------------------------------
def test_compute_slices_is_the_plan_of_one_chunk():
    """compute_slices (all samples in one chunk) and plan (the same steps on fixed chunks) give
    the same slices when plan's one chunk holds every sample, for both estimators."""
    from airdrop.planner import compute_slices

    wind = ad.ConstantWind((1.0, 6.0, 0.0))
    dist = ImpactDistribution([Gaussian((0.0, 1300.0), ((4e4, 0.0), (0.0, 1e5)))])
    for estimator in ("mass", "thesis"):
        st = PlannerSettings(samples=1500, z_max_m=600.0, z_min_m=540.0, bins=(12, 9),
                             estimator=estimator, chunk_samples=4000, seed=5)
        r = plan(dist, wind, settings=st)
        s = compute_slices(r.samples, r.bvp, wind, 600.0, 540.0, bins=(12, 9),
                           estimator=estimator)
        np.testing.assert_array_equal(s.altitude_m, r.slices.altitude_m)
        np.testing.assert_allclose(s.x_edges_m, r.slices.x_edges_m, rtol=1e-12)
        np.testing.assert_allclose(s.y_edges_m, r.slices.y_edges_m, rtol=1e-12)
        np.testing.assert_allclose(s.density, r.slices.density, rtol=1e-9, atol=1e-300)
        assert s.attrs["estimator"] == estimator and s.attrs["bins"] == "12x9"


def test_sample_positions_draw_each_bin_with_its_probability():
    """Slices.sample_positions: a bin is chosen with probability density x area (unequal,
    non-square bins) and the point is uniform inside it; ``level`` picks the nearest slice."""
    from airdrop.planner import Slices

    alt = np.array([600.0, 560.0])
    xe = np.array([[0.0, 10.0, 40.0], [0.0, 1.0, 2.0]])          # bins 10 m and 30 m north
    ye = np.array([[0.0, 5.0, 7.0, 27.0], [0.0, 1.0, 2.0, 3.0]])  # 5, 2 and 20 m east
    d = np.zeros((2, 2, 3))
    d[0] = [[1.0, 0.0, 2.0], [0.5, 3.0, 0.0]]
    d[1] = 1.0
    s = Slices(alt, xe, ye, d)
    assert s.level(590.0) == 0 and s.level(570.0) == 1 and s.level(100.0) == 1
    area = np.outer(np.diff(xe[0]), np.diff(ye[0]))
    p = (d[0] * area).ravel() / (d[0] * area).sum()
    n = 40_000
    pts = s.sample_positions(601.0, n, np.random.default_rng(3))
    i = np.searchsorted(xe[0], pts[:, 0], side="right") - 1
    j = np.searchsorted(ye[0], pts[:, 1], side="right") - 1
    assert np.all((0 <= i) & (i < 2) & (0 <= j) & (j < 3))
    freq = np.bincount(i * 3 + j, minlength=6) / n
    # binomial standard error below 0.0025 for every bin: 5 sigma
    np.testing.assert_allclose(freq, p, atol=0.0125)
    # uniform inside a bin: the mean position in bin (1, 1) is its centre
    sel = (i == 1) & (j == 1)
    np.testing.assert_allclose(pts[sel].mean(axis=0), [25.0, 6.0], atol=0.3)


def test_bootstrap_ci_by_hand_and_its_limits():
    """The percentile bootstrap redone by hand with the same generator (every row may be drawn,
    ``level`` sets the quantiles), the default seed 0, 2 rows the fewest, one-line refusals."""
    from airdrop.errors import InputError
    from airdrop.montecarlo import bootstrap_ci

    v = np.array([3.0, 1.0, 4.0, 1.0, 5.0, 9.0, 2.0])
    rng = np.random.default_rng(np.random.SeedSequence(0))
    stats = np.array([v[rng.integers(0, 7, 7)].mean() for _ in range(300)])
    lo, hi = bootstrap_ci(v, np.mean, n_boot=300, level=0.8)
    assert (lo, hi) == (np.quantile(stats, 0.1), np.quantile(stats, 0.9))
    assert bootstrap_ci(v, np.mean) == bootstrap_ci(v, np.mean, seed=0, n_boot=2000)
    assert bootstrap_ci(v[:2], np.mean, n_boot=50)[0] <= bootstrap_ci(v[:2], np.mean,
                                                                      n_boot=50)[1]
    with pytest.raises(InputError) as e:
        bootstrap_ci(v[:1], np.mean)
    assert str(e.value) == "values = 1 is not allowed: needs at least 2 rows to bootstrap"


def test_metric_details_roads_and_seeds():
    from airdrop.montecarlo import distance_to_polylines

    imp = np.array([[0.0, 3.0], [10.0, 4.0], [20.0, 0.5], [0.3, 0.2]])
    # a zero-length segment (repeated vertex) and segments shorter than a metre
    road = np.array([[0.0, 0.0], [0.0, 0.0], [0.5, 0.0], [0.5, 0.5], [20.0, 0.5]])
    d = distance_to_polylines(imp, [road])
    np.testing.assert_allclose(d, [np.hypot(0.5, 2.5), 3.5, 0.0, 0.2], atol=1e-12)
    m = impact_metrics(imp, (0.0, 0.0), roads=[road], ci=False)
    assert m["road_mean_m"] == pytest.approx(d.mean())
    assert m["road_median_m"] == pytest.approx(np.median(d))
    rng = np.random.default_rng(1)
    many = rng.normal(0.0, 30.0, (200, 2))
    a, b = impact_metrics(many, (0, 0)), impact_metrics(many, (0, 0), seed=4)
    assert a["cep90_ci_m"] != b["cep90_ci_m"] and a["cep50_ci_m"] != b["cep50_ci_m"]


def test_cep_defaults_to_the_median():
    from airdrop.montecarlo import cep

    imp = np.array([[0.0, 1.0], [0.0, 2.0], [0.0, 3.0], [0.0, 4.0], [0.0, 10.0]])
    assert cep(imp, (0.0, 0.0)) == 3.0 == cep(imp, (0.0, 0.0), 50)
