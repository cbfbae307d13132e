"""Every airdrop.weather reader on its real file (tests/data/weather, src/airdrop/data, and
../shared/data for the files from no package distribution): levels, ranges and spot values
checked against the file's own variables, read here independently with netCDF4 or as plain
text; the D-file and the ASPEN netCDF of the same drop agree; and bad input.
"""

from pathlib import Path

import netCDF4
import numpy as np
import pytest

from airdrop.errors import InputError
from airdrop.weather import detect_kind, read_wind
from airdrop.weather.cf import G0
from airdrop.wind import GridWind, WindProfile

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "tests/data/weather"
BUNDLED = ROOT / "src/airdrop/data"
ASPEN = BUNDLED / "D20200117_143249QC.nc"
DFILE = DATA / "D20200117_143249.1"
KATRINA = dict(origin=(22.8, -90.5), box_m=(-30000.0, 30000.0, -30000.0, 30000.0),
               resolution_m=2000.0)


def _at(field, h):
    h = np.atleast_1d(np.asarray(h, float))
    return field.velocity(np.zeros_like(h), np.zeros_like(h), h)





@pytest.mark.parametrize("path, kind", [(ASPEN, "dropsonde"), (DFILE, "dfile"),
                                        ("wyoming", "wyoming"), ("wrf", "wrfout"),
                                        ("met_em", "met_em"),
                                        (BUNDLED / "p3_dropsonde_20200117.csv", "csv")])
def test_kind_is_sniffed_from_the_content(path, kind, request):
    if isinstance(path, str):  # a fixture name: a file of ../shared/data
        path = request.getfixturevalue(path)
    assert detect_kind(path) == kind


# -- dropsondes ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def aspen():
    with netCDF4.Dataset(ASPEN) as ds:
        raw = {k: np.ma.filled(ds[k][:].astype(float), np.nan)
               for k in ("time", "u_wind", "v_wind", "alt", "lat", "lon")}
    return read_wind(ASPEN), raw


def test_aspen_profile_levels_and_spot_values(aspen):
    prof, raw = aspen
    assert isinstance(prof, WindProfile) and prof.kind == "profile"
    assert np.all(np.diff(prof.altitude_m) > 0)
    wind_ok = np.isfinite(raw["u_wind"]) & np.isfinite(raw["v_wind"])
    assert prof.source["samples"] == wind_ok.sum() == 2130  # every valid 4 Hz wind is used
    both = wind_ok & np.isfinite(raw["alt"])
    # the range: lowest and highest altitudes of valid winds (alt interpolated in time between)
    assert prof.altitude_m[-1] == pytest.approx(np.nanmax(raw["alt"][both]), abs=1e-3)
    assert prof.altitude_m[0] < 10.0 and raw["alt"][both].min() < 10.0
    # spot values where the file itself gives the altitude: w_north = v_wind, w_east = u_wind
    for k in np.flatnonzero(both)[[5, 300, 700, 1000]]:
        w = _at(prof, raw["alt"][k])[0]
        assert w[0] == pytest.approx(raw["v_wind"][k], abs=1e-4)
        assert w[1] == pytest.approx(raw["u_wind"][k], abs=1e-4)
    # drift track: the file's own positions
    tr = prof.track
    pos_ok = np.isfinite(raw["lat"]) & np.isfinite(raw["lon"])
    assert tr.sizes["time_s"] == pos_ok.sum()
    k = np.flatnonzero(pos_ok)[10]
    j = int(np.flatnonzero(tr.time_s.values == raw["time"][k])[0])
    assert float(tr.latitude_deg[j]) == pytest.approx(raw["lat"][k])
    assert float(tr.longitude_deg[j]) == pytest.approx(raw["lon"][k])


def _dfile_records():
    rows = [ln.split() for ln in DFILE.read_text().splitlines() if ln.startswith("AVAPS-D")]
    launch = next(i for i, r in enumerate(rows) if r[1] == "A00")
    return rows, launch


