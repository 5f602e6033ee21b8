"""Unit tests of airdropsim.analysis.stabilization on signals with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from airdropsim.analysis.stabilization import (
    Stabilization,
    StabilizationCriteria,
    find_stabilization,
    point_at,
    steady_value,
)


def last_time_at_or_above(f, level, t0, t1, n=400_001):
    """Last time in [t0, t1] at which |f(t)| >= level, by a dense grid and brentq."""
    grid = np.linspace(t0, t1, n)
    above = np.abs(f(grid)) >= level
    assert above.any() and not above[-1]
    i = int(np.flatnonzero(above)[-1])
    return brentq(lambda s: abs(f(s)) - level, grid[i], grid[i + 1], xtol=1e-13)


def damped(amplitude, tau, omega):
    """Damped oscillation theta(t) = A exp(-t/tau) cos(omega t) and its derivative, deg."""

    def theta(t):
        return amplitude * np.exp(-t / tau) * np.cos(omega * t)

    def theta_dot(t):
        return amplitude * np.exp(-t / tau) * (-np.cos(omega * t) / tau - omega * np.sin(omega * t))

    return theta, theta_dot


# --------------------------------------------------------------------------- criteria


def test_criteria_defaults():
    c = StabilizationCriteria()
    assert (c.pitch_band_deg, c.rate_limit_deg_s) == (5.0, 10.0)
    assert (c.descent_rate_tolerance, c.steady_window_s) == (0.05, 3.0)


def test_criteria_are_frozen():
    c = StabilizationCriteria()
    with pytest.raises(AttributeError):
        c.pitch_band_deg = 3.0  # type: ignore[misc]


@pytest.mark.parametrize(
    "field",
    ["pitch_band_deg", "rate_limit_deg_s", "descent_rate_tolerance", "steady_window_s"],
)
@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf])
def test_criteria_reject_non_positive_or_non_finite(field, value):
    with pytest.raises(ValueError, match=rf"{field} must be positive and finite"):
        StabilizationCriteria(**{field: value})


# --------------------------------------------------------------------------- steady value


def test_steady_value_of_constant():
    t = np.linspace(0.0, 10.0, 101)
    assert steady_value(t, np.full_like(t, 7.5), 3.0) == pytest.approx(7.5)


def test_steady_value_of_linear_signal_window_off_the_grid():
    # Mean of a + b t over [T - w, T] is a + b (T - w / 2), exact for the trapezoid rule
    # with the interpolated window start.
    t = np.arange(0.0, 10.01, 0.3)
    signal = 2.0 + 0.5 * t
    window = 2.45
    expected = 2.0 + 0.5 * (t[-1] - window / 2)
    assert steady_value(t, signal, window) == pytest.approx(expected, rel=1e-12)


def test_steady_value_is_time_weighted_on_non_uniform_grid():
    t = np.array([0.0, 1.0, 1.1, 1.2, 4.0])
    signal = t.copy()  # linear: the time mean over the whole record is the midpoint value
    assert steady_value(t, signal, 10.0) == pytest.approx(2.0)


def test_steady_value_window_longer_than_record_averages_everything():
    t = np.linspace(0.0, 2.0, 21)
    signal = np.where(t < 1.0, 0.0, 1.0)
    assert steady_value(t, signal, 100.0) == pytest.approx(np.trapezoid(signal, t) / 2.0, rel=1e-12)


def test_steady_value_ignores_early_transient():
    t = np.linspace(0.0, 30.0, 3001)
    signal = 12.0 + 28.0 * np.exp(-t / 1.5)
    assert steady_value(t, signal, 3.0) == pytest.approx(12.0, abs=1e-6)


@pytest.mark.parametrize("window", [0.0, -1.0, math.nan])
def test_steady_value_rejects_bad_window(window):
    t = np.linspace(0.0, 1.0, 11)
    with pytest.raises(ValueError, match="window_s"):
        steady_value(t, t, window)


# --------------------------------------------------------------------------- detection


@pytest.mark.parametrize(
    ("amplitude", "tau", "omega", "dt"),
    [
        (30.0, 2.0, 2.0 * np.pi * 0.7, 0.01),
        (45.0, 1.3, 3.1, 0.0137),
        (12.0, 4.0, 1.7, 0.05),
    ],
)
def test_damped_pitch_oscillation_last_crossing(amplitude, tau, omega, dt):
    theta, _ = damped(amplitude, tau, omega)
    t = np.arange(0.0, 30.0, dt)
    n = t.size
    result = find_stabilization(t, theta(t), np.zeros(n), np.full(n, 15.0))

    # The envelope A exp(-t / tau) reaches the band at tau ln(A / 5); the last time the
    # oscillation itself touches it is on the last lobe that pokes out, not later.
    envelope_time = tau * math.log(amplitude / 5.0)
    t_last = last_time_at_or_above(theta, 5.0, 0.0, envelope_time + 1e-9)
    assert t_last <= envelope_time

    assert result.found
    assert result.reason == ""
    assert result.t == t[result.index]
    assert t_last < result.t <= t_last + dt
    assert abs(result.t - t_last) <= dt


def test_angular_rate_can_be_the_last_condition_to_settle():
    theta, theta_dot = damped(30.0, 2.0, 4.4)
    dt = 0.01
    t = np.arange(0.0, 30.0, dt)
    result = find_stabilization(t, theta(t), theta_dot(t), np.full(t.size, 15.0))

    t_pitch = last_time_at_or_above(theta, 5.0, 0.0, 10.0)
    # The rate condition is inclusive, so it is violated where |rate| > 10; the last
    # such instant is the last crossing of the level, as for the pitch.
    t_rate = last_time_at_or_above(theta_dot, 10.0, 0.0, 10.0)
    assert t_rate > t_pitch
    assert result.found
    assert t_rate < result.t <= t_rate + dt


def test_descent_rate_exponential_decay_to_steady_value():
    d_ss, d0, tau, tol = 12.0, 40.0, 1.5, 0.05
    dt = 0.01
    t = np.arange(0.0, 30.0 + dt / 2, dt)
    descent = d_ss + (d0 - d_ss) * np.exp(-t / tau)
    result = find_stabilization(t, np.zeros_like(t), np.zeros_like(t), descent)

    steady = result.steady_descent_rate
    assert steady == pytest.approx(d_ss, abs=1e-6)
    assert steady == steady_value(t, descent, StabilizationCriteria().steady_window_s)
    # d(t) - steady = tol * steady  =>  t* = -tau ln((steady (1 + tol) - d_ss) / (d0 - d_ss))
    t_star = -tau * math.log((steady * (1.0 + tol) - d_ss) / (d0 - d_ss))
    assert result.found
    assert t_star - 1e-9 <= result.t < t_star + dt


def test_custom_criteria_are_used():
    theta, _ = damped(30.0, 2.0, 2.0 * np.pi * 0.7)
    dt = 0.01
    t = np.arange(0.0, 30.0, dt)
    crit = StabilizationCriteria(pitch_band_deg=2.0)
    result = find_stabilization(t, theta(t), np.zeros_like(t), np.full_like(t, 15.0), crit)
    t_last = last_time_at_or_above(theta, 2.0, 0.0, 2.0 * math.log(15.0) + 1e-9)
    assert t_last < result.t <= t_last + dt


def test_settles_then_leaves_then_settles_again_reports_last_excursion():
    dt = 0.1
    t = np.round(np.arange(0.0, 30.0 + dt / 2, dt), 10)
    pitch = np.zeros_like(t)
    pitch[t < 2.0] = 20.0  # initial swing
    excursion = (t >= 20.0) & (t <= 21.0)
    pitch[excursion] = 8.0  # a gust after a first settling
    result = find_stabilization(t, pitch, np.zeros_like(t), np.full_like(t, 15.0))
    assert result.found
    last_bad = int(np.flatnonzero(excursion)[-1])
    assert result.index == last_bad + 1
    assert result.t == pytest.approx(21.1)


def test_settled_from_the_first_sample():
    t = np.linspace(0.0, 10.0, 11)
    result = find_stabilization(t, np.full(11, 1.0), np.full(11, 2.0), np.full(11, 15.0))
    assert result.found and result.index == 0 and result.t == 0.0


def test_settled_only_at_the_last_sample():
    t = np.linspace(0.0, 10.0, 11)
    pitch = np.full(11, 9.0)
    pitch[-1] = 0.0
    result = find_stabilization(t, pitch, np.zeros(11), np.full(11, 15.0))
    assert result.found and result.index == 10


def test_pitch_band_is_strict_and_rate_limit_inclusive():
    t = np.linspace(0.0, 10.0, 11)
    pitch = np.zeros(11)
    pitch[5] = 5.0  # on the band edge: not inside the band
    rate = np.zeros(11)
    rate[7] = 10.0  # on the rate limit: admissible
    result = find_stabilization(t, pitch, rate, np.full(11, 15.0))
    assert result.index == 6


def test_vector_angular_rate_uses_the_norm():
    t = np.linspace(0.0, 10.0, 11)
    rate = np.zeros((11, 3))
    rate[:4] = [6.0, 6.0, 6.0]  # norm 10.39 > 10, each component < 10
    rate[4] = [6.0, 8.0, 0.0]  # norm 10: admissible
    result = find_stabilization(t, np.zeros(11), rate, np.full(11, 15.0))
    assert result.index == 4


def test_signed_pitch_and_rate_use_magnitudes():
    t = np.linspace(0.0, 10.0, 11)
    pitch = np.where(t < 3.0, -7.0, -1.0)
    rate = np.where(t < 5.0, -12.0, -3.0)
    result = find_stabilization(t, pitch, rate, np.full(11, 15.0))
    assert result.index == 5


# --------------------------------------------------------------------------- never settles


def test_never_settles_pitch_reason():
    t = np.linspace(0.0, 10.0, 101)
    pitch = np.linspace(0.0, 12.3, 101)  # drifts out of the band and stays out
    result = find_stabilization(t, pitch, np.zeros_like(t), np.full_like(t, 15.0))
    assert result == Stabilization(
        found=False,
        index=None,
        t=result.t,
        steady_descent_rate=pytest.approx(15.0),
        reason="pitch deviation 12.3 deg exceeds 5 deg band at end of record",
    )
    assert math.isnan(result.t)


def test_never_settles_growing_oscillation():
    t = np.linspace(0.0, 20.0, 2001)
    pitch = 2.0 * np.exp(t / 5.0) * np.sin(3.0 * t)
    pitch[-1] = 2.0 * np.exp(4.0)  # make sure the last sample is out of the band
    result = find_stabilization(t, pitch, np.zeros_like(t), np.full_like(t, 15.0))
    assert not result.found
    assert result.reason.startswith("pitch deviation")


def test_never_settles_rate_reason():
    t = np.linspace(0.0, 10.0, 101)
    rate = np.full_like(t, -15.0)
    result = find_stabilization(t, np.zeros_like(t), rate, np.full_like(t, 15.0))
    assert not result.found
    assert result.reason == "angular rate 15 deg/s exceeds 10 deg/s limit at end of record"


def test_never_settles_descent_rate_reason():
    # The descent rate oscillates about 15 m/s within the steady window, so the last
    # sample is 20 m/s, 33 % from the steady value.
    t = np.linspace(0.0, 10.0, 1001)
    descent = 15.0 + 5.0 * np.cos(2.0 * np.pi * t)
    result = find_stabilization(t, np.zeros_like(t), np.zeros_like(t), descent)
    assert not result.found
    assert result.steady_descent_rate == pytest.approx(15.0, rel=1e-4)
    assert result.reason.startswith("descent rate 20 m/s deviates from steady 15 m/s by 5 m/s")
    assert result.reason.endswith("exceeds 5 % tolerance at end of record")


def test_never_settles_lists_every_violated_condition():
    t = np.linspace(0.0, 10.0, 101)
    result = find_stabilization(
        t, np.full_like(t, 6.0), np.full_like(t, 11.0), np.full_like(t, 15.0)
    )
    parts = result.reason.split("; ")
    assert len(parts) == 2
    assert parts[0].startswith("pitch deviation 6 deg")
    assert parts[1].startswith("angular rate 11 deg/s")


# --------------------------------------------------------------------------- point_at


def test_point_at_picks_samples():
    x = np.array([0.0, 10.0, 20.0])
    y = np.array([100.0, 90.0, 70.0])
    w = np.arange(6.0).reshape(3, 2)
    p = point_at(2, x=x, y=y, w=w)
    assert p["x"] == 20.0 and isinstance(p["x"], float)
    assert y[0] - p["y"] == 30.0
    np.testing.assert_array_equal(p["w"], [4.0, 5.0])


def test_point_at_none_raises():
    with pytest.raises(ValueError, match="not found"):
        point_at(None, x=[1.0])


# --------------------------------------------------------------------------- bad input


def _good(n=10):
    t = np.linspace(0.0, 1.0, n)
    return t, np.zeros(n), np.zeros(n), np.full(n, 15.0)


def test_non_monotonic_t_rejected():
    t, p, r, d = _good()
    t[5], t[6] = t[6], t[5]
    with pytest.raises(ValueError, match="strictly increasing"):
        find_stabilization(t, p, r, d)


def test_repeated_time_rejected():
    t, p, r, d = _good()
    t[3] = t[2]
    with pytest.raises(ValueError, match="strictly increasing"):
        find_stabilization(t, p, r, d)


@pytest.mark.parametrize("which", [1, 2, 3])
def test_length_mismatch_rejected(which):
    args = list(_good())
    args[which] = args[which][:-1]
    name = ["t", "pitch_deviation_deg", "angular_rate_deg_s", "descent_rate"][which]
    with pytest.raises(ValueError, match=name):
        find_stabilization(*args)


def test_too_short_record_rejected():
    with pytest.raises(ValueError, match="at least 2 samples"):
        find_stabilization([0.0], [0.0], [0.0], [15.0])


def test_two_dimensional_t_rejected():
    t, p, r, d = _good()
    with pytest.raises(ValueError, match="1-D"):
        find_stabilization(t[:, None], p, r, d)


def test_non_finite_values_rejected():
    t, p, r, d = _good()
    d[4] = np.nan
    with pytest.raises(ValueError, match="descent_rate contains non-finite"):
        find_stabilization(t, p, r, d)
    t, p, r, d = _good()
    t[-1] = np.inf
    with pytest.raises(ValueError, match="t contains non-finite"):
        find_stabilization(t, p, r, d)


# --------------------------------------------------------------------------- property


@st.composite
def records(draw):
    n = draw(st.integers(min_value=2, max_value=40))
    steps = draw(st.lists(st.floats(0.01, 1.0), min_size=n - 1, max_size=n - 1))
    t = np.concatenate(([0.0], np.cumsum(steps)))
    pitch = np.array(draw(st.lists(st.floats(-8.0, 8.0), min_size=n, max_size=n)))
    rate = np.array(draw(st.lists(st.floats(-15.0, 15.0), min_size=n, max_size=n)))
    noise = np.array(draw(st.lists(st.floats(-1.5, 1.5), min_size=n, max_size=n)))
    descent = 15.0 + noise
    window = draw(st.floats(0.05, 20.0))
    return t, pitch, rate, descent, StabilizationCriteria(steady_window_s=window)


@settings(max_examples=300, deadline=None)
@given(records())
def test_property_settled_from_index_to_end_and_not_before(record):
    t, pitch, rate, descent, crit = record
    result = find_stabilization(t, pitch, rate, descent, crit)

    steady = steady_value(t, descent, crit.steady_window_s)
    assert result.steady_descent_rate == steady
    ok = (
        (np.abs(pitch) < crit.pitch_band_deg)
        & (np.abs(rate) <= crit.rate_limit_deg_s)
        & (np.abs(descent - steady) <= crit.descent_rate_tolerance * abs(steady))
    )
    if result.found:
        k = result.index
        assert ok[k:].all()
        assert k == 0 or not ok[k - 1]
        assert result.t == t[k]
        assert result.reason == ""
    else:
        assert not ok[-1]
        assert result.index is None and math.isnan(result.t)
        assert result.reason.endswith("at end of record")
