"""Error budget of the release-time prediction one second ahead: which unknown dominates.

Truth flights as in ``benchmarks/prediction.py`` (``predict/calibration.py``), but of
campaign seed ``--truth-seed`` (default 2000), so that no choice made from this budget
is scored on the flights of seed 1000 that the benchmark and the acceptance test score.
At one second before each true release a predictor (32 samples fixed, seed 7) predicts
from the history; each *variant* hands it the truth in place of some of what it cannot
know:

* ``noise``: the telemetry without noise, and the predictor's sigmas zero (the canopy
  is still estimated from the UAV's attitude and the airflow);
* ``state``: every sample starts from the flight's own full state at the estimate (the
  UAV and the canopy, the swivel, the canopy's modes);
* ``params``: every sample has the flight's own parameters (its drawn scenario);
* ``air``: every sample flies the flight's own air (steady wind and turbulence table)
  and keeps it (no wind update from the history);
* ``air now``: every sample's own air, corrected to the flight's air at the UAV at the
  estimate as a gust of its own process (``predict/gust.py``, ``AirCorrection``): the
  air of now known, its future drawn given it.

These rows run the predictor without its ensemble filter (``assimilate=False``: the
samples start from the estimate); the row ``filter`` is the default predictor, which
estimates the canopy and the air from the history.  The row ``state+params+air now`` is
the predictability limit of the check: everything about the flight known up to the
estimate, only the gusts to come unknown.

The row ``conditioned gusts`` is the predictor without the filter but with the gust
conditioning on the window-mean wind (``predict/gust.py``); the other rows are without it.

Prints, for each variant, the median absolute error of the median release time, the
fraction of flights within 0.3 s, the fraction whose interval contains the truth, and
the median interval width.  With everything known the samples are copies of the truth
flight, so that row checks the harness (errors ~0).

    python benchmarks/prediction_budget.py [--flights 16] [--truth-seed 2000]
                                           [--wind-window 5] [--variants N]
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import replace

import numpy as np

from airdropsim.models.params import pack_params
from airdropsim.physics.environment import sample_environment, wind_velocity
from airdropsim.predict import Predictor, PredictorSettings
from airdropsim.predict.calibration import check_at, truth_flight
from airdropsim.predict.gust import AirCorrection, gust_model, gust_time_constants
from airdropsim.predict.pool import SamplePool
from airdropsim.predict.start import SampleStarts
from airdropsim.scenario.load import reference_scenario

VARIANTS = (
    ("filter",),
    ("state", "params", "air now"),
    ("conditioned gusts",),
    (),
    ("noise",),
    ("state",),
    ("params",),
    ("air",),
    ("params", "air"),
    ("state", "params"),
    ("state", "air"),
    ("state", "params", "air"),
)


class KnowingPredictor(Predictor):
    """A predictor told the truth flight's ``known`` parts (module docstring)."""

    def __init__(self, scenario, settings, flight, known) -> None:
        super().__init__(scenario, settings)
        self.flight, self.known = flight, known
        n = self.pool.size
        if "params" in known:
            s = flight.scenario
            p = np.repeat(pack_params(s)[None, :], n, axis=0)
            self.pool = SamplePool([s] * n, p, self.pool.envs, self.pool.indices)
            self.gusts = gust_model(self.pool.scenarios) if self.gusts is not None else None
        if "air" in known:
            self.pool = replace(self.pool, envs=flight.envs.take(np.zeros(n, dtype=int)))
        self.state_dt = 0.0
        self.tau = gust_time_constants(self.pool.scenarios)

    def wind(self):
        return (None, None, None) if "air" in self.known else super().wind()

    def starts(self, est, members, normals, wind) -> SampleStarts:
        s = super().starts(est, members, normals, wind)
        y = s.y
        if "state" in self.known:
            t, rows = self.flight.states
            j = int(np.argmin(np.abs(t - est.t)))
            self.state_dt = max(self.state_dt, abs(float(t[j]) - est.t))
            y = np.repeat(rows[j][None, :], len(members), axis=0)
        if "air now" in self.known:
            envs = s.envs
            truth = wind_velocity(sample_environment(self.flight.envs, 0), est.t, y[0, 1])
            own = np.array([wind_velocity(sample_environment(envs, k), est.t, y[k, 1])
                            for k in range(len(members))])  # fmt: skip
            corr = AirCorrection(envs, None if self.tau is None else self.tau[members])
            corr.t = est.t
            corr.add(est.t, truth[None, :] - own)
            corr.write(envs, np.arange(len(members)), est.t, np.inf)
        return SampleStarts(y, s.envs, s.wind)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--flights", type=int, default=16)
    ap.add_argument("--truth-seed", type=int, default=2000)
    ap.add_argument("--samples", type=int, default=32)
    ap.add_argument("--lead", type=float, default=1.0)
    ap.add_argument("--wind-window", type=float, default=PredictorSettings.wind_window)
    ap.add_argument("--variants", type=int, default=len(VARIANTS), help="the first N rows")
    args = ap.parse_args()
    base = reference_scenario(["wind.turbulence=moderate"])
    fixed = {"seed": 7, "min_samples": args.samples, "max_samples": args.samples,
             "wind_window": args.wind_window}  # fmt: skip
    exact = {k: (0.0, 0.0, 0.0) for k in
             ("position_sigma", "velocity_sigma", "attitude_sigma", "rate_sigma")}  # fmt: skip
    load0, cpu0, wall0 = os.getloadavg()[0], time.process_time(), time.perf_counter()
    flights = [f for k in range(args.flights) if (f := truth_flight(base, args.truth_seed, k))]
    results = {v: [] for v in VARIANTS[: args.variants]}
    worst_dt = 0.0
    for f in flights:
        for v in results:
            noisefree = "noise" in v
            settings = PredictorSettings(
                **fixed, **(exact if noisefree else {}),
                condition_gusts="conditioned gusts" in v, assimilate="filter" in v,
            )  # fmt: skip
            pred = KnowingPredictor(base, settings, f, () if "filter" in v else v)
            c = check_at(pred, replace(f, telemetry=f.exact) if noisefree else f, args.lead)
            if c is None:
                continue
            worst_dt = max(worst_dt, pred.state_dt)
            p = c.prediction
            results[v].append((c.release_error, c.covered, p.release_t_hi - p.release_t_lo))
    n = len(next(iter(results.values())))
    print(f"{len(flights)} truth flights of seed {args.truth_seed}, {n} scored at "
          f"{args.lead:g} s before the release, {args.samples} samples, wind window "
          f"{args.wind_window:g} s")  # fmt: skip
    print(f"(truth state taken from the row nearest the estimate: at most {worst_dt:.3f} s off)")
    print(f"{'known':22s} {'median |err| s':>14s} {'within 0.3 s':>13s} {'covered':>8s} "
          f"{'width s':>8s}")  # fmt: skip
    for v, res in results.items():
        err = np.abs([r[0] for r in res])
        width = np.array([r[2] for r in res])
        print(f"{'+'.join(v) or 'nothing (baseline)':22s} {np.median(err):14.2f} "
              f"{np.mean(err <= 0.3):12.0%} {np.mean([r[1] for r in res]):8.0%} "
              f"{np.median(width):8.2f}")  # fmt: skip
    print(
        f"load average before {load0:.2f}, after {os.getloadavg()[0]:.2f}; "
        f"{time.process_time() - cpu0:.0f} s CPU, {time.perf_counter() - wall0:.0f} s wall"
    )


if __name__ == "__main__":
    main()
