"""The web studio in a real headless browser (Debian's chromium through its chromedriver).

The studio runs with uvicorn on a free loopback port; Selenium 4 drives the page with real
mouse events (ActionChains) on the Leaflet map and the Leaflet-Geoman tools: draw a polygon
closed by double-click and a rectangle, move, insert and delete corners, drag a whole shape,
undo, refuse a polygon that would cross itself, save (refuse and confirm an overwrite), the
unsaved-changes prompt, reload and re-attach to a running job, upload a dropsonde, run, find the
result layers and download links, cancel a run.  What the page shows is checked against the
server's own answer (the saved TOML read back by :func:`airdrop.scenario.load_scenario`, the
cost map from :func:`airdrop.costmap.compute_costmap`).  Skipped only when ``/usr/bin/chromium``
is missing (CI installs it, see ``.ci/run``).
"""

from __future__ import annotations

import json
import re
import socket
import threading
import time
from pathlib import Path

import numpy as np
import pytest

CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")
STATIC = Path(__file__).resolve().parents[2] / "src" / "airdrop" / "studio" / "static"

needs_chromium = pytest.mark.skipif(
    not CHROMIUM.exists() or not CHROMEDRIVER.exists(),
    reason="needs Debian's chromium and chromium-driver (/usr/bin/chromium, /usr/bin/chromedriver;"
           " apt-get install chromium chromium-driver)")


def _serve(work, options=None):
    """Start the studio on a free loopback port; ``options(port)`` gives create_app's keywords."""
    import uvicorn

    from airdrop.studio import create_app

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    srv = uvicorn.Server(uvicorn.Config(create_app(work, **(options(port) if options else {})),
                                        host="127.0.0.1", port=port, log_level="warning",
                                        lifespan="off"))
    th = threading.Thread(target=srv.run, name="studio-test-server", daemon=True)
    th.start()
    t0 = time.time()
    while not srv.started:
        assert th.is_alive() and time.time() - t0 < 30, "the studio server did not start"
        time.sleep(0.05)
    return srv, th, f"http://127.0.0.1:{port}"


@pytest.fixture
def server(tmp_path):
    """The studio on 127.0.0.1:<free port>, serving a fresh working folder."""
    work = tmp_path / "work"
    work.mkdir()
    srv, th, url = _serve(work)
    yield url, work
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
    opts.set_capability("goog:loggingPrefs", {"browser": "SEVERE"})
    # alerts (confirm, beforeunload) stay open for the test to answer
    opts.set_capability("unhandledPromptBehavior", "ignore")
    # an explicit driver: selenium-manager must not download anything
    driver = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=opts)
    driver.set_page_load_timeout(30)
    yield driver
    driver.quit()


STATUS_LINES = ("preview-status", "file-status", "map-status", "run-stage", "wind-status",
                "draw-status")


def _wait(driver, cond, what, timeout=30.0):
    t0 = time.time()
    while time.time() - t0 < timeout:
        v = cond(driver)
        if v:
            return v
        time.sleep(0.1)
    status = {k: driver.find_element("id", k).text for k in STATUS_LINES}
    raise AssertionError(f"timed out waiting for {what} (status lines: {status})")


def _preview_hash(driver):
    return driver.execute_script("return document.body.dataset.previewHash || null")


def _ready(driver):
    _wait(driver, lambda d: d.execute_script("return document.body.dataset.ready") == "1",
          "the page to start", 60)
    return _wait(driver, _preview_hash, "the first preview", 60)


def _shapes(driver):
    return driver.execute_script(
        "return studio.shapes().map((s) => [s.level, studio.coordsOf(s)])")


def _tool(driver, name):
    """Click a Leaflet-Geoman toolbar button (polygon, rectangle, edit, drag, delete)."""
    driver.find_element("css selector", f".leaflet-pm-icon-{name}").click()


