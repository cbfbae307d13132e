"""The demo on the bundled real dropsonde profile, end to end."""

import numpy as np

from airdrop.demo import run_demo
from airdrop.scenario import resolve_path
from airdrop.wind import WindProfile


def test_bundled_profile_is_the_p3_dropsonde():
    p = WindProfile.read_csv(resolve_path("bundled:p3_dropsonde_20200117.csv", None))
    # ../shared/data/README.md: the sonde fell from 6,794 m with winds of 1-10 m/s
    assert 6000 < p.altitude_m[-1] < 6800
    speed = np.hypot(p.velocity_ms[0, 0, :, 0], p.velocity_ms[0, 0, :, 1])
    assert 0.5 < speed.min() and speed.max() < 12.0


def test_demo_writes_its_outputs(tmp_path):
    s = run_demo(tmp_path, runs=50)
    for name in ("summary.md", "trajectory.png", "dispersion.png", "history.nc", "impacts.csv",
                 "scenario.toml"):
        assert (tmp_path / name).stat().st_size > 0, name
    # A fixed 625 m transition deploys at the first 10 Hz sensor update at or below 625 m:
    # at ~41 m/s the package falls ~4 m between updates.
    assert 620.0 < s["nominal_transition_altitude_m"] <= 625.0
    # The easterly trade winds of the profile (~8 m/s from the east) carry it west.
    assert s["nominal_impact_east_m"] < -300
    assert s["runs"] == 50 and s["cep50_about_mean_m"] > 0