def test_dfile_uses_only_sonde_records_after_launch():
    prof = read_wind(DFILE)
    rows, launch = _dfile_records()
    kinds = [r[1][0] for r in rows]
    assert "P" in kinds[:launch] and all(k != "S" for k in kinds[:launch])
    sonde = [r for r in rows[launch + 1:] if r[1].startswith("S")]
    # winds of the aircraft (P records, ~135 m/s) and of the first 10 s after launch (the sonde
    # still moving with the aircraft, 167 m/s) are not in the profile
    assert max(float(r[9]) for r in rows[:launch] if float(r[9]) < 999) > 130
    speed = np.hypot(prof.velocity_ms[0, 0, :, 0], prof.velocity_ms[0, 0, :, 1])
    assert speed.max() < 15.0
    n_wind = sum(1 for r in sonde if float(r[9]) != 999.0)
    assert prof.source["samples"] <= n_wind
    # spot value: a sonde record with its own GPS altitude (the default altitude source, above
    # the ground the reader found), converted independently
    r = next(r for r in sonde[200:] if r[1] == "S00" and float(r[19]) != 99999.0
             and float(r[9]) != 999.0)
    d, s = np.radians(float(r[8])), float(r[9])
    w = _at(prof, float(r[19]) - prof.source["ground_elevation_m"])[0]
    assert w[0] == pytest.approx(-s * np.cos(d), abs=1e-6)   # north = v = -s cos(from)
    assert w[1] == pytest.approx(-s * np.sin(d), abs=1e-6)   # east = u = -s sin(from)


def test_dfile_and_aspen_netcdf_profiles_agree(aspen):
    """Same drop, raw vs ASPEN-processed.  ASPEN smooths the winds over 10 s (WindSmoothWL),
    corrects them for the sonde's response (WindDynCor) and QC-filters outliers; at a fall
    rate of 10-25 m/s 10 s span 100-250 m, so the raw 4 Hz winds scatter about the processed
    ones by a few tenths of a m/s.  Tolerances: vector RMS difference <= 0.5 m/s, mean
    difference (bias, which smoothing does not create) <= 0.15 m/s per component, largest
    difference <= 1.5 m/s (ASPEN's WindErrorHigh) over every 10 m of the common range."""
    nc, _ = aspen
    raw = read_wind(DFILE)
    lo = max(nc.altitude_m[0], raw.altitude_m[0])
    hi = min(nc.altitude_m[-1], raw.altitude_m[-1])
    assert lo < 10 and hi > 6600
    h = np.arange(np.ceil(lo), hi, 10.0)
    d = (_at(nc, h) - _at(raw, h))[:, :2]
    assert np.sqrt(np.mean(np.sum(d ** 2, axis=1))) <= 0.5
    assert np.all(np.abs(d.mean(axis=0)) <= 0.15)
    assert np.abs(d).max() <= 1.5
    # and a "to" instead of "from" direction would be off by twice the speed (~10 m/s)
    assert np.sqrt(np.mean(np.sum((_at(nc, h) + _at(raw, h))[:, :2] ** 2, axis=1))) > 5.0


def test_dfile_gps_altitude_glitch_is_dropped():
    prof = read_wind(DFILE, altitude_column="gps")
    assert prof.altitude_m[-1] < 6804.8 + 300  # the file holds one GPS altitude of 23,874 m
    gps = [float(ln.split()[19]) for ln in DFILE.read_text().splitlines()
           if ln.startswith("AVAPS-D") and ln.split()[1].startswith("S")]
    assert max(g for g in gps if g != 99999.0) == 23874.09


# -- Wyoming ------------------------------------------------------------------------------------
def test_wyoming_levels_units_and_station_elevation(wyoming):
    prof = read_wind(wyoming)
    text = wyoming.read_text().splitlines()
    table = [ln for ln in text[5:] if ln.strip() and not ln.startswith("-")]
    with_wind = [ln for ln in table if ln[42:49].strip() and ln[49:56].strip()]
    assert prof.altitude_m.size == len(with_wind) == 70
    assert prof.source["station_elevation_m"] == 345.0  # the surface row (966 hPa)
    assert prof.altitude_m[0] == 0.0 and prof.altitude_m[-1] == 16410 - 345
    # 850 hPa: HGHT 1454 m, DRCT 210 deg, SKNT 37 kn
    w = _at(prof, 1454 - 345)[0]
    s = 37 * 1852 / 3600
    assert w[0] == pytest.approx(s * np.cos(np.radians(30)), abs=1e-9)   # towards 30 deg
    assert w[1] == pytest.approx(s * np.sin(np.radians(30)), abs=1e-9)


