"""Studio runs over HTTP (issue 16): an uploaded dropsonde flown, the results as map layers,
past runs found by a later launch, cancel, and failed runs that say why without leaking.

Checked against independent things: the run's wind against the dropsonde netCDF read directly
with xarray (the release point lies upwind of the aim point), the layers against the
``impacts.geojson`` :mod:`airdrop.montecarlo.export` wrote and against geodesic distances from
pyproj's ``Geod`` (the CEP circles), and the cancelled worker against the operating system's
process table.
"""

from __future__ import annotations

import json
import math
import os
import secrets
import time
import warnings
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

with warnings.catch_warnings():  # starlette asks for httpx2 at import; httpx works the same
    warnings.simplefilter("ignore")
    from fastapi.testclient import TestClient

from airdrop.studio import create_app

TOKEN = "token-for-the-run-tests"
DROPSONDE = Path(str(resources.files("airdrop") / "data" / "D20200117_143249QC.nc"))
# Road-network region and a point on Hurukselantie in the bundled Kotka extract (as in
# test_studio_api.py), © OpenStreetMap contributors (ODbL).
REGION = [[26.936, 60.5245], [26.956, 60.5245], [26.956, 60.5345], [26.936, 60.5345]]
ON_ROAD = [26.9397482, 60.529977]
# An exclusion zone starting ~20 m east of the aim point: a fixed-altitude campaign lands in it
NEXT_TO_AIM = [[ON_ROAD[0] + 0.0004, ON_ROAD[1] - 0.004], [ON_ROAD[0] + 0.012, ON_ROAD[1] - 0.004],
               [ON_ROAD[0] + 0.012, ON_ROAD[1] + 0.004], [ON_ROAD[0] + 0.0004, ON_ROAD[1] + 0.004]]


def _client(work):
    app = create_app(work, allowed_hosts=["testserver"], token=TOKEN)
    return TestClient(app, headers={"X-Airdrop-Token": TOKEN})


def _small(client, runs=8):
    sc = client.get("/api/config").json()["default_scenario"]
    sc["costmap"].update(shape=[40, 40], roads={"region": REGION, "impact_point": ON_ROAD},
                         exclusions=[{"polygon": NEXT_TO_AIM}])
    sc["planner"].update(samples=3000, bins=[24, 24], resolution_m=20.0)
    sc["montecarlo"].update(runs=runs, policies=["fixed"])
    return sc


def _wait(client, jid, timeout=240):
    t0 = time.time()
    while time.time() - t0 < timeout:
        s = client.get(f"/api/run/{jid}").json()
        if s["state"] in ("done", "failed", "cancelled"):
            return s
        time.sleep(0.25)
    raise AssertionError(f"run {jid} did not end in {timeout} s: {s}")


def _geod_m(lon0, lat0, lon1, lat1):
    from pyproj import Geod

    return Geod(ellps="WGS84").inv(lon0, lat0, lon1, lat1)[2]


