"""Input files validated on read with one-line errors (issue 15): slices files (``montecarlo
--slices``, :func:`airdrop.planner.open_slices`) and onboard slice tables (``.npz``), cost-map
map files (coordinates in range), cost-map zones (must overlap the grid), planner polygons
(valid, with shapely's reason).  Every case here crashed or passed silently before."""

import json

import numpy as np
import pytest
import xarray as xr

from airdrop.distributions import Region
from airdrop.errors import InputError
from airdrop.onboard import SliceTable
from airdrop.planner import Slices, open_slices
from airdrop.planner.slices import SLICES_FORMAT_VERSION


def good_slices(p=4, q=3):
    alt = np.array([600.0, 560.0, 520.0])
    xe = np.repeat(np.linspace(-100.0, 100.0, p + 1)[None], 3, 0)
    ye = np.repeat(np.linspace(1000.0, 1090.0, q + 1)[None], 3, 0)
    d = np.random.default_rng(0).random((3, p, q)) * 1e-4
    return Slices(alt, xe, ye, d, {"purpose": "inverse_cost", "estimator": "mass"})


def _write(ds, path):
    ds.to_netcdf(path)
    return path


def _bad_files(tmp):
    """(name, path, text the message must hold) for each kind of bad slices file."""
    good = good_slices().to_dataset()
    out = []
    path = tmp / "good.nc"
    _write(good, path)
    raw = path.read_bytes()

    def case(name, make, expect):
        f = tmp / f"{name}.nc"
        make(f)
        out.append((name, f, expect))

    case("missing", lambda f: None, "existing slices file")
    case("empty", lambda f: f.write_bytes(b""), "cannot read")
    case("truncated", lambda f: f.write_bytes(raw[: len(raw) // 2]), "cannot read")
    case("garbage", lambda f: f.write_bytes(b"not a netcdf file at all\n" * 40), "cannot read")
    case("json", lambda f: f.write_text(json.dumps({"density": [1, 2]})), "cannot read")
    case("costmap", lambda f: _write(xr.Dataset(
        {"cost": (("x_m", "y_m"), np.ones((3, 4)))},
        coords={"x_m": [0.0, 1.0, 2.0], "y_m": [0.0, 1.0, 2.0, 3.0]}), f), "cost map")
    case("no_density", lambda f: _write(good.drop_vars("density"), f), "has no density")
    case("transposed", lambda f: _write(good.assign(
        density=(("altitude_m", "j", "i"), good.density.values.transpose(0, 2, 1))), f),
        "slices.density")
    dn = good.density.values.copy()
    dn[1, 2, 1] = np.nan
    case("nan", lambda f: _write(good.assign(density=(good.density.dims, dn)), f),
         "slices.density")
    dneg = good.density.values.copy()
    dneg[0, 0, 0] = -1e-5
    case("negative", lambda f: _write(good.assign(density=(good.density.dims, dneg)), f),
         ">= 0")
    case("zero", lambda f: _write(good.assign(density=good.density * 0.0), f), "zero everywhere")
    xe = good.x_edges_m.values.copy()
    xe[1, [1, 2]] = xe[1, [2, 1]]
    case("edges", lambda f: _write(good.assign(x_edges_m=(good.x_edges_m.dims, xe)), f),
         "slices.x_edges_m")
    case("altitudes", lambda f: _write(good.assign_coords(altitude_m=[600.0, 520.0, 560.0]), f),
         "slices.altitude_m")
    case("version", lambda f: _write(good.assign_attrs(slices_format_version=99), f),
         "slices_format_version")
    foreign = good.copy()
    foreign.attrs = {}
    case("unversioned", lambda f: _write(foreign, f), "slices_format_version")
    return out


def test_good_slices_round_trip_with_the_format_version(tmp_path):
    s = good_slices()
    path = tmp_path / "s.nc"
    s.save(path)
    with xr.open_dataset(path) as ds:
        assert ds.attrs["slices_format_version"] == SLICES_FORMAT_VERSION
    back = open_slices(path)
    np.testing.assert_array_equal(back.density, s.density)
    np.testing.assert_array_equal(back.x_edges_m, s.x_edges_m)


def test_every_kind_of_bad_slices_file_is_one_line(one_line, tmp_path):
    cases = _bad_files(tmp_path)
    assert len(cases) == 15
    for name, path, expect in cases:
        with pytest.raises(InputError) as e:
            open_slices(path)
        one_line(e, expect)


def test_the_study_reads_slices_through_the_validation(one_line, tmp_path):
    """``montecarlo --slices`` reads its file through open_slices (study.py): an all-zero file
    is refused rather than flown as an "optimized" fallback."""
    from airdrop import study

    assert study.open_slices is open_slices
    zero = good_slices()
    zero.density[:] = 0.0
    zero.save(tmp_path / "zero.nc")
    with pytest.raises(InputError) as e:
        open_slices(tmp_path / "zero.nc")
    one_line(e, "zero everywhere")


@pytest.mark.parametrize("kind", ["missing", "garbage", "no_density", "version", "zero",
                                  "nan"])
def test_bad_onboard_tables_are_one_line(one_line, tmp_path, kind):
    s = good_slices()
    good = SliceTable.from_slices(s)
    path = tmp_path / "t.npz"
    good.to_npz(path)
    with np.load(path) as f:
        assert int(f["format_version"]) == 1
        arrays = {k: f[k] for k in f.files}
    if kind == "missing":
        path = tmp_path / "nothing.npz"
    elif kind == "garbage":
        path.write_bytes(b"PK\x03\x04 garbage")
    else:
        if kind == "no_density":
            del arrays["density"]
        elif kind == "version":
            arrays["format_version"] = np.array(7)
        elif kind == "zero":
            arrays["density"] = arrays["density"] * 0.0
        elif kind == "nan":
            arrays["density"][0, 0, 0] = np.nan
        np.savez(path, **arrays)
    with pytest.raises(ValueError) as e:
        SliceTable.from_npz(path)
    assert "\n" not in str(e.value) and "slices" in str(e.value)


# -- cost maps and polygons ----------------------------------------------------------------------
def _geojson(tmp_path, coords):
    f = tmp_path / "roads.geojson"
    f.write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"highway": "primary"},
         "geometry": {"type": "LineString", "coordinates": coords}}]}))
    return f


