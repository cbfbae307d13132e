"""WRF and WPS files in the shapes people have them (issue 14, item 4).

Each variant is built here with xarray from the real files of ``../shared/data/wind3d`` (the
Katrina ``wrfout``, a Mercator moving nest, and the Colorado ``met_em``, Lambert): re-written,
reduced to one output (``Time`` squeezed away, or only ``XLAT``/``XLONG`` without it), without
``Times``, cropped, relabelled as a latitude-longitude grid.  Where the content is the same the
winds must be *identical* (``assert_array_equal``), because the reader finds every axis by its
dimension name and the gridding is local (a node depends only on the columns around it).
"""

import netCDF4
import numpy as np
import pytest
import xarray as xr

from airdrop.cli import main
from airdrop.errors import InputError
from airdrop.weather import read_wind
from airdrop.weather.projection import grid_angle, rotation_angle

KATRINA = dict(origin=(22.8, -90.5), box_m=(-30000.0, 30000.0, -30000.0, 30000.0),
               resolution_m=2000.0, top_m=5000.0)




@pytest.fixture(scope="module")
def reference(wrf):
    """The whole file read at the 15Z output (index 1)."""
    return read_wind(wrf, time=1, **KATRINA)


def _raw(path):
    ds = xr.open_dataset(path, decode_times=False, mask_and_scale=False).load()
    ds.encoding.pop("unlimited_dims", None)   # the variants may drop the Time dimension
    return ds


def test_a_str_path_reads_like_a_path(wrf, met_em, reference):
    g = read_wind(str(wrf), time=1, **KATRINA)
    np.testing.assert_array_equal(g.velocity_ms, reference.velocity_ms)
    assert read_wind(str(met_em)).source["kind"] == "met_em"


def test_rewritten_by_xarray_with_decoded_times(tmp_path, wrf, reference):
    with xr.open_dataset(wrf) as ds:   # default decoding: XTIME becomes datetime64
        ds.load().to_netcdf(tmp_path / "rewritten.nc")
    g = read_wind(tmp_path / "rewritten.nc", time="2005-08-28T15:00", **KATRINA)
    np.testing.assert_array_equal(g.velocity_ms, reference.velocity_ms)


def test_one_output_with_time_squeezed_away(tmp_path, wrf, reference, capsys):
    one = _raw(wrf).isel(Time=1)              # every variable loses its Time dimension
    assert "Time" not in one["XLAT"].dims and "Time" not in one["U"].dims
    one.to_netcdf(tmp_path / "wrfout_15z.nc")
    g = read_wind(tmp_path / "wrfout_15z.nc", **KATRINA)
    np.testing.assert_array_equal(g.velocity_ms, reference.velocity_ms)
    assert g.source["time"] == "2005-08-28T15:00:00"
    assert g.source["times_in_file"] == ["2005-08-28T15:00:00"]
    # the crash of issue 14: `airdrop wind inspect` on such a file (IndexError before)
    try:
        main(["wind", "inspect", str(tmp_path / "wrfout_15z.nc"), "--resolution", "20000"])
        code = 0
    except SystemExit as exc:
        code = exc.code
    out = capsys.readouterr()
    assert code == 0, out.err
    assert "wrfout" in out.out and "2005-08-28T15:00:00" in out.out


def test_one_output_with_static_xlat_xlong(tmp_path, wrf, reference):
    ds = _raw(wrf).isel(Time=[1])             # Time kept (size 1) on the fields ...
    ds = ds.assign_coords(XLAT=ds["XLAT"].isel(Time=0), XLONG=ds["XLONG"].isel(Time=0))
    assert ds["XLAT"].dims == ("south_north", "west_east") and ds["U"].dims[0] == "Time"
    ds.to_netcdf(tmp_path / "static_latlon.nc")
    g = read_wind(tmp_path / "static_latlon.nc", **KATRINA)
    np.testing.assert_array_equal(g.velocity_ms, reference.velocity_ms)