# -- WRF ----------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def wrf_raw(wrf):
    with netCDF4.Dataset(wrf) as ds:
        ds.set_auto_mask(False)
        return {k: ds[k][:].astype(float) for k in
                ("U", "V", "W", "PH", "PHB", "HGT", "XLAT", "XLONG")}


def _wrf_column(raw, t, j, i):
    """Destaggered winds and mass-level heights of one column, computed here."""
    u = 0.5 * (raw["U"][t, :, j, i] + raw["U"][t, :, j, i + 1])
    v = 0.5 * (raw["V"][t, :, j, i] + raw["V"][t, :, j + 1, i])
    w = 0.5 * (raw["W"][t, :-1, j, i] + raw["W"][t, 1:, j, i])
    z = (raw["PH"][t, :, j, i] + raw["PHB"][t, :, j, i]) / 9.81
    return u, v, w, 0.5 * (z[:-1] + z[1:]) - raw["HGT"][t, j, i]


def test_wrfout_grid_matches_the_file_at_a_model_column(wrf_raw, wrf):
    j, i, t = 20, 14, 1
    origin = (wrf_raw["XLAT"][t, j, i], wrf_raw["XLONG"][t, j, i])
    g = read_wind(wrf, time=t, origin=origin, box_m=(-20000, 20000, -20000, 20000),
                  resolution_m=5000.0)
    assert isinstance(g, GridWind) and g.source["model_levels"] == 14
    assert g.source["time"] == "2005-08-28T15:00:00" and g.source["map_proj"] == 3
    u, v, w, z = _wrf_column(wrf_raw, t, j, i)
    ix, iy = int(np.argmin(np.abs(g.x_m))), int(np.argmin(np.abs(g.y_m)))
    assert g.x_m[ix] == pytest.approx(0.0, abs=1e-6) and g.y_m[iy] == pytest.approx(0.0, abs=1e-6)
    node = g.velocity_ms[ix, iy]              # (nh, 3) at the origin column
    # Mercator: no rotation; north = v, east = u; linear in height between mass levels
    np.testing.assert_allclose(node[:, 0], np.interp(g.altitude_m, z, v), atol=1e-4)
    np.testing.assert_allclose(node[:, 1], np.interp(g.altitude_m, z, u), atol=1e-4)
    np.testing.assert_allclose(node[:, 2], np.interp(g.altitude_m, z, w), atol=1e-4)


def test_wrfout_ranges_and_speeds(wrf_raw, wrf):
    g = read_wind(wrf, time=0)
    zstag = (wrf_raw["PH"][0] + wrf_raw["PHB"][0]) / 9.81
    tops = 0.5 * (zstag[-1] + zstag[-2]) - wrf_raw["HGT"][0]
    assert g.altitude_m[0] == 0.0 and g.altitude_m[-1] == np.floor(tops.min() / 100) * 100
    assert 5000 < g.altitude_m[-1] < 6000       # the sample tops out near 6 km
    u = 0.5 * (wrf_raw["U"][0, ..., 1:] + wrf_raw["U"][0, ..., :-1])
    v = 0.5 * (wrf_raw["V"][0, :, 1:] + wrf_raw["V"][0, :, :-1])
    s_file = np.hypot(u, v).max()
    s_grid = np.hypot(g.velocity_ms[..., 0], g.velocity_ms[..., 1]).max()
    assert 60 < s_file < 71                      # "winds up to 70 m/s"
    assert s_grid <= s_file + 1e-9 and s_grid > 0.85 * s_file  # linear interpolation bounds


