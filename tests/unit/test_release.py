"""Unit tests of airdropsim.analysis.release on signals with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from airdropsim.analysis.release import (
    CRITERIA,
    ReleaseCriteria,
    criteria_margins,
    criteria_mask,
    find_release,
)

DT = 0.1


def grid(t_end=10.0, dt=DT):
    """Uniform time grid 0, dt, ..., t_end, s."""
    return np.arange(round(t_end / dt) + 1) * dt


def calm(t):
    """Signals that satisfy every default criterion with room to spare."""
    n = t.size
    return {
        "pitch_deviation_deg": np.full(n, 1.0),
        "vx": np.full(n, 0.5),
        "vz": np.full(n, 0.2),
        "descent_rate": np.full(n, 15.0),
    }


def release(t, signals, criteria=None):
    return find_release(
        t,
        signals["pitch_deviation_deg"],
        signals["vx"],
        signals["vz"],
        signals["descent_rate"],
        criteria,
    )


# --------------------------------------------------------------------------- criteria


def test_criteria_defaults_are_the_papers():
    c = ReleaseCriteria()
    assert (c.pitch_max_deg, c.along_track_speed_max, c.cross_track_speed_max) == (5, 3, 1)
    assert (c.descent_rate_min, c.descent_rate_max, c.dwell_s) == (10, 20, 0)


@pytest.mark.parametrize(
    "field",
    [
        "pitch_max_deg",
        "along_track_speed_max",
        "cross_track_speed_max",
        "descent_rate_min",
        "descent_rate_max",
        "dwell_s",
    ],
)
def test_criteria_reject_negative_and_non_finite(field):
    with pytest.raises(ValueError, match=rf"{field} must be non-negative"):
        ReleaseCriteria(**{field: -1.0})
    with pytest.raises(ValueError, match=rf"{field} must be finite"):
        ReleaseCriteria(**{field: math.nan})
    with pytest.raises(ValueError, match=rf"{field} must be finite"):
        ReleaseCriteria(**{field: math.inf})


def test_criteria_reject_zero_pitch_limit():
    with pytest.raises(ValueError, match="pitch_max_deg must be positive"):
        ReleaseCriteria(pitch_max_deg=0.0)


@pytest.mark.parametrize(("lo", "hi"), [(20.0, 10.0), (15.0, 15.0)])
def test_criteria_reject_inverted_descent_band(lo, hi):
    with pytest.raises(ValueError, match="descent_rate_min must be less than descent_rate_max"):
        ReleaseCriteria(descent_rate_min=lo, descent_rate_max=hi)


# --------------------------------------------------------------------------- masks


def test_mask_boundaries_strict_and_inclusive():
    pitch = np.array([5.0, -4.999, 0.0, 0.0, 0.0, 0.0])
    vx = np.array([0.0, 0.0, 3.0, -10.0, 0.0, 0.0])
    vz = np.array([0.0, 0.0, 0.0, -1.0, 1.0001, 0.0])
    descent = np.array([15.0, 15.0, 15.0, 10.0, 20.0, 20.0001])
    masks = criteria_mask(pitch, vx, vz, descent)
    assert tuple(masks) == CRITERIA
    np.testing.assert_array_equal(masks["pitch"], [0, 1, 1, 1, 1, 1])  # strict
    np.testing.assert_array_equal(masks["along_track_speed"], [1, 1, 0, 1, 1, 1])  # strict
    np.testing.assert_array_equal(masks["cross_track_speed"], [1, 1, 1, 1, 0, 1])  # inclusive
    np.testing.assert_array_equal(masks["descent_rate_min"], [1, 1, 1, 1, 1, 1])  # inclusive
    np.testing.assert_array_equal(masks["descent_rate_max"], [1, 1, 1, 1, 1, 0])  # inclusive


def test_margins_sign_agrees_with_masks():
    rng = np.random.default_rng(1)
    n = 200
    args = (
        rng.uniform(-8, 8, n),
        rng.uniform(-2, 6, n),
        rng.uniform(-2, 2, n),
        rng.uniform(5, 25, n),
    )
    masks = criteria_mask(*args)
    margins = criteria_margins(*args)
    for name in ("pitch", "along_track_speed"):
        np.testing.assert_array_equal(masks[name], margins[name] > 0)
    for name in ("cross_track_speed", "descent_rate_min", "descent_rate_max"):
        np.testing.assert_array_equal(masks[name], margins[name] >= 0)


def test_mask_length_mismatch_rejected():
    with pytest.raises(ValueError, match="vz"):
        criteria_mask(np.zeros(3), np.zeros(3), np.zeros(2), np.zeros(3))


# --------------------------------------------------------------------------- detection


def test_release_of_monotone_decays_is_the_latest_crossing():
    # Each signal crosses its threshold once, at a known time; the release is the
    # first sample after the latest crossing, here the along-track speed.
    dt = 0.01
    t = np.arange(0.0, 20.0, dt)
    pitch = 20.0 * np.exp(-t)  # |theta| < 5 for t > ln 4
    vx = 40.0 * np.exp(-t / 2.0)  # vx < 3 for t > 2 ln(40 / 3)
    vz = -3.0 * np.exp(-t)  # |vz| <= 1 for t >= ln 3
    descent = 12.0 + 28.0 * np.exp(-t / 1.5)  # <= 20 for t >= 1.5 ln(28 / 8)
    crossings = [math.log(4.0), 2 * math.log(40 / 3), math.log(3.0), 1.5 * math.log(3.5)]
    t_star = max(crossings)
    result = find_release(t, pitch, vx, vz, descent)
    assert result.found
    assert result.failures == () and result.reason == ""
    assert t_star < result.t <= t_star + dt
    assert result.dwell_start_index == result.index
    assert result.t == t[result.index]


def test_release_resolves_to_first_sample_where_all_hold():
    t = grid()
    s = calm(t)
    s["vx"] = np.where(t < 4.05, 5.0, 0.5)
    s["descent_rate"] = np.where(t < 3.0, 30.0, 15.0)
    result = release(t, s)
    assert result.index == 41


def test_release_found_at_first_sample():
    t = grid()
    result = release(t, calm(t))
    assert result.found and result.index == 0 and result.t == 0.0


def test_single_sample_record():
    result = find_release([0.0], [0.0], [0.0], [0.0], [15.0])
    assert result.found and result.index == 0


# --------------------------------------------------------------------------- dwell


def test_flicker_shorter_than_dwell_does_not_trigger():
    t = grid()
    s = calm(t)
    vx = np.full(t.size, 6.0)
    vx[20:24] = 0.5  # holds 0.3 s (t = 2.0 ... 2.3)
    vx[40:45] = 0.5  # holds 0.4 s
    vx[60:] = 0.5  # holds from t = 6 to the end
    s["vx"] = vx

    undwelled = release(t, s)
    assert undwelled.index == 20

    result = release(t, s, ReleaseCriteria(dwell_s=0.5))
    assert result.found
    assert result.dwell_start_index == 60
    assert result.index == 65  # the end of the dwell: criteria verified for 0.5 s
    assert result.t - result.dwell_start_t == pytest.approx(0.5)


def test_dwell_exactly_met_despite_round_off():
    t = grid()
    # Find a window of three 0.1 s steps whose floating-point length is below 0.3.
    start = next(i for i in range(t.size - 3) if t[i + 3] - t[i] < 0.3)
    s = calm(t)
    vx = np.full(t.size, 6.0)
    vx[start : start + 4] = 0.5
    s["vx"] = vx
    result = release(t, s, ReleaseCriteria(dwell_s=0.3))
    assert result.found
    assert (result.dwell_start_index, result.index) == (start, start + 3)


def test_dwell_never_met_reports_longest_interval():
    t = grid()
    s = calm(t)
    vx = np.full(t.size, 6.0)
    vx[20:24] = 0.5  # 0.3 s
    vx[98:] = 0.5  # 0.2 s, cut by the end of the record
    s["vx"] = vx
    result = release(t, s, ReleaseCriteria(dwell_s=1.0))
    assert not result.found
    assert result.index is None and math.isnan(result.t) and math.isnan(result.dwell_start_t)
    (failure,) = result.failures
    assert failure.name == "dwell"
    assert failure.value == pytest.approx(0.3)
    assert failure.margin == pytest.approx(-0.7)
    assert failure.t == pytest.approx(2.0)
    assert failure.message == (
        "dwell: all criteria held together for at most 0.3 s (from t = 2 s), "
        "shorter than the 1 s dwell by 0.7 s"
    )
    assert result.reason == failure.message


# --------------------------------------------------------------------------- failures


def test_failure_descent_rate_max_closest_approach():
    t = grid()
    s = calm(t)
    s["descent_rate"] = np.maximum(23.4, 40.0 - 2.0 * t)
    result = release(t, s)
    assert not result.found
    (failure,) = result.failures
    assert failure.name == "descent_rate_max"
    assert failure.message == (
        "descent_rate_max: closest approach 23.4 m/s, exceeds 20 m/s by 3.4 m/s"
    )
    assert failure.margin == pytest.approx(-3.4)
    assert failure.value == pytest.approx(23.4)
    assert failure.limit == 20.0
    assert failure.t == pytest.approx(8.3)  # first sample at which 40 - 2 t <= 23.4
    assert result.reason == "criteria never satisfied at any sample: descent_rate_max"
    assert result.least_overlap is None


@pytest.mark.parametrize(
    ("key", "values", "name", "message", "margin"),
    [
        (
            "pitch_deviation_deg",
            lambda t: -(6.1 + t),
            "pitch",
            "pitch: closest approach 6.1 deg, exceeds 5 deg by 1.1 deg",
            -1.1,
        ),
        (
            "vx",
            lambda t: 4.2 + t,
            "along_track_speed",
            "along_track_speed: closest approach 4.2 m/s, exceeds 3 m/s by 1.2 m/s",
            -1.2,
        ),
        (
            "vz",
            lambda t: -1.5 - t,
            "cross_track_speed",
            "cross_track_speed: closest approach 1.5 m/s, exceeds 1 m/s by 0.5 m/s",
            -0.5,
        ),
        (
            "descent_rate",
            lambda t: 8.0 - t,
            "descent_rate_min",
            "descent_rate_min: closest approach 8 m/s, below 10 m/s by 2 m/s",
            -2.0,
        ),
        (
            "pitch_deviation_deg",
            lambda t: 5.0 + t,
            "pitch",
            "pitch: closest approach 5 deg, reaches but is not below the strict 5 deg limit",
            0.0,
        ),
    ],
)
def test_failure_message_names_criterion_and_margin(key, values, name, message, margin):
    t = grid()
    s = calm(t)
    s[key] = values(t)
    result = release(t, s)
    assert not result.found
    (failure,) = result.failures
    assert failure.name == name
    assert failure.message == message
    assert failure.margin == pytest.approx(margin, abs=1e-12)
    assert failure.t == 0.0


def test_several_criteria_never_satisfied_are_all_reported_in_order():
    t = grid()
    s = calm(t)
    s["descent_rate"] = np.full(t.size, 30.0)
    s["pitch_deviation_deg"] = np.full(t.size, 7.0)
    result = release(t, s)
    assert [f.name for f in result.failures] == ["pitch", "descent_rate_max"]
    assert result.reason == "criteria never satisfied at any sample: pitch, descent_rate_max"


def test_each_criterion_holds_sometime_but_never_together():
    # Pitch is calm only early (t < 3 s), while the descent is still too fast (until
    # t = 5 s): pitch coincides least with the others.
    t = grid()
    s = calm(t)
    s["pitch_deviation_deg"] = np.where(t < 3.0, 0.0, 10.0)
    s["descent_rate"] = np.where(t < 5.0, 25.0, 15.0)
    result = release(t, s)
    assert not result.found
    assert result.least_overlap == "pitch"
    # The first sample where the most criteria (4 of 5) hold is t = 0, where only the
    # descent rate is out, by 5 m/s.
    (failure,) = result.failures
    assert failure.name == "descent_rate_max"
    assert failure.t == 0.0
    assert failure.margin == pytest.approx(-5.0)
    assert failure.message == "descent_rate_max: 25 m/s at t = 0 s, exceeds 20 m/s by 5 m/s"
    assert result.reason.startswith(
        "each criterion holds at some sample but never all at once; pitch overlaps least"
    )
    assert "where 4 of 5 criteria hold" in result.reason


def test_least_overlapping_criterion_is_listed_first():
    # Pitch holds only briefly, exactly while the descent rate is out of band.
    t = grid()
    s = calm(t)
    s["pitch_deviation_deg"] = np.where((t > 7.95) & (t < 8.25), 0.0, 9.0)
    s["descent_rate"] = np.where((t > 6.95) & (t < 9.05), 25.0, 15.0)
    result = release(t, s)
    assert result.least_overlap == "pitch"
    assert result.failures[0].name == "pitch"
    assert result.failures[0].margin == pytest.approx(-4.0)


# --------------------------------------------------------------------------- bad input


def test_non_monotonic_t_rejected():
    t = grid()
    t[10] = t[9] - 0.01
    with pytest.raises(ValueError, match="strictly increasing"):
        release(t, calm(t))


@pytest.mark.parametrize("key", ["pitch_deviation_deg", "vx", "vz", "descent_rate"])
def test_length_mismatch_rejected(key):
    t = grid()
    s = calm(t)
    s[key] = s[key][:-1]
    with pytest.raises(ValueError, match=key):
        release(t, s)


def test_empty_and_non_finite_rejected():
    with pytest.raises(ValueError, match="at least 1 samples"):
        find_release([], [], [], [], [])
    t = grid()
    s = calm(t)
    s["vz"][3] = np.nan
    with pytest.raises(ValueError, match="vz contains non-finite"):
        release(t, s)


def test_bad_criteria_type_of_error_is_value_error():
    with pytest.raises(ValueError):
        release(grid(), calm(grid()), ReleaseCriteria(dwell_s=-0.1))


# --------------------------------------------------------------------------- property


@st.composite
def records(draw):
    n = draw(st.integers(min_value=1, max_value=40))
    steps = draw(st.lists(st.sampled_from([0.05, 0.1, 0.25, 0.3]), min_size=n - 1, max_size=n - 1))
    t = np.concatenate(([0.0], np.cumsum(steps)))

    def column(lo, hi):
        return np.array(draw(st.lists(st.floats(lo, hi), min_size=n, max_size=n)))

    pitch = column(-6.0, 6.0)
    vx = column(-1.0, 4.0)
    vz = column(-1.2, 1.2)
    descent = column(8.0, 22.0)
    dwell = draw(st.sampled_from([0.0, 0.25, 0.3, 0.5, 1.0]))
    return t, pitch, vx, vz, descent, ReleaseCriteria(dwell_s=dwell)


def brute_force_release(t, ok, dwell):
    """Earliest j whose run of all-criteria samples started at s with t[j] - t[s] >= dwell."""
    start = None
    for j, good in enumerate(ok):
        if not good:
            start = None
            continue
        if start is None:
            start = j
        tol = 1e-9 * max(1.0, abs(t[start]), dwell)
        if t[j] - t[start] >= dwell - tol:
            return start, j
    return None


@settings(max_examples=300, deadline=None)
@given(records())
def test_property_release_is_earliest_verified_dwell(record):
    t, pitch, vx, vz, descent, crit = record
    result = find_release(t, pitch, vx, vz, descent, crit)
    masks = criteria_mask(pitch, vx, vz, descent, crit)
    ok = np.logical_and.reduce(list(masks.values()))
    expected = brute_force_release(t, ok, crit.dwell_s)
    if expected is None:
        assert not result.found
        assert result.failures
        assert result.reason
    else:
        assert result.found
        assert (result.dwell_start_index, result.index) == expected
        assert ok[result.dwell_start_index : result.index + 1].all()
