"""Bad Python-API input raises :class:`airdrop.InputError` naming the field, in one line.

Each case is a value the thesis's model cannot take: Eq. (2)-(4), (31) need ``m, C_d, R > 0``;
the RK4 integration (Eq. 16-17) a positive step and a sensor period that is a whole number of
steps; the transition altitude ``z_t`` lies between the ground and the release; the wind of
Eq. (18) must be finite and its grid axes increasing.
"""

import numpy as np
import pytest

import airdrop as ad
from airdrop.core.drop import LANDED

REL = ad.Release(0.0, 0.0, 4000.0)
POL = ad.FixedAltitude(625.0)
CALM = ad.ConstantWind()
Z2 = np.zeros((2, 2, 2))


def _sim(**kw):
    return lambda: ad.simulate(REL, POL, CALM, **kw)


BAD = [
    ("vehicle.mass_kg", lambda: ad.Vehicle(mass_kg=-3.0)),
    ("vehicle.mass_kg", lambda: ad.Vehicle(mass_kg=0.0)),
    ("vehicle.mass_kg", lambda: ad.Vehicle(mass_kg=float("nan"))),
    ("canopy.drag_coefficient", lambda: ad.Canopy(0.0, 9.75)),
    ("canopy.drag_coefficient", lambda: ad.Canopy(-1.0, 9.75)),
    ("canopy.radius_m", lambda: ad.Canopy(1.0, 0.0)),
    ("canopy.radius_m", lambda: ad.Canopy(1.0, float("inf"))),
    ("simulation.time_step_s", _sim(time_step_s=0.0)),
    ("simulation.time_step_s", _sim(time_step_s=-0.1)),
    ("simulation.sensor_rate_hz", _sim(sensor_rate_hz=0.0)),
    ("simulation.sensor_rate_hz", _sim(sensor_rate_hz=-10.0)),
    ("simulation.sensor_rate_hz", _sim(sensor_rate_hz=3.0)),  # 1/3 s is not n * 0.1 s
    ("simulation.max_time_s", _sim(max_time_s=-1.0)),
    ("transition.altitude_m", lambda: ad.FixedAltitude(-1.0)),
    ("transition.altitude_m", lambda: ad.simulate(REL, ad.FixedAltitude(4000.1), CALM)),
    ("release.altitude_m", lambda: ad.Release(0.0, 0.0, -5.0)),
    ("release.x_m[0]", lambda: ad.Release(float("nan"), 0.0, 4000.0)),
    ("wind.velocity_ms[0]", lambda: ad.ConstantWind((np.nan, 0.0, 0.0))),
    ("wind.velocity_ms[1]", lambda: ad.ConstantWind((0.0, np.inf, 0.0))),
    ("wind.north_ms[1]", lambda: ad.WindProfile([0.0, 100.0], [1.0, np.nan], [0.0, 0.0])),
    ("wind.up_ms[0]", lambda: ad.WindProfile([0.0, 100.0], [1.0, 1.0], [0.0, 0.0], [-np.inf, 0.0])),
    ("wind.altitude_m[2]", lambda: ad.WindProfile([0.0, 100.0, 50.0], [1.0] * 3, [0.0] * 3)),
    ("wind.east_ms[3]", lambda: ad.GridWind([0, 1], [0, 1], [0, 1], Z2,
                                            np.where(np.arange(8).reshape(2, 2, 2) == 3, np.nan, 0))),
    ("wind.x_m[2]", lambda: ad.GridWind([0.0, 2.0, 1.0], [0, 1], [0, 1], np.zeros((3, 2, 2)),
                                        np.zeros((3, 2, 2)))),
    ("wind.y_m[1]", lambda: ad.GridWind([0, 1], [1.0, 1.0], [0, 1], Z2, Z2)),
    ("wind.altitude_m[1]", lambda: ad.GridWind([0, 1], [0, 1], [500.0, 0.0], Z2, Z2)),
    ("wind.out_of_bounds", lambda: ad.GridWind([0, 1], [0, 1], [0, 1], Z2, Z2,
                                               out_of_bounds="wrap")),
    ("parameters.main_drag_coefficient",
     lambda: ad.Parameters(np.array([1.0, -1.0]), np.ones(2), np.zeros(2))),
    ("runs", lambda: ad.Uncertainty().sample(0)),
]


