"""The ``airdrop`` command line: a thin shell over the library.

Bad input (a bad option, file or scenario value, an unknown command, an output path that
cannot be written) prints one ``error: ...`` line to stderr and exits with status 2, without a
traceback; every command checks its output paths before it starts working.  Ctrl-C prints
``interrupted`` and exits with status 130.  Outputs are written whole or not at all
(:mod:`airdrop.io`): an interrupted or failed command leaves the earlier outputs as they were
and no temporary file, and a study folder that already holds files is refused unless
``--overwrite`` is given, then replaced as a whole.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Optional

import typer
from rich.console import Console
from rich.table import Table

from .errors import InputError

# rich_markup_mode=None: help texts are plain text, so "[planner]" or "[m]" are shown as
# written rather than taken for rich markup and swallowed
app = typer.Typer(add_completion=False, no_args_is_help=True, rich_markup_mode=None,
                  help="Plan unguided HALO cargo airdrops under uncertainty.")
console = Console()
err_console = Console(stderr=True)
SCHEDULER_HELP = ("run the chunks as tasks on the Dask cluster of this scheduler (tcp://HOST:8786; "
                  "see docs/cluster.md)")
WORKERS_HELP = "run the chunks on a local Dask cluster of N worker processes"
OVERWRITE_HELP = ("replace the folder as a whole if it already holds files (default: refuse); "
                  "it is only replaced once the new run has succeeded")


@app.command()
def simulate(
    scenario: Path = typer.Argument(..., help="scenario TOML file (see `airdrop schema`)"),
    history: Optional[Path] = typer.Option(None, help="write the state history (.nc or .csv)"),
    impacts: Optional[Path] = typer.Option(None, help="write the impact table (.csv or .nc)"),
    plot: Optional[Path] = typer.Option(None, help="write a trajectory plot (.png) of drop 0"),
    runs: Optional[int] = typer.Option(None, min=1, help="override simulation.runs"),
    seed: Optional[int] = typer.Option(None, min=0, help="override simulation.seed"),
):
    """Simulate the drop(s) of a scenario and print impact points and times."""
    from . import io
    from .scenario import load_scenario
    from .study import simulate_scenario

    for name, path, allowed in (("--history", history, (".nc", ".csv")),
                                ("--impacts", impacts, (".nc", ".csv")),
                                ("--plot", plot, (".png",))):
        if path is not None:
            io.check_output_file(name, path, allowed)
    _distinct(("--history", history), ("--impacts", impacts), ("--plot", plot))
    sc = load_scenario(scenario)
    update = {k: v for k, v in (("runs", runs), ("seed", seed)) if v is not None}
    if update:
        sc = sc.model_copy(update={"simulation": sc.simulation.model_copy(update=update)})
    want_history = history is not None or plot is not None
    if want_history and sc.simulation.runs > 1000:
        raise InputError("--history/--plot", f"{sc.simulation.runs} runs",
                         "histories are kept for at most 1000 runs; lower --runs")
    with console.status(f"simulating {sc.simulation.runs} drop(s) ..."):
        result = simulate_scenario(sc, scenario.resolve().parent, record_history=want_history)
    _print_impacts(result, sc.name)
    if history is not None:
        io.write_dataset(result.history, history)
        console.print(f"history written to {history}")
    if impacts is not None:
        io.write_dataset(result.impacts, impacts)  # a CSV: one row per run
        console.print(f"impacts written to {impacts}")
    if plot is not None:
        from .plotting import plot_trajectory

        plot_trajectory(result.history, plot, title=sc.name)
        console.print(f"plot written to {plot}")


def _distinct(*options):
    """Refuse two output options naming the same file (the second would replace the first)."""
    seen = {}
    for name, path in options:
        if path is None:
            continue
        key = Path(path).absolute()
        if key in seen:
            raise InputError(name, str(path), f"must differ from {seen[key]} (same file)")
        seen[key] = name


def _print_impacts(result, name):
    ds = result.impacts
    n = ds.sizes["run"]
    table = Table(title=f"{name}: {n} drop(s)")
    for col in ("run", "impact north [m]", "impact east [m]", "time [s]",
                "transition alt [m]", "transition t [s]", "status"):
        table.add_column(col, justify="right")
    from .simulate import STATUS_NAMES

    for i in range(min(n, 20)):
        r = ds.isel(run=i)
        table.add_row(str(i), f"{float(r.impact_x_m):.1f}", f"{float(r.impact_y_m):.1f}",
                      f"{float(r.impact_time_s):.1f}", f"{float(r.transition_altitude_m):.1f}",
                      f"{float(r.transition_time_s):.1f}", STATUS_NAMES[int(r.status)])
    console.print(table)
    if n > 20:
        import numpy as np

        x, y = ds.impact_x_m.values, ds.impact_y_m.values
        r = np.hypot(x - np.nanmean(x), y - np.nanmean(y))
        console.print(f"... {n - 20} more; mean impact ({np.nanmean(x):.1f}, {np.nanmean(y):.1f}) "
                      f"m, 50 % / 90 % radius about the mean {np.nanpercentile(r, 50):.1f} / "
                      f"{np.nanpercentile(r, 90):.1f} m")
    for w in result.warnings:
        err_console.print(f"warning: {w}")


@app.command()
def demo(
    out: Path = typer.Option(Path("airdrop-demo"), help="folder for the demo's outputs "
                             "(written as a whole: it appears when the demo has finished)"),
    overwrite: bool = typer.Option(False, help=OVERWRITE_HELP),
    runs: Optional[int] = typer.Option(None, min=1, help="drops of the dispersion and Monte "
                                       "Carlo runs per policy (default 300)"),
    workers: Optional[int] = typer.Option(None, min=1, help="Monte Carlo worker processes "
                                          "(default: all cores)"),
):
    """Run the bundled example end to end on real data (one drop, its dispersion, then plan and
    fly fixed vs optimized transitions) and write its report and figures into a folder."""
    from rich.markup import escape
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn
    from rich.progress import TimeElapsedColumn

    from .demo import run_demo, write_report
    from .io import atomic_folder
    from .montecarlo import metric_rows
    from .outputs import write_study

    with atomic_folder(out, overwrite, field="--out") as tmp, \
            Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                     TimeElapsedColumn(), console=console, transient=True) as bar:
        task = bar.add_task("starting (the first run compiles the numerical kernels)",
                            total=None)

        def progress(stage, done=None, total=None):
            bar.update(task, description=stage, completed=done or 0, total=total)

        run = run_demo(tmp, runs, progress=progress, workers=workers)
        progress("writing the report, tables and figures")
        files = write_study(run.study, tmp / "montecarlo")
        summary = write_report(run, tmp, files)
    policies = [k[:-len("_cep50_m")] for k in summary if k.endswith("_cep50_m")]
    table = Table(title="airdrop demo: Kotka roads (map data © OpenStreetMap contributors, "
                  "ODbL), P-3 dropsonde wind, 4,000 m release, one drop and its dispersion")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    for k, v in summary.items():
        if not any(k.startswith(p + "_") for p in policies):
            table.add_row(k, f"{v:.2f}" if isinstance(v, float) else str(v))
    console.print(table)
    mc = Table(title=f"plan, then {summary['montecarlo_runs']} runs per policy from the "
               "release box")
    mc.add_column("metric")
    for p in policies:
        mc.add_column(p, justify="right")
    for label, key, fmt in metric_rows(("road_median_m", "road_mean_m", "road_max_m", "cep50_m",
                                        "cep90_m", "exclusion_hits", "mean_error_north_m",
                                        "mean_error_east_m")):
        cells = [fmt.format(summary[f"{p}_{key}"]) if f"{p}_{key}" in summary else ""
                 for p in policies]
        if any(cells):
            mc.add_row(escape(label), *cells)
    console.print(mc)
    console.print(f"report written to {(out / 'summary.md').resolve()} (figures and tables in "
                  f"{out.resolve()}/ and {(out / 'montecarlo').resolve()}/); "
                  f"{summary['seconds']:.0f} s")


@app.command()
def plan(
    scenario: Path = typer.Argument(..., help="scenario TOML file with a [planner] section"),
    out: Optional[Path] = typer.Option(None, "-o", "--out", help="slices file to write (.nc); "
                                       "may be left out when --onboard is given"),
    onboard: Optional[Path] = typer.Option(
        None, help="write the slices as the onboard module's numpy-only table (.npz), the "
        "re-plan path: with --onboard alone no netCDF is written"),
    samples: Optional[int] = typer.Option(None, min=1, help="override planner.samples"),
    seed: Optional[int] = typer.Option(None, min=0, help="override simulation.seed"),
    scheduler: Optional[str] = typer.Option(None, help=SCHEDULER_HELP),
    workers: Optional[int] = typer.Option(None, min=1, help=WORKERS_HELP),
):
    """Run the offline planner: desired distribution -> BVPs -> SLE -> x-y slices (netCDF,
    and/or the onboard table)."""
    from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

    from .io import check_output_file
    from .scenario import load_scenario

    if out is None and onboard is None:
        raise InputError("--out", None, "-o/--out SLICES.nc, --onboard TABLE.npz or both",
                         message="--out or --onboard is needed: give -o/--out SLICES.nc, "
                                 "--onboard TABLE.npz or both")
    if out is not None:
        check_output_file("--out", out, (".nc",))
    if onboard is not None:
        check_output_file("--onboard", onboard, (".npz",))
    sc = load_scenario(scenario)
    if samples is not None:
        sc = sc.model_copy(update={"planner": sc.planner.model_copy(update={"samples": samples})})
    if seed is not None:
        sc = sc.model_copy(update={"simulation": sc.simulation.model_copy(update={"seed": seed})})
    from .cluster import executor_from_options
    from .study import plan_scenario

    with executor_from_options(scheduler, workers) as executor, \
            Progress(SpinnerColumn(), TextColumn("{task.description}"), TimeElapsedColumn(),
                     console=console, transient=True) as bar:
        task = bar.add_task("planning", total=None)
        result = plan_scenario(sc, scenario.resolve().parent,
                               progress=lambda stage: bar.update(task, description=stage),
                               executor=executor)
    if out is not None:
        result.slices.save(out)
    if onboard is not None:
        from .onboard import SliceTable

        SliceTable.from_slices(result.slices).to_npz(onboard)
    b = result.bvp.summary()
    table = Table(title=f"{sc.name}: plan")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    rows = [("samples", f"{len(result.samples):,}"), ("not converged", f"{b['not_converged']:,}"),
            ("mean BVP shots", f"{b['mean_iterations']:.2f}"),
            ("mean ground miss [m]", f"{b['mean_miss_m']:.2e}"),
            ("slices", f"{result.slices.altitude_m.size} ({result.slices.altitude_m[0]:g} to "
                       f"{result.slices.altitude_m[-1]:g} m)"),
            ("estimator", result.slices.attrs["estimator"])]
    rows += [(f"time: {k} [s]", f"{v:.1f}") for k, v in result.seconds.items()]
    for r in rows:
        table.add_row(*r)
    console.print(table)
    for w in result.warnings:
        err_console.print(f"warning: {w}")
    console.print("slices written to " + " and ".join(str(p) for p in (out, onboard)
                                                      if p is not None))


@app.command("plot-slices")
def plot_slices_cmd(
    slices: Path = typer.Argument(..., help="slices file from `airdrop plan`"),
    out: Path = typer.Option(..., "-o", "--out", help="figure to write (.png)"),
    altitude: Optional[list[float]] = typer.Option(None, help="altitudes to show [m]; repeat"),
):
    """Plot x-y marginal slices at a few altitudes (thesis Fig. 3.7 / 5.1)."""
    from .io import check_output_file
    from .planner import open_slices
    from .plotting import plot_slices

    check_output_file("--out", out, (".png",))
    if not slices.is_file():
        raise InputError("slices", str(slices), "must be an existing slices file (.nc)")
    try:
        s = open_slices(slices)
    except (OSError, ValueError, KeyError) as exc:
        raise InputError("slices", str(slices), f"must be a slices file from airdrop plan ({exc})")\
            from None
    plot_slices(s, out, altitude)
    console.print(f"figure written to {out}")


@app.command("bvp-compare")
def bvp_compare(
    samples: int = typer.Option(500, min=1, help="samples per wind (thesis: 500)"),
    seed: int = typer.Option(2020, min=0, help="seed of the joint-PDF draws"),
    quick: bool = typer.Option(False, help="fewer samples and one timing repeat"),
    out: Optional[Path] = typer.Option(None, help="also write the tables (.md) or figures (.json)"),
):
    """Rerun the thesis's BVP study (Tables 3.1-3.4): SSM, MSSM and the fast solver."""
    from . import io
    from .planner.bvp_compare import compare
    from .reproduce.bvp import thesis_tables

    if out is not None:
        io.check_output_file("--out", out, (".md", ".json"))
    with console.status("solving the BVPs ..."):
        results = compare(n=samples, seed=seed, quick=quick)
    text = thesis_tables(results)
    typer.echo(text)
    if out is not None:
        io.write_text(out, text if out.suffix == ".md" else json.dumps(results, indent=2) + "\n")
        console.print(f"written to {out}")


