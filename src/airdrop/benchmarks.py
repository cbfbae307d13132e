"""Throughput benchmarks behind ``airdrop bench`` and ``benchmarks/run_benchmarks.py``.

Figures (higher is better):

``drops_per_s``
    Complete HALO drops per second: Appendix B vehicle, 4,000 m release, 10 Hz policy queries,
    main deployed at 625 m, wind profile (the bundled P-3 dropsonde), batched.
``main_descents_per_s``
    Main-canopy descents from 1,000 m per second with 4 m altitude steps in a 3D grid wind.
``main_descents_profile_per_s``
    The same in the wind profile.
``planner_2m_grid3d_s``, ``planner_2m_peak_mb``
    The whole planner (N = 2,000,000, 3D grid wind, z_t 240-1,000 m, 120 x 120 bins,
    4 m slices): wall time and peak resident memory of a fresh process (``--quick``: N = 200,000,
    keys ``planner_200k_grid3d_s`` and ``planner_200k_peak_mb``).
``planner_2m_descents_per_sample``
    Main-canopy descents the same run integrated per sample (BVP shots and Jacobians, the
    binning pass: :attr:`airdrop.planner.PlanResult.descents_per_sample`).
``planner_2m_dask2_s``, ``planner_2m_local_s``, ``planner_2m_dask2_overhead_pct``
    The same planner run on a 2-worker Dask ``LocalCluster`` (one thread per worker, loopback)
    and, in the same process just before, on the default single-machine path (numba threads on
    every core); the overhead is ``dask / local - 1`` in percent (``--quick``: N = 200,000, keys
    ``planner_200k_...``).  Both after a warm-up run (numba kernels loaded in every worker).
``onboard_update_msec``, ``montecarlo_500_s``
    One onboard update of :class:`airdrop.onboard.OnboardOptimizer` (predict, phi_d, select;
    median over a descent) on Fig. 5.5 slices, and a 500-run closed-loop campaign from 4,000 m
    with 10 Hz updates (fixed 625 m and optimized policies on the same draws; all cores) [s].
``onboard_update_estimation_msec``, ``onboard_update_estimation_max_msec``
    One update of the learning policy (:mod:`airdrop.onboard.learning`: wind estimation, the
    thesis fallback and a forward expected-value decision over 64 posterior draws, one drop;
    median and maximum wall time over the updates of a descent at which it decides, and the
    median CPU time of the thread) [ms].
``costmap_roads_250_s``, ``costmap_reweight_250_s``
    Road-network cost map (thesis Ch. 4) on a 250 x 250 grid from the bundled OpenStreetMap
    extract (``examples/costmap_roads.toml``): reading the .osm.pbf, distance matrix, road
    network image, geodesic distance, masks [s]; and the same map re-weighted (new alpha,
    delta) with the components cached, as the studio's preview does [s].
``studio_preview_s``, ``studio_preview_cold_s``
    One live-preview update of ``airdrop studio``: ``POST /api/preview`` of the bundled road
    scenario (``examples/costmap_roads.toml``, 250 x 250 cells, impact point) to a studio
    server started in a subprocess, timed over HTTP with alpha changed each time, warm (the
    map and the road layers cached: median of 5) and cold (the first request) [s].
``wrf_read_s``
    Reading the WRF Katrina sample (``wrfout``, from ``../shared/data``: it is not shipped;
    ``{"skipped": reason}`` where that folder is absent) and resampling it, with a time between
    two outputs (13:30 UTC, so two outputs are read and blended), onto the 2 km grid over
    60 km x 60 km x 0-5,500 m of ``examples/wrf_katrina.toml`` (31 x 31 x 56 nodes) [s]; the
    budget is 5 s.
``bvp_per_s``, ``bvp_scipy_baseline_per_s``
    BVPs solved per second by the batched solver (the planner run's BVP stage) and by a
    per-sample ``solve_ivp`` shooting solver on a few samples of the same problem.
``replan_200k_s``, ``replan_200k_cold_s``
    Re-plan latency (issue 18): a real dropsonde file in (HALO, ORCESTRA 2024-08-11, ASPEN
    netCDF from ``../shared/data``; ``{"skipped": reason}`` where absent), the onboard table
    out, N = 200,000 samples, z_t 240-1,000 m, 60 x 60 bins: what ``airdrop plan SCENARIO.toml
    --onboard table.npz`` does, timed in a warm process (the scenario parsed, the sonde read,
    the planner run, the table written; best of 3 after a warm-up) and as that command in a
    fresh process (best of 2, the numba kernels loaded from their on-disk cache) [s].  The
    breakdown of the warm run: ``replan_200k_read_s`` (scenario, sonde, distribution and
    uncertainty set-up), ``replan_200k_plan_s`` (the planner; ``_bvp_s`` and ``_slices_s`` of
    it) and ``replan_200k_write_s`` (the .npz); ``replan_import_s``: a fresh interpreter
    importing what the command imports.

``--peers`` (the optional extra ``peers``: RocketPy), in the same run:

``peer_rocketpy_s_per_drop``, ``peer_airdrop_s_per_drop``, ``peer_rocketpy_ratio``
    The same drop flown by RocketPy (:func:`rocketpy_drop`: Appendix B package, instant
    inflation, drogue from release, main at 625 m on a 10 Hz trigger, 4,000 m release in a
    constant 7 m/s wind from the west, RocketPy's standard atmosphere with constant gravity and
    no Earth rotation) and by airdrop in batches (the same drop N times, ``"instant"``
    inflation, the density of that atmosphere, 10 Hz policy queries); seconds per drop and
    their ratio (RocketPy / airdrop).  ``peer_airdrop_single_drop_s``: airdrop with a batch of
    one.  ``peer_rocketpy_impact_m``: distance between the two impact points [m].
``peer_scipy_bvp_s``, ``peer_airdrop_bvp_s``, ``peer_scipy_bvp_ratio``, ``peer_scipy_bvp_start_m``
    The planner's BVP (main descent from 1,000 m to a desired impact point, Appendix B
    uncertainty, the same wind) solved per sample with ``scipy.integrate.solve_ivp``
    (:func:`airdrop.planner.baseline.solve_scipy`) and by the batched solver: seconds per BVP,
    their ratio, and the largest distance between the two solvers' release points over the
    samples both solved [m].

Each figure is the best of a few repetitions after a warm-up call (numba compile excluded).
"""

