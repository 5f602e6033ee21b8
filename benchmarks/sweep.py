"""Wall time of the paper's 20-case multibody sweep (30-50 m/s x D 0.6-1.2 m).

    python benchmarks/sweep.py [--workers N]

Prints the wall time of the sweep (simulation + analysis of every case, on the local
cores) after a warm-up run that compiles or loads the kernels.
"""

from __future__ import annotations

import argparse
import os
import time

from airdropsim.analysis.paper_study import DIAMETERS, SPEEDS
from airdropsim.analysis.sweep import run_sweep
from airdropsim.scenario.load import reference_scenario


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=os.cpu_count())
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    base = reference_scenario([])
    axes = {"horizontal_speed": SPEEDS, "diameter": DIAMETERS}
    run_sweep(base, {"diameter": [1.0]}, "multibody", workers=1)  # warm-up
    for model in ("multibody", "rigid", "pointmass"):
        times = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            run_sweep(base, axes, model, workers=args.workers)
            times.append(time.perf_counter() - t0)
        print(
            f"{model:>10}: 20-case sweep, {args.workers} workers: best {min(times):.2f} s, "
            f"median {sorted(times)[len(times) // 2]:.2f} s"
        )


if __name__ == "__main__":
    main()
