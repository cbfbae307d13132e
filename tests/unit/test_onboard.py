"""The onboard transition-altitude optimizer (thesis Chapter 3, Eq. 35-36; Chapter 5).

* :class:`SliceTable` interpolation against a hand-built table whose density is linear in x, y
  and z (bilinear + linear interpolation reproduce it exactly), storage, duck-typed construction.
* The quasi-steady predictor against the RK4 reference over 3,000 m of drogue descent, and the
  RK4 reference against :func:`airdrop.simulate`'s drogue phase.
* Safety: z_t* never leaves [z_min, z_max] for any float input (hypothesis, NaN/inf included);
  fallbacks on bad sensors; ``update`` never raises.
* No sliding: along a simulated descent in a steady wind over a Gaussian inverse-cost table the
  decision converges to a fixed z_t*, and the main is deployed at z_t* + z_inf, not at z_min.
* The sampling rule (Eq. 36) re-drawn at each update deploys with density proportional to phi_d,
  and a drop's draws do not depend on the other drops in its batch.
* ``airdrop.onboard`` runs with numpy and the standard library only.
* End to end (slow): planner slices + simulator, fixed 625 m vs optimized transition (Fig. 5.5).
"""

from __future__ import annotations

import ast
import subprocess
import sys
import textwrap
from functools import lru_cache
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import airdrop as ad
from airdrop.onboard import (STATUS_TEXT, DrogueParams, OnboardConfig, OnboardOptimizer,
                             OnboardPolicy, Status, SliceTable, WindColumn, predict_numerical,
                             predict_quasi_steady)
from airdrop.onboard.numerical import drogue_rk4_step

ONBOARD = Path(ad.__file__).parent / "onboard"
WIND_E = 7.0                         # Chapter 5: 7 m/s towards +y (east), uniform with altitude
TARGET = (0.0, 1300.0)
SIGMA = float(np.sqrt(1e5))          # Chapter 5: variance 1e5 m^2
Z_INF = 130.0
INFLATION_S = 5.8


# -- hand-built tables -----------------------------------------------------------------------
def gaussian_table(noise=0.0, seed=0, first_edge=-1520.0):
    """Inverse-cost slices of the Chapter 5 Gaussian: on slice z a Gaussian centred where a steady
    main descent (about 7.4 m/s) in the 7 m/s wind lands on the target (50 m bins; the first
    east edge ``first_edge`` from the centre: -1520 puts a bin centre 5 m from the peak)."""
    alt = np.arange(1000.0, 239.0, -4.0)
    c = TARGET[1] - WIND_E * alt / 7.4
    p = q = 60
    xe = np.repeat(np.linspace(-1500.0, 1500.0, p + 1)[None], alt.size, 0)
    ye = c[:, None] + np.linspace(first_edge, first_edge + 3000.0, q + 1)[None]
    xc = 0.5 * (xe[:, 1:] + xe[:, :-1])
    yc = 0.5 * (ye[:, 1:] + ye[:, :-1])
    d = np.exp(-0.5 * (xc[:, :, None] ** 2 + (yc[:, None, :] - c[:, None, None]) ** 2)
               / SIGMA ** 2) / (2 * np.pi * SIGMA ** 2)
    if noise:
        d = d * np.exp(noise * np.random.default_rng(seed).standard_normal(d.shape))
    return SliceTable(alt, xe, ye, d, "inverse_cost"), c


@lru_cache(maxsize=None)
def _config(selection="argmax", **kw):
    table, _ = gaussian_table()
    return OnboardConfig(table, WindColumn.constant(0.0, WIND_E), selection=selection, **kw)


def _truth_descent(y0, h0=4000.0, dt=0.1, wind=None, drogue=None):
    """Generator of (t, state) of a drogue descent released at rest relative to the air."""
    wind = wind or WindColumn.constant(0.0, WIND_E)
    drogue = drogue or DrogueParams()
    wn, we, _ = wind.at(h0)
    s = np.array([[0.0, y0, h0, float(wn), float(we), 0.0]])
    t = 0.0
    while s[0, 2] > 0:
        yield t, s[0].copy()
        s = drogue_rk4_step(s, dt, wind, drogue)
        t += dt


# -- SliceTable ---------------------------------------------------------------------------------
def _linear_table():
    """Three slices (altitudes descending as the planner writes them) on different uniform grids,
    density ``a + b x + c y`` at the bin centres."""
    alt = np.array([300.0, 200.0, 100.0])
    coef = np.array([[5.0, 0.01, -0.02], [3.0, -0.005, 0.01], [4.0, 0.02, 0.003]])
    xe = np.stack([np.linspace(-100, 100, 5), np.linspace(-80, 120, 5), np.linspace(-50, 150, 5)])
    ye = np.stack([np.linspace(0, 90, 4), np.linspace(-30, 60, 4), np.linspace(10, 100, 4)])
    xc, yc = 0.5 * (xe[:, 1:] + xe[:, :-1]), 0.5 * (ye[:, 1:] + ye[:, :-1])
    d = coef[:, 0, None, None] + coef[:, 1, None, None] * xc[:, :, None] \
        + coef[:, 2, None, None] * yc[:, None, :]
    return SliceTable(alt, xe, ye, d, "distribution"), alt, coef, xc, yc


