"""Reproducibility: a batch is many independent drops, seeds fix the Eq. (22)-(26) draws, and
numba's thread count changes nothing.

Drops are independent (one RK4 trajectory each, Eq. 11-17), so batching, splitting the kernel
call at sensor instants, or spreading drops over threads must give bit-identical numbers: every
comparison below is exact (``assert_array_equal``), not approximate.
"""

import numba
import numpy as np
import pytest
from numpy.testing import assert_array_equal

import airdrop as ad

IMPACT_VARS = ("impact_x_m", "impact_y_m", "impact_time_s", "impact_velocity_ms",
               "transition_altitude_m", "transition_time_s", "opening_time_s", "status")

RELEASE = ad.Release(x_m=np.array([0.0, 400.0, -300.0, 900.0, 150.0]),
                     y_m=np.array([0.0, -250.0, 500.0, 100.0, -900.0]),
                     altitude_m=np.array([4000.0, 3500.0, 4200.0, 3000.0, 2500.0]))
PARAMS = ad.Parameters(main_drag_coefficient=np.array([1.0487, 1.10, 0.98, 1.02, 1.07]),
                       wind_magnitude_scale=np.array([1.0, 1.08, 0.93, 1.0, 1.12]),
                       wind_direction_offset_rad=np.array([0.0, 0.1, -0.15, 0.05, 0.2]))


def _single(release, i):
    return ad.Release(release.x_m[i], release.y_m[i], release.altitude_m[i])


def test_batch_equals_single_drops(vehicle, wind_case, history):
    """Five drops with different releases and Eq. (22)-(26) parameters in the 3D grid wind: the
    batch gives, drop by drop, exactly the single-drop results and histories."""
    wind = wind_case("grid").wind
    batch = ad.simulate(RELEASE, ad.FixedAltitude(625.0), wind, vehicle, PARAMS,
                        record_history=True)
    for i in range(len(PARAMS)):
        one = ad.simulate(_single(RELEASE, i), ad.FixedAltitude(625.0), wind, vehicle,
                          PARAMS.take([i]), record_history=True)
        for name in IMPACT_VARS:
            assert_array_equal(one.impacts[name].values[0], batch.impacts[name].values[i])
        assert_array_equal(history(one)["state"], history(batch, i)["state"])


class _PolicyEveryUpdate:
    """A non-static policy (asked at every 10 Hz sensor update) that returns a fixed altitude."""

    static = False

    def __init__(self, altitude_m):
        self.altitude_m = altitude_m
        self.calls = 0

    def transition_altitude(self, time_s, state, index):
        self.calls += 1
        # the simulator names each row's drop: only drops still under the drogue are asked
        assert index.shape == (len(state),) and np.all(np.diff(index) > 0)
        return np.full(len(state), self.altitude_m)


def test_chunked_kernel_calls_equal_one_call(vehicle, wind_case):
    """A dynamic policy advances the kernel one sensor period at a time (the feedback loop of the
    thesis's Figure 2.2); asked for a fixed altitude, it gives exactly FixedAltitude's results."""
    wind = wind_case("profile").wind
    static = ad.simulate(RELEASE, ad.FixedAltitude(625.0), wind, vehicle, PARAMS)
    policy = _PolicyEveryUpdate(625.0)
    dynamic = ad.simulate(RELEASE, policy, wind, vehicle, PARAMS)
    assert policy.calls > 500  # ~one call per 0.1 s of drogue descent, > 70 s
    for name in IMPACT_VARS:
        assert_array_equal(static.impacts[name].values, dynamic.impacts[name].values)


def test_descend_main_batch_equals_single(vehicle, wind_case):
    """``descend_main`` integrates lanes in blocks of 64; a sample's result must not depend on
    its block-mates (150 samples = three blocks, one partial)."""
    wind = wind_case("grid").wind
    n = 150
    x, y = np.linspace(-500.0, 500.0, n), np.linspace(300.0, -300.0, n)
    params = ad.Uncertainty().sample(n, seed=3)
    batch = ad.descend_main(x, y, 1000.0, wind, vehicle, params)
    for i in (0, 63, 64, 100, 149):
        one = ad.descend_main(x[i:i + 1], y[i:i + 1], 1000.0, wind, vehicle, params.take([i]))
        assert_array_equal(one.impact_xy[0], batch.impact_xy[i])
        assert_array_equal(one.impact_time_s[0], batch.impact_time_s[i])
        assert_array_equal(one.impact_velocity_ms[0], batch.impact_velocity_ms[i])


@pytest.fixture
def restore_threads():
    before = numba.get_num_threads()
    yield min(2, numba.config.NUMBA_NUM_THREADS)
    numba.set_num_threads(before)


