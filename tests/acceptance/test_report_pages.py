"""Each command's report.html in a real browser: headless Debian Chromium, offline.

For every page kind the test runs the real command into one small output folder per
session (point-mass or short runs), opens ``report.html`` from disk with the network
off, waits for the plots, takes a screenshot (kept under pytest's base temporary
folder, ``screenshots/``), and checks that the console has no error, that every plot
container has drawn, and that every number the page tags with its source
(``data-key="file#path"``) equals the value in that file, the key numbers among them.
``airdropsim report DIR`` must rebuild the same bytes.

Without Chromium the tests skip and say why (``pytest -ra`` prints it); under CI
(``CI=1``, set by ``.ci/run``) they fail instead.
"""

from __future__ import annotations

import csv
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.reference import browser as chromium

CLI = [sys.executable, "-m", "airdropsim.cli.main"]

#: The writing command of each page kind (small, fast cases).
COMMANDS = {
    "simulate": ["simulate", "--model", "pointmass"],
    "mission": ["simulate", "--mission", "--model", "pointmass"],
    "sweep": [
        "sweep",
        "--model",
        "pointmass",
        "--horizontal-speed",
        "30,40",
        "--diameter",
        "0.8,1.0",
    ],
    "study": ["study", "paper", "--workers", "2"],
    # level flight: the pull-up spread, and three no_release failures to link to
    "montecarlo": [
        "montecarlo",
        "--model",
        "pointmass",
        "--samples",
        "64",
        "--seed",
        "7",
        "--workers",
        "1",
        "--end-point",
        "level_flight",
        "--quiet",
    ],
    # a geodetic site: the optional map button; the target 333 m north, 76 m east
    "carp": [
        "carp",
        "--model",
        "pointmass",
        "--set",
        "site.geodetic=true",
        "--set",
        "site.latitude=47.3",
        "--set",
        "site.longitude=8.5",
        "--target-geodetic",
        "47.303,8.501",
        "--track-point",
        "0,75.6",
    ],
    "compare": ["compare"],
}

#: Numbers each page must show (file#path), beside every other tagged one.
KEY_NUMBERS = {
    "simulate": [
        "summary.json#end_state.t",
        "summary.json#steady_descent_rate",
        "summary.json#peak_riser_force",
        "summary.json#descent_analysis.release.t",
    ],
    "mission": [
        "summary.json#events.cut.t",
        "summary.json#mission_analysis.pullup.altitude_loss",
        "summary.json#mission_analysis.pullup.peak_load_factor",
        "summary.json#mission_analysis.inflation.peak_opening_force",
        "summary.json#mission_analysis.inflation.pflanz.force",
    ],
    "sweep": ["sweep.csv#0.release_drop", "sweep.csv#3.stabilization_x"],
    "study": ["multibody/sweep.csv#0.release_drop", "pointmass/sweep.csv#19.release_x"],
    "montecarlo": [
        "summary.json#samples",
        "summary.json#cep50",
        "summary.json#r95",
        "summary.json#success_probability",
        "summary.json#success_wilson_95.0",
        "summary.json#success_wilson_95.1",
        "summary.json#ellipses.1sigma.semi_major",
        "summary.json#failures.no_release",
        "summary.json#pullup.altitude_loss.median",
    ],
    "carp": [
        "carp.json#ejection_x",
        "carp.json#ejection_z",
        "carp.json#miss_distance",
        "carp.json#ejection_latitude",
    ],
    "compare": ["compare.json#rows.2.dx", "compare.json#rows.5.ddrop"],
    "predict": ["predictions.csv#-1.end_x", "predictions.csv#-1.release_t", "predictions.csv#0.t"],
}


def _need_browser() -> None:
    why = chromium.missing()
    if why is None:
        return
    if os.environ.get("CI"):
        pytest.fail(f"CI must run the browser tests, but {why}")
    pytest.skip(f"browser tests skipped: {why}")


#: The predict page's flight: a short descent, its simulated telemetry at 2 Hz, replayed
#: by the predictor on the point mass with a fixed sample count (reproducible, quick).
PREDICT_SETS = ["--set", "deployment.altitude=120"]