def test_density_along_matches_hand_built_table():
    table, alt, coef, xc, yc = _linear_table()
    rng = np.random.default_rng(3)
    # points inside every slice's bin-centre box: bilinear reproduces a linear function exactly
    x = rng.uniform(max(xc[:, 0]), min(xc[:, -1]), 500)
    y = rng.uniform(max(yc[:, 0]), min(yc[:, -1]), 500)
    z = rng.uniform(100.0, 300.0, 500)
    f = lambda i: coef[i, 0] + coef[i, 1] * x + coef[i, 2] * y  # noqa: E731
    lo = np.where(z >= 200.0, 1, 2)                # slice below (index in the descending list)
    hi = lo - 1
    w = (z - alt[lo]) / (alt[hi] - alt[lo])
    expect = (1 - w) * np.choose(lo, [f(0), f(1), f(2)]) + w * np.choose(hi, [f(0), f(1), f(2)])
    np.testing.assert_allclose(table.density_along(x, y, z), expect, rtol=1e-12)
    # exactly on a slice: that slice's value; broadcasting of a scalar altitude
    np.testing.assert_allclose(table.density_along(x, y, 200.0), f(1), rtol=1e-12)
    # between the outermost bin centre and the edge: the edge bins' values are held
    xin = np.array([-99.0])
    yin = np.array([45.0])
    v_edge = coef[0, 0] + coef[0, 1] * xc[0, 0] + coef[0, 2] * 45.0
    np.testing.assert_allclose(table.density_along(xin, yin, 300.0), v_edge, rtol=1e-12)
    # outside a slice's extent, outside the altitude range and at non-finite points: 0
    assert table.density_along(-101.0, 45.0, 300.0) == 0.0
    assert table.density_along(0.0, 45.0, 300.1) == 0.0
    assert table.density_along(0.0, 45.0, 99.9) == 0.0
    assert np.all(table.density_along([np.nan, 0.0, np.inf], [45.0, np.nan, 45.0],
                                      [200.0, 200.0, -np.inf]) == 0.0)
    assert table.density_along(np.zeros((2, 3)), 45.0, 150.0).shape == (2, 3)


def test_single_bin_and_single_slice_tables():
    t = SliceTable([500.0], [[0.0, 10.0]], [[0.0, 20.0, 40.0]], [[[2.0, 4.0]]])
    np.testing.assert_allclose(t.density_along([5.0, 5.0, 5.0, 5.0], [0.0, 10.0, 20.0, 35.0],
                                               500.0), [2.0, 2.0, 3.0, 4.0])
    assert t.density_along(5.0, 10.0, 504.0) == 0.0


def test_npz_round_trip_and_from_slices(tmp_path):
    table, *_ = _linear_table()
    path = table.to_npz(tmp_path / "slices.npz")
    back = SliceTable.from_npz(path)
    for k in ("altitude_m", "x_edges_m", "y_edges_m", "density"):
        np.testing.assert_array_equal(getattr(back, k), getattr(table, k))
    assert back.purpose == "distribution"
    with np.load(path, allow_pickle=False) as f:
        assert set(f.files) == {"altitude_m", "x_edges_m", "y_edges_m", "density", "purpose",
                                "format_version"}
        assert int(f["format_version"]) == 1
    # the planner's Slices (duck-typed; also a plain namespace)
    from airdrop.planner import Slices

    for obj in (Slices(table.altitude_m, table.x_edges_m, table.y_edges_m, table.density,
                       {"purpose": "distribution", "estimator": "mass"}),
                SimpleNamespace(altitude_m=table.altitude_m, x_edges_m=table.x_edges_m,
                                y_edges_m=table.y_edges_m, density=table.density, attrs={})):
        t2 = SliceTable.from_slices(obj)
        np.testing.assert_array_equal(t2.density, table.density)
    assert SliceTable.from_slices(obj).purpose == "inverse_cost"          # default purpose


@pytest.mark.parametrize("altitudes", ["on_slices", "between", "edges"])
def test_density_fixed_equals_density_along(altitudes):
    """The optimizer's precomputed look-up at fixed altitudes gives density_along exactly."""
    table, _ = gaussian_table()
    z = {"on_slices": 240.0 + 4.0 * np.arange(191), "between": 241.3 + 3.7 * np.arange(200),
         "edges": np.array([230.0, 240.0, 500.0, 1000.0, 1000.5, np.nan])}[altitudes]
    rng = np.random.default_rng(1)
    x = rng.normal(0.0, 1000.0, (7, z.size))
    y = rng.normal(1000.0, 1000.0, (7, z.size))
    x[0, 0], y[1, 1] = 1e9, -1e9                      # off the slices
    fixed = table.fixed(z)
    assert len(fixed.parts) == (2 if altitudes == "between" else 1)
    assert (fixed.inside is None) == (altitudes != "edges")
    np.testing.assert_array_equal(table.density_fixed(x, y, fixed), table.density_along(x, y, z))


@pytest.mark.parametrize("lag", [True, False])
def test_drift_table_fast_paths_match_displacement(wind_case, lag):
    """positions_fixed (precomputed altitudes, exponentials as products along the uniform grid)
    and positions (per-drop altitudes) agree with DriftTable.displacement, also above h0."""
    from airdrop.onboard import DriftTable

    wind = WindColumn.from_wind_field(wind_case("profile").wind)
    table = DriftTable(wind, DrogueParams(), 6002.0, 1.0)
    rng = np.random.default_rng(0)
    n = 40
    h0 = np.concatenate([rng.uniform(370.0, 4000.0, n - 3), [370.0, 800.0, 1130.0]])
    vel = np.stack([rng.normal(0, 3, n), rng.normal(5, 3, n), -rng.uniform(0, 90, n)], 1)
    x0, y0 = rng.uniform(-500, 500, n), rng.uniform(-500, 500, n)
    z = 370.0 + 4.0 * np.arange(191)
    start = table.start(h0)
    for v in (vel, None):
        dx, dy = table.displacement(h0, z[None, :], v, lag)
        x, y = table.positions_fixed(x0, y0, h0, start, table.fixed(z, (2.0, -1.0)), v, lag)
        np.testing.assert_allclose(x, x0[:, None] + dx + 2.0, rtol=0, atol=1e-9)
        np.testing.assert_allclose(y, y0[:, None] + dy - 1.0, rtol=0, atol=1e-9)
        ze = rng.uniform(300.0, 1200.0, (n, 2))
        dx, dy = table.displacement(h0, ze, v, lag)
        x, y = table.positions(x0, y0, h0, start, ze, v, lag)
        np.testing.assert_allclose(x, x0[:, None] + dx, rtol=0, atol=1e-9)
        np.testing.assert_allclose(y, y0[:, None] + dy, rtol=0, atol=1e-9)
    fixed = table.fixed(z)
    xb, yb = table.positions_fixed(x0, y0, h0, start, fixed, vel, lag)
    for i in (0, n - 3, n - 1):                       # one drop (scalar fast paths)
        s = slice(i, i + 1)
        one = table.start(h0[s])
        np.testing.assert_allclose(one, start[s], rtol=1e-15)
        x, y = table.positions_fixed(x0[s], y0[s], h0[s], one, fixed, vel[s], lag)
        np.testing.assert_allclose(x, xb[s], rtol=0, atol=1e-9)
        np.testing.assert_allclose(y, yb[s], rtol=0, atol=1e-9)


