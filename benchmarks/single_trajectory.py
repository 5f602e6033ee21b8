"""Wall time of one 60-s reference descent per model (issue: "How fast").

Prints, for each model, the median wall time over repeated runs after a warm-up
(numba compilation excluded), the right-hand-side evaluations and the time of ground contact.

    python benchmarks/single_trajectory.py [--repeat N]
"""

from __future__ import annotations

import argparse
import statistics
import time

from airdropsim.integrate.solve import integrate
from airdropsim.models.system import MODEL_NAMES
from airdropsim.scenario.load import reference_scenario


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=15)
    args = parser.parse_args()
    scenario = reference_scenario(["integrator.t_end=60"])
    print(f"reference descent: t_end = 60 s (ground contact stops earlier), repeat {args.repeat}")
    print(f"{'model':>10} {'median [ms]':>12} {'min [ms]':>9} {'RHS calls':>10} {'t_stop [s]':>10}")
    for name in MODEL_NAMES:
        integrate(scenario, name)  # warm-up: compile / load kernels
        times = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            raw = integrate(scenario, name)
            times.append(time.perf_counter() - t0)
        print(
            f"{name:>10} {1e3 * statistics.median(times):12.2f} {1e3 * min(times):9.2f} "
            f"{raw.nfev:10d} {raw.t[-1]:10.2f}"
        )


if __name__ == "__main__":
    main()
