"""The report in a real browser: Debian's Chromium, headless, driven by playwright. The page
loads with no console error and no request beyond itself, every image decodes (Chromium
shows a truncated PNG from its header: tests/lab_report/test_report_page.py compares the
embedded bytes with the files), the tables are there, and a screenshot of it is not blank.
Skipped, with the reason, where there is no Chromium or no playwright (.ci/run installs
both)."""

from __future__ import annotations

import io
import shutil
from pathlib import Path

import numpy as np
import pytest

CHROMIUM = Path(shutil.which("chromium") or "/usr/bin/chromium")
# what Chromium needs on a closed network and as root: no sandbox, no GPU, no background
# connections (refused here, many at a time), a fresh profile
FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]

pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def browser_page(tmp_path_factory):
    """A playwright page of a headless Chromium with a fresh profile; its console errors,
    page errors and requests are collected."""
    sync_api = pytest.importorskip("playwright.sync_api",
                                   reason="playwright is not installed (pip install playwright)")
    if not CHROMIUM.is_file():
        pytest.skip(f"no Chromium at {CHROMIUM} (Debian: apt-get install -y chromium)")
    profile = tmp_path_factory.mktemp("chromium_profile")
    with sync_api.sync_playwright() as driver:
        context = driver.chromium.launch_persistent_context(
            str(profile), executable_path=str(CHROMIUM), headless=True, args=FLAGS,
            viewport={"width": 1280, "height": 900})
        try:
            page = context.new_page()
            page.problems, page.requests = [], []
            page.on("console", lambda m: m.type == "error" and page.problems.append(m.text))
            page.on("pageerror", lambda error: page.problems.append(str(error)))
            page.on("request", lambda request: page.requests.append(request.url))
            yield page
        finally:
            context.close()


def test_chromium_renders_the_comparison_report(browser_page, comparison_folder, tmp_path):
    page, path = browser_page, comparison_folder / "report.html"
    page.goto(path.as_uri(), wait_until="load")
    assert page.problems == []  # no console error, no script error
    assert page.requests == [path.as_uri()]  # nothing fetched beyond the file itself
    images = page.evaluate("Array.from(document.images, i => [i.complete, i.naturalWidth])")
    assert len(images) == 18  # 15 PNGs and 3 response spectra (SVG)
    assert all(complete and width > 0 for complete, width in images), images
    decoded = page.evaluate("Promise.all(Array.from(document.images, i => i.decode().then("
                            "() => 'ok', error => String(error))))")
    assert decoded == ["ok"] * len(images)
    assert page.locator("table.data").count() == 6  # Tables 2-5, FRF/PSD, spectra
    assert page.locator("#verdict h2").inner_text() == "Verdict: FAIL"
    shot = tmp_path / "report.png"
    page.screenshot(path=str(shot), full_page=True)
    pixels = _rgb(shot.read_bytes())
    assert pixels.shape[0] > 2000  # the whole page, not only the viewport
    light = np.all(pixels > 240, axis=2).mean()
    dark = np.all(pixels < 100, axis=2).mean()
    # a page of text, tables and figures: mostly light, some dark (text, curves); a blank
    # or failed render is one colour
    assert 0.5 < light < 0.99 and dark > 0.002, (light, dark)
    assert len(np.unique(pixels.reshape(-1, 3)[::97], axis=0)) > 50  # colours of the figures


def _rgb(png: bytes) -> np.ndarray:
    """The screenshot as an (rows, columns, 3) uint8 array."""
    from PIL import Image

    with Image.open(io.BytesIO(png)) as image:
        return np.asarray(image.convert("RGB"))