@pytest.mark.parametrize("bad", ["nonuniform", "negative", "shape", "nan", "purpose", "alt"])
def test_table_rejects_bad_input(bad):
    table, *_ = _linear_table()
    a, xe, ye, d, p = (np.array(table.altitude_m), np.array(table.x_edges_m),
                       np.array(table.y_edges_m), np.array(table.density), table.purpose)
    if bad == "nonuniform":
        xe[0, 1] += 1.0
    elif bad == "negative":
        d[1, 1, 1] = -1.0
    elif bad == "shape":
        d = d[:, :-1]
    elif bad == "nan":
        d[0, 0, 0] = np.nan
    elif bad == "purpose":
        p = "cost"
    else:
        a[1] = a[0]
    with pytest.raises(ValueError):
        SliceTable(a, xe, ye, d, p)


# -- predictors ----------------------------------------------------------------------------------
@pytest.mark.parametrize("wind_name", ["constant", "profile"])
@pytest.mark.parametrize("start", ["steady", "rest"])
def test_quasi_steady_agrees_with_rk4(wind_case, wind_name, start):
    """Over 3,000 m of drogue descent (4,000 -> 1,000 m) in the validation suite's constant wind
    (8, -5, 0.3) m/s and wind stick (shear and vertical wind), from quasi-steady descent and from
    rest relative to the air: the lag-corrected quasi-steady prediction is within 2 m of RK4."""
    wind = WindColumn.from_wind_field(wind_case(wind_name).wind)
    drogue = DrogueParams()
    wn, we, wu = (float(v) for v in wind.at(4000.0))
    vh = wu - float(drogue.descent_rate(4000.0)) if start == "steady" else 0.0
    state = np.array([100.0, -50.0, 4000.0, wn, we, vh])
    alts = np.arange(1000.0, 4000.0, 25.0)
    ref = predict_numerical(state, wind, drogue, altitudes_m=alts, dt_s=0.05)
    qs = predict_quasi_steady(state, wind, drogue, altitudes_m=alts)
    err = np.hypot(qs.x_m - ref.x_m, qs.y_m - ref.y_m)
    drift = np.hypot(ref.x_m[0] - 100.0, ref.y_m[0] + 50.0)
    assert drift > 300.0
    assert err.max() < 2.0, err.max()
    if wind_name == "constant" and start == "steady":
        plain = predict_quasi_steady(state, wind, drogue, altitudes_m=alts, lag_correction=False)
        assert np.hypot(plain.x_m - ref.x_m, plain.y_m - ref.y_m).max() < 4.0


def test_predictors_default_grid_and_batch():
    wind = WindColumn.constant(1.0, WIND_E)
    s = np.array([0.0, 0.0, 1500.0, 1.0, WIND_E, -40.0])
    tr = predict_quasi_steady(s, wind, z_min_m=240.0, dz_m=4.0)
    assert tr.altitude_m[0] == 1500.0 and tr.altitude_m[-1] == 240.0
    assert abs(tr.x_m[0]) < 1e-9 and np.all(np.diff(tr.y_m) > 0)
    batch = np.stack([s, s + [10.0, 20.0, -300.0, 0, 0, 0]])
    tb = predict_quasi_steady(batch, wind, z_min_m=240.0, dz_m=4.0)
    assert tb.x_m.shape == tb.altitude_m.shape and np.isnan(tb.x_m[1, -1])
    one = predict_quasi_steady(batch[1], wind, altitudes_m=tb.altitude_m[1, :5])
    np.testing.assert_allclose(tb.y_m[1, :5], one.y_m, rtol=1e-12)


def test_numerical_predictor_option_gives_the_same_decision():
    table, _ = gaussian_table()
    wind = WindColumn.constant(0.0, WIND_E)
    vd = float(DrogueParams().descent_rate(1500.0))
    args = (0.0, (0.0, 300.0, 1500.0), (0.0, WIND_E, -vd))
    a = OnboardOptimizer(OnboardConfig(table, wind)).update(*args)
    b = OnboardOptimizer(OnboardConfig(table, wind, predictor="numerical")).update(*args)
    assert a.status == b.status == "ok"
    assert abs(a.transition_altitude_m - b.transition_altitude_m) <= 4.0
    np.testing.assert_allclose(a.phi_d, b.phi_d, rtol=0.02)


