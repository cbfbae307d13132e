"""The web studio's HTTP API (airdrop.studio.create_app) through an in-process client.

What is checked against something independent: the preview's PNG decodes (with Pillow, not the
studio's encoder) to the cost map :func:`airdrop.costmap.compute_costmap` computes for the same
table, the map endpoint holds what :func:`airdrop.costmap.load_map` reads, saved scenarios are
read back by :func:`airdrop.scenario.load_scenario`, and every refused path or upload leaves
the working folder as it was.
"""

from __future__ import annotations

import base64
import hashlib
import io
import json
import time
import warnings

import numpy as np
import pytest

with warnings.catch_warnings():  # starlette asks for httpx2 at import; httpx works the same
    warnings.simplefilter("ignore")
    from fastapi.testclient import TestClient

from airdrop.costmap import compute_costmap, load_map
from airdrop.scenario import load_scenario
from airdrop.studio import create_app

# A field of the bundled Kotka extract (lon, lat) and a point on Hurukselantie (examples/
# costmap_roads.toml), © OpenStreetMap contributors (ODbL).
REGION = [[26.936, 60.5245], [26.956, 60.5245], [26.956, 60.5345], [26.936, 60.5345]]
ON_ROAD = [26.9397482, 60.529977]
SQUARE = [[26.944, 60.526], [26.948, 60.526], [26.948, 60.528], [26.944, 60.528]]


def _files(folder):
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*"))


TOKEN = "test-token-of-this-launch"


@pytest.fixture
def studio(tmp_path):
    work = tmp_path / "work"
    work.mkdir()
    app = create_app(work, max_upload_bytes=64 * 1024, allowed_hosts=["testserver"],
                     token=TOKEN)
    with TestClient(app, headers={"X-Airdrop-Token": TOKEN}) as client:
        yield client, work


def _spec(**kw):
    spec = {"map": "builtin:kotka", "origin": [60.53, 26.95], "mode": "roads", "shape": [60, 50],
            "roads": {"region": REGION, "impact_point": ON_ROAD}}
    spec.update(kw)
    return spec


def _one_line(r, status, *words, field=None):
    """An error answer: one line in the page's words, no server path, naming its field."""
    assert r.status_code == status, r.text
    body = r.json()
    detail = body["detail"]
    assert isinstance(detail, str) and "\n" not in detail, detail
    assert isinstance(body.get("field"), str) and body["field"], body
    assert "/tmp" not in detail and "/work" not in detail and "/home" not in detail, detail
    for w in words:
        assert w in detail, detail
    if field is not None:
        assert body["field"] == field, body
    return detail


def test_page_and_assets_are_bundled(studio):
    client, _ = studio
    page = client.get("/")
    assert page.status_code == 200 and "text/html" in page.headers["content-type"]
    html = page.text
    for asset in ("/static/studio.js", "/static/studio.css"):
        assert asset in html
        r = client.get(asset)
        assert r.status_code == 200 and len(r.text) > 1000
        # offline: no script, style or font comes from another host
        assert "http://" not in r.text.replace("http://www.w3.org/2000/svg", "")
        assert "https://" not in r.text
    assert "https://" not in html and "http://" not in html.replace(
        "http://www.w3.org/2000/svg", "")
    assert "© OpenStreetMap contributors (ODbL)" in html


def test_command_refuses_bad_options(tmp_path, capsys):
    from airdrop.cli import main

    for args, words in ((["--workdir", str(tmp_path / "nope")], "--workdir"),
                        (["--workdir", str(tmp_path), "--tiles", "https://x.org/t.png"],
                         "{z}")):
        with pytest.raises(SystemExit) as exc:
            main(["studio", *args])
        assert exc.value.code == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("error: --") and words in err and "\n" not in err


