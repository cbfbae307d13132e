"""The thesis's BVP solvers (SSM, MSSM; Chapter 3, Tables 3.1-3.4) against each other and the
fast solver, on the three winds of :mod:`airdrop.planner.bvp_compare`."""

import numpy as np
import pytest

import airdrop
from airdrop.planner import bvp_compare as bc
from airdrop.planner import bvp_thesis as bt
from airdrop.planner.bvp import solve_fast
from airdrop.reproduce.thesis import BVP_TABLES

N = 60
TOP = bc.TOP_ALTITUDE_M
WINDS = ("constant", "stick", "field3d")


@pytest.fixture(scope="module")
def samples():
    return bc.comparison_samples(N, seed=11)


@pytest.fixture(scope="module")
def winds():
    return bc.comparison_winds()


@pytest.fixture(scope="module")
def solved(samples, winds):
    """``{(wind, solver, tol): BVPResult}``, computed on demand once per module."""
    cache = {}
    solvers = {"ssm": bt.solve_ssm, "mssm": bt.solve_mssm, "fast": solve_fast}

    def get(wind, solver, tol=None):
        if solver == "fast" and tol == 1e-3:  # its default
            tol = None
        key = (wind, solver, tol)
        if key not in cache:
            kw = {} if tol is None else {"tol_m": tol}
            cache[key] = solvers[solver](samples.impact_xy, samples.parameters, winds[wind],
                                         TOP, **kw)
        return cache[key]

    return get


def _shooter(samples, wind):
    return bt._Shooter(samples.impact_xy, samples.parameters, wind, TOP, airdrop.Vehicle(),
                       airdrop.ThesisAtmosphere(), 4.0, bt.BOUND_TOP_M, bt.BOUND_GROUND_M)


@pytest.mark.parametrize("wname", WINDS)
def test_shooting_kernel_is_descend_main(samples, winds, wname):
    """To the ground, the shooting kernel integrates exactly what descend_main integrates: both
    take the tables and wind of airdrop.descent.main_tables and evaluate the same wind look-up
    (core.wind_interp.winds_on_half_level) and RK4 stage (core.altitude_rk4), so the numbers are
    equal to the bit (issue 17), not only close."""
    wind = winds[wname]
    start = bt.coarse_guess(samples.impact_xy, samples.parameters, wind, TOP)
    sh = _shooter(samples, wind)
    out = sh.run(np.arange(N), start, sh.nsteps, False)
    d = airdrop.descend_main(start[:, 0], start[:, 1], TOP, wind, parameters=samples.parameters,
                             on_outside="flag")
    assert (out[:, bt.kernel.STATUS] == 0).all() and (d.status == 0).all()
    np.testing.assert_array_equal(out[:, :2], d.impact_xy)
    np.testing.assert_array_equal(out[:, bt.kernel.SLE], d.liouville_integral)
    np.testing.assert_array_equal(out[:, bt.kernel.T], d.impact_time_s)
    np.testing.assert_array_equal(out[:, bt.kernel.VX:bt.kernel.VH + 1], d.impact_velocity_ms)


def test_shooting_kernel_stops_at_levels_and_first_violation(samples, winds):
    wind = winds["field3d"]
    start = bt.coarse_guess(samples.impact_xy, samples.parameters, wind, TOP)
    sh = _shooter(samples, wind)
    d = airdrop.descend_main(start[:, 0], start[:, 1], TOP, wind, parameters=samples.parameters,
                             record_path=True)
    stop = np.arange(N) * 4 % (sh.nsteps + 1)
    out = sh.run(np.arange(N), start, stop, False)
    assert (out[:, bt.kernel.LEVEL] == stop).all()
    np.testing.assert_array_equal(out[:, :2], d.path[np.arange(N), stop, :2])
    # bounds around a reference 100 m off the impact: the first level (above the ground) where
    # the path leaves them is where the kernel stops
    ref = d.path[:, -1, :2] + 100.0
    sh.tgt = ref
    out = sh.run(np.arange(N), start, sh.nsteps, True)
    dev = np.abs(d.path[:, :, :2] - ref[:, None, :]).max(axis=2)[:, :-1]
    outside = dev > sh.bound_half[None, :-1]
    first = np.where(outside.any(axis=1), outside.argmax(axis=1), sh.nsteps)
    assert outside.any(axis=1).all()  # the bound is 60 m at the lowest checked level (4 m)
    assert (out[:, bt.kernel.LEVEL] == first).all()
    assert (out[:, bt.kernel.STATUS] == bt.kernel.OUT_OF_BOUNDS).all()


