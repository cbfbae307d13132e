"""The studio answers only its own page and loses nothing (issue 16), at the HTTP level.

Each test is one defect of issue 16 that a browser or another web page could trigger: a
foreign ``Host`` (DNS rebinding), a cross-site form post that saved files or started runs,
paths a scenario names that lead out of the working folder (symlinks included), errors that
echoed a file's first line or a server path, numbers or nesting that made the server fail with
500, and a save that silently replaced a file.  What is checked is what the server answers and
what is (not) on disk afterwards, never the server's own bookkeeping.
"""

from __future__ import annotations

import json
import re
import secrets
import warnings

import pytest

with warnings.catch_warnings():  # starlette asks for httpx2 at import; httpx works the same
    warnings.simplefilter("ignore")
    from fastapi.testclient import TestClient

from airdrop.scenario import Scenario, load_scenario
from airdrop.studio import create_app
from airdrop.studio.messages import label, strip_paths

TOKEN = "token-for-the-tests"
SQUARE = [[26.944, 60.526], [26.948, 60.526], [26.948, 60.528], [26.944, 60.528]]


def _files(folder):
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*"))


@pytest.fixture
def work(tmp_path):
    w = tmp_path / "work"
    w.mkdir()
    return w


@pytest.fixture
def client(work):
    app = create_app(work, allowed_hosts=["testserver"], token=TOKEN)
    with TestClient(app, headers={"X-Airdrop-Token": TOKEN}) as c:
        yield c


def _scenario(client):
    sc = client.get("/api/config").json()["default_scenario"]
    sc["costmap"]["shape"] = [40, 40]
    return sc


def _refused(r, status, field):
    assert r.status_code == status, r.text
    body = r.json()
    assert body["field"] == field, body
    assert isinstance(body["detail"], str) and "\n" not in body["detail"]
    return body["detail"]


# -- who may talk to the studio ---------------------------------------------------------------
def test_foreign_host_is_refused(work):
    """DNS rebinding: a page on evil.example resolved to 127.0.0.1 sends Host: evil.example."""
    app = create_app(work, port=8765, token=TOKEN)
    ok = ("127.0.0.1:8765", "localhost:8765", "[::1]:8765", "LOCALHOST:8765")
    bad = ("evil.example:8765", "evil.example", "127.0.0.1:8766", "127.0.0.1", "",
           "127.0.0.1.evil.example:8765", "localhost:8765@evil.example")
    with TestClient(app, base_url="http://127.0.0.1:8765") as c:
        for host in ok:
            assert c.get("/api/winds", headers={"host": host}).status_code == 200, host
        for host in bad:
            for method, url in (("GET", "/"), ("GET", "/api/config"),
                                ("POST", "/api/scenario/save")):
                r = c.request(method, url, headers={"host": host, "X-Airdrop-Token": TOKEN})
                detail = _refused(r, 400, "Host")
                assert "own address" in detail
    assert _files(work) == []


def test_page_carries_a_per_launch_token(work):
    apps = [create_app(work, allowed_hosts=["testserver"]) for _ in range(2)]
    tokens = [a.state.token for a in apps]
    assert tokens[0] != tokens[1] and min(len(t) for t in tokens) >= 40  # 32 random bytes
    with TestClient(apps[0]) as c:
        page = c.get("/")
    assert page.status_code == 200
    assert f'<meta name="airdrop-token" content="{tokens[0]}">' in page.text
    assert page.headers["cache-control"] == "no-store"