from __future__ import annotations

import os
import platform
import time
from pathlib import Path

import numpy as np

from .descent import descend_main
from .errors import InputError
from .policy import FixedAltitude
from .scenario import resolve_path
from .simulate import Release, simulate
from .uncertainty import Uncertainty
from .wind import GridWind, WindProfile


class _Every10Hz:
    """A non-static fixed policy, so the simulator really queries it at every sensor update."""

    static = False

    def __init__(self, altitude_m):
        self.altitude_m = altitude_m

    def transition_altitude(self, time_s, state, index=None):
        return np.full(len(state), self.altitude_m)


def _best(fn, repeat):
    fn()  # warm-up (compile)
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def _grid_wind(rng):
    x = np.linspace(-6000.0, 6000.0, 37)
    y = np.linspace(-6000.0, 6000.0, 37)
    h = np.linspace(0.0, 1500.0, 31)
    X, Y, H = np.meshgrid(x, y, h, indexing="ij")
    north = 2.0 * np.sin(X / 3000.0) + 0.002 * H
    east = 7.0 + 1.5 * np.cos(Y / 2500.0) - 0.001 * H
    up = 0.2 * np.sin((X + Y) / 2000.0)
    return GridWind(x, y, h, north, east, up)


def run(quick: bool = False, planner: bool = True, peers: bool = False) -> dict:
    """Run the benchmarks and return a dict of named figures and context (``planner=False``
    skips the planner figures, which take minutes at full size; ``peers=True`` adds the
    RocketPy and solve_ivp comparisons, which need the extra ``peers``)."""
    if peers:
        check_peers()
    rng = np.random.default_rng(0)
    repeat = 2 if quick else 3
    profile = WindProfile.read_csv(resolve_path("bundled:p3_dropsonde_20200117.csv", None))
    unc = Uncertainty()

    n_drops = 2_000 if quick else 20_000
    params = unc.sample(n_drops, 1)
    release = Release(rng.uniform(-250, 250, n_drops), rng.uniform(-250, 250, n_drops), 4000.0)
    policy = _Every10Hz(625.0)
    t_drops = _best(lambda: simulate(release, policy, profile, parameters=params), repeat)

    n_desc = 20_000 if quick else 200_000
    p2 = unc.sample(n_desc, 2)
    x0 = rng.uniform(-1000, 1000, n_desc)
    y0 = rng.uniform(-1000, 1000, n_desc)
    grid = _grid_wind(rng)
    t_grid = _best(lambda: descend_main(x0, y0, 1000.0, grid, parameters=p2, step_m=4.0), repeat)
    t_prof = _best(lambda: descend_main(x0, y0, 1000.0, profile, parameters=p2, step_m=4.0),
                   repeat)
    import numba

    planner = {**_planner_figures(quick), **_dask_figures(quick)} if planner else {}
    replan = _replan_figures(200_000, repeat)
    onboard = _onboard_figures(quick)
    studio = _studio_figures()
    costmap = _costmap_figures(repeat)
    others = _peer_figures(quick, repeat) if peers else {}
    rocketpy_version = others.pop("peer_rocketpy_version", None)
    return {**planner, **replan, **onboard, **studio, **costmap, **others,
        "drops_per_s": n_drops / t_drops,
        "main_descents_per_s": n_desc / t_grid,
        "main_descents_profile_per_s": n_desc / t_prof,
        "wrf_read_s": _wrf_read_s(repeat),
        "context": {
            "quick": quick, "drops": n_drops, "descents": n_desc,
            "numba_threads": numba.get_num_threads(), "cpu_count": os.cpu_count(),
            "machine": platform.machine(), "processor": platform.processor(),
            "python": platform.python_version(), "numba": numba.__version__,
            **({"rocketpy": rocketpy_version} if peers else {}),
        },
    }