@pytest.mark.parametrize("wname", ["constant", "stick"])
def test_ssm_needs_the_thesis_iterations(solved, wname):
    """Tables 3.1/3.2: 8.78 and 8 SSM iterations with lambda_0 = 0.3 (tolerance 1 m).

    On winds that only translate trajectories the miss shrinks by (1 - lambda) per shot; from
    the coarse guess (~20 m short) that takes 8-9 shots."""
    r = solved(wname, "ssm")
    assert r.converged.all()
    assert 6 <= r.iterations.mean() <= 12
    assert r.miss_m.max() < 1.0


def test_ssm_is_the_damped_zeroth_order_iteration(samples, winds, solved):
    """On constant wind the impact map is a translation, so the SSM's shot count follows from
    the first miss and the lambda sequence 0.3, 0.3*1.05, ... (error always decreasing)."""
    r = solved("constant", "ssm")
    exact = solved("constant", "mssm").start_xy
    guess = bt.coarse_guess(samples.impact_xy, samples.parameters, winds["constant"], TOP)
    predicted = []
    for d in np.hypot(*(guess - exact).T):
        k, lam = 1, 0.3
        while not d * d < 1.0:
            if k > 1:
                lam = min(lam * 1.05, 2.0)
            d *= 1.0 - lam
            k += 1
        predicted.append(k)
    assert (np.array(predicted) == r.iterations).mean() > 0.95


@pytest.mark.parametrize("wname", ["constant", "stick"])
@pytest.mark.parametrize("solver", ["mssm", "fast"])
def test_mssm_and_fast_need_two_iterations(solved, wname, solver):
    """Tables 3.1/3.2: the MSSM (and an ideal solver) converge in 2 iterations, ~0 m miss."""
    r = solved(wname, solver)
    assert r.converged.all()
    assert r.iterations.max() <= 2
    assert r.miss_m.max() < 0.01


@pytest.mark.parametrize("solver", ["ssm", "mssm", "fast"])
def test_all_solvers_converge_on_the_3d_field(solved, solver):
    r = solved("field3d", solver)
    assert r.converged.mean() >= 0.9
    assert not r.left_wind.any()
    assert (r.miss_m[r.converged] <= (1.0 if solver != "fast" else 1e-3)).all()


def test_mssm_without_bounds_on_the_3d_field(samples, winds, solved):
    """Table 3.4: without bounds only the final (ground) correction runs."""
    r = bt.solve_mssm(samples.impact_xy, samples.parameters, winds["field3d"], TOP, bounds=False)
    assert r.solver == "mssm-nobounds"
    assert r.converged.mean() >= 0.9
    assert r.iterations.min() >= 2
    # the bounded MSSM fires extra shots where a shot leaves the bounds
    assert solved("field3d", "mssm").iterations.mean() >= r.iterations.mean()


def test_mssm_from_a_poor_guess_corrects_at_the_violation(samples, winds):
    """Started at the targets (~1 km off), every first shot leaves the 10 km -> 20 m bounds;
    the corrections at z_violate then lead to a shot that stays in bounds."""
    wind = winds["constant"]
    r = bt.solve_mssm(samples.impact_xy, samples.parameters, wind, TOP,
                      initial_xy=samples.impact_xy)
    assert r.converged.all()
    assert r.iterations.min() > 2
    assert r.miss_m.max() < 1e-6  # exact Newton steps on a translation