def test_without_times_variable(tmp_path, wrf, reference):
    ds = _raw(wrf)
    ds.drop_vars("Times").to_netcdf(tmp_path / "no_times.nc")      # XTIME (minutes since) left
    g = read_wind(tmp_path / "no_times.nc", time="2005-08-28T15:00", **KATRINA)
    np.testing.assert_array_equal(g.velocity_ms, reference.velocity_ms)
    ds.drop_vars(["Times", "XTIME"]).to_netcdf(tmp_path / "no_time_at_all.nc")
    g = read_wind(tmp_path / "no_time_at_all.nc", time=1, **KATRINA)
    np.testing.assert_array_equal(g.velocity_ms, reference.velocity_ms)
    assert g.source["time"] is None
    with pytest.raises(InputError, match="output index"):
        read_wind(tmp_path / "no_time_at_all.nc", time="2005-08-28T15:00", **KATRINA)


def test_cropped_subset(tmp_path, wrf, reference):
    with netCDF4.Dataset(wrf) as nc:
        lat, lon = nc["XLAT"][1], nc["XLONG"][1]
    j, i = np.unravel_index(np.argmin((lat - 22.8) ** 2 + (lon + 90.5) ** 2), lat.shape)
    sn, we = slice(j - 8, j + 9), slice(i - 8, i + 9)      # 17 x 17 columns, 160 km
    ds = _raw(wrf).isel(south_north=sn, west_east=we,
                        south_north_stag=slice(sn.start, sn.stop + 1),
                        west_east_stag=slice(we.start, we.stop + 1))
    ds.to_netcdf(tmp_path / "cropped.nc")
    g = read_wind(tmp_path / "cropped.nc", time=1, **KATRINA)
    np.testing.assert_array_equal(g.velocity_ms, reference.velocity_ms)
    assert g.source["terrain_m"] == (0.0, 0.0) or g.source["terrain_m"][1] < 1.0
    # a crop that cut the mass points but not their staggered twins is refused, saying so
    _raw(wrf).isel(south_north=sn, west_east=we).to_netcdf(tmp_path / "bad_crop.nc")
    with pytest.raises(InputError, match="staggered"):
        read_wind(tmp_path / "bad_crop.nc", time=1, **KATRINA)


def test_already_destaggered_fields(tmp_path, wrf, reference):
    """A post-processed file with U, V, W, PH on the mass points (as a destaggering tool
    writes them) gives the same winds: destaggering is the mean of two neighbours either way."""
    ds = _raw(wrf)
    mid = lambda a, d: 0.5 * (a.isel({d: slice(None, -1)}).values.astype(float)   # noqa: E731
                              + a.isel({d: slice(1, None)}).values)
    dims = ("Time", "bottom_top", "south_north", "west_east")
    out = ds.drop_vars(["U", "V", "W", "PH", "PHB"]).assign(
        U=(dims, mid(ds["U"], "west_east_stag")), V=(dims, mid(ds["V"], "south_north_stag")),
        W=(dims, mid(ds["W"], "bottom_top_stag")),
        PH=(dims, mid(ds["PH"], "bottom_top_stag")), PHB=(dims, mid(ds["PHB"],
                                                                    "bottom_top_stag")))
    out.to_netcdf(tmp_path / "destaggered.nc")
    g = read_wind(tmp_path / "destaggered.nc", time=1, **KATRINA)
    # PH + PHB is summed before the mean here and after it there: rounding only
    np.testing.assert_allclose(g.velocity_ms, reference.velocity_ms, atol=1e-9)