@app.command()
def montecarlo(
    scenario: Path = typer.Argument(..., help="scenario TOML file with [planner] and "
                                    "[montecarlo] sections"),
    out: Path = typer.Option(Path("montecarlo-out"), "-o", "--out",
                             help="folder for the tables, exports and figures (written as a "
                             "whole: it appears when the study has finished)"),
    overwrite: bool = typer.Option(False, help=OVERWRITE_HELP),
    runs: Optional[int] = typer.Option(None, min=1, help="override montecarlo.runs"),
    seed: Optional[int] = typer.Option(None, min=0, help="override montecarlo.seed"),
    scheduler: Optional[str] = typer.Option(None, help=SCHEDULER_HELP),
    workers: Optional[int] = typer.Option(None, min=1, help=WORKERS_HELP + "; without it "
                                          "and --scheduler, montecarlo.workers processes of "
                                          "this machine (default: all cores)"),
    slices: Optional[Path] = typer.Option(None, help="slices from `airdrop plan` (.nc) instead "
                                          "of planning them now (overrides onboard.slices)"),
    samples: Optional[int] = typer.Option(None, min=1, help="override planner.samples"),
    figures: bool = typer.Option(True, help="draw the figures"),
    policy: Optional[list[str]] = typer.Option(
        None, "--policy", help="override montecarlo.policies (repeat: --policy fixed --policy "
        "optimized --policy learning); learning_prior = learning with estimation off"),
    wind_error: Optional[str] = typer.Option(
        None, "--wind-error", help="truth-wind model: 'uniform' (the thesis's) or 'correlated' "
        "(montecarlo.wind_error settings, else sigma 1 m/s, L 1000 m; docs/learning.md)"),
):
    """Closed-loop Monte Carlo: every policy of [montecarlo] flies the same seeded draws; writes
    metrics, impacts (CSV, GeoJSON) and the thesis's Chapter 5 figures."""
    from .io import atomic_folder, check_output_folder
    from .outputs import write_study

    if slices is not None and slices.suffix != ".nc":
        raise InputError("--slices", str(slices), "must end in .nc")
    sc = _montecarlo_scenario(scenario, runs=runs, seed=seed, policy=policy,
                              wind_error=wind_error, slices=slices, samples=samples)
    check_output_folder("--out", out, overwrite)  # before the study, which takes minutes
    study = _run_study_with_progress(sc, scenario.resolve().parent, scheduler, workers)
    with console.status("writing tables and figures ..."), \
            atomic_folder(out, overwrite, field="--out") as tmp:
        paths = write_study(study, tmp, figures=figures)
    _print_study(study)
    console.print(f"wrote {len(paths)} files to {out}/: " + ", ".join(p.name for p in
                                                                    paths.values()))


