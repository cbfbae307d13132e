"""``airdrop montecarlo``: a scenario's closed-loop study end to end, its files, and bad input
(exit status 2, one error line, nothing written)."""

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

SCENARIO = """
name = "mc-test"
[wind]
kind = "constant"
velocity_ms = [0.0, 7.0, 0.0]
[release]
altitude_m = 3000.0
[transition]
altitude_m = 625.0
[planner]
samples = 20000
[planner.distribution]
components = [{ kind = "gaussian", mean_m = [0.0, 1300.0] }]
exclusions = [{ rectangle_m = [-400.0, 400.0, 1450.0, 1600.0] }]
[montecarlo]
runs = 12
seed = 4
workers = 1
release_area_m = [0.0, 340.0]
perturb = ["main_drag_coefficient", "wind_magnitude_scale"]
policies = ["fixed", "optimized", "no_uncertainty"]
regions = { core = { rectangle_m = [-100.0, 100.0, 1200.0, 1400.0] } }
roads_m = [[[-1000.0, 1300.0], [1000.0, 1300.0]]]
[site]
latitude_deg = 32.85
longitude_deg = -114.4
"""


def run_cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "airdrop.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=600, cwd=cwd)


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    d = tmp_path_factory.mktemp("mc")
    (d / "s.toml").write_text(SCENARIO)
    r = run_cli("montecarlo", d / "s.toml", "-o", d / "out")
    return d, r


def test_writes_every_file_and_the_numbers_agree(study):
    d, r = study
    assert r.returncode == 0, r.stderr
    out = d / "out"
    for name in ("metrics.json", "impacts.csv", "impacts.geojson", "campaign.png",
                 "altitude_downrange.png", "phi_d.png", "summary.md"):
        assert (out / name).stat().st_size > 100, name
    meta = json.loads((out / "metrics.json").read_text())
    assert set(meta["metrics"]) == {"fixed", "optimized", "no_uncertainty"}
    with (out / "impacts.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 3 * 12
    # the CEP in metrics.json is the target-centred quantile of the CSV's impacts
    for name, m in meta["metrics"].items():
        xy = np.array([[float(r["impact_x_m"]), float(r["impact_y_m"])] for r in rows
                       if r["policy"] == name])
        t = np.array(meta["target_xy_m"])
        assert m["cep50_m"] == pytest.approx(np.percentile(np.hypot(*(xy - t).T), 50), rel=1e-9)
        assert {"exclusion_hits", "fraction_core", "road_median_m"} <= set(m)
    # every policy flew the same releases and parameters
    by = {n: [(r["release_x_m"], r["release_y_m"], r["main_drag_coefficient"]) for r in rows
              if r["policy"] == n] for n in meta["metrics"]}
    assert by["fixed"] == by["optimized"] == by["no_uncertainty"]
    # the release box is centred on the CARP, upwind of the target
    assert meta["release_centre_xy_m"][1] < meta["target_xy_m"][1] - 500
    assert meta["target_xy_m"] == pytest.approx([0.0, 1300.0], abs=5.0)
    geo = json.loads((out / "impacts.geojson").read_text())
    assert geo["type"] == "FeatureCollection"
    assert "mc-test" in (out / "summary.md").read_text()


def test_same_seed_same_numbers_with_two_workers(study, tmp_path):
    d, r = study
    assert r.returncode == 0, r.stderr
    r2 = run_cli("montecarlo", d / "s.toml", "-o", tmp_path / "out2", "--workers", "2",
                 "--no-figures")
    assert r2.returncode == 0, r2.stderr
    a = json.loads((d / "out" / "metrics.json").read_text())["metrics"]
    b = json.loads((tmp_path / "out2" / "metrics.json").read_text())["metrics"]
    assert a == b


def test_rerun_is_refused_and_overwrite_replaces_the_folder_whole(study, tmp_path):
    """A rerun used to replace the study's files one by one (a --no-figures rerun kept the old
    figures beside the new metrics); now it is refused, and --overwrite swaps in a whole new
    folder.  metrics.json's scenario_toml is valid TOML for the same scenario."""
    import shutil
    import tomllib

    from airdrop.scenario import load_scenario, parse_scenario

    d, r = study
    assert r.returncode == 0, r.stderr
    out = tmp_path / "out"
    shutil.copytree(d / "out", out)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert "campaign.png" in before
    r = run_cli("montecarlo", d / "s.toml", "-o", out, "--runs", "3")
    assert r.returncode == 2 and "--overwrite" in r.stderr and "Traceback" not in r.stderr
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    r = run_cli("montecarlo", d / "s.toml", "-o", out, "--runs", "3", "--no-figures",
                "--overwrite")
    assert r.returncode == 0, r.stderr
    names = {p.name for p in out.iterdir()}
    assert not names & {"campaign.png", "phi_d.png", "altitude_downrange.png"}
    meta = json.loads((out / "metrics.json").read_text())
    assert meta["runs"] == 3
    with (out / "impacts.csv").open() as f:
        assert len(list(csv.DictReader(f))) == 3 * 3  # three policies, three runs
    sc = parse_scenario(tomllib.loads(meta["scenario_toml"]))
    expected = load_scenario(d / "s.toml")
    assert sc == expected.model_copy(update={"montecarlo": expected.montecarlo.model_copy(
        update={"runs": 3})})
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no temporary folder left


@pytest.mark.parametrize("edit, field", [
    ("runs = 12", "montecarlo.runs"),
    ("release_area_m = [0.0, 340.0]", "montecarlo.release_area_m"),
    ('policies = ["fixed", "optimized", "no_uncertainty"]', "montecarlo.policies"),
    ("altitude_m = 3000.0", "release.altitude_m"),
])
def test_bad_input_exits_2_with_one_line(tmp_path, edit, field):
    bad = {"runs = 12": "runs = 0",
           "release_area_m = [0.0, 340.0]": "release_area_m = [-1.0, 340.0]",
           'policies = ["fixed", "optimized", "no_uncertainty"]': 'policies = ["fixed", "magic"]',
           "altitude_m = 3000.0": "altitude_m = 1050.0"}[edit]
    p = tmp_path / "s.toml"
    p.write_text(SCENARIO.replace(edit, bad, 1))
    r = run_cli("montecarlo", p, "-o", tmp_path / "out")
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and field in lines[0], r.stderr
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "out" / "metrics.json").exists()


def test_bad_slices_option(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text(SCENARIO)
    r = run_cli("montecarlo", p, "--slices", tmp_path / "x.txt")
    assert r.returncode == 2 and "--slices" in r.stderr