def test_wrfout_time_selection_and_interpolation(wrf_raw, wrf):
    a = read_wind(wrf, time=1, **KATRINA)
    b = read_wind(wrf, time="2005-08-28T15:00", **KATRINA)
    np.testing.assert_array_equal(a.velocity_ms, b.velocity_ms)
    # the sample is a moving nest that follows the storm (XLAT/XLONG change between outputs),
    # so a time between outputs blends the two outputs at fixed points of the resampled grid;
    # 14:15 is three quarters of the way from 12Z to 15Z
    assert wrf_raw["XLAT"][1, 0, 0] - wrf_raw["XLAT"][0, 0, 0] > 0.2
    mid = read_wind(wrf, time="2005-08-28T14:15:00", **KATRINA)
    assert mid.source["time"] == "2005-08-28T14:15:00"
    t0 = read_wind(wrf, time=0, **KATRINA)
    np.testing.assert_allclose(mid.velocity_ms, 0.25 * t0.velocity_ms + 0.75 * a.velocity_ms,
                               atol=1e-12)
    assert np.abs(t0.velocity_ms - a.velocity_ms).mean() > 0.3
    with pytest.raises(InputError, match="within the file's times"):
        read_wind(wrf, time="2005-08-29T00:00", **KATRINA)
    with pytest.raises(InputError, match="index"):
        read_wind(wrf, time=4, **KATRINA)


# -- met_em -------------------------------------------------------------------------------------
def test_met_em_uses_only_levels_above_the_terrain(met_em):
    with netCDF4.Dataset(met_em) as ds:
        ds.set_auto_mask(False)
        raw = {k: ds[k][0].astype(float) for k in
               ("UU", "VV", "GHT", "HGT_M", "XLAT_M", "XLONG_M")}
        attrs = {a: ds.getncattr(a) for a in ("TRUELAT1", "STAND_LON")}
    j, i = 20, 17
    g = read_wind(met_em, origin=(raw["XLAT_M"][j, i], raw["XLONG_M"][j, i]),
                  box_m=(-600, 600, -600, 600), resolution_m=60.0)
    assert g.source["pressure_levels"] == 30 and g.source["map_proj"] == 1
    agl = raw["GHT"][:, j, i] - raw["HGT_M"][j, i]
    above = agl > 1.0
    assert (~above).sum() >= 12            # 1000-725 hPa lie below the 3.2 km terrain
    u = 0.5 * (raw["UU"][:, j, i] + raw["UU"][:, j, i + 1])
    v = 0.5 * (raw["VV"][:, j, i] + raw["VV"][:, j + 1, i])
    cone = np.sin(np.radians(attrs["TRUELAT1"]))
    alpha = np.radians(raw["XLONG_M"][j, i] - attrs["STAND_LON"]) * cone
    ue = u * np.cos(alpha) + v * np.sin(alpha)
    vn = v * np.cos(alpha) - u * np.sin(alpha)
    z = np.concatenate([[10.0], agl[above]])  # the surface level (10 m wind), then levels above
    ix, iy = int(np.argmin(np.abs(g.x_m))), int(np.argmin(np.abs(g.y_m)))
    node = g.velocity_ms[ix, iy]
    np.testing.assert_allclose(node[:, 1], np.interp(g.altitude_m, z,
                                                     np.concatenate([[ue[0]], ue[above]])),
                               atol=1e-4)
    np.testing.assert_allclose(node[:, 0], np.interp(g.altitude_m, z,
                                                     np.concatenate([[vn[0]], vn[above]])),
                               atol=1e-4)
    # what is left out: WPS's fill values below the ground, a near-constant ~0.5 m/s
    fill = np.hypot(u[1:12], v[1:12])
    assert fill.max() < 0.6 and fill.std() < 0.05