def test_latlon_map_proj_6_without_cosalpha(tmp_path, wrf, reference, met_em):
    """MAP_PROJ = 6 (latitude-longitude, rotated pole included) without COSALPHA/SINALPHA: the
    rotation is measured on XLAT/XLONG.  On the Mercator sample the rows are exact parallels,
    so the winds are unchanged; on the Lambert met_em it must match the cone formula."""
    ds = _raw(wrf)
    ds.attrs["MAP_PROJ"] = np.int32(6)
    ds.to_netcdf(tmp_path / "latlon.nc")
    g = read_wind(tmp_path / "latlon.nc", time=1, **KATRINA)
    np.testing.assert_array_equal(g.velocity_ms, reference.velocity_ms)
    assert g.source["map_proj"] == 6

    m = _raw(met_em)
    a = m.attrs
    lat, lon = m["XLAT_M"].values[0].astype(float), m["XLONG_M"].values[0].astype(float)
    measured = grid_angle(lat, lon)
    formula = rotation_angle(lon, 1, a["TRUELAT1"], a["TRUELAT2"], a["STAND_LON"])
    # float32 coordinates 60 m apart resolve the angle to ~1e-3 rad (0.06 deg); the formula
    # gives 0.0052-0.0055 rad here
    assert np.abs(measured - formula).max() < 2e-3
    assert np.abs(measured - formula).mean() < 5e-4
    lamb = read_wind(met_em)
    m.attrs["MAP_PROJ"] = np.int32(6)
    m.drop_vars(["COSALPHA", "SINALPHA"]).to_netcdf(tmp_path / "met_em_latlon.nc")
    g = read_wind(tmp_path / "met_em_latlon.nc")
    assert np.abs(g.velocity_ms - lamb.velocity_ms).max() < 0.05   # 2e-3 rad x < 20 m/s
    # with WPS's own COSALPHA/SINALPHA (single precision: SINALPHA 0 or 0.011 where the
    # formula gives 0.0052-0.0055, so up to 0.006 rad off) the same grid reads within 0.15 m/s
    m.to_netcdf(tmp_path / "met_em_latlon_cosalpha.nc")
    c = read_wind(tmp_path / "met_em_latlon_cosalpha.nc")
    assert 0.0 < np.abs(c.velocity_ms - lamb.velocity_ms).max() < 0.15


def test_met_em_squeezed_without_times(tmp_path, met_em):
    a = read_wind(met_em)
    _raw(met_em).isel(Time=0).drop_vars("Times").to_netcdf(tmp_path / "met_em_one.nc")
    b = read_wind(str(tmp_path / "met_em_one.nc"))
    np.testing.assert_array_equal(b.velocity_ms, a.velocity_ms)
    assert b.source["time"] is None and a.source["time"].startswith("2005-08-28T12")


def test_qc_reports_and_altitude_reference(tmp_path, wrf, met_em):
    g = read_wind(wrf, time=1, **KATRINA)
    assert g.qc.clean and g.source["altitude_reference"] == "AGL"
    assert g.source["ground_elevation_m"] == 0.0           # over the Gulf of Mexico
    m = read_wind(met_em)
    below = next(it for it in m.qc.items if it.check == "below_ground")
    with netCDF4.Dataset(met_em) as nc:
        agl = nc["GHT"][0] - nc["HGT_M"][0][None]
    assert below.count == int(((agl < 1.0) & (np.abs(agl) >= 1.0)).sum())
    assert 3000 < m.source["ground_elevation_m"] < 3300
    # a non-finite and an implausible wind in the file are dropped and reported
    ds = _raw(wrf)
    u = ds["U"].values.copy()
    u[1, 3, 20, 20] = np.nan
    u[1, 5, 22, 22] = 400.0
    ds["U"] = (ds["U"].dims, u)
    ds.to_netcdf(tmp_path / "spoiled.nc")
    s = read_wind(tmp_path / "spoiled.nc", time=1)
    checks = {it.check: it.count for it in s.qc.items}
    assert checks["non_finite"] == 2          # U at a staggered point feeds two mass columns
    assert checks["implausible_speed"] == 2
    assert np.isfinite(s.velocity_ms).all()
    assert np.hypot(s.velocity_ms[..., 0], s.velocity_ms[..., 1]).max() < 100.0


