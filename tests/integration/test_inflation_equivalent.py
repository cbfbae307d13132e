"""The steady-state equivalent of the inflation transient (airdrop.planner.inflation_equivalent)
lands where the simulated transient lands: the compensation the onboard optimizer relies on."""

import numpy as np
import pytest

import airdrop
from airdrop.descent import descend_main
from airdrop.planner import inflation_equivalent

WIND = airdrop.ConstantWind([0.0, 7.0, 0.0])


@pytest.fixture(scope="module")
def equivalent():
    return inflation_equivalent()


@pytest.mark.parametrize("deploy", [400.0, 750.0, 1100.0])
def test_transient_lands_where_its_equivalent_steady_descent_lands(equivalent, deploy):
    z_inf, t_inf = equivalent
    r = airdrop.simulate(airdrop.Release(0.0, 0.0, 4000.0), airdrop.FixedAltitude(deploy), WIND,
                         record_history=True)
    h = r.history.isel(run=0)
    k = int(np.flatnonzero(h.phase.values > 0)[0]) - 1        # last drogue row: the deployment
    d = float(r.impacts.transition_altitude_m.values[0])
    assert h.altitude_m.values[k] == pytest.approx(d, abs=1e-9)
    y_dep = float(h.y_m.values[k])
    steady = descend_main([0.0], [y_dep + 7.0 * t_inf], d - z_inf, WIND, step_m=1.0)
    # calibrated at 750 m; the altitude the transient takes to settle grows by about 2 m from
    # 400 m to 1,100 m (thinner air), i.e. 0.15 s of main descent = 1 m of drift at 7 m/s, so
    # 1.5 m bounds the miss over the window (against 20-40 m of uncompensated inflation drift)
    miss = steady.impact_xy[0, 1] - r.impacts.impact_y_m.values[0]
    assert abs(miss) < (0.1 if deploy == 750.0 else 1.5)


def test_given_z_inf_moves_the_time_to_match(equivalent):
    z_inf, t_inf = equivalent
    assert 120.0 < z_inf < 135.0                              # thesis: about 130 m
    z2, t2 = inflation_equivalent(z_inf_m=z_inf + 10.0)
    # 10 m more of steady descent stands for 10 m / v_main more seconds of drift
    v_main = float(airdrop.vehicle.steady_descent_rate(airdrop.Vehicle().main, 1048.0, 700.0))
    assert z2 == z_inf + 10.0
    assert t2 - t_inf == pytest.approx(10.0 / v_main, rel=0.05)


def test_bad_z_inf():
    with pytest.raises(airdrop.InputError, match="z_inf_m"):
        inflation_equivalent(z_inf_m=-1.0)