@pytest.mark.parametrize("bad", [[926.0, 60.5], [26.9, 95.0]])
def test_map_coordinates_out_of_range_are_refused(one_line, tmp_path, bad):
    from airdrop.costmap import load_map

    f = _geojson(tmp_path, [[26.94, 60.52], bad, [26.95, 60.53]])
    with pytest.raises(InputError) as e:
        load_map(f)
    one_line(e, "costmap.map", "out of range", "longitude in [-180, 180]")
    ok = load_map(_geojson(tmp_path, [[26.94, 60.52], [26.95, 60.53]]))
    assert len(ok.roads) == 1


def test_a_zone_outside_the_grid_is_refused_not_an_all_zero_map(one_line, tmp_path):
    from airdrop.costmap import compute_costmap, parse_costmap

    f = _geojson(tmp_path, [[26.94, 60.52], [26.95, 60.53]])
    inside = [[26.941, 60.521], [26.949, 60.521], [26.949, 60.529], [26.941, 60.529]]
    far = [[27.5, 61.0], [27.6, 61.0], [27.6, 61.1], [27.5, 61.1]]
    extent = [[26.94, 60.52], [26.95, 60.53]]
    spec = dict(map=str(f), mode="zones", extent=extent, shape=[20, 20])
    good = compute_costmap(parse_costmap({**spec, "zones": [{"level": "high",
                                                              "polygon": inside}]}))
    assert good.values.max() > 0
    with pytest.raises(InputError) as e:
        compute_costmap(parse_costmap({**spec, "zones": [
            {"level": "high", "polygon": inside}, {"level": "low", "polygon": far}]}))
    one_line(e, "costmap.zones[1].polygon", "must overlap the grid")


def test_a_self_crossing_planner_polygon_is_refused_with_shapely_reason(one_line):
    """Non-zero shoelace area, but the outline crosses itself: shapely's explain_validity."""
    crossing = [[0.0, 0.0], [100.0, 0.0], [100.0, 100.0], [60.0, -50.0], [0.0, 100.0]]
    with pytest.raises(InputError) as e:
        Region(crossing)
    one_line(e, "region.vertices_xy", "valid polygon", "Self-intersection")
    assert Region([[0.0, 0.0], [100.0, 0.0], [100.0, 100.0], [0.0, 100.0]]).area_m2 == 1e4