def _predict_folder(base: Path, out: Path) -> None:
    """``simulate --telemetry`` then ``predict --replay``: a real predictions.csv."""
    tel = base / "predict-telemetry"
    for args in (
        ["simulate", *PREDICT_SETS, "--model", "pointmass", "--telemetry", str(tel),
         "--telemetry-rate", "2", "--out", str(base / "predict-flight")],
        ["predict", "--replay", str(tel / "telemetry.csv"), *PREDICT_SETS, "--model",
         "pointmass", "--samples", "8", "--seed", "3", "--out", str(out)],
    ):  # fmt: skip
        proc = subprocess.run([*CLI, *args], capture_output=True, text=True, timeout=1800)
        assert proc.returncode == 0, proc.stderr


@pytest.fixture(scope="session")
def folders(tmp_path_factory):
    """kind -> its output folder, each written once per session on first use."""
    base = tmp_path_factory.mktemp("report-pages")
    made: dict[str, Path] = {}

    def get(kind: str) -> Path:
        if kind not in made:
            out = base / kind
            if kind == "predict":
                _predict_folder(base, out)
                assert (out / "report.html").is_file()
            else:
                proc = subprocess.run(
                    [*CLI, *COMMANDS[kind], "--out", str(out)],
                    capture_output=True,
                    text=True,
                    timeout=1800,
                )
                assert proc.returncode == 0, proc.stderr
                assert f"wrote {out / 'report.html'}" in proc.stdout
            made[kind] = out
        return made[kind]

    return get


@pytest.fixture(scope="session")
def browser():
    _need_browser()
    b = chromium.Browser()
    yield b
    b.close()


@pytest.fixture(scope="session")
def shots(tmp_path_factory):
    return tmp_path_factory.mktemp("screenshots")


def _resolve(folder: Path, key: str):
    """The value ``file#path`` names: a JSON path, or ``row.column`` of a CSV."""
    file, path = key.split("#", 1)
    if file.endswith(".json"):
        data = json.loads((folder / file).read_text())
        for part in path.split("."):
            data = data[int(part)] if isinstance(data, list) else data[part]
        return data
    row, col = path.split(".", 1)
    with (folder / file).open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    return rows[int(row)][col]


def _last_row(folder: Path, key: str) -> str:
    """``file#-1.col`` -> ``file#N.col`` with N the CSV's last row (the final prediction)."""
    if "#-1." not in key:
        return key
    file = key.split("#", 1)[0]
    with (folder / file).open(newline="") as fh:
        n = sum(1 for _ in csv.DictReader(fh))
    return key.replace("#-1.", f"#{n - 1}.")


def _same(shown: str, stored) -> bool:
    if shown == "":  # the page shows n/a: nothing, or a non-finite number, in the file
        if stored is None or stored == "":
            return True
        try:
            return not math.isfinite(float(stored))
        except (TypeError, ValueError):
            return False
    return float(shown) == float(stored)  # exact: the page holds repr of the file's float


@pytest.mark.slow
@pytest.mark.parametrize("kind", list(KEY_NUMBERS))
def test_the_page_draws_offline_with_no_console_error_and_the_files_numbers(
    kind, folders, browser, shots
):
    folder = folders(kind)
    page = folder / "report.html"
    # 5 MB: the issue's bound for a 10,000-sample campaign holds for every small page
    assert page.stat().st_size < 5_000_000
    browser.open(page)
    shot = browser.screenshot(shots / f"{kind}.png")
    print(f"screenshot of the {kind} page: {shot}")
    assert browser.state() == "ready"
    assert browser.console_errors() == []
    assert browser.undrawn_plots() == []
    assert browser.driver.execute_script("return document.querySelectorAll('.plot').length") > 0
    numbers = browser.numbers()
    keys = {k for k, _, _ in numbers}
    assert {_last_row(folder, k) for k in KEY_NUMBERS[kind]} <= keys
    wrong = [
        (k, v, _resolve(folder, k)) for k, v, _ in numbers if not _same(v, _resolve(folder, k))
    ]
    assert wrong == []
    # every figure has its text summary
    assert browser.driver.execute_script(
        "return Array.from(document.querySelectorAll('figure'))"
        ".every((f) => f.querySelector('figcaption').textContent.trim().length > 20)"
    )