def _montecarlo_scenario(path: Path, *, runs, seed, policy, wind_error, slices, samples):
    """The scenario file with the ``airdrop montecarlo`` overrides applied."""
    from .scenario import load_scenario

    sc = load_scenario(path)
    mc = {k: v for k, v in (("runs", runs), ("seed", seed)) if v is not None}
    if policy or wind_error:
        from .study import montecarlo_overrides

        mc.update(montecarlo_overrides(sc.montecarlo, policy, wind_error))
    if mc:
        sc = sc.model_copy(update={"montecarlo": sc.montecarlo.model_copy(update=mc)})
    if slices is not None:
        sc = sc.model_copy(update={"onboard": sc.onboard.model_copy(
            update={"slices": str(slices.resolve())})})
    if samples is not None:
        sc = sc.model_copy(update={"planner": sc.planner.model_copy(update={"samples": samples})})
    return sc


def _run_study_with_progress(sc, base: Path, scheduler, workers):
    """:func:`airdrop.study.run_study` under a progress bar, on the executor that the options
    ask for."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn
    from rich.progress import TimeElapsedColumn, TimeRemainingColumn

    from .cluster import executor_from_options
    from .study import run_study

    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), TimeRemainingColumn(), console=console,
                  transient=True) as bar:
        task = bar.add_task("starting", total=None)

        def progress(stage, done=None, total=None):
            bar.update(task, description=stage, completed=done or 0, total=total)

        with executor_from_options(scheduler, workers) as executor:
            return run_study(sc, base, progress=progress, executor=executor)


def _print_study(study) -> None:
    """The study's metrics table, its warnings and where it released and aimed."""
    from rich.markup import escape

    from .montecarlo import metric_rows

    sc, m = study.scenario, study.campaign.metrics
    table = Table(title=f"{sc.name}: {sc.montecarlo.runs} runs per policy")
    table.add_column("metric")
    for name in m:
        table.add_column(name, justify="right")
    keys = metric_rows(("cep50_m", "cep90_m", "mean_error_north_m", "mean_error_east_m",
                        "exclusion_hits", "road_median_m", "mean_time_under_main_s"), m)
    for label, key, fmt in keys:
        if any(key in v for v in m.values()):
            table.add_row(escape(label), *("" if key not in v else fmt.format(v[key])
                                   for v in m.values()))
    console.print(table)
    for w in study.warnings:
        err_console.print(f"warning: {w}")
    console.print(f"release centre ({study.release_centre_xy_m[0]:.1f}, "
                  f"{study.release_centre_xy_m[1]:.1f}) m, target ({study.target_xy_m[0]:.1f}, "
                  f"{study.target_xy_m[1]:.1f}) m; {study.seconds['total']:.1f} s")


