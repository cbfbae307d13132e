"""``airdrop bench --peers``: the same drop in RocketPy (issue 18), and the extra it needs.

RocketPy (1.13) is an independent trajectory code: its own equations under a parachute (3-DOF
point mass, apparent mass of a hemispheroid), its own integrator (LSODA, rtol 1e-6) and its own
10 Hz trigger sampling.  Built as :func:`airdrop.benchmarks.rocketpy_drop` describes, it flies
airdrop's ``"instant"`` inflation model, so the two impacts must agree.
"""

import math

import numpy as np
import pytest

import airdrop as ad
from airdrop import benchmarks
from airdrop.cli import run_command


def test_peers_without_the_extra_is_one_line_exit_2(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(benchmarks, "PEER_PACKAGES", ("airdrop_no_such_peer_package",))

    def _no_work(**kwargs):
        raise AssertionError("the benchmarks started without the extra")

    monkeypatch.setattr(benchmarks, "run", _no_work)
    assert run_command(["bench", "--out", str(tmp_path / "b.json"), "--peers"]) == 2
    out, err = capsys.readouterr()
    lines = [ln for ln in (out + err).splitlines() if ln.startswith("error:")]
    assert len(lines) == 1, out + err
    assert "--peers" in lines[0] and "airdrop_no_such_peer_package" in lines[0]
    assert "pip install 'airdrop[peers]'" in lines[0] and "Traceback" not in out + err
    assert not (tmp_path / "b.json").exists()


def test_rocketpy_flies_the_instant_drop_to_the_same_impact(col):
    """4,000 m release, main at 625 m on a 10 Hz trigger, constant 7 m/s wind: the main opens
    at the same sample (76.7 s) and the impacts agree within 0.1 m and 0.01 s.  Measured:
    0.012 m and 2e-3 s (RocketPy's LSODA at rtol 1e-6 and airdrop's RK4 at 0.1 s, 4e-3 m
    against solve_ivp in test_instant_inflation; the drop drifts 1,110 m)."""
    pytest.importorskip("rocketpy", reason="the optional extra 'peers' (RocketPy) is not "
                        "installed: pip install 'airdrop[peers]'")
    vehicle = ad.Vehicle(inflation=ad.InflationModel(model="instant"))
    fly, atmosphere = benchmarks.rocketpy_drop(vehicle)
    north, east, t_impact, t_deploy = fly()
    wind = ad.ConstantWind([*benchmarks.PEER_WIND_MS, 0.0])
    res = ad.simulate(ad.Release(0.0, 0.0, benchmarks.PEER_RELEASE_M),
                      ad.FixedAltitude(benchmarks.PEER_TRANSITION_M), wind, vehicle,
                      atmosphere=atmosphere)
    assert col(res, "transition_time_s")[0] == pytest.approx(t_deploy, abs=1e-9)
    assert math.hypot(col(res, "impact_x_m")[0] - north, col(res, "impact_y_m")[0] - east) < 0.1
    assert col(res, "impact_time_s")[0] == pytest.approx(t_impact, abs=0.01)
    # the drift is the wind's: a constant wind from the west carries the package east
    assert abs(north) < 1e-6 and 1000.0 < east < 1200.0
    assert np.isfinite(atmosphere.density(0.0)) and atmosphere.density(0.0) > 1.2
