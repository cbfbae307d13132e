"""Bad cost-map input: one-line InputError naming the field; the CLI exits 2 and writes
nothing.  Cases of issue 6: an empty or unreadable map file, a self-intersecting polygon, an
impact point off the road network, a region with no roads, a grid over 4,000 x 4,000."""

import pytest

from airdrop.costmap import compute_costmap, load_map, parse_costmap
from airdrop.errors import InputError

REGION = [[26.936, 60.5245], [26.956, 60.5245], [26.956, 60.5345], [26.936, 60.5345]]
IMPACT = [26.9397482, 60.529977]  # on Hurukselantie


def test_empty_map_file(one_line, tmp_path):
    p = tmp_path / "empty.geojson"
    p.write_text("")
    with pytest.raises(InputError) as e:
        load_map(p)
    one_line(e, "costmap.map", "empty")


@pytest.mark.parametrize("name,content", [("bad.osm.pbf", b"\x00\x01 not a pbf" * 50),
                                          ("bad.geojson", b"{ this is not json"),
                                          ("bad.osm", b"<osm><way id='1'><nd ref="),
                                          ("none.geojson",
                                           b'{"type": "FeatureCollection", "features": []}')])
def test_unreadable_map_files(one_line, tmp_path, name, content):
    p = tmp_path / name
    p.write_bytes(content)
    with pytest.raises(InputError) as e:
        load_map(p)
    one_line(e, "costmap.map")


def test_missing_map_file(one_line, tmp_path):
    with pytest.raises(InputError) as e:
        compute_costmap({"map": str(tmp_path / "nope.osm.pbf"), "roads": {
            "all_roads_equal": True}})
    one_line(e, "costmap.map", "existing")


def test_self_intersecting_polygon_names_the_zone(one_line):
    bowtie = [[26.94, 60.52], [26.95, 60.53], [26.95, 60.52], [26.94, 60.53]]
    square = [[26.94, 60.52], [26.95, 60.52], [26.95, 60.53], [26.94, 60.53]]
    zones = [{"level": "low", "polygon": square}, {"level": "high", "polygon": square},
             {"level": "medium", "polygon": bowtie}]
    with pytest.raises(InputError) as e:
        parse_costmap({"mode": "zones", "zones": zones})
    one_line(e, "costmap.zones[2].polygon", "self-intersecting")
    with pytest.raises(InputError) as e:
        parse_costmap({"roads": {"region": bowtie, "all_roads_equal": True}})
    one_line(e, "costmap.roads.region", "self-intersecting")


def test_grid_over_4000_cells(one_line):
    with pytest.raises(InputError) as e:
        parse_costmap({"shape": [4001, 10], "roads": {"all_roads_equal": True}})
    one_line(e, "costmap.shape", "4001", "4000")


def test_impact_point_off_the_road_network(one_line):
    spec = {"roads": {"region": REGION, "impact_point": [26.9455, 60.5320]}}  # in a field
    with pytest.raises(InputError) as e:
        compute_costmap(spec)
    one_line(e, "costmap.roads.impact_point", "road network")


def test_impact_point_outside_the_grid(one_line):
    spec = {"roads": {"region": REGION, "impact_point": [26.966, 60.5380]}}
    with pytest.raises(InputError) as e:
        compute_costmap(spec)
    one_line(e, "costmap.roads.impact_point", "inside the grid")


def test_region_with_no_roads(one_line):
    # a small square in the field west of Hurukselantie: no road runs through it
    field = [[26.9330, 60.5255], [26.9345, 60.5255], [26.9345, 60.5262], [26.9330, 60.5262]]
    with pytest.raises(InputError) as e:
        compute_costmap({"roads": {"region": field, "all_roads_equal": True,
                                   "highways": ["motorway"]}})
    one_line(e, "costmap.roads.region", "no roads")


def test_other_spec_errors_are_one_line(one_line):
    cases = [({"mode": "roads"}, "roads.impact_point is required"),
             ({"crs": "EPSG:99999999", "roads": {"all_roads_equal": True}}, "costmap.crs"),
             ({"origin": [95.0, 0.0], "roads": {"all_roads_equal": True}}, "costmap.origin"),
             ({"roads": {"all_roads_equal": True, "upsample": 4}}, "costmap.roads.upsample"),
             ({"zones": [{"level": "top", "polygon": REGION}]}, "costmap.zones[0].level"),
             ({"colour": "red"}, "costmap.colour"),
             ({"roads": {"impact_point": [200.0, 60.5]}}, "roads.impact_point")]
    for data, part in cases:
        with pytest.raises(InputError) as e:
            parse_costmap(data)
        one_line(e, part)


def test_cli_exit_2_and_nothing_written(tmp_path, capsys):
    from airdrop.cli import main

    spec = tmp_path / "c.toml"
    spec.write_text('[costmap]\nshape = [4001, 10]\n[costmap.roads]\nall_roads_equal = true\n')
    out, png = tmp_path / "c.nc", tmp_path / "c.png"
    with pytest.raises(SystemExit) as e:
        main(["costmap", str(spec), "-o", str(out), "--plot", str(png)])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "costmap.shape" in err and "\n" not in err
    # an impact point off the network fails after parsing: still nothing written
    spec.write_text('[costmap]\n[costmap.roads]\nimpact_point = [26.9455, 60.5320]\n'
                    f'region = {REGION}\n')
    with pytest.raises(SystemExit) as e:
        main(["costmap", str(spec), "-o", str(out), "--plot", str(png)])
    assert e.value.code == 2
    assert "costmap.roads.impact_point" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.toml"]
