"""Fail loudly, lose nothing (issue 15): exit statuses, Ctrl-C, output paths checked before
the work, whole study folders, help texts.  In-process (:func:`airdrop.cli.run_command`), with
the long-running work replaced by a stand-in that fails the test if it is reached."""

import re
import sys

import pytest
import typer

from airdrop import cli
from airdrop.cli import main, run_command

SCENARIO = """
name = "exit-test"
[wind]
kind = "constant"
velocity_ms = [0.0, 7.0, 0.0]
[release]
altitude_m = 1500.0
[transition]
altitude_m = 600.0
"""


@pytest.fixture
def scenario(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text(SCENARIO)
    return p


@pytest.fixture
def afile(tmp_path):
    """A plain file, so that ``afile/x`` cannot be created."""
    p = tmp_path / "afile"
    p.write_text("not a folder\n")
    return p


def one_error_line(capsys, rc, expected=2):
    out, err = capsys.readouterr()
    assert rc == expected, (out, err)
    errors = [ln for ln in (out + err).splitlines() if ln.lower().startswith("error:")]
    assert len(errors) == 1, out + err
    assert "Traceback" not in out + err
    return errors[0]


def _no_work(*args, **kwargs):
    raise AssertionError("the command started working before checking its outputs")


@pytest.mark.parametrize("argv, text", [
    ([], "needs a command"),
    (["frobnicate"], "No such command 'frobnicate'"),
    (["simulate", "{s}", "--runs", "0"], "--runs"),
    (["simulate", "{s}", "--runs", "abc"], "--runs"),
    (["simulate", "{s}", "--seed", "-1"], "--seed"),
    (["simulate"], "Missing argument"),
    (["simulate", "{s}", "--nope"], "--nope"),
    (["plan", "{s}"], "--out"),
    (["montecarlo", "{s}", "--workers", "0"], "--workers"),
    (["wind"], "needs a command"),
    (["wind", "inspect"], "Missing argument"),
    (["studio", "--port", "0"], "--port"),
])
def test_usage_errors_exit_2_with_one_line(scenario, capsys, argv, text):
    """typer 0.29 raises its own copy of click's exceptions: they used to escape cli.main as a
    traceback with exit status 1."""
    line = one_error_line(capsys, run_command([a.format(s=scenario) for a in argv]))
    assert text in line


def test_main_exits_with_the_status(scenario):
    with pytest.raises(SystemExit) as e:
        main(["simulate", str(scenario), "--runs", "0"])
    assert e.value.code == 2


def test_ctrl_c_exits_130_and_keeps_the_earlier_output(scenario, tmp_path, monkeypatch,
                                                       capsys):
    """Ctrl-C used to exit 0 silently (cli.main dropped typer's 130)."""
    import airdrop.study

    old = tmp_path / "i.csv"
    old.write_text("earlier run\n")

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(airdrop.study, "simulate_scenario", interrupted)
    with pytest.raises(SystemExit) as e:
        main(["simulate", str(scenario), "--impacts", str(old)])
    assert e.value.code == 130
    out, err = capsys.readouterr()
    assert "interrupted" in err and "Traceback" not in out + err
    assert old.read_text() == "earlier run\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["i.csv", "s.toml"]


def test_ctrl_c_inside_a_numba_call_is_an_interrupt(scenario, monkeypatch, capsys):
    """numba's dispatcher turns a KeyboardInterrupt that arrives during its call into a
    SystemError ("returned a result with an exception set"): the probe saw a traceback."""
    import airdrop.study

    def interrupted(*args, **kwargs):
        raise SystemError("CPUDispatcher(...) returned a result with an exception set") \
            from KeyboardInterrupt()

    monkeypatch.setattr(airdrop.study, "simulate_scenario", interrupted)
    assert run_command(["simulate", str(scenario)]) == 130
    assert "interrupted" in capsys.readouterr().err


def test_ctrl_c_while_writing_a_study_keeps_the_earlier_folder(scenario, tmp_path,
                                                               monkeypatch, capsys):
    """An interrupted rerun used to leave seed-2 metrics beside seed-1 impacts and figures."""
    import types

    import airdrop.outputs
    import airdrop.study

    out = tmp_path / "study"
    out.mkdir()
    for name in ("metrics.json", "impacts.csv", "campaign.png"):
        (out / name).write_text("seed 1\n")

    def half_written(study, folder, figures=True):
        (folder / "metrics.json").write_text("seed 2\n")
        raise KeyboardInterrupt

    monkeypatch.setattr(airdrop.study, "run_study", lambda *a, **k: types.SimpleNamespace())
    monkeypatch.setattr(airdrop.outputs, "write_study", half_written)
    rc = run_command(["montecarlo", str(scenario), "-o", str(out), "--overwrite"])
    assert rc == 130 and "interrupted" in capsys.readouterr().err
    assert {p.name: p.read_text() for p in out.iterdir()} == {
        "metrics.json": "seed 1\n", "impacts.csv": "seed 1\n", "campaign.png": "seed 1\n"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml", "study"]


@pytest.mark.parametrize("argv, option, stub", [
    (["simulate", "{s}", "--impacts", "{f}/x.csv"], "--impacts", "study.simulate_scenario"),
    (["simulate", "{s}", "--history", "{f}/h.nc"], "--history", "study.simulate_scenario"),
    (["simulate", "{s}", "--plot", "{f}/p.png"], "--plot", "study.simulate_scenario"),
    (["simulate", "{s}", "--impacts", "{d}/i.csv", "--history", "{d}/i.csv"], "--history",
     "study.simulate_scenario"),
    (["plan", "{s}", "-o", "{f}/x.nc"], "--out", "study.plan_scenario"),
    (["plan", "{s}", "-o", "{d}/ok.nc", "--onboard", "{f}/x.npz"], "--onboard",
     "study.plan_scenario"),
    (["montecarlo", "{s}", "-o", "{f}/sub"], "--out", "study.run_study"),
    (["montecarlo", "{s}", "-o", "{f}"], "--out", "study.run_study"),
    (["bench", "--out", "{f}/x.json"], "--out", "benchmarks.run"),
    (["bvp-compare", "--out", "{f}/x.md"], "--out", "planner.bvp_compare.compare"),
    (["costmap", "{s}", "-o", "{f}/c.nc"], "--out", "costmap.command.run_costmap"),
    (["costmap", "{s}", "-o", "{d}/c.nc", "--plot", "{f}/p.png"], "--plot",
     "costmap.command.run_costmap"),
    (["costmap", "{s}", "-o", "{d}/c.nc", "--panels", "{d}/c.nc"], "--panels",
     "costmap.command.run_costmap"),
    (["wind", "inspect", "{s}", "--plot", "{f}/p.png"], "--plot", "weather.read_wind"),
    (["plot-slices", "{s}", "-o", "{f}/p.png"], "--out", "planner.open_slices"),
    (["demo", "--out", "{f}/sub"], "--out", "demo.run_demo"),
    (["reproduce", "--out", "{f}/sub"], "--out", "reproduce.run"),
])
def test_output_paths_are_checked_before_the_work(scenario, afile, tmp_path, monkeypatch,
                                                  capsys, argv, option, stub):
    """These used to fail after the whole study / benchmark / plan, with a traceback."""
    import importlib

    module, _, attr = ("airdrop." + stub).rpartition(".")
    try:
        owner = importlib.import_module(module)
    except ImportError:  # a class attribute: airdrop.module.Class.method
        mod, _, cls = module.rpartition(".")
        owner = getattr(importlib.import_module(mod), cls)
    monkeypatch.setattr(owner, attr, _no_work)
    argv = [a.format(s=scenario, f=afile, d=tmp_path) for a in argv]
    line = one_error_line(capsys, run_command(argv))
    assert option in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile", "s.toml"]  # nothing written


@pytest.mark.parametrize("argv, stub", [
    (["montecarlo", "{s}", "-o", "{o}"], "study.run_study"),
    (["demo", "--out", "{o}"], "demo.run_demo"),
    (["reproduce", "--out", "{o}"], "reproduce.run"),
])
def test_study_folder_with_files_needs_overwrite(scenario, tmp_path, monkeypatch, capsys,
                                                 argv, stub):
    """A study folder that holds an earlier run used to be reused file by file, silently."""
    import importlib

    module, _, attr = ("airdrop." + stub).rpartition(".")
    monkeypatch.setattr(importlib.import_module(module), attr, _no_work)
    out = tmp_path / "study"
    out.mkdir()
    (out / "metrics.json").write_text("earlier\n")
    line = one_error_line(capsys, run_command([a.format(s=scenario, o=out) for a in argv]))
    assert "--out" in line and "--overwrite" in line
    assert [p.name for p in out.iterdir()] == ["metrics.json"]


def test_reproduce_overwrite_replaces_the_folder_as_a_whole(tmp_path, monkeypatch, capsys):
    """`--overwrite` swaps in the new run's folder: no stale figure of the earlier run."""
    import airdrop.reproduce

    out = tmp_path / "r"
    (out / "figures").mkdir(parents=True)
    (out / "figures" / "fig5_5.png").write_text("earlier\n")
    (out / "report.md").write_text("earlier\n")
    seen = {}

    def fake_run(folder, quick=False, progress=None):
        seen["folder"] = folder
        assert (out / "report.md").read_text() == "earlier\n"  # untouched while it runs
        (folder / "report.md").write_text("new\n")
        (folder / "results.json").write_text("{}\n")
        return {"checks": [], "meta": {"seconds": 1.0}}

    monkeypatch.setattr(airdrop.reproduce, "run", fake_run)
    assert run_command(["reproduce", "--out", str(out), "--overwrite"]) == 0
    assert seen["folder"] != out and seen["folder"].parent == tmp_path
    assert sorted(p.name for p in out.iterdir()) == ["report.md", "results.json"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r"]


def test_empty_scenario_file_is_refused(tmp_path, capsys):
    """An empty file used to run a default drop (and `plan` wrote a 5.9 MB plan)."""
    for text in ("", "  \n\t\n"):
        p = tmp_path / "e.toml"
        p.write_text(text)
        line = one_error_line(capsys, run_command(["plan", str(p), "-o",
                                                   str(tmp_path / "e.nc")]))
        assert "scenario file is empty" in line
    assert not (tmp_path / "e.nc").exists()


def test_impacts_csv_has_one_row_per_run(scenario, tmp_path, capsys):
    """`simulate --impacts out.csv` used to write every run three times."""
    import csv

    out = tmp_path / "i.csv"
    assert run_command(["simulate", str(scenario), "--runs", "3", "--impacts", str(out)]) == 0
    with out.open() as f:
        rows = list(csv.DictReader(f))
    assert [r["run"] for r in rows] == ["0", "1", "2"]
    assert {"impact_x_m", "impact_velocity_ms_up"} <= rows[0].keys()
    assert float(rows[0]["impact_velocity_ms_up"]) < 0  # descending at impact


def _commands():
    group = typer.main.get_command(cli.app)
    ctx = typer.Context(group, info_name="airdrop")
    for name in group.list_commands(ctx):
        cmd = group.get_command(ctx, name)
        if hasattr(cmd, "list_commands"):  # airdrop wind ...
            sub = typer.Context(cmd, info_name=name, parent=ctx)
            yield from (([name, n], cmd.get_command(sub, n)) for n in cmd.list_commands(sub))
        yield [name], cmd


@pytest.mark.parametrize("path, cmd", list(_commands()), ids=lambda v: " ".join(v)
                         if isinstance(v, list) else "")
def test_help_shows_every_bracketed_text(path, cmd, capsys):
    """rich markup used to swallow "[planner]", "[montecarlo]" and units such as "[m]"."""
    texts = [cmd.help or ""] + [getattr(p, "help", None) or "" for p in cmd.params]
    brackets = {b for t in texts for b in re.findall(r"\[[^\[\]]+\]", t)}
    assert run_command(path + ["--help"]) == 0
    shown = "".join(capsys.readouterr().out.split())
    for b in brackets:
        assert "".join(b.split()) in shown, b


def test_plan_and_montecarlo_help_name_their_sections(capsys):
    run_command(["plan", "--help"])
    assert "with a [planner] section" in capsys.readouterr().out
    run_command(["montecarlo", "--help"])
    assert "[planner] and [montecarlo] sections" in " ".join(capsys.readouterr().out.split())


def test_ctrl_c_while_the_command_line_is_still_importing(monkeypatch, capsys):
    """The console script's wrapper (airdrop._entry) turns a Ctrl-C during the imports of the
    first seconds into ``interrupted`` and status 130, not a traceback."""
    import types

    import airdrop._entry as entry

    class Interrupted(types.ModuleType):
        def __getattr__(self, name):
            raise KeyboardInterrupt

    monkeypatch.setitem(sys.modules, "airdrop.cli", Interrupted("airdrop.cli"))
    with pytest.raises(SystemExit) as exc:
        entry.main([])
    assert exc.value.code == 130
    assert capsys.readouterr().err == "interrupted\n"
