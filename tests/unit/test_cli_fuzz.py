"""A bounded, seeded fuzz of the command line (issue 15): scenario files, wind CSVs and
options.  Every run must end in exit 0, or in exit 2 with exactly one ``error:`` line and no
traceback.

Derandomized (the same examples on every run) with small ``max_examples``, in-process through
:func:`airdrop.cli.run_command`, so the whole file takes well under a minute on a busy 2-core
machine.  Scenario values are mutated one field at a time from a small scenario with a time
limit, so that no example can fly for long; the option fuzz stops each command where its real
work would start (that work is tested elsewhere): reaching it counts as success.
"""

import tempfile
from pathlib import Path

import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from airdrop.cli import run_command

def fuzz(max_examples):
    return settings(max_examples=max_examples, derandomize=True, deadline=None, database=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture,
                                           HealthCheck.too_slow])

BASE = {"name": "fuzz", "wind": {"kind": "constant", "velocity_ms": [0.0, 5.0, 0.0]},
        "release": {"altitude_m": 1200.0}, "transition": {"altitude_m": 600.0},
        "simulation": {"max_time_s": 400.0, "runs": 2}}

# fields a user edits, with the value pool below: wrong types, signs, NaN, infinity, huge
FIELDS = ["name", "vehicle.mass_kg", "vehicle.main.drag_coefficient", "vehicle.main.radius_m",
          "vehicle.drogue.radius_m", "vehicle.inflation.power", "vehicle.inflation.eta",
          "atmosphere.model", "atmosphere.ground_elevation_m", "wind.kind", "wind.velocity_ms",
          "wind.file", "wind.out_of_bounds", "release.altitude_m", "release.velocity_ms",
          "release.spread_m", "transition.altitude_m", "transition.sensor_rate_hz",
          "simulation.time_step_s", "simulation.runs", "simulation.seed", "simulation.perturb",
          "simulation.max_time_s", "uncertainty.wind_magnitude_scale.distribution",
          "uncertainty.wind_magnitude_scale.params", "planner.samples", "planner.bins",
          "montecarlo.regions", "site.latitude_deg", "nonsense", "vehicle.nonsense"]
VALUES = st.sampled_from([-1, 0, 1, 2, 7.5, -3.5, 1e9, -1e9, float("nan"), float("inf"),
                          "", "x", "constant", "profile", "bundled:nope.csv", True, False,
                          [], [1.0], [0.0, 1.0], [1.0, 2.0, 3.0], [[1.0, 2.0]], {},
                          {"a": 1.0}, {"loc": "x"}, {"drop zone": {"rectangle_m": [0, 1, 0, 1]}},
                          "é\n\"'"])


def _set(d, path, value):
    keys = path.split(".")
    for k in keys[:-1]:
        d = d.setdefault(k, {}) if isinstance(d.get(k, {}), dict) else {}
    d[keys[-1]] = value


def check(capsys, argv, reached=()):
    """Run ``airdrop argv``; assert exit 0, or 2 with one error line; no traceback."""
    capsys.readouterr()
    try:
        rc = run_command(argv)
    except reached:
        return
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    if rc == 0:
        return
    errors = [ln for ln in (out + err).splitlines() if ln.lower().startswith("error:")]
    assert rc == 2 and len(errors) == 1, (argv, rc, out, err)


@fuzz(45)
@given(field=st.sampled_from(FIELDS), value=VALUES, raw=st.none() | st.text(max_size=40))
def test_scenario_files(capsys, field, value, raw):
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "s.toml"
        if raw is not None:
            p.write_text(raw, encoding="utf-8")  # not (or barely) TOML at all
        else:
            data = {k: dict(v) if isinstance(v, dict) else v for k, v in BASE.items()}
            _set(data, field, value)
            p.write_text(tomli_w.dumps(data), encoding="utf-8")
        check(capsys, ["simulate", str(p)])


HEADERS = st.sampled_from(["altitude_m,north_ms,east_ms", "altitude_m,speed_ms,direction_deg",
                           "altitude_m,north_ms,east_ms,up_ms", "altitude_m,north_ms",
                           "north_ms,east_ms", "", "# a comment\naltitude_m,north_ms,east_ms"])