# -- generic CF netCDF (written here from the WRF sample's own numbers) --------------------------
def _cf_from_wrf(path, raw):
    """A GFS/ERA5-style CF file from the 12Z output: regular lat/lon (the Mercator sample's
    XLAT depends on the row only, XLONG on the column only), model levels with geopotential
    height, surface_altitude.  No real GFS/ERA5 file is bundled, so the CF reader is checked
    against the WRF reader.  One time only: the sample is a moving nest, and a CF file has one
    grid for all times."""
    raw = {k: a[:1] for k, a in raw.items()}
    import xarray as xr

    lat, lon = raw["XLAT"][0, :, 0], raw["XLONG"][0, 0, :]
    assert np.ptp(raw["XLAT"][0], axis=1).max() == 0 and np.ptp(raw["XLONG"][0], axis=0).max() == 0
    u = 0.5 * (raw["U"][..., 1:] + raw["U"][..., :-1])
    v = 0.5 * (raw["V"][:, :, 1:] + raw["V"][:, :, :-1])
    w = 0.5 * (raw["W"][:, 1:] + raw["W"][:, :-1])
    zs = (raw["PH"] + raw["PHB"]) / 9.81
    gph = 0.5 * (zs[:, 1:] + zs[:, :-1])
    times = np.array(["2005-08-28T12"], dtype="datetime64[ns]")
    dims = ("time", "level", "lat", "lon")
    ds = xr.Dataset(
        {"ugrd": (dims, u, {"standard_name": "eastward_wind", "units": "m s-1"}),
         "vgrd": (dims, v, {"standard_name": "northward_wind", "units": "m s-1"}),
         "wz": (dims, w, {"standard_name": "upward_air_velocity", "units": "m s-1"}),
         "height_msl": (dims, gph, {"standard_name": "geopotential_height", "units": "m"}),
         "orog": (("time", "lat", "lon"), raw["HGT"],
                  {"standard_name": "surface_altitude", "units": "m"})},
        coords={"time": times, "level": np.arange(14),
                "lat": ("lat", lat, {"standard_name": "latitude"}),
                "lon": ("lon", lon, {"standard_name": "longitude"})},
        attrs={"Conventions": "CF-1.8"})
    ds = ds.isel(lat=slice(None, None, -1))  # stored north to south, as ERA5 does
    ds.to_netcdf(path)
    return path


def test_cf_reader_reproduces_the_wrf_reader(tmp_path, wrf_raw, wrf):
    cf = _cf_from_wrf(tmp_path / "gfs_like.nc", wrf_raw)
    assert detect_kind(cf) == "cf"
    a = read_wind(wrf, time=0, **KATRINA)
    b = read_wind(cf, time="2005-08-28T12:00", **KATRINA)
    assert b.source["kind"] == "cf_netcdf" and b.source["levels"] == 14
    np.testing.assert_allclose(b.altitude_m, a.altitude_m)
    np.testing.assert_allclose(b.velocity_ms, a.velocity_ms, atol=1e-9)


def test_cf_geopotential_and_missing_ground(tmp_path, wrf_raw):
    import xarray as xr

    cf = _cf_from_wrf(tmp_path / "gfs_like.nc", wrf_raw)
    with xr.open_dataset(cf) as ds:
        ds = ds.load()
    gp = ds.drop_vars(["height_msl"]).assign(
        z=ds["height_msl"] * G0 * xr.ones_like(ds["height_msl"]))
    gp["z"].attrs = {"standard_name": "geopotential", "units": "m2 s-2"}
    gp.to_netcdf(tmp_path / "era5_like.nc")
    a = read_wind(cf, time=0, **KATRINA)
    b = read_wind(tmp_path / "era5_like.nc", time=0, **KATRINA)
    np.testing.assert_allclose(b.velocity_ms, a.velocity_ms, atol=1e-9)
    gp.drop_vars("orog").to_netcdf(tmp_path / "no_ground.nc")
    with pytest.raises(InputError, match="surface_altitude"):
        read_wind(tmp_path / "no_ground.nc", time=0, **KATRINA)
    sea = read_wind(tmp_path / "no_ground.nc", time=0, ground_elevation_m=0.0, **KATRINA)
    assert np.abs(sea.velocity_ms - b.velocity_ms).max() < 0.05  # the terrain is < 0.2 m