def test_default_map_is_the_bundled_extract(studio):
    client, _ = studio
    r = client.get("/api/map")
    assert r.status_code == 200
    body = r.json()
    md = load_map("builtin:kotka")
    gj = body["geojson"]
    roads = [f for f in gj["features"] if f["geometry"]["type"] == "LineString"]
    areas = [f for f in gj["features"] if f["geometry"]["type"] == "Polygon"]
    assert len(roads) == len(md.roads) == body["roads"] > 100
    assert len(areas) == len(md.areas) == body["areas"]
    assert gj["attribution"] == body["credit"] == "© OpenStreetMap contributors (ODbL)"
    lon = np.array([c[0] for f in roads for c in f["geometry"]["coordinates"]])
    lat = np.array([c[1] for f in roads for c in f["geometry"]["coordinates"]])
    w, s, e, n = body["bounds"]
    assert lon.min() >= w - 1e-7 and lon.max() <= e + 1e-7
    assert lat.min() >= s - 1e-7 and lat.max() <= n + 1e-7
    assert 60.52 < body["origin"][0] < 60.54 and 26.93 < body["origin"][1] < 26.97
    assert {f["properties"]["highway"] for f in roads} == set(md.highways)


def _decode(png_b64):
    from PIL import Image

    img = Image.open(io.BytesIO(base64.b64decode(png_b64)))
    assert img.mode == "RGBA"
    return np.asarray(img)


def test_preview_is_the_cost_map(studio):
    client, work = studio
    spec = _spec(exclusions=[{"polygon": SQUARE}])
    r = client.post("/api/preview", json=spec)
    assert r.status_code == 200, r.text
    body = r.json()
    cm = compute_costmap(spec, work)
    assert body["shape"] == [60, 50]
    assert body["hash"] == hashlib.sha1(np.ascontiguousarray(cm.values)).hexdigest()
    img = _decode(body["png"])
    assert img.shape == (60, 50, 4)
    # north up: image row 0 is the northernmost row of cells; value 0 is transparent
    np.testing.assert_array_equal(img[::-1, :, 3] == 0, cm.values <= 0)
    assert cm.layers["exclusion"].any()
    assert np.all(img[::-1][cm.layers["exclusion"]][:, 3] == 0)
    # brighter colour for a higher value (inferno is monotone in lightness)
    lum = img[..., :3].astype(float) @ [0.299, 0.587, 0.114]
    v = cm.values[::-1]
    lit = v > 0
    assert np.corrcoef(v[lit], lum[lit])[0, 1] > 0.9
    # the bounds are the grid's corners in lon/lat, around the region
    b = body["bounds"]
    assert b["west"] == pytest.approx(26.936, abs=2e-4)
    assert b["east"] == pytest.approx(26.956, abs=2e-4)
    assert b["south"] == pytest.approx(60.5245, abs=1e-4)
    assert b["north"] == pytest.approx(60.5345, abs=1e-4)
    # drawing another polygon changes the preview
    r2 = client.post("/api/preview", json=_spec())
    assert r2.json()["hash"] != body["hash"]


def test_bad_specs_answer_one_line(studio):
    client, work = studio
    before = _files(work)
    _one_line(client.post("/api/preview", json=_spec(shape=[4001, 10])), 400,
              "Grid", "4000", field="costmap.shape")
    bow_tie = [[26.94, 60.526], [26.948, 60.528], [26.948, 60.526], [26.94, 60.528]]
    _one_line(client.post("/api/preview", json=_spec(exclusions=[{"polygon": bow_tie}])), 400,
              "Exclusion zones", "self-intersecting", field="costmap.exclusions[0].polygon")
    field = [26.9362, 60.5253]  # 240 m from the nearest road of the region
    _one_line(client.post("/api/preview", json=_spec(roads={"region": REGION,
                                                            "impact_point": field})),
              400, "Impact point", "road network", field="costmap.roads.impact_point")
    empty = [[26.9365, 60.5248], [26.9385, 60.5248], [26.9385, 60.5258], [26.9365, 60.5258]]
    _one_line(client.post("/api/preview", json=_spec(roads={"region": empty,
                                                            "all_roads_equal": True})),
              400, "Road-network region", "no roads", field="costmap.roads.region")
    _one_line(client.post("/api/preview", json=_spec(mode="tiles")), 400, "Mode",
              field="costmap.mode")
    _one_line(client.post("/api/preview", json=_spec(map="/etc/passwd")), 403, "Map",
              field="costmap.map")
    _one_line(client.post("/api/preview", json=_spec(map="../x.osm")), 403, field="costmap.map")
    _one_line(client.get("/api/map", params={"map": "../../etc/x.osm"}), 403,
              field="costmap.map")
    _one_line(client.get("/api/map", params={"map": "maps/none.osm.pbf"}), 400,
              field="costmap.map")
    _one_line(client.post("/api/preview", content=b"[1, 2]",
                          headers={"content-type": "application/json"}), 400, "JSON object")
    _one_line(client.post("/api/preview", content=b"{not json",
                          headers={"content-type": "application/json"}), 400, "not valid JSON")
    assert _files(work) == before