def test_uploaded_dropsonde_is_flown_and_drawn(tmp_path):
    import xarray as xr

    work = tmp_path / "work"
    work.mkdir()
    with _client(work) as client:
        # upload the dropsonde netCDF as a file, as the page does
        r = client.post("/api/wind", params={"name": DROPSONDE.name},
                        content=DROPSONDE.read_bytes())
        assert r.status_code == 200, r.text
        up = r.json()
        assert up["file"] == f"winds/{DROPSONDE.name}" and up["kind"] == "dropsonde"
        assert up["gridded"] is False
        rows = dict(map(tuple, up["summary"]))
        assert rows["altitude levels"] == "2130"  # the netCDF's valid levels (ASPEN QC file)
        assert str(work) not in r.text and "/tmp" not in r.text
        assert up["qc"] is None or {"verdict", "items"} <= set(up["qc"])
        assert (work / up["file"]).read_bytes() == DROPSONDE.read_bytes()
        png = client.get(up["plot"])
        assert png.status_code == 200 and png.content[:8] == b"\x89PNG\r\n\x1a\n"
        winds = client.get("/api/winds").json()
        assert winds["files"] == [up["file"]]
        assert "bundled:p3_dropsonde_20200117.csv" in [b["file"] for b in winds["bundled"]]
        # the same bytes again are fine; other bytes under the same name need overwrite
        assert client.post("/api/wind", params={"name": DROPSONDE.name},
                           content=DROPSONDE.read_bytes()).status_code == 200
        csv = resources.files("airdrop") / "data" / "p3_dropsonde_20200117.csv"
        r = client.post("/api/wind", params={"name": DROPSONDE.name},
                        content=csv.read_bytes())
        assert r.status_code == 409 and r.json()["code"] == "exists"
        assert (work / up["file"]).read_bytes() == DROPSONDE.read_bytes()

        sc = _small(client)
        sc["wind"] = {"kind": "file", "file": up["file"]}
        jid = client.post("/api/run", json={"scenario": sc}).json()["id"]
        s = _wait(client, jid)
        assert s["state"] == "done", s
        layers = client.get(f"/api/run/{jid}/layers")
        assert layers.status_code == 200, layers.text
        gj = layers.json()
        exported = json.loads((work / "studio-runs" / jid / "impacts.geojson").read_text())
        metrics = s["metrics"]["fixed"]

    by = {}
    for f in gj["features"]:
        by.setdefault(f["properties"]["layer"], []).append(f)
    assert set(by) == {"release_box", "carp", "line_of_control", "aim_point", "impacts", "cep",
                       "exclusion_hits"}
    # impacts and aim point are where the exported impacts.geojson puts them (1e-7 deg ~ 1 cm)
    theirs = {f["properties"]["run"]: f["geometry"]["coordinates"] for f in exported["features"]
              if f["properties"]["kind"] == "impact" and f["geometry"]}
    ours = {f["properties"]["run"]: f["geometry"]["coordinates"] for f in by["impacts"]}
    assert set(ours) == set(theirs) and len(ours) == 8
    for k in ours:
        np.testing.assert_allclose(ours[k], theirs[k], atol=1.5e-7)
    target = next(f for f in exported["features"] if f["properties"]["kind"] == "target")
    aim = by["aim_point"][0]["geometry"]["coordinates"]
    np.testing.assert_allclose(aim, target["geometry"]["coordinates"], atol=1.5e-7)
    # the aim point is the impact point the page placed (the CEPs are centred on it)
    assert _geod_m(*aim, *ON_ROAD) < 0.5
    # CEP circles: every vertex radius_m from the aim point on the ellipsoid; by the CEP's
    # definition half the impacts are inside the 50 % one
    assert sorted(f["properties"]["level"] for f in by["cep"]) == [50, 90]
    for f in by["cep"]:
        r = f["properties"]["radius_m"]
        assert r == pytest.approx(metrics[f"cep{f['properties']['level']}_m"])
        ring = f["geometry"]["coordinates"][0]
        d = [_geod_m(*aim, *p) for p in ring]
        assert max(abs(x - r) for x in d) < 0.05 + 1e-5 * r  # plane vs ellipsoid, rounding
    r50 = next(f["properties"]["radius_m"] for f in by["cep"] if f["properties"]["level"] == 50)
    dist = np.array([_geod_m(*aim, *p) for p in ours.values()])
    assert (dist <= r50 + 0.05).sum() >= 4 and (dist < r50 - 0.05).sum() <= 4
    # exclusion hits: the impacts inside the zone, as many as the metrics count
    assert len(by["exclusion_hits"]) == metrics["exclusion_hits"] > 0
    from shapely.geometry import Point, Polygon

    zone = Polygon(NEXT_TO_AIM)
    inside = {k for k, p in ours.items() if zone.contains(Point(p))}
    assert {f["properties"]["run"] for f in by["exclusion_hits"]} == inside
    # the release box is centred on the CARP, 200 m x 200 m, and the line of control reaches
    # the aim point
    carp = by["carp"][0]["geometry"]["coordinates"]
    box = by["release_box"][0]["geometry"]["coordinates"][0]
    assert len(box) == 5 and box[0] == box[-1]
    np.testing.assert_allclose(np.mean(box[:4], axis=0), carp, atol=2e-6)
    assert _geod_m(*box[0], *box[2]) == pytest.approx(200.0 * math.sqrt(2), rel=1e-3)
    line = by["line_of_control"][0]["geometry"]["coordinates"]
    assert min(_geod_m(*aim, *p) for p in line) < 60.0
    # the run flew the dropsonde: the release point lies upwind of the aim point, along the
    # mean wind below the release altitude read straight from the netCDF (towards = u, v)
    with xr.open_dataset(DROPSONDE) as ds:
        ok = (ds.alt > 0) & (ds.alt < 4000) & np.isfinite(ds.u_wind) & np.isfinite(ds.v_wind)
        u, v = float(ds.u_wind.where(ok).mean()), float(ds.v_wind.where(ok).mean())
    from pyproj import Geod

    az = Geod(ellps="WGS84").inv(*carp, *aim)[0]  # release -> aim, clockwise from north
    wind_az = math.degrees(math.atan2(u, v))
    assert abs((az - wind_az + 180) % 360 - 180) < 25, (az, wind_az)
    # (the studio's default constant wind blows towards the east: 90 deg)
    assert abs((az - 90 + 180) % 360 - 180) > 60

    # a later launch on the same folder finds the run, its files and layers
    with _client(work) as again:
        listed = again.get("/api/runs").json()
        assert listed["running"] is None
        row = next(r for r in listed["runs"] if r["id"] == jid)
        assert row["state"] == "done" and row["progress"] == 1.0
        assert {"metrics.json", "impacts.geojson", "layers.geojson", "scenario.toml"} <= set(
            row["files"].values())
        s2 = again.get(f"/api/run/{jid}").json()
        assert s2["metrics"] == s["metrics"] and set(s2["links"]) == set(s["links"])
        assert again.get(f"/api/run/{jid}/layers").json() == gj
        assert again.get(s2["links"]["summary.md"]).status_code == 200


