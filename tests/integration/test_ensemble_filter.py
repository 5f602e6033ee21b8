"""The predictor's ensemble filter (``predict/assimilate.py``) on truth flights.

Truth flights of the reference scenario in moderate Dryden turbulence
(``predict/calibration.py``): the air at the UAV is the flight's steady wind plus its
own gust, about 2.4 m/s per axis (sigma at 500 m) and unknown to the predictor, whose
members start with their own prior air.  After two seconds of 10 Hz telemetry the
filter's mean air at the UAV agrees with the truth's within 0.55 m/s per axis on the
flights measured (0.02-0.54 m/s on flights 0-5, on the gusts drawn anew on 2026-12-18;
0.03-0.5 m/s on the earlier draws), its spread is 0.28-0.40 m/s; the bounds below are
1.0 m/s: about twice the worst measured, and well under the prior's 2.4 m/s sigma, so
a filter that does not learn the air (or learns it with the wrong sign) fails.
"""

from __future__ import annotations

import numpy as np
import pytest

from airdropsim.physics.environment import sample_environment, wind_velocity
from airdropsim.predict import Predictor, PredictorSettings
from airdropsim.predict.calibration import truth_flight
from airdropsim.scenario.load import reference_scenario

pytestmark = pytest.mark.slow

BASE = ["wind.turbulence=moderate"]


def _stream(pred: Predictor, flight, until: float) -> None:
    tel = flight.telemetry
    for i in range(int(np.searchsorted(tel.t, until, side="right"))):
        pred.observe(tel[i])


@pytest.mark.parametrize("index", [0, 1, 2])
def test_the_filter_learns_the_air_at_the_uav_from_two_seconds_of_telemetry(index):
    base = reference_scenario(BASE)
    flight = truth_flight(base, 1000, index)
    pred = Predictor(base, PredictorSettings(seed=3, min_samples=32, max_samples=32))
    _stream(pred, flight, 2.0)
    f = pred.filter
    air = f.air()
    height = float(np.median(f.y[:, 1]))
    truth = wind_velocity(sample_environment(flight.envs, 0), f.t, height)
    err = np.abs(air.mean(axis=0) - truth)
    assert np.all(err < 1.0), (err, truth)
    assert np.all(air.std(axis=0) < 1.0) and np.all(air.std(axis=0) > 0.05)  # not collapsed


def test_the_same_stream_and_seed_give_the_same_members_and_another_seed_others():
    base = reference_scenario(BASE)
    flight = truth_flight(base, 1000, 0)
    runs = []
    for seed in (4, 4, 5):
        pred = Predictor(base, PredictorSettings(seed=seed, min_samples=8, max_samples=8))
        _stream(pred, flight, 0.8)
        runs.append(pred.filter.y.copy())
    assert np.array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0], runs[2])


@pytest.mark.parametrize("model", ["rigid", "pointmass"])
def test_the_other_descent_models_filter_and_predict(model):
    """The filter reads every model's observables through its ``uav_state``: the point
    mass observes its velocity only, the rigid system also its attitude and rates."""
    base = reference_scenario(BASE)
    flight = truth_flight(base, 1000, 0)
    pred = Predictor(base, PredictorSettings(model=model, seed=2, min_samples=8, max_samples=8))
    tel = flight.telemetry
    for i in range(12):
        pred.observe(tel[i])
    p = pred.update(tel[12])
    assert p.wind_source == "ensemble" and p.samples == 8
    assert np.all(np.isfinite(pred.filter.y))


def test_an_ensemble_that_cannot_explain_the_stream_restarts_instead_of_diverging():
    """The rigid system does not follow the multibody truth's opening transient: the
    first innovations are tens of sigmas (measured 37-93 on the earlier gust draws), and
    an update with them threw the members to speeds of 10^4 m/s within a second.  The
    gate restarts the ensemble from the estimate; the members stay at the speeds of a
    descent."""
    base = reference_scenario(BASE)
    flight = truth_flight(base, 1000, 0)
    pred = Predictor(base, PredictorSettings(model="rigid", seed=2, min_samples=8, max_samples=8))
    _stream(pred, flight, 1.5)
    f = pred.filter
    assert f.restarts >= 1
    speeds = [np.linalg.norm(f.spec.uav_state(f.y[j], f.params[j]).v) for j in range(f.size)]
    assert max(speeds) < 100.0


def test_a_member_that_fails_starts_again_from_the_estimate():
    """A member with a non-finite state (as a numerical failure leaves it) fails in the
    next propagation.  It starts again from that estimate, as at the first one: a finite
    state at the estimate's speed (within the start's 0.1 m/s sigma and the canopy's
    swing: 5 m/s), its air correction dropped; the other members fly on untouched by it.
    Without the redraw the member kept the previous estimate's state."""
    base = reference_scenario(BASE)
    flight = truth_flight(base, 1000, 0)
    pred = Predictor(base, PredictorSettings(seed=2, min_samples=8, max_samples=8))
    tel = flight.telemetry
    for i in range(10):
        pred.observe(tel[i])
    f = pred.filter
    broken = np.array([1, 5])
    f.y[broken] = np.nan
    f.correction.a[broken] = 7.0
    kept = np.setdiff1d(np.arange(f.size), broken)
    y_kept = f.y[kept].copy()
    f._propagate(tel[10])  # the propagation half of an estimate's step
    assert f.redrawn == 2 and np.all(np.isfinite(f.y)) and f.t == tel[10].t
    assert np.all(f.correction.a[broken] == 0.0)
    assert not np.array_equal(f.y[kept], y_kept)  # the others flew to the estimate
    v_meas = tel[10].velocity
    for j in broken:
        v = f.spec.uav_state(f.y[j], f.params[j]).v
        assert np.linalg.norm(v - v_meas) < 5.0, (j, v, v_meas)
    f._analyse(tel[10])
    p = pred.update(tel[11])
    assert p.failed == 0 and p.samples == 8
