"""Drops onto terrain (issue 19) against independent computations.

* the real Colorado terrain (WPS met_em ``HGT_M``, 2,995-3,267 m at 60 m, read here with xarray)
  against a scipy ``solve_ivp`` reference with a terrain-crossing event on scipy's own bilinear
  interpolant of the same heights (``RegularGridInterpolator``);
* flat terrain at elevation E above a sea-level datum against the flat-ground model with its
  ground (and density) at E;
* a uniform slope against its closed form: in steady descent at constant density the track is a
  straight line, and it meets the plane where the line does.

The reference right-hand side is written from the thesis (Eq. 3, 4, 11-15, 21), as in
``test_against_solve_ivp.py``; the kernel uses RK4 at 0.1 s and a 1 m density table.
"""

import math

import numpy as np
import pytest
import xarray as xr
from scipy.integrate import solve_ivp
from scipy.interpolate import RegularGridInterpolator

import airdrop as ad
from airdrop.core.drop import LANDED, OFF_TERRAIN
from airdrop.core.terrain import TerrainTable, flat_table

G0 = 9.80665
IVP = dict(method="DOP853", rtol=1e-10, atol=1e-8)
#: The issue's requirement.  Measured on the three Colorado drops: 2.4e-5 to 3.3e-5 m (time
#: within 7e-6 s, ground height within 4e-6 m).
IMPACT_TOL_M = 0.5
WIND = (4.0, 3.0, 0.0)          # north, east, up [m s-1]


def _rhs(wind, rho, m, canopy):
    """Eq. (11)-(12) with Eq. (3)-(4); ``canopy(t) -> (C_d, R, dR/dt, k_a)``."""

    def f(t, s):
        x, y, h, vx, vy, vh = s
        wn, we, wu = wind
        cd, r, rdot, ka = canopy(t)
        d = rho(h)
        rx, ry, rh = vx - wn, vy - we, vh - wu
        speed = math.sqrt(rx * rx + ry * ry + rh * rh)
        mt = m + 4.0 / 3.0 * ka * d * math.pi * r ** 3
        c = (d * math.pi * r * r * cd * speed + 8.0 * ka * d * math.pi * r * r * rdot) / (2.0 * mt)
        return [vx, vy, vh, -c * rx, -c * ry, -c * rh - m * G0 / mt]

    return f


def reference_drop(vehicle, rho, ground, s0, t_dep):
    """Drogue to ``t_dep`` -> inflation (Eq. 14-15) -> main to the event h = ground(x, y)."""
    m, dr, mn, inf = vehicle.mass_kg, vehicle.drogue, vehicle.main, vehicle.inflation
    drogue = solve_ivp(_rhs(WIND, rho, m, lambda t: (dr.drag_coefficient, dr.radius_m, 0.0,
                                                     dr.apparent_mass_coefficient)),
                       (0.0, t_dep), s0, **IVP)
    s_dep = drogue.y[:, -1]
    t0 = 0.339 / (0.121 - inf.effective_porosity) * 2.0 * mn.radius_m / math.dist(s_dep[3:], WIND)

    def inflating(t):
        u = (t - t_dep) / t0
        return (mn.drag_coefficient, mn.radius_m * (inf.eta + (1.0 - inf.eta) * u ** 3),
                mn.radius_m * 3.0 * (1.0 - inf.eta) * u ** 2 / t0, mn.apparent_mass_coefficient)

    infl = solve_ivp(_rhs(WIND, rho, m, inflating), (t_dep, t_dep + t0), s_dep, **IVP)

    def hit(t, s):
        return s[2] - ground(s[0], s[1])

    hit.terminal, hit.direction = True, -1
    main = solve_ivp(_rhs(WIND, rho, m, lambda t: (mn.drag_coefficient, mn.radius_m, 0.0,
                                                   mn.apparent_mass_coefficient)),
                     (t_dep + t0, t_dep + t0 + 3600.0), infl.y[:, -1], events=hit, **IVP)
    return main.t_events[0][0], main.y_events[0][0]