_PLANNER_SCRIPT = r"""
import json, resource, sys, time
import numpy as np
from airdrop.benchmarks import _grid_wind
from airdrop.distributions import Gaussian, ImpactDistribution
from airdrop.planner import PlannerSettings, plan
n = int(sys.argv[1])
wind = _grid_wind(None)
dist = ImpactDistribution([Gaussian((0.0, 0.0), ((1e5, 0.0), (0.0, 1e5)))])
small = PlannerSettings(samples=2000, bins=(120, 120))
plan(dist, wind, settings=small)  # compile
t = time.perf_counter()
r = plan(dist, wind, settings=PlannerSettings(samples=n, bins=(120, 120)))
wall = time.perf_counter() - t
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
print(json.dumps({"wall_s": wall, "peak_mb": peak, "bvp_s": r.seconds["bvp"],
                  "descents_per_sample": r.descents_per_sample,
                  "not_converged": int((~r.bvp.converged).sum()),
                  "mean_iterations": float(r.bvp.iterations.mean())}))
"""


_DASK_SCRIPT = r"""
import json, sys, time
from airdrop.benchmarks import _grid_wind
from airdrop.cluster import DaskExecutor
from airdrop.distributions import Gaussian, ImpactDistribution
from airdrop.planner import PlannerSettings, plan
n = int(sys.argv[1])
wind = _grid_wind(None)
dist = ImpactDistribution([Gaussian((0.0, 0.0), ((1e5, 0.0), (0.0, 1e5)))])
full = PlannerSettings(samples=n, bins=(120, 120))
small = PlannerSettings(samples=4000, bins=(120, 120), chunk_samples=1000)
with DaskExecutor.local(2) as ex:
    plan(dist, wind, settings=small)                 # compile / load the kernels here
    plan(dist, wind, settings=small, executor=ex)    # ... and in every worker
    t = time.perf_counter()
    a = plan(dist, wind, settings=full)
    local = time.perf_counter() - t
    t = time.perf_counter()
    b = plan(dist, wind, settings=full, executor=ex)
    dask = time.perf_counter() - t
same = bool((a.slices.density == b.slices.density).all())
print(json.dumps({"local_s": local, "dask_s": dask, "identical": same}))
"""


