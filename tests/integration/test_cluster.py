"""Scale-out on Dask: the planner's slices and a campaign's metrics are identical serial,
multi-core and on a 2-worker LocalCluster, also when a worker dies mid-run (its tasks run again
and nothing is lost or counted twice)."""

import os
import signal
import warnings

import numpy as np
import pytest
from distributed.diagnostics.plugin import SchedulerPlugin

import airdrop
from airdrop.cluster import DaskExecutor, executor_from_options
from airdrop.distributions import Gaussian, ImpactDistribution
from airdrop.errors import positive
from airdrop.model import DropModel
from airdrop.montecarlo import CampaignSpec, run_campaign
from airdrop.onboard import OnboardConfig, OnboardPolicy, SliceTable, WindColumn
from airdrop.planner import PlannerSettings, discretize, plan
from airdrop.planner.joint import sample_design
from airdrop.uncertainty import normal

TARGET = (0.0, 1300.0)
WIND = airdrop.ConstantWind([0.0, 7.0, 0.0])
DIST = ImpactDistribution([Gaussian(TARGET, ((1e5, 0.0), (0.0, 1e5)))])
#: 3D grid wind (no translation invariance: Newton/Broyden BVPs, several shots per sample).
_x = np.linspace(-4000.0, 6000.0, 11)
_h = np.linspace(0.0, 1200.0, 7)
_X, _Y, _H = np.meshgrid(_x, _x, _h, indexing="ij")
GRID = airdrop.GridWind(_x, _x, _h, 2.0 * np.sin(_X / 3000.0) + 0.002 * _H,
                        7.0 + 1.5 * np.cos(_Y / 2500.0), 0.1 * np.sin((_X + _Y) / 2000.0))


def settings(**kw):
    base = dict(samples=4000, z_max_m=800.0, z_min_m=240.0, bins=(30, 30), chunk_samples=1000,
                seed=3)
    return PlannerSettings(**{**base, **kw})


@pytest.fixture(scope="module")
def cluster():
    # the cluster's own start-up and shut-down chatter (e.g. a worker killed below) is logged,
    # not warned; what distributed does warn about on the way must not fail the module
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=ResourceWarning)
        ex = DaskExecutor.local(2)
        try:
            yield ex
        finally:
            ex.close()


def _same_plan(a, b):
    np.testing.assert_array_equal(a.slices.density, b.slices.density)
    np.testing.assert_array_equal(a.slices.x_edges_m, b.slices.x_edges_m)
    np.testing.assert_array_equal(a.slices.y_edges_m, b.slices.y_edges_m)
    np.testing.assert_array_equal(a.samples.impact_xy, b.samples.impact_xy)
    np.testing.assert_array_equal(a.samples.mass, b.samples.mass)
    np.testing.assert_array_equal(a.bvp.start_xy, b.bvp.start_xy)
    np.testing.assert_array_equal(a.bvp.iterations, b.bvp.iterations)


def test_chunked_draws_are_the_draws_of_all_samples_at_once():
    # every sampling method: a chunk's draws depend on the seed and its indices only
    for method in ("importance", "random", "sobol", "halton", "grid"):
        design = sample_design(DIST, airdrop.Uncertainty(), 5000, method=method, seed=7)
        whole = discretize(DIST, airdrop.Uncertainty(), 5000, method=method, seed=7)
        parts = [design.draw(a, min(a + 777, design.count)) for a in range(0, design.count, 777)]
        np.testing.assert_array_equal(np.concatenate([p.impact_xy for p in parts]),
                                      whole.impact_xy)
        np.testing.assert_array_equal(
            np.concatenate([p.parameters.main_drag_coefficient for p in parts]),
            whole.parameters.main_drag_coefficient)
        total = sum(float(p.weight.sum()) for p in parts)
        np.testing.assert_allclose(np.concatenate([p.weight for p in parts]) / total,
                                   whole.mass, rtol=1e-12)


def test_chunk_size_changes_only_the_last_bits():
    one = plan(DIST, WIND, settings=settings(chunk_samples=10**6))
    six = plan(DIST, WIND, settings=settings())
    np.testing.assert_array_equal(one.samples.impact_xy, six.samples.impact_xy)
    np.testing.assert_array_equal(one.slices.x_edges_m, six.slices.x_edges_m)
    np.testing.assert_allclose(six.slices.density, one.slices.density, rtol=0,
                               atol=1e-12 * one.slices.density.max())


@pytest.mark.parametrize("estimator", ["mass", "thesis"])
def test_dask_slices_identical_to_serial(cluster, estimator):
    # at 1 um the drift guess's Jacobian step (2 shots) is not enough: Broyden shots follow
    s = settings(estimator=estimator, tol_m=1e-6)
    serial = plan(DIST, GRID, settings=s)
    distributed = plan(DIST, GRID, settings=s, executor=cluster)
    _same_plan(serial, distributed)
    assert serial.bvp.evaluations == distributed.bvp.evaluations
    assert serial.bvp.iterations.mean() > 2  # a real Newton/Broyden problem, not 2 shots


@pytest.fixture(scope="module")
def onboard_policy():
    unc = airdrop.Uncertainty(wind_direction_offset_rad=normal(0.0, 0.0))
    slices = plan(DIST, WIND, uncertainty=unc, settings=PlannerSettings(
        samples=10_000, smooth_bins=2.0)).slices
    # 2 Hz updates (the campaign's sensor rate below): the same decisions code, fewer calls
    return OnboardPolicy(OnboardConfig(SliceTable.from_slices(slices),
                                       WindColumn.from_wind_field(WIND), update_interval_s=0.5))