def test_mssm_final_correction_switches_to_zeroth_order_after_ten(samples, winds):
    """A tolerance below rounding cannot be met: the final correction runs 10 Newton steps
    (4 Jacobian descents each), then zeroth-order steps until 50 iterations in all."""
    idx = np.arange(6)
    r = bt.solve_mssm(samples.impact_xy[idx], samples.parameters.take(idx), winds["constant"],
                      TOP, tol_m=1e-300)
    assert ((r.converged & (r.iterations <= 3)) | (~r.converged & (r.iterations == 50))).all()
    i = int(np.flatnonzero(~r.converged)[0])
    one = bt.solve_mssm(samples.impact_xy[[i]], samples.parameters.take([i]), winds["constant"],
                        TOP, tol_m=1e-300)
    assert one.iterations[0] == 50 and not one.converged[0]
    # 1 shot + 10 x (4 Jacobian + 1) + 39 zeroth-order corrections + 1 verification
    assert one.evaluations == 1 + 10 * 5 + 39 + 1
    assert one.miss_m[0] < 1e-9


@pytest.mark.parametrize("wname", WINDS)
def test_start_points_agree(solved, wname):
    rs = [solved(wname, s, 1e-3) for s in ("ssm", "mssm", "fast")]
    ok = rs[0].converged & rs[1].converged & rs[2].converged
    assert ok.mean() >= 0.8
    for a in range(3):
        for b in range(a + 1, 3):
            assert np.abs(rs[a].start_xy[ok] - rs[b].start_xy[ok]).max() < 0.05
    np.testing.assert_allclose(rs[0].liouville_integral[ok], rs[1].liouville_integral[ok],
                               rtol=1e-4)


def test_result_fields(samples, winds, solved):
    r = solved("field3d", "mssm")
    assert r.solver == "mssm" and solved("field3d", "ssm").solver == "ssm"
    assert r.start_xy.shape == (N, 2) and r.iterations.dtype.kind == "i"
    assert r.iterations.max() <= 50
    assert r.evaluations > 5 * N  # shots, Jacobians (4 each), corrections, verification
    d = airdrop.descend_main(r.start_xy[:, 0], r.start_xy[:, 1], TOP, winds["field3d"],
                             parameters=samples.parameters)
    np.testing.assert_allclose(r.liouville_integral, d.liouville_integral, rtol=1e-12)
    np.testing.assert_allclose(r.miss_m, np.hypot(*(d.impact_xy - samples.impact_xy).T),
                               atol=1e-9)
    assert set(r.summary()) == {"runs", "not_converged", "mean_iterations", "mean_miss_m",
                                "seconds_per_solve"}


@pytest.mark.parametrize("solver", [bt.solve_ssm, bt.solve_mssm])
def test_deterministic(samples, winds, solver):
    idx = np.arange(0, N, 3)
    args = (samples.impact_xy[idx], samples.parameters.take(idx), winds["field3d"], TOP)
    a, b = solver(*args), solver(*args)
    for k in ("start_xy", "converged", "iterations", "miss_m", "liouville_integral", "left_wind"):
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k))
    assert a.evaluations == b.evaluations
    # a sample's result does not depend on the batch it is solved in
    one = solver(samples.impact_xy[idx[:1]], samples.parameters.take(idx[:1]), winds["field3d"],
                 TOP)
    np.testing.assert_array_equal(one.start_xy[0], a.start_xy[0])
    assert one.iterations[0] == a.iterations[0]


def test_bad_input(samples, winds, input_error):
    with input_error("parameters"):
        bt.solve_ssm(samples.impact_xy[:3], samples.parameters, winds["constant"], TOP)
    with input_error("tol_m"):
        bt.solve_mssm(samples.impact_xy, samples.parameters, winds["constant"], TOP, tol_m=0)


def test_compare_tables(winds):
    coarse = dict(winds, field3d=bc.analytic_field(spacing_m=500.0))
    res = bc.compare(n=6, winds=coarse)
    assert set(res) == set(WINDS)
    assert set(res["field3d"]) == {"ssm", "mssm", "fast", "mssm_nobounds"}
    text = bc.format_tables(res, BVP_TABLES)
    for t in ("Table 3.1", "Table 3.2", "Table 3.3", "Table 3.4", "8.78", "13.17", "4.18"):
        assert t in text
    # the library's tables alone: our columns, no thesis numbers
    ours = bc.format_tables(res)
    assert "Table 3.4" in ours and "(thesis)" not in ours and "13.17" not in ours
    assert ours.count("| Number Not Converged |") == 4