@app.command("costmap")
def costmap_cmd(
    spec: Path = typer.Argument(..., help="TOML file whose costmap table is the spec (a "
                                "scenario works too; docs/costmap.md)"),
    out: Path = typer.Option(..., "-o", "--out", help="cost map to write (.nc)"),
    plot: Optional[Path] = typer.Option(None, help="figure of the cost map (.png)"),
    panels: Optional[Path] = typer.Option(None, help="figure of M, R, G and J (.png)"),
):
    """Compute a cost map (thesis Ch. 4: drawn zones or a road network) and write netCDF."""
    from .costmap.command import run_costmap
    from .io import check_output_file

    check_output_file("--out", out, (".nc",))
    for name, path in (("--plot", plot), ("--panels", panels)):
        if path is not None:
            check_output_file(name, path, (".png",))
    _distinct(("--out", out), ("--plot", plot), ("--panels", panels))
    from .terrain.spec import toml_terrain

    cm, written = run_costmap(spec, out, plot, panels, terrain=toml_terrain(spec))
    console.print(f"cost map {cm.values.shape[0]} x {cm.values.shape[1]} ({cm.spec.mode} mode), "
                  f"origin {cm.origin[0]:.6f}, {cm.origin[1]:.6f}: "
                  + ", ".join(str(p) for p in written.values()))