@pytest.fixture(scope="module")
def colorado(met_em):
    """The met_em terrain as a TerrainTable: node (i, j) = (south_north, west_east) at 60 m
    (x north, y east in the file's own grid), heights above a datum at the lowest node."""
    with xr.open_dataset(met_em) as ds:
        hgt = ds["HGT_M"].isel(Time=0).values.astype(float)     # [m MSL]
        dx, dy = float(ds.attrs["DY"]), float(ds.attrs["DX"])
    datum = math.floor(hgt.min())
    return datum, TerrainTable(0.0, 0.0, dx, dy, hgt - datum)


@pytest.mark.parametrize("x0, y0, z_t", [(700.0, 800.0, 900.0), (300.0, 1200.0, 700.0),
                                         (1200.0, 200.0, 1100.0)])
def test_colorado_impact_matches_solve_ivp(colorado, vehicle, x0, y0, z_t):
    """Drops onto the real Colorado terrain (landing 155-228 m above its lowest point; flat
    ground at the datum would put them 90-133 m away): impact within 0.5 m of solve_ivp's
    terrain event, on the surface, with the ground elevation reported above the datum and
    above sea level."""
    datum, table = colorado
    nx, ny = table.height_m.shape
    xs, ys = table.x0_m + table.dx_m * np.arange(nx), table.y0_m + table.dy_m * np.arange(ny)
    surface = RegularGridInterpolator((xs, ys), table.height_m, method="linear")
    atm = ad.ThesisAtmosphere(ground_elevation_m=datum)
    h0 = 3000.0
    res = ad.simulate(ad.Release(x0, y0, h0), ad.FixedAltitude(z_t), ad.ConstantWind(WIND),
                      vehicle, atmosphere=atm, terrain=table, record_history=True)
    imp = res.impacts.isel(run=0)
    assert int(imp.status) == LANDED
    t_ref, s_ref = reference_drop(vehicle, lambda h: float(atm.density(h)),
                                  lambda x, y: float(surface([[x, y]])[0]),
                                  [x0, y0, h0, *WIND], float(imp.transition_time_s))
    miss = math.hypot(float(imp.impact_x_m) - s_ref[0], float(imp.impact_y_m) - s_ref[1])
    assert miss < IMPACT_TOL_M
    assert float(imp.impact_time_s) == pytest.approx(t_ref, abs=0.05)
    # the landing is on real relief, well above the datum, and on scipy's surface (1e-6 m)
    g = float(imp.impact_ground_height_m)
    assert g > 100.0
    assert g == pytest.approx(float(surface([[float(imp.impact_x_m), float(imp.impact_y_m)]])[0]),
                              abs=1e-6)
    assert float(imp.impact_ground_elevation_m) == pytest.approx(g + datum, abs=1e-9)
    assert 2995.0 <= float(imp.impact_ground_elevation_m) <= 3268.0
    assert res.impacts.impact_ground_elevation_m.attrs["altitude_reference"] == "mean sea level"
    assert res.impacts.transition_altitude_m.attrs["altitude_reference"] == "datum"
    # the deployment state is the last drogue row of the history: its height above scipy's
    # surface is the reported height above the ground below the package
    h = res.history.isel(run=0)
    ok = np.isfinite(h.time_s.values)
    last_drogue = np.flatnonzero(h.phase.values[ok] == 0)[-1]
    xd, yd, zd = (h[c].values[ok][last_drogue] for c in ("x_m", "y_m", "altitude_m"))
    assert zd == float(imp.transition_altitude_m)
    assert float(imp.transition_height_agl_m) == pytest.approx(
        zd - float(surface([[xd, yd]])[0]), abs=1e-6)
    # the history's ground profile is scipy's surface under the track
    gh = h.ground_height_m.values[ok]
    np.testing.assert_allclose(gh, surface(np.column_stack([h.x_m.values[ok], h.y_m.values[ok]])),
                               atol=1e-6)
    assert h.altitude_m.values[ok][-1] == pytest.approx(gh[-1], abs=1e-9)