def _scenario(client, **costmap):
    sc = client.get("/api/config").json()["default_scenario"]
    sc["costmap"] = _spec(**costmap)
    if "origin" in sc["costmap"]:  # one frame for map and drop, as the page sends it
        lat, lon = sc["costmap"]["origin"]
        sc["site"] = {"latitude_deg": lat, "longitude_deg": lon}
    return sc


def test_save_and_load_round_trip(studio):
    client, work = studio
    sc = _scenario(client, constant=[{"polygon": SQUARE, "name": "field"}])
    sc["montecarlo"]["runs"] = 12
    r = client.post("/api/scenario/save", json={"path": "plans/kotka.toml", "scenario": sc})
    assert r.status_code == 200, r.text
    assert r.json()["path"] == "plans/kotka.toml"
    path = work / "plans" / "kotka.toml"
    on_disk = load_scenario(path)  # the CLI's reader takes the file as it is
    assert on_disk.montecarlo.runs == 12
    assert on_disk.costmap.constant[0].name == "field"
    assert [list(p) for p in on_disk.costmap.constant[0].polygon] == SQUARE
    assert list(on_disk.costmap.roads.impact_point) == ON_ROAD
    back = client.get("/api/scenario/load", params={"path": "plans/kotka.toml"})
    assert back.status_code == 200, back.text
    data = back.json()["scenario"]
    assert data["costmap"]["constant"][0]["polygon"] == SQUARE
    assert data["costmap"]["roads"]["region"] == REGION
    assert data["montecarlo"]["runs"] == 12
    # saving what was loaded gives the same file
    text = path.read_text()
    r = client.post("/api/scenario/save", json={"path": "plans/kotka.toml", "scenario": data,
                                                "overwrite": True})
    assert r.status_code == 200 and path.read_text() == text
    assert not [p for p in (work / "plans").iterdir() if p.name.startswith(".")]


def test_map_references_follow_the_scenario_folder(studio):
    client, work = studio
    (work / "maps").mkdir()
    (work / "maps" / "roads.geojson").write_text(json.dumps(_geojson()))
    sc = _scenario(client, map="maps/roads.geojson", mode="roads",
                   roads={"all_roads_equal": True})
    sc["costmap"].pop("origin")
    r = client.post("/api/scenario/save", json={"path": "a/b/s.toml", "scenario": sc})
    assert r.status_code == 200, r.text
    on_disk = load_scenario(work / "a" / "b" / "s.toml")
    assert on_disk.costmap.map == "../../maps/roads.geojson"  # relative to the file
    back = client.get("/api/scenario/load", params={"path": "a/b/s.toml"}).json()
    assert back["scenario"]["costmap"]["map"] == "maps/roads.geojson"  # relative to workdir


