"""The command line: outputs, exit status 2 with one error line for bad input, no traceback."""

import json
import subprocess
import sys

import numpy as np
import pytest

from airdrop.cli import main

SCENARIO = """
name = "cli-test"
[wind]
kind = "constant"
velocity_ms = [0.0, 7.0, 0.0]
[release]
altitude_m = 2000.0
[transition]
altitude_m = 600.0
"""


def run_cli(*args):
    """Run the CLI in a subprocess, as a user would (exit status and streams are real)."""
    return subprocess.run([sys.executable, "-m", "airdrop.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=300)


@pytest.fixture
def scenario(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text(SCENARIO)
    return p


def test_simulate_prints_impact_and_writes_outputs(scenario, tmp_path):
    hist, imp, png = tmp_path / "h.nc", tmp_path / "i.csv", tmp_path / "p.png"
    r = run_cli("simulate", scenario, "--history", hist, "--impacts", imp, "--plot", png)
    assert r.returncode == 0, r.stderr
    assert "cli-test" in r.stdout and "landed" in r.stdout
    import xarray as xr

    with xr.open_dataset(hist) as ds:
        # the last finite row of the history is the ground impact, exactly at altitude 0
        alt = ds.altitude_m.values[0]
        assert alt[~__import__("numpy").isnan(alt)][-1] == 0.0
    assert imp.read_text().splitlines()[0].startswith("run,")
    assert png.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("text, field", [
    ("[vehicle]\nmass_kg = -5\n", "vehicle.mass_kg"),
    ("[vehicle.main]\ndrag_coefficient = 0\nradius_m = 9.75\n", "vehicle.main.drag_coefficient"),
    ("[vehicle.drogue]\ndrag_coefficient = 0.6\nradius_m = -1\n", "vehicle.drogue.radius_m"),
    ("[transition]\naltitude_m = -10\n", "transition.altitude_m"),
    ("[transition]\naltitude_m = 9000\n", "transition.altitude_m"),
    ("[transition]\nsensor_rate_hz = 0\n", "transition.sensor_rate_hz"),
    ("[simulation]\ntime_step_s = 0\n", "simulation.time_step_s"),
    ("[wind]\nkind = \"constant\"\nvelocity_ms = [0, nan, 0]\n", "wind.velocity_ms"),
    ("[wind]\nkind = \"constant\"\nvelocity_ms = [0, inf, 0]\n", "wind.velocity_ms"),
    ("colour = \"red\"\n", "colour"),
    ("[wind]\nspeed = 3\n", "wind.speed"),
    ("[wind\nkind = 1\n", "valid TOML"),
    ("[wind]\nkind = \"profile\"\nfile = \"missing.csv\"\n", "wind.file"),
])
def test_bad_scenarios_exit_2_with_one_line(tmp_path, text, field):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    r = run_cli("simulate", p)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("error: ") and field in lines[0]
    assert "Traceback" not in r.stderr + r.stdout


def test_missing_scenario_file(tmp_path):
    r = run_cli("simulate", tmp_path / "nope.toml")
    assert r.returncode == 2 and "scenario file" in r.stderr and "Traceback" not in r.stderr


def test_bad_output_suffix_writes_nothing(scenario, tmp_path):
    target = tmp_path / "h.txt"
    r = run_cli("simulate", scenario, "--history", target)
    assert r.returncode == 2 and "--history" in r.stderr
    assert not target.exists()


def test_schema_is_json_schema_of_the_scenario():
    r = run_cli("schema")
    assert r.returncode == 0
    s = json.loads(r.stdout)
    assert s["title"] == "Scenario" and {"vehicle", "wind", "release", "transition"} <= set(
        s["properties"])


def test_main_in_process_exits_2(tmp_path, capsys):
    p = tmp_path / "bad.toml"
    p.write_text("[release]\naltitude_m = 0\n")
    with pytest.raises(SystemExit) as e:
        main(["simulate", str(p)])
    assert e.value.code == 2
    assert "release.altitude_m" in capsys.readouterr().err


def test_plan_and_plot_slices(tmp_path):
    sc = tmp_path / "p.toml"
    sc.write_text(SCENARIO + """
[planner]
samples = 4000
z_max_m = 800.0
bins = [30, 30]
[planner.distribution]
components = [{ kind = "gaussian", mean_m = [0.0, 1300.0] }]
exclusions = [{ rectangle_m = [-100.0, 100.0, 1300.0, 1500.0] }]
""")
    out, png, npz = tmp_path / "s.nc", tmp_path / "s.png", tmp_path / "s.npz"
    r = run_cli("plan", sc, "-o", out, "--onboard", npz)
    assert r.returncode == 0, r.stderr
    assert "not converged" in r.stdout and out.stat().st_size > 0
    from airdrop.onboard import SliceTable
    from airdrop.planner import open_slices

    np.testing.assert_array_equal(SliceTable.from_npz(npz).density, open_slices(out).density)
    r = run_cli("plot-slices", out, "-o", png, "--altitude", "800", "--altitude", "300")
    assert r.returncode == 0, r.stderr
    assert png.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("extra, field", [
    ("[planner]\nz_min_m = 1000\n", "planner.z_min_m"),
    ("[planner]\nsamples = 0\n", "planner.samples"),
    ("[planner]\nresolution_m = 0\n", "planner.resolution_m"),
    ("[planner.distribution]\nexclusions = [{ rectangle_m = [-1e5, 1e5, -1e5, 1e5] }]\n",
     "zero everywhere"),
])
def test_plan_bad_input_exit_2(tmp_path, extra, field):
    sc = tmp_path / "p.toml"
    sc.write_text(extra)
    r = run_cli("plan", sc, "-o", tmp_path / "s.nc")
    assert r.returncode == 2, r.stderr
    assert field in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "s.nc").exists()


def test_bvp_compare_quick_prints_the_thesis_tables(tmp_path):
    r = run_cli("bvp-compare", "--quick", "--out", tmp_path / "t.md")
    assert r.returncode == 0, r.stderr
    for table in ("Table 3.1", "Table 3.2", "Table 3.3", "Table 3.4"):
        assert table in r.stdout
    assert (tmp_path / "t.md").read_text().count("| Number Not Converged |") == 4