def test_rk4_reference_matches_the_simulator(wind_case):
    """predict_numerical integrates the same drogue dynamics as airdrop.simulate's kernel."""
    case = wind_case("profile")
    r = ad.simulate(ad.Release(0.0, 0.0, 4000.0), ad.FixedAltitude(200.0), case.wind,
                    record_history=True)
    h = r.history.isel(run=0)
    keep = np.isfinite(h.altitude_m.values) & (h.phase.values == 0)
    alt, x, y = (h[k].values[keep] for k in ("altitude_m", "x_m", "y_m"))
    state = np.array([h[k].values[0] for k in ("x_m", "y_m", "altitude_m", "vx_ms", "vy_ms",
                                                "vh_ms")])
    levels = np.array([3500.0, 2500.0, 1500.0, 500.0])
    tr = predict_numerical(state, WindColumn.from_wind_field(case.wind), altitudes_m=levels,
                           dt_s=0.1)
    np.testing.assert_allclose(tr.x_m, np.interp(levels, alt[::-1], x[::-1]), atol=0.05)
    np.testing.assert_allclose(tr.y_m, np.interp(levels, alt[::-1], y[::-1]), atol=0.05)


# -- safety --------------------------------------------------------------------------------------
anything = st.floats(allow_nan=True, allow_infinity=True)
plausible = st.floats(-6000.0, 6000.0)
number = st.one_of(anything, plausible, st.sampled_from([0.0, 1e308, -1e-300, 370.0, 1130.0]))
measurement = st.tuples(*([number] * 7))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(updates=st.lists(measurement, min_size=1, max_size=6),
       selection=st.sampled_from(["argmax", "sample"]))
def test_decision_never_leaves_the_window(updates, selection):
    opt = _optimizer(selection)
    opt.reset()
    c = opt.config
    for t, x, y, h, vx, vy, vh in updates:
        latched = opt.last_decision is not None and opt.last_decision.deploy_now
        d = opt.update(t, (x, y, h), (vx, vy, vh))
        assert c.z_min_m <= d.transition_altitude_m <= c.z_max_m
        assert d.deploy_altitude_m == pytest.approx(d.transition_altitude_m + c.z_inf_m)
        assert isinstance(d.deploy_now, bool)
        assert d.status == "ok" or d.status.startswith("fallback: ")
        valid = all(np.isfinite(v) for v in (t, x, y, h, vx, vy, vh)) and \
            c.min_altitude_m <= h <= c.max_altitude_m
        if not valid and not latched:
            assert d.status.startswith("fallback: ")
    assert opt.last_error is None, opt.last_error


@lru_cache(maxsize=None)
def _optimizer(selection):
    return OnboardOptimizer(_config(selection))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(rows=st.lists(st.tuples(*([number] * 6)), min_size=1, max_size=5),
       with_index=st.booleans(), t=number)
def test_policy_never_leaves_the_window(rows, with_index, t):
    pol = OnboardPolicy(_config())
    c = pol.config
    state = np.array(rows, dtype=float)
    idx = np.arange(len(rows)) if with_index else None
    for k in range(2):
        dep = pol.transition_altitude(t if k == 0 else t + 0.1, state, idx)
        assert dep.shape == (len(rows),)
        assert np.all((dep >= c.z_min_m + c.z_inf_m - 1e-9) & (dep <= c.z_max_m + c.z_inf_m))
    assert not pol.warnings or all("could not be matched" in w for w in pol.warnings)


def test_fallbacks_on_bad_sensors():
    c = _config()
    opt = OnboardOptimizer(c)
    d = opt.update(0.0, (0.0, np.nan, 3000.0), (0.0, WIND_E, -45.0))
    assert d.status == STATUS_TEXT[Status.INVALID_SENSORS_DEFAULT]
    assert d.transition_altitude_m == c.default_altitude_m == 625.0
    assert not d.deploy_now
    good = opt.update(0.1, (0.0, 400.0, 3000.0), (0.0, WIND_E, -45.0))
    assert good.status == "ok" and good.phi_d is not None and good.phi_d.max() > 0
    assert good.candidates_m[-1] == c.z_max_m and np.all(np.diff(good.candidates_m) > 0)
    for pos, vel in [((0.0, 400.0, np.inf), (0.0, WIND_E, -45.0)),     # inf altitude
                     ((0.0, 400.0, 5e4), (0.0, WIND_E, -45.0)),        # implausible altitude
                     ((0.0, 400.0, 2990.0), (0.0, WIND_E, -4e3)),      # implausible speed
                     ((0.0, 1e9, 2990.0), (0.0, WIND_E, -45.0)),       # implausible position
                     ((0.0, 400.0), (0.0, WIND_E, -45.0)),             # two numbers
                     ("garbage", None)]:
        d = opt.update(0.2, pos, vel)
        assert d.status == STATUS_TEXT[Status.INVALID_SENSORS_HELD], (pos, vel, d.status)
        assert d.transition_altitude_m == good.transition_altitude_m and not d.deploy_now
    d = opt.update(np.nan, (0.0, 400.0, 2990.0), (0.0, WIND_E, -45.0))
    assert d.status == STATUS_TEXT[Status.INVALID_SENSORS_HELD]
    # a velocity that is bad while the altitude is good still deploys when the altitude says so
    d = opt.update(0.3, (0.0, 400.0, good.deploy_altitude_m - 1.0), (np.nan, 0.0, 0.0))
    assert d.status == STATUS_TEXT[Status.INVALID_SENSORS_HELD] and d.deploy_now
    assert opt.update(0.4, (0, 0, 3000.0), (0, 0, -45.0)) is d        # latched


def test_status_codes_keep_their_values():
    """The codes stored in Engine.last_code and OnboardPolicy.last_status are the Status
    values, 0-7 as before they had names, 8-9 for the terrain floor; each has its text."""
    assert [int(v) for v in Status] == list(range(10))
    assert Status.TERRAIN_FLOOR == 8 and Status.TERRAIN_UNKNOWN == 9
    assert Status.OK == 0 and Status.BELOW_WINDOW == 5 and Status.INTERNAL_ERROR_DEFAULT == 7
    assert set(STATUS_TEXT) == set(Status) and STATUS_TEXT[0] == "ok"
    assert all(STATUS_TEXT[v].startswith("fallback: ") for v in Status if v != Status.OK)


