"""GRIB as forecasters have it (issue 14, item 5): the real NCEP NAM analysis
``../shared/data/wind3d/nam.t00z.awp21100.tm00.grib2`` (cfgrib 0.9.15.1 sdist; AWIPS grid 211,
Lambert conformal, 81 km, grid-relative u/v on 19 isobaric levels among surface, tropopause and
boundary-layer fields).

The rotation to earth-relative winds is checked against an independent computation: the raw
messages decoded with eccodes and rotated by pyproj's meridian convergence of the grid's own
projection (``pyproj.Proj(...).get_factors(...).meridian_convergence``), not by airdrop's
formula.
"""

import numpy as np
import pytest

from airdrop.errors import InputError
from airdrop.weather import detect_kind, read_wind
from airdrop.weather.projection import rotation_angle

pytest.importorskip("cfgrib")
eccodes = pytest.importorskip("eccodes")

J, I = 30, 60            # a model column over Kansas/Oklahoma (row 30, column 60 of 65 x 93)
OPTS = dict(box_m=(-200e3, 200e3, -200e3, 200e3), resolution_m=20e3, max_ground_gap_m=1000.0)


@pytest.fixture(scope="module")
def nam(shared_data):
    return shared_data / "wind3d" / "nam.t00z.awp21100.tm00.grib2"


def _messages(path):
    """Every field as (keys, values (Nj, Ni)) read with eccodes."""
    # NCEP packs u and v of a level as two fields of one GRIB2 message: read every field, as
    # cfgrib does (which leaves the switch off when it is done: set it at each use)
    eccodes.codes_grib_multi_support_on()
    out = []
    with open(path, "rb") as fh:
        while (h := eccodes.codes_grib_new_from_file(fh)) is not None:
            try:
                keys = {k: eccodes.codes_get(h, k) for k in
                        ("shortName", "typeOfLevel", "level", "Ni", "Nj")}
                vals = eccodes.codes_get_values(h).reshape(keys["Nj"], keys["Ni"])
                if not out:
                    keys["lat"] = eccodes.codes_get_array(h, "latitudes").reshape(vals.shape)
                    keys["lon"] = eccodes.codes_get_array(h, "longitudes").reshape(vals.shape)
                    for k in ("Latin1InDegrees", "Latin2InDegrees", "LoVInDegrees",
                              "LaDInDegrees"):
                        keys[k] = eccodes.codes_get(h, k)
                out.append((keys, vals))
            finally:
                eccodes.codes_release(h)
    return out


@pytest.fixture(scope="module")
def raw(nam):
    return _messages(nam)


@pytest.fixture(scope="module")
def grid(nam, raw):
    lat, lon = raw[0][0]["lat"], raw[0][0]["lon"]
    return read_wind(str(nam), origin=(float(lat[J, I]), float(lon[J, I])), **OPTS)


def _pyproj_convergence_deg(k0, lat, lon):
    import pyproj

    p = pyproj.Proj(proj="lcc", lat_1=k0["Latin1InDegrees"], lat_2=k0["Latin2InDegrees"],
                    lat_0=k0["LaDInDegrees"], lon_0=k0["LoVInDegrees"], R=6371229.0)
    return p.get_factors(lon, lat).meridian_convergence


def test_rotation_angle_matches_pyproj_meridian_convergence(raw):
    k0 = raw[0][0]
    lat, lon = k0["lat"], k0["lon"]
    ours = np.degrees(rotation_angle(lon, 1, k0["Latin1InDegrees"], k0["Latin2InDegrees"],
                                     k0["LoVInDegrees"]))
    ref = _pyproj_convergence_deg(k0, lat, lon)
    assert np.abs(ref).max() > 20          # up to ~25 deg at the grid's corners
    np.testing.assert_allclose(ours, ref, atol=1e-9)   # the same closed form, two codes
    # polar stereographic (NCEP's grids 104/242...): cone 1
    import pyproj

    ps = pyproj.Proj(proj="stere", lat_0=90, lat_ts=60, lon_0=-105, R=6371229.0)
    la, lo = np.meshgrid(np.linspace(30, 85, 12), np.linspace(-179, 179, 15))
    np.testing.assert_allclose(np.degrees(rotation_angle(lo, 2, 60, 60, -105)),
                               ps.get_factors(lo, la).meridian_convergence, atol=1e-9)