def _running(client, jid, timeout=120):
    t0 = time.time()
    while time.time() - t0 < timeout:
        s = client.get(f"/api/run/{jid}").json()
        if s["state"] == "running" and s["stage"].startswith("planning"):
            return s
        assert s["state"] in ("queued", "running"), s
        time.sleep(0.1)
    raise AssertionError("the run did not start planning")


def test_cancel_stops_the_worker_and_leaves_no_finished_folder(tmp_path):
    work = tmp_path / "work"
    work.mkdir()
    with _client(work) as client:
        sc = _small(client, runs=200)
        sc["planner"].update(samples=5_000_000, bins=[60, 60], resolution_m=4.0)  # minutes
        sc["montecarlo"]["policies"] = ["fixed", "optimized"]
        jid = client.post("/api/run", json={"scenario": sc}).json()["id"]
        _running(client, jid)
        # a reloaded page finds the running job
        listed = client.get("/api/runs").json()
        assert listed["running"] == jid and listed["runs"][0]["state"] == "running"
        busy = client.post("/api/run", json={"scenario": sc})
        assert busy.status_code == 409 and busy.json()["field"] == "run"
        pid = client.app.state.jobs.jobs[jid].proc.pid
        t0 = time.perf_counter()
        r = client.post(f"/api/run/{jid}/cancel")
        took = time.perf_counter() - t0
        assert r.status_code == 200 and r.json() == {"id": jid, "state": "cancelled"}
        assert took < 5.0
        with pytest.raises(ProcessLookupError):  # the worker's whole process group is gone
            os.killpg(pid, 0)
        assert client.get(f"/api/run/{jid}").json()["state"] == "cancelled"
        assert client.get(f"/api/run/{jid}/layers").status_code == 404
        again = client.post(f"/api/run/{jid}/cancel")
        assert again.status_code == 409
        assert client.post("/api/run/20000101-000000-abcdef/cancel").status_code == 404
        listed = client.get("/api/runs").json()
        assert listed["running"] is None and listed["runs"][0]["state"] == "cancelled"
    root = work / "studio-runs"
    assert sorted(p.relative_to(root).as_posix() for p in root.rglob("*")) == [
        jid, f"{jid}/run.json"]
    assert json.loads((root / jid / "run.json").read_text())["state"] == "cancelled"


