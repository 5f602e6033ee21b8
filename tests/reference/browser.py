"""Headless Debian Chromium for the report tests, driven by selenium (test code only).

The browser is the system's ``/usr/bin/chromium`` with ``/usr/bin/chromedriver``; no
browser is downloaded.  Each page is opened from disk with the network switched off
(the flags below, and the DevTools network emulation offline), so a page that needs
the network fails its test.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import time
from pathlib import Path

CHROMIUM = os.environ.get("AIRDROPSIM_CHROMIUM", "/usr/bin/chromium")
CHROMEDRIVER = os.environ.get("AIRDROPSIM_CHROMEDRIVER", "/usr/bin/chromedriver")

FLAGS = (
    "--headless=new",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-dev-shm-usage",
    # plotly's 3-D plots need WebGL: software rendering in a GPU-less headless browser
    "--enable-unsafe-swiftshader",
    "--use-angle=swiftshader",
)


def missing() -> str | None:
    """Why the browser cannot run here, or None."""
    for path in (CHROMIUM, CHROMEDRIVER):
        if not Path(path).exists():
            return f"{path} is missing (apt-get install -y chromium chromium-driver)"
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "the selenium package is missing (pip install selenium)"
    return None


class Browser:
    """One headless Chromium with a fresh profile; :meth:`open` loads a page offline."""

    def __init__(self, width: int = 1280, height: int = 900) -> None:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service

        self.profile = tempfile.mkdtemp(prefix="airdropsim-chromium-")
        opts = webdriver.ChromeOptions()
        opts.binary_location = CHROMIUM
        for f in FLAGS:
            opts.add_argument(f)
        opts.add_argument(f"--user-data-dir={self.profile}")
        opts.add_argument(f"--window-size={width},{height}")
        opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
        self.driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)
        self.driver.execute_cdp_cmd("Network.enable", {})
        self.driver.execute_cdp_cmd(
            "Network.emulateNetworkConditions",
            {"offline": True, "latency": 0, "downloadThroughput": -1, "uploadThroughput": -1},
        )

    def open(self, page: Path, timeout: float = 60.0, *, until: str = "ready") -> float:
        """Load ``page`` and wait until every plot has drawn (``until="first-view"``: the
        plots in the window); return the seconds it took."""
        self.driver.get_log("browser")  # drop the messages of earlier pages
        start = time.perf_counter()
        self.driver.get(Path(page).resolve().as_uri())
        while True:
            state = self.driver.execute_script("return document.body.dataset.plots")
            first = self.driver.execute_script("return document.body.dataset.firstView")
            if state in ("ready", "error") or (until == "first-view" and first == "drawn"):
                break
            if time.perf_counter() - start > timeout:
                raise TimeoutError(f"{page}: plots not drawn in {timeout:g} s (state {state})")
            time.sleep(0.05)
        return time.perf_counter() - start

    def state(self) -> str:
        return self.driver.execute_script("return document.body.dataset.plots")

    def console_errors(self) -> list[str]:
        return [e["message"] for e in self.driver.get_log("browser") if e["level"] == "SEVERE"]

    def undrawn_plots(self) -> list[str]:
        """Ids of the plot containers with no drawn SVG or canvas content."""
        return self.driver.execute_script(
            """
            const bad = [];
            for (const d of document.querySelectorAll('.plot')) {
              const svg = d.querySelectorAll('svg.main-svg .plot *, svg.main-svg .trace');
              const gl = Array.from(d.querySelectorAll('canvas'))
                .filter((c) => c.width > 0 && c.height > 0);
              const box = d.getBoundingClientRect();
              if ((svg.length === 0 && gl.length === 0) || box.width < 10 || box.height < 10)
                bad.push(d.id);
            }
            return bad;
            """
        )

    def numbers(self) -> list[tuple[str, str, str]]:
        """(data-key, data-value, shown text) of every tagged number of the page."""
        return self.driver.execute_script(
            "return Array.from(document.querySelectorAll('.num[data-key]'))"
            ".map((e) => [e.dataset.key, e.dataset.value, e.textContent]);"
        )

    def screenshot(self, path: Path, *, full: bool = True) -> Path:
        """A PNG of the page (``full``: the whole page, not only the window)."""
        size = self.driver.get_window_size()
        if full:
            h = self.driver.execute_script("return document.documentElement.scrollHeight")
            self.driver.set_window_size(size["width"], min(int(h) + 100, 16000))
        self.driver.save_screenshot(str(path))
        if full:
            self.driver.set_window_size(size["width"], size["height"])
        return path

    def close(self) -> None:
        try:
            self.driver.quit()
        finally:
            shutil.rmtree(self.profile, ignore_errors=True)
