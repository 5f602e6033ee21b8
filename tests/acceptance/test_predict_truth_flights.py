"""The predictor against truth flights (issue 16, "How it is checked", the CI subset).

Truth flights 0.. of the reference scenario's dispersion in moderate Dryden turbulence
(campaign seed 1000), each turned into 10 Hz telemetry with the documented noise, are
replayed up to one second before their true release; the predictor (multibody, 32
samples fixed, seed 1, its ensemble filter on: ``predict/assimilate.py``) predicts there
from the history.  The full 10 Hz replay of 50 flights is ``benchmarks/prediction.py``;
its figures are in docs/prediction.md.

Measured (seeds as here, 16 flights scored; on the gusts drawn anew on 2026-12-18,
docs/performance.md): the median within 0.3 s of the true release in 8 of 16 (3 of 16
before the filter), the interval (the 2nd to the 31st of the 32 times, content 88 %)
containing the true release in 15 of 16, the true end point inside the (predictive)
2-sigma ellipse in 15 of 16 (on the earlier draws: 8, 16 and 15 of 16).  With a fixed
count and fixed seeds the figures are deterministic; each bound leaves two flights of
margin for what can legitimately move a borderline flight, floating point on another
platform or a change of the integrator's steps (one end point lies at 2.16 sigma,
several true releases within 0.05 s of the 0.3 s band: errors of -0.32, -0.27 and
-0.26 s).  The
release-time bound, 6 of 16, is under the issue's 90 % (not met: docs/prediction_limit.md
shows that the gusts to come keep a predictor that knows the flight's state, parameters
and air of now within 0.3 s in 58 % of 50 flights), but well above what the predictor
scores without the filter.
"""

from __future__ import annotations

import numpy as np
import pytest

from airdropsim.predict import Predictor, PredictorSettings
from airdropsim.predict.calibration import check_at, truth_flight
from airdropsim.scenario.load import reference_scenario

pytestmark = pytest.mark.slow

N_FLIGHTS = 16  # indices tried; invalid draws and flights without a release are skipped
LEAD = 1.0


@pytest.fixture(scope="module")
def checks():
    base = reference_scenario(["wind.turbulence=moderate"])
    settings = PredictorSettings(seed=1, min_samples=32, max_samples=32)
    out = []
    for k in range(N_FLIGHTS):
        f = truth_flight(base, 1000, k)
        if f is None:
            continue
        c = check_at(Predictor(base, settings), f, LEAD)
        if c is not None:
            out.append(c)
    assert len(out) >= 10
    for c in out:
        p = c.prediction
        print(f"flight {c.flight}: error {c.release_error:+.2f} s, interval "
              f"[{p.release_t_lo - p.t:.2f}, {p.release_t_hi - p.t:.2f}] s from now, covered "
              f"{c.covered}, end point at {c.end_distance:.2f} sigma")  # fmt: skip
    return out


def test_end_point_lies_in_its_two_sigma_ellipse(checks):
    inside = np.mean([c.end_distance <= 2.0 for c in checks])
    assert inside >= 0.8  # measured 15 / 16; two flights of margin (module docstring)


def test_release_interval_covers_the_truth_without_being_vague(checks):
    covered = np.mean([c.covered for c in checks])
    assert covered >= 0.8  # measured 15 / 16; the lower target (module docstring)
    # the interval of 32 samples is the 2nd to the 31st: it claims 29 / 33 = 88 % (Wilks)
    assert all(c.prediction.release_t_content == pytest.approx(29 / 33) for c in checks)


def test_release_time_median_is_near_the_truth_in_most_flights(checks):
    within = np.mean([c.within for c in checks])
    assert within >= 6 / 16  # measured 8 / 16; without the filter 3 / 16 (module docstring)
