"""The per-drop bounds of :mod:`airdrop.montecarlo.bounds` on synthetic inputs, against
direct sampling and closed forms (the simulator-level checks are in
tests/integration/test_oracle_bound.py)."""

import numpy as np
import pytest

from airdrop.montecarlo import bounds as mb


def test_within_and_zone_probabilities_match_sampling():
    """200,000 isotropic normal draws: the Rice CDF and the rectangle product within 0.005
    (the sampling error is ~0.001)."""
    rng = np.random.default_rng(3)
    c = np.array([[30.0, 40.0], [-5.0, 80.0], [0.0, 0.0]])
    s = np.array([20.0, 35.0, 50.0])
    d = rng.standard_normal((200_000, 1, 2)) * s[None, :, None] + c[None]
    for r in (25.0, 60.0, 120.0):
        emp = (np.hypot(d[..., 0], d[..., 1]) < r).mean(axis=0)
        np.testing.assert_allclose(mb.within_probability(c, s, r), emp, atol=0.005)
    box = (10.0, 60.0, -20.0, 90.0)
    inside = ((d[..., 0] >= box[0]) & (d[..., 0] <= box[1])
              & (d[..., 1] >= box[2]) & (d[..., 1] <= box[3])).mean(axis=0)
    np.testing.assert_allclose(mb.zone_probability(c, s, box), inside, atol=0.005)


def test_causal_cep50_of_centred_drops_is_the_rayleigh_median():
    """Drops whose predictable part is on the target (c = 0) at every altitude: the miss is
    Rayleigh of scale s, median s sqrt(2 ln 2) = 1.1774 s; the best altitude is the one of
    least s.  Bisection tolerance 0.05 m."""
    c = np.zeros((4, 3, 2))
    s = np.array([[30.0, 20.0, 25.0]] * 4)
    assert mb.causal_cep50(c, s) == pytest.approx(20.0 * np.sqrt(2 * np.log(2)), abs=0.05)
    # the bound fraction at that radius is one half
    assert mb.causal_fraction_within(c, s, 20.0 * np.sqrt(2 * np.log(2))) == pytest.approx(0.5)


def test_per_drop_bounds_on_a_synthetic_window():
    """Clairvoyant CEP50: the median over drops of each drop's best miss (brute force here);
    hits: drops that land in the zone at every altitude; with no unseen drift (s -> 0) the
    causal bound equals the clairvoyant one."""
    rng = np.random.default_rng(4)
    n, k = 41, 5
    h = mb.deployment_grid(370.0, 400.0, 8.0)
    assert h[-1] == 400.0 and np.all(np.diff(h) > 0) and h.size == k
    xy = rng.normal(0.0, 50.0, (n, k, 2))
    xy[0] = [5.0, 5.0]                     # drop 0 lands in the zone at every altitude
    D = np.zeros((n, k, 2))
    s = np.full((n, k), 1e-3)
    out = mb.per_drop_bounds(h, xy, (0.0, 0.0), D, s, exclusion=(0.0, 10.0, 0.0, 10.0),
                             reference_cep50_m=100.0, cut=0.3)
    best = np.array([min(np.hypot(*xy[i, j]) for j in range(k)) for i in range(n)])
    assert out["clairvoyant_cep50_m"] == np.median(best)
    assert out["causal_cep50_m"] == pytest.approx(np.median(best), abs=0.1)
    inside = [(all(0 <= xy[i, j, 0] <= 10 and 0 <= xy[i, j, 1] <= 10 for j in range(k)))
              for i in range(n)]
    assert out["clairvoyant_hits"] == sum(inside) >= 1
    assert out["causal_hits"] == pytest.approx(sum(inside), abs=1e-6)
    assert out["target_cep50_m"] == 70.0 and out["runs"] == n
    assert out["deployment_grid_m"] == [370.0, 400.0, 8.0]
    frac = np.mean(best < 70.0)
    assert out["causal_fraction_within_target"] == pytest.approx(frac, abs=1e-6)