def test_fallbacks_no_density_too_low_and_internal_error(monkeypatch):
    c = _config()
    opt = OnboardOptimizer(c)
    d = opt.update(0.0, (5e4, 400.0, 3000.0), (0.0, WIND_E, -45.0))   # path far from the map
    assert d.status == STATUS_TEXT[Status.NO_DENSITY_DEFAULT]
    assert d.transition_altitude_m == c.default_altitude_m
    opt.reset()
    d = opt.update(0.0, (0.0, 400.0, c.z_min_m + c.z_inf_m - 10.0), (0.0, WIND_E, -7.0))
    assert d.status == STATUS_TEXT[Status.BELOW_WINDOW]
    assert d.deploy_now and d.transition_altitude_m == c.z_min_m
    opt.reset()
    good = opt.update(0.0, (0.0, 400.0, 3000.0), (0.0, WIND_E, -45.0))

    def boom(*a, **k):
        raise RuntimeError("simulated fault")

    monkeypatch.setattr(opt._engine, "_decide", boom)
    d = opt.update(0.1, (0.0, 400.0, 2995.0), (0.0, WIND_E, -45.0))
    assert d.status == STATUS_TEXT[Status.INTERNAL_ERROR_HELD]
    assert d.transition_altitude_m == good.transition_altitude_m
    assert "simulated fault" in opt.last_error


def test_config_validation():
    table, _ = gaussian_table()
    wind = WindColumn.constant(0.0, WIND_E)
    c = OnboardConfig(table, wind)
    assert (c.z_min_m, c.z_max_m, c.z_inf_m, c.selection) == (240.0, 1000.0, 130.0, "argmax")
    dist = SliceTable(table.altitude_m, table.x_edges_m, table.y_edges_m, table.density,
                      "distribution")
    assert OnboardConfig(dist, wind).selection == "sample"
    for kw in (dict(z_min_m=100.0), dict(z_max_m=1200.0), dict(z_min_m=800.0, z_max_m=700.0),
               dict(default_altitude_m=200.0), dict(selection="max"), dict(z_inf_m=np.nan),
               dict(candidate_step_m=0.0), dict(predictor="rbf")):
        with pytest.raises(ValueError):
            OnboardConfig(table, wind, **kw)
    with pytest.raises(ValueError):
        WindColumn([0.0, 0.0], [1.0, 1.0], [2.0, 2.0])


# -- no sliding -------------------------------------------------------------------------------
def _fly(opt, y0):
    """Run the optimizer along a truth RK4 descent at 10 Hz until it says deploy."""
    trace = []
    for t, s in _truth_descent(y0):
        d = opt.update(t, s[:3], s[3:])
        trace.append((s[2], d.transition_altitude_m))
        if d.deploy_now:
            return s, d, np.array(trace)
    raise AssertionError("never deployed")


@pytest.mark.parametrize("y0", [150.0, 350.0])
def test_no_sliding_decision_converges_and_fires(y0):
    """Steady 7 m/s wind, Gaussian inverse-cost slices: the decision converges to one z_t*, the
    main is deployed at z_t* + z_inf (within one 10 Hz update), z_t* is well above z_min, and it
    is the altitude at which the package meets the slice's peak."""
    table, c = gaussian_table()
    opt = OnboardOptimizer(OnboardConfig(table, WindColumn.constant(0.0, WIND_E)))
    s, d, trace = _fly(opt, y0)
    z_star = d.transition_altitude_m
    assert d.status == "ok" and z_star > 300.0
    # deployed at the update nearest z_t* + z_inf: within half an update's fall (<= 2.5 m at
    # 45 m/s and 10 Hz) above it, or one update (4.5 m) below
    assert z_star + Z_INF - 5.0 < s[2] <= z_star + Z_INF + 2.5
    late = trace[trace[:, 0] < z_star + Z_INF + 400.0, 1]
    # held for the last 400 m but for one step when the B-spline refinement starts (within
    # refine_m + z_inf + two updates of the choice, by at most refine_m = 40 m); the last
    # update may only move it up to "now", less than one update's fall (the same deployment)
    held = late[:-1]
    assert np.count_nonzero(np.diff(held)) <= 1 and np.ptp(held) <= 40.0, np.unique(late)
    assert 0.0 <= late[-1] - held[-1] < 4.5, np.unique(late)
    # where the package really meets the peak: its position at z + z_inf plus the inflation drift
    # equals the slice centre c(z)
    path = np.array([state for _, state in _truth_descent(y0)])
    zs = np.arange(240.0, 1000.0, 1.0)
    y_at = np.interp(zs + Z_INF, path[::-1, 2], path[::-1, 1]) + WIND_E * INFLATION_S
    z_opt = zs[np.argmin(np.abs(y_at - np.interp(zs, table.altitude_m[::-1], c[::-1])))]
    assert abs(z_star - z_opt) <= 8.0, (z_star, z_opt)


def _z_opt(table, c, y0):
    """Where the package really meets the slice peak: its position at z + z_inf plus the
    inflation drift equals the slice centre c(z)."""
    path = np.array([state for _, state in _truth_descent(y0)])
    zs = np.arange(240.0, 1000.0, 0.5)
    y_at = np.interp(zs + Z_INF, path[::-1, 2], path[::-1, 1]) + WIND_E * INFLATION_S
    return zs[np.argmin(np.abs(y_at - np.interp(zs, table.altitude_m[::-1], c[::-1])))]