def test_cross_site_form_post_saves_nothing_and_runs_nothing(client, work):
    """A plain HTML form on another site (what overwrote pyproject.toml in issue 16): it can
    send a text/plain or urlencoded body with the page's Origin, but no custom header."""
    (work / "pyproject.toml").write_text("[project]\nname = 'mine'\n")
    before = _files(work)
    body = json.dumps({"path": "pyproject.toml", "scenario": _scenario(client),
                       "overwrite": True, "x": "="})
    for headers in ({"content-type": "text/plain", "origin": "https://evil.example"},
                    {"content-type": "application/x-www-form-urlencoded",
                     "origin": "https://evil.example"},
                    {"content-type": "text/plain", "origin": "null"},
                    {"content-type": "text/plain"}):
        for url in ("/api/scenario/save", "/api/run", "/api/map?name=x.geojson",
                    "/api/wind?name=x.csv"):
            with TestClient(client.app) as bare:  # no token: the other site cannot know it
                r = bare.post(url, content=body, headers=headers)
            assert r.status_code == 403, (url, headers, r.text)
            assert r.json()["field"] in ("Origin", "X-Airdrop-Token")
    # with the token but a foreign origin: still refused
    r = client.post("/api/run", content=body, headers={"content-type": "application/json",
                                                         "origin": "https://evil.example"})
    _refused(r, 403, "Origin")
    r = client.post("/api/run", content=body, headers={"X-Airdrop-Token": "guessed"})
    _refused(r, 403, "X-Airdrop-Token")
    # the page's own request with the token but not JSON: 415
    r = client.post("/api/scenario/save", content=body, headers={"content-type": "text/plain"})
    _refused(r, 415, "Content-Type")
    assert _files(work) == before
    assert (work / "pyproject.toml").read_text() == "[project]\nname = 'mine'\n"
    assert client.get("/api/runs").json() == {"runs": [], "running": None}
    # and the page itself (own origin, token, JSON) may save
    r = client.post("/api/scenario/save", json={"path": "ok.toml",
                                                "scenario": _scenario(client)},
                    headers={"origin": "http://testserver"})
    assert r.status_code == 200, r.text


# -- bodies that used to give 500 --------------------------------------------------------------
@pytest.mark.parametrize("text, where", [
    ('{"scenario": {"release": {"altitude_m": 1e400}}}', "scenario.release.altitude_m"),
    ('{"scenario": {"montecarlo": {"seed": 1' + "0" * 30 + '}}}', "scenario.montecarlo.seed"),
    ('{"scenario": {"montecarlo": {"seed": 1' + "0" * 5000 + '}}}',
     "scenario.montecarlo.seed"),
    ('{"scenario": {"release": {"altitude_m": NaN}}}', "scenario.release.altitude_m"),
    ('{"scenario": {"release": {"altitude_m": -Infinity}}}', "scenario.release.altitude_m"),
    ('{"scenario": ' + "[" * 100_000 + "]" * 100_000 + "}", "body"),
    ('{"scenario": ' + '{"a": ' * 40 + "1" + "}" * 40 + "}", "body"),
])
def test_oversized_numbers_and_deep_json_are_400(client, work, text, where):
    for url in ("/api/run", "/api/scenario/save", "/api/preview"):
        r = client.post(url, content=text.encode(), headers={"content-type": "application/json"})
        assert r.status_code == 400, (url, r.status_code, r.text[:200])
        body = r.json()
        assert "\n" not in body["detail"] and len(body["detail"]) < 200
        if url != "/api/preview":
            assert body["field"] == where, body
    assert client.get("/api/wind/plot", params={"file": "bundled:p3_dropsonde_20200117.csv",
                                                "altitude_m": "1e400"}).status_code == 400
    assert _files(work) == []


