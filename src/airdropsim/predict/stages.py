"""Which canopy stage the flight is under, from its telemetry (``[[parachute.stages]]``).

A flight controller reports the UAV, not the canopy; the stage the canopy is in follows
from the scenario's own trigger rules (``scenario/stages.py``) applied to the measured
stream, in list order, each stage's trigger watched once the stage before is fully open
(as the simulation does, ``integrate/stage_events.py``):

* ``time``: ``trigger_value`` s after line stretch, at ``line_stretch_time`` on the
  scenario's clock (``PredictorSettings.line_stretch_time``: 0 for a descent from the
  deployment; the estimates come on that clock, ``PredictorSettings.time_origin``);
* ``disreef``: ``trigger_value`` s after the stage before fired;
* ``height``: when the measured height falls to ``trigger_value`` m above ground;
* ``descent_rate``: when the measured descent rate (``-v_y``, ground axes) falls to
  ``trigger_value`` m/s.

The stream is taken to start under the open first stage (the predictor's samples start
from it fully open, as the simulator's descent does from its deployment state).  A
trigger on the state fires at the estimate that first meets it, at the crossing's time
interpolated linearly from the estimate before (the simulation locates it on its dense
output; a stage armed after the crossing fires when armed).  The filling time that
arms the next stage is the nominal scenario's at the measured ground speed less the
mean prior steady wind of the predictor's samples (the airspeed the stage opened at).

A prediction then starts its samples under the stage found, each with its own
parameters of it (``integrate.stage_events.opened_stage_params``), and their runs fly
only the stages still ahead (``stage_opened``).

*The stage the stream measures* (:meth:`StageTracker.follow`).  The rules are what the
canopy should do; the canopy check (``predict/canopy_check.py``) measures what it does.
When the check finds the stage of the rules inconsistent and another stage consistent,
the predictor follows the stream:

* a stage behind the one of the rules (a reefing cutter that did not fire): the stages
  after it are closed and *held*: no rule opens them again, and the runs open none of
  them (``stage_last``), since nothing tells when a failed cutter would fire;
* a stage ahead (a disreef the rules had not reached, or a held stage that opened
  late): it is opened at the time that makes it fully open at the check window's start,
  ``t - window - fill``, or when the stage before was fully open if that is later (its
  filling then shortened to end at the window's start: the stream measured it open
  over the whole window); the stages between are opened with it, and the rules of the
  later stages are watched again.

A stage the stream opened is ``measured``; its samples and filter members fill it in
the tracker's filling time, not in their own (``Predictor.params_under``).  Its height
and airspeed are those of the estimate the measurement ends at (up to a second after
the opening time: the wind is read 10-25 m off, the filling's growth exponent at that
airspeed).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from airdropsim.models.stages import stage_count, stage_inflation
from airdropsim.scenario.schema import Scenario
from airdropsim.telemetry.estimate import Estimate

__all__ = ["StageOpening", "StageTracker"]


@dataclass(frozen=True)
class StageOpening:
    """Stage ``index`` fired at ``t`` (s, the stream's clock) at height ``height`` (m)
    and airspeed ``airspeed`` (m/s); it is fully open at ``t + fill_time``.  ``measured``:
    the stream measured it (:meth:`StageTracker.follow`) rather than a rule firing it."""

    index: int
    name: str
    t: float
    height: float
    airspeed: float
    fill_time: float
    #: opened because the stream measured it (:meth:`StageTracker.follow`), not by a rule
    measured: bool = False


class StageTracker:
    """The stages the stream has opened so far (module docstring).

    Parameters
    ----------
    scenario : Scenario
        The flight's nominal scenario (its stage list and inflation).
    line_stretch_time : float
        Line stretch (stage 0's opening) on the estimates' clock, s.
    wind : ndarray (3,)
        The steady wind the airspeed at a trigger is taken against, ground axes, m/s.
    """

    def __init__(self, scenario: Scenario, line_stretch_time: float, wind: np.ndarray) -> None:
        self.scenario = scenario
        self.count = stage_count(scenario)
        self.line_stretch_time = float(line_stretch_time)
        self.wind = np.asarray(wind, dtype=float)
        self._last: Estimate | None = None
        self.openings: list[StageOpening] = []
        #: the stage held open (the stream showed it stay; no rule opens a later one), or None
        self.held: int | None = None
        #: how many times the stream revised the stages (:meth:`follow`)
        self.revisions = 0

    @property
    def index(self) -> int:
        """The stage open now (0 before any estimate)."""
        return max(len(self.openings) - 1, 0)

    @property
    def current(self) -> StageOpening | None:
        """The opening of the stage open now (None before the first estimate)."""
        return self.openings[-1] if self.openings else None

    def observe(self, est: Estimate) -> None:
        """Fire every stage whose trigger the estimate ``est`` meets, in order."""
        self._fire(est)
        self._last = est

    def _fire(self, est: Estimate) -> None:
        if not self.openings:
            # stage 0 opened at line stretch and is open when the stream starts (the
            # predictor's samples start under the open first stage, as a descent does)
            first = self._opening(0, self.line_stretch_time, est)
            self.openings.append(replace(first, fill_time=0.0))
        while self.held is None and len(self.openings) < self.count:  # held: no rule fires
            k = len(self.openings)
            before = self.openings[-1]
            if est.t < before.t + before.fill_time:
                return  # the stage before is still filling: k is not armed yet
            at = self._fires_at(k, est, before)
            if at is None:
                return
            self.openings.append(self._opening(k, at, est))

    def follow(self, k: int, est: Estimate, window: float) -> None:
        """The stream measures stage ``k``, not the stage of the rules (module docstring):
        close the stages after ``k`` and hold ``k``, or open the stages up to ``k`` so
        that ``k`` is fully open at ``est.t - window``; ``est``: the estimate the
        measurement ends at."""
        k = int(k)
        if not 0 <= k < self.count or k == self.index:
            raise ValueError(f"stage {k}: not another stage of the {self.count}")
        if k < self.index:
            del self.openings[k + 1 :]
            self.held = k
        else:
            # fully open at the window's start: its filling before it, as far as the stage
            # before (open since its own opening and filling) leaves room for it
            start = est.t - window
            before = self.openings[-1]
            fill = self._opening(k, est.t, est).fill_time
            at = min(max(start - fill, before.t + before.fill_time), est.t)
            fill = max(min(fill, start - at), 0.0)
            for i in range(self.index + 1, k + 1):
                opening = self._opening(i, at, est)
                self.openings.append(
                    replace(opening, fill_time=fill if i == k else 0.0, measured=True)
                )
            self.held = None
        self.revisions += 1

    def _fires_at(self, k: int, est: Estimate, before: StageOpening) -> float | None:
        st = self.scenario.parachute.stages[k]
        if st.trigger == "time":
            at = self.line_stretch_time + st.trigger_value
        elif st.trigger == "disreef":
            at = before.t + st.trigger_value
        elif st.trigger == "height":
            at = self._crossing(est, st.trigger_value, lambda e: float(e.position[1]))
        elif st.trigger == "descent_rate":
            at = self._crossing(est, st.trigger_value, lambda e: -float(e.velocity[1]))
        else:  # line_stretch: a later stage with it opens with the stage before
            at = before.t
        if at is None or at > est.t:
            return None
        return max(at, before.t + before.fill_time)

    def _crossing(self, est: Estimate, value: float, signal) -> float | None:
        """When ``signal`` fell to ``value``: None while above it at ``est``; else
        interpolated linearly between the previous estimate and ``est``, or the previous
        estimate's time when it held there already (the trigger was armed since)."""
        now = signal(est)
        if now > value:
            return None
        if self._last is None:
            return est.t
        before = signal(self._last)
        if before <= value:
            return self._last.t
        return self._last.t + (before - value) / (before - now) * (est.t - self._last.t)

    def _opening(self, k: int, t: float, est: Estimate) -> StageOpening:
        s = self.scenario
        height = float(est.position[1])
        airspeed = float(np.linalg.norm(np.asarray(est.velocity, dtype=float) - self.wind))
        opening = stage_inflation(s, k, max(airspeed, 0.1))
        fill = opening.fill_time if s.inflation.model == "reduced_order" else 0.0
        return StageOpening(k, opening.name, float(t), height, airspeed, float(fill))