def test_thread_count_does_not_change_results(vehicle, wind_case, restore_threads):
    """Same batch with 1 and 2 numba threads (prange over drops / blocks): identical."""
    if restore_threads < 2:
        pytest.skip("numba has a single thread here")
    wind = wind_case("grid").wind
    n = 200
    params = ad.Uncertainty().sample(n, seed=11)
    rng = np.random.default_rng(0)
    release = ad.Release(rng.uniform(-500, 500, n), rng.uniform(-500, 500, n), 3000.0)
    out = []
    for threads in (1, restore_threads):
        numba.set_num_threads(threads)
        sim = ad.simulate(release, ad.FixedAltitude(625.0), wind, vehicle, params)
        main = ad.descend_main(release.x_m, release.y_m, 1000.0, wind, vehicle, params)
        out.append((sim, main))
    (s1, m1), (s2, m2) = out
    for name in IMPACT_VARS:
        assert_array_equal(s1.impacts[name].values, s2.impacts[name].values)
    assert_array_equal(m1.impact_xy, m2.impact_xy)
    assert_array_equal(m1.impact_time_s, m2.impact_time_s)


def _arrays(p):
    return np.stack([getattr(p, k) for k in ad.Parameters.names()])


def test_same_seed_same_draws_different_seed_different_draws():
    """``Uncertainty.sample(n, seed)`` "draws n parameter sets reproducibly" (Eq. 24-26)."""
    u = ad.Uncertainty()
    assert_array_equal(_arrays(u.sample(100, seed=7)), _arrays(u.sample(100, seed=7)))
    assert_array_equal(_arrays(u.sample(100, seed=7)),
                       _arrays(u.sample(100, seed=np.random.SeedSequence(7))))
    a, b = _arrays(u.sample(100, seed=7)), _arrays(u.sample(100, seed=8))
    assert np.all(a != b)  # continuous draws: no coincidences


def test_same_seed_sequence_object_same_draws():
    """``sample(n, seed)`` accepts a SeedSequence and promises reproducible draws: passing the
    same one twice must give the same parameters (as passing the same int does)."""
    u = ad.Uncertainty()
    ss = np.random.SeedSequence(7)
    assert_array_equal(_arrays(u.sample(20, seed=ss)), _arrays(u.sample(20, seed=ss)))


def test_each_parameter_has_its_own_stream():
    """Docstring promise: "a parameter's draws do not change when another distribution
    changes"."""
    base = ad.Uncertainty().sample(50, seed=5)
    other = ad.Uncertainty(main_drag_coefficient=ad.Distribution(
        "uniform", {"loc": 0.9, "scale": 0.3})).sample(50, seed=5)
    assert_array_equal(base.wind_magnitude_scale, other.wind_magnitude_scale)
    assert_array_equal(base.wind_direction_offset_rad, other.wind_direction_offset_rad)
    assert not np.array_equal(base.main_drag_coefficient, other.main_drag_coefficient)


def test_split_arrays_keep_each_drops_values(vehicle, wind_case):
    """Docstring promise: "drop i gets the same values however a run is later split across
    workers (split the arrays, never the streams)": simulating two halves of a sample gives the
    full run's results."""
    wind = wind_case("constant").wind
    params = ad.Uncertainty().sample(6, seed=1)
    whole = ad.simulate(ad.Release(0.0, 0.0, 2000.0), ad.FixedAltitude(625.0), wind, vehicle,
                        params)
    halves = [ad.simulate(ad.Release(0.0, 0.0, 2000.0), ad.FixedAltitude(625.0), wind, vehicle,
                          params.take(idx)) for idx in (slice(0, 3), slice(3, 6))]
    for name in IMPACT_VARS:
        joined = np.concatenate([h.impacts[name].values for h in halves])
        assert_array_equal(joined, whole.impacts[name].values)


def test_appendix_b_laws_and_no_uncertainty():
    """Appendix B (Table B1): N(1.0487, 0.0422), N(1, 0.05), N(0, 0.0873 rad); 20,000 draws put
    the sample mean within ~4 standard errors (sigma/sqrt(n) = 3e-4, 4e-4, 6e-4) and the sample
    std within 3 %.  ``Uncertainty.none()`` draws the nominal values exactly."""
    p = ad.Uncertainty().sample(20000, seed=0)
    for values, mean, sigma in ((p.main_drag_coefficient, 1.0487, 0.0422),
                                (p.wind_magnitude_scale, 1.0, 0.05),
                                (p.wind_direction_offset_rad, 0.0, 0.0873)):
        assert values.mean() == pytest.approx(mean, abs=4 * sigma / np.sqrt(values.size))
        assert values.std() == pytest.approx(sigma, rel=0.03)
    q = ad.Uncertainty.none().sample(4, seed=0)
    assert np.all(q.main_drag_coefficient == 1.0487)
    assert np.all(q.wind_magnitude_scale == 1.0) and np.all(q.wind_direction_offset_rad == 0.0)