def _draw(driver, corners, close="dblclick"):
    """Draw a polygon with real clicks at pixel offsets from the map's centre."""
    from selenium.webdriver.common.action_chains import ActionChains

    m = driver.find_element("id", "map")
    _tool(driver, "polygon")
    for dx, dy in corners[:-1]:
        ActionChains(driver).move_to_element_with_offset(m, dx, dy).click().perform()
    dx, dy = corners[-1]
    chain = ActionChains(driver).move_to_element_with_offset(m, dx, dy)
    (chain.double_click() if close == "dblclick" else chain.click()).perform()


def _alert(driver, timeout=10.0):
    from selenium.common.exceptions import NoAlertPresentException

    t0 = time.time()
    while time.time() - t0 < timeout:
        try:
            a = driver.switch_to.alert
            a.text  # noqa: B018  (raises while there is none)
            return a
        except NoAlertPresentException:
            time.sleep(0.1)
    raise AssertionError("no dialog came up")


def _asks_before_leaving(driver):
    """Whether the page's beforeunload handler asks to stay (headless Chromium never shows that
    prompt to WebDriver, so the handler's answer to the event is what is checked)."""
    return driver.execute_script("""
        const e = new Event("beforeunload", {cancelable: true});
        window.dispatchEvent(e);
        return e.defaultPrevented;""")


def _no_page_errors(driver):
    """No script error in the console (failed fetches the test caused on purpose aside)."""
    logs = [e for e in driver.get_log("browser") if e["source"] != "network"]
    assert not logs, logs


