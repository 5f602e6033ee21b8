"""The mission tables of the scenario (``scenario/mission.py``): documented and valid."""

from __future__ import annotations

import tomllib

import pytest

from airdropsim.scenario.load import ScenarioError, example_toml, reference_scenario
from airdropsim.scenario.mission import Inflation, Mission, Site
from airdropsim.scenario.schema import Scenario


@pytest.mark.parametrize("table", [Inflation, Mission, Site])
def test_every_mission_field_has_unit_and_description(table):
    for name, field in table.model_fields.items():
        assert field.description, f"{table.__name__}.{name} has no description"
        assert "unit" in (field.json_schema_extra or {}), f"{table.__name__}.{name} has no unit"


def test_example_toml_carries_the_mission_tables():
    text = example_toml()
    for table in ("[inflation]", "[mission]", "[site]"):
        assert table in text
    assert Scenario.model_validate(tomllib.loads(text)) == Scenario()


@pytest.mark.parametrize(
    ("override", "fragment"),
    [
        ("inflation.fill_time=-1", "inflation.fill_time"),
        ("inflation.growth_exponent=0.1", "inflation.growth_exponent"),
        ('inflation.model="lsdyna"', "inflation.model"),
        ('mission.end_point="orbit"', "mission.end_point"),
        ("site.latitude=95", "site.latitude"),
        ("mission.colour=1", "unknown key"),
    ],
)
def test_bad_mission_input_is_one_line(override, fragment):
    with pytest.raises(ScenarioError) as err:
        reference_scenario([override])
    assert fragment in str(err.value) and "\n" not in str(err.value)
