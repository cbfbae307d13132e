"""`airdrop demo` on the bundled real dropsonde profile, end to end: one drop, its dispersion,
then the planner and the Monte Carlo comparison of the fixed and the optimized transition."""

import json
import subprocess
import sys

import numpy as np
import pytest

from airdrop.scenario import resolve_path
from airdrop.wind import WindProfile

RUNS = 100  # as .ci/run; the default is 500


def test_bundled_profile_is_the_p3_dropsonde():
    p = WindProfile.read_csv(resolve_path("bundled:p3_dropsonde_20200117.csv", None))
    # ../shared/data/README.md: the sonde fell from 6,794 m with winds of 1-10 m/s
    assert 6000 < p.altitude_m[-1] < 6800
    speed = np.hypot(p.velocity_ms[0, 0, :, 0], p.velocity_ms[0, 0, :, 1])
    assert 0.5 < speed.min() and speed.max() < 12.0


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    """The command itself, as the README and .ci/run run it (a fresh process, all cores)."""
    out = tmp_path_factory.mktemp("demo") / "airdrop-demo"
    r = subprocess.run([sys.executable, "-m", "airdrop.cli", "demo", "--out", str(out),
                        "--runs", str(RUNS)], capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    return out, r


def test_demo_writes_its_report_and_figures(demo):
    out, r = demo
    for name in ("summary.md", "summary.json", "trajectory.png", "dispersion.png", "history.nc",
                 "impacts.csv", "scenario.toml"):
        assert (out / name).stat().st_size > 0, name
    for name in ("metrics.json", "impacts.csv", "campaign.png", "phi_d.png",
                 "altitude_downrange.png", "summary.md"):
        assert (out / "montecarlo" / name).stat().st_size > 100, name
    report = (out / "summary.md").read_text()
    # the data source, the fixed-vs-optimized table and links to the figures
    for text in ("NOAA WP-3D dropsonde", "pydropsonde", "MIT licence",
                 "| metric | fixed | optimized |", "| 50 % CEP about the target [m] |",
                 "| 90 % CEP about the target [m] |", "| exclusion-zone hits |",
                 "| mean error north [m] |", "| mean error east [m] |",
                 "(montecarlo/campaign.png)", "(montecarlo/phi_d.png)",
                 "(montecarlo/altitude_downrange.png)"):
        assert text in report, text
    assert "optimized" in r.stdout and "50 % CEP [m]" in r.stdout


def test_demo_nominal_drop(demo):
    s = json.loads((demo[0] / "summary.json").read_text())
    # A fixed 750 m deployment happens at the first 10 Hz sensor update at or below 750 m:
    # at ~41 m/s the package falls ~4 m between updates.
    assert 745.0 < s["nominal_transition_altitude_m"] <= 750.0
    # The easterly trade winds of the profile (~8 m/s from the east) carry it west.
    assert s["nominal_impact_east_m"] < -300
    assert s["runs"] == RUNS and s["cep50_about_mean_m"] > 0


def test_optimized_beats_fixed_on_the_same_draws(demo):
    out = demo[0]
    meta = json.loads((out / "montecarlo" / "metrics.json").read_text())
    s = json.loads((out / "summary.json").read_text())
    fixed, opt = meta["metrics"]["fixed"], meta["metrics"]["optimized"]
    assert fixed["runs"] == opt["runs"] == RUNS
    assert s["fixed_cep50_m"] == fixed["cep50_m"] and s["optimized_cep50_m"] == opt["cep50_m"]
    # The release box sits on the CARP, upwind (east) of the target 700 m west of the release.
    assert meta["target_xy_m"] == pytest.approx([0.0, -700.0], abs=5.0)
    assert meta["release_centre_xy_m"][1] > meta["target_xy_m"][1] + 500
    # Seen (seed 2016): 100 runs, CEP50 fixed 211.6 m [95 % bootstrap 183-243], optimized
    # 132.8 m [119-164], ratio 0.63; 500 runs 199.8 m vs 136 m (0.68); 50 runs 0.73.  Even the
    # optimized upper bound is 0.78 of the fixed CEP, so 0.85 leaves room for changes to the
    # optimizer without letting a tie pass.
    assert opt["cep50_m"] < 0.85 * fixed["cep50_m"]
    # The exclusion strip 150-300 m beyond the target: seen 21 of 100 fixed, 0 optimized
    # (95 vs 0-1 of 500).
    assert fixed["exclusion_hits"] >= 8
    assert opt["exclusion_hits"] <= fixed["exclusion_hits"] // 4
