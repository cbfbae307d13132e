"""The web studio in a real headless browser (Debian's chromium through its chromedriver).

The test starts the studio with uvicorn on a free loopback port, then drives the page with
Selenium 4: draw a polygon by clicking on the map, see the cost-map preview change, save the
scenario, reload the page, load the file back and find the polygon again.  Skipped only when
``/usr/bin/chromium`` is missing (CI installs it, see ``.ci/run``).
"""

from __future__ import annotations

import json
import socket
import threading
import time
from pathlib import Path

import pytest

CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")

pytestmark = pytest.mark.skipif(
    not CHROMIUM.exists() or not CHROMEDRIVER.exists(),
    reason="needs Debian's chromium and chromium-driver (/usr/bin/chromium, /usr/bin/chromedriver;"
           " apt-get install chromium chromium-driver)")


@pytest.fixture
def server(tmp_path):
    """The studio on 127.0.0.1:<free port>, serving a fresh working folder."""
    import uvicorn

    from airdrop.studio import create_app

    work = tmp_path / "work"
    work.mkdir()
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    srv = uvicorn.Server(uvicorn.Config(create_app(work), host="127.0.0.1", port=port,
                                        log_level="warning", lifespan="off"))
    th = threading.Thread(target=srv.run, name="studio-test-server", daemon=True)
    th.start()
    t0 = time.time()
    while not srv.started:
        assert th.is_alive() and time.time() - t0 < 30, "the studio server did not start"
        time.sleep(0.05)
    yield f"http://127.0.0.1:{port}", work
    srv.should_exit = True
    th.join(10)


@pytest.fixture
def browser(tmp_path):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = str(CHROMIUM)
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
              "--disable-background-networking", "--disable-component-update",
              "--disable-sync", "--no-first-run", "--window-size=1280,900",
              f"--user-data-dir={tmp_path / 'chromium-profile'}"):
        opts.add_argument(a)
    # an explicit driver: selenium-manager must not download anything
    driver = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=opts)
    driver.set_page_load_timeout(30)
    yield driver
    driver.quit()


def _wait(driver, cond, what, timeout=30.0):
    t0 = time.time()
    while time.time() - t0 < timeout:
        v = cond(driver)
        if v:
            return v
        time.sleep(0.1)
    status = {k: driver.find_element("id", k).text
              for k in ("preview-status", "file-status", "map-status")}
    raise AssertionError(f"timed out waiting for {what} (status lines: {status})")


def _preview_hash(driver):
    return driver.find_element("id", "preview-image").get_attribute("data-hash")


def _ready(driver):
    _wait(driver, lambda d: d.execute_script("return document.body.dataset.ready") == "1",
          "the page to start")
    return _wait(driver, _preview_hash, "the first preview")


