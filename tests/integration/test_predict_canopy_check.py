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
from airdropsim.predict.canopy_check import CALM_AIR_CAVEAT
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
    out = predictions(truth, staged(3.0), (4.4, 6.0), assimilate=assimilate,
                      follow_canopy=False)  # fmt: skip
    for p in out.values():
        assert p.stage == "full" and p.stage_source == "rules" and not p.canopy_consistent
        assert p.drag_area_measured == pytest.approx(REEFED, rel=0.05)
        assert p.recommendation == "wait"
        assert p.reason.startswith("canopy: measured C_D S") and "stage 'reefed''s" in p.reason
    # without the check the samples under the full canopy would advise the cut
    unchecked = predictions(truth, staged(3.0), (6.0,), assimilate=assimilate,
                            canopy_sigmas=float("inf"))[6.0]  # fmt: skip
    assert unchecked.recommendation == "cut" and unchecked.canopy_consistent


#: The numbers of a prediction (its reason and stage bookkeeping aside).
NUMBERS = ("samples", "released", "undecided", "failed", "release_t", "release_t_lo",
           "release_t_hi", "release_x", "release_y", "release_z", "p_release_above_floor",
           "end_x", "end_z", "end_sxx", "end_sxz", "end_szz")  # fmt: skip


def reefed_only():
    d = Scenario().to_dict()
    d["parachute"]["stages"] = [{"name": "reefed", "drag_area": 0.3}]
    return validate(d)


def test_a_cutter_that_never_fires_is_flown_reefed_as_if_the_scenario_said_so():
    """Followed, the samples fly exactly what a predictor told the canopy stays reefed
    flies (no filter: each update starts from the estimate, so the same samples to the
    bit); had their runs opened 'full' again at its rule (3 s, long past), they would fly
    the full canopy and differ by its 40 % lower descent rate."""
    truth = staged(100.0)
    out = predictions(truth, staged(3.0), (4.4, 5.0, 6.0), assimilate=False)
    ref = predictions(truth, reefed_only(), (4.4, 5.0, 6.0), assimilate=False)
    for t, p in out.items():
        assert p.stage == "reefed" and p.stage_source == "stream" and p.canopy_consistent
        assert p.drag_area_measured == pytest.approx(REEFED, rel=0.05)
        for name in NUMBERS:
            assert getattr(p, name) == getattr(ref[t], name), (t, name)
        assert p.recommendation == ref[t].recommendation
    assert out[4.4].reason.startswith("canopy: flying stage 'reefed', which the stream")
    assert "at t = 4.40 s" in out[4.4].reason  # followed at that estimate
    assert "not 'full' flown before" in out[4.4].reason
    # the nominal flight is never followed: its stages are the rules'
    nominal = predictions(staged(3.0), staged(3.0), (1.5, 4.4, 6.0), assimilate=False)
    assert all(p.stage_source == "rules" for p in nominal.values())


def test_with_the_filter_a_cutter_that_never_fires_is_flown_reefed():
    """The ensemble's members are rebuilt under the reefed stage when the stream shows it
    (at 4.4 s; they flew 'full' from 3 s by the rules, and their air correction learnt
    from that wrong canopy).  At the switch the prediction is wide, and its interval holds
    what a predictor told the canopy stays reefed predicts (measured: 4.75 s in
    [4.57, 5.74] against 5.40); 0.6 s later the medians agree within 0.3 s (the issue's
    accuracy figure; measured 0.03 s)."""
    truth = staged(100.0)
    out = predictions(truth, staged(3.0), (4.4, 5.0, 6.0), assimilate=True)
    ref = predictions(truth, reefed_only(), (4.4, 5.0, 6.0), assimilate=True)
    for p in out.values():
        assert p.stage == "reefed" and p.stage_source == "stream" and p.canopy_consistent
    assert out[4.4].release_t_lo <= ref[4.4].release_t <= out[4.4].release_t_hi
    assert abs(out[5.0].release_t - ref[5.0].release_t) <= 0.3
    assert out[6.0].recommendation == ref[6.0].recommendation == "cut"


def test_a_late_disreef_is_inconsistent_until_the_canopy_opens():
    out = predictions(staged(4.0), staged(3.0), (4.4, 5.4), assimilate=False,
                      follow_canopy=False)  # fmt: skip
    assert not out[4.4].canopy_consistent  # the truth's canopy is still filling
    assert out[5.4].canopy_consistent
    assert out[5.4].drag_area_measured == pytest.approx(FULL, rel=0.05)


