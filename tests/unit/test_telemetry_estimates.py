"""The estimate data and the estimates of the unmeasured states (wind, canopy).

Wind: synthetic ground velocities ``w + swing + noise`` with known terms; the estimate
must lie within 3 of its own sigma of the truth, and its sigma must be calibrated over
independent windows (the spread of ``error / sigma`` within a chi-square 99.9 % interval
of 1).  Canopy: closed-form geometry of the hanging pendulum (1e-12: rotations only).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from scipy import stats

from airdropsim.physics.rotation import quat_from_pitch_yaw_roll
from airdropsim.telemetry.canopy_estimate import RISER_ANGLE_SIGMA, canopy_along_riser
from airdropsim.telemetry.estimate import (
    QUATERNION_NORM_TOLERANCE,
    Estimate,
    EstimateSeries,
    TelemetryError,
    unit_quaternions,
)
from airdropsim.telemetry.wind_estimate import estimate_wind

NOSE_DOWN = quat_from_pitch_yaw_roll(-math.pi / 2, 0.0, 0.0)


def velocities(wind, t, rng, swing=0.0, period=2.4, noise=0.1):
    v = np.zeros((t.size, 3))
    v[:, 0] = (
        wind[0] + swing * np.sin(2 * np.pi * t / period + 0.3) + noise * rng.standard_normal(t.size)
    )
    v[:, 1] = -10.0
    v[:, 2] = (
        wind[2] + 0.5 * swing * np.cos(2 * np.pi * t / period) + noise * rng.standard_normal(t.size)
    )
    return v


def test_steady_wind_is_recovered_within_its_sigma():
    rng = np.random.default_rng(1)
    t = np.arange(0.0, 30.0, 0.1)
    wind = np.array([-3.0, 0.0, 4.5])
    est = estimate_wind(t, velocities(wind, t, rng, swing=0.8), window=5.0)
    assert est.n == 51 and est.t_end == pytest.approx(29.9)
    err = est.wind - wind
    assert abs(err[0]) < 3 * est.sigma[0] and abs(err[2]) < 3 * est.sigma[1]
    assert est.wind[1] == 0.0
    assert est.speed == pytest.approx(math.hypot(3.0, 4.5), abs=3 * est.sigma.max())
    # from 123.7 deg relative to the track: +z is the right of the track
    assert est.from_heading(0.0) == pytest.approx(
        (math.degrees(math.atan2(4.5, -3.0)) + 180.0) % 360.0, abs=5.0
    )


def test_wind_sigma_is_calibrated_on_white_noise():
    """Without swing and without the air-relative allowance, the sigma is the standard
    error of the mean: error / sigma has unit spread."""
    rng = np.random.default_rng(2)
    t = np.arange(0.0, 5.0, 0.1)
    z = []
    for _ in range(600):
        est = estimate_wind(t, velocities([1.0, 0.0, 2.0], t, rng), 5.0, air_relative_sigma=0.0)
        z.append((est.wind[0] - 1.0) / est.sigma[0])
    lo, hi = stats.chi2.ppf([0.0005, 0.9995], len(z) - 1)
    # n_eff from a sample lag-1 correlation fluctuates about n: allow 10 % on the spread
    assert (
        math.sqrt(lo / (len(z) - 1)) * 0.9 < np.std(z, ddof=1) < math.sqrt(hi / (len(z) - 1)) * 1.1
    )


def test_wind_window_needs_three_estimates():
    with pytest.raises(ValueError, match="need 3"):
        estimate_wind([0.0, 0.1], np.zeros((2, 3)), window=1.0)


def test_drift_flags_an_unsettled_window():
    t = np.arange(0.0, 5.0, 0.1)
    v = np.zeros((t.size, 3))
    v[:, 0] = 10.0 - 2.0 * t  # still decelerating from the carrier's speed
    est = estimate_wind(t, v, 5.0)
    # the halves' means of a ramp differ by slope x half the window
    assert est.drift[0] == pytest.approx(-2.0 * 2.5, rel=1e-9)
    # and the ramp's strong autocorrelation leaves few effective samples: a wide sigma
    assert est.n_effective[0] < 2.0 and est.sigma[0] > 1.0


def test_canopy_above_a_hanging_uav_in_still_air():
    r = np.array([10.0, 300.0, -5.0])
    v = np.array([0.0, -10.0, 0.0])
    c = canopy_along_riser(r, v, NOSE_DOWN, np.zeros(3), np.zeros(3), riser_distance=2.0)
    np.testing.assert_allclose(c.direction[0], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(c.position[0], r + [0, 2.0, 0], atol=1e-12)
    np.testing.assert_allclose(c.velocity[0], v, atol=1e-12)
    var_att = math.radians(0.5) ** 2 + RISER_ANGLE_SIGMA**2
    var_air = (0.1 / 10.0) ** 2
    assert c.angle_sigma[0] == pytest.approx(math.sqrt(1 / (1 / var_att + 1 / var_air)))


def test_canopy_swings_with_the_uav_and_weights_the_two_directions():
    # a UAV swinging about the right wing (model z) at 0.5 rad/s: the canopy, 2 m above,
    # moves at 1 m/s toward -x (omega x arm = 0.5 z x 2 y = -1 x)
    w_body_nose_down = np.array([0.0, 0.0, 0.5])  # body z of the nose-down UAV is ground z
    c = canopy_along_riser([0, 100, 0], [0, -10, 0], NOSE_DOWN, w_body_nose_down, [0, 0, 0], 2.0)
    np.testing.assert_allclose(c.velocity[0], [-1.0, -10.0, 0.0], atol=1e-12)
    # tilted by 10 deg about z: the attitude says one direction, the airflow another
    tilt = quat_from_pitch_yaw_roll(math.radians(-80.0), 0.0, 0.0)
    c = canopy_along_riser(np.zeros((1, 3)), [[0, -10, 0]], tilt, np.zeros(3), np.zeros(3), 2.0)
    angle_att = math.acos(float(c.direction[0] @ c.from_attitude[0]))
    angle_air = math.acos(float(c.direction[0] @ c.from_airflow[0]))
    assert angle_att + angle_air == pytest.approx(math.radians(10.0), rel=1e-9)
    assert angle_air < angle_att  # the airflow direction is the more precise one here
    assert c.angle_sigma[0] > 0.5 * math.radians(10.0)


def test_estimate_validates_its_values():
    good = dict(
        t=1.0, position=[0, 1, 2], velocity=[0, 0, 0], quaternion=NOSE_DOWN, body_rates=[0, 0, 0]
    )
    e = Estimate(**good)
    assert e.pitch_yaw_roll[0] == pytest.approx(-math.pi / 2)
    for key, value, fragment in [
        ("position", [0, 1], "needs 3"),
        ("velocity", [0, math.nan, 0], "not finite"),
        ("quaternion", [2.0, 0, 0, 0], "norm"),
        ("t", math.inf, "time"),
    ]:
        with pytest.raises(TelemetryError, match=fragment):
            Estimate(**{**good, key: value})
    with pytest.raises(TelemetryError, match="negative"):
        Estimate(**good, position_sigma=[1.0, -1.0, 1.0])


def test_series_is_time_ordered_and_iterates_estimates():
    e1 = Estimate(0.0, [0, 1, 0], [1, 0, 0], NOSE_DOWN, [0, 0, 0], position_sigma=[1, 2, 1])
    e2 = Estimate(0.1, [0.1, 1, 0], [1, 0, 0], NOSE_DOWN, [0, 0, 0], position_sigma=[1, 2, 1])
    s = EstimateSeries.from_estimates([e1, e2])
    assert len(s) == 2 and s.velocity_sigma is None
    np.testing.assert_array_equal(s[1].position, e2.position)
    assert [e.t for e in s] == [0.0, 0.1]
    with pytest.raises(TelemetryError, match="does not follow"):
        EstimateSeries.from_estimates([e2, e1])


def test_unit_quaternions_scales_rows_within_tolerance_and_names_the_first_bad_one():
    """The readers' one check of a quaternion's norm: within 1e-3 of 1 it is scaled to
    unit norm (exactly ``q / |q|``); the first row further away, a zero row included,
    is returned for the reader to name, without a division warning."""
    good = np.array([[1.0005, 0.0, 0.0, 0.0], [0.5, 0.5, 0.5, 0.5]])
    unit, norms, bad = unit_quaternions(good)
    assert bad is None
    assert np.array_equal(unit, good / np.linalg.norm(good, axis=1)[:, None])
    assert np.allclose(np.linalg.norm(unit, axis=1), 1.0, rtol=0, atol=1e-15)
    off = 1.0 + 2 * QUATERNION_NORM_TOLERANCE
    rows = np.array([[1.0, 0, 0, 0], [0, 0, 0, 0], [off, 0, 0, 0]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _, norms, bad = unit_quaternions(rows)
    assert bad == 1 and norms[1] == 0.0
    assert unit_quaternions(rows[[0, 2]])[2] == 1