@app.command()
def schema():
    """Print the JSON Schema of scenario files."""
    from .scenario import json_schema

    typer.echo(json.dumps(json_schema(), indent=2))


@app.command()
def bench(
    out: Path = typer.Option(..., help="JSON file for the figures"),
    quick: bool = typer.Option(False, help="smaller batches (for CI)"),
    peers: bool = typer.Option(False, help="also fly the same drop in RocketPy and the BVP on "
                               "scipy's solve_ivp, and write the speed ratios and the agreement "
                               "(needs the extra: pip install 'airdrop[peers]')"),
):
    """Run the throughput benchmarks and write one JSON object of named figures."""
    from . import io
    from .benchmarks import check_peers, run

    io.check_output_file("--out", out, (".json",))
    if peers:
        check_peers()  # before the minutes of the other figures
    with console.status("benchmarking ..."):
        figures = run(quick=quick, peers=peers)
    io.write_text(out, json.dumps(figures, indent=2) + "\n")
    for k, v in figures.items():
        if not isinstance(v, dict):
            console.print(f"{k}: {v:,.0f}" if abs(v) >= 100 else f"{k}: {v:.3g}")
    console.print(f"written to {out}")


@app.command()
def reproduce(
    out: Path = typer.Option(..., "--out", "-o", help="folder for report.md, results.json and "
                             "the figures (written as a whole: it appears when the run has "
                             "finished)"),
    overwrite: bool = typer.Option(False, help=OVERWRITE_HELP),
    quick: bool = typer.Option(False, help="reduced N and runs (CI; a few minutes), every case"),
):
    """Rerun the thesis's Chapter 5 and Tables 3.1-3.4: report.md with every figure, and
    results.json with each metric beside the thesis's value."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn
    from rich.progress import TimeElapsedColumn
    from rich.text import Text

    from .io import atomic_folder
    from .reproduce import PARTS, run

    with atomic_folder(out, overwrite, field="--out") as tmp, \
            Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                     TimeElapsedColumn(), console=console, transient=True) as bar:
        parts = bar.add_task("reproduction", total=len(PARTS))
        stage = bar.add_task("starting (the first run compiles the numerical kernels)",
                             total=None)

        def progress(text, done=None, total=None):
            if text in PARTS or text == "writing the report":
                bar.update(parts, description=f"part: {text}", completed=done)
            elif total is not None:
                bar.update(stage, description=text, completed=done, total=total)
            else:
                bar.update(stage, description=text, completed=0, total=None)

        doc = run(tmp, quick=quick, progress=progress)
    table = Table(title=f"airdrop reproduce{' --quick' if quick else ''}: checks")
    for col in ("check", "ours", "result"):
        table.add_column(col)
    for c in doc["checks"]:
        table.add_row(Text(c["check"]), Text(c["ours"]),
                      Text("out of reach" if c.get("impossible") else
                           {True: "met", False: "NOT met", None: "blocked"}[c["passed"]]))
    console.print(table)
    console.print(f"report written to {(out / 'report.md').resolve()}, results to "
                  f"{(out / 'results.json').resolve()}; {doc['meta']['seconds']:.0f} s")


from .studio.command import studio as _studio  # noqa: E402  (the web studio's command)

app.command("studio")(_studio)

from .weather.cli import app as _wind_app  # noqa: E402  (airdrop wind inspect)

app.add_typer(_wind_app, name="wind")

from .terrain.cli import app as _terrain_app  # noqa: E402  (airdrop terrain inspect)

app.add_typer(_terrain_app, name="terrain")


def _click_exceptions() -> tuple:
    """click's exception classes as typer raises them: typer >= 0.16 ships its own copy of
    click (``typer._click``), whose classes are not the installed click's."""
    types = []
    try:
        from typer._click.exceptions import ClickException
        types.append(ClickException)
    except ImportError:
        pass
    try:
        import click
        types.append(click.ClickException)
    except ImportError:
        pass
    return tuple(types)


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _show_usage_error(exc) -> None:
    """click's usage line and hint, then one ``error:`` line (the help for a bare command)."""
    ctx = getattr(exc, "ctx", None)
    if type(exc).__name__ == "NoArgsIsHelpError":  # bare `airdrop` or `airdrop wind`
        typer.echo(exc.format_message(), err=True)
        typer.echo(f"error: {ctx.command_path} needs a command (listed above)", err=True)
        return
    if ctx is not None:
        typer.echo(ctx.get_usage(), err=True)
        if ctx.command.get_help_option(ctx) is not None:
            typer.echo(f"Try '{ctx.command_path} {ctx.help_option_names[0]}' for help.",
                       err=True)
    typer.echo(f"error: {_one_line(exc.format_message())}", err=True)