def test_spline_reproduces_linear_fields_and_peaks_between_bin_centres():
    alt = np.array([0.0])
    xe, ye = np.linspace(0, 400, 41)[None], np.linspace(-200, 200, 41)[None]
    xc, yc = 0.5 * (xe[0, 1:] + xe[0, :-1]), 0.5 * (ye[0, 1:] + ye[0, :-1])
    lin = SliceTable(alt, xe, ye, (5.0 + 0.01 * xc[:, None] + 0.02 * yc[None, :])[None])
    x = np.linspace(20, 380, 37)
    y = np.linspace(-180, 180, 37)
    # a quadratic B-spline reproduces linear functions exactly (away from the held edges)
    np.testing.assert_allclose(lin.density_spline(x, y, 0.0), 5.0 + 0.01 * x + 0.02 * y,
                               rtol=1e-12)
    f = np.exp(-0.5 * (((xc[:, None] - 203.7) / 60) ** 2 + ((yc[None, :] + 12.8) / 60) ** 2))
    peak = SliceTable(alt, xe, ye, f[None])
    X, Y = np.meshgrid(np.linspace(180, 230, 501), np.linspace(-40, 10, 501), indexing="ij")
    for fn, tol in ((peak.density_spline, 0.2), (peak.density_along, 5.0)):
        v = fn(X, Y, 0.0)
        i = np.unravel_index(np.argmax(v), v.shape)
        assert abs(X[i] - 203.7) <= tol and abs(Y[i] + 12.8) <= tol, fn.__name__
    v = peak.density_along(X, Y, 0.0)
    i = np.unravel_index(np.argmax(v), v.shape)
    assert (X[i], Y[i]) == (205.0, -15.0)      # bilinear: the bin centre nearest the peak
    assert peak.density_spline(-0.1, 0.0, 0.0) == 0.0 and peak.density_spline(0.1, 0, 0) > 0


def test_refinement_removes_the_bin_quantization_of_a_broad_peak():
    """A bin centre 20 m (0.4 bins) from every slice's peak, raw phi_d (no smoothing over
    altitude): the bilinear arg max opens the main where the package meets that bin centre,
    ~25 m of altitude off; the B-spline refinement opens it where the package meets the peak
    (with or without the smoothing)."""
    table, c = gaussian_table(first_edge=-1545.0)
    wind = WindColumn.constant(0.0, WIND_E)
    z_opt = _z_opt(table, c, 250.0)
    errors = {}
    for refine, smooth in ((0.0, 0.0), (40.0, 0.0), (40.0, 20.0)):
        cfg = OnboardConfig(table, wind, refine_m=refine, smoothing_m=smooth)
        _, d, _ = _fly(OnboardOptimizer(cfg), 250.0)
        errors[refine, smooth] = d.transition_altitude_m - z_opt
    # candidate step 4 m: within one step and a half of the optimum
    assert abs(errors[40.0, 0.0]) <= 6.0 and abs(errors[40.0, 20.0]) <= 6.0, errors
    assert abs(errors[0.0, 0.0]) >= 15.0, errors


def test_no_sliding_with_a_noisy_table():
    """5 % bin noise (the planner's slices are noisy, thesis Fig. 5.4): the held decision still
    fires at its own z_t* + z_inf, well above z_min and near the noise-free optimum."""
    noisy, _ = gaussian_table(noise=0.05, seed=7)
    clean, _ = gaussian_table()
    wind = WindColumn.constant(0.0, WIND_E)
    s, d, trace = _fly(OnboardOptimizer(OnboardConfig(noisy, wind)), 250.0)
    _, d0, _ = _fly(OnboardOptimizer(OnboardConfig(clean, wind)), 250.0)
    assert z_ok(d, s) and abs(d.transition_altitude_m - d0.transition_altitude_m) < 40.0
    late = trace[trace[:, 0] < d.transition_altitude_m + Z_INF + 150.0, 1]
    # held over the last 150 m; the last update may only move it up (a strictly better "now")
    assert np.ptp(late[:-1]) == 0.0 and late[-1] >= late[0], np.unique(late)


def z_ok(d, s):
    return d.status == "ok" and d.transition_altitude_m > 300.0 and \
        d.transition_altitude_m + Z_INF - 5.0 < s[2] <= d.deploy_altitude_m + 2.5


def test_now_is_a_candidate_and_a_passed_decision_fires():
    """A package already past the slices' peak: "now" (h - z_inf) wins and fires at once, rather
    than the highest grid altitude below it being chosen again and again down to z_min.  And a
    held decision whose altitude was passed between updates fires at the next one."""
    table, _ = gaussian_table()
    opt = OnboardOptimizer(OnboardConfig(table, WindColumn.constant(0.0, WIND_E),
                                         smoothing_m=0.0))
    vd = float(DrogueParams().descent_rate(900.0))
    # 500 m short of the slice peak: every lower altitude is worse, so "now" is best
    d = opt.update(0.0, (0.0, 0.0, 900.0), (0.0, WIND_E, -vd))
    assert d.deploy_now and d.transition_altitude_m == pytest.approx(900.0 - Z_INF)
    assert d.phi_d[-1] == d.phi_d.max() and d.candidates_m[-1] == pytest.approx(900.0 - Z_INF)
    opt.reset()
    s0 = np.array([0.0, 400.0, 2000.0, 0.0, WIND_E, -vd])
    z1 = opt.update(0.0, s0[:3], s0[3:]).transition_altitude_m
    h2 = z1 + Z_INF - 20.0                       # the next update comes 20 m too late
    y2 = predict_quasi_steady(s0, opt.config.wind, altitudes_m=[h2]).y_m[0]
    d2 = opt.update(1.0, (0.0, y2, h2), (0.0, WIND_E, -vd))
    assert d2.deploy_now and d2.transition_altitude_m == z1 and d2.status == "ok"


