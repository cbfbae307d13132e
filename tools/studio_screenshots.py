"""Screenshots of the studio's main states for docs/studio.md (headless Chromium).

Usage: ``python tools/studio_screenshots.py [docs/img]`` (needs /usr/bin/chromium and
/usr/bin/chromedriver; takes a few minutes: it flies one small run).  Each PNG is reduced to
256 colours with Pillow so that it stays well under 300 kB.
"""

from __future__ import annotations

import socket
import sys
import tempfile
import threading
import time
from importlib import resources
from pathlib import Path


def _shot(d, path: Path):
    from PIL import Image

    d.save_screenshot(str(path))
    img = Image.open(path).convert("RGB")
    img.quantize(colors=256, method=Image.Quantize.MEDIANCUT).save(path, optimize=True)
    print(f"{path}: {path.stat().st_size // 1024} kB")


def _wait(d, js, timeout=300):
    t0 = time.time()
    while time.time() - t0 < timeout:
        if d.execute_script(js):
            return
        time.sleep(0.2)
    raise RuntimeError(f"timed out: {js}")


def main(out: Path):
    import uvicorn
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.keys import Keys
    from selenium.webdriver.support.ui import Select

    from airdrop.studio import create_app

    out.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix="studio-shots-"))
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    srv = uvicorn.Server(uvicorn.Config(create_app(work), host="127.0.0.1", port=port,
                                        log_level="warning", lifespan="off"))
    threading.Thread(target=srv.run, daemon=True).start()
    while not srv.started:
        time.sleep(0.05)
    opts = webdriver.ChromeOptions()
    opts.binary_location = "/usr/bin/chromium"
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
              "--window-size=1280,900", "--hide-scrollbars"):
        opts.add_argument(a)
    d = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=opts)
    try:
        d.get(f"http://127.0.0.1:{port}/")
        _wait(d, "return document.body.dataset.ready === '1' && document.body.dataset.previewHash")
        m = d.find_element("id", "map")

        def draw(level, corners):
            Select(d.find_element("id", "level")).select_by_value(level)
            n = d.execute_script("return studio.shapes().length")
            while not d.execute_script("return studio.map.pm.globalDrawModeEnabled()"):
                d.find_element("css selector", ".leaflet-pm-icon-polygon").click()
                time.sleep(0.2)
            for dx, dy in corners[:-1]:
                ActionChains(d).move_to_element_with_offset(m, dx, dy).click().perform()
            ActionChains(d).move_to_element_with_offset(m, *corners[-1]).double_click().perform()
            _wait(d, f"return studio.shapes().length === {n + 1}", 10)

        # zone mode: a high, a medium and a low zone and an exclusion
        draw("low", [(-260, -200), (150, -210), (160, 120), (-240, 140)])
        draw("medium", [(-160, -120), (120, -130), (140, 120), (-150, 140)])
        draw("high", [(-70, -50), (60, -60), (70, 50), (-60, 60)])
        draw("exclusion", [(90, -100), (180, -90), (170, -20), (100, -30)])
        Select(d.find_element("id", "mode")).select_by_value("zones")
        time.sleep(1.5)
        _wait(d, "return document.getElementById('legend').dataset.stale === '0'")
        ActionChains(d).move_to_element_with_offset(m, 0, 0).perform()
        _shot(d, out / "studio-draw.png")

        # edit mode (corner handles), and the preview marked out of date while a finer grid
        # is computed
        d.find_element("css selector", ".leaflet-pm-icon-edit").click()
        for field in ("grid-nx", "grid-ny"):
            e = d.find_element("id", field)
            e.send_keys(Keys.CONTROL, "a")
            e.send_keys("1500")
        d.find_element("id", "level-high").click()
        _wait(d, "return document.getElementById('legend').dataset.stale === '1'", 10)
        time.sleep(0.5)
        _shot(d, out / "studio-edit-stale.png")
        d.find_element("css selector", ".leaflet-pm-icon-edit").click()
        for field in ("grid-nx", "grid-ny"):
            e = d.find_element("id", field)
            e.send_keys(Keys.CONTROL, "a")
            e.send_keys("250")
        d.find_element("id", "level-high").click()
        _wait(d, "return document.getElementById('legend').dataset.stale === '0'", 120)

        # a dropsonde uploaded: QC summary and profile plot
        Select(d.find_element("id", "wind-kind")).select_by_value("file")
        wind = Path(str(resources.files("airdrop") / "data" / "D20200117_143249QC.nc"))
        d.find_element("id", "wind-file").send_keys(str(wind))
        d.find_element("id", "btn-wind-upload").click()
        _wait(d, "return /read/.test(document.getElementById('wind-status').textContent) && "
                 "!document.getElementById('wind-plot').hidden", 60)
        d.execute_script("document.getElementById('sec-wind').scrollIntoView()")
        _shot(d, out / "studio-wind.png")

        # a small run and its layers on the map
        for field, value in (("run-runs", 20), ("run-samples", 5000)):
            e = d.find_element("id", field)
            e.clear()
            e.send_keys(str(value))
        d.find_element("id", "btn-run").click()
        _wait(d, "return ['done', 'failed'].includes("
                 "document.getElementById('run-progress').dataset.state)", 900)
        _wait(d, "return document.querySelectorAll('#result-layers input').length > 0", 60)
        d.execute_script("document.getElementById('results').scrollIntoView()")
        d.execute_script("studio.map.fitBounds(L.featureGroup(Object.values("
                         "studio.state.resultLayers)).getBounds().pad(0.3))")
        time.sleep(1.5)
        _shot(d, out / "studio-results.png")
    finally:
        d.quit()
        srv.should_exit = True


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "docs/img"))
