"""Gridded winds on altitudes above a datum (issue 19): a met_em file read with ``datum_m`` has
its levels at ``GHT - datum`` in every column, checked against the same file read directly with
xarray (docs/terrain.md, "The wind over a terrain")."""

import numpy as np
import pytest
import xarray as xr

from airdrop.weather import read_wind

DATUM_M = 3000.0
J, I = 20, 8  # a model column on the high side of the grid (HGT_M ~ 3,250 m)


@pytest.fixture(scope="module")
def column(met_em):
    """The raw column at (J, I) from xarray: heights above the datum of the levels the reader
    uses (the surface level at 10 m above HGT_M, the others above the terrain) and the
    grid-relative wind there, destaggered by the mean of the two neighbours."""
    with xr.open_dataset(met_em) as ds:
        ds = ds.isel(Time=0)
        hgt = float(ds.HGT_M[J, I])
        ght = ds.GHT[:, J, I].values.astype(float)
        u = 0.5 * (ds.UU[:, J, I].values + ds.UU[:, J, I + 1].values).astype(float)
        v = 0.5 * (ds.VV[:, J, I].values + ds.VV[:, J + 1, I].values).astype(float)
        origin = (float(ds.XLAT_M[J, I]), float(ds.XLONG_M[J, I]))
    agl = ght - hgt
    keep = (np.abs(agl) < 1.0) | (agl >= 1.0)
    z = np.where(np.abs(agl) < 1.0, 10.0, agl)[keep] + hgt - DATUM_M
    order = np.argsort(z)
    return origin, hgt, z[order], u[keep][order], v[keep][order]


def _read(met_em, origin, datum_m=None):
    return read_wind(met_em, "met_em", origin=origin, box_m=(-420.0, 420.0, -420.0, 420.0),
                     resolution_m=60.0, altitude_step_m=50.0, datum_m=datum_m)


def test_met_em_levels_are_above_the_datum(met_em, column):
    origin, hgt, z, u, v = column
    grid = _read(met_em, origin, DATUM_M)
    assert grid.source["altitude_reference"] == "datum"
    assert grid.source["datum_elevation_m"] == DATUM_M
    ix, iy = int(np.argmin(np.abs(grid.x_m))), int(np.argmin(np.abs(grid.y_m)))
    assert abs(grid.x_m[ix]) < 1e-6 and abs(grid.y_m[iy]) < 1e-6
    h = np.asarray(grid.altitude_m)
    got = np.hypot(grid.velocity_ms[ix, iy, :, 0], grid.velocity_ms[ix, iy, :, 1])
    # the rotation to earth-relative axes keeps the speed: compare speeds of the linear
    # interpolation of the raw grid-relative components (float32 data: 1e-4 m/s)
    want = np.hypot(np.interp(h, z, u), np.interp(h, z, v))
    np.testing.assert_allclose(got, want, atol=1e-4)
    # below this column's lowest level (10 m above its ground, ~260 m above the datum) the
    # wind is the lowest level's
    low = h < z[0]
    assert low.sum() >= 4
    np.testing.assert_allclose(got[low], np.hypot(u[0], v[0]), atol=1e-4)


def test_datum_read_is_the_ground_read_shifted(met_em, column):
    """The same column read above its own ground (the default) is the datum read shifted by
    the column's ground height above the datum, at the datum read's nodes."""
    origin, hgt, z, u, v = column
    agl = _read(met_em, origin)
    dat = _read(met_em, origin, DATUM_M)
    assert agl.source["altitude_reference"] == "AGL"
    h = np.asarray(dat.altitude_m)
    up = h - (hgt - DATUM_M)
    ok = (up >= 10.0) & (up <= agl.altitude_m[-1])
    n = int(ok.sum())
    a = agl.velocity(np.zeros(n), np.zeros(n), up[ok])
    b = dat.velocity(np.zeros(n), np.zeros(n), h[ok])
    # the AGL grid has its own 50 m nodes, offset from these by the ground height, and is
    # linear between them: the two agree to that re-interpolation (0.015 m/s here; 0.05 allowed)
    np.testing.assert_allclose(a[:, :2], b[:, :2], atol=0.05)


def test_wrfout_levels_are_above_the_datum(wrf):
    """The same on a wrfout the datum code was not developed on (Katrina, Mercator, 10 km; all
    sea, HGT ~ 0): with the datum 150 m below sea level, the origin column's levels are at
    ``(PH + PHB) / g - datum`` (WRF's g = 9.81), checked against xarray."""
    j = i = 24
    datum = -150.0
    with xr.open_dataset(wrf) as ds:
        ds = ds.isel(Time=0)
        origin = (float(ds.XLAT[j, i]), float(ds.XLONG[j, i]))
        ph = (ds.PH[:, j, i].values + ds.PHB[:, j, i].values).astype(float) / 9.81
        z = 0.5 * (ph[:-1] + ph[1:]) - datum
        u = 0.5 * (ds.U[:, j, i].values + ds.U[:, j, i + 1].values).astype(float)
        v = 0.5 * (ds.V[:, j, i].values + ds.V[:, j + 1, i].values).astype(float)
    grid = read_wind(wrf, "wrfout", time=0, origin=origin, resolution_m=10000.0,
                     box_m=(-20000.0, 20000.0, -20000.0, 20000.0), altitude_step_m=100.0,
                     datum_m=datum)
    assert grid.source["altitude_reference"] == "datum"
    ix, iy = int(np.argmin(np.abs(grid.x_m))), int(np.argmin(np.abs(grid.y_m)))
    assert abs(grid.x_m[ix]) < 1e-6 and abs(grid.y_m[iy]) < 1e-6
    h = np.asarray(grid.altitude_m)
    got = np.hypot(grid.velocity_ms[ix, iy, :, 0], grid.velocity_ms[ix, iy, :, 1])
    np.testing.assert_allclose(got, np.hypot(np.interp(h, z, u), np.interp(h, z, v)),
                               atol=1e-4)
    assert h[0] == 0.0 and z[0] > 150.0  # the lowest level ~150 m up: below it, held
    np.testing.assert_allclose(got[h < z[0]], np.hypot(u[0], v[0]), atol=1e-4)