@pytest.mark.parametrize("assimilate", [False, True], ids=["no-filter", "filter"])
def test_a_late_disreef_is_followed_back_then_ahead(assimilate):
    """Disreefed at 4 s, not 3 s: at 4.4 s the canopy still fills (0.36 m^2, nearest the
    reefed stage), so the reefed stage is held; by 5.0 s the stream measures the full
    canopy, which is opened fully open at the window's start."""
    out = predictions(staged(4.0), staged(3.0), (4.4, 5.0, 5.4), assimilate=assimilate)
    assert out[4.4].stage == "reefed" and out[4.4].stage_source == "stream"
    for t in (5.0, 5.4):
        assert out[t].stage == "full" and out[t].stage_source == "stream"
        # checked (not NaN): the followed stage is open over the whole window
        assert out[t].canopy_consistent and out[t].drag_area_measured > 0
    assert out[5.4].drag_area_measured == pytest.approx(FULL, rel=0.05)
    assert out[5.4].recommendation == "cut"


def test_a_single_canopy_with_half_its_drag_is_not_the_canopys():
    nominal = reference_scenario([])
    weak = reference_scenario(["parachute.drag_coefficient=0.4"])  # half the C_D0
    out = predictions(weak, nominal, (2.5,), assimilate=False)[2.5]
    # one canopy: no other stage to follow
    assert not out.canopy_consistent and out.stage == "stage 0" and out.stage_source == "rules"
    assert "is not the canopy's" in out.reason
    assert CALM_AIR_CAVEAT in out.reason  # the scenario has no turbulence
    # judged with moderate turbulence's gusts (and at 1 sd, so that it still flags), the
    # reason does not speak of calm air
    gusty = reference_scenario(['wind.turbulence="moderate"'])
    rough = predictions(weak, gusty, (2.5,), assimilate=False, canopy_sigmas=1.0)[2.5]
    assert not rough.canopy_consistent and rough.reason.startswith("canopy:")
    assert CALM_AIR_CAVEAT not in rough.reason
    calm = predictions(nominal, nominal, (2.5,), assimilate=False)[2.5]
    assert calm.canopy_consistent
    assert calm.drag_area_measured == pytest.approx(calm.drag_area_expected, rel=0.05)


def test_the_command_follows_the_stream_unless_told_not_to(tmp_path):
    """``airdropsim predict`` over the failed cutter's log (3.6-5.0 s): the last update
    flies the reefed stage from the stream; ``--no-follow-canopy`` keeps the rules'
    'full' and waits."""
    import csv
    import subprocess
    import sys

    import numpy as np

    from airdropsim.scenario.load import example_toml
    from airdropsim.telemetry.csv_io import write_estimates_csv
    from airdropsim.telemetry.estimate import TelemetryFrame

    truth, told = staged(100.0), staged(3.0)
    est = simulated_telemetry(simulate(truth, "multibody").columns, 10.0, seed=3).estimates
    log = write_estimates_csv(tmp_path / "flight.csv", est.select(np.arange(36, 51)),
                              TelemetryFrame.from_scenario(told), "failed cutter")  # fmt: skip
    scenario = tmp_path / "staged.toml"
    scenario.write_text(example_toml(told))
    last = {}
    for flag in ("--follow-canopy", "--no-follow-canopy"):
        out = tmp_path / flag
        proc = subprocess.run(
            [sys.executable, "-m", "airdropsim.cli.main", "predict", "--scenario", str(scenario),
             "--replay", str(log), "--samples", "8", "--threads", "1", flag, "--out", str(out)],
            capture_output=True, text=True, timeout=600,
        )  # fmt: skip
        assert proc.returncode == 0, proc.stderr
        with open(out / "predictions.csv", newline="") as fh:
            rows = [r for r in csv.DictReader(ln for ln in fh if not ln.startswith("#"))]
        last[flag] = rows[-1]
        # the scenario has no turbulence: the command says what that means for the check
        assert "note: in calm air the canopy check" in proc.stderr
        what = "flew a stage the stream measured" if flag == "--follow-canopy" else "inconsistent"
        assert what in proc.stderr
    assert last["--follow-canopy"]["stage"] == "reefed"
    assert last["--follow-canopy"]["stage_source"] == "stream"
    assert last["--no-follow-canopy"]["stage"] == "full"
    assert last["--no-follow-canopy"]["recommendation"] == "wait"
