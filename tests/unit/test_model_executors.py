"""The drop model's settings object (airdrop.model) and the executor contract (airdrop.executors).

``simulate`` with keyword arguments and ``fly`` with the equivalent DropModel are one code path,
so their numbers must be identical to the bit; the serial and process-pool executors must give
``fn(shared, item)`` in item order, as the Dask executor does (tests/integration/test_cluster.py).
"""

import operator

import numpy as np
import pytest

import airdrop as ad
from airdrop.executors import ProcessExecutor, SerialExecutor, local_executor
from airdrop.model import DropModel
from airdrop.simulate import fly


def test_drop_model_validates_once_with_the_scenario_field_names():
    with pytest.raises(ad.InputError, match="simulation.time_step_s"):
        DropModel(time_step_s=0.0)
    # a 3 Hz policy period (0.333 s) is not a whole number of 0.1 s steps
    with pytest.raises(ad.InputError, match="simulation.sensor_rate_hz"):
        DropModel(sensor_rate_hz=3.0)
    m = DropModel(time_step_s=0.05, sensor_rate_hz=4.0)
    assert m.steps_per_update == 5 and m.update_interval_s == 0.25
    assert m.z_inf_m is None and m.replace(z_inf_m=128.0).z_inf_m == 128.0
    assert DropModel(vehicle=None, atmosphere=None) == DropModel()


def test_fly_with_a_model_equals_simulate_with_keywords():
    vehicle = ad.Vehicle(mass_kg=900.0)
    release = ad.Release(np.array([0.0, 50.0]), np.array([0.0, -30.0]), 2500.0)
    wind = ad.ConstantWind((1.0, 6.0, 0.0))
    a = ad.simulate(release, ad.FixedAltitude(700.0), wind, vehicle, time_step_s=0.05,
                    sensor_rate_hz=4.0)
    b = fly(release, ad.FixedAltitude(700.0), wind,
            DropModel(vehicle, time_step_s=0.05, sensor_rate_hz=4.0))
    for var in ("impact_x_m", "impact_y_m", "impact_time_s", "transition_altitude_m"):
        np.testing.assert_array_equal(a.impacts[var].values, b.impacts[var].values)
    assert b.impacts.attrs["time_step_s"] == 0.05 and b.impacts.attrs["sensor_rate_hz"] == 4.0


def test_executors_give_every_result_in_item_order():
    items = [5, 1, 4, 2, 3]
    want = [operator.add(10, i) for i in items]
    assert list(SerialExecutor().map(operator.add, items, 10)) == want
    assert list(ProcessExecutor(2).map(operator.add, items, 10)) == want
    assert list(SerialExecutor().map(operator.add, items, 10, keep=True)) == [(w, w) for w in want]
    assert list(ProcessExecutor(2).map(operator.add, [], 10)) == []


def test_a_task_error_reaches_the_caller():
    with pytest.raises(TypeError):
        list(ProcessExecutor(2).map(operator.add, [1, "x"], 10))


def test_local_executor_and_bad_workers():
    assert isinstance(local_executor(1, 10), SerialExecutor)
    assert isinstance(local_executor(2, 1), SerialExecutor)      # one task: no pool
    assert isinstance(local_executor(2, 10), ProcessExecutor)
    for bad in (0, -1, True):
        with pytest.raises(ad.InputError, match="montecarlo.workers"):
            ProcessExecutor(bad)
