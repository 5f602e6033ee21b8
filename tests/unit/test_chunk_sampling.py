"""A chunk of samples at once (scenario/sampling.py): the same draws, the same scenarios
and the same one-line invalid-draw reasons as drawing and validating each sample alone."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.special import ndtr, ndtri

from airdropsim.scenario.dispersion import (
    CircNormal,
    Independent,
    Normal,
    TruncNormal,
    Uniform,
    apply_draws,
    draw_chunk,
    draw_sample,
    draws_of,
    sample_rng,
)
from airdropsim.scenario.load import ScenarioError, reference_scenario, validate_sample
from airdropsim.scenario.sampling import ChunkSampler

_U_MIN = 2.0**-54


def _scalar_ppf(dist, u: float, nominal: float) -> float:
    """The per-sample formulas of each distribution, on Python floats (the reference)."""
    mu = nominal if getattr(dist, "mean", "nominal") == "nominal" else float(dist.mean)
    if isinstance(dist, Normal):
        return mu + dist.sd * float(ndtri(u))
    if isinstance(dist, Uniform):
        return dist.lo + (dist.hi - dist.lo) * u
    if isinstance(dist, CircNormal):
        return (mu + dist.sd * float(ndtri(u)) + 180.0) % 360.0 - 180.0
    if isinstance(dist, Independent):
        return float(int(u * 2.0**53))
    if dist.sd == 0.0:
        return mu
    a, b = (dist.lo - mu) / dist.sd, (dist.hi - mu) / dist.sd
    mirrored = a > 0
    if mirrored:
        a, b, u = -b, -a, 1.0 - u
    fa, fb = float(ndtr(a)), float(ndtr(b))
    z = min(max(float(ndtri(fa + u * (fb - fa))), a), b)
    return min(max(mu + dist.sd * (-z if mirrored else z), dist.lo), dist.hi)


SPEC = {
    "normal": Normal(sd=2.0),
    "normal_mean": Normal(mean=-3.0, sd=0.0),
    "uniform": Uniform(lo=-180.0, hi=180.0),
    "trunc": TruncNormal(sd=0.5, lo=0.0, hi=60.0),  # left edge at the nominal
    "trunc_right": TruncNormal(sd=0.5, lo=3.0, hi=4.0),  # mirrored into the left tail
    "trunc_zero": TruncNormal(sd=0.0, lo=0.0, hi=1.0),
    "circ": CircNormal(sd=170.0),  # wraps often
    "seed": Independent(),
}
NOMINAL = dict.fromkeys(SPEC, 0.5) | {"trunc": 0.0, "circ": 179.0}


def test_chunk_draws_are_bit_identical_to_each_samples_scalar_formulas():
    draws = draw_chunk(SPEC, NOMINAL, 11, range(3000))
    for k in range(3000):
        u = np.maximum(sample_rng(11, k).random(len(SPEC)), _U_MIN)
        expected = [_scalar_ppf(d, float(u[j]), NOMINAL[key]) for j, (key, d) in
                    enumerate(SPEC.items())]  # fmt: skip
        # exact: samples.csv holds these values and must stay byte-identical
        assert draws[k].tolist() == expected, k
        assert [math.copysign(1, v) for v in draws[k]] == [math.copysign(1, v) for v in expected]


def test_a_samples_draws_do_not_depend_on_its_chunk():
    whole = draw_chunk(SPEC, NOMINAL, 5, range(0, 100))
    assert np.array_equal(whole[40:], draw_chunk(SPEC, NOMINAL, 5, range(40, 100)))
    one = draw_sample(SPEC, NOMINAL, 5, 57)
    assert one == draws_of(SPEC, whole[57])
    assert isinstance(one["seed"], int)


def _full_path(sampler: ChunkSampler, row) -> tuple[object, str]:
    """Sample validated as a whole scenario (what every sample went through before)."""
    try:
        return validate_sample(apply_draws(sampler.data, draws_of(sampler.spec, row))), ""
    except ScenarioError as err:
        return None, str(err)


def _agree(overrides: list[str], n: int = 400) -> list[str]:
    """Every sample's scenario and reason equal to the full path's; returns the reasons."""
    sampler = ChunkSampler(reference_scenario(overrides))
    assert not sampler.full  # the fast path is followed for these specs
    draws = sampler.draw(3, range(n))
    scenarios, reasons = sampler.scenarios(draws)
    for row, sc, reason in zip(draws, scenarios, reasons, strict=True):
        ref, ref_reason = _full_path(sampler, row)
        assert reason == ref_reason
        assert (sc is None) == (ref is None)
        if sc is not None:
            assert sc == ref and sc.to_dict() == ref.to_dict()
    return reasons


def test_reference_samples_are_the_fully_validated_scenarios():
    reasons = _agree([], n=200)
    assert not any(reasons)  # the reference spec draws valid samples only


# One spec per kind of rule: a field bound (gt, ge, lt, le), a field validator of a
# dispersed tuple element, a table's model validator, the whole scenario's.  Each
# spec's draws break its rule for some samples and keep it for others (checked), so
# both sides of the rule are compared with full validation.
RULES = {
    "gt": ('"uav.mass" = "normal(0.05, 0.2)"', "uav.mass: Input should be greater than 0"),
    "ge": ('"wind.speed" = "normal(0.0, 1.0)"', "greater than or equal to 0"),
    "lt": ('"parachute.trim_angle" = "uniform(40, 80)"', "less than 60"),
    "le": ('"deployment.pitch" = "normal(80, 10)"', "less than or equal to 90"),
    "tuple field validator": ('"uav.inertia[0]" = "uniform(0.5, 1.0)"', "triangle"),
    "table rule": ('"release.descent_rate_min" = "normal(nominal, 10)"', "must be below"),
    "table rule (bearing)": ('"bearing.inertia_axial" = "uniform(1e-6, 4e-5)"', "triangle"),
    "nested table rule": ('"flight.control.alpha_max" = "uniform(5, 25)"', "alpha_stall"),
    "wind rule": ('"wind.roughness_length" = "uniform(1, 8)"', "reference_height"),
    "scenario rule": ('"parachute.diameter" = "uniform(0.05, 0.2)"', "cannot decelerate"),
}


@pytest.mark.parametrize("rule", list(RULES))
def test_invalid_draw_reasons_are_those_of_full_validation(rule):
    entry, fragment = RULES[rule]
    # a 5 m wind reference height: the roughness length's own bound (10 m) is above it
    reasons = _agree(["wind.reference_height=5.0", f"dispersion={{{entry}}}"])
    broken = [r for r in reasons if r]
    assert broken and len(broken) < len(reasons)  # both sides of the rule were drawn
    assert any(fragment in r for r in broken), broken[:3]  # this rule was broken
    assert not any("\n" in r for r in broken)


def test_two_broken_keys_give_the_same_joined_reason():
    spec = '"wind.speed" = "normal(0.0, 1.0)", "deployment.pitch" = "normal(80, 10)"'
    reasons = _agree([f"dispersion={{{spec}}}"])
    assert any("; " in r for r in reasons)  # both bounds broken at once in some samples


# Staged canopies: a field of one table in the ``parachute.stages`` list.  The list's
# own rule (stages in trigger order) sees the dispersed element, and each sample's other
# stages are the base's.
STAGES = (
    'parachute.stages=[{name="reefed", drag_area=0.3}, '
    '{name="early", trigger="time", trigger_value=2.0, drag_area=0.4}, '
    '{name="full", trigger="time", trigger_value=2.5, drag_area=0.6676}]'
)
STAGE_RULES = {
    "stage field bound": (
        '"parachute.stages[1].drag_area" = "normal(0.1, 0.2)"',
        "parachute.stages[1].drag_area: Input should be greater than or equal to 0",
    ),
    "list rule (order)": (
        '"parachute.stages[2].trigger_value" = "normal(nominal, 0.5)"',
        "parachute.stages: stages[2] is out of order",
    ),
}


@pytest.mark.parametrize("rule", list(STAGE_RULES))
def test_a_dispersed_stage_breaks_its_rules_as_full_validation_says(rule):
    entry, fragment = STAGE_RULES[rule]
    reasons = _agree([STAGES, f"dispersion={{{entry}}}"])
    broken = [r for r in reasons if r]
    assert broken and len(broken) < len(reasons)  # both sides of the rule were drawn
    assert any(fragment in r for r in broken), broken[:3]


def test_the_fast_path_runs_the_stage_list_rule_itself():
    """A sample whose third stage fires before the second is refused by the fast path's
    own build (the list's field validator), not only by the full validation after it."""
    entry = STAGE_RULES["list rule (order)"][0]
    sampler = ChunkSampler(reference_scenario([STAGES, f"dispersion={{{entry}}}"]))
    draws = sampler.draw(3, range(100))
    early = draws[draws[:, 0] <= 2.0]
    assert len(early) and sampler.within_bounds(early).all()
    for row in early:
        with pytest.raises(ValueError, match="out of order"):
            sampler._build(row)


def test_each_stage_sample_carries_its_draws_and_shares_the_rest():
    spec = (
        '"parachute.stages[1].drag_area" = "normal(nominal, 0.02)", "uav.mass" = "normal(sd=0.1)"'
    )
    sampler = ChunkSampler(reference_scenario([STAGES, f"dispersion={{{spec}}}"]))
    draws = sampler.draw(7, range(50))
    scenarios, reasons = sampler.scenarios(draws)
    assert not any(reasons)
    base = sampler.base.parachute.stages
    for row, sc in zip(draws, scenarios, strict=True):
        stages = sc.parachute.stages
        assert stages[1].drag_area == row[0] and sc.uav.mass == row[1]
        assert stages[0] is base[0] and stages[2] is base[2]  # untouched tables shared
        assert stages[1].trigger_value == base[1].trigger_value
