"""Staged canopies (inputs): the stage list, its order, and the values the models read.

The models read one parameter vector; a stage must change exactly the canopy in it (its
drag area C_D S, diameter, riser length and mass) and keep the total mass.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from airdropsim.models import layout as L
from airdropsim.models.params import pack_params
from airdropsim.models.stages import (
    stage_count,
    stage_inflation,
    stage_opening_estimate,
    stage_params,
    stage_scenario,
)
from airdropsim.physics.inflation import fill_time, pflanz_x1
from airdropsim.scenario.errors import ScenarioError
from airdropsim.scenario.load import reference_scenario, validate
from airdropsim.scenario.schema import Scenario

DROGUE = {"name": "drogue", "diameter": 0.6096, "drag_coefficient": 1.5, "fill_time": 1.0}
MAIN = {
    "name": "main",
    "trigger": "height",
    "trigger_value": 167.64,
    "drag_area": 16.05,
    "drag_coefficient": 2.2,
    "fill_time": 1.0,
    "mass": 1.2,
}


def staged(*stages, **uav):
    d = Scenario().to_dict()
    d["parachute"]["stages"] = [dict(s) for s in stages]
    d["uav"].update(uav)
    return validate(d)


def test_no_stages_and_one_stage_are_todays_canopy_to_the_bit():
    plain = reference_scenario()
    one = staged({})
    assert stage_count(plain) == 1 and stage_count(one) == 1
    assert stage_scenario(plain, 0) is plain
    np.testing.assert_array_equal(stage_params(plain, 0), pack_params(plain))
    np.testing.assert_array_equal(stage_params(one, 0), pack_params(plain))


def test_drogue_then_main():
    s = staged(DROGUE, MAIN, mass=20.0)
    drogue, main = stage_params(s, 0), stage_params(s, 1)
    # the drogue: C_D S = 1.5 pi 0.6096^2 / 4 = 0.4378 m^2 (the NDRT value)
    assert drogue[L.P_CH_CD0] * drogue[L.P_CH_AREA] == pytest.approx(0.4378, abs=1e-4)
    # the main from C_D S and C_D: D0 = sqrt(4 C_D S / (pi C_D)) = 3.048 m (120 in)
    assert main[L.P_CH_CD0] * main[L.P_CH_AREA] == pytest.approx(16.05, rel=1e-13)
    assert main[L.P_CH_DIAMETER] == pytest.approx(3.048, abs=1e-3)
    # the main's 1.2 kg leave the UAV: the total mass is kept
    assert main[L.P_M_CHUTE] == 1.2
    assert main[L.P_M_UAV] == pytest.approx(20.0 - (1.2 - 0.10), rel=1e-14)
    assert main[L.P_M_TOTAL] == pytest.approx(drogue[L.P_M_TOTAL], rel=1e-14)
    # inherited: the riser length, the canopy offset
    assert main[L.P_L_CHUTE] == pytest.approx(1.2 + 0.35 * main[L.P_CH_DIAMETER], rel=1e-14)


def test_disreef_keeps_the_canopy_and_opens_it_further():
    s = staged(
        {"diameter": 2.0, "drag_area": 0.8},
        {"trigger": "disreef", "trigger_value": 2.0, "drag_area": 2.4},
    )
    reefed, open_ = stage_scenario(s, 0).parachute, stage_scenario(s, 1).parachute
    assert reefed.diameter == open_.diameter == 2.0
    assert open_.drag_coefficient * math.pi * 4.0 / 4 == pytest.approx(2.4, rel=1e-14)
    opening = stage_inflation(s, 1, 20.0)
    # it fills from the reefed drag area: f0 = 0.8 / 2.4
    assert opening.initial_fraction == pytest.approx(1.0 / 3.0, rel=1e-14)
    assert opening.fill_time == pytest.approx(fill_time(8.0, 2.0, 20.0), rel=1e-14)


def test_first_stage_opens_as_the_single_canopy():
    s = staged({})
    opening = stage_inflation(s, 0, 41.4)
    assert opening.fill_time == fill_time(8.0, 1.0, 41.4)
    assert opening.initial_fraction == 0.0 and opening.growth_exponent == 2.0
    assert opening.trigger == "line_stretch"


def test_pflanz_per_stage():
    # A = 2 m / (C_D S rho v t_f), X1 from pflanz_x1, F = C_D S q C_x X1
    s = staged(DROGUE, MAIN, mass=20.0)
    m = float(stage_params(s, 0)[L.P_M_TOTAL])
    for k, (v, rho) in enumerate(((25.0, 1.1), (24.0, 1.2))):
        est = stage_opening_estimate(s, k, v, rho)
        area = stage_inflation(s, k, v).drag_area
        a = 2.0 * m / (area * rho * v * 1.0)
        x1, _ = pflanz_x1(a, 2.0)
        assert est["ballistic_parameter_A"] == pytest.approx(a, rel=1e-14)
        assert est["force"] == pytest.approx(area * 0.5 * rho * v**2 * 1.5 * x1, rel=1e-14)


def test_a_smaller_next_stage_opens_at_once():
    s = staged({"drag_area": 3.0}, {"trigger": "time", "trigger_value": 4.0, "drag_area": 1.0})
    opening = stage_inflation(s, 1, 10.0)
    assert opening.fill_time == 0.0
    assert stage_opening_estimate(s, 1, 10.0, 1.2)["force"] == pytest.approx(0.5 * 1.2 * 100.0)


@pytest.mark.parametrize(
    ("stages", "fragment"),
    [
        ([{"trigger": "height", "trigger_value": 100}], "stages[0].trigger must be"),
        (
            [
                {},
                {"trigger": "height", "trigger_value": 100},
                {"trigger": "height", "trigger_value": 200},
            ],
            "stages[2] is out of order",
        ),
        (
            [{}, {"trigger": "time", "trigger_value": 3}, {"trigger": "time", "trigger_value": 2}],
            "must come after that of stages[1]",
        ),
        ([{}, {}], "only the first stage opens at line stretch"),
        ([{"trigger_value": 1}], "must be 0 for trigger = 'line_stretch'"),
        ([{}, {"trigger": "descent_rate"}], "must be > 0 (m/s)"),
        ([{"drag_area": 1, "diameter": 1, "drag_coefficient": 1}], "not all three"),
        ([{}, {"trigger": "disreef", "trigger_value": 1, "diameter": 2}], "leave diameter"),
        ([{}, {"trigger": "time", "trigger_value": 1, "mass": 9.0}], "take more than the UAV"),
        ([{"trigger": "parachute"}], "parachute.stages"),
        # a field of one stage is named where it is, the element in its place
        (
            [{}, {"trigger": "time", "trigger_value": 1, "drag_area": -1}],
            "parachute.stages[1].drag_area: Input should be greater than or equal to 0",
        ),
    ],
)
def test_bad_stages_are_one_line_errors(stages, fragment):
    with pytest.raises(ScenarioError) as err:
        staged(*stages)
    assert fragment in str(err.value)
    assert "\n" not in str(err.value)


def test_a_whole_scenario_rule_on_one_stage_names_that_stage_first():
    with pytest.raises(ScenarioError) as err:
        staged({}, {"trigger": "time", "trigger_value": 1, "mass": 9.0})
    assert str(err.value).startswith("parachute.stages[1].mass: the stage's canopies")