def test_every_reader_takes_a_str_path(shared_data):
    """``read_wind`` with a ``str`` path, for every file-based reader (a Path elsewhere)."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    files = {"dropsonde": root / "src/airdrop/data/D20200117_143249QC.nc",
             "dfile": root / "tests/data/weather/D20200117_143249.1",
             "csv": root / "src/airdrop/data/p3_dropsonde_20200117.csv",
             "wyoming": shared_data / "sounding/metpy_20110522_OUN_12Z.txt",
             "spc": root / "tests/data/weather/sharppy_sars_hail_06072800.ABR",
             "igra2": shared_data / "sounding/igra2_USM00070026-data.txt",
             "met_em": shared_data / "wind3d/met_em.d01.2005-08-28_12-00-00.nc"}
    for kind, path in files.items():
        opts = {"time": 0} if kind == "igra2" else {}
        a, b = read_wind(str(path), **opts), read_wind(path, **opts)
        assert a.source["kind"].startswith(kind.replace("dfile", "dropsonde")), kind
        np.testing.assert_array_equal(a.velocity_ms, b.velocity_ms)


def test_netcdf_given_as_grib_is_refused_in_one_line(wrf, input_error):
    pytest.importorskip("cfgrib")
    with input_error("wind.file"):
        read_wind(wrf, "grib")


@pytest.mark.parametrize("map_proj", [1, 2])
def test_rotation_wiring_against_pyproj(tmp_path, met_em, map_proj):
    """The met_em reader's rotation at one column against the raw UU/VV destaggered and rotated
    here by pyproj's meridian convergence of the file's projection: Lambert (the file's own,
    MAP_PROJ = 1) and, relabelled, polar stereographic (MAP_PROJ = 2, true latitude 60 N,
    STAND_LON 100 W: a ~5 deg rotation here).  Only the angle is under test, so XLAT/XLONG are
    left as they are."""
    import pyproj

    ds = _raw(met_em)
    a = ds.attrs
    if map_proj == 2:
        a.update(MAP_PROJ=np.int32(2), TRUELAT1=np.float32(60.0), TRUELAT2=np.float32(60.0),
                 STAND_LON=np.float32(-100.0))
        proj = pyproj.Proj(proj="stere", lat_0=90, lat_ts=60, lon_0=-100, R=6370000.0)
    else:
        proj = pyproj.Proj(proj="lcc", lat_1=float(a["TRUELAT1"]), lat_2=float(a["TRUELAT2"]),
                           lat_0=float(a["TRUELAT1"]), lon_0=float(a["STAND_LON"]), R=6370000.0)
    ds.to_netcdf(tmp_path / "met_em_proj.nc")
    j, i = 20, 17
    lat, lon = float(ds["XLAT_M"][0, j, i]), float(ds["XLONG_M"][0, j, i])
    g = read_wind(tmp_path / "met_em_proj.nc", origin=(lat, lon), box_m=(-600, 600, -600, 600),
                  resolution_m=60.0)
    alpha = np.radians(proj.get_factors(lon, lat).meridian_convergence)
    assert abs(alpha) > (0.08 if map_proj == 2 else 0.004)
    uu, vv = ds["UU"].values[0].astype(float), ds["VV"].values[0].astype(float)
    u = 0.5 * (uu[:, j, i] + uu[:, j, i + 1])
    v = 0.5 * (vv[:, j, i] + vv[:, j + 1, i])
    agl = ds["GHT"].values[0, :, j, i] - ds["HGT_M"].values[0, j, i]
    keep = agl > 1.0
    z = np.concatenate([[10.0], agl[keep]])
    ue = u * np.cos(alpha) + v * np.sin(alpha)
    vn = v * np.cos(alpha) - u * np.sin(alpha)
    node = g.velocity_ms[np.argmin(np.abs(g.x_m)), np.argmin(np.abs(g.y_m))]
    for c, ref in ((1, ue), (0, vn)):
        np.testing.assert_allclose(node[:, c], np.interp(g.altitude_m, z,
                                                         np.concatenate([[ref[0]], ref[keep]])),
                                   atol=1e-4)
