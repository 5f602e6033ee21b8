"""The predictor checks the canopy it flies against the drag area the stream measures.

The reference vehicle under a reefed canopy (C_D S 0.30 m^2 with the UAV's drag) that
the scenario disreefs 3 s after line stretch to the reference canopy (0.67 m^2); the
truth flights are simulated (multibody) and turned into 10 Hz telemetry with the
documented noise (seed 3).  What would catch a wrong check: a flight whose reefing
cutter never fires descends at 18 m/s under 0.31 m^2 while the predictor's samples fly
the full canopy and advise a cut; a check that measured the wrong drag area (a wrong
force balance, the unsettled wind taken as the air) would flag the nominal flight, or
miss this one.  Tolerances: the measured drag area within 5 % of the stage's (measured
0-2 %: the apparent mass while decelerating, the UAV's swing, the telemetry noise; a
density taken at sea level instead of 500 m would be 5 % off).
"""

from __future__ import annotations

import pytest

from airdropsim.integrate.simulate import simulate
from airdropsim.predict import Predictor, PredictorSettings
from airdropsim.scenario.load import reference_scenario, validate
from airdropsim.scenario.schema import Scenario
from airdropsim.telemetry.flight_log import simulated_telemetry
from tests.integration.test_predict_stages import at_checkpoints

FULL, REEFED = 0.6716, 0.3040  # m^2, the two stages' system drag areas


def staged(disreef_after: float):
    d = Scenario().to_dict()
    d["parachute"]["stages"] = [
        {"name": "reefed", "drag_area": 0.3},
        {"name": "full", "trigger": "disreef", "trigger_value": disreef_after,
         "drag_area": 0.6676},
    ]  # fmt: skip
    return validate(d)


def predictions(truth, scenario, checkpoints, **settings):
    est = simulated_telemetry(simulate(truth, "multibody").columns, 10.0, seed=3).estimates
    pred = Predictor(scenario, PredictorSettings(seed=1, min_samples=16, max_samples=16,
                                                 threads=1, **settings))  # fmt: skip
    return at_checkpoints(pred, est, checkpoints)


def test_the_nominal_staged_flight_is_consistent_with_its_stages():
    out = predictions(staged(3.0), staged(3.0), (0.5, 1.5, 3.5, 4.4, 4.8), assimilate=False)
    assert out[0.5].drag_area_measured != out[0.5].drag_area_measured  # NaN: too early
    assert out[3.5].stage == "full"  # fully open at 3.36 s: the window is not inside yet
    assert out[3.5].drag_area_measured != out[3.5].drag_area_measured
    assert out[1.5].stage == "reefed"
    assert out[1.5].drag_area_measured == pytest.approx(REEFED, rel=0.05)
    for t in (4.4, 4.8):
        assert out[t].drag_area_measured == pytest.approx(FULL, rel=0.05)
    assert all(p.canopy_consistent for p in out.values())
    assert out[4.8].recommendation == "cut"


@pytest.mark.parametrize("assimilate", [False, True], ids=["no-filter", "filter"])
def test_a_reefing_cutter_that_never_fires_is_said_and_never_cut_on(assimilate):
    truth = staged(100.0)  # the cutter never fires before the ground
    out = predictions(truth, staged(3.0), (4.4, 6.0), assimilate=assimilate)
    for p in out.values():
        assert p.stage == "full" and not p.canopy_consistent
        assert p.drag_area_measured == pytest.approx(REEFED, rel=0.05)
        assert p.recommendation == "wait"
        assert p.reason.startswith("canopy: measured C_D S") and "stage 'reefed''s" in p.reason
    # without the check the samples under the full canopy would advise the cut
    unchecked = predictions(truth, staged(3.0), (6.0,), assimilate=assimilate,
                            canopy_sigmas=float("inf"))[6.0]  # fmt: skip
    assert unchecked.recommendation == "cut" and unchecked.canopy_consistent


def test_a_late_disreef_is_inconsistent_until_the_canopy_opens():
    out = predictions(staged(4.0), staged(3.0), (4.4, 5.4), assimilate=False)
    assert not out[4.4].canopy_consistent  # the truth's canopy is still filling
    assert out[5.4].canopy_consistent
    assert out[5.4].drag_area_measured == pytest.approx(FULL, rel=0.05)


def test_a_single_canopy_with_half_its_drag_is_not_the_canopys():
    nominal = reference_scenario([])
    weak = reference_scenario(["parachute.drag_coefficient=0.4"])  # half the C_D0
    out = predictions(weak, nominal, (2.5,), assimilate=False)[2.5]
    assert not out.canopy_consistent and out.stage == "stage 0"
    assert "is not the canopy's" in out.reason
    calm = predictions(nominal, nominal, (2.5,), assimilate=False)[2.5]
    assert calm.canopy_consistent
    assert calm.drag_area_measured == pytest.approx(calm.drag_area_expected, rel=0.05)