def test_paths_cannot_leave_the_working_folder(studio, tmp_path):
    client, work = studio
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / "secret.toml").write_text('name = "secret"\n')
    (work / "link").symlink_to(outside, target_is_directory=True)
    sc = _scenario(client)
    before, before_out = _files(work), _files(outside)
    for bad in (str(outside / "x.toml"), "../outside/x.toml", "a/../../x.toml",
                "link/x.toml", "~/x.toml"):
        detail = _one_line(client.post("/api/scenario/save", json={"path": bad, "scenario": sc}),
                           403, "Save path", "working folder", field="save.path")
        assert str(outside) not in detail and str(tmp_path) not in detail
    for bad in (str(outside / "secret.toml"), "../outside/secret.toml", "link/secret.toml"):
        detail = _one_line(client.get("/api/scenario/load", params={"path": bad}), 403,
                           field="load.path")
        assert str(outside) not in detail and "secret" not in detail.replace("secret.toml", "")
    _one_line(client.post("/api/scenario/save", json={"path": "x.txt", "scenario": sc}), 400,
              ".toml", field="save.path")
    _one_line(client.get("/api/scenario/load", params={"path": "missing.toml"}), 400,
              "existing scenario file", field="load.path")
    bad_sc = dict(sc, vehicle={"mass_kg": -3})
    _one_line(client.post("/api/scenario/save", json={"path": "x.toml", "scenario": bad_sc}),
              400, "Vehicle mass", field="vehicle.mass_kg")
    assert _files(work) == before and _files(outside) == before_out


def _geojson():
    return {"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"highway": "residential", "name": "A"},
         "geometry": {"type": "LineString",
                      "coordinates": [[26.940, 60.528], [26.950, 60.528], [26.950, 60.532]]}},
        {"type": "Feature", "properties": {"landuse": "forest"},
         "geometry": {"type": "Polygon", "coordinates": [[[26.941, 60.529], [26.944, 60.529],
                                                          [26.944, 60.531], [26.941, 60.529]]]}}]}


def test_upload_is_validated_and_size_limited(studio):
    client, work = studio
    ok = json.dumps(_geojson()).encode()
    r = client.post("/api/map", params={"name": "my roads.geojson"}, content=ok)
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["map"] == "maps/my_roads.geojson" and body["roads"] == 1 and body["areas"] == 1
    assert (work / "maps" / "my_roads.geojson").read_bytes() == ok
    # the uploaded map can be previewed at once
    spec = {"map": body["map"], "mode": "roads", "shape": [30, 30],
            "roads": {"all_roads_equal": True}}
    assert client.post("/api/preview", json=spec).status_code == 200
    before = _files(work)
    _one_line(client.post("/api/map", params={"name": "empty.geojson"}, content=b""), 400,
              "empty")
    _one_line(client.post("/api/map", params={"name": "junk.osm.pbf"},
                          content=b"\x00\x01 not a pbf" * 50), 400, field="costmap.map")
    _one_line(client.post("/api/map", params={"name": "junk.geojson"}, content=b"{\"type\": 1"),
              400, field="costmap.map")
    _one_line(client.post("/api/map", params={"name": "big.geojson"},
                          content=b" " * (64 * 1024 + 1)), 413, "65536")
    _one_line(client.post("/api/map", params={"name": "script.sh"}, content=ok), 400, ".geojson",
              field="map upload name")
    # nothing half-written: no new file, no leftover temporary folder
    assert _files(work) == before


