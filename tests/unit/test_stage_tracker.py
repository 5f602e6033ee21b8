"""The canopy stage of a telemetry stream follows the scenario's trigger rules.

``predict.stages.StageTracker`` applies each stage's trigger to the measured stream, in
list order, a stage armed once the stage before is fully open, as the simulation does
(``integrate/stage_events.py``).  Synthetic streams at 10 Hz: a steady descent at 15 m/s
(or a deceleration), so each trigger's estimate is known exactly.  Times are compared to
1e-9 s (sums of 0.1 s steps); a trigger on the state is found at the first estimate
that meets it and its time interpolated linearly from the estimate before, exact for
these linear streams.
"""

from __future__ import annotations

import numpy as np
import pytest

from airdropsim.models.stages import stage_inflation
from airdropsim.predict.stages import StageTracker
from airdropsim.scenario.load import validate
from airdropsim.scenario.schema import Scenario
from airdropsim.telemetry.estimate import Estimate

DT = 0.1  # s, the stream's period
H0 = 500.0  # m, the first estimate's height
RATE = 15.0  # m/s, the steady descent


def staged(*stages, **inflation):
    d = Scenario().to_dict()
    d["parachute"]["stages"] = [{"name": "reefed", "drag_area": 0.3}, *stages]
    d["inflation"].update(inflation)
    return validate(d)


def stream(n: int, t0: float = 0.0, rate=lambda t: RATE):
    h = H0
    for i in range(n):
        t = t0 + i * DT
        if i:
            h -= rate(t) * DT
        yield Estimate(t, np.array([0.0, h, 0.0]), np.array([0.0, -rate(t), 0.0]),
                       np.array([1.0, 0.0, 0.0, 0.0]), np.zeros(3))  # fmt: skip


def track(scenario, estimates, line_stretch_time=0.0):
    tracker = StageTracker(scenario, line_stretch_time, np.zeros(3))
    seen = []
    for est in estimates:
        tracker.observe(est)
        seen.append(tracker.index)
    return tracker, seen


def test_a_disreef_fires_its_delay_after_the_stage_before():
    s = staged({"name": "full", "trigger": "disreef", "trigger_value": 3.0, "drag_area": 0.6676})
    tracker, seen = track(s, stream(50))
    assert [o.name for o in tracker.openings] == ["reefed", "full"]
    assert tracker.openings[1].t == pytest.approx(3.0, abs=1e-9)
    assert seen.index(1) == 30  # the estimate at t = 3.0 s is the first under it
    # the filling of the full canopy: the scenario's, at the airspeed of its trigger (the
    # measured 15 m/s against no wind)
    assert tracker.openings[1].fill_time == stage_inflation(s, 1, RATE).fill_time > 0


def test_a_height_trigger_fires_at_the_crossing_between_estimates():
    s = staged({"name": "main", "trigger": "height", "trigger_value": 439.25, "drag_area": 0.6676})
    tracker, seen = track(s, stream(60))
    # 500 - 15 t = 439.25 at t = 4.05 s: found at the estimate of 4.1 s, interpolated
    assert tracker.openings[1].t == pytest.approx(4.05, abs=1e-9)
    assert seen.index(1) == 41
    on_grid, _ = track(staged({"name": "main", "trigger": "height", "trigger_value": 440.0,
                               "drag_area": 0.6676}), stream(60))  # fmt: skip
    assert on_grid.openings[1].t == pytest.approx(4.0, abs=1e-9)


def test_a_descent_rate_trigger_fires_when_the_measured_rate_falls_to_it():
    s = staged({"name": "main", "trigger": "descent_rate", "trigger_value": 10.0,
                "drag_area": 0.6676})  # fmt: skip
    # 30 m/s falling by 4 m/s per second: 10 m/s at t = 5 s (linear: interpolated exactly)
    tracker, _ = track(s, stream(80, rate=lambda t: max(30.0 - 4.0 * t, 8.0)))
    assert tracker.openings[1].t == pytest.approx(5.0, abs=1e-9)
    # 10 m/s reached at 4.975 s: between the estimates of 4.9 and 5.0 s
    late, _ = track(s, stream(80, rate=lambda t: max(29.9 - 4.0 * t, 8.0)))
    assert late.openings[1].t == pytest.approx(4.975, abs=1e-9)


def test_a_timed_trigger_counts_from_line_stretch():
    s = staged({"name": "main", "trigger": "time", "trigger_value": 2.0, "drag_area": 0.6676})
    tracker, _ = track(s, stream(40, t0=100.0), line_stretch_time=100.5)
    assert tracker.openings[1].t == pytest.approx(102.5, abs=1e-9)
    # line stretch at 0: the main opened at 2 s, before the stream
    early, seen = track(s, stream(40, t0=100.0))
    assert early.openings[1].t == pytest.approx(2.0, abs=1e-9) and seen[0] == 1


#: A middle stage 1 s after line stretch that fills for 2 s: the next is armed at 3 s.
MIDDLE = {"name": "middle", "trigger": "disreef", "trigger_value": 1.0, "drag_area": 0.45,
          "fill_time": 2.0}  # fmt: skip


@pytest.mark.parametrize(
    "last",
    [
        # due 0.5 s after the middle stage fired (1.5 s), not before it is open
        {"name": "full", "trigger": "disreef", "trigger_value": 0.5, "drag_area": 0.6676},
        # 470 m crossed at 2.0 s, while the middle stage fills
        {"name": "main", "trigger": "height", "trigger_value": 470.0, "drag_area": 0.6676},
    ],
    ids=["disreef", "height"],
)
def test_a_stage_due_while_the_stage_before_fills_fires_when_it_is_open(last):
    tracker, seen = track(staged(MIDDLE, last), stream(60))
    t = [o.t for o in tracker.openings]
    assert t == pytest.approx([0.0, 1.0, 3.0], abs=1e-9)  # 1 + 2 s of filling
    assert seen[29] == 1 and seen[30] == 2


