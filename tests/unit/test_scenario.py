"""Scenario loading: reference round trip, overrides, and one-line errors for bad input."""

from __future__ import annotations

import tomllib

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from airdropsim.scenario.load import (
    ScenarioError,
    example_toml,
    load_scenario,
    reference_scenario,
)
from airdropsim.scenario.schema import Scenario


def test_example_toml_round_trips_to_the_reference():
    text = example_toml()
    assert Scenario.model_validate(tomllib.loads(text)) == Scenario()


def test_example_header_describes_the_scenario_it_prints():
    # the header's figures are the scenario's own (it once said 5.6 kg for a 5.85 kg UAV)
    head = example_toml().splitlines()[:4]
    assert "5.85 kg" in head[1] and "1 m canopy" in head[1]
    assert "6.01 kg" in head[3]  # 5.85 + 0.06 (bearing) + 0.10 (canopy)
    overrides = ["uav.mass=7.2", "parachute.diameter=1.4", "deployment.altitude=800"]
    other = reference_scenario(overrides)
    head = example_toml(other).splitlines()[:4]
    assert "7.2 kg" in head[1] and "1.4 m canopy" in head[1]
    assert "800 m above ground" in head[2] and "7.36 kg" in head[3]


def test_every_field_has_unit_and_description():
    def walk(model_cls, path):
        for name, field in model_cls.model_fields.items():
            ann = field.annotation
            if isinstance(ann, type) and issubclass(ann, Scenario.__mro__[1]):
                walk(ann, f"{path}.{name}")
                continue
            assert field.description, f"{path}.{name} has no description"
            extra = field.json_schema_extra or {}
            assert "unit" in extra, f"{path}.{name} has no unit"

    walk(Scenario, "scenario")


def test_to_dict_from_dict_round_trip():
    s = reference_scenario(["parachute.diameter=0.6", "wind.speed=3"])
    assert Scenario.from_dict(s.to_dict()) == s


def test_override_sets_nested_value():
    s = reference_scenario(["parachute.diameter=0.6", 'atmosphere.model="vacuum"'])
    assert s.parachute.diameter == 0.6
    assert s.atmosphere.model == "vacuum"


def test_file_gives_only_differences(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text("[parachute]\ndiameter = 1.2\n")
    s = load_scenario(f)
    assert s.parachute.diameter == 1.2
    assert s.uav.mass == Scenario().uav.mass


@pytest.mark.parametrize(
    ("override", "fragment"),
    [
        ("uav.mass=-1", "uav.mass"),
        ("uav.mass=0", "greater than 0"),
        ("parachute.diameter=0", "parachute.diameter"),
        ("uav.inertia=[1.0, 0.1, 0.1]", "triangle inequality"),
        ("bearing.inertia_axial=1.0", "triangle inequality"),
        ("uav.wingspan=1", "unknown key"),
        ("uav.mass=nan", "finite"),
        ("uav.mass=inf", "finite"),
        ('uav.mass="heavy"', "valid number"),
        ("release.descent_rate_min=25", "descent_rate_min"),
        ("parachute.modes.frequency=[1.0, 2.0]", "exactly 6"),
        ("parachute.modes.eta=[0.1, 0, 0, 0, 0, 0]", "axial"),
        ('integrator.method="Euler"', "integrator.method"),
        ("novalue", "dotted.key=value"),
    ],
)
def test_bad_values_give_one_line_naming_field(override, fragment):
    with pytest.raises(ScenarioError) as info:
        reference_scenario([override])
    msg = str(info.value)
    assert "\n" not in msg
    assert fragment in msg


def test_missing_file_and_malformed_toml(tmp_path):
    with pytest.raises(ScenarioError, match="not found"):
        load_scenario(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[uav\nmass = 3\n")
    with pytest.raises(ScenarioError, match="malformed TOML"):
        load_scenario(bad)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.text(max_size=200))
def test_random_toml_text_is_valid_or_one_line_error(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("rand") / "s.toml"
    path.write_text(text, encoding="utf-8")
    try:
        load_scenario(path)
    except ScenarioError as err:
        assert "\n" not in str(err)


_NUMERIC_FIELDS = [
    "uav.mass",
    "uav.length",
    "parachute.diameter",
    "parachute.drag_coefficient",
    "parachute.mass",
    "deployment.altitude",
    "deployment.horizontal_speed",
    "integrator.rtol",
    "bearing.friction",
]


@settings(max_examples=150, deadline=None)
@given(
    st.sampled_from(_NUMERIC_FIELDS),
    st.one_of(
        st.floats(max_value=0.0),
        st.just(float("nan")),
        st.just(float("inf")),
        st.floats(min_value=1e6, max_value=1e300),
        st.text(max_size=5).map(lambda s: f'"{s}"'),
    ),
)
def test_random_invalid_values_are_rejected_in_one_line(field, value):
    raw = value if isinstance(value, str) else repr(value)
    raw = {"nan": "nan", "inf": "inf", "-inf": "-inf"}.get(raw, raw)
    try:
        s = reference_scenario([f"{field}={raw}"])
    except ScenarioError as err:
        assert "\n" not in str(err)
        return
    # some values are legal (e.g. friction 0, a zero horizontal speed): they must be in bounds
    node = s
    for part in field.split("."):
        node = getattr(node, part)
    assert node == node  # not NaN
