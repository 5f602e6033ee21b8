"""A mission is data: an ordered list of phases, each with its model, hand-off and stop.

A :class:`Phase` names

* its ``model`` (a registry name, :data:`DESCENT`: the run's descent model, or
  :data:`FALL`: the model the folded UAV falls as after that descent model);
* ``enter``, the hand-off that builds its start state from the previous phase's end (a
  function of the :class:`~airdropsim.integrate.runner.Run` and the samples entering it;
  it may switch the model), and ``leave``, which records the numbers of its end event;
* its stop (:class:`Duration`, :class:`Until`, :class:`Event`, :class:`Watch`,
  :class:`Trigger`, :class:`Ground`);
* which solver settings it uses (``[integrator]`` or ``[flight.pullup]``), which
  evaluation counter it adds to, what ground contact means in it, whether it follows the
  flight envelope, the spacing of its recorded rows, and which samples fly it at all
  (``applies``; e.g. not the ejection after a start from an external inflated state).

A :class:`Plan` is the phases with what the run needs around them.  The runner
(``integrate/runner.py``) executes a plan for a batch of samples on either engine;
``integrate/plans.py`` holds the plans of the house.  Adding a phase: one row in a plan
and its hand-off.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

__all__ = [
    "DESCENT",
    "FALL",
    "Duration",
    "Event",
    "Ground",
    "Phase",
    "Plan",
    "Trigger",
    "Until",
    "Watch",
]

#: The model of a phase flown by the run's descent model (``--model``).
DESCENT = "<descent>"
#: The model of the folded UAV's fall after the descent model (its ``fall_model``).
FALL = "<fall>"

#: ``(run, idx) -> array``: a per-sample number for the samples ``idx``.
PerSample = Callable[[Any, Any], Any]


@dataclass(frozen=True)
class Duration:
    """The phase lasts ``seconds(run, idx)`` from its start (<= 0: the sample skips it)."""

    seconds: PerSample


@dataclass(frozen=True)
class Until:
    """The phase ends at the absolute time ``at(run, idx)`` (at or before its start:
    skipped)."""

    at: PerSample


@dataclass(frozen=True)
class Event:
    """The phase ends at a stop event (``integrate/events.py``) crossing in ``direction``.

    No event within ``timeout`` seconds fails the sample (``missing``: category,
    mission outcome and message prefix).
    """

    event: int
    direction: int
    timeout: float
    missing: tuple[str, str, str]


@dataclass(frozen=True)
class Watch:
    """The phase ends when a criteria set has held for its dwell (``models/criteria.py``).

    ``criteria``: its name in the records (``"release"``, ``"level"``);
    ``rows(run, idx)``: the packed sets of the samples (``models.criteria.pack_set``);
    ``horizon(run, idx)``: the latest end; ``missing``: the category and mission outcome
    when the horizon comes first, ``reason(run, j, by_limit)`` its message
    (``by_limit``: the run's time limit ended the watch); ``dwell_label``: the phase the
    verified interval belongs to in the records (default: this one).
    """

    criteria: str
    rows: PerSample
    horizon: PerSample
    missing: tuple[str, str]
    reason: Callable[[Any, int, bool], str]
    dwell_label: str | None = None


@dataclass(frozen=True)
class Trigger:
    """The phase ends when a canopy stage's trigger fires (``models.stages``).

    ``at(run, idx)``: the absolute time of a timed trigger (NaN: a trigger on the state);
    ``rows(run, idx)``: the packed one-criterion sets of the others, watched as a
    continuous event that fires where the criterion starts to hold (at once when it
    holds already); ``horizon(run, idx)``: the latest end; ``missing``: the category and
    mission outcome when the horizon comes first, ``reason(run, j)`` its message;
    ``lands``: ground contact before the trigger is the plan's end point (a descent to
    the ground under the stage before), not a failure.
    """

    at: PerSample
    rows: PerSample
    horizon: PerSample
    missing: tuple[str, str]
    reason: Callable[[Any, int], str]
    lands: bool = False


@dataclass(frozen=True)
class Ground:
    """The phase ends at ground contact: the plan's end point.  The horizon
    ``horizon(run, idx)`` first: ``at_horizon`` (category, mission outcome) and
    ``reason(run, j)`` its message, or a normal end when the category is empty."""

    horizon: PerSample
    at_horizon: tuple[str, str]
    reason: Callable[[Any, int], str] | None = None


@dataclass(frozen=True)
class Phase:
    """One phase of a plan (module docstring)."""

    name: str
    model: str
    stop: Duration | Until | Event | Watch | Trigger | Ground
    enter: Callable[[Any, Any], None] | None = None
    leave: Callable[[Any, Any], None] | None = None
    solver: str = "descent"
    counter: str = "descent"
    on_ground: str = "ground_impact"
    monitor: bool = False
    monitor_alpha: bool = True
    rows_dt: PerSample | None = None
    applies: PerSample | None = None


@dataclass(frozen=True)
class Plan:
    """The phases of a run and what the run needs around them.

    ``start(run)`` sets every sample's first model, state, parameters and time;
    ``t_limit(scenario)`` is the latest time of any phase (``inf``: none);
    ``air_duration(scenario)`` the length of the turbulence table;
    ``success`` the mission outcome of a sample that ends the last phase normally.
    """

    name: str
    phases: tuple[Phase, ...]
    start: Callable[[Any], None]
    t_limit: Callable[[Any], float]
    air_duration: Callable[[Any], float]
    success: str
