"""Staged canopies for the models: the scenario, parameters and opening of each stage.

A stage event (``[[parachute.stages]]``, ``scenario/stages.py``) swaps the parameter
vector the descent models read: :func:`stage_params` is ``pack_params`` of the stage's
scenario (:func:`stage_scenario`: the stage's canopy, and the UAV giving up or taking
back the difference of canopy mass, so the total is kept), and :func:`stage_inflation`
gives the inflation slots ``P_INFL_*`` it starts with.  :func:`stage_opening_estimate` is
the Pflanz peak opening force of the stage (``physics.inflation.pflanz_estimate``).
Without stages, stage 0 is the scenario itself, so nothing changes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from airdropsim.models import criteria
from airdropsim.models import layout as L
from airdropsim.models.params import pack_params
from airdropsim.physics.inflation import fill_time, pflanz_estimate
from airdropsim.scenario.canopy import stage_canopy
from airdropsim.scenario.schema import Scenario

__all__ = [
    "StageInflation",
    "TRIGGER_CRITERIA",
    "stage_count",
    "stage_name",
    "trigger_set",
    "trigger_time",
    "stage_inflation",
    "stage_opening_estimate",
    "stage_params",
    "stage_scenario",
]


def stage_count(scenario: Scenario) -> int:
    """Number of canopy stages (1: the single canopy)."""
    return max(1, len(scenario.parachute.stages))


def stage_name(scenario: Scenario, k: int) -> str:
    """Stage ``k``'s name: its ``name``, else ``"stage k"`` (``"stage 0"``: the single
    canopy)."""
    stages = scenario.parachute.stages
    return stages[k].name if stages and stages[k].name else f"stage {k}"


def stage_scenario(scenario: Scenario, k: int) -> Scenario:
    """The scenario with stage ``k``'s canopy; its UAV mass keeps the total mass.

    ``uav.mass`` becomes ``uav.mass - (m_k - m_0)`` with ``m_k`` the stage's canopy mass
    and ``m_0`` that of ``[parachute]``: a canopy deployed from the payload takes its mass
    with it.  Stage 0 of a scenario without stages is the scenario itself.
    """
    canopy = stage_canopy(scenario.parachute, k)
    if canopy is scenario.parachute:
        return scenario
    uav = scenario.uav.model_copy(
        update={"mass": scenario.uav.mass - (canopy.mass - scenario.parachute.mass)}
    )
    return scenario.model_copy(update={"parachute": canopy, "uav": uav})


def stage_params(scenario: Scenario, k: int) -> np.ndarray:
    """The parameter vector (``layout.PARAMS``) of stage ``k``: ``pack_params`` of it."""
    return pack_params(stage_scenario(scenario, k))


@dataclass(frozen=True)
class StageInflation:
    """How stage ``index`` opens: the values of the inflation slots it starts with.

    ``fill_time`` 0 opens it at once (full drag area); ``initial_fraction`` is the drag
    area it starts from, as a fraction of its own: the first stage's
    ``inflation.initial_area_fraction``, a later one's the stage before's C_D S over its
    own (the canopy before keeps pulling while the next fills; a reefed canopy starts
    from its reefed area), and 0 filling time when the new drag area is not larger.
    """

    index: int
    name: str
    trigger: str
    trigger_value: float
    drag_area: float
    previous_drag_area: float
    fill_time: float
    growth_exponent: float
    initial_fraction: float


def _drag_area(scenario: Scenario, k: int) -> float:
    ch = stage_canopy(scenario.parachute, k)
    return ch.drag_coefficient * 0.25 * math.pi * ch.diameter**2


def stage_inflation(scenario: Scenario, k: int, speed: float) -> StageInflation:
    """The opening of stage ``k`` triggered at ``speed`` (m/s, the airspeed then).

    The filling time is the stage's ``fill_time``, else Knacke's ``n D0 / V`` with
    ``inflation.fill_constant`` (the first stage: ``inflation.fill_time`` when set, as a
    single canopy).
    """
    infl = scenario.inflation
    stages = scenario.parachute.stages
    st = stages[k] if stages else None
    canopy = stage_canopy(scenario.parachute, k)
    area = _drag_area(scenario, k)
    j = (st.growth_exponent if st and st.growth_exponent > 0 else 0.0) or infl.growth_exponent
    own = st.fill_time if st else 0.0
    if k == 0:
        t_f = own or infl.fill_time or fill_time(infl.fill_constant, canopy.diameter, speed)
        previous, f0 = 0.0, infl.initial_area_fraction
    else:
        previous = _drag_area(scenario, k - 1)
        t_f = own or fill_time(infl.fill_constant, canopy.diameter, speed)
        f0 = previous / area
        if f0 >= 1.0:
            t_f, f0 = 0.0, 0.0
    return StageInflation(
        index=k,
        name=stage_name(scenario, k),
        trigger=st.trigger if st else "line_stretch",
        trigger_value=st.trigger_value if st else 0.0,
        drag_area=area,
        previous_drag_area=previous,
        fill_time=t_f,
        growth_exponent=j,
        initial_fraction=f0,
    )


def stage_opening_estimate(
    scenario: Scenario, k: int, speed: float, density: float
) -> dict[str, float | str | None]:
    """The Pflanz peak opening force of stage ``k`` opened at ``speed`` in ``density``.

    Each stage is taken as an opening from zero drag area to its own C_D S over its
    filling time, Knacke's treatment of reefed stages (ch. 5); a stage that fills from a
    larger drag area of the stage before is estimated high.  ``C_x`` is
    ``inflation.opening_force_coefficient``; the mass is the whole system's.
    """
    opening = stage_inflation(scenario, k, speed)
    p = stage_params(scenario, k)
    out: dict[str, float | str | None] = {
        "stage": opening.name,
        "drag_area": opening.drag_area,
        "fill_time": opening.fill_time,
        "speed": speed,
        "density": density,
    }
    if opening.fill_time <= 0:
        out["force"] = 0.5 * density * speed**2 * opening.drag_area
        out["note"] = "opens at once (no larger than the stage before): the drag force"
        return out
    out.update(
        pflanz_estimate(
            float(p[L.P_M_TOTAL]),
            opening.drag_area,
            density,
            speed,
            opening.fill_time,
            opening.growth_exponent,
            scenario.inflation.opening_force_coefficient,
        )
    )
    return out


#: The stage triggers watched as a criterion of the UAV's state (``models/criteria.py``):
#: the trigger fires when the criterion holds (falling to the height or descent rate).
TRIGGER_CRITERIA = {
    "height": criteria.Criterion(
        "stage_height", "height", "m", False, False, False, "height <= trigger_value"
    ),
    "descent_rate": criteria.Criterion(
        "stage_descent_rate",
        "descent_rate",
        "m/s",
        False,
        False,
        False,
        "descent_rate <= trigger_value",
    ),
}


def trigger_set(scenario: Scenario, k: int) -> np.ndarray | None:
    """Stage ``k``'s trigger as a packed one-criterion set (no dwell; watched inside the
    steps every ``release.watch_interval`` as the other continuous watches), or None for
    a timed trigger (``time``, ``disreef``: :func:`trigger_time`)."""
    st = scenario.parachute.stages[k]
    crit = TRIGGER_CRITERIA.get(st.trigger)
    if crit is None:
        return None
    return criteria.pack_set((crit,), (st.trigger_value,), interval=scenario.release.watch_interval)


def trigger_time(scenario: Scenario, k: int, t_line_stretch: float, t_before: float) -> float:
    """The absolute time (s) of stage ``k``'s timed trigger: ``time`` after line stretch
    ``t_line_stretch``, ``disreef`` after the stage before fired at ``t_before``; NaN for
    a trigger on the state."""
    st = scenario.parachute.stages[k]
    if st.trigger == "time":
        return t_line_stretch + st.trigger_value
    if st.trigger == "disreef":
        return t_before + st.trigger_value
    return math.nan
