"""The studio's terrain upload (issue 19): ``POST /api/terrain?name=FILE`` keeps a file in the
working folder's ``terrain/`` only once airdrop.terrain has read it, answers its summary
without the file's contents or a server path, and passes the studio's token/origin checks
(as the wind upload, tests/integration/test_studio_runs.py)."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
import xarray as xr

with warnings.catch_warnings():  # starlette asks for httpx2 at import; httpx works the same
    warnings.simplefilter("ignore")
    from fastapi.testclient import TestClient

from airdrop.studio import create_app

TOKEN = "token-for-the-terrain-tests"


def _client(work, **kw):
    app = create_app(work, allowed_hosts=["testserver"], token=TOKEN, **kw)
    return TestClient(app, headers={"X-Airdrop-Token": TOKEN})


def test_met_em_terrain_is_uploaded_summarized_and_listed(tmp_path, met_em):
    work = tmp_path / "work"
    work.mkdir()
    data = met_em.read_bytes()
    with _client(work) as client:
        r = client.post("/api/terrain", params={"name": "../" + met_em.name}, content=data)
        assert r.status_code == 200, r.text
        up = r.json()
        assert up["file"] == f"terrain/{met_em.name}" and up["kind"] == "wrf"
        assert up["scenario"] == {"kind": "wrf", "file": up["file"]}
        rows = dict(map(tuple, up["summary"]))
        with xr.open_dataset(met_em) as ds:
            hgt = ds.HGT_M.values
        # the summary's elevation range is the file's HGT_M range read with xarray (0.1 m text)
        assert f"{float(np.min(hgt)):.1f} to {float(np.max(hgt)):.1f} m" in rows["elevation"]
        assert rows["file"] == up["file"]
        assert str(work) not in r.text and str(met_em.parent) not in r.text
        assert "/tmp" not in r.text
        assert (work / up["file"]).read_bytes() == data
        assert client.get("/api/terrains").json() == {"files": [up["file"]]}
        # other bytes under the same name need overwrite
        r = client.post("/api/terrain", params={"name": met_em.name}, content=b"x" * 100)
        assert r.status_code in (400, 409)
        assert (work / up["file"]).read_bytes() == data


def test_bad_terrain_is_refused_and_nothing_kept(tmp_path):
    work = tmp_path / "work"
    work.mkdir()
    secret = b"SECRET-LINE-42 not a raster\n" * 10
    with _client(work) as client:
        r = client.post("/api/terrain", params={"name": "dem.tif"}, content=secret)
        assert r.status_code == 400, r.text
        assert "SECRET-LINE-42" not in r.text and str(work) not in r.text
        assert "\n" not in r.json()["detail"]
        assert not (work / "terrain" / "dem.tif").exists()
        assert client.post("/api/terrain", params={"name": "x.toml"},
                           content=b"1").status_code == 400
        assert client.post("/api/terrain", params={"name": "e.tif"},
                           content=b"").status_code == 400
        assert client.get("/api/terrains").json() == {"files": []}


def test_terrain_upload_needs_token_and_own_origin_and_fits_the_limit(tmp_path):
    work = tmp_path / "work"
    work.mkdir()
    with _client(work, max_upload_bytes=1000) as client:
        r = client.post("/api/terrain", params={"name": "dem.tif"}, content=b"0" * 2000)
        assert r.status_code == 413
        r = client.post("/api/terrain", params={"name": "dem.tif"}, content=b"0" * 10,
                        headers={"X-Airdrop-Token": "wrong"})
        assert r.status_code == 403
        r = client.post("/api/terrain", params={"name": "dem.tif"}, content=b"0" * 10,
                        headers={"Origin": "http://evil.example"})
        assert r.status_code == 403
    assert not (work / "terrain" / "dem.tif").exists()


@pytest.mark.slow  # ~40 s: a whole studio run (cost map, CARP, 16 flights, files)
def test_studio_run_lands_on_the_uploaded_terrain(tmp_path, met_em):
    """The page's run of a scenario naming uploaded files: the met_em as wind and terrain, a
    drawn high zone round the drop zone (the example terrain_colorado.toml, 8 runs)."""
    import time
    import tomllib
    from importlib import resources

    work = tmp_path / "work"
    work.mkdir()
    example = resources.files("airdrop") / "examples" / "terrain_colorado.toml"
    sc = tomllib.loads(example.read_text())
    with _client(work) as client:
        w = client.post("/api/wind", params={"name": met_em.name}, content=met_em.read_bytes())
        t = client.post("/api/terrain", params={"name": met_em.name},
                        content=met_em.read_bytes())
        assert w.status_code == 200 and t.status_code == 200, (w.text, t.text)
        sc["wind"]["file"] = w.json()["file"]
        sc["terrain"] = t.json()["scenario"]
        lat, lon, d = 39.7056, -107.2903, 0.004
        sc["costmap"] = {"origin": [lat, lon], "mode": "zones", "shape": [40, 40],
                         "zones": [{"polygon": [[lon - d, lat - d], [lon + d, lat - d],
                                                [lon + d, lat + d], [lon - d, lat + d]],
                                    "level": "high"}]}
        sc["planner"]["distribution"] = {"purpose": "inverse_cost",
                                         "components": [{"kind": "costmap"}]}
        sc["montecarlo"].update(runs=8, workers=1)
        r = client.post("/api/run", json={"scenario": sc})
        assert r.status_code == 200, r.text
        jid = r.json()["id"]
        t0 = time.time()
        while time.time() - t0 < 240:
            s = client.get(f"/api/run/{jid}").json()
            if s["state"] in ("done", "failed", "cancelled"):
                break
            time.sleep(0.25)
        assert s["state"] == "done", s
        assert "terrain_impacts" in s["files"]
        doc = json.loads((work / "studio-runs" / jid / "metrics.json").read_text())
    ref = doc["altitude_reference"]
    assert ref["datum_source"] == "the terrain's elevation at the frame origin"
    with xr.open_dataset(met_em) as ds:
        hgt = ds.HGT_M.values
    assert float(hgt.min()) < ref["datum_elevation_m"] < float(hgt.max())
    import csv as _csv
    import io

    text = (work / "studio-runs" / jid / "impacts.csv").read_text()
    rows = list(_csv.DictReader(io.StringIO(text)))
    assert len(rows) == 16
    elev = np.array([float(r["impact_ground_elevation_m"]) for r in rows])
    assert np.all((elev >= float(hgt.min())) & (elev <= float(hgt.max())))