def _dask_figures(quick: bool, n: int | None = None) -> dict:
    """The planner on a 2-worker Dask LocalCluster against the local path (module docstring)."""
    import json
    import subprocess
    import sys

    n = n or (200_000 if quick else 2_000_000)
    out = subprocess.run([sys.executable, "-c", _DASK_SCRIPT, str(n)], capture_output=True,
                         text=True, check=True)
    fig = json.loads(out.stdout.strip().splitlines()[-1])
    tag = {200_000: "200k", 500_000: "500k", 2_000_000: "2m"}.get(n, str(n))
    return {f"planner_{tag}_dask2_s": fig["dask_s"], f"planner_{tag}_local_s": fig["local_s"],
            f"planner_{tag}_dask2_overhead_pct": 100.0 * (fig["dask_s"] / fig["local_s"] - 1.0),
            f"planner_{tag}_dask2_identical": fig["identical"]}


def _planner_figures(quick: bool) -> dict:
    import json
    import subprocess
    import sys

    from .distributions import Gaussian, ImpactDistribution
    from .planner import discretize
    from .planner.baseline import solve_scipy
    from .uncertainty import Uncertainty

    n = 200_000 if quick else 2_000_000
    out = subprocess.run([sys.executable, "-c", _PLANNER_SCRIPT, str(n)], capture_output=True,
                         text=True, check=True)
    fig = json.loads(out.stdout.strip().splitlines()[-1])
    tag = "200k" if quick else "2m"
    wind = _grid_wind(None)
    dist = ImpactDistribution([Gaussian((0.0, 0.0), ((1e5, 0.0), (0.0, 1e5)))])
    s = discretize(dist, Uncertainty(), 3 if quick else 10, method="random", seed=4)
    t = time.perf_counter()
    solve_scipy(s.impact_xy, s.parameters, wind, 1000.0)
    base = len(s) / (time.perf_counter() - t)
    return {f"planner_{tag}_grid3d_s": fig["wall_s"], f"planner_{tag}_peak_mb": fig["peak_mb"],
            f"planner_{tag}_descents_per_sample": fig["descents_per_sample"],
            "bvp_per_s": n / fig["bvp_s"], "bvp_scipy_baseline_per_s": base,
            "bvp_speedup": n / fig["bvp_s"] / base,
            "planner_not_converged": fig["not_converged"],
            "planner_mean_bvp_shots": fig["mean_iterations"]}