@pytest.mark.slow
@pytest.mark.parametrize("kind", [k for k in KEY_NUMBERS if k != "predict"])
def test_report_dir_rebuilds_the_page_the_command_wrote(kind, folders):
    folder = folders(kind)
    written = (folder / "report.html").read_bytes()
    (folder / "report.html").unlink()
    proc = subprocess.run([*CLI, "report", str(folder)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert (folder / "report.html").read_bytes() == written


@pytest.mark.slow
def test_the_campaign_page_links_each_failure_to_its_seed_and_replay_command(folders, browser):
    folder = folders("montecarlo")
    browser.open(folder / "report.html")
    d = browser.driver
    links = d.execute_script(
        "return Array.from(document.querySelectorAll('a[href^=\"#sample-\"]'))"
        ".map((a) => a.getAttribute('href'))"
    )
    with (folder / "samples.csv").open(newline="") as fh:
        failed = [r["index"] for r in csv.DictReader(fh) if r["failure"] == "no_release"]
    assert failed and links == [f"#sample-{k}" for k in failed]
    text = d.find_element("id", f"sample-{failed[0]}").find_element("xpath", "../..").text
    assert (
        f"airdropsim simulate scenario.toml --model pointmass --sample {failed[0]} --seed 7 "
        "--mission" in text
    )
    assert (folder / "scenario.toml").is_file()  # the file the replay command names


@pytest.mark.slow
def test_the_page_fits_a_phone_and_prints_without_cut_plots(folders, browser):
    page = folders("mission") / "report.html"
    d = browser.driver
    size = d.get_window_size()
    try:
        d.set_window_size(390, 844)
        browser.open(page)
        assert browser.undrawn_plots() == []
        # no sideways scrolling of the page on a phone (tables scroll in their own box)
        assert d.execute_script(
            "return document.documentElement.scrollWidth <= window.innerWidth + 1"
        )
    finally:
        d.set_window_size(size["width"], size["height"])
    browser.open(page)
    d.execute_cdp_cmd("Emulation.setEmulatedMedia", {"media": "print"})
    try:
        fits = d.execute_script(
            """
            const mm = 96 / 25.4, printable = (210 - 24) * mm;  // A4 less the 12 mm margins
            return Array.from(document.querySelectorAll('figure')).map((f) => [
              getComputedStyle(f).breakInside,
              f.querySelector('.plot').getBoundingClientRect().width <= printable + 1]);
            """
        )
    finally:
        d.execute_cdp_cmd("Emulation.setEmulatedMedia", {"media": ""})
    assert fits and all(b == "avoid" and ok for b, ok in fits)
    pdf = d.execute_cdp_cmd("Page.printToPDF", {"printBackground": True})
    assert len(pdf["data"]) > 10_000


#: Run before the page's own script: the browser is never idle and no plot scrolls into
#: view, so the plots below the first window wait (a reader printing at once).
_NEVER_IDLE = """
window.requestIdleCallback = () => 0;
window.IntersectionObserver = class { observe() {} disconnect() {} };
"""


@pytest.mark.slow
def test_the_plots_in_the_window_draw_first_and_printing_draws_the_others(folders, browser):
    page = folders("sweep") / "report.html"  # 3 plots, the last below the first window
    d = browser.driver
    hook = d.execute_cdp_cmd("Page.addScriptToEvaluateOnNewDocument", {"source": _NEVER_IDLE})
    try:
        browser.open(page, until="first-view")
        seen = d.execute_script(
            "return Array.from(document.querySelectorAll('.plot')).map((p) => {"
            "  const r = p.getBoundingClientRect();"
            "  return [p.id, r.top < innerHeight && r.bottom > 0]; })"
        )
        undrawn = set(browser.undrawn_plots())
        inside = {k for k, v in seen if v}
        assert inside and not inside & undrawn  # the window's plots have drawn
        assert undrawn and undrawn == {k for k, v in seen if not v}  # the others wait
        assert browser.state() == "loading"
        pdf = d.execute_cdp_cmd("Page.printToPDF", {"printBackground": True})
        assert len(pdf["data"]) > 10_000
        assert browser.undrawn_plots() == []  # printing drew every one
        assert browser.console_errors() == []
    finally:
        d.execute_cdp_cmd(
            "Page.removeScriptToEvaluateOnNewDocument", {"identifier": hook["identifier"]}
        )
