"""What the predictor's canopy check costs an update: with it and without it, one run.

Replays the last ``--seconds`` before the release of ``--flights`` turbulent truth
flights (``predict/calibration.py``, campaign seed 1000) through two predictors each,
the canopy check on (``canopy_sigmas = 3``) and off (``inf``), with a fixed sample
count on one thread so that both fly the same samples, and prints the median update
latency of each and the median wall time of one ``Predictor.canopy_check`` call, with
the load average before and after.

    python benchmarks/canopy_check_cost.py [--flights 4] [--samples 16] [--seconds 2]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from airdropsim.predict import Predictor, PredictorSettings
from airdropsim.predict.calibration import truth_flight
from airdropsim.scenario.load import reference_scenario


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--flights", type=int, default=4)
    ap.add_argument("--samples", type=int, default=16)
    ap.add_argument("--seconds", type=float, default=2.0)
    args = ap.parse_args()
    base = reference_scenario(["wind.turbulence=moderate"])
    print(f"load average before {os.getloadavg()[0]:.2f}")
    latency: dict[float, list[float]] = {3.0: [], float("inf"): []}
    check: dict[float, list[float]] = {3.0: [], float("inf"): []}
    for k in range(args.flights):
        f = truth_flight(base, 1000, k, "multibody")
        if f is None:
            continue
        tel = f.telemetry
        stop = int(np.searchsorted(tel.t, f.release_t, side="right"))
        for sigmas in latency:
            settings = PredictorSettings(seed=1, min_samples=args.samples,
                                         max_samples=args.samples, threads=1,
                                         canopy_sigmas=sigmas)  # fmt: skip
            pred = Predictor(base, settings)
            for i in range(stop):
                est = tel[i]
                if est.t < f.release_t - args.seconds:
                    pred.observe(est)
                    continue
                latency[sigmas].append(pred.update(est).latency)
                wind = pred.wind()
                t0 = time.perf_counter()
                pred.canopy_check(est, wind)
                check[sigmas].append(time.perf_counter() - t0)
    for sigmas in latency:
        print(f"canopy_sigmas = {sigmas:g}: update latency median "
              f"{1e3 * np.median(latency[sigmas]):.1f} ms over {len(latency[sigmas])} updates; "
              f"one canopy_check call median {1e6 * np.median(check[sigmas]):.0f} us")  # fmt: skip
    print(f"load average after {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
