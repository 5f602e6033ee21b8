"""Size and opening time of the report page of a 10,000-sample campaign (issue 15).

Runs a point-mass Monte Carlo campaign of the reference scenario and its reference
dispersion (``--samples``, default 10,000; end point ``folded_fall``) into a temporary
folder, or takes an existing campaign folder (``--folder``), writes its ``report.html``
and prints:

* the page size (the issue's bound: 5 MB) and the time to build it;
* for each of ``--opens`` openings, each in a fresh headless Debian Chromium (a cold
  start: plotly compiled again every time), from disk with the network off, the load
  average then and the page's own clock (``performance.now()``, from the start of the
  navigation):

  - **first view drawn**: every plot that meets the first window (1280 x 900 px) has
    drawn and a frame has been painted after it; the page is usable (the opening time,
    the issue's bound: 3 s);
  - **all drawn**: every plot of the page has drawn (``<body data-plots="ready">``);
    the plots below the window draw one at a time while the browser is idle;
  - the split: plotly unpacked, plotly run (compiled and executed), and the CPU time
    the browser's processes spent on the opening (less sensitive to the load).

    python benchmarks/report_page.py [--samples 10000] [--folder DIR] [--opens 5]

Other processes on the same cores lengthen the opening: the load average is printed with
each opening.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=10_000)
    ap.add_argument("--folder", type=Path, default=None)
    ap.add_argument("--opens", type=int, default=5)
    ap.add_argument("--workers", type=int, default=None)
    args = ap.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")

    from airdropsim.report.html import write_report

    with tempfile.TemporaryDirectory() as tmp:
        folder = args.folder
        if folder is None:
            from airdropsim.analysis import montecarlo as mc
            from airdropsim.scenario.load import reference_scenario

            folder = Path(tmp) / "campaign"
            s = reference_scenario()
            t0 = time.perf_counter()
            mc.run_campaign(
                mc.Campaign(s, 3, "pointmass"), args.samples, folder, workers=args.workers
            )
            print(
                f"campaign: {args.samples} point-mass samples in {time.perf_counter() - t0:.1f} s"
            )
        t0 = time.perf_counter()
        page = write_report(folder)
        build = time.perf_counter() - t0
        size = page.stat().st_size
        print(f"page: {size:,} bytes ({size / 1e6:.2f} MB; bound 5 MB), built in {build:.2f} s")

        from tests.reference.browser import Browser

        rows = []
        for k in range(args.opens):
            b = Browser()
            try:
                load = os.getloadavg()[0]
                cpu0 = _cpu(b.driver.service.process.pid)
                wall = b.open(page)
                cpu1 = _cpu(b.driver.service.process.pid)
                # the processes alive at the end (one that ended is not counted)
                cpu = sum(c - cpu0.get(pid, 0.0) for pid, c in cpu1.items()) if cpu1 else math.nan
                errors = b.console_errors()
                if errors or b.state() != "ready" or b.undrawn_plots():
                    raise SystemExit(f"the page failed to draw: {b.state()} {errors}")
                sp = b.driver.execute_script("return window.airdropsimTiming")
            finally:
                b.close()
            # a page that draws every plot at once (before the first view was timed)
            first, drawn = sp.get("firstView", sp["drawn"]) / 1e3, sp["drawn"] / 1e3
            rows.append((first, drawn))
            print(
                f"open {k + 1} (load {load:.2f}): first view drawn {first:.2f} s, all drawn "
                f"{drawn:.2f} s (plotly unpacked {sp['unpacked'] / 1e3:.2f} s, run "
                f"{(sp['plotly'] - sp['unpacked']) / 1e3:.2f} s; ready seen after "
                f"{wall:.2f} s; browser CPU {cpu:.2f} s)"
            )
        for name, i in (("first view drawn", 0), ("all drawn", 1)):
            t = [r[i] for r in rows]
            print(
                f"{name}: median {statistics.median(t):.2f} s, best {min(t):.2f} s, "
                f"worst {max(t):.2f} s"
            )
        print(f"bound 3 s to the first view; load average now {os.getloadavg()[0]:.2f}")


def _cpu(root: int) -> dict[int, float]:
    """CPU seconds (user + system) so far of the process ``root`` and each of its
    descendants, by process id (Linux ``/proc``; empty elsewhere)."""
    tick = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100
    stats: dict[int, tuple[int, float]] = {}
    for d in Path("/proc").glob("[0-9]*"):
        try:
            fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        stats[int(d.name)] = (int(fields[1]), (int(fields[11]) + int(fields[12])) / tick)
    tree = {root} if root in stats else set()
    for _ in range(8):  # chromedriver -> chromium -> its zygotes -> renderers
        tree |= {pid for pid, (ppid, _) in stats.items() if ppid in tree}
    return {pid: stats[pid][1] for pid in tree}


if __name__ == "__main__":
    main()
