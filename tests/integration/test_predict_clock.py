"""A stream on a flight controller's clock: the predictor's time origin.

The predictor works on the scenario's clock (t = 0 at the deployment); a flight
controller stamps its estimates with its time since boot.  The same simulated stream
shifted by 1000 s, given ``time_origin = 1000``, gives the predictions of the unshifted
one with their times shifted back: the same sample counts and outcomes (with a fixed
count), times within 1e-9 s (``(t + 1000) - 1000`` differs from ``t`` in the last bits,
which the integration carries to about 1e-12 s).  Without the origin the shifted
stream's samples start beyond the run's time limit (``integrator.t_end``): a release
0.8 s ahead is not seen (every sample undecided), only criteria that hold already.
"""

from __future__ import annotations

from dataclasses import replace

import pytest

from airdropsim.integrate.simulate import simulate
from airdropsim.predict import Predictor, PredictorSettings
from airdropsim.scenario.load import reference_scenario
from airdropsim.telemetry.flight_log import simulated_telemetry

SHIFT = 1000.0  # s since boot at the deployment
SETTINGS = dict(seed=5, model="pointmass", min_samples=8, max_samples=8, horizon=5.0, threads=1)
TIMES = ("t", "release_t", "release_t_lo", "release_t_hi", "horizon")


@pytest.fixture(scope="module")
def stream():
    s = reference_scenario(["deployment.altitude=200", "wind.speed=1"])
    est = simulated_telemetry(simulate(s, "multibody").columns, 10.0, seed=3).estimates
    return s, [est[i] for i in range(20, 32)]  # under the open canopy, 2.0-3.1 s


def predict(s, estimates, **extra):
    pred = Predictor(s, PredictorSettings(**SETTINGS, **extra))
    return [pred.update(e) for e in estimates]


def test_a_shifted_stream_with_its_origin_predicts_as_the_simulation_clock(stream):
    s, est = stream
    plain = predict(s, est)
    shifted = predict(s, [replace(e, t=e.t + SHIFT) for e in est], time_origin=SHIFT)
    assert any(p.released for p in plain)
    for a, b in zip(plain, shifted, strict=True):
        assert (a.samples, a.released, a.undecided, a.failed) == (
            b.samples, b.released, b.undecided, b.failed,
        )  # fmt: skip
        assert a.recommendation == b.recommendation
        for key in TIMES:
            assert getattr(b, key) - SHIFT == pytest.approx(getattr(a, key), abs=1e-9), key
        assert b.end_x == pytest.approx(a.end_x, abs=1e-6)


def test_without_the_origin_a_late_clock_sees_no_release_ahead(stream):
    s, est = stream
    plain = predict(s, est[:1])[0]
    late = predict(s, [replace(e, t=e.t + SHIFT) for e in est[:1]])[0]
    assert plain.released == 8 and plain.release_t > plain.t  # 0.8 s ahead
    assert late.released == 0 and late.undecided == 8