def _grib_from_wrf(path, raw):
    """A GRIB2 file (Mercator grid, hybrid levels, u, v, gh; 24-bit packing) written with
    eccodes from the WRF sample's 12Z numbers; no real GRIB file is bundled.  Its grid
    description reproduces XLAT/XLONG to 2e-5 deg (checked below through cfgrib)."""
    import eccodes

    u = 0.5 * (raw["U"][0, ..., 1:] + raw["U"][0, ..., :-1])
    v = 0.5 * (raw["V"][0, :, 1:] + raw["V"][0, :, :-1])
    zs = (raw["PH"][0] + raw["PHB"][0]) / 9.81
    gh = 0.5 * (zs[1:] + zs[:-1])
    lat, lon = raw["XLAT"][0], raw["XLONG"][0]
    nz, nj, ni = u.shape
    with open(path, "wb") as fh:
        for k in range(nz):
            for short, a in (("u", u), ("v", v), ("gh", gh)):
                h = eccodes.codes_grib_new_from_samples("GRIB2")
                for key, val in (
                        ("shapeOfTheEarth", 1), ("scaleFactorOfRadiusOfSphericalEarth", 0),
                        ("scaledValueOfRadiusOfSphericalEarth", 6370000),  # WRF's sphere
                        ("gridType", "mercator"), ("Ni", ni), ("Nj", nj),
                        ("latitudeOfFirstGridPointInDegrees", lat[0, 0]),
                        ("longitudeOfFirstGridPointInDegrees", lon[0, 0] % 360),
                        ("latitudeOfLastGridPointInDegrees", lat[-1, -1]),
                        ("longitudeOfLastGridPointInDegrees", lon[-1, -1] % 360),
                        ("LaDInDegrees", 0.0), ("DiInMetres", 10000.0),
                        ("DjInMetres", 10000.0), ("iScansNegatively", 0),
                        ("jScansPositively", 1), ("orientationOfTheGridInDegrees", 0),
                        ("dataDate", 20050828), ("dataTime", 1200),
                        ("typeOfLevel", "hybrid"), ("level", k + 1), ("shortName", short),
                        ("bitsPerValue", 24)):
                    eccodes.codes_set(h, key, val)
                eccodes.codes_set_values(h, a[k].ravel())
                eccodes.codes_write(h, fh)
                eccodes.codes_release(h)
    return path


def test_grib_reader_reproduces_the_wrf_reader(tmp_path, wrf_raw, wrf):
    pytest.importorskip("cfgrib")
    import xarray as xr

    f = _grib_from_wrf(tmp_path / "katrina_12z.grib2", wrf_raw)
    assert detect_kind(f) == "grib"
    with xr.open_dataset(f, engine="cfgrib", backend_kwargs={"indexpath": ""}) as ds:
        assert np.abs(ds.latitude.values.reshape(48, 48) - wrf_raw["XLAT"][0]).max() < 2e-5
    a = read_wind(wrf, time=0, **KATRINA)
    b = read_wind(f, type_of_level="hybrid", ground_elevation_m=0.0, **KATRINA)
    assert b.source["kind"] == "grib" and b.source["time"] == "2005-08-28T12:00:00"
    # 24-bit packing, and the sea-level ground against HGT (< 0.18 m): 1e-3 m/s
    np.testing.assert_allclose(b.velocity_ms[..., :2], a.velocity_ms[..., :2], atol=1e-3)
    with pytest.raises(InputError, match="holds no u wind on that level type"):
        read_wind(f, type_of_level="isobaricInhPa", ground_elevation_m=0.0, **KATRINA)


def test_grib_without_cfgrib_is_a_clear_error(tmp_path, monkeypatch):
    import sys

    f = tmp_path / "x.grib2"
    f.write_bytes(b"GRIB" + bytes(100))
    assert detect_kind(f) == "grib"
    monkeypatch.setitem(sys.modules, "cfgrib", None)
    with pytest.raises(InputError, match="cfgrib"):
        read_wind(f)