# -- sampling rule ---------------------------------------------------------------------------------
def test_sampling_rule_deploys_with_density_phi_d():
    """Eq. (36) re-drawn at every update: with phi_d three times larger above 600 m than below,
    a batch of descents deploys above 600 m with probability 3*400 / (3*400 + 360)."""
    alt = np.arange(1000.0, 239.0, -4.0)
    level = np.where(alt >= 600.0, 3e-8, 1e-8)
    edges = np.repeat(np.array([[-1e4, 0.0, 1e4]]), alt.size, 0)
    dens = np.repeat(level[:, None, None], 2, 1).repeat(2, 2)
    table = SliceTable(alt, edges, edges, dens, "distribution")
    pol = OnboardPolicy(OnboardConfig(table, WindColumn.constant(0.0, 0.0), seed=5,
                                      smoothing_m=0.0))
    n = 600
    state = np.zeros((n, 6))
    state[:, 2] = 1300.0 + np.random.default_rng(1).uniform(0, 4.2, n)
    state[:, 5] = -42.0
    deployed = np.full(n, np.nan)
    idx = np.arange(n)
    t = 0.0
    while idx.size:
        dep = pol.transition_altitude(t, state[idx], idx)
        now = state[idx, 2] <= dep
        deployed[idx[now]] = state[idx[now], 2]
        idx = idx[~now]
        state[:, 2] -= 4.2
        t += 0.1
    zt = deployed - Z_INF
    assert np.all(zt >= 240.0 - 4.3)
    expect = 3 * 400 / (3 * 400 + 360)
    assert abs(np.mean(zt >= 600.0) - expect) < 0.06           # 3.5 binomial sigma
    # and the shape: a third as many per metre below 600 m as above
    below = np.histogram(zt, bins=[236.0, 420.0, 600.0])[0]
    assert abs(below[0] / below.sum() - 184 / 364) < 0.12


@pytest.mark.parametrize("selection", ["sample", "argmax"])
def test_a_drops_decisions_do_not_depend_on_the_batch(selection):
    """Each drop's draws come from (seed, drop id, its update count): updated alone, in a batch
    with other drops, or in another row order, a drop decides the same (sampling); and arg max,
    whose one-drop path is scalar, agrees with the batch path too."""
    table, _ = gaussian_table(noise=0.05, seed=2)
    if selection == "sample":
        table = SliceTable(table.altitude_m, table.x_edges_m, table.y_edges_m, table.density,
                           "distribution")
    cfg = OnboardConfig(table, WindColumn.constant(0.0, WIND_E), seed=11)
    n, steps = 6, 40
    rng = np.random.default_rng(4)
    state = np.zeros((steps, n, 6))
    state[0, :, 1] = rng.uniform(0.0, 600.0, n)
    state[0, :, 2] = rng.uniform(900.0, 2500.0, n)
    state[0, :, 4] = WIND_E
    state[0, :, 5] = -45.0
    for k in range(1, steps):                      # 45 m/s down, 10 Hz: the "now" band
        state[k] = state[k - 1] + [0.0, 0.7, -4.5, 0.0, 0.0, 0.0]
    ids = np.arange(n)

    def fly(rows):
        pol = OnboardPolicy(cfg)
        for k in range(steps):
            pol.transition_altitude(0.1 * k, state[k, rows], ids[rows])
        return pol.transition_altitudes_m

    batch = fly(ids)
    shuffled = fly(ids[::-1])
    part = fly(ids[[1, 4, 2]])
    np.testing.assert_allclose(shuffled, batch, rtol=0, atol=1e-6)
    np.testing.assert_allclose(part[[1, 4, 2]], batch[[1, 4, 2]], rtol=0, atol=1e-6)
    for i in ids:
        alone = fly(ids[i:i + 1])
        np.testing.assert_allclose(alone[i], batch[i], rtol=0, atol=1e-6)
    opt = OnboardOptimizer(cfg)                    # one drop, id 0
    for k in range(steps):
        d = opt.update(0.1 * k, state[k, 0, :3], state[k, 0, 3:])
    assert d.transition_altitude_m == pytest.approx(batch[0], abs=1e-6)
    if selection == "sample":                      # the draws differ between drops and seeds
        assert np.unique(np.round(batch)).size > 1
        other = OnboardPolicy(OnboardConfig(table, WindColumn.constant(0.0, WIND_E), seed=12))
        for k in range(steps):
            other.transition_altitude(0.1 * k, state[k], ids)
        assert not np.allclose(other.transition_altitudes_m, batch)


# -- the simulator adapter ---------------------------------------------------------------------
class _WithoutIndex:
    """The policy asked without row indices (one package: its one row is drop 0)."""

    static = False

    def __init__(self, policy):
        self.policy = policy

    def transition_altitude(self, time_s, state, index=None):
        return self.policy.transition_altitude(time_s, state)


def test_policy_without_index_flies_rows_as_drops_in_order():
    table, _ = gaussian_table()
    wind = ad.ConstantWind((0.0, WIND_E, 0.0))
    cfg = OnboardConfig(table, WindColumn.from_wind_field(wind))
    rel = ad.Release(0.0, 250.0, 3000.0)                              # one package
    params = ad.Uncertainty(wind_direction_offset_rad=ad.normal(0.0, 0.0)).sample(1, seed=4)
    a = ad.simulate(rel, OnboardPolicy(cfg), wind, parameters=params)
    inner = OnboardPolicy(cfg)
    b = ad.simulate(rel, _WithoutIndex(inner), wind, parameters=params)
    np.testing.assert_array_equal(a.impacts.transition_altitude_m.values,
                                  b.impacts.transition_altitude_m.values)
    assert not inner.warnings
    # re-used for a second run: the earlier time resets it
    c = ad.simulate(rel, _WithoutIndex(inner), wind, parameters=params)
    np.testing.assert_array_equal(a.impacts.impact_y_m.values, c.impacts.impact_y_m.values)
    # a batch without index: rows 0 .. M-1, as with index = arange(M)
    state = np.array([[0.0, 100.0 * i, 2000.0 + 50.0 * i, 0.0, WIND_E, -45.0]
                      for i in range(4)])
    with_index, without = OnboardPolicy(cfg), OnboardPolicy(cfg)
    for k in range(3):
        s = state + [0.0, 0.0, -4.5 * k, 0.0, 0.0, 0.0]
        np.testing.assert_array_equal(with_index.transition_altitude(0.1 * k, s, np.arange(4)),
                                      without.transition_altitude(0.1 * k, s))
    # an index that names no drops is refused, said and flown at the default altitude
    bad = OnboardPolicy(cfg)
    dep = bad.transition_altitude(0.0, state, np.array([0, 1, -2, 3]))
    np.testing.assert_array_equal(dep, cfg.default_altitude_m + cfg.z_inf_m)
    assert len(bad.warnings) == 1 and "index" in bad.warnings[0]


