"""The report in a real browser: headless Chromium opens report.html from disk.

Checked: no console error, no request other than file:, data: (and about:srcdoc, the replay
frame), a 3D canvas that is not blank, a time slider that changes the picture, every figure
image loaded, and the controller buttons of a comparison switching the replay. Screenshots go
to ``springskin-report-shots`` in the temporary folder (or ``SPRINGSKIN_SHOTS``).
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from report_browser import (
    SHOTS,
    Replay,
    chromium,
    console_errors,
    open_page,
    png_array,
    remote_urls,
    requested_urls,
    require_chromium,
    wait_for,
)
from report_runs import scripted_run

#: A canvas whose pixel standard deviation is below this is taken as blank [0-255].
BLANK_STD = 8.0
#: A pixel whose largest channel change is above this has changed [0-255].
PIXEL_CHANGE = 24
#: Two pictures with fewer changed pixels than this are taken as equal.
SAME_PIXELS = 200


@pytest.fixture(scope="module")
def browser():
    with chromium() as driver:
        yield driver


def check_report(driver, path, name: str, n_replays: int = 1) -> None:
    """Everything the browser test asserts on one report; screenshots under SHOTS/name*."""
    from selenium.webdriver.common.by import By

    SHOTS.mkdir(parents=True, exist_ok=True)
    open_page(driver, path)
    # the page opens light: a still picture, no 3D canvas until the replay is opened
    assert driver.find_element(By.ID, "replay-frame").get_attribute("hidden") is not None
    assert driver.find_elements(By.CSS_SELECTOR, "#replay-still img")
    seconds = full_page_screenshot(driver, SHOTS / f"{name}-full-page.png")
    assert seconds < 60, f"the full-page screenshot took {seconds:.1f} s"
    driver.execute_script("document.getElementById('replay-open').click()")
    replay = Replay(driver)
    replay.wait_ready(require_paused=True)

    images = driver.find_elements(By.CSS_SELECTOR, "#figures img")
    assert images, "the report shows no figure"
    wait_for(lambda: driver.execute_script("return document.readyState") == "complete")
    widths = [driver.execute_script("return arguments[0].naturalWidth", im) for im in images]
    assert all(w > 0 for w in widths), f"figure images that did not load: {widths}"

    assert replay.paused()
    t0 = replay.seek(0.15)
    first = replay.canvas_png()
    t1 = replay.seek(0.85)
    time.sleep(0.5)
    second = replay.canvas_png()
    (SHOTS / f"{name}-replay-early.png").write_bytes(first)
    (SHOTS / f"{name}-replay-late.png").write_bytes(second)
    a, b = png_array(first), png_array(second)
    assert a.std() > BLANK_STD, f"the 3D canvas looks blank (pixel std {a.std():.2f})"
    assert t1 > t0, f"the slider did not move the time ({t0} -> {t1})"
    changed = int((np.abs(a - b).max(axis=2) > PIXEL_CHANGE).sum())
    assert changed > SAME_PIXELS, f"moving the slider did not change the picture ({changed} px)"

    buttons = driver.find_elements(By.CSS_SELECTOR, ".replay-pick")
    assert len(buttons) == (n_replays if n_replays > 1 else 0)
    if n_replays > 1:
        # Out of view while the next replay loads (a playing software canvas is slow).
        driver.execute_script("window.scrollTo(0, 0); arguments[0].click()", buttons[-1])
        wait_for(lambda: driver.find_element(By.TAG_NAME, "body").get_attribute("data-replay"))
        assert driver.find_element(By.TAG_NAME, "body").get_attribute("data-replay") == str(
            n_replays - 1
        )
        assert buttons[-1].get_attribute("aria-pressed") == "true"
        replay.wait_ready()
        replay.seek(0.85)
        other = replay.canvas_png()
        (SHOTS / f"{name}-replay-last-controller.png").write_bytes(other)
        assert png_array(other).std() > BLANK_STD

    driver.save_screenshot(str(SHOTS / f"{name}-page.png"))
    errors = console_errors(driver)
    assert not errors, f"console errors: {errors}"
    remote = remote_urls(requested_urls(driver))
    assert not remote, f"network requests: {remote}"


def full_page_screenshot(driver, path) -> float:
    """A screenshot of the whole page, as headless tools take them; returns its time [s]."""
    import base64

    t0 = time.monotonic()
    size = driver.execute_cdp_cmd("Page.getLayoutMetrics", {})["cssContentSize"]
    clip = {"x": 0, "y": 0, "width": size["width"], "height": size["height"], "scale": 1}
    shot = driver.execute_cdp_cmd(
        "Page.captureScreenshot", {"format": "png", "captureBeyondViewport": True, "clip": clip}
    )
    path.write_bytes(base64.b64decode(shot["data"]))
    return time.monotonic() - t0


def test_single_run_report_in_browser(browser, tmp_path):
    path = scripted_run(tmp_path / "single").report().page
    check_report(browser, path, "scripted-single")


def test_compare_report_in_browser(browser, tmp_path):
    controllers = ("nsb-arctan", "nsb-linear", "apf")
    path = scripted_run(tmp_path / "compare", controllers).report().page
    check_report(browser, path, "scripted-compare", n_replays=len(controllers))


def test_skip_message_names_the_packages(monkeypatch):
    import report_browser

    monkeypatch.setattr(report_browser, "CHROMIUM", "/nonexistent/chromium")
    with pytest.raises(pytest.skip.Exception, match="chromium-driver"):
        require_chromium()