def test_nam_column_is_rotated_to_earth_relative(grid, raw, capfd):
    iso = [(k, v) for k, v in raw if k["typeOfLevel"] == "isobaricInhPa"]
    pick = lambda name: {k["level"]: v[J, I] for k, v in iso if k["shortName"] == name}  # noqa
    u, v, gh = pick("u"), pick("v"), pick("gh")
    orog = next(v[J, I] for k, v in raw if k["shortName"] == "orog")
    k0 = raw[0][0]
    a = np.radians(_pyproj_convergence_deg(k0, k0["lat"][J, I], k0["lon"][J, I]))
    # the 10 m winds (heightAboveGround 10, also grid-relative) are the lowest level
    u[-1], v[-1], gh[-1] = (next(v[J, I] for k, v in raw if k["shortName"] == n)
                            for n in ("10u", "10v", "orog"))
    gh[-1] += 10.0
    levels = sorted(u)
    z = np.array([gh[p] for p in levels]) - orog
    ue = np.array([u[p] * np.cos(a) + v[p] * np.sin(a) for p in levels])
    vn = np.array([v[p] * np.cos(a) - u[p] * np.sin(a) for p in levels])
    keep = z >= 0
    order = np.argsort(z[keep])
    node = grid.velocity_ms[np.argmin(np.abs(grid.x_m)), np.argmin(np.abs(grid.y_m))]
    assert abs(np.degrees(a)) > 3          # the rotation matters at this column
    h = grid.altitude_m
    np.testing.assert_allclose(node[:, 1], np.interp(h, z[keep][order], ue[keep][order]),
                               atol=1e-4)
    np.testing.assert_allclose(node[:, 0], np.interp(h, z[keep][order], vn[keep][order]),
                               atol=1e-4)
    s = grid.source
    assert s["uv_relative_to_grid"] and s["grid_type"] == "lambert" and s["levels"] == 20
    assert s["surface_wind_height_m"] == 10.0
    assert np.abs(grid.velocity_ms[..., 2]).max() == 0.0   # omega (Pa/s) is not a wind
    assert s["time"] == "2018-09-17T00:00:00" and s["altitude_reference"] == "AGL"
    assert s["ground_elevation_m"] == pytest.approx(orog, abs=0.01)
    below = next(it for it in grid.qc.items if it.check == "below_ground")
    assert below.count > 0
    # cfgrib's "skipping variable ... DatasetBuildError" tracebacks stay off the terminal
    out = capfd.readouterr()
    assert "Traceback" not in out.err and "skipping" not in out.err


def test_detect_and_wrong_kind(nam, shared_data, input_error):
    assert detect_kind(nam) == "grib"
    with input_error("wind.file"):
        read_wind(shared_data / "sounding" / "metpy_20110522_OUN_12Z.txt", "grib")


def test_u_and_v_on_different_level_sets(tmp_path, nam, raw):
    """The NAM file with v's 500 hPa message left out: the message says so."""
    out = tmp_path / "nam_no_v500.grib2"
    eccodes.codes_grib_multi_support_on()      # one field per handle (see _messages)
    with open(nam, "rb") as fh, open(out, "wb") as dst:
        while (h := eccodes.codes_grib_new_from_file(fh)) is not None:
            if not (eccodes.codes_get(h, "shortName") == "v" and eccodes.codes_get(
                    h, "typeOfLevel") == "isobaricInhPa" and eccodes.codes_get(h, "level") == 500):
                one = eccodes.codes_clone(h)      # one field per message
                eccodes.codes_write(one, dst)
                eccodes.codes_release(one)
            eccodes.codes_release(h)
    with pytest.raises(InputError, match="u on 19 levels.*v on 18 levels.*same levels"):
        read_wind(out, **OPTS)


def test_wind_inspect_reads_the_nam_without_library_noise(nam, capfd):
    """Issue 14: `airdrop wind inspect` refused this file after printing cfgrib's
    DatasetBuildError traceback.  Now: exit 0, the rotation reported, nothing on stderr."""
    from airdrop.cli import main

    try:
        main(["wind", "inspect", str(nam), "--origin", "30,-90", "--resolution", "40000"])
        code = 0
    except SystemExit as exc:
        code = exc.code
    out = capfd.readouterr()
    assert code == 0, out.err
    assert "grib" in out.out and "lambert" in out.out and "2018-09-17T00:00:00" in out.out
    assert out.err.strip() == "", out.err


def test_real_file_with_u_and_v_on_different_levels(input_error):
    """cfgrib's own sample of the case (tests/data/weather, from the cfgrib 0.9.15.1 sdist):
    before, the reader said v was missing."""
    from pathlib import Path

    f = Path(__file__).resolve().parents[1] / "data/weather/cfgrib_uv_on_different_levels.grib"
    with input_error(f"{f.name}: u/v levels") as info:
        read_wind(f, ground_elevation_m=0.0)
    assert "u on 5 levels (1000, 850, 700, 500, 400), v on 3 levels (1000, 700, 500)" in str(
        info.value)