# -- bad input ----------------------------------------------------------------------------------
def test_wrong_kind_of_file(tmp_path, wyoming, wrf, met_em):
    for kind in ("wrfout", "met_em", "dropsonde", "cf"):
        with pytest.raises(InputError, match="netCDF"):
            read_wind(wyoming, kind)
    with pytest.raises(InputError, match="a WRF output file must hold"):
        read_wind(met_em, "wrfout")
    with pytest.raises(InputError, match="A00"):
        read_wind(wyoming, "dfile")
    with pytest.raises(InputError, match="PRES HGHT"):
        read_wind(DFILE, "wyoming")
    (tmp_path / "notes.txt").write_text("just some text\n")
    with pytest.raises(InputError, match="not a wind file"):
        read_wind(tmp_path / "notes.txt")
    with pytest.raises(InputError, match="existing"):
        read_wind(tmp_path / "missing.nc")
    with pytest.raises(InputError, match="wind.format"):
        read_wind(wrf, "hdf9")
    with pytest.raises(InputError, match="does not apply"):
        read_wind(ASPEN, time=2)


def test_missing_variable(tmp_path, wrf):
    import xarray as xr

    with xr.open_dataset(wrf) as ds:
        ds.drop_vars(["PHB", "W"]).to_netcdf(tmp_path / "no_phb.nc")
    with pytest.raises(InputError, match="PHB"):
        read_wind(tmp_path / "no_phb.nc", "wrfout")
    with xr.open_dataset(ASPEN) as ds:
        ds.drop_vars(["v_wind"]).to_netcdf(tmp_path / "no_v.nc")
    with pytest.raises(InputError, match="v_wind"):
        read_wind(tmp_path / "no_v.nc", "dropsonde")


def test_altitude_range_must_reach_the_ground_and_the_drop(tmp_path, wyoming, wrf):
    with pytest.raises(InputError, match="does not reach the ground"):
        read_wind(wyoming, station_elevation_m=0.0)          # lowest wind 345 m up
    with pytest.raises(InputError, match="does not reach the drop altitude 7000"):
        read_wind(wrf, drop_altitude_m=7000.0, **KATRINA)   # tops out near 5.5 km
    with pytest.raises(InputError, match="does not reach the drop altitude 8000"):
        read_wind(ASPEN, drop_altitude_m=8000.0)             # released at 6,794 m
    g = read_wind(wrf, drop_altitude_m=4000.0, **KATRINA)
    assert g.altitude_m[-1] >= 4000.0
    with pytest.raises(InputError, match="box_m"):
        read_wind(wrf, origin=(22.8, -90.5), box_m=(-1e6, 1e6, -1e4, 1e4))
    with pytest.raises(InputError, match="reaches outside the data"):
        read_wind(wrf, time=2, **KATRINA)   # by 18Z the moving nest has left 22.8 N 90.5 W


def test_all_missing_data(tmp_path):
    import shutil

    f = tmp_path / "empty_sonde.nc"
    shutil.copy(ASPEN, f)
    with netCDF4.Dataset(f, "a") as ds:
        ds["u_wind"][:] = np.full(ds.dimensions["time"].size, -999.0)
    with pytest.raises(InputError, match="no valid wind"):
        read_wind(f)
    txt = tmp_path / "dfile_missing.1"
    lines = []
    for ln in DFILE.read_text().splitlines(keepends=True):
        p = ln.split()
        if ln.startswith("AVAPS-D") and p[1].startswith("S"):
            ln = ln.replace(p[9], "999.00", 1) if p[9] != p[8] else ln
            p = ln.split()
            p[8], p[9] = "999.00", "999.00"
            ln = " ".join(p) + "\n"
        lines.append(ln)
    txt.write_text("".join(lines))
    with pytest.raises(InputError, match="no valid wind"):
        read_wind(txt)


def test_airdrop_grid_and_csv_files_through_read_wind(tmp_path, wrf):
    g = read_wind(wrf, time=1, **KATRINA)
    g.to_dataset().to_netcdf(tmp_path / "grid.nc")
    assert detect_kind(tmp_path / "grid.nc") == "grid"
    back = read_wind(tmp_path / "grid.nc")
    np.testing.assert_allclose(back.velocity_ms, g.velocity_ms)
    csv = BUNDLED / "p3_dropsonde_20200117.csv"
    assert read_wind(csv).altitude_m[-1] == pytest.approx(6612.8)
    with pytest.raises(InputError, match="drop altitude 7000"):
        read_wind(csv, drop_altitude_m=7000.0)