def test_draw_preview_save_reload(server, browser, tmp_path):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.support.ui import Select

    from airdrop.scenario import load_scenario

    url, work = server
    d = browser
    d.get(url + "/")
    first = _ready(d)
    assert "OpenStreetMap contributors (ODbL)" in d.find_element("id", "credit").text
    roads = d.find_elements("css selector", "#layer-roads path")
    assert roads, "the bundled map's roads are drawn"
    href0 = d.find_element("id", "preview-image").get_attribute("href")
    assert href0.startswith("data:image/png;base64,")

    # roads by OSM class: leaving out the residential streets changes the cost map, taking
    # them back restores it
    box = d.find_element("css selector", '#highway-list input[data-highway="residential"]')
    footway = d.find_element("css selector", '#highway-list input[data-highway="footway"]')
    assert box.is_selected() and not footway.is_selected()
    box.click()
    fewer = _wait(d, lambda d: (h := _preview_hash(d)) != first and h, "the preview without "
                  "residential roads")
    box.click()
    _wait(d, lambda d: _preview_hash(d) == first, "the preview with them again")
    assert fewer != first

    # draw an exclusion square in the middle of the map
    d.find_element("id", "tool-draw").click()
    Select(d.find_element("id", "level")).select_by_value("exclusion")
    svg = d.find_element("id", "map")
    corners = [(-70, -50), (70, -50), (70, 50), (-70, 50)]
    for dx, dy in corners:
        ActionChains(d).move_to_element_with_offset(svg, dx, dy).click().perform()
    assert len(d.find_elements("css selector", "#screen .draft-vertex")) == 4
    d.find_element("id", "btn-finish").click()
    shapes = d.find_elements("css selector", "#layer-shapes polygon")
    assert len(shapes) == 1 and shapes[0].get_attribute("data-level") == "exclusion"
    points = shapes[0].get_attribute("points")
    assert len(points.split()) == 4

    # the preview follows: another cost map (the square is cut out of it)
    drawn = _wait(d, lambda d: (h := _preview_hash(d)) != first and h, "the preview to change")

    # edit: select the square, drag one corner outwards; the preview follows again
    d.find_element("id", "tool-pan").click()
    ActionChains(d).move_to_element_with_offset(svg, 0, 0).click().perform()
    handles = d.find_elements("css selector", "#screen .handle")
    assert len(handles) == 4
    ActionChains(d).click_and_hold(handles[0]).move_by_offset(-40, -30).release().perform()
    edited = d.find_elements("css selector", "#layer-shapes polygon")[0].get_attribute("points")
    assert edited != points and edited.split()[1:] == points.split()[1:]
    points = edited
    drawn = _wait(d, lambda d: (h := _preview_hash(d)) not in (first, drawn) and h,
                  "the preview of the edited square")
    assert d.find_element("id", "preview-image").get_attribute("href") != href0

    # save into a subfolder of the working folder
    path = d.find_element("id", "scenario-path")
    path.clear()
    path.send_keys("browser/kotka.toml")
    d.find_element("id", "btn-save").click()
    _wait(d, lambda d: "saved" in d.find_element("id", "file-status").text, "the save")
    sc = load_scenario(work / "browser" / "kotka.toml")
    assert len(sc.costmap.exclusions) == 1 and len(sc.costmap.exclusions[0].polygon) == 4

    # a fresh page knows nothing of the square ...
    d.refresh()
    assert _ready(d) == first
    assert not d.find_elements("css selector", "#layer-shapes polygon")
    # ... until the file is loaded
    path = d.find_element("id", "scenario-path")
    path.clear()
    path.send_keys("browser/kotka.toml")
    d.find_element("id", "btn-load").click()
    _wait(d, lambda d: "loaded" in d.find_element("id", "file-status").text, "the load")
    shapes = d.find_elements("css selector", "#layer-shapes polygon")
    assert len(shapes) == 1 and shapes[0].get_attribute("data-level") == "exclusion"
    assert shapes[0].get_attribute("points") == points
    items = d.find_elements("css selector", "#shape-list li")
    assert [i.get_attribute("data-level") for i in items] == ["exclusion"]
    # and the preview is the drawn one again
    _wait(d, lambda d: _preview_hash(d) == drawn, "the loaded scenario's preview")

    # a map file chosen in the page is uploaded into the working folder and drawn
    gj = tmp_path / "two roads.geojson"
    gj.write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"highway": "primary"}, "geometry": {
            "type": "LineString", "coordinates": [[26.940, 60.528], [26.950, 60.528]]}},
        {"type": "Feature", "properties": {"highway": "track"}, "geometry": {
            "type": "LineString", "coordinates": [[26.945, 60.526], [26.945, 60.531]]}}]}))
    d.find_element("id", "map-file").send_keys(str(gj))
    d.find_element("id", "btn-upload").click()
    _wait(d, lambda d: "2 features read" in d.find_element("id", "map-status").text,
          "the upload")
    assert d.find_element("id", "map-name").text == "two_roads.geojson"
    assert (work / "maps" / "two_roads.geojson").read_text() == gj.read_text()
    classes = {p.get_attribute("data-layer")
               for p in d.find_elements("css selector", "#layer-roads path[data-layer]")}
    assert classes == {"road-major", "road-track"}


def _tile_corner(x, y, z):
    """North-west corner [lon, lat] of XYZ tile (x, y) at zoom z (the slippy-map formula)."""
    import math

    n = 2 ** z
    lat = math.degrees(math.atan(math.sinh(math.pi * (1 - 2 * y / n))))
    return x / n * 360.0 - 180.0, lat


def test_tile_layer_lines_up(tmp_path, browser):
    """With ``--tiles`` the page places XYZ tiles where the Web-Mercator formula puts them
    (the URLs point at this server: nothing leaves the machine)."""
    import re

    import uvicorn

    from airdrop.studio import create_app

    work = tmp_path / "work"
    work.mkdir()
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    tiles = f"http://127.0.0.1:{port}/tiles/{{z}}/{{x}}/{{y}}.png"
    srv = uvicorn.Server(uvicorn.Config(create_app(work, tiles=tiles), host="127.0.0.1",
                                        port=port, log_level="warning", lifespan="off"))
    th = threading.Thread(target=srv.run, daemon=True)
    th.start()
    try:
        while not srv.started:
            time.sleep(0.05)
        browser.get(f"http://127.0.0.1:{port}/")
        _ready(browser)
        got = browser.execute_script("""
            return [...document.querySelectorAll('#layer-tiles image')].map((e) => [
              e.getAttribute('href'),
              unproject(+e.getAttribute('x'), +e.getAttribute('y')),
              unproject(+e.getAttribute('x') + +e.getAttribute('width'),
                        +e.getAttribute('y') + +e.getAttribute('height'))]);""")
    finally:
        srv.should_exit = True
        th.join(10)
    assert 1 <= len(got) <= 200
    for href, nw, se in got:
        z, x, y = map(int, re.fullmatch(rf"http://127.0.0.1:{port}/tiles/(\d+)/(\d+)/(\d+).png",
                                        href).groups())
        span = 360.0 / 2 ** z  # a tile's width [deg of longitude]
        # the north-west corner exactly (1e-4 of a tile: float32 in SVG); the south-east one
        # within the 0.2 % overlap the page gives tiles against hairline seams
        for (lon, lat), want, tol in ((nw, _tile_corner(x, y, z), 1e-4),
                                      (se, _tile_corner(x + 1, y + 1, z), 3e-3)):
            assert abs(lon - want[0]) < tol * span and abs(lat - want[1]) < tol * span
    # the tiles cover the map of Kotka
    zs = {int(h.split("/")[-3]) for h, _, _ in got}
    assert len(zs) == 1 and 12 <= zs.pop() <= 19
