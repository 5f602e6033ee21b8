"""What the integrator's tolerances buy: calls against accuracy (docs/performance.md).

For each ``rtol/atol`` pair given, the compiled engine flies the 200 dispersed samples
of ``tests/acceptance/test_engine_accuracy.py`` (160 calm, 40 in moderate turbulence,
seed 11) and is compared with ``solve_ivp`` DOP853 at rtol = atol = 1e-10 (computed
once per run).  Prints per pair and case: the samples compared, the median
right-hand-side calls of a descent-only sample, the worst impact-point and release-time
differences, the CPU ms per sample; then, over four 15-s descents per case, the worst
modal-coordinate difference as a fraction of the coordinate's excursion (the accuracy
test's 1 % limit).

    python benchmarks/tolerance_study.py 1e-6/1e-6 1e-5/1e-5 1e-4/1e-6
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from airdropsim.analysis.montecarlo.chunks import sample_scenario
from airdropsim.analysis.montecarlo.samples import simulate_samples
from airdropsim.integrate.simulate import simulate
from airdropsim.scenario.load import reference_scenario

REFERENCE = ['integrator.method="DOP853"', "integrator.rtol=1e-10", "integrator.atol=1e-10"]
SEED = 11
CASES = (("calm", 160, []), ("turbulent", 40, ['wind.turbulence="moderate"']))


def _samples(n, settings):
    scenario = reference_scenario(settings)
    return [sample_scenario(scenario, SEED, i)[1] for i in range(n)]


def _modal_error(settings, extra) -> float:
    worst = 0.0
    fast = reference_scenario([*extra, "integrator.t_end=15", *settings])
    ref = reference_scenario([*extra, "integrator.t_end=15", *REFERENCE])
    for i in range(4):
        a = simulate(sample_scenario(fast, SEED, i)[1], "multibody", engine="batch")
        b = simulate(sample_scenario(ref, SEED, i)[1], "multibody", engine="scipy")
        for k in range(1, 7):
            qa, qb = a[f"q{k}"], b[f"q{k}"]
            excursion = max(np.ptp(qb), np.max(np.abs(qb)))
            worst = max(worst, float(np.max(np.abs(qa - qb)) / excursion))
    return worst


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("pairs", nargs="+", help="rtol/atol, e.g. 1e-4/1e-6")
    args = ap.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f}")
    refs = {name: simulate_samples(_samples(n, [*x, *REFERENCE]), engine="scipy")
            for name, n, x in CASES}  # fmt: skip
    for pair in args.pairs:
        rtol, atol = pair.split("/")
        settings = [f"integrator.rtol={rtol}", f"integrator.atol={atol}"]
        for name, n, extra in CASES:
            fast = _samples(n, [*extra, *settings])
            t0 = time.process_time()
            rows = simulate_samples(fast, engine="batch", threads=1)
            cpu = (time.process_time() - t0) / n * 1e3
            miss, dt, calls = [], [], []
            for a, b in zip(rows, refs[name], strict=True):
                if a["status"] != "ok" or b["status"] != "ok":
                    continue
                miss.append(np.hypot(a["impact_x"] - b["impact_x"], a["impact_z"] - b["impact_z"]))
                dt.append(abs(a["release_t"] - b["release_t"]))
                calls.append(sum(v for k, v in a.items() if k.endswith("evaluations")))
            modal = _modal_error(settings, extra)
            print(
                f"{pair:>12} {name:>9}: {len(miss)} compared, calls median {np.median(calls):.0f}, "
                f"impact {max(miss):.2e} m, release {max(dt):.2e} s, modal {modal:.2e} "
                f"of excursion, {cpu:.2f} CPU ms/sample"
            )
    print(f"load average after {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