CELL = st.one_of(st.floats(-1e4, 1e5), st.sampled_from(["nan", "inf", "-inf", "", "x", "1e400",
                                                        "0", "-5"]))


@fuzz(40)
@given(header=HEADERS, rows=st.lists(st.lists(CELL, min_size=1, max_size=4), max_size=6),
       kind=st.sampled_from(["auto", "csv"]), plot=st.booleans())
def test_wind_csv(capsys, header, rows, kind, plot):
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "w.csv"
        p.write_text(header + "\n" + "\n".join(",".join(map(str, r)) for r in rows) + "\n")
        argv = ["wind", "inspect", str(p), "--kind", kind]
        check(capsys, argv + (["--plot", str(Path(d) / "w.png")] if plot else []))


class Reached(Exception):
    """The command passed its checks and started its real work."""


def _reached(*args, **kwargs):
    raise Reached


STUBS = ["airdrop.study.simulate_scenario", "airdrop.study.plan_scenario",
         "airdrop.study.run_study", "airdrop.benchmarks.run",
         "airdrop.planner.bvp_compare.compare", "airdrop.costmap.command.run_costmap",
         "airdrop.demo.run_demo", "airdrop.reproduce.run", "airdrop.weather.read_wind",
         "airdrop.planner.open_slices", "uvicorn.run"]

COMMANDS = {
    "simulate": ["{s}", "--history", "--impacts", "--plot", "--runs", "--seed"],
    "plan": ["{s}", "-o", "--onboard", "--samples", "--seed", "--workers", "--scheduler"],
    "montecarlo": ["{s}", "-o", "--runs", "--seed", "--workers", "--slices", "--samples",
                   "--policy", "--wind-error", "--overwrite", "--no-figures"],
    "costmap": ["{s}", "-o", "--plot", "--panels"],
    "plot-slices": ["{s}", "-o", "--altitude"],
    "bvp-compare": ["--samples", "--seed", "--out", "--quick"],
    "bench": ["--out", "--quick"],
    "reproduce": ["--out", "--quick", "--overwrite"],
    "demo": ["--out", "--runs", "--workers", "--overwrite"],
    "wind inspect": ["{s}", "--kind", "--plot", "--time", "--origin", "--altitude"],
    "terrain inspect": ["{s}", "--kind", "--plot", "--origin", "--nodata", "--sea-surface"],
    "studio": ["--port", "--workdir", "--host"],
    "schema": [],
    "frobnicate": [],
}
ARGS = st.sampled_from(["0", "-1", "3", "1e9", "abc", "", "{d}/out.nc", "{d}/out.png",
                        "{d}/out.csv", "{d}/out.json", "{d}/out.md", "{d}/x.npz", "{d}/new",
                        "{d}/full", "{d}/afile/x.nc", "{d}/afile", "{s}", "fixed", "magic",
                        "uniform", "22.8,-90.5", "91,0", "tcp://127.0.0.1:1", "--help"])


@fuzz(80)
@given(command=st.sampled_from(sorted(COMMANDS)), picks=st.lists(
    st.tuples(st.integers(0, 20), ARGS), max_size=4))
def test_options(capsys, command, picks):
    import importlib

    with tempfile.TemporaryDirectory() as d, pytest.MonkeyPatch.context() as mp:
        for stub in STUBS:
            module, _, attr = stub.rpartition(".")
            try:
                owner = importlib.import_module(module)
            except ImportError:
                mod, _, cls = module.rpartition(".")
                owner = getattr(importlib.import_module(mod), cls)
            mp.setattr(owner, attr, _reached)
        s = Path(d) / "s.toml"
        s.write_text(tomli_w.dumps(BASE))
        (Path(d) / "afile").write_text("a file\n")
        (Path(d) / "full").mkdir()
        (Path(d) / "full" / "metrics.json").write_text("{}\n")
        opts = COMMANDS[command]
        argv = command.split()
        for i, arg in picks:
            if opts and i < 2 * len(opts):
                opt = opts[i % len(opts)]
                argv += [opt] if opt.startswith("-") and i >= len(opts) else [opt, arg]
            else:
                argv.append(arg)
        check(capsys, [a.format(s=s, d=d) for a in argv], reached=Reached)
