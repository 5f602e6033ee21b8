"""Release prediction under a staged canopy: the samples fly the stage the stream is in.

The reference vehicle under a reefed canopy (C_D S = 0.3 m^2, descending at about
18 m/s, too fast for the release criteria) disreefed 3 s after line stretch to the
reference canopy's 0.6676 m^2.  The truth (the same scenario without dispersion, the
campaign's row) releases at about 4.86 s, 1.9 s after the disreef.  Its simulated
telemetry (10 Hz, the documented noise, seed 3) is replayed into the predictor.

Both predictors: the ensemble filter's members fly through the disreef with the stream
(each rebuilt under the full canopy at its trigger), and without the filter each update
starts its samples under the stage found.  What would catch a wrong stage: samples
that stay under the reefed canopy (a disreef missed from a checkpoint before it, or the
reefed canopy kept after it) never release (its descent rate stays above the criteria's
limit), and samples under the full canopy from the start release about 1.2 s early (the
unstaged reference releases at 3.64 s).  Tolerance 0.3 s: the issue's release-time target
(the samples differ from the truth only by the telemetry noise and the canopy's
taut-riser start).  The 90 % interval is not asserted: one flight misses it one time
in ten by design (its calibration is a property of many flights, docs/prediction.md);
here, without dispersion, the filter's interval 1 s before is 0.02 s wide and ends
1e-4 s short of the truth.
"""

from __future__ import annotations

import numpy as np
import pytest

from airdropsim.analysis.montecarlo.samples import simulate_samples
from airdropsim.integrate.simulate import simulate
from airdropsim.models import layout as L
from airdropsim.models.stages import stage_params
from airdropsim.predict import Predictor, PredictorSettings
from airdropsim.scenario.load import example_toml, validate
from airdropsim.scenario.schema import Scenario
from airdropsim.telemetry.csv_io import write_estimates_csv
from airdropsim.telemetry.estimate import TelemetryFrame
from airdropsim.telemetry.flight_log import simulated_telemetry
from tests.integration.test_cli import run

DISREEF = 3.0  # s after line stretch
TOLERANCE = 0.3  # s


def staged_scenario():
    d = Scenario().to_dict()
    d["parachute"]["stages"] = [
        {"name": "reefed", "drag_area": 0.3},
        {"name": "full", "trigger": "disreef", "trigger_value": DISREEF, "drag_area": 0.6676},
    ]
    return validate(d)


@pytest.fixture(scope="module")
def flight():
    s = staged_scenario()
    truth = simulate_samples([s], end_point="folded_fall", threads=1)[0]["release_t"]
    est = simulated_telemetry(simulate(s, "multibody").columns, 10.0, seed=3).estimates
    return s, float(truth), est


def replay(s, est, checkpoints, assimilate=True):
    settings = PredictorSettings(
        seed=1, min_samples=16, max_samples=16, threads=1, assimilate=assimilate,
        ensemble_size=16,
    )  # fmt: skip
    pred = Predictor(s, settings)
    return pred, at_checkpoints(pred, est, checkpoints)


def at_checkpoints(pred, est, checkpoints) -> dict:
    """The predictions of ``pred`` at the estimates of ``est`` at the ``checkpoints``
    (s, keyed rounded to 0.1 s); the estimates between are observed only."""
    out = {}
    for i in range(len(est)):
        e = est[i]
        if any(abs(e.t - c) < 1e-6 for c in checkpoints):
            out[round(e.t, 1)] = pred.update(e)
        else:
            pred.observe(e)
        if e.t >= max(checkpoints):
            return out
    raise AssertionError("the stream ended before the last checkpoint")


def test_the_truth_releases_after_the_disreef(flight):
    _, truth, _ = flight
    assert DISREEF + 1.0 < truth < DISREEF + 3.0


