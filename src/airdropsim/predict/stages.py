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
    and airspeed ``airspeed`` (m/s); it is fully open at ``t + fill_time``."""

    index: int
    name: str
    t: float
    height: float
    airspeed: float
    fill_time: float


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
        while len(self.openings) < self.count:
            k = len(self.openings)
            before = self.openings[-1]
            if est.t < before.t + before.fill_time:
                return  # the stage before is still filling: k is not armed yet
            at = self._fires_at(k, est, before)
            if at is None:
                return
            self.openings.append(self._opening(k, at, est))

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