def test_failed_run_says_why_without_leaking(tmp_path):
    """A wind file whose first line is a planted token (issue 16: a failed run echoed it): the
    run fails with the page's words on the wind file's field, no token, no server path."""
    work = tmp_path / "work"
    work.mkdir()
    secret = "PLANTED-" + secrets.token_hex(12)
    (work / "winds").mkdir()
    (work / "winds" / "bad.csv").write_text(f"{secret}\n1,2,3\n")
    with _client(work) as client:
        sc = _small(client, runs=2)
        sc["wind"] = {"kind": "profile", "file": "winds/bad.csv"}
        jid = client.post("/api/run", json={"scenario": sc}).json()["id"]
        s = _wait(client, jid)
        text = json.dumps(s) + json.dumps(client.get("/api/runs").json())
        assert s["state"] == "failed" and s["field"] == "wind.file", s
        assert s["error"].startswith("Wind file") and "\n" not in s["error"]
        assert secret not in text and str(work) not in text and "/tmp" not in text
    # the worker removes its .partial folder as it exits, just after reporting the failure
    deadline = time.monotonic() + 10
    while [p for p in (work / "studio-runs").iterdir() if p.name.startswith(".")] \
            and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not [p for p in (work / "studio-runs").iterdir() if p.name.startswith(".")]


def test_study_errors_read_in_the_page_words(tmp_path):
    """The library's own refusal of a release too low for the planner's window (raised by
    :func:`airdrop.study.run_study`, as in the worker) becomes the page's sentence."""
    from airdrop.errors import InputError
    from airdrop.scenario import parse_scenario
    from airdrop.studio.messages import page_error
    from airdrop.study import run_study

    sc = parse_scenario({"release": {"altitude_m": 1050.0}, "transition": {"altitude_m": 600.0},
                         "montecarlo": {"runs": 2, "policies": ["fixed"]}})
    with pytest.raises(InputError) as exc:
        run_study(sc, tmp_path)
    said = page_error(exc.value, roots=[tmp_path])
    assert said["field"] == "release.altitude_m"
    assert said["detail"].startswith("Release altitude must be above the highest transition "
                                     "altitude plus the canopy's inflation distance (")
    assert "planner." not in said["detail"] and "z_inf" not in said["detail"]


def test_wind_answer_carries_the_readers_qc_report(tmp_path):
    """Readers that attach a QC report (``field.qc``, :class:`airdrop.quality.QCReport`) have
    it answered as its ``to_dict``, with the file's name only; readers without one answer
    ``null`` (the upload test above)."""
    from airdrop.quality import QCReport
    from airdrop.studio.winds import describe_wind, read

    kind, field = read(DROPSONDE)
    report = QCReport(str(tmp_path / "secret-folder" / DROPSONDE.name))
    report.add("spike", "dropped", [1200.0, 1350.0], detail="two samples off the median")
    field.qc = report
    out = describe_wind(kind, field, f"winds/{DROPSONDE.name}", tmp_path)
    assert out["qc"]["source"] == DROPSONDE.name
    assert out["qc"]["items"] == [{"check": "spike", "action": "dropped", "count": 2,
                                   "altitude_lo_m": 1200.0, "altitude_hi_m": 1350.0,
                                   "detail": "two samples off the median"}]
    assert out["qc"]["verdict"].startswith("repaired: 2 spike dropped")
    assert "secret-folder" not in json.dumps(out)
