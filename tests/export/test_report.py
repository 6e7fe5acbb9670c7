"""report.html: what a page holds, and how it behaves in a real browser (headless Chromium)."""

import json
import os
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from sketch2pose.cli import main
from tests.datasets import FREECAD


@pytest.fixture(scope="module")
def solved(tmp_path_factory) -> Path:
    """A FreeCAD-drawn step solved by the command line: its report, result and CAD files."""
    out = tmp_path_factory.mktemp("solved") / "result.json"
    assert main(["solve", str(FREECAD / "problems" / "goal_00.json"), "--out", str(out)]) == 0
    return out.parent


def test_the_page_holds_every_step_and_asks_the_network_for_nothing(solved):
    page = (solved / "report.html").read_text()
    result = json.loads((solved / "result.json").read_text())
    for step in result["steps"]:
        card = page.split(f'id="step-{step["index"]}"', 1)[1].split('<div class="step', 1)[0]
        assert card.count('src="data:image/png;base64,') == 3  # sketch, drawing, overlay
        assert f'class="badge {step["status"]}"' in card and step["depth_rule"][:40] in card
    assert not re.search(r"""(src|href)=["']?(https?:)?//""", page)  # no URL leaves the file
    assert "Content-Security-Policy" in page
    assert (solved / "assembly.step").is_file() and (solved / "assembly.glb").is_file()


def test_no_export_skips_the_cad_files_but_keeps_the_report(tmp_path):
    out = tmp_path / "r" / "result.json"
    assert main(["solve", str(FREECAD / "problems" / "goal_00.json"), "--out", str(out), "--no-export"]) == 0
    assert (out.parent / "report.html").is_file()
    assert not (out.parent / "assembly.step").exists() and not (out.parent / "assembly.glb").exists()


def _chromium() -> str | None:
    for name in (os.environ.get("SKETCH2POSE_CHROMIUM"), "chromium", "chromium-browser", "google-chrome"):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


def _pixels_off_background(png: bytes) -> int:
    import cv2

    image = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR).astype(int)
    background = np.array([250, 247, 247])  # the canvas's clear colour (BGR of 0.97, 0.97, 0.98)
    return int((np.abs(image - background).sum(-1) > 30).sum())


def test_the_report_in_headless_chromium(solved):
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed (pip install playwright)")
    chromium = _chromium()
    if chromium is None:
        pytest.skip("no Chromium found (apt-get install chromium, or set SKETCH2POSE_CHROMIUM to a Chromium binary)")
    page_url = (solved / "report.html").resolve().as_uri()
    with sync_api.sync_playwright() as p:
        # SwiftShader: WebGL 2 on the CPU, the same on every machine.
        browser = p.chromium.launch(
            executable_path=chromium, args=["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--no-sandbox"]
        )
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 900})
            errors, requests = [], []
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.on("request", lambda r: requests.append(r.url))
            page.goto(page_url)
            page.wait_for_selector("canvas[data-ready='1']", timeout=20_000)
            assert errors == []
            # Nothing beyond the page itself and the files beside it.
            folder = solved.resolve().as_uri()
            assert all(url.startswith(folder) for url in requests), requests
            loaded = page.evaluate("Array.from(document.images).map(i => i.complete && i.naturalWidth > 0)")
            assert len(loaded) >= 3 and all(loaded)
            canvas = page.locator("canvas")
            full = _pixels_off_background(canvas.screenshot())
            assert full > 5000  # the assembly drawn, not a blank canvas
            # Back to the parts given: the peg leaves the view.
            page.evaluate("s => { s.value = '-1'; s.dispatchEvent(new Event('input')); }", page.locator("#step").element_handle())
            page.wait_for_timeout(200)
            assert _pixels_off_background(canvas.screenshot()) < full
            assert "the parts given" in page.inner_text("#step-label")
        finally:
            browser.close()