def test_flat_terrain_at_elevation_is_the_flat_model_there(vehicle):
    """Flat ground E = 1,500 m above a sea-level datum (release and transition E higher) lands
    where the flat-ground model lands with its ground at E (``ground_elevation_m = E``): the
    same drop in coordinates shifted by E.  Agreement 1e-6 m: only the rounding of the shifted
    altitudes (and of the 1 m density tables' nodes) differs."""
    e = 1500.0
    wind = ad.ConstantWind(WIND)
    on_terrain = ad.simulate(ad.Release([0.0, 50.0], [0.0, -80.0], e + 4000.0),
                             ad.FixedAltitude(e + 625.0), wind, vehicle,
                             atmosphere=ad.ThesisAtmosphere(0.0), terrain=flat_table(e))
    flat = ad.simulate(ad.Release([0.0, 50.0], [0.0, -80.0], 4000.0), ad.FixedAltitude(625.0),
                       wind, vehicle, atmosphere=ad.ThesisAtmosphere(e))
    a, b = on_terrain.impacts, flat.impacts
    np.testing.assert_allclose(a.impact_x_m, b.impact_x_m, atol=1e-6)
    np.testing.assert_allclose(a.impact_y_m, b.impact_y_m, atol=1e-6)
    np.testing.assert_allclose(a.impact_time_s, b.impact_time_s, atol=1e-6)
    np.testing.assert_allclose(a.transition_altitude_m - e, b.transition_altitude_m, atol=1e-6)
    np.testing.assert_allclose(a.impact_ground_height_m, e)
    # the same ground 1,500 m above sea level, however the datum is chosen
    np.testing.assert_allclose(a.impact_ground_elevation_m, e)
    np.testing.assert_allclose(b.impact_ground_elevation_m, e)
    np.testing.assert_allclose(b.impact_ground_height_m, 0.0)
    # and a denser atmosphere would be measurably different (the check can fail)
    sea = ad.simulate(ad.Release(0.0, 0.0, 4000.0), ad.FixedAltitude(625.0), wind, vehicle)
    assert abs(float(sea.impacts.impact_time_s[0]) - float(b.impact_time_s[0])) > 5.0


def test_terrain_none_is_the_flat_table_at_the_datum(vehicle, wind_case):
    """``terrain=None`` and the explicit flat table at the datum take the same path: identical
    numbers, in a wind that varies in x, y and altitude."""
    case = wind_case("grid")
    rel = ad.Release([0.0, 120.0], [0.0, -60.0], 4000.0)
    a = ad.simulate(rel, ad.FixedAltitude(625.0), case.wind, vehicle)
    b = ad.simulate(rel, ad.FixedAltitude(625.0), case.wind, vehicle, terrain=flat_table(0.0))
    for k in ("impact_x_m", "impact_y_m", "impact_time_s", "transition_altitude_m"):
        np.testing.assert_array_equal(a.impacts[k].values, b.impacts[k].values)
    np.testing.assert_array_equal(a.impacts.impact_ground_height_m.values, 0.0)
    np.testing.assert_array_equal(a.impacts.transition_height_agl_m.values,
                                  a.impacts.transition_altitude_m.values)


PLANE = (-40.0, 0.08, -0.05)    # ground = a + b x + c y [m]: 8 % rising north, 5 % falling east


@pytest.mark.parametrize("wind", [(6.0, 2.0, 0.0), (-6.0, -3.0, 0.0), (0.0, 0.0, 0.0)],
                         ids=["uphill", "downhill", "calm"])
