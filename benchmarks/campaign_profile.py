"""Where a Monte Carlo sample's time goes, stage by stage (docs/performance.md).

Runs the reference campaign's samples in this process (no chunk files, no workers),
``--samples`` per case, and prints for each case the CPU time per sample of

* drawing and validating the sample scenarios, all of a case's samples as one chunk
  (``chunks.sample_scenarios``, as ``run_chunk`` does);
* the phase plan: the compiled integration (``integrate_batch``, summed over the
  plan's segments) and the Python of the plan (start states, hand-offs, records);
* the rows of ``samples.csv`` (``samples._row``);

with the right-hand-side calls per sample and the samples per second of CPU and of
wall time.  CPU time (``time.process_time``: all threads of this process) is the
figure to read on a shared machine; the wall time and the load average are printed
beside it.  Cases: descent-only (``folded_fall``), the same in moderate turbulence, and
whole missions (``level_flight``).

    python benchmarks/campaign_profile.py [--samples 512] [--threads N]
"""

from __future__ import annotations

import argparse
import os
import time

import numba
import numpy as np

from airdropsim.analysis.montecarlo import samples
from airdropsim.analysis.montecarlo.chunks import sample_scenarios
from airdropsim.integrate import batch
from airdropsim.scenario.load import reference_scenario

CASES = {
    "descent-only": ([], "folded_fall"),
    "turbulent": (['wind.turbulence="moderate"'], "folded_fall"),
    "level_flight": ([], "level_flight"),
}


class _Clock:
    """CPU and wall time of the compiled integration, summed over calls."""

    def __init__(self):
        self.cpu = 0.0
        self.wall = 0.0
        self.inner = batch.integrate_batch

    def __call__(self, *args, **kwargs):
        c, w = time.process_time(), time.perf_counter()
        try:
            return self.inner(*args, **kwargs)
        finally:
            self.cpu += time.process_time() - c
            self.wall += time.perf_counter() - w


def profile(overrides, end_point, n, threads):
    base = reference_scenario(overrides)
    sample_scenarios(base, 7, range(2))  # warm: the first draw imports scipy.special
    c = time.process_time()
    scenarios = sample_scenarios(base, 7, range(n))[1]
    draw_cpu = time.process_time() - c
    samples.simulate_samples(scenarios[:4], end_point=end_point, threads=threads)  # warm
    clock = _Clock()
    real_row = samples._row
    row_cpu = [0.0]

    def timed_row(run, j, ep):
        c0 = time.process_time()
        try:
            return real_row(run, j, ep)
        finally:
            row_cpu[0] += time.process_time() - c0

    from airdropsim.integrate import engines

    engines._batch.integrate_batch = clock
    samples._row = timed_row
    try:
        c, w = time.process_time(), time.perf_counter()
        rows = samples.simulate_samples(scenarios, end_point=end_point, threads=threads)
        total_cpu, total_wall = time.process_time() - c, time.perf_counter() - w
    finally:
        engines._batch.integrate_batch = clock.inner
        samples._row = real_row
    calls = [r["descent_rhs_evaluations"] + r["fall_rhs_evaluations"] for r in rows]
    plan_cpu = total_cpu - row_cpu[0]
    return {
        "draw": 1e3 * draw_cpu / n,
        "integration": 1e3 * clock.cpu / n,
        "plan python": 1e3 * (plan_cpu - clock.cpu) / n,
        "rows": 1e3 * row_cpu[0] / n,
        "calls": float(np.median(calls)),
        "cpu per sample": 1e3 * (total_cpu + draw_cpu) / n,
        "wall rate": n / (total_wall + draw_cpu),
        "ok": sum(r["status"] == "ok" for r in rows),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=512)
    parser.add_argument("--threads", type=int, default=numba.get_num_threads())
    args = parser.parse_args()
    print(
        f"{args.samples} samples per case, {args.threads} integrator threads, load average "
        f"{os.getloadavg()[0]:.2f}; CPU ms per sample"
    )
    head = (
        f"{'case':>13} {'draw+valid':>10} {'integration':>11} {'plan python':>11} "
        f"{'rows':>6} {'total':>6} {'RHS calls':>9} {'samples/CPU-s':>13} {'samples/s wall':>14}"
    )
    print(head)
    for name, (overrides, end_point) in CASES.items():
        r = profile(overrides, end_point, args.samples, args.threads)
        print(
            f"{name:>13} {r['draw']:10.3f} {r['integration']:11.3f} {r['plan python']:11.3f} "
            f"{r['rows']:6.3f} {r['cpu per sample']:6.2f} {r['calls']:9.0f} "
            f"{1e3 / r['cpu per sample']:13.0f} {r['wall rate']:14.0f}"
        )
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
