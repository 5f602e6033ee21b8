"""Throughput of the Monte Carlo engine: full multibody samples per second (issue: "How fast").

Two campaigns of the reference scenario and its reference dispersion, each sample the
whole pipeline of ``analysis/montecarlo.py`` with draws, scenario validation and the
chunk files, ``samples.csv``, ``montecarlo.nc`` and ``summary.json`` (the figure is not
drawn), at the scenario tolerances (RK45, rtol = atol = 1e-6):

* ``descent-only`` (end point ``folded_fall``): the 10-DOF multibody descent under the
  canopy with six canopy modes to the release point, the release detection, the
  mechanism delay and the folded fall to the ground;
* ``turbulent``: the descent-only campaign with ``wind.turbulence = "moderate"`` (each
  sample its own seeded Dryden table, ``models/air.py``);
* ``mission`` (end point ``level_flight``): ejection, line stretch, inflation, descent,
  release, mechanism delay, wing deployment and pull-up to verified level flight
  (``analysis/mission_samples.py``).

The speed issue asks 1,000 descent-only samples per second on 2 cores, 500 turbulent ones,
and the mission rate at 0.6 times the descent-only rate.

Prints for each, after a warm-up (numba compilation or cache load excluded):

* samples per second of ``run_campaign`` with the compiled batch engine over
  ``--samples`` (10,000) samples, with ``--workers`` local processes (default: one per
  core; ``--threads``: this process, the integrator's threads on all cores);
* samples per second of the scipy ``solve_ivp`` engine (``--engine scipy``, one process,
  one core) on a subset of ``--scipy-samples``, and the largest end-point difference;
* their ratio, and the ratio per core;

then the mission rate over the descent-only rate.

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

#: (``--set`` overrides of the reference scenario, end point, label) of each campaign.
CASES = (
    ([], "folded_fall", "descent-only"),
    (['wind.turbulence="moderate"'], "folded_fall", "turbulent"),
    ([], "level_flight", "mission"),
)


def _batch(campaign, n, tmp, args, label):
    t0 = time.perf_counter()
    run = mc.run_campaign(
        campaign,
        n,
        os.path.join(tmp, label),
        workers=None if args.threads else args.workers,
    )
    wall = time.perf_counter() - t0
    sm = run.result.summary
    cols = run.result.columns
    ok = cols["status"] == "ok"
    rate = n / wall
    print(
        f"batch  {label:>12}: {n} multibody samples in {wall:.1f} s = {rate:.0f} samples/s "
        f"({'1 process, all cores' if args.threads else f'{args.workers} processes'}); "
        f"{int(ok.sum())} ok, failures "
        f"{json.dumps({k: v for k, v in sm['failures'].items() if v})}"
    )
    print(
        f"       {'':>12}  RHS evaluations per sample (median): to the release "
        f"{np.median(cols['descent_rhs_evaluations'][ok]):.0f}, after it "
        f"{np.median(cols['fall_rhs_evaluations'][ok]):.0f}; P(success) "
        f"{100 * sm['success_probability']:.1f} %, CEP50 {sm['cep50']:.2f} m, R95 "
        f"{sm['r95']:.2f} m"
    )
    return rate, cols


def _scipy(scenario, args, end_point, cols, label):
    n = min(args.scipy_samples, len(cols["index"]))
    task = mc.ChunkTask(
        json.dumps(scenario.to_dict()), args.seed, "multibody", "scipy", end_point, 0, 0, n
    )
    t0 = time.perf_counter()
    ref = mc.run_chunk(task)
    wall_s = time.perf_counter() - t0
    rate_s = n / wall_s
    print(f"scipy  {label:>12}: {n} samples in {wall_s:.1f} s = {rate_s:.1f} samples/s (1 core)")
    same = ref["status"] == cols["status"][:n]
    both = same & (ref["status"] == "ok")
    miss = np.hypot(ref["end_x"] - cols["end_x"][:n], ref["end_z"] - cols["end_z"][:n])
    print(
        f"       {'':>12}  same status on {int(same.sum())}/{n}; largest end-point "
        f"difference {np.max(miss[both]) if both.any() else float('nan'):.2e} m"
    )
    return rate_s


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
    rates = {}
    with tempfile.TemporaryDirectory() as tmp:
        for overrides, end_point, label in CASES:
            scenario = reference_scenario(overrides)
            campaign = mc.Campaign(
                scenario, args.seed, end_point=end_point, chunk_size=args.chunk_size
            )
            mc.run_campaign(campaign, 8, os.path.join(tmp, "warm"), workers=1)  # load kernels
            rate, cols = _batch(campaign, args.samples, tmp, args, label)
            rate_s = _scipy(scenario, args, end_point, cols, label)
            print(
                f"ratio  {label:>12}: batch / scipy = {rate / rate_s:.0f}x "
                f"({rate / rate_s / cores:.0f}x per core)"
            )
            rates[label] = rate
    d, u, m = rates["descent-only"], rates["turbulent"], rates["mission"]
    # the speed issue's targets ("Monte Carlo at 1,000 full-model samples per second")
    print(
        f"target : descent-only >= 1000 samples/s on 2 cores -> {'met' if d >= 1000 else 'NOT met'}"
    )
    print(f"target : turbulent >= 500 samples/s on 2 cores -> {'met' if u >= 500 else 'NOT met'}")
    print(
        f"target : level-flight missions at >= 0.6 x the descent-only rate: {m:.0f} / {d:.0f} "
        f"= {m / d:.2f} -> {'met' if m >= 0.6 * d else 'NOT met'}"
    )
    print("(whole process, start-up included: time airdropsim montecarlo --samples 4000)")


if __name__ == "__main__":
    main()
