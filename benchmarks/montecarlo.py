"""Throughput of the Monte Carlo engine: full multibody samples per second (issue: "How fast").

Each sample is the whole pipeline of ``analysis/montecarlo.py`` for the reference
scenario and its reference dispersion: draws, scenario validation, the 10-DOF multibody
descent under the canopy with six canopy modes (to the release point), the release
detection, the mechanism delay, the folded fall to the ground, and the chunk files,
``samples.csv``, ``montecarlo.nc`` and ``summary.json`` (the figure is not drawn).  All
at the scenario tolerances (RK45, rtol = atol = 1e-6).

Prints, after a warm-up (numba compilation or cache load excluded):

* samples per second of ``run_campaign`` with the compiled batch engine over
  ``--samples`` (10,000) samples, with ``--workers`` local processes (default: one per
  core; ``--threads``: this process, the integrator's threads on all cores);
* samples per second of the scipy ``solve_ivp`` engine (``--engine scipy``, one process,
  one core) on a subset of ``--scipy-samples``;
* their ratio, and the ratio per core.

    python benchmarks/montecarlo.py [--samples 10000] [--scipy-samples 40] [--workers 2]
        [--threads]

The machine's load average is printed first: other processes on the same cores lower
the figures.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time

import numpy as np

from airdropsim.analysis import montecarlo as mc
from airdropsim.scenario.load import reference_scenario


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=10_000)
    parser.add_argument("--scipy-samples", type=int, default=40)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument(
        "--threads",
        action="store_true",
        help="one process, the batch integrator's threads on all cores (default: processes)",
    )
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--chunk-size", type=int, default=mc.DEFAULT_CHUNK_SIZE)
    args = parser.parse_args()
    cores = os.cpu_count() or 1
    print(f"cores: {cores}; load average before the run: {os.getloadavg()[0]:.2f}")
    scenario = reference_scenario()
    campaign = mc.Campaign(scenario, args.seed, chunk_size=args.chunk_size)

    with tempfile.TemporaryDirectory() as tmp:
        mc.run_campaign(campaign, 8, os.path.join(tmp, "warm"), workers=1)  # load kernels
        t0 = time.perf_counter()
        run = mc.run_campaign(
            campaign,
            args.samples,
            os.path.join(tmp, "batch"),
            workers=None if args.threads else args.workers,
        )
        wall = time.perf_counter() - t0
    sm = run.result.summary
    cols = run.result.columns
    ok = cols["status"] == "ok"
    rate = args.samples / wall
    print(
        f"batch  : {args.samples} multibody samples in {wall:.1f} s = {rate:.0f} samples/s "
        f"({'1 process, all cores' if args.threads else f'{args.workers} processes'}); "
        f"{int(ok.sum())} impacts, failures "
        f"{json.dumps({k: v for k, v in sm['failures'].items() if v})}"
    )
    print(
        "         RHS evaluations per sample (median): descent "
        f"{np.median(cols['descent_rhs_evaluations'][ok]):.0f}, delay + fall "
        f"{np.median(cols['fall_rhs_evaluations'][ok]):.0f}; P(success) "
        f"{100 * sm['success_probability']:.1f} %, CEP50 {sm['cep50']:.2f} m, R95 "
        f"{sm['r95']:.2f} m"
    )

    n = min(args.scipy_samples, args.samples)
    task = mc.ChunkTask(
        json.dumps(scenario.to_dict()), args.seed, "multibody", "scipy", "folded_fall", 0, 0, n
    )
    t0 = time.perf_counter()
    ref = mc.run_chunk(task)
    wall_s = time.perf_counter() - t0
    rate_s = n / wall_s
    print(f"scipy  : {n} multibody samples in {wall_s:.1f} s = {rate_s:.1f} samples/s (1 core)")
    same = ref["status"] == cols["status"][:n]
    both = same & (ref["status"] == "ok")
    miss = np.hypot(ref["impact_x"] - cols["impact_x"][:n], ref["impact_z"] - cols["impact_z"][:n])
    scale = np.hypot(cols["impact_x"][:n], cols["impact_z"][:n])
    print(
        f"         same status on {int(same.sum())}/{n}; largest impact difference "
        f"{np.max(miss[both] / scale[both]):.1e} relative"
    )
    print(f"ratio  : batch / scipy = {rate / rate_s:.0f}x ({rate / rate_s / cores:.0f}x per core)")
    print(f"target : >= 300 samples/s on 2 cores -> {'met' if rate >= 300 else 'NOT met'}")


if __name__ == "__main__":
    main()
