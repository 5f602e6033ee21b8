"""Wall time of one whole mission (issue 5, "How fast": at most 0.5 s with turbulence).

Runs ``integrate.phases.run_mission`` on the reference vehicle -- ejection, line
stretch, reduced-order inflation, descent, release, wing deployment, pull-up and level
flight -- without and with Dryden turbulence (moderate, seeded), and prints the median
wall time after a warm-up (numba compilation excluded), split into the integration
(``solve_ivp`` of every phase) and the output columns, with the right-hand-side
evaluations and the outcome.  The descent-only ``simulate`` of the same scenario is
printed for comparison.

    python benchmarks/mission.py [--repeat N] [--model multibody|rigid|pointmass]
"""

from __future__ import annotations

import argparse
import statistics
import time

from airdropsim.integrate.phases import run_mission
from airdropsim.integrate.solve import simulate
from airdropsim.models.system import turbulence_table
from airdropsim.scenario.load import reference_scenario

CASES = {
    "calm": [],
    "wind 5 m/s + moderate turbulence": [
        "wind.speed=5",
        "wind.from_heading=0",
        'wind.turbulence="moderate"',
        "wind.turbulence_seed=7",
    ],
}


def _median(fn, repeat):
    out = fn()  # warm-up
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--model", default="multibody")
    args = parser.parse_args()
    print(f"mission on the reference vehicle, model {args.model}, repeat {args.repeat}")
    print(
        f"{'case':>34} {'what':>14} {'median [s]':>11} {'RHS calls':>10} {'outcome':>16} "
        f"{'t_end [s]':>9}"
    )
    for name, overrides in CASES.items():
        s = reference_scenario(overrides)
        med, res = _median(lambda s=s: run_mission(s, args.model), args.repeat)
        print(
            f"{name:>34} {'mission':>14} {med:11.3f} {res.rhs_evaluations:10d} "
            f"{res.outcome:>16} {res.trajectory['t'][-1]:9.2f}"
        )
        med_t, _ = _median(lambda s=s: turbulence_table(s, s.mission.t_end), args.repeat)
        print(f"{name:>34} {'(turb. table)':>14} {med_t:11.4f}")
        med_d, traj = _median(lambda s=s: simulate(s, args.model), args.repeat)
        print(
            f"{name:>34} {'descent only':>14} {med_d:11.3f} "
            f"{traj.summary['rhs_evaluations']:10d} {traj.summary['stop']:>16} "
            f"{traj['t'][-1]:9.2f}"
        )


if __name__ == "__main__":
    main()