def _onboard_figures(quick: bool) -> dict:
    from .distributions import Gaussian, ImpactDistribution
    from .montecarlo import CampaignSpec, run_campaign
    from .montecarlo.campaign import default_workers
    from .onboard import OnboardConfig, OnboardOptimizer, OnboardPolicy, SliceTable, WindColumn
    from .planner import PlannerSettings, plan
    from .wind import ConstantWind

    wind = ConstantWind([0.0, 7.0, 0.0])
    dist = ImpactDistribution([Gaussian((0.0, 1300.0), ((1e5, 0.0), (0.0, 1e5)))])
    slices = plan(dist, wind, settings=PlannerSettings(samples=200_000, smooth_bins=2.0))
    config = OnboardConfig(SliceTable.from_slices(slices.slices),
                           WindColumn.from_wind_field(wind))
    nominal = simulate(Release(0.0, 284.0, 4000.0), FixedAltitude(625.0), wind,
                       record_history=True).history.isel(run=0)
    ok = np.isfinite(nominal.time_s.values) & (nominal.phase.values == 0)
    rows = np.flatnonzero(ok)[:: 10]
    opt = OnboardOptimizer(config)
    times = []
    for r in rows:
        state = [float(nominal[v].values[r]) for v in ("x_m", "y_m", "altitude_m", "vx_ms",
                                                        "vy_ms", "vh_ms")]
        t = time.perf_counter()
        opt.update(float(nominal.time_s.values[r]), state[:3], state[3:])
        times.append(time.perf_counter() - t)
    from .montecarlo.learning import time_learning_update

    learning = time_learning_update(config, dist, nominal)
    runs = 100 if quick else 500
    spec = CampaignSpec(runs=runs, seed=1, release_xy_m=(0.0, 284.0),
                        release_half_width_m=(0.0, 170.0),
                        perturb=("main_drag_coefficient", "wind_magnitude_scale"))
    policies = {"fixed": FixedAltitude(625.0), "optimized": OnboardPolicy(config)}
    t = time.perf_counter()
    r = run_campaign(policies, wind, spec, target_xy=(0.0, 1300.0), ci=False, workers=None)
    wall = time.perf_counter() - t
    return {"onboard_update_msec": 1e3 * float(np.median(times)),
            "onboard_update_estimation_msec": learning["median_ms"],
            "onboard_update_estimation_max_msec": learning["max_ms"],
            "onboard_update_estimation_cpu_msec": learning["cpu_median_ms"],
            f"montecarlo_{runs}_s": wall,
            "montecarlo_cep50_fixed_m": r.metrics["fixed"]["cep50_m"],
            "montecarlo_cep50_optimized_m": r.metrics["optimized"]["cep50_m"],
            "montecarlo_mean_along_wind_error_m": r.metrics["optimized"]["mean_error_east_m"],
            "montecarlo_workers": default_workers()}


def _costmap_figures(repeat: int) -> dict:
    """Road-network cost map of the bundled extract (``examples/costmap_roads.toml``, 250 x
    250): from the parsed spec to the final array, reading the OSM file and recomputing every
    component (caches cleared each time); and the re-weighting that the studio's preview does
    once the components are cached."""
    from importlib import resources

    from .costmap import clear_cache, compute_costmap, load_costmap_spec
    from .costmap import mapdata

    path = resources.files("airdrop") / "examples" / "costmap_roads.toml"
    spec = load_costmap_spec(path)

    def cold():
        clear_cache()
        mapdata._CACHE.clear()
        compute_costmap(spec)

    t_cold = _best(cold, repeat)
    compute_costmap(spec)
    roads = spec.roads.model_copy(update={"alpha": 0.5, "delta": 2.0})
    t_warm = _best(lambda: compute_costmap(spec.model_copy(update={"roads": roads})), repeat)
    return {"costmap_roads_250_s": t_cold, "costmap_reweight_250_s": t_warm}