# ------------------------------------------------------------------------ without a browser
def test_colour_table_is_the_servers():
    """The page's colour bar and its value under the cursor use the table the server colours the
    preview with (airdrop.studio.png: matplotlib's inferno, 256 entries)."""
    from airdrop.studio.png import _lut

    text = (STATIC / "colormap.js").read_text()
    hexes = "".join(re.findall(r'"([0-9a-f]+)"', text.split("PREVIEW_LUT_HEX", 1)[1]))
    page = np.array([[int(hexes[6 * k + 2 * c: 6 * k + 2 * c + 2], 16) for c in range(3)]
                     for k in range(len(hexes) // 6)])
    assert re.search(r'PREVIEW_CMAP = "inferno"', text)
    np.testing.assert_array_equal(page, _lut("inferno")[:, :3])


def test_vendored_libraries_carry_their_licences():
    """Leaflet and Leaflet-Geoman come with the package (no network at run time) and with the
    licence files of their npm packages (and of what the Geoman bundle includes)."""
    html = (STATIC / "index.html").read_text()
    scripts = re.findall(r'<script src="([^"]+)"', html) + re.findall(r'href="(/static/[^"]+)"',
                                                                      html)
    assert "/static/vendor/leaflet/leaflet.js" in scripts
    assert "/static/vendor/leaflet-geoman/leaflet-geoman.min.js" in scripts
    for s in scripts:
        assert s.startswith("/static/") and (STATIC / s[len("/static/"):]).is_file(), s
    leaflet = (STATIC / "vendor/leaflet/LICENSE").read_text()
    assert "Agafonkin" in leaflet and "Redistribution" in leaflet  # BSD-2-Clause
    assert "MIT" in (STATIC / "vendor/leaflet-geoman/LICENSE").read_text()
    assert "Leaflet 1.9.4," in (STATIC / "vendor/leaflet/leaflet.js").read_text()[:200]
    bundled = {p.name for p in (STATIC / "vendor/leaflet-geoman/bundled-licenses").iterdir()}
    assert {"lodash-4.18.1.LICENSE", "turf-kinks-7.4.0.LICENSE"} <= bundled


# ------------------------------------------------------------------------ in the browser
@needs_chromium
def test_draw_edit_undo_and_refuse(server, browser):
    """Polygons closed by double-click, rectangles, corner move / insert / delete, whole-shape
    drag, undo, a self-crossing outline refused, the level of a selected shape changed only on
    request, the preview marked stale until it matches, and the value under the cursor."""
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.keys import Keys
    from selenium.webdriver.support.ui import Select

    from airdrop.costmap import compute_costmap, parse_costmap
    from airdrop.costmap.geo import LocalFrame

    url, work = server
    d = browser
    d.get(url + "/")
    first = _ready(d)
    assert "© OpenStreetMap contributors (ODbL)" in d.find_element(
        "css selector", ".leaflet-control-attribution").text
    assert d.find_elements("css selector", ".leaflet-roads-pane path.road")
    assert d.find_element("css selector", ".leaflet-control-scale-line").text.endswith("m")
    assert d.find_element("id", "colour-bar").size["width"] > 100
    m = d.find_element("id", "map")

    # an exclusion square closed by double-click on its last corner
    Select(d.find_element("id", "level")).select_by_value("exclusion")
    _draw(d, [(-70, -50), (70, -50), (70, 50), (-70, 50)])
    _wait(d, lambda d: len(_shapes(d)) == 1, "the square")
    (level, square), = _shapes(d)
    assert level == "exclusion" and len(square) == 4  # the double-click adds no fifth corner
    lon, lat = np.array(square).T
    assert len(set(np.round(lon, 6))) == 2 and len(set(np.round(lat, 6))) == 2
    assert d.find_elements("css selector", "path.shape.level-exclusion")
    drawn = _wait(d, lambda d: (h := _preview_hash(d)) != first and h, "the preview to change")

    # a crossing corner is refused while drawing: the outline keeps its three good corners
    _tool(d, "polygon")
    for dx, dy in [(100, 100), (200, 200), (200, 100)]:
        ActionChains(d).move_to_element_with_offset(m, dx, dy).click().perform()
    ActionChains(d).move_to_element_with_offset(m, 100, 250).click().perform()
    assert "cross itself" in d.find_element("id", "draw-status").text
    n_drawing = d.execute_script(
        "return studio.map.pm.Draw.Polygon._layer.getLatLngs().length")
    assert n_drawing == 3
    ActionChains(d).send_keys(Keys.ESCAPE).perform()
    _wait(d, lambda d: not d.execute_script("return studio.map.pm.globalDrawModeEnabled()"),
          "the drawing to stop")
    assert len(_shapes(d)) == 1

    # a rectangle from two corners, level "low"
    Select(d.find_element("id", "level")).select_by_value("low")
    _tool(d, "rectangle")
    ActionChains(d).move_to_element_with_offset(m, -250, 120).click().perform()
    ActionChains(d).move_to_element_with_offset(m, -150, 200).click().perform()
    _wait(d, lambda d: len(_shapes(d)) == 2, "the rectangle")
    assert _shapes(d)[1][0] == "low" and len(_shapes(d)[1][1]) == 4

    # changing the level list does not convert the selected shape; the button does
    d.find_element("css selector", "#shape-list li[data-index='0']").click()
    assert d.find_element("id", "selected-text").get_attribute("data-level") == "exclusion"
    Select(d.find_element("id", "level")).select_by_value("high")
    time.sleep(0.3)
    assert [s[0] for s in _shapes(d)] == ["exclusion", "low"]
    d.find_element("id", "btn-set-level").click()
    assert [s[0] for s in _shapes(d)] == ["high", "low"]
    d.find_element("id", "btn-undo").click()
    assert [s[0] for s in _shapes(d)] == ["exclusion", "low"]

    # edit mode: drag one corner of the square; only that corner moves
    _tool(d, "edit")

    def corner_markers():
        return d.execute_script("""
            const s = studio.shapes()[0];
            return s.pm._markers[0].map((mk) => mk.getElement());""")

    ActionChains(d).click_and_hold(corner_markers()[0]).move_by_offset(-40, -30).release().perform()
    _wait(d, lambda d: _shapes(d)[0][1] != square, "the corner to move")
    moved = _shapes(d)[0][1]
    assert moved[1:] == square[1:] and moved[0] != square[0]
    _wait(d, lambda d: (h := _preview_hash(d)) not in (first, drawn) and h,
          "the preview of the edited square")

    # insert a corner by dragging the middle marker of an edge, then delete it (right-click)
    middle = d.execute_script(
        "return studio.shapes()[0].pm._markers[0][1]._middleMarkerNext.getElement()")
    ActionChains(d).move_to_element(middle).click().perform()
    _wait(d, lambda d: len(_shapes(d)[0][1]) == 5, "a fifth corner")
    ActionChains(d).context_click(corner_markers()[2]).perform()
    _wait(d, lambda d: len(_shapes(d)[0][1]) == 4, "the corner to go")

    # the preview is marked stale as soon as an input changes, and clear once it matches
    alpha = d.find_element("id", "alpha")
    alpha.clear()
    alpha.send_keys("0.5", Keys.TAB)
    stale, note = d.execute_script("return [document.getElementById('legend').dataset.stale, "
                                   "document.getElementById('preview-stale').textContent]")
    assert stale == "1" and "out of date" in note
    _wait(d, lambda d: d.find_element("id", "legend").get_attribute("data-stale") == "0",
          "the preview to catch up")

    # drag mode: the whole rectangle moves, every corner by the same amount
    d.find_element("css selector", ".leaflet-pm-icon-edit").click()  # edit mode off
    _tool(d, "drag")
    rect = _shapes(d)[1][1]
    ActionChains(d).move_to_element_with_offset(m, -200, 160).click_and_hold() \
        .move_by_offset(60, -40).release().perform()
    _wait(d, lambda d: _shapes(d)[1][1] != rect, "the rectangle to move")
    delta = np.array(_shapes(d)[1][1]) - np.array(rect)
    assert np.ptp(delta[:, 0]) < 1e-6 and np.ptp(delta[:, 1]) < 1e-6
    assert delta[0, 0] > 0 and delta[0, 1] > 0  # east and north: right and up on the screen
    d.find_element("css selector", ".leaflet-pm-icon-drag").click()
    # undo (Ctrl+Z) takes the drag back
    ActionChains(d).key_down(Keys.CONTROL).send_keys("z").key_up(Keys.CONTROL).perform()
    assert _shapes(d)[1][1] == rect
    _wait(d, lambda d: d.find_element("id", "legend").get_attribute("data-stale") == "0",
          "the preview after undo")

    # the value under the cursor is the cost map's value there (quantised to the 1/255 steps
    # of the colour table; any of the 3 x 3 cells around the point, for a point on a cell edge)
    ActionChains(d).move_to_element_with_offset(m, 130, -90).perform()
    shown = _wait(d, lambda d: d.find_element("id", "cursor-pos").get_attribute("data-value"),
                  "the value under the cursor")
    text = d.find_element("id", "cursor-pos").text
    plat, plon = map(float, re.match(r"([\d.]+) N ([\d.]+) E", text).groups())
    spec = parse_costmap(d.execute_script("return studio.costmapSpec()"))
    from airdrop.costmap.mapdata import resolve_map_path

    cm = compute_costmap(spec.model_copy(update={"map": str(resolve_map_path(spec.map))}), work)
    x, y = LocalFrame(cm.origin).to_local([plon], [plat])  # north, east [m]
    i = int(np.argmin(abs(np.asarray(cm.x) - x[0])))
    j = int(np.argmin(abs(np.asarray(cm.y) - y[0])))
    near = np.asarray(cm.values)[max(i - 1, 0):i + 2, max(j - 1, 0):j + 2]
    assert np.min(np.abs(near - float(shown))) <= 0.5 / 255 + 1e-9, (shown, near)
    assert "cost-map value" in text

    # corners clicked inside another shape go to the new polygon (the shape under them does not
    # swallow the clicks)
    _draw(d, [(-30, -20), (30, -20), (0, 25)])
    _wait(d, lambda d: len(_shapes(d)) == 3, "the triangle inside the square")
    assert _shapes(d)[2][0] == "high" and len(_shapes(d)[2][1]) == 3
    _no_page_errors(d)


@needs_chromium
def test_save_refuse_overwrite_confirm_and_unsaved_prompt(server, browser):
    """Save; a second save onto the file asks first (Cancel keeps the file, OK replaces it);
    leaving the page with unsaved changes asks; the file loads back into the drawing."""
    from selenium.webdriver.support.ui import Select

    from airdrop.scenario import load_scenario

    url, work = server
    d = browser
    d.get(url + "/")
    _ready(d)
    Select(d.find_element("id", "level")).select_by_value("exclusion")
    _draw(d, [(-70, -50), (70, -50), (70, 50), (-70, 50)])
    _wait(d, lambda d: len(_shapes(d)) == 1, "the square")
    assert d.execute_script("return document.body.dataset.dirty") == "1"
    path = d.find_element("id", "scenario-path")
    path.clear()
    path.send_keys("browser/kotka.toml")
    d.find_element("id", "btn-save").click()
    _wait(d, lambda d: "saved" in d.find_element("id", "file-status").text, "the save")
    target = work / "browser" / "kotka.toml"
    saved = target.read_text()
    sc = load_scenario(target)
    assert len(sc.costmap.exclusions) == 1 and len(sc.costmap.exclusions[0].polygon) == 4
    assert d.execute_script("return document.body.dataset.dirty") == "0"
    assert not _asks_before_leaving(d)

    # a change, then Save again: the page asks; Cancel keeps the file as it was
    speed = d.find_element("id", "wind-speed")
    speed.clear()
    speed.send_keys("8")
    d.find_element("id", "wind-from").click()
    d.find_element("id", "btn-save").click()
    a = _alert(d)
    assert "already exists" in a.text and "browser/kotka.toml" in a.text
    a.dismiss()
    _wait(d, lambda d: "not saved" in d.find_element("id", "file-status").text, "the refusal")
    assert target.read_text() == saved
    # OK replaces it
    d.find_element("id", "btn-save").click()
    _alert(d).accept()
    _wait(d, lambda d: "saved" in (t := d.find_element("id", "file-status").text)
          and "not" not in t, "the overwrite")
    sc = load_scenario(target)
    # 8 m/s from 270 deg (the west) is air moving towards the east: [north, east] = [0, 8]
    assert d.find_element("id", "wind-from").get_attribute("value") == "270"
    np.testing.assert_allclose(sc.wind.velocity_ms, [0.0, 8.0, 0.0], atol=1e-3)
    assert "TOWARDS: north 0.00 m/s, east 8.00 m/s" in d.find_element("id", "wind-towards").text

    # the bundled dropsonde, picked from the list the server gives, with its profile plot
    Select(d.find_element("id", "wind-kind")).select_by_value("bundled")
    assert d.execute_script("return studio.scenarioDict().wind.file") == \
        "bundled:p3_dropsonde_20200117.csv"
    _wait(d, lambda d: d.find_element("id", "wind-plot").is_displayed(), "the bundled profile")
    Select(d.find_element("id", "wind-kind")).select_by_value("constant")

    # unsaved changes: reloading the page asks first
    d.find_element("css selector", "#shape-list li").click()
    d.find_element("id", "btn-delete").click()
    assert d.execute_script("return document.body.dataset.dirty") == "1"
    assert _asks_before_leaving(d)
    d.refresh()
    _ready(d)
    assert not _asks_before_leaving(d)  # nothing changed on the fresh page
    assert not _shapes(d)
    path = d.find_element("id", "scenario-path")
    path.clear()
    path.send_keys("browser/kotka.toml")
    d.find_element("id", "btn-load").click()
    _wait(d, lambda d: "loaded" in d.find_element("id", "file-status").text, "the load")
    assert [s[0] for s in _shapes(d)] == ["exclusion"]
    assert float(d.find_element("id", "wind-speed").get_attribute("value")) == pytest.approx(8)

    # an error shows beside the control that caused it, in the page's words
    path.clear()
    path.send_keys("../outside.toml")
    d.find_element("id", "btn-save").click()
    box = _wait(d, lambda d: d.find_elements("css selector", ".field-error[data-for="
                                             "'scenario-path']"), "the error next to the path")
    assert box[0].text.startswith("Scenario path:") and str(work) not in box[0].text
    assert not (work.parent / "outside.toml").exists()


def _wind_file():
    from importlib import resources

    return Path(str(resources.files("airdrop") / "data" / "D20200117_143249QC.nc"))


def _start_run(d, runs, samples, policies):
    for field, value in (("run-runs", runs), ("run-samples", samples)):
        e = d.find_element("id", field)
        e.clear()
        e.send_keys(str(value))
    for box in d.find_elements("css selector", "#run-policies input"):
        if box.is_selected() != (box.get_attribute("data-policy") in policies):
            box.click()
    d.find_element("id", "btn-run").click()
    return _wait(d, lambda d: d.find_element("id", "run-progress").get_attribute("data-run"),
                 "the run to start")


def _upload_dropsonde(d, work):
    from selenium.webdriver.support.ui import Select

    Select(d.find_element("id", "wind-kind")).select_by_value("file")
    d.find_element("id", "wind-file").send_keys(str(_wind_file()))
    d.find_element("id", "btn-wind-upload").click()
    _wait(d, lambda d: re.search(r"winds/\S+ read|not done", d.find_element(
        "id", "wind-status").text), "the wind upload")
    assert not d.find_elements("css selector", ".field-error"), d.find_element(
        "css selector", ".field-error").text
    assert (work / "winds" / "D20200117_143249QC.nc").is_file()
    rows = {r.find_elements("css selector", "td")[0].text
            for r in d.find_elements("css selector", "#wind-summary tr")}
    assert "kind" in rows and len(rows) >= 3, rows
    _wait(d, lambda d: d.find_element("id", "wind-plot").is_displayed(), "the profile plot")
    wind = d.execute_script("return studio.scenarioDict().wind")
    assert (wind["kind"], wind["file"]) == ("file", "winds/D20200117_143249QC.nc")


@needs_chromium
def test_reload_reattaches_to_a_running_job_and_cancels_it(server, browser):
    """Upload a dropsonde (the bundled ASPEN QC netCDF), start a run on it, reload the page:
    the page finds the run (GET /api/runs), follows its progress, and Cancel stops it."""
    url, work = server
    d = browser
    d.get(url + "/")
    _ready(d)
    _upload_dropsonde(d, work)
    # a refused run: the message sits beside the box that caused it, under that box's label
    runs = d.find_element("id", "run-runs")
    runs.clear()
    runs.send_keys("0")
    d.find_element("id", "btn-run").click()
    box = _wait(d, lambda d: d.find_elements("css selector", ".field-error[data-for='run-runs']"),
                "the error beside Runs per policy")
    assert box[0].text.startswith("Runs per policy") and "1" in box[0].text, box[0].text
    assert not (work / "studio-runs").exists() or not any((work / "studio-runs").iterdir())
    jid = _start_run(d, 50, 20000, {"fixed", "optimized"})
    assert not d.find_elements("css selector", ".field-error")
    assert d.find_element("id", "btn-run").get_attribute("disabled")
    d.refresh()
    _ready(d)
    _wait(d, lambda d: d.find_element("id", "run-progress").get_attribute("data-run") == jid,
          "the page to re-attach")
    assert d.find_element("css selector", f"#past-runs li[data-run='{jid}']")
    assert not d.find_element("id", "btn-cancel-run").get_attribute("disabled")
    d.find_element("id", "btn-cancel-run").click()
    _wait(d, lambda d: d.find_element("id", "run-progress").get_attribute("data-state")
          == "cancelled", "the cancel", 60)
    assert "cancelled" in d.find_element("id", "run-stage").text
    assert not d.find_element("id", "btn-run").get_attribute("disabled")
    _wait(d, lambda d: d.find_elements("css selector",
                                       f"#past-runs li[data-run='{jid}'][data-state='cancelled']"),
          "the run listed as cancelled")
    assert not (work / "studio-runs" / jid / "metrics.json").exists()


@needs_chromium
@pytest.mark.slow
def test_dropsonde_run_result_layers_and_links(server, browser):
    """Fly a small run (4 drops, fixed policy) on an uploaded dropsonde: the result layers are
    on the map and can be switched off, the metrics table and the download links are there, and
    the impacts file holds the 4 drops (a few minutes with the run's numba compilation)."""
    url, work = server
    d = browser
    d.get(url + "/")
    _ready(d)
    _upload_dropsonde(d, work)
    jid = _start_run(d, 4, 2000, {"fixed"})
    _wait(d, lambda d: d.find_element("id", "run-progress").get_attribute("data-state")
          in ("done", "failed"), "the run", 500)
    assert d.find_element("id", "run-progress").get_attribute("data-state") == "done", \
        d.find_element("id", "run-stage").text
    layers = _wait(d, lambda d: {b.get_attribute("data-layer") for b in d.find_elements(
        "css selector", "#result-layers input")}, "the result layers")
    assert {"release_box", "carp", "aim_point", "impacts:fixed", "cep:fixed"} <= layers, layers
    assert len(d.find_elements("css selector", "path.result-impacts")) == 4
    assert len(d.find_elements("css selector", "path.result-cep")) == 2  # 50 % and 90 %
    d.find_element("css selector", "#result-layers input[data-layer='impacts:fixed']").click()
    assert not d.find_elements("css selector", "path.result-impacts")
    links = {a.get_attribute("data-file"): a.get_attribute("href")
             for a in d.find_elements("css selector", "#downloads a")}
    assert {"impacts.geojson", "impacts.csv", "metrics.json", "summary.md",
            "scenario.toml"} <= set(links)
    import urllib.request

    with urllib.request.urlopen(links["impacts.geojson"]) as r:
        gj = json.load(r)
    assert sum(f["properties"].get("kind") == "impact" for f in gj["features"]) == 4
    with urllib.request.urlopen(links["metrics.json"]) as r:
        cep50 = json.load(r)["metrics"]["fixed"]["cep50_m"]
    row = d.find_element("css selector", "#metrics-table tr[data-metric='cep50_m']")
    assert float(row.find_elements("css selector", "td")[1].text) == pytest.approx(cep50, abs=0.05)
    assert d.find_element("css selector", f"#past-runs li[data-run='{jid}'][data-state='done']")
    _no_page_errors(d)


@needs_chromium
def _settled_tiles(state):
    """``(srcs, centre)`` when every tile image is of one zoom level, else None."""
    srcs, centre = state
    zooms = {s.rsplit("/tiles/", 1)[-1].split("/")[0] for s in srcs}
    return (srcs, centre) if srcs and len(zooms) == 1 else None


def test_tile_layer_from_config(tmp_path, browser):
    """With ``--tiles`` the page asks for XYZ tiles of the URL template around the map (the URLs
    point at this server: nothing leaves the machine); Leaflet places them."""
    work = tmp_path / "work"
    work.mkdir()
    srv, th, url = _serve(work, lambda port: {
        "tiles": f"http://127.0.0.1:{port}/tiles/{{z}}/{{x}}/{{y}}.png"})
    try:
        browser.get(url + "/")
        _ready(browser)
        # the tiles and the centre read together, once the zoom has settled: during Leaflet's
        # zoom animation the pane holds the tiles of two zoom levels (a clean CI run saw it)
        srcs, centre = _wait(browser, lambda d: _settled_tiles(d.execute_script(
            "const c = studio.map.getCenter(); return [[...document.querySelectorAll("
            "'.leaflet-tile-pane img')].map(i => i.src), [c.lat, c.lng]]")),
            "the tiles of one zoom level")
    finally:
        srv.should_exit = True
        th.join(10)
    import math

    port = url.rsplit(":", 1)[1]
    zxy = [tuple(map(int, re.fullmatch(rf"http://127.0.0.1:{port}/tiles/(\d+)/(\d+)/(\d+).png",
                                       s).groups())) for s in srcs]
    z = {t[0] for t in zxy}
    assert len(z) == 1 and 12 <= (z := z.pop()) <= 19
    # the map's centre lies in one of the tiles asked for (the slippy-map tile formula)
    n = 2 ** z
    x = int((centre[1] + 180) / 360 * n)
    y = int((1 - math.asinh(math.tan(math.radians(centre[0]))) / math.pi) / 2 * n)
    assert (z, x, y) in zxy