def _run(client, work, policies, runs):
    sc = _scenario(client, shape=[40, 40], exclusions=[{"polygon": SQUARE}])
    sc["planner"].update(samples=3000, bins=[24, 24], resolution_m=20.0)
    sc["montecarlo"].update(runs=runs, policies=policies)
    r = client.post("/api/run", json={"scenario": sc})
    assert r.status_code == 200, r.text
    jid = r.json()["id"]
    _one_line(client.post("/api/run", json={"scenario": sc}), 409, "one run at a time")
    seen = []
    t0 = time.time()
    while time.time() - t0 < 600:
        s = client.get(f"/api/run/{jid}").json()
        seen.append(s["fraction"])
        if s["state"] in ("done", "failed", "cancelled"):
            break
        time.sleep(0.2)
    assert s["state"] == "done", s["error"]
    assert s["progress"] == 1.0 and s["message"] == "finished"
    assert s["fraction"] == 1.0 and seen == sorted(seen)
    m = s["metrics"]
    assert set(m) == set(policies)
    folder = work / "studio-runs" / jid
    on_disk = json.loads((folder / "metrics.json").read_text())["metrics"]
    for name in m:
        assert m[name]["runs"] == runs and m[name]["cep50_m"] > 0
        assert m[name]["cep50_m"] == pytest.approx(on_disk[name]["cep50_m"])
        assert m[name]["exclusion_hits"] == on_disk[name]["exclusion_hits"]
        assert "road_median_m" in m[name]  # road mode: the roads went to the metrics
    # the run flew the cost map the preview shows
    from airdrop.costmap import read_costmap
    from airdrop.distributions import Raster

    flown = read_costmap(folder / "costmap.nc")
    preview = client.post("/api/preview", json=sc["costmap"]).json()
    assert hashlib.sha1(np.ascontiguousarray(flown.values)).hexdigest() == preview["hash"]
    # the mean cost-map value at the impacts, recomputed from the impacts file
    import csv

    rows = list(csv.DictReader(io.StringIO((folder / "impacts.csv").read_text())))
    raster = Raster(flown.x, flown.y, flown.values)
    for name in m:
        xy = np.array([[float(r["impact_x_m"]), float(r["impact_y_m"])] for r in rows
                       if r["policy"] == name])
        assert len(xy) == runs
        assert m[name]["mean_costmap_value"] == pytest.approx(
            float(raster.density(xy[:, 0], xy[:, 1]).mean()), rel=1e-9)
    assert {"campaign", "costmap", "summary", "metrics"} <= set(s["files"])
    for url in s["files"].values():
        f = client.get(url)
        assert f.status_code == 200 and len(f.content) > 100
    assert client.get(s["files"]["campaign"]).content[:8] == b"\x89PNG\r\n\x1a\n"
    # the download links of the finished run, and the scenario it flew
    assert set(s["links"]) == {"impacts.geojson", "impacts.csv", "metrics.json", "summary.md",
                               "scenario.toml"}
    for url in s["links"].values():
        assert client.get(url).status_code == 200
    flew = load_scenario(folder / "scenario.toml")
    assert flew.montecarlo.runs == runs and flew.costmap.exclusions[0].polygon
    assert json.loads(client.get(s["links"]["metrics.json"]).text)["metrics"] == on_disk
    _one_line(client.get(f"/api/run/{jid}/files/job.json"), 404, "not written")
    _one_line(client.get(f"/api/run/{jid}/files/worker.log"), 404, "not written")
    assert client.get(f"/api/run/{jid}/files/..%2F..%2Fmetrics.json").status_code == 404
    _one_line(client.get("/api/run/nope"), 404, "no run", field="run")
    # no absolute server path in what the page is served
    for name in ("metrics.json", "summary.md", "scenario.toml", "impacts.geojson"):
        assert str(work) not in (folder / name).read_text()
    return m


def test_run_with_a_bad_cost_map_fails_cleanly(studio):
    client, work = studio
    sc = _scenario(client, roads={"region": REGION, "impact_point": [26.9362, 60.5253]})
    jid = client.post("/api/run", json={"scenario": sc}).json()["id"]
    t0 = time.time()
    while (s := client.get(f"/api/run/{jid}").json())["state"] not in ("done", "failed"):
        assert time.time() - t0 < 90
        time.sleep(0.1)
    assert s["state"] == "failed" and "\n" not in s["error"]
    assert s["field"] == "costmap.roads.impact_point" and "road network" in s["error"]
    assert s["error"].startswith("Impact point")
    # the failed run leaves only its record: nothing that looks like a finished run
    assert _files(work / "studio-runs") == [jid, f"{jid}/run.json"]
    assert json.loads((work / "studio-runs" / jid / "run.json").read_text())["state"] == "failed"
    bad = dict(sc, montecarlo={"runs": 0})
    _one_line(client.post("/api/run", json={"scenario": bad}), 400, "Runs per policy",
              field="montecarlo.runs")


def test_run_monte_carlo_fixed_policy(studio):
    """A tiny run (8 drops, no planning): cost map -> CARP -> campaign -> files."""
    client, work = studio
    _run(client, work, ["fixed"], 8)


@pytest.mark.slow
def test_run_plan_and_monte_carlo(studio):
    """Plan + fixed and optimized policies on the same draws (about a minute on 2 cores): the
    optimizer lands where the cost map is higher."""
    client, work = studio
    m = _run(client, work, ["fixed", "optimized"], 12)
    assert m["optimized"]["mean_costmap_value"] > m["fixed"]["mean_costmap_value"]
