"""Closed-loop Monte Carlo campaigns: policies compared on identical random draws.

Every random draw of a campaign derives from one seed: ``SeedSequence(seed).spawn(2)`` gives the
release points (uniform over a box about the release centre, thesis: 500 m x 500 m) and the
uncertain parameters (Appendix B laws; parameters left out of ``perturb`` stay nominal).  Every
policy flies the same releases with the same parameters.

The runs are cut into fixed chunks (:data:`CHUNK_RUNS`), each flown by a fresh copy of the policy
in one batched :func:`airdrop.simulate` call, serially, in worker processes of this machine
(``spawn``, one numba thread each) or as tasks of an executor (e.g. a Dask cluster,
:class:`airdrop.cluster.DaskExecutor`).  The chunks do not depend on the number of workers and
the simulator gives the same numbers however many threads run it, so serial, multi-core and
distributed campaigns agree exactly.
"""

from __future__ import annotations

import copy
import inspect
import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError, positive
from ..simulate import Release, simulate
from ..uncertainty import Parameters, Uncertainty, normal
from ..vehicle import Vehicle
from .metrics import impact_metrics

PARAMETERS = ("main_drag_coefficient", "wind_magnitude_scale", "wind_direction_offset_rad")


@dataclass(frozen=True)
class CampaignSpec:
    """What a campaign draws.

    Parameters
    ----------
    runs : int
    seed : int
    release_xy_m : (float, float)
        Centre of the release box, north and east [m].
    release_half_width_m : (float, float)
        Half-widths of the uniform release box [m]; (0, 0) releases every run at the centre.
    release_altitude_m : float
    perturb : tuple of str
        Which of ``PARAMETERS`` are drawn; the others stay nominal (Fig. 5.5 perturbs C_d and
        the wind magnitude only).
    """

    runs: int = 500
    seed: int = 0
    release_xy_m: tuple = (0.0, 0.0)
    release_half_width_m: tuple = (250.0, 250.0)
    release_altitude_m: float = 4000.0
    perturb: tuple = PARAMETERS

    def __post_init__(self):
        if int(self.runs) < 1:
            raise InputError("montecarlo.runs", self.runs, "must be >= 1")
        positive("montecarlo.release_altitude_m", self.release_altitude_m)
        bad = [p for p in self.perturb if p not in PARAMETERS]
        if bad:
            raise InputError("montecarlo.perturb", bad, f"must be among {', '.join(PARAMETERS)}")
        if any(w < 0 for w in self.release_half_width_m):
            raise InputError("montecarlo.release_half_width_m", self.release_half_width_m,
                             "must be >= 0")

    def draw(self, uncertainty: Uncertainty) -> tuple[Release, Parameters]:
        """The campaign's release points and parameters (the same for every policy)."""
        ss_release, ss_params = np.random.SeedSequence(self.seed).spawn(2)
        rng = np.random.default_rng(ss_release)
        n = int(self.runs)
        x = self.release_xy_m[0] + rng.uniform(-1, 1, n) * self.release_half_width_m[0]
        y = self.release_xy_m[1] + rng.uniform(-1, 1, n) * self.release_half_width_m[1]
        fixed = {}
        for name in PARAMETERS:
            if name not in self.perturb:
                fixed[name] = normal(float(getattr(uncertainty, name).frozen().mean()), 0.0)
        laws = Uncertainty(**{name: fixed.get(name, getattr(uncertainty, name))
                              for name in PARAMETERS})
        return Release(x, y, self.release_altitude_m), laws.sample(n, ss_params)


@dataclass
class CampaignResult:
    """Per policy: the impacts Dataset of :func:`airdrop.simulate` and the metrics dict."""

    impacts: dict
    metrics: dict
    release: Release
    parameters: Parameters
    warnings: dict = field(default_factory=dict)
    seconds: dict = field(default_factory=dict)


#: Runs per chunk: the unit of work a worker process flies and of progress reports.  Chunks
#: are cut the same way whatever the number of workers, so serial and parallel campaigns fly
#: identical batches.
CHUNK_RUNS = 128