def test_uniform_slope_against_closed_form(vehicle, wind):
    """Main deployed at 2,000 m, constant density: after the inflation transient the package
    descends steadily at Eq. (31)'s rate with the wind, a straight line; it meets the plane
    ``h = a + b x + c y`` at ``tau = (h_k - a - b x_k - c y_k) / (v + b w_n + c w_e)`` after
    any settled history row k.  Agreement 1e-6 m (RK4 and the Hermite step are exact on a
    straight line; what is left is the crossing solver's 1e-12 of a step)."""
    a, b, c = PLANE
    xs = -3000.0 + 100.0 * np.arange(61)
    ys = -3000.0 + 100.0 * np.arange(61)
    table = TerrainTable(xs[0], ys[0], 100.0, 100.0, a + b * xs[:, None] + c * ys[None, :])
    rho = 1.0
    res = ad.simulate(ad.Release(0.0, 0.0, 3000.0), ad.FixedAltitude(2000.0),
                      ad.ConstantWind(wind), vehicle, atmosphere=ad.ConstantAtmosphere(rho),
                      terrain=table, record_history=True)
    imp = res.impacts.isel(run=0)
    assert int(imp.status) == LANDED
    mn = vehicle.main
    v = math.sqrt(2.0 * vehicle.mass_kg * G0 / (rho * mn.drag_coefficient * math.pi
                                                 * mn.radius_m ** 2))      # Eq. (31)
    h = res.history.isel(run=0)
    settled = float(imp.transition_time_s) + 60.0                         # t0 ~ 3 s: long past
    k = int(np.flatnonzero(h.time_s.values >= settled)[0])
    xk, yk, zk, tk = (float(h[n].values[k]) for n in ("x_m", "y_m", "altitude_m", "time_s"))
    assert float(h.vh_ms.values[k]) == pytest.approx(-v, abs=1e-9)
    tau = (zk - a - b * xk - c * yk) / (v + b * wind[0] + c * wind[1])
    x_imp, y_imp = xk + wind[0] * tau, yk + wind[1] * tau
    assert float(imp.impact_x_m) == pytest.approx(x_imp, abs=1e-6)
    assert float(imp.impact_y_m) == pytest.approx(y_imp, abs=1e-6)
    assert float(imp.impact_time_s) == pytest.approx(tk + tau, abs=1e-7)
    assert float(imp.impact_ground_height_m) == pytest.approx(a + b * x_imp + c * y_imp,
                                                              abs=1e-6)


def test_off_terrain_is_no_impact(vehicle):
    """A drop that reaches the ground beyond the table's edge has no impact (NaN, status 'off
    terrain') and a warning naming the table's extent; one on the table lands."""
    table = TerrainTable(-500.0, -500.0, 100.0, 100.0, np.full((11, 11), 30.0))
    res = ad.simulate(ad.Release([0.0, 0.0], [0.0, 0.0], 3000.0), ad.FixedAltitude(625.0),
                      ad.ConstantWind((8.0, 0.0, 0.0)), vehicle,
                      ad.Parameters(np.array([vehicle.main.drag_coefficient] * 2),
                                    np.array([1.0, 0.05]), np.zeros(2)),
                      terrain=table)
    st = res.impacts.status.values
    assert st[0] == OFF_TERRAIN and st[1] == LANDED
    assert np.isnan(res.impacts.impact_x_m.values[0])
    assert float(res.impacts.impact_ground_height_m[1]) == 30.0
    assert any("outside the terrain table" in w and "x -500 to 500 m" in w for w in res.warnings)


def test_release_below_the_terrain_is_refused(vehicle, one_line):
    table = TerrainTable(0.0, 0.0, 100.0, 100.0, np.array([[0.0, 0.0], [0.0, 4000.0]]))
    with pytest.raises(ad.InputError) as e:
        ad.simulate(ad.Release(95.0, 95.0, 3500.0), ad.FixedAltitude(625.0), ad.ConstantWind(),
                    vehicle, terrain=table)
    one_line(e, "release.altitude_m", "3500", "above the ground under the release point", "3610")


def test_deployment_floor_above_the_local_ground(vehicle, colorado):
    """``min_deploy_height_m``: a policy asking too low is overridden at the first update at or
    below the floor above the ground under the package (within one 0.1 s update's fall, ~4.5 m
    under the drogue); a policy asking higher is left alone."""
    _, table = colorado
    floor = 300.0
    res = ad.simulate(ad.Release([700.0, 700.0], [800.0, 800.0], 3000.0),
                      _PerDrop([50.0, 900.0]), ad.ConstantWind(WIND), vehicle, terrain=table,
                      min_deploy_height_m=floor)
    i = res.impacts
    agl = i.transition_height_agl_m.values
    assert i.transition_by_floor.values.tolist() == [True, False]
    assert floor - 5.0 < agl[0] <= floor
    assert float(i.transition_altitude_m[1]) == pytest.approx(900.0, abs=5.0)
    assert agl[1] > floor
    assert any("deployment floor" in w for w in res.warnings)