# -- every path a scenario names stays inside the working folder --------------------------------
def test_scenario_files_are_confined(client, work, tmp_path):
    outside = tmp_path / "outside"
    outside.mkdir()
    secret = secrets.token_hex(16)
    (outside / "wind.csv").write_text(f"{secret}\naltitude_m,north_ms,east_ms\n")
    (outside / "slices.nc").write_text(secret)
    (work / "winds").mkdir()
    (work / "winds" / "link.csv").symlink_to(outside / "wind.csv")
    (work / "maps").mkdir()
    (work / "maps" / "link.geojson").symlink_to(outside / "wind.csv")
    (work / "out").symlink_to(outside, target_is_directory=True)
    before = _files(work)
    cases = [
        ("wind.file", {"wind": {"kind": "profile", "file": "winds/link.csv"}}),
        ("wind.file", {"wind": {"kind": "file", "file": "out/wind.csv"}}),
        ("wind.file", {"wind": {"kind": "file", "file": str(outside / "wind.csv")}}),
        ("wind.file", {"wind": {"kind": "profile", "file": "../outside/wind.csv"}}),
        ("wind.file", {"wind": {"kind": "profile", "file": "bundled:../../../../etc/passwd"}}),
        ("onboard.slices", {"onboard": {"slices": "out/slices.nc"}}),
        ("onboard.slices", {"onboard": {"slices": "/etc/passwd"}}),
        ("costmap.map", {"costmap": {"map": "maps/link.geojson"}}),
        ("planner.distribution.components[0].file",
         {"planner": {"distribution": {"components": [{"kind": "costmap",
                                                       "file": "out/slices.nc"}]}}}),
        ("planner.distribution.components[0].file",
         {"planner": {"distribution": {"components": [{"kind": "raster",
                                                       "file": "~/x.npy"}]}}}),
    ]
    for field, change in cases:
        sc = _scenario(client)
        for table, value in change.items():
            sc[table] = {**sc.get(table, {}), **value} if isinstance(value, dict) else value
        for url, body in (("/api/run", {"scenario": sc}),
                          ("/api/scenario/save", {"path": "s.toml", "scenario": sc})):
            r = client.post(url, json=body)
            detail = _refused(r, 403, field)
            assert secret not in r.text and str(outside) not in r.text
            assert str(tmp_path) not in detail
    assert client.get("/api/runs").json()["runs"] == []
    assert _files(work) == before
    # a file that is not there is named before a run starts
    sc = _scenario(client)
    sc["wind"] = {"kind": "file", "file": "winds/none.nc"}
    detail = _refused(client.post("/api/run", json={"scenario": sc}), 400, "wind.file")
    assert detail == ("Wind file: winds/none.nc is not a file in the working folder (upload "
                      "it or correct the name)")
    assert client.get("/api/runs").json()["runs"] == []
    # the plot endpoint too
    for name in ("winds/link.csv", "out/wind.csv", "../outside/wind.csv",
                 str(outside / "wind.csv"), "bundled:../scenario.py"):
        r = client.get("/api/wind/plot", params={"file": name})
        _refused(r, 403, "wind.file")
        assert secret not in r.text and str(tmp_path) not in r.text


def test_every_file_field_of_the_schema_is_confined():
    """A file field added to the schema later (a terrain file) must be one the confinement
    finds: every string field whose description speaks of a file."""
    from airdrop.studio.scenario_files import _is_file_key

    schema = Scenario.model_json_schema()
    found = []
    for defn in [schema, *schema.get("$defs", {}).values()]:
        for key, prop in defn.get("properties", {}).items():
            text = (prop.get("description") or "").lower()
            types = json.dumps(prop)
            text = re.sub(r"^kind = 'file'[^:]*:", "", text)  # options of a file, not names
            if (re.search(r"\bfile\b", text) and '"string"' in types
                    and key not in ("format", "kind", "qc")):  # a file's options
                found.append(key)
    assert {"file", "slices", "map"} <= set(found)
    for key in found:
        assert _is_file_key(key), key


def test_wind_upload_error_never_echoes_the_file(client, work):
    """A file whose first line is a planted token: the answer names the problem, not the line,
    and no server path; nothing is kept."""
    secret = "PLANTED-" + secrets.token_hex(12)
    for name, content in (("bad.csv", f"{secret}\n1,2,3\n"),
                          ("bad.txt", f"{secret},{secret}x\nfoo,bar\n"),
                          ("bad.nc", f"CDF\x01{secret}")):
        r = client.post("/api/wind", params={"name": name}, content=content.encode())
        assert r.status_code == 400, r.text
        assert secret not in r.text and str(work) not in r.text, r.text
        assert r.json()["field"] == "wind.file"
    assert _files(work) == ["winds"]


# -- data safety ---------------------------------------------------------------------------
def test_save_never_replaces_a_file_unasked(client, work):
    sc = _scenario(client)
    r = client.post("/api/scenario/save", json={"path": "plan.toml", "scenario": sc})
    assert r.status_code == 200, r.text
    first = (work / "plan.toml").read_text()
    sc2 = dict(sc, name="second")
    for overwrite in (None, False):
        body = {"path": "plan.toml", "scenario": sc2}
        if overwrite is not None:
            body["overwrite"] = overwrite
        r = client.post("/api/scenario/save", json=body)
        assert r.status_code == 409, r.text
        assert r.json() == {"detail": r.json()["detail"], "field": "save.path",
                            "code": "exists"}
        assert "exists" in r.json()["detail"] and str(work) not in r.text
    _refused(client.post("/api/scenario/save", json={"path": "plan.toml", "scenario": sc2,
                                                     "overwrite": "yes"}), 400,
             "save.overwrite")
    assert (work / "plan.toml").read_text() == first
    r = client.post("/api/scenario/save", json={"path": "plan.toml", "scenario": sc2,
                                                "overwrite": True})
    assert r.status_code == 200
    assert load_scenario(work / "plan.toml").name == "second"
    assert sorted(p.name for p in work.iterdir()) == ["plan.toml"]  # no temporary left