def _chunks(n: int, size: int) -> list[np.ndarray]:
    k = max(1, -(-n // size))
    return [c for c in np.array_split(np.arange(n), k) if c.size]


class _RunNumbers:
    """A policy seen with the campaign's run numbers as drop indices (not the chunk's rows), so
    a policy's per-drop memory and random streams follow the run wherever it is flown."""

    def __init__(self, policy, first: int):
        self.policy, self.first = policy, int(first)
        self.static = policy.static

    def transition_altitude(self, time_s, state, index=None):
        if index is not None:
            index = np.asarray(index) + self.first
        return self.policy.transition_altitude(time_s, state, index)


def _fly(policy, wind, vehicle, atmosphere, release: Release, params: Parameters, rows,
         sim_kw, wind_error=None, seed=0):
    """Fly runs ``rows`` (consecutive) of the campaign with a fresh copy of ``policy`` (a
    worker's task).  With an active ``wind_error`` model each drop flies its own truth wind
    (:mod:`.wind_error`: banded grid, policies see the true coordinates)."""
    if hasattr(policy, "reset"):
        policy.reset()
    sub = Release(release.x_m[rows], release.y_m[rows], release.altitude_m)
    p = params.take(rows)
    pol = _RunNumbers(policy, rows[0])
    if wind_error is None or not wind_error.active:
        r = simulate(sub, pol, wind, vehicle, p, atmosphere=atmosphere, **sim_kw)
        return r.impacts, list(r.warnings) + list(getattr(policy, "warnings", []))
    from .wind_error import BandedPolicy, band_offsets, banded_wind

    n = len(rows)
    top = float(np.max(sub.altitude_m))
    scale = p.wind_magnitude_scale if wind_error.on_top_of_uniform else np.ones(n)
    offset = p.wind_direction_offset_rad if wind_error.on_top_of_uniform else np.zeros(n)
    truth = banded_wind(wind, wind_error, scale, offset,
                        wind_error.profiles(rows, top, seed), top)
    shift = band_offsets(n)
    banded = Release(sub.x_m + shift, sub.y_m, sub.altitude_m)
    flat = Parameters(p.main_drag_coefficient, np.ones(n), np.zeros(n))
    r = simulate(banded, BandedPolicy(pol, shift, wind_error, seed, rows[0],
                                      1.0 / sim_kw["sensor_rate_hz"]),
                 truth, vehicle, flat, atmosphere=atmosphere, **sim_kw)
    ds = r.impacts
    ds["impact_x_m"] = ds.impact_x_m - shift
    ds["release_x_m"] = ds.release_x_m - shift
    ds["wind_magnitude_scale"] = ("run", p.wind_magnitude_scale)
    ds["wind_direction_offset_rad"] = ("run", p.wind_direction_offset_rad)
    return ds, list(r.warnings) + list(getattr(policy, "warnings", []))


def _fly_task(shared, item):
    """One executor task, item ``(name, rows)``: ``_fly`` with a fresh copy of policy ``name``
    (a worker keeps ``shared`` for all its tasks: the copy keeps them independent, and a task
    run again gives the same numbers).  ``shared`` is ``(policies, arguments of _fly)``."""
    policies, template = shared
    name, rows = item
    a = list(template)
    a[0], a[_ROWS] = copy.deepcopy(policies[name]), rows
    return _fly(*a)


_ROWS = list(inspect.signature(_fly).parameters).index("rows")


def ignore_interrupts():
    """Initializer of pool workers: Ctrl-C reaches the whole process group, and the parent
    stops the pool (:func:`stop_pool`); a worker taking it too would print its own traceback."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _worker_init():
    ignore_interrupts()
    try:
        import numba

        numba.set_num_threads(1)  # one process per core: no oversubscription
    except Exception:  # noqa: BLE001 - only a performance setting
        pass


def stop_pool(pool) -> None:
    """Cancel a process pool's queued tasks and end its workers now (on Ctrl-C or an error),
    instead of letting ``with ProcessPoolExecutor`` wait for every queued task."""
    procs = list((getattr(pool, "_processes", None) or {}).values())  # shutdown drops them
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        proc.terminate()


def default_workers() -> int:
    """Worker processes used by default: the cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def run_campaign(policies: dict, wind, spec: CampaignSpec | None = None, *, target_xy,
                 vehicle: Vehicle | None = None, uncertainty: Uncertainty | None = None,
                 atmosphere=None, exclusions=(), regions=None, roads=None,
                 ci: bool = True, workers: int | None = 1, chunk_runs: int = CHUNK_RUNS,
                 progress=None, time_step_s: float = 0.1,
                 sensor_rate_hz: float = 10.0, wind_error=None,
                 executor=None, terrain=None) -> CampaignResult:
    """Fly every policy of ``policies`` (name -> TransitionPolicy) on the same draws.

    Parameters
    ----------
    policies : dict
        Name -> policy.  Each chunk of runs is flown by a fresh copy of the policy (``reset()``
        first if it has one), so a policy's memory never leaks between chunks or campaigns.
    wind, vehicle, uncertainty, atmosphere
        As for :func:`airdrop.simulate`; ``uncertainty`` gives the laws the campaign draws from
        (Appendix B by default).
    spec : CampaignSpec
    target_xy : (float, float)
        Centre of the target-centred CEPs [m].
    exclusions, regions, roads
        See :func:`airdrop.montecarlo.impact_metrics`.
    ci : bool
        Bootstrap confidence intervals of the CEPs.
    workers : int or None
        Worker processes; ``None`` uses every core (:func:`default_workers`), 1 flies in this
        process.  The numbers do not depend on it: draws are made here once, and the runs are
        cut into the same chunks of ``chunk_runs`` whatever the number of workers.
    progress : callable, optional
        Called as ``progress(done, total)`` (runs flown over all policies) after each chunk.
    time_step_s, sensor_rate_hz : float
        Passed to :func:`airdrop.simulate`.
    wind_error : WindErrorModel, optional
        Truth-wind model (:mod:`airdrop.montecarlo.wind_error`): ``None`` or ``"uniform"`` is the
        thesis's scale/offset; ``"correlated"`` adds a per-run Gaussian-process error profile
        drawn from ``seed`` and the run number, and the model's sensor noise is added to what
        the policies measure.
    executor : object, optional
        Where the chunks run instead of ``workers``: any object with ``map(fn, items, shared)``
        returning ``fn(shared, item)`` for every item in order (e.g.
        :class:`airdrop.cluster.DaskExecutor`).  The numbers do not depend on it.
    terrain : TerrainTable or Terrain, optional
        Passed to :func:`airdrop.simulate`: every run lands on it (``None``: flat at the datum).
        Distances (CEPs, hits, roads) are horizontal, between impact points on the surface.
        Not with an active ``wind_error``, which flies each run shifted north in its own band.
    """
    spec = spec or CampaignSpec()
    vehicle = vehicle or Vehicle()
    uncertainty = uncertainty or Uncertainty.appendix_b(vehicle.main.drag_coefficient)
    if int(chunk_runs) < 1:
        raise InputError("montecarlo.chunk_runs", chunk_runs, "must be >= 1")
    workers = default_workers() if workers is None else int(workers)
    if workers < 1:
        raise InputError("montecarlo.workers", workers, "must be >= 1 (or omitted: all cores)")
    release, params = spec.draw(uncertainty)
    n = int(spec.runs)
    chunks = _chunks(n, int(chunk_runs))
    sim_kw = {"time_step_s": time_step_s, "sensor_rate_hz": sensor_rate_hz, "terrain": terrain}
    if terrain is not None and wind_error is not None and wind_error.active:
        raise InputError("montecarlo.terrain", "a terrain", "not with an active wind_error model "
                         "(it flies each run shifted north in its own wind band, off the "
                         "terrain): use wind_error None or 'uniform'")
    tasks = [(name, i) for name in policies for i in range(len(chunks))]
    total = n * len(policies)
    out: dict = {}
    done = 0
    t0 = time.perf_counter()

    def args(name, i):
        return (policies[name], wind, vehicle, atmosphere, release, params, chunks[i], sim_kw,
                wind_error, int(spec.seed))

    if executor is not None:
        shared = (dict(policies), args(tasks[0][0], 0))
        results = executor.map(_fly_task, [(name, chunks[i]) for name, i in tasks], shared)
        for (name, i), res in zip(tasks, results):
            out[name, i] = res
            done += chunks[i].size
            if progress:
                progress(done, total)
    elif workers == 1 or len(tasks) == 1:
        for name, i in tasks:
            p = copy.deepcopy(policies[name])
            out[name, i] = _fly(p, *args(name, i)[1:])
            done += chunks[i].size
            if progress:
                progress(done, total)
    else:
        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(min(workers, len(tasks)), mp_context=ctx,
                                 initializer=_worker_init) as pool:
            try:
                futures = {pool.submit(_fly, *args(name, i)): (name, i) for name, i in tasks}
                for fut in as_completed(futures):
                    key = futures[fut]
                    out[key] = fut.result()
                    done += chunks[key[1]].size
                    if progress:
                        progress(done, total)
            except BaseException:
                stop_pool(pool)
                raise
    seconds = {"flight": time.perf_counter() - t0}

    import xarray as xr  # here: not imported on the re-plan path (airdrop plan)

    impacts, metrics, warns = {}, {}, {}
    for name in policies:
        parts = [out[name, i] for i in range(len(chunks))]
        ds = xr.concat([p[0] for p in parts], dim="run")
        impacts[name] = ds.assign_coords(run=np.arange(n))
        warns[name] = [f"runs {chunks[i][0]}-{chunks[i][-1]}: {w}" for i, p in enumerate(parts)
                       for w in p[1]]
        xy = np.column_stack([ds.impact_x_m.values, ds.impact_y_m.values])
        # runs with no impact (diverged, time limit) have NaN impacts: left out and counted
        landed = np.all(np.isfinite(xy), axis=1)
        if not landed.any():
            raise InputError(f"montecarlo ({name})", f"{n} runs",
                             "no run reached the ground (statuses: "
                             f"{sorted(set(ds.status.values.tolist()))}); nothing to measure")
        m = impact_metrics(xy[landed], target_xy, exclusions=exclusions, regions=regions,
                           roads=roads, ci=ci and landed.sum() >= 2, seed=spec.seed)
        if not landed.all():
            m["runs_without_impact"] = int((~landed).sum())
            warns[name].append(f"{int((~landed).sum())} of {n} runs have no impact (status "
                               f"{sorted(set(ds.status.values[~landed].tolist()))}); the "
                               "metrics are over the other runs")
        m["mean_time_under_main_s"] = float(np.nanmean(ds.impact_time_s.values
                                                       - ds.transition_time_s.values))
        metrics[name] = m
    seconds["total"] = time.perf_counter() - t0
    return CampaignResult(impacts, metrics, release, params, warns, seconds)