def test_without_reduced_order_inflation_a_stage_opens_at_once():
    s = staged({"name": "full", "trigger": "disreef", "trigger_value": 3.0, "drag_area": 0.6676},
               model="inflated")  # fmt: skip
    tracker, _ = track(s, stream(40))
    assert tracker.openings[1].fill_time == 0.0


def test_before_any_estimate_the_first_stage_is_current():
    s = staged({"name": "full", "trigger": "disreef", "trigger_value": 3.0, "drag_area": 0.6676})
    tracker = StageTracker(s, 0.0, np.zeros(3))
    assert tracker.index == 0 and tracker.current is None


FULL = {"name": "full", "trigger": "disreef", "trigger_value": 3.0, "drag_area": 0.6676}


def test_a_stage_the_stream_holds_closes_the_later_ones_and_no_rule_reopens_them():
    s = staged(FULL)
    tracker, _ = track(s, stream(45))  # the rules opened 'full' at 3.0 s
    assert tracker.index == 1 and tracker.held is None
    est = list(stream(46))[-1]
    tracker.follow(0, est, 1.0)  # the stream measures 'reefed' at 4.5 s
    assert tracker.index == 0 and tracker.held == 0 and tracker.revisions == 1
    for e in stream(30, t0=4.6):  # the disreef rule's time has long passed: still held
        tracker.observe(e)
    assert [o.name for o in tracker.openings] == ["reefed"]


def test_a_stage_the_stream_opens_is_fully_open_at_the_window_start_and_the_rules_go_on():
    s = staged(MIDDLE, {"name": "full", "trigger": "disreef", "trigger_value": 0.5,
                        "drag_area": 0.6676})  # fmt: skip
    tracker, _ = track(s, stream(5))  # 'middle' is due at 1.0 s: not yet
    est = list(stream(6))[-1]  # t = 0.5 s
    tracker.follow(1, est, 0.2)  # the stream measures 'middle' already
    opened = tracker.current
    assert opened.index == 1 and opened.measured and tracker.held is None
    # its 2 s filling would start before line stretch (0 s): it opens there and its
    # filling is shortened to end at the window's start, 0.5 - 0.2 s
    assert opened.t == 0.0
    assert opened.t + opened.fill_time == pytest.approx(0.3, abs=1e-12)
    for e in stream(40, t0=0.6):  # the next rule: 0.5 s after 'middle', once it is open
        tracker.observe(e)
    assert tracker.index == 2 and not tracker.current.measured
    assert tracker.current.t == pytest.approx(opened.t + 0.5, abs=1e-9)


def test_a_jump_of_two_stages_opens_the_one_between_with_it():
    s = staged(MIDDLE, {"name": "full", "trigger": "disreef", "trigger_value": 0.5,
                        "drag_area": 0.6676})  # fmt: skip
    tracker, _ = track(s, stream(5))  # t = 0.4 s: 'middle' is due at 1.0 s
    tracker.follow(2, list(stream(6))[-1], 0.2)  # the stream measures 'full' at 0.5 s
    between, full = tracker.openings[1], tracker.openings[2]
    assert [o.index for o in tracker.openings] == [0, 1, 2]  # contiguous by index
    assert between.measured and full.measured and between.fill_time == 0.0
    assert between.t == full.t  # passed through at once
    assert full.t + full.fill_time == pytest.approx(0.3, abs=1e-12)  # the window's start


def test_a_held_stage_that_opens_late_is_followed_ahead_again():
    s = staged(FULL)
    tracker, _ = track(s, stream(45))
    tracker.follow(0, list(stream(45))[-1], 1.0)
    late = list(stream(60))[-1]  # t = 5.9 s: the stream now measures 'full'
    tracker.follow(1, late, 1.0)
    full = tracker.current
    assert full.index == 1 and full.measured and tracker.held is None
    assert full.t + full.fill_time == pytest.approx(late.t - 1.0, abs=1e-12)
    assert tracker.revisions == 2


def test_following_the_stage_already_flown_or_none_is_refused():
    tracker, _ = track(staged(FULL), stream(10))
    with pytest.raises(ValueError, match="not another stage"):
        tracker.follow(0, list(stream(10))[-1], 1.0)
    with pytest.raises(ValueError, match="not another stage"):
        tracker.follow(2, list(stream(10))[-1], 1.0)


def test_a_run_from_a_held_stage_opens_no_later_stage():
    """``integrate.stage_events._has_stage``: with ``stage_last`` (a run from a stream
    that held a stage) no stage after it applies; without it, every stage still ahead."""
    from types import SimpleNamespace

    from airdropsim.integrate.stage_events import _has_stage

    s = staged(MIDDLE, FULL)
    run = SimpleNamespace(scenarios=[s, s], data={"stage_opened": np.array([0, 0]),
                                                   "stage_fill": np.zeros(2)})  # fmt: skip
    idx = np.arange(2)
    assert _has_stage(1)(run, idx).tolist() == [True, True]
    assert _has_stage(2)(run, idx).tolist() == [True, True]
    run.data["stage_last"] = np.array([0, 1])
    assert _has_stage(1)(run, idx).tolist() == [False, True]
    assert _has_stage(2)(run, idx).tolist() == [False, False]
