"""Closed-loop Monte Carlo campaigns: policies compared on identical random draws.

Every random draw of a campaign derives from one seed: ``SeedSequence(seed).spawn(2)`` gives the
release points (uniform over a box about the release centre, thesis: 500 m x 500 m) and the
uncertain parameters (Appendix B laws; parameters left out of ``perturb`` stay nominal).  Every
policy flies the same releases with the same parameters.

The runs are cut into fixed chunks (:data:`CHUNK_RUNS`), each flown by a fresh copy of the policy
in one batched :func:`airdrop.simulate.fly` call, on any executor of :mod:`airdrop.executors`:
serially, in worker processes of this machine (``spawn``, one numba thread each) or as tasks of
a Dask cluster (:class:`airdrop.cluster.DaskExecutor`).  The chunks do not depend on the number
of workers and the simulator gives the same numbers however many threads run it, so serial,
multi-core and distributed campaigns agree exactly.
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError, positive
from ..executors import default_workers, ignore_interrupts, local_executor, stop_pool  # noqa: F401
from ..model import DropModel
from ..simulate import Release, fly
from ..uncertainty import Parameters, Uncertainty, normal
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


@dataclass(frozen=True)
class _Flight:
    """What every task of a campaign needs (shipped once to each worker): the policies by name,
    the wind, the drop model, the campaign's draws, the truth-wind model, the seed and the
    terrain the runs land on (``None``: flat at the datum)."""

    policies: dict
    wind: object
    model: DropModel
    release: Release
    parameters: Parameters
    wind_error: object = None
    seed: int = 0
    terrain: object = None
    min_deploy_height_m: float | None = None


def _fly(job: _Flight, policy, rows):
    """Fly runs ``rows`` (consecutive) of the campaign with ``policy`` (a fresh copy).  With an
    active ``wind_error`` model each drop flies its own truth wind (:mod:`.wind_error`: banded
    grid, policies see the true coordinates)."""
    if hasattr(policy, "reset"):
        policy.reset()
    sub = Release(job.release.x_m[rows], job.release.y_m[rows], job.release.altitude_m)
    p = job.parameters.take(rows)
    pol = _RunNumbers(policy, rows[0])
    wind_error = job.wind_error
    if wind_error is None or not wind_error.active:
        r = fly(sub, pol, job.wind, job.model, p, terrain=job.terrain,
                min_deploy_height_m=job.min_deploy_height_m)
        return r.impacts, list(r.warnings) + list(getattr(policy, "warnings", []))
    from .wind_error import BandedPolicy, band_offsets, banded_wind

    n = len(rows)
    top = float(np.max(sub.altitude_m))
    scale = p.wind_magnitude_scale if wind_error.on_top_of_uniform else np.ones(n)
    offset = p.wind_direction_offset_rad if wind_error.on_top_of_uniform else np.zeros(n)
    truth = banded_wind(job.wind, wind_error, scale, offset,
                        wind_error.profiles(rows, top, job.seed), top)
    shift = band_offsets(n)
    banded = Release(sub.x_m + shift, sub.y_m, sub.altitude_m)
    flat = Parameters(p.main_drag_coefficient, np.ones(n), np.zeros(n))
    r = fly(banded, BandedPolicy(pol, shift, wind_error, job.seed, rows[0],
                                 job.model.update_interval_s),
            truth, job.model, flat, min_deploy_height_m=job.min_deploy_height_m)
    ds = r.impacts
    ds["impact_x_m"] = ds.impact_x_m - shift
    ds["release_x_m"] = ds.release_x_m - shift
    ds["wind_magnitude_scale"] = ("run", p.wind_magnitude_scale)
    ds["wind_direction_offset_rad"] = ("run", p.wind_direction_offset_rad)
    return ds, list(r.warnings) + list(getattr(policy, "warnings", []))


def _fly_task(job: _Flight, item):
    """One executor task, item ``(name, rows)``: ``_fly`` with a fresh copy of policy ``name``
    (a worker keeps ``job`` for all its tasks: the copy keeps them independent, and a task run
    again gives the same numbers)."""
    name, rows = item
    return _fly(job, copy.deepcopy(job.policies[name]), rows)


def run_campaign(policies: dict, wind, spec: CampaignSpec | None = None, *, target_xy,
                 model: DropModel | None = None, uncertainty: Uncertainty | None = None,
                 exclusions=(), regions=None, roads=None, ci: bool = True,
                 workers: int | None = 1, chunk_runs: int = CHUNK_RUNS, progress=None,
                 wind_error=None, executor=None, terrain=None,
                 min_deploy_height_m: float | None = None) -> CampaignResult:
    """Fly every policy of ``policies`` (name -> TransitionPolicy) on the same draws.

    Parameters
    ----------
    policies : dict
        Name -> policy.  Each chunk of runs is flown by a fresh copy of the policy (``reset()``
        first if it has one), so a policy's memory never leaks between chunks or campaigns.
    wind : WindField
        Nominal wind, as for :func:`airdrop.simulate`.
    spec : CampaignSpec
    target_xy : (float, float)
        Centre of the target-centred CEPs [m].
    model : DropModel, optional
        Vehicle, atmosphere, time step and sensor rate (:class:`airdrop.model.DropModel`
        defaults: Appendix B, 0.1 s, 10 Hz).
    uncertainty : Uncertainty, optional
        The laws the campaign draws from (Appendix B by default).
    exclusions, regions, roads
        See :func:`airdrop.montecarlo.impact_metrics`.
    ci : bool
        Bootstrap confidence intervals of the CEPs.
    workers : int or None
        Worker processes of this machine (:class:`airdrop.executors.ProcessExecutor`);
        ``None`` uses every core, 1 flies in this process.
    chunk_runs : int
        Runs per task.  The numbers depend on neither ``workers`` nor ``executor``: the draws
        are made here once, and the runs are cut into the same chunks whatever runs them.
    progress : callable, optional
        Called as ``progress(done, total)`` (runs flown over all policies) after each chunk.
    wind_error : WindErrorModel, optional
        Truth-wind model (:mod:`airdrop.montecarlo.wind_error`): ``None`` or ``"uniform"`` is the
        thesis's scale/offset; ``"correlated"`` adds a per-run Gaussian-process error profile
        drawn from ``seed`` and the run number, and the model's sensor noise is added to what
        the policies measure.
    executor : object, optional
        Where the chunks run instead of ``workers``: any executor of :mod:`airdrop.executors`
        (e.g. :class:`airdrop.cluster.DaskExecutor`).
    terrain : TerrainTable or Terrain, optional
        Passed to :func:`airdrop.simulate.fly`: every run lands on it (``None``: flat at the
        datum).  Distances (CEPs, hits, roads) are horizontal, between impact points on the
        surface.  Not with an active ``wind_error``, which flies each run shifted north in its
        own band.
    min_deploy_height_m : float, optional
        Deployment floor [m above the ground under the package], passed to
        :func:`airdrop.simulate.fly`; ``None``: none.
    """
    spec = spec or CampaignSpec()
    model = model or DropModel()
    uncertainty = uncertainty or Uncertainty.appendix_b(model.vehicle.main.drag_coefficient)
    if int(chunk_runs) < 1:
        raise InputError("montecarlo.chunk_runs", chunk_runs, "must be >= 1")
    release, params = spec.draw(uncertainty)
    _check_terrain_use(terrain, wind_error)
    chunks = _chunks(int(spec.runs), int(chunk_runs))
    items = [(name, rows) for name in policies for rows in chunks]
    local = local_executor(workers, len(items))
    job = _Flight(dict(policies), wind, model, release, params, wind_error, int(spec.seed),
                  terrain, min_deploy_height_m)
    t0 = time.perf_counter()
    out, done, total = {}, 0, int(spec.runs) * len(policies)
    for (name, rows), result in zip(items, (executor or local).map(_fly_task, items, job)):
        out.setdefault(name, []).append(result)
        done += rows.size
        if progress:
            progress(done, total)
    seconds = {"flight": time.perf_counter() - t0}
    impacts, metrics, warns = {}, {}, {}
    for name in policies:
        impacts[name], warns[name] = _joined(out[name], chunks)
        metrics[name] = _policy_metrics(name, impacts[name], warns[name], target_xy,
                                        exclusions, regions, roads, ci, spec.seed)
    seconds["total"] = time.perf_counter() - t0
    return CampaignResult(impacts, metrics, release, params, warns, seconds)


def _check_terrain_use(terrain, wind_error) -> None:
    """:class:`InputError` for a terrain with an active wind-error model, which flies each run
    shifted north in its own wind band, off the terrain."""
    if terrain is not None and wind_error is not None and wind_error.active:
        raise InputError("montecarlo.terrain", "a terrain", "not with an active wind_error model "
                         "(it flies each run shifted north in its own wind band, off the "
                         "terrain): use wind_error None or 'uniform'")


def _joined(parts: list, chunks: list) -> tuple:
    """One policy's chunk results ``(impacts, warnings)`` joined in run order."""
    import xarray as xr  # here: not imported on the re-plan path (airdrop plan)

    ds = xr.concat([p[0] for p in parts], dim="run")
    warns = [f"runs {chunks[i][0]}-{chunks[i][-1]}: {w}" for i, p in enumerate(parts)
             for w in p[1]]
    return ds.assign_coords(run=np.arange(ds.sizes["run"])), warns


def _policy_metrics(name, ds, warns, target_xy, exclusions, regions, roads, ci, seed) -> dict:
    """The metrics of one policy's impacts; runs with no impact (diverged, time limit) have NaN
    impacts: they are left out, counted, and said in ``warns``."""
    n = ds.sizes["run"]
    xy = np.column_stack([ds.impact_x_m.values, ds.impact_y_m.values])
    landed = np.all(np.isfinite(xy), axis=1)
    if not landed.any():
        raise InputError(f"montecarlo ({name})", f"{n} runs",
                         "no run reached the ground (statuses: "
                         f"{sorted(set(ds.status.values.tolist()))}); nothing to measure")
    m = impact_metrics(xy[landed], target_xy, exclusions=exclusions, regions=regions,
                       roads=roads, ci=ci and landed.sum() >= 2, seed=seed)
    if not landed.all():
        m["runs_without_impact"] = int((~landed).sum())
        warns.append(f"{int((~landed).sum())} of {n} runs have no impact (status "
                     f"{sorted(set(ds.status.values[~landed].tolist()))}); the "
                     "metrics are over the other runs")
    m["mean_time_under_main_s"] = float(np.nanmean(ds.impact_time_s.values
                                                   - ds.transition_time_s.values))
    return m