# -- numpy only ----------------------------------------------------------------------------------
def test_onboard_imports_only_numpy_and_the_standard_library():
    stdlib = set(sys.stdlib_module_names)
    for f in ONBOARD.glob("*.py"):
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    assert node.level == 1, f"{f.name}: imports outside airdrop.onboard"
                    continue
                names = [node.module]
            else:
                continue
            for name in names:
                top = name.split(".")[0]
                assert top == "numpy" or top in stdlib or top == "__future__", (f.name, name)


def test_onboard_runs_without_scipy_xarray_numba_or_airdrop():
    """Loaded on its own (as a flight computer would), with scipy, xarray, numba and every other
    airdrop module blocked, it plans a decision; only numpy and the standard library load."""
    code = textwrap.dedent(f"""
        import sys, importlib.util
        import numpy, numpy.random                      # numpy's own (cython) modules
        before = {{m.split(".")[0] for m in sys.modules}}
        for name in ("scipy", "xarray", "numba", "airdrop", "airdrop.core", "netCDF4", "pandas",
                     "matplotlib", "pydantic"):
            sys.modules[name] = None
        root = {str(ONBOARD)!r}
        spec = importlib.util.spec_from_file_location("onboard", root + "/__init__.py",
                                                      submodule_search_locations=[root])
        ob = importlib.util.module_from_spec(spec)
        sys.modules["onboard"] = ob
        spec.loader.exec_module(ob)
        import numpy as np
        alt = np.arange(1000.0, 239.0, -4.0)
        e = np.repeat(np.array([[-1e4, 0.0, 1e4]]), alt.size, 0)
        t = ob.SliceTable(alt, e, e, np.ones((alt.size, 2, 2)) * 1e-8)
        opt = ob.OnboardOptimizer(ob.OnboardConfig(t, ob.WindColumn.constant(0.0, 7.0)))
        d = opt.update(0.0, (0.0, 0.0, 3000.0), (0.0, 7.0, -45.0))
        assert d.status == "ok", d.status
        loaded = {{m.split(".")[0] for m, mod in sys.modules.items() if mod is not None}}
        extra = loaded - before - set(sys.stdlib_module_names) - {{"onboard"}}
        print(sorted(extra))
    """)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "[]", r.stdout


# -- end to end (thesis Fig. 5.5) ------------------------------------------------------------
def _cep50(result):
    return float(np.median(np.hypot(result.impacts.impact_x_m.values - TARGET[0],
                                    result.impacts.impact_y_m.values - TARGET[1])))


@pytest.mark.slow
def test_end_to_end_dispersion_reduction():
    """Chapter 5 "Dispersion Reduction": planner slices for the Gaussian inverse-cost map at
    (0, 1300) m (variance 1e5 m^2), 7 m/s east wind, N = 200,000, z_t in [240, 1000] m; 100 drops
    from 4,000 m at x = 0 and y uniform so that the fixed 625 m transition misses by ~80 m, with
    C_d and wind magnitude perturbed (Appendix B).  Thesis: 50 % CEP 81 m -> 19 m."""
    from airdrop.distributions import Gaussian, ImpactDistribution
    from airdrop.planner import PlannerSettings, plan

    wind = ad.ConstantWind((0.0, WIND_E, 0.0))
    dist = ImpactDistribution([Gaussian(TARGET, ((1e5, 0.0), (0.0, 1e5)))])
    slices = plan(dist, wind, settings=PlannerSettings(samples=200_000, z_min_m=240.0,
                                                        z_max_m=1000.0)).slices
    n = 100
    nominal = ad.simulate(ad.Release(0.0, 0.0, 4000.0), ad.FixedAltitude(625.0), wind)
    centre = TARGET[1] - float(nominal.impacts.impact_y_m.values[0])
    y0 = centre + np.random.default_rng(2).uniform(-170.0, 170.0, n)
    release = ad.Release(np.zeros(n), y0, 4000.0)
    params = ad.Uncertainty(wind_direction_offset_rad=ad.normal(0.0, 0.0)).sample(n, seed=1)
    fixed = ad.simulate(release, ad.FixedAltitude(625.0), wind, parameters=params)
    config = OnboardConfig(SliceTable.from_slices(slices), WindColumn.from_wind_field(wind))
    policy = OnboardPolicy(config)
    opt = ad.simulate(release, policy, wind, parameters=params)
    cep_fixed, cep_opt = _cep50(fixed), _cep50(opt)
    print(f"50% CEP fixed 625 m: {cep_fixed:.1f} m, optimized: {cep_opt:.1f} m")
    assert not opt.warnings and not policy.warnings
    zt = opt.impacts.transition_altitude_m.values - Z_INF
    assert np.all((zt >= 240.0 - 5.0) & (zt <= 1000.0))
    assert 60.0 < cep_fixed < 100.0
    assert cep_opt < 0.45 * cep_fixed