def _studio_figures() -> dict:
    """Time the studio's preview through its HTTP API (a server in a subprocess: the studio
    sits above this module, so it is measured as the page sees it)."""
    import json
    import re
    import socket
    import subprocess
    import sys
    import tempfile
    import tomllib
    import urllib.request
    from importlib import resources

    spec = tomllib.loads((resources.files("airdrop") / "examples" / "costmap_roads.toml")
                         .read_text(encoding="utf-8"))["costmap"]
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    base = f"http://127.0.0.1:{port}"

    headers = {"Content-Type": "application/json", "Origin": base}

    def post(body):
        req = urllib.request.Request(base + "/api/preview", data=json.dumps(body).encode(),
                                     headers=headers)
        t = time.perf_counter()
        with urllib.request.urlopen(req, timeout=120) as r:
            out = json.loads(r.read())
        assert out["shape"] == [250, 250], out.get("detail")
        return time.perf_counter() - t

    with tempfile.TemporaryDirectory() as work:
        proc = subprocess.Popen([sys.executable, "-m", "airdrop.cli", "studio", "--port",
                                 str(port), "--workdir", work], stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        try:
            t0 = time.time()
            while True:
                try:
                    page = urllib.request.urlopen(base + "/", timeout=5).read().decode()
                    break
                except OSError:
                    if proc.poll() is not None or time.time() - t0 > 120:
                        raise RuntimeError("the studio server did not start") from None
                    time.sleep(0.2)
            # the page's per-launch token, as the page itself finds it (studio.security)
            headers["X-Airdrop-Token"] = re.search(
                r'<meta name="airdrop-token" content="([^"]+)"', page).group(1)
            cold = post(spec)
            warm = [post({**spec, "roads": {**spec["roads"], "alpha": a}})
                    for a in (0.8, 1.2, 0.9, 1.1, 1.0)]
        finally:
            proc.terminate()
            proc.wait(30)
    return {"studio_preview_s": float(np.median(warm)), "studio_preview_cold_s": cold}


#: The project's shared real data beside the clone (``../shared/data``; not in the package).
SHARED_DATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data"


def _wrf_read_s(repeat: int):
    """Seconds to read the Katrina sample, or ``{"skipped": reason}`` where it is absent."""
    from .weather import read_wrfout

    path = SHARED_DATA / "wind3d" / "mercator_sample_wrfout.nc"
    if not path.is_file():
        return {"skipped": f"the WRF Katrina sample is read from ../shared/data, absent here "
                           f"({path.resolve()})"}
    return _best(lambda: read_wrfout(path, time="2005-08-28T13:30", origin=(22.8, -90.5),
                                     box_m=(-30000.0, 30000.0, -30000.0, 30000.0),
                                     resolution_m=2000.0), repeat)


#: The dropsonde of the re-plan figures, under ``../shared/data`` (not shipped): HALO, ORCESTRA
#: campaign, 2024-08-11 17:33 UTC, ASPEN-processed netCDF (pydropsonde 0.4.1 example data).
REPLAN_SONDE = ("sounding", "halo_20240811", "D20240811_173334QC.nc")


def _replan_scenario(folder: Path, sonde: Path, n: int) -> Path:
    """A scenario file that plans ``n`` samples in the wind of ``sonde`` (module docstring)."""
    import tomli_w

    from .io import write_text

    doc = {"name": "replan-benchmark",
           "description": "re-plan from a fresh dropsonde: the onboard table for z_t 240-1,000 m",
           "wind": {"kind": "file", "file": str(sonde), "format": "dropsonde"},
           "release": {"altitude_m": 4000.0},
           "planner": {"samples": n, "z_min_m": 240.0, "z_max_m": 1000.0,
                       "distribution": {"components": [{
                           "kind": "gaussian", "mean_m": [0.0, 0.0],
                           "covariance_m2": [[1e5, 0.0], [0.0, 1e5]]}]}}}
    path = folder / "replan.toml"
    write_text(path, tomli_w.dumps(doc))
    return path


def _fresh_process_s(argv, repeat: int) -> float:
    """Best wall time [s] of ``python argv...`` in a fresh interpreter (it must succeed)."""
    import subprocess
    import sys

    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        subprocess.run([sys.executable, *argv], capture_output=True, text=True, check=True)
        best = min(best, time.perf_counter() - t)
    return best


def _replan_figures(n: int = 200_000, repeat: int = 3) -> dict:
    """Re-plan latency from a dropsonde file to the onboard table (module docstring)."""
    import tempfile

    from .onboard import SliceTable
    from .scenario import load_scenario
    from .study import plan_scenario

    tag = f"{n // 1000}k" if n % 1000 == 0 else str(n)
    sonde = SHARED_DATA.joinpath(*REPLAN_SONDE)
    if not sonde.is_file():
        return {f"replan_{tag}_s": {"skipped": f"the HALO dropsonde is read from ../shared/data, "
                                               f"absent here ({sonde.resolve()})"}}
    with tempfile.TemporaryDirectory() as work:
        scenario = _replan_scenario(Path(work), sonde, n)
        table = Path(work) / "table.npz"

        def replan():
            # what `airdrop plan SCENARIO --onboard TABLE` does once its options are checked
            t0 = time.perf_counter()
            sc = load_scenario(scenario)
            result = plan_scenario(sc, scenario.parent)
            t1 = time.perf_counter()
            SliceTable.from_slices(result.slices).to_npz(table)
            t2 = time.perf_counter()
            return t2 - t0, t2 - t1, result.seconds

        replan()  # warm-up: numba kernels compiled or loaded, first-call set-up done
        best = min((replan() for _ in range(repeat)), key=lambda r: r[0])
        total, write, sec = best
        cold = _fresh_process_s(["-c", "from airdrop._entry import main; main()", "plan",
                                 str(scenario), "--onboard", str(table)], max(1, repeat - 1))
    imports = _fresh_process_s(["-c", "import airdrop.cli, airdrop.scenario, airdrop.planner, "
                                      "airdrop.weather, airdrop.onboard"], repeat)
    return {f"replan_{tag}_s": total, f"replan_{tag}_cold_s": cold,
            f"replan_{tag}_read_s": total - sec["total"] - write,
            f"replan_{tag}_plan_s": sec["total"], f"replan_{tag}_bvp_s": sec["bvp"],
            f"replan_{tag}_slices_s": sec["slices"], f"replan_{tag}_write_s": write,
            "replan_import_s": imports}


#: What the optional extra ``peers`` installs (pyproject.toml).
PEER_PACKAGES = ("rocketpy",)

#: The peer drop: release altitude, transition altitude [m] and the constant wind
#: (north, east) [m s-1].
PEER_RELEASE_M, PEER_TRANSITION_M, PEER_WIND_MS = 4000.0, 625.0, (0.0, 7.0)


def check_peers() -> None:
    """Raise :class:`~airdrop.errors.InputError` (one line) unless the extra ``peers`` is
    installed."""
    import importlib.util

    missing = [p for p in PEER_PACKAGES if importlib.util.find_spec(p) is None]
    if missing:
        raise InputError("--peers", None, "", message=f"--peers needs the optional package "
                         f"{', '.join(missing)} (pip install 'airdrop[peers]')")


def rocketpy_drop(vehicle=None, release_m: float = PEER_RELEASE_M,
                  transition_m: float = PEER_TRANSITION_M, wind_ms=PEER_WIND_MS):
    """A function that flies one drop in RocketPy, and the airdrop atmosphere it flies in.

    The RocketPy model is built to be airdrop's ``"instant"`` inflation model: a point mass
    (3-DOF under its canopies) under the drogue from release, the drogue replaced by the main
    at the first 10 Hz trigger sample at or below ``transition_m`` above the ground, each canopy
    with airdrop's ``C_d S`` and its apparent mass ``k_a rho 4/3 pi R^3`` (Eq. 4: RocketPy's
    hemispheroid ``k rho 2/3 pi R^2 H`` with ``H = 2 R``, ``k = k_a``); the package released at
    rest relative to the air.  Both fly RocketPy's standard atmosphere (airdrop through a 1 m
    :class:`~airdrop.atmosphere.TabulatedAtmosphere` of it), constant gravity ``G0`` and no
    Earth rotation (RocketPy's Coriolis term off).  RocketPy's frame is x east, y north.

    Returns
    -------
    fly : callable
        ``fly() -> (north_m, east_m, time_s, deploy_time_s)`` of the impact.
    atmosphere : TabulatedAtmosphere
    """
    import logging

    from rocketpy import Environment, Flight, Rocket
    from rocketpy.motors import EmptyMotor

    from .atmosphere import TabulatedAtmosphere
    from .core.dynamics import G0
    from .vehicle import InflationModel, Vehicle

    vehicle = vehicle or Vehicle(inflation=InflationModel(model="instant"))
    # RocketPy logs a warning when the drogue's phase starts with the flight (release)
    logging.getLogger("rocketpy").setLevel(logging.ERROR)
    env = Environment(gravity=G0, latitude=0.0, longitude=0.0, elevation=0.0)
    env.set_atmospheric_model(type="custom_atmosphere", wind_u=wind_ms[1], wind_v=wind_ms[0])
    env.earth_rotation_vector = [0.0, 0.0, 0.0]
    h = np.arange(0.0, release_m + 201.0, 1.0)
    atmosphere = TabulatedAtmosphere(h, np.array([float(env.density(z)) for z in h]))
    state0 = [0.0, 0.0, 0.0, release_m, wind_ms[1], wind_ms[0], 0.0,
              1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]

    def fly():
        rocket = Rocket(radius=0.5, mass=vehicle.mass_kg, inertia=(100.0, 100.0, 100.0),
                        power_off_drag=0.0, power_on_drag=0.0, center_of_mass_without_motor=0.0)
        rocket.add_motor(EmptyMotor(), position=0.0)
        for name, canopy, trigger in (("drogue", vehicle.drogue, lambda p, hh, y: True),
                                      ("main", vehicle.main, float(transition_m))):
            chute = rocket.add_parachute(name, cd_s=canopy.drag_coefficient * canopy.area_m2,
                                         trigger=trigger, sampling_rate=10.0, lag=0.0,
                                         radius=canopy.radius_m, height=2.0 * canopy.radius_m)
            chute.added_mass_coefficient = canopy.apparent_mass_coefficient
        f = Flight(rocket, env, rail_length=1.0, inclination=90.0, heading=0.0,
                   initial_solution=state0, max_time=3600.0)
        return float(f.y_impact), float(f.x_impact), float(f.t_final), \
            float(f.parachute_events[-1][0])

    return fly, atmosphere


def _peer_figures(quick: bool, repeat: int) -> dict:
    """RocketPy and solve_ivp beside airdrop on the same problems (module docstring)."""
    from importlib.metadata import version

    from .distributions import Gaussian, ImpactDistribution
    from .planner import discretize, solve_fast
    from .planner.baseline import solve_scipy
    from .vehicle import InflationModel, Vehicle
    from .wind import ConstantWind

    vehicle = Vehicle(inflation=InflationModel(model="instant"))
    fly, atmosphere = rocketpy_drop(vehicle)
    wind = ConstantWind([PEER_WIND_MS[0], PEER_WIND_MS[1], 0.0])
    t_rocketpy = _best(fly, repeat)
    north, east, _, _ = fly()
    policy = _Every10Hz(PEER_TRANSITION_M)

    def drops(n):
        return simulate(Release(np.zeros(n), np.zeros(n), PEER_RELEASE_M), policy, wind,
                        vehicle, atmosphere=atmosphere)

    n = 2_000 if quick else 20_000
    t_batch = _best(lambda: drops(n), repeat) / n
    t_single = _best(lambda: drops(1), repeat)
    imp = drops(1).impacts
    miss = float(np.hypot(imp.impact_x_m.values[0] - north, imp.impact_y_m.values[0] - east))

    dist = ImpactDistribution([Gaussian((0.0, 0.0), ((1e5, 0.0), (0.0, 1e5)))])
    n_fast, k = (2_000, 2) if quick else (20_000, 5)
    s = discretize(dist, Uncertainty(), n_fast, method="random", seed=4)
    fast = solve_fast(s.impact_xy, s.parameters, wind, 1000.0)  # warm-up
    t_fast = _best(lambda: solve_fast(s.impact_xy, s.parameters, wind, 1000.0), repeat) / n_fast
    t = time.perf_counter()
    start, conv, _ = solve_scipy(s.impact_xy[:k], s.parameters.take(np.arange(k)), wind, 1000.0)
    t_scipy = (time.perf_counter() - t) / k
    both = conv & fast.converged[:k]
    gap = float(np.max(np.hypot(*(start[both] - fast.start_xy[:k][both]).T))) if both.any() \
        else float("nan")
    return {"peer_rocketpy_s_per_drop": t_rocketpy, "peer_airdrop_s_per_drop": t_batch,
            "peer_airdrop_single_drop_s": t_single, "peer_rocketpy_ratio": t_rocketpy / t_batch,
            "peer_rocketpy_impact_m": miss, "peer_scipy_bvp_s": t_scipy,
            "peer_airdrop_bvp_s": t_fast, "peer_scipy_bvp_ratio": t_scipy / t_fast,
            "peer_scipy_bvp_start_m": gap, "peer_scipy_bvp_samples": int(both.sum()),
            "peer_rocketpy_version": version("rocketpy")}