@pytest.mark.parametrize("assimilate", [True, False], ids=["filter", "no-filter"])
def test_predictions_before_and_after_the_disreef_find_the_release(flight, assimilate):
    s, truth, est = flight
    before, after = 1.0, round(truth - 1.0, 1)  # under the reefed canopy; 1 s before
    pred, out = replay(s, est, (before, after), assimilate)
    if assimilate:  # the members flew through the disreef and fly the full canopy
        assert pred.filter.stage == 1
        assert np.array_equal(pred.filter.params, pred.params(pred.filter.members, after)[0])
    for t, p in out.items():
        assert p.samples == 16 and p.failed == 0 and p.released == 16, t
        assert abs(p.release_t - truth) < TOLERANCE, (t, p.release_t, truth)
    # after the disreef the samples fly the full canopy's drag area, each its own draw
    assert pred.stages.index == 1
    params, fill_left = pred.params(np.arange(4), after)
    full = stage_params(s, 1)
    area = params[:, L.P_CH_AREA] * params[:, L.P_CH_CD0]
    assert area == pytest.approx(full[L.P_CH_AREA] * full[L.P_CH_CD0], rel=1e-12)
    assert np.all(fill_left == 0.0)  # filled 0.36 s after the disreef


def test_a_checkpoint_inside_the_filling_flies_the_rest_of_it(flight):
    s, truth, est = flight
    pred, out = replay(s, est, (DISREEF + 0.1,))
    _, fill_left = pred.params(np.arange(4), DISREEF + 0.1)
    opening = pred.stages.current
    assert opening.index == 1 and opening.t == pytest.approx(DISREEF, abs=1e-9)
    assert np.all((fill_left > 0) & (fill_left < opening.fill_time))
    p = out[DISREEF + 0.1]
    assert p.failed == 0 and abs(p.release_t - truth) < TOLERANCE


def test_predict_replays_a_staged_scenario_from_the_command_line(flight, tmp_path):
    s, truth, est = flight
    toml = tmp_path / "staged.toml"
    toml.write_text(example_toml(s))
    short = est.select(np.arange(int(round((truth - 1.0) * 10)), int(round(truth * 10))))
    csv_path = write_estimates_csv(tmp_path / "flight.csv", short, TelemetryFrame.from_scenario(s),
                                   "staged test flight")  # fmt: skip
    proc = run("predict", "--replay", str(csv_path), "--scenario", str(toml), "--samples", "8",
               "--threads", "1", "--out", str(tmp_path / "p"))  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    assert (tmp_path / "p" / "predictions.csv").is_file()


def test_a_stage_beyond_the_horizon_leaves_the_samples_undecided():
    """The main opens at 250 m, about 14 s after line stretch under the reefed canopy:
    from an estimate at 1.2 s its trigger lies beyond the 10-s horizon, so every sample
    is undecided (its release is later than the horizon), not released at 14.7 s past
    it as when only the release watch was capped."""
    d = Scenario().to_dict()
    d["parachute"]["stages"] = [
        {"name": "reefed", "drag_area": 0.3},
        {"name": "main", "trigger": "height", "trigger_value": 250.0, "drag_area": 0.6676},
    ]
    s = validate(d)
    est = simulated_telemetry(simulate(s, "multibody").columns, 10.0, seed=3).estimates
    pred, out = replay(s, est, (1.2,), assimilate=False)
    p = out[1.2]
    assert p.horizon == pytest.approx(11.2, abs=1e-9)
    assert p.undecided == p.samples == 16 and p.released == 0 and p.failed == 0
    assert p.release_t == np.inf and p.recommendation == "wait"


def test_each_sample_flies_its_own_dispersed_stage(flight):
    """With ``parachute.stages[1].drag_area`` dispersed, the samples under the full
    canopy each fly their own drawn area (the pool's sample scenarios), not the nominal
    one the stream's stage was found with."""
    s, _, est = flight
    d = s.to_dict()
    d["dispersion"] = {"parachute.stages[1].drag_area": "normal(sd=0.05)"}
    pred, out = replay(validate(d), est, (DISREEF + 1.0,), assimilate=False)
    members = np.arange(8)
    params, _ = pred.params(members, DISREEF + 1.0)
    area = params[:, L.P_CH_AREA] * params[:, L.P_CH_CD0]
    drawn = [pred.pool.scenarios[m].parachute.stages[1].drag_area for m in members]
    assert area == pytest.approx(drawn, rel=1e-12)
    assert np.ptp(drawn) > 0.02  # eight different canopies
    assert out[DISREEF + 1.0].failed == 0