class _PerDrop:
    """A static policy with one transition altitude per drop [m above the datum]."""

    static = True

    def __init__(self, z):
        self.z = np.asarray(z, float)

    def transition_altitude(self, time_s, state, index=None):
        return self.z


def test_fixed_height_above_ground_policy(vehicle, colorado):
    """FixedHeightAboveGround deploys at the first update at or below 600 m above the ground
    under the package (within one update's fall, 4.5 m), on the Colorado relief; a terrain
    object with a ``table(datum)`` method (airdrop.Terrain) is sampled at the atmosphere's
    datum."""
    datum, table = colorado

    class Sampled:
        def table(self, datum_m):
            assert datum_m == datum
            return table

    res = ad.simulate(ad.Release([300.0, 1200.0], [1200.0, 200.0], 3000.0),
                      ad.FixedHeightAboveGround(600.0, table), ad.ConstantWind(WIND),
                      vehicle, atmosphere=ad.ThesisAtmosphere(datum), terrain=Sampled())
    agl = res.impacts.transition_height_agl_m.values
    assert np.all((agl > 600.0 - 4.6) & (agl <= 600.0)), agl
    assert not res.impacts.transition_by_floor.values.any()


def test_steep_real_dem_jacksboro(vehicle):
    """A second real terrain, not the one the solver was developed on: matplotlib's Jacksboro
    fault DEM (3 arc-seconds, 236-1,076 m, slopes to 36 deg between nodes; rows run from the
    ``ymin`` corner, the northern edge, southwards).  200 drops all land, each on scipy's
    bilinear surface (1e-9 m), and two of them (landing 444 m and 77 m above the lowest node)
    agree with solve_ivp within 0.5 m (measured 2.4e-5 and 3.8e-5 m)."""
    from matplotlib import cbook

    with cbook.get_sample_data("jacksboro_fault_dem.npz") as f:  # closed: no ResourceWarning
        dem = {k: f[k] for k in f.files}
    assert float(dem["ymin"]) > float(dem["ymax"])            # the first row is the northern
    h = dem["elevation"].astype(float)[::-1]                  # row 0 south: x grows north
    lat = math.radians(0.5 * (float(dem["ymin"]) + float(dem["ymax"])))
    dx = float(dem["dy"]) * 111_320.0                          # [m] per degree of latitude
    dy = float(dem["dx"]) * 111_320.0 * math.cos(lat)
    datum = math.floor(h.min())
    table = TerrainTable(0.0, 0.0, dx, dy, h - datum)
    xs, ys = dx * np.arange(h.shape[0]), dy * np.arange(h.shape[1])
    surface = RegularGridInterpolator((xs, ys), table.height_m)
    rng = np.random.default_rng(0)
    rx, ry = rng.uniform(3000.0, xs[-1] - 3000.0, 200), rng.uniform(3000.0, ys[-1] - 3000.0, 200)
    atm = ad.ThesisAtmosphere(datum)
    res = ad.simulate(ad.Release(rx, ry, 3000.0), ad.FixedAltitude(1300.0), ad.ConstantWind(WIND),
                      vehicle, atmosphere=atm, terrain=table)
    imp = res.impacts
    assert np.all(imp.status.values == LANDED) and not res.warnings
    xy = np.column_stack([imp.impact_x_m.values, imp.impact_y_m.values])
    np.testing.assert_allclose(imp.impact_ground_height_m.values, surface(xy), atol=1e-9)
    assert np.ptp(imp.impact_ground_height_m.values) > 400.0   # real relief under the drops
    for i in (1, 108):
        _, s = reference_drop(vehicle, lambda z: float(atm.density(z)),
                              lambda x, y: float(surface([[x, y]])[0]),
                              [rx[i], ry[i], 3000.0, *WIND], float(imp.transition_time_s[i]))
        assert math.hypot(xy[i, 0] - s[0], xy[i, 1] - s[1]) < IMPACT_TOL_M