def _awkward(client):
    sc = _scenario(client)
    sc["name"] = 'drop "one"\nsecond line\twith a tab \\ and a backslash'
    sc["description"] = "naïve — ünïcode ✈"
    sc["site"]["name"] = "Kotka\r\nharbour"
    sc["montecarlo"]["regions"] = {"drop zone A": {"rectangle_m": [-50.0, 50.0, -25.0, 25.0]},
                                   "zone.b": {"polygon_m": [[0.0, 0.0], [10.0, 0.0],
                                                            [0.0, 10.0]]}}
    sc["costmap"]["constant"] = [{"polygon": SQUARE, "name": 'the "field"\nnorth'}]
    sc["uncertainty"] = {"main_drag_coefficient": {"distribution": "norm",
                                                   "params": {"loc": 0.8, "scale": 0.0422}}}
    sc["release"]["altitude_m"] = 4000.000000000001
    return sc


def test_save_then_load_round_trips_exactly(client, work):
    sc = _awkward(client)
    r = client.post("/api/scenario/save", json={"path": "a/awkward.toml", "scenario": sc})
    assert r.status_code == 200, r.text
    on_disk = load_scenario(work / "a" / "awkward.toml")  # the CLI reads it too
    back = client.get("/api/scenario/load", params={"path": "a/awkward.toml"}).json()
    sent = Scenario.model_validate(sc).model_dump(mode="json", exclude_none=True)
    assert back["scenario"] == sent
    assert on_disk.name == sc["name"] and "drop zone A" in on_disk.montecarlo.regions
    # and saving what was loaded gives the same bytes
    text = (work / "a" / "awkward.toml").read_text()
    r = client.post("/api/scenario/save", json={"path": "a/awkward.toml",
                                                "scenario": back["scenario"],
                                                "overwrite": True})
    assert r.status_code == 200 and (work / "a" / "awkward.toml").read_text() == text


# -- errors in the page's words ----------------------------------------------------------------
def test_errors_name_the_control_in_the_page_words(client):
    sc = _scenario(client)
    sc["transition"] = {"altitude_m": 5000.0}
    r = client.post("/api/run", json={"scenario": sc})
    assert _refused(r, 400, "transition.altitude_m") == ("Transition altitude must be below "
                                                         "the release altitude")
    sc = _scenario(client)
    sc["montecarlo"]["runs"] = 0
    detail = _refused(client.post("/api/run", json={"scenario": sc}), 400, "montecarlo.runs")
    assert detail.startswith("Runs per policy") and "montecarlo" not in detail
    sc = _scenario(client)
    sc["planner"]["z_max_m"] = 100.0
    detail = _refused(client.post("/api/run", json={"scenario": sc}), 400, "planner.z_min_m")
    assert "planner." not in detail
    sc = _scenario(client)
    sc["wind"] = {"kind": "constant", "velocity_ms": [1.0, 2.0]}
    detail = _refused(client.post("/api/run", json={"scenario": sc}), 400,
                      "wind.velocity_ms[2]")
    assert detail.startswith("Wind (towards north, east)")


def test_labels_and_path_stripping():
    assert label("transition.altitude_m") == "Transition altitude"
    assert label("costmap.zones[2].polygon") == "Zones: polygon (number 3)"
    assert label("vehicle.drogue.radius_m") == "Vehicle drogue radius [m]"
    root = "/srv/missions/work"
    text = (f"wind.file = '{root}/winds/x.csv' is not allowed: /usr/lib/python3/x.py said so; "
            f"speed 3 m/s over [0, 1] at {root}")
    out = strip_paths(text, [root])
    assert "/srv" not in out and "/usr" not in out
    assert "'winds/x.csv'" in out and "x.py said so" in out and "3 m/s" in out
