"""The [dispersion] spec: parsing, validation (one-line errors), draws and their application."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest
from scipy import stats

from airdropsim.scenario.dispersion import (
    REFERENCE_DISPERSION,
    Normal,
    TruncNormal,
    Uniform,
    apply_draws,
    draw_sample,
    nominal_values,
    parse_distribution,
    sample_rng,
)
from airdropsim.scenario.load import (
    ScenarioError,
    example_toml,
    load_scenario,
    reference_scenario,
    validate_sample,
)
from airdropsim.scenario.schema import Scenario


def _with_dispersion(tmp_path, body: str):
    f = tmp_path / "s.toml"
    f.write_text("[dispersion]\n" + body + "\n")
    return load_scenario(f)


def test_reference_disperses_the_required_inputs():
    keys = set(Scenario().dispersion)
    for required in (
        "deployment.horizontal_speed",
        "deployment.descent_rate",
        "deployment.pitch",
        "deployment.yaw",
        "deployment.roll",
        "parachute.drag_coefficient",
        "uav.mass",
        "parachute.mass",
        "release.mechanism_delay",
        "wind.speed",
        "wind.from_heading",
    ):
        assert required in keys
    assert Scenario().release.mechanism_delay == 0.2


def test_table_and_text_forms_are_the_same(tmp_path):
    s = _with_dispersion(
        tmp_path,
        '"deployment.pitch" = { dist = "normal", mean = "nominal", sd = 2.0 }\n'
        '"wind.speed" = "truncnormal(0.5, 0, 2)"\n'
        '"wind.from_heading" = "uniform(lo=-180, hi=180)"\n'
        '"uav.inertia[1]" = "normal(0.385, 0.01)"\n'
        '"deployment.yaw" = "normal(nominal, 1)"',
    )
    assert list(s.dispersion) == [
        "deployment.pitch",
        "wind.speed",
        "wind.from_heading",
        "uav.inertia[1]",
        "deployment.yaw",
    ]  # a file's table replaces the reference spec, in its own order
    assert s.dispersion["deployment.pitch"] == Normal(sd=2.0)
    assert s.dispersion["wind.speed"] == TruncNormal(sd=0.5, lo=0.0, hi=2.0)
    assert s.dispersion["wind.from_heading"] == Uniform(lo=-180.0, hi=180.0)
    assert s.dispersion["uav.inertia[1]"] == Normal(mean=0.385, sd=0.01)
    # the nominal is the scenario's own value, not the distribution's mean
    assert nominal_values(s)["uav.inertia[1]"] == s.uav.inertia[1]


def test_example_toml_round_trips_with_the_dispersion():
    data = tomllib.loads(example_toml())
    assert "dispersion" in data
    assert Scenario.model_validate(data).dispersion == Scenario().dispersion


def test_empty_dispersion_by_override():
    assert reference_scenario(["dispersion={}"]).dispersion == {}


@pytest.mark.parametrize(
    ("body", "fragments"),
    [
        ('"deployment.pitchh" = "normal(nominal, 1)"', ["deployment.pitchh", "unknown"]),
        ('"wings.span" = "normal(1, 1)"', ["wings.span", "unknown"]),
        ('"deployment.pitch" = "normal(nominal, -1)"', ["deployment.pitch", "sd", ">= 0"]),
        (
            '"deployment.pitch" = { dist = "normal", sd = -0.5 }',
            ["deployment.pitch", "sd", ">= 0"],
        ),
        ('"wind.speed" = "uniform(3, 1)"', ["wind.speed", "lo", "below hi"]),
        ('"wind.speed" = "uniform(2, 2)"', ["wind.speed", "lo", "below hi"]),
        ('"wind.speed" = "truncnormal(1, 4, 0)"', ["wind.speed", "lo", "below hi"]),
        ('"wind.speed" = "truncnormal(-1, 0, 4)"', ["wind.speed", "sd", ">= 0"]),
        ('"wind.speed" = "gamma(1, 2)"', ["wind.speed", "unknown distribution"]),
        ('"wind.speed" = { dist = "beta", a = 1 }', ["wind.speed", "unknown distribution"]),
        ('"wind.speed" = { sd = 1 }', ["wind.speed", "dist"]),
        ('"wind.speed" = { dist = "normal", sd = 1, scale = 2 }', ["wind.speed", "scale"]),
        ('"wind.speed" = "normal(nominal, x)"', ["wind.speed", "not a number"]),
        ('"integrator.rtol" = "normal(nominal, 1e-7)"', ["integrator.rtol", "cannot"]),
        ('"parachute.apparent_mass" = "normal(1, 1)"', ["apparent_mass", "real-valued"]),
        ('"uav.inertia" = "normal(nominal, 0.01)"', ["uav.inertia", "element"]),
        ('"uav.inertia[5]" = "normal(nominal, 0.01)"', ["uav.inertia[5]", "out of range"]),
        ('"uav" = "normal(1, 1)"', ["uav", "table"]),
        ('"parachute.stages.drag_area" = "normal(1, 1)"', ["list of tables", "stages[0]"]),
        ('"parachute.stages[0].drag_area" = "normal(1, 1)"', ["stages[0]", "out of range"]),
        ('"parachute.stages[0]" = "normal(1, 1)"', ["parachute.stages[0]", "out of range"]),
        ('"uav.mass[0].x" = "normal(1, 1)"', ["uav.mass", "not a list"]),
        ('"parachute.stages[x].mass" = "normal(1, 1)"', ["not a dotted scenario key"]),
        ('"uav.inertia[01]" = "normal(1, 1)"', ["not a dotted scenario key"]),  # one text
        ('"wind.speed" = 3.0', ["wind.speed", "distribution"]),
    ],
)
def test_bad_dispersion_is_a_one_line_error_naming_the_key(tmp_path, body, fragments):
    with pytest.raises(ScenarioError) as info:
        _with_dispersion(tmp_path, body)
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith("dispersion")
    for fragment in fragments:
        assert fragment in msg, msg


def test_an_impossible_truncation_is_refused_when_a_campaign_starts(tmp_path):
    from airdropsim.analysis.montecarlo import Campaign

    s = _with_dispersion(tmp_path, '"wind.speed" = "truncnormal(0.1, 50, 60)"')
    with pytest.raises(ScenarioError) as info:
        Campaign(s)
    assert "wind.speed" in str(info.value) and "tail" in str(info.value)
    # a nominal far from the reference spec's bounds never invalidates the scenario
    windy = reference_scenario(["wind.speed=25"])
    Campaign(windy)


def test_sample_generator_is_the_spawned_child():
    seed = 12345
    children = np.random.SeedSequence(seed).spawn(10)
    for k in (0, 3, 9):
        a = sample_rng(seed, k).random(5)
        b = np.random.default_rng(children[k]).random(5)
        assert np.array_equal(a, b)


def test_draws_follow_their_distributions():
    spec = {
        "a": Normal(mean=5.0, sd=2.0),
        "b": Uniform(lo=-1.0, hi=3.0),
        "c": TruncNormal(sd=1.0, lo=0.0, hi=2.0),  # about nominal 0: a half-normal
        "d": TruncNormal(sd=0.5, lo=3.0, hi=4.0),  # right tail of the normal about 1
    }
    nominal = {"a": 0.0, "b": 0.0, "c": 0.0, "d": 1.0}
    n = 4000
    draws = [draw_sample(spec, nominal, 7, k) for k in range(n)]
    a = np.array([d["a"] for d in draws])
    b = np.array([d["b"] for d in draws])
    c = np.array([d["c"] for d in draws])
    d = np.array([d["d"] for d in draws])
    # 5 standard errors: the checks fail by chance with probability < 1e-6 each
    assert abs(a.mean() - 5.0) < 5 * 2.0 / np.sqrt(n)
    assert abs(a.std() - 2.0) < 5 * 2.0 / np.sqrt(2 * n)
    assert b.min() >= -1.0 and b.max() < 3.0
    assert abs(b.mean() - 1.0) < 5 * 4.0 / np.sqrt(12 * n)
    tc = stats.truncnorm(0.0, 2.0, loc=0.0, scale=1.0)
    assert c.min() >= 0.0 and c.max() <= 2.0
    assert abs(c.mean() - tc.mean()) < 5 * tc.std() / np.sqrt(n)
    td = stats.truncnorm((3.0 - 1.0) / 0.5, (4.0 - 1.0) / 0.5, loc=1.0, scale=0.5)
    assert d.min() >= 3.0 and d.max() <= 4.0
    assert abs(d.mean() - td.mean()) < 5 * td.std() / np.sqrt(n)
    # Kolmogorov-Smirnov against the exact distributions
    assert stats.kstest(c, tc.cdf).pvalue > 1e-4
    assert stats.kstest(d, td.cdf).pvalue > 1e-4


def test_truncnormal_inverse_cdf_matches_scipy():
    for dist, nominal in (
        (TruncNormal(sd=1.0, lo=-0.5, hi=2.0), 0.3),
        (TruncNormal(sd=0.5, lo=3.0, hi=4.0), 1.0),  # right tail: mirrored
        (TruncNormal(sd=2.0, lo=-9.0, hi=-6.0, mean=0.0), 5.0),  # left tail
    ):
        mu = nominal if dist.mean == "nominal" else dist.mean
        ref = stats.truncnorm((dist.lo - mu) / dist.sd, (dist.hi - mu) / dist.sd, mu, dist.sd)
        for u in (1e-9, 0.01, 0.3, 0.5, 0.77, 0.999):
            assert dist.ppf(u, nominal) == pytest.approx(ref.ppf(u), rel=1e-9, abs=1e-9)


def test_common_random_numbers_one_variate_per_entry():
    base = {"a": Normal(sd=1.0), "b": Normal(sd=1.0)}
    wider = {"a": Normal(sd=1.0), "b": Normal(sd=3.0)}
    more = {"a": Normal(sd=1.0), "b": Normal(sd=1.0), "c": Uniform(lo=0.0, hi=1.0)}
    nominal = {"a": 0.0, "b": 0.0, "c": 0.0}
    for k in range(20):
        d0 = draw_sample(base, nominal, 3, k)
        d1 = draw_sample(wider, nominal, 3, k)
        d2 = draw_sample(more, nominal, 3, k)
        assert d1["a"] == d0["a"] and d1["b"] == pytest.approx(3.0 * d0["b"], rel=1e-12)
        assert d2["a"] == d0["a"] and d2["b"] == d0["b"]


def test_apply_draws_writes_values_and_leaves_the_input_alone():
    s = reference_scenario()
    data = s.to_dict()
    data["dispersion"] = {}
    before = repr(data)
    out = apply_draws(data, {"deployment.pitch": 3.5, "uav.inertia[2]": 0.39})
    assert repr(data) == before
    sc = validate_sample(out)
    assert sc.deployment.pitch == 3.5
    assert sc.uav.inertia == (s.uav.inertia[0], s.uav.inertia[1], 0.39)


def test_a_draw_breaking_a_bound_is_a_one_line_scenario_error():
    data = reference_scenario().to_dict()
    data["dispersion"] = {}
    with pytest.raises(ScenarioError) as info:
        validate_sample(apply_draws(data, {"wind.speed": -0.3}))
    assert "wind.speed" in str(info.value) and "\n" not in str(info.value)


def test_reference_spec_entries_parse_from_their_text():
    for dist in REFERENCE_DISPERSION.values():
        assert parse_distribution(dist.to_text()) == dist


def test_independent_gives_every_sample_its_own_turbulence_seed():
    s = reference_scenario()
    assert s.dispersion["wind.turbulence_seed"] == parse_distribution("independent()")
    nominal = nominal_values(s)
    seeds = [draw_sample(s.dispersion, nominal, 3, k)["wind.turbulence_seed"] for k in range(50)]
    assert all(isinstance(v, int) and 0 <= v < 2**53 for v in seeds)
    assert len(set(seeds)) == 50  # 50 draws from 2**53: a clash has probability ~1e-13
    again = draw_sample(s.dispersion, nominal, 3, 7)["wind.turbulence_seed"]
    assert again == seeds[7]  # (seed, index) fixes it
    # the entry is the last of the spec: the earlier entries' draws do not see it
    spec = dict(s.dispersion)
    del spec["wind.turbulence_seed"]
    short = draw_sample(spec, nominal, 3, 7)
    full = draw_sample(s.dispersion, nominal, 3, 7)
    assert all(short[k] == full[k] for k in short)
    data = s.to_dict()
    data["dispersion"] = {}
    sc = validate_sample(apply_draws(data, full))
    assert sc.wind.turbulence_seed == full["wind.turbulence_seed"]


@pytest.mark.parametrize(
    ("body", "fragment"),
    [
        ('"uav.mass" = "independent()"', "integer *_seed key"),
        ('"wind.turbulence_seed" = "normal(nominal, 1)"', "a seed takes independent()"),
        ('"wind.turbulence_seed" = "independent(3)"', "too many arguments"),
    ],
)
def test_independent_only_for_seed_keys(tmp_path, body, fragment):
    with pytest.raises(ScenarioError) as info:
        _with_dispersion(tmp_path, body)
    assert fragment in str(info.value) and "\n" not in str(info.value)