@pytest.mark.parametrize("field, call", BAD, ids=[f"{f}-{i}" for i, (f, _) in enumerate(BAD)])
def test_bad_input_raises_input_error_naming_the_field(input_error, field, call):
    """Each entry of BAD violates one requirement listed in the module docstring (Eq. 2-4,
    14-18, 21-26, 31; Table B1 quantities)."""
    with input_error(field):
        call()


@pytest.fixture(scope="module")
def small_grid():
    """3D wind on x, y in [-1000, 1000] m, altitude [0, 5000] m, 10 m/s towards the north."""
    axes = ([-1000.0, 1000.0], [-1000.0, 1000.0], [0.0, 5000.0])
    north = np.full((2, 2, 2), 10.0)
    return {mode: ad.GridWind(*axes, north, np.zeros((2, 2, 2)), out_of_bounds=mode)
            for mode in ("error", "clamp")}


def test_release_outside_3d_grid(input_error, small_grid, col):
    """A release point outside the 3D grid is an error in "error" mode; in "clamp" mode the drop
    flies in the edge wind (here uniform, so it drifts 10 m/s north for its whole fall)."""
    outside = ad.Release(2000.0, 0.0, 4000.0)
    with input_error("wind"):
        ad.simulate(outside, POL, small_grid["error"])
    res = ad.simulate(outside, POL, small_grid["clamp"])
    assert col(res, "status")[0] == LANDED
    drift = col(res, "impact_x_m")[0] - 2000.0
    assert drift == pytest.approx(10.0 * col(res, "impact_time_s")[0], rel=1e-9)


def test_drop_leaving_3d_grid_mid_flight(input_error, small_grid):
    """Drifting out of the grid during the descent ("error" mode) raises rather than silently
    holding the edge wind."""
    with input_error("wind") as info:
        ad.simulate(ad.Release(900.0, 0.0, 4000.0), POL, small_grid["error"])
    assert "outside" in str(info.value)


def test_release_above_profile(input_error):
    """A profile ending below the release altitude is an error unless clamped."""
    prof = dict(altitude_m=[0.0, 3500.0], north_ms=[1.0, 2.0], east_ms=[0.0, 0.0])
    with input_error("wind"):
        ad.simulate(REL, POL, ad.WindProfile(**prof))
    ad.simulate(REL, POL, ad.WindProfile(**prof, out_of_bounds="clamp"))


@pytest.mark.parametrize("text, field", [
    ("altitude_m,foo\n0,1\n", "w.csv: columns"),
    ("height,north_ms,east_ms\n0,1,2\n", "w.csv: columns"),
    ("altitude_m,north_ms,east_ms\n0,1,abc\n", "w.csv:east_ms"),
    ("altitude_m,north_ms,east_ms\n0,1\n", "w.csv:east_ms"),  # short row
    ("", "wind.file"),
    ("altitude_m,north_ms,east_ms\n", "wind.file"),  # header only
    ("altitude_m,north_ms,east_ms\n0,1,2\n0,3,4\n", "wind.altitude_m[1]"),  # repeated level
    ("altitude_m,speed_ms,direction_deg\n0,5,nan\n", "wind.north_ms[0]"),
    # found by tests/unit/test_cli_fuzz.py: a TypeError (sorting the key None) before
    ("altitude_m,north_ms\n0,0,0\n", "w.csv: data row 1"),
], ids=["no-wind-columns", "no-altitude", "non-numeric", "short-row", "empty", "header-only",
        "repeated-level", "nan", "long-row"])
def test_read_csv_bad_files(input_error, tmp_path, text, field):
    """Wind-stick data (Chapter 2, "wind stick data") from a CSV: bad layouts name the column
    or the file; a NaN or a repeated level names the array entry."""
    path = tmp_path / "w.csv"
    path.write_text(text)
    with input_error(field):
        ad.WindProfile.read_csv(path)


def test_read_csv_missing_file(input_error, tmp_path):
    """A wind-stick file that does not exist names ``wind.file``."""
    with input_error("wind.file"):
        ad.WindProfile.read_csv(tmp_path / "missing.csv")