def _campaign(policies, **kw):
    spec = CampaignSpec(runs=12, seed=5, release_xy_m=(0.0, TARGET[1] - 600.0),
                        release_half_width_m=(0.0, 170.0), release_altitude_m=2000.0,
                        perturb=("main_drag_coefficient", "wind_magnitude_scale"))
    return run_campaign(policies, WIND, spec, target_xy=TARGET, chunk_runs=6,
                        model=DropModel(sensor_rate_hz=2.0), **kw)


def _same_campaign(a, b):
    assert a.metrics == b.metrics
    for name in a.impacts:
        for var in ("impact_x_m", "impact_y_m", "transition_altitude_m", "release_y_m"):
            np.testing.assert_array_equal(a.impacts[name][var].values,
                                          b.impacts[name][var].values)
        np.testing.assert_array_equal(a.impacts[name].run.values, np.arange(12))


def test_campaign_identical_serial_multicore_and_dask(cluster, onboard_policy):
    policies = {"fixed": airdrop.FixedAltitude(625.0), "optimized": onboard_policy}
    serial = _campaign(policies, workers=1)
    multicore = _campaign(policies, workers=2)
    distributed = _campaign(policies, executor=cluster)
    _same_campaign(serial, multicore)
    _same_campaign(serial, distributed)
    # the optimized policy really decides per drop (not a constant altitude)
    assert np.ptp(serial.impacts["optimized"].transition_altitude_m.values) > 10.0


class _Killer(SchedulerPlugin):
    """SIGKILL the worker process a task of kind ``task`` has just been sent to (a scheduler
    plugin: the LocalCluster's scheduler runs in this process).  Its nanny starts a new worker
    and the scheduler runs the lost tasks (running there, or finished there and not yet
    gathered) again."""

    name = "airdrop-test-killer"

    def __init__(self, scheduler, pids, task):
        self.scheduler, self.pids, self.task = scheduler, pids, task
        self.killed = None
        self.in_memory_at_kill = 0

    def transition(self, key, start, finish, *args, **kwargs):
        if self.killed is None and finish == "processing" and str(key).startswith(self.task):
            worker = self.scheduler.tasks[key].processing_on.address
            if worker in self.pids:
                self.in_memory_at_kill = sum(ts.state == "memory"
                                             for ts in self.scheduler.tasks.values())
                os.kill(self.pids[worker], signal.SIGKILL)
                self.killed = worker


def _with_killer(cluster, fn, task):
    scheduler = cluster._cluster.scheduler
    killer = _Killer(scheduler, cluster.client.run(os.getpid), task)
    scheduler.add_plugin(killer)
    try:
        result = fn()
    finally:
        scheduler.remove_plugin(name=killer.name)
    assert killer.killed in killer.pids, "no worker was killed mid-run"
    cluster.client.wait_for_workers(2, timeout=180)
    assert killer.killed not in set(cluster.client.scheduler_info(n_workers=-1)["workers"])
    return result, killer


@pytest.mark.parametrize("task", [
    # killed while binning: the pass-1 results held by that worker are lost too and recomputed
    "_bin_chunk",
    pytest.param("_solve_chunk", marks=pytest.mark.slow)])
def test_worker_killed_mid_plan_gives_identical_slices(cluster, task):
    s = settings(samples=4000, chunk_samples=250)
    serial = plan(DIST, GRID, settings=s)
    distributed, killer = _with_killer(
        cluster, lambda: plan(DIST, GRID, settings=s, executor=cluster), task)
    if task == "_bin_chunk":
        assert killer.in_memory_at_kill >= 8   # pass-1 results were held by the workers
    assert len(distributed.samples) == len(serial.samples) == 4000
    _same_plan(serial, distributed)     # no sample lost or counted twice


@pytest.mark.slow
def test_worker_killed_mid_campaign_gives_identical_metrics(cluster, onboard_policy):
    policies = {"fixed": airdrop.FixedAltitude(625.0), "optimized": onboard_policy}
    serial = _campaign(policies, workers=1)
    distributed, _ = _with_killer(cluster, lambda: _campaign(policies, executor=cluster),
                                  "_fly_task")
    _same_campaign(serial, distributed)  # 12 runs per policy, each once, in run order


def test_task_errors_reach_the_caller_as_input_errors(cluster):
    with pytest.raises(airdrop.InputError, match=r"planner.step_m = -1.0 is not allowed"):
        list(cluster.map(positive, [2.0, -1.0], "planner.step_m"))
    assert list(cluster.map(positive, [2.0, 3.0], "x")) == [2.0, 3.0]


def test_bad_cluster_options():
    with pytest.raises(airdrop.InputError, match="--workers"):
        with executor_from_options("tcp://127.0.0.1:1", 2):
            pass
    with pytest.raises(airdrop.InputError, match="--scheduler"):
        DaskExecutor.connect("tcp://127.0.0.1:9", timeout_s=1.0)
    with pytest.raises(airdrop.InputError, match="--workers"):
        DaskExecutor.local(0)
    with executor_from_options() as ex:
        assert ex is None