def _interrupted() -> int:
    err_console.print("interrupted", markup=False, highlight=False)
    return 130


def run_command(argv=None) -> int:
    """Run the app on ``argv`` (default ``sys.argv[1:]``); return the exit status.

    0 on success; 2 for bad input, with one ``error:`` line on stderr and no traceback (usage
    errors get click's usage line first); 130 on Ctrl-C, after printing ``interrupted``.
    """
    clicks = _click_exceptions()
    try:
        rv = app(args=argv, prog_name="airdrop", standalone_mode=False)
    except InputError as exc:
        err_console.print(f"error: {_one_line(exc)}", markup=False, highlight=False,
                          soft_wrap=True)
        return 2
    except KeyboardInterrupt:
        return _interrupted()
    except (typer.Exit, typer.Abort) as exc:  # Abort: typer's stand-in for a KeyboardInterrupt
        code = getattr(exc, "exit_code", 130)
        return _interrupted() if code == 130 or isinstance(exc, typer.Abort) else int(code)
    except clicks as exc:  # usage errors (bad option, missing argument, unknown command)
        _show_usage_error(exc)
        return 2
    except SystemError as exc:
        # Ctrl-C during a call into a numba kernel: "returned a result with an exception set"
        if isinstance(exc.__cause__, KeyboardInterrupt):
            return _interrupted()
        raise
    except OSError as exc:
        if exc.filename is None:
            raise
        # a path the user gave (an input, or an output folder removed meanwhile)
        err_console.print(f"error: {exc.filename}: {exc.strerror}", markup=False,
                          highlight=False, soft_wrap=True)
        return 2
    # typer turns a KeyboardInterrupt inside a command into an exit status of 130
    if rv == 130:
        return _interrupted()
    return rv if isinstance(rv, int) else 0


def main(argv=None):
    """Entry point of the ``airdrop`` command: exits with :func:`run_command`'s status."""
    sys.exit(run_command(argv))


if __name__ == "__main__":
    main()
