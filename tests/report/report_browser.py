"""Headless Chromium, driven by Selenium, for the report's browser tests.

Chromium and its driver are Debian's packages ``chromium`` and ``chromium-driver``. Tests that
need them skip, saying so, where the binaries are absent; nothing is downloaded.
"""

from __future__ import annotations

import io
import json
import os
import shutil
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from urllib.parse import urlparse

import numpy as np
import pytest

CHROMIUM = os.environ.get("SPRINGSKIN_CHROMIUM", "/usr/bin/chromium")
CHROMEDRIVER = os.environ.get("SPRINGSKIN_CHROMEDRIVER", "/usr/bin/chromedriver")
#: Where the tests leave their screenshots for a person to look at.
SHOTS = Path(
    os.environ.get("SPRINGSKIN_SHOTS", Path(tempfile.gettempdir()) / "springskin-report-shots")
)
#: Schemes a self-contained page may load from; "about" is the srcdoc of the replay frame.
LOCAL_SCHEMES = frozenset({"file", "data", "about"})

FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--enable-unsafe-swiftshader",
    "--window-size=1000,800",  # a smaller canvas: software WebGL is slow
)


def require_chromium() -> None:
    """Skip the calling test when Chromium or its driver is absent."""
    missing = [p for p in (CHROMIUM, CHROMEDRIVER) if not Path(p).exists()]
    if missing:
        pytest.skip(
            "headless Chromium is absent (" + ", ".join(missing) + "): "
            "apt-get install chromium chromium-driver to run the browser tests"
        )
    pytest.importorskip("selenium", reason="the browser tests need selenium (the test extra)")


@contextmanager
def chromium() -> Iterator[object]:
    """A fresh headless Chromium with browser and network logging."""
    require_chromium()
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    profile = tempfile.mkdtemp(prefix="springskin-chromium-")
    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for flag in (*FLAGS, f"--user-data-dir={profile}"):
        opts.add_argument(flag)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)
    try:
        driver.set_page_load_timeout(60)
        yield driver
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)


def open_page(driver, path: Path) -> None:
    """Load a file, with the logs of whatever came before thrown away."""
    driver.get("about:blank")
    driver.get_log("browser")
    driver.get_log("performance")
    driver.get(path.resolve().as_uri())


def requested_urls(driver) -> list[str]:
    """URLs of every request since the last call (from the performance log)."""
    urls = []
    for entry in driver.get_log("performance"):
        msg = json.loads(entry["message"])["message"]
        if msg.get("method") == "Network.requestWillBeSent":
            urls.append(msg["params"]["request"]["url"])
        elif msg.get("method") == "Network.webSocketCreated":
            urls.append(msg["params"]["url"])
    return urls


def remote_urls(urls: list[str]) -> list[str]:
    return [u for u in urls if urlparse(u).scheme not in LOCAL_SCHEMES]


def console_errors(driver) -> list[str]:
    return [e["message"] for e in driver.get_log("browser") if e["level"] == "SEVERE"]


def png_array(png: bytes) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), float)


def wait_for(predicate, timeout: float = 30.0, interval: float = 0.2):
    """Poll until predicate() is truthy; return its value or raise AssertionError."""
    end = time.monotonic() + timeout
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > end:
            raise AssertionError(f"timed out after {timeout} s waiting for {predicate}")
        time.sleep(interval)


class Replay:
    """The viser player inside the report's replay frame.

    Buttons are pressed with JavaScript and the slider with DevTools mouse events: a
    software-rendered canvas that is playing makes WebDriver's own clicks take seconds. The
    player is paused before its frame is scrolled into view, for the same reason.
    """

    PLAY_PAUSE = "button.mantine-ActionIcon-root:not([aria-label])"

    def __init__(self, driver) -> None:
        self.driver = driver

    def _frame(self):
        from selenium.webdriver.common.by import By

        return wait_for(lambda: self.driver.find_elements(By.ID, "replay-frame"))[0]

    def enter(self) -> None:
        self.driver.switch_to.default_content()
        self.driver.switch_to.frame(self._frame())

    def leave(self) -> None:
        self.driver.switch_to.default_content()

    def _js(self, script: str, *args):
        self.enter()
        try:
            return self.driver.execute_script(script, *args)
        finally:
            self.leave()

    def wait_ready(self, timeout: float = 40.0, require_paused: bool = False) -> None:
        """Wait for the player's slider and canvas; pause; show the frame.

        With ``require_paused``, the player must have paused itself (the report's patch of
        viser's client) and viser's notices must be hidden.
        """
        ready = (
            "return !!document.querySelector('[role=slider]') && !!document.querySelector('canvas')"
        )
        wait_for(lambda: self._js(ready), timeout)
        if require_paused:
            wait_for(
                lambda: (
                    self._js("return document.documentElement.dataset.springskinPaused") == "yes"
                ),
                timeout,
            )
            assert self.paused(), "the replay did not start paused"
            shown = self._js(
                "return Array.from(document.querySelectorAll('.mantine-Notification-root'))"
                ".filter(function (n) { return n.offsetParent !== null; }).length"
            )
            assert shown == 0, f"{shown} viser notice(s) over the view"
        self.pause()
        self.driver.execute_script("arguments[0].scrollIntoView({block: 'center'})", self._frame())

    def icon(self) -> str:
        """The play/pause button's icon class ("...player-play..." when paused)."""
        return self._js(
            "var b = document.querySelector(arguments[0]);"
            "var s = b && b.querySelector('svg'); return s ? s.getAttribute('class') : '';",
            self.PLAY_PAUSE,
        )

    def paused(self) -> bool:
        return "player-play" in self.icon()

    def pause(self) -> None:
        """Press play/pause if the player is playing."""
        if not self.paused():
            self._js("document.querySelector(arguments[0]).click();", self.PLAY_PAUSE)
        wait_for(self.paused, 10)

    def time(self) -> float:
        return float(
            self._js("return document.querySelector('[role=slider]').getAttribute('aria-valuenow')")
        )

    def duration(self) -> float:
        return float(
            self._js("return document.querySelector('[role=slider]').getAttribute('aria-valuemax')")
        )

    def seek(self, fraction: float) -> float:
        """Click the time slider at a fraction of its length; return the time it shows."""
        box = self.driver.execute_script(
            "var r = arguments[0].getBoundingClientRect(); return [r.left, r.top];", self._frame()
        )
        track = self._js(
            "var r = document.querySelector('[role=slider]').parentElement"
            ".getBoundingClientRect(); return [r.left, r.top, r.width, r.height];"
        )
        x = box[0] + track[0] + 2 + fraction * (track[2] - 4)
        y = box[1] + track[1] + track[3] / 2
        for kind in ("mouseMoved", "mousePressed", "mouseReleased"):
            self.driver.execute_cdp_cmd(
                "Input.dispatchMouseEvent",
                {"type": kind, "x": x, "y": y, "button": "left", "clickCount": 1},
            )
        time.sleep(0.6)  # let the player apply the messages up to that time and draw
        return self.time()

    def canvas_png(self) -> bytes:
        """A screenshot of the 3D canvas."""
        from selenium.webdriver.common.by import By

        self.enter()
        try:
            return self.driver.find_elements(By.TAG_NAME, "canvas")[0].screenshot_as_png
        finally:
            self.leave()
