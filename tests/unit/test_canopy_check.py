"""The canopy check's drag area from a velocity window (predict/canopy_check.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from airdropsim.predict.canopy_check import (
    CALM_AIR_CAVEAT,
    MODEL_SIGMA,
    advice,
    judge,
    measure_drag_area,
    stage_sigmas,
)

M, G, RHO = 6.3, 9.80665, 1.17
NO_WIND_COV = np.zeros((2, 2))


def window(v0, accel, n=11, dt=0.1):
    t = 10.0 + dt * np.arange(n)
    v = np.asarray(v0, float) + np.outer(t - t.mean(), accel)
    return t, v


def test_a_steady_descent_gives_the_terminal_velocity_drag_area():
    # steady: the drag is m g, so C_D S = 2 m g / (rho V^2) exactly (to rounding)
    t, v = window([0.0, -12.0, 0.0], [0.0, 0.0, 0.0])
    area, sigma = measure_drag_area(t, v, M, G, RHO, np.zeros(3), NO_WIND_COV, 0.0)
    assert area == pytest.approx(2 * M * G / (RHO * 144.0), rel=1e-12)
    assert sigma == pytest.approx(MODEL_SIGMA, rel=1e-9)  # no gust, no fit noise


def test_a_decelerating_descent_and_a_drift_with_the_wind():
    # decelerating upward at 3 m/s^2 while drifting with a 4 m/s wind along x: the
    # drag is m (a - g) = m (g + 3) upward, the airspeed the vertical 15 m/s only
    t, v = window([4.0, -15.0, 0.0], [0.0, 3.0, 0.0])
    area, _ = measure_drag_area(t, v, M, G, RHO, np.array([4.0, 0.0, 0.0]), NO_WIND_COV, 0.0)
    assert area == pytest.approx(2 * M * (G + 3.0) / (RHO * 225.0), rel=1e-12)


def test_the_gusts_widen_the_log_sigma_as_twice_the_relative_airspeed():
    t, v = window([0.0, -12.0, 0.0], [0.0, 0.0, 0.0])
    _, sigma = measure_drag_area(t, v, M, G, RHO, np.zeros(3), NO_WIND_COV, 2.4)
    assert sigma == pytest.approx(math.hypot(MODEL_SIGMA, 2 * 2.4 / 12.0), rel=1e-9)


def test_the_wind_uncertainty_counts_along_the_airspeed_only():
    # a vertical descent: a horizontal wind error of 1 m/s sd changes |V| at second
    # order only, so it adds nothing; along a 45-degree airspeed it adds cos^2 of it
    cov = np.diag([1.0, 1.0])
    t, v = window([0.0, -12.0, 0.0], [0.0, 0.0, 0.0])
    _, sigma = measure_drag_area(t, v, M, G, RHO, np.zeros(3), cov, 0.0)
    assert sigma == pytest.approx(MODEL_SIGMA, rel=1e-9)
    t, v = window([12.0, -12.0, 0.0], [0.0, 0.0, 0.0])
    _, sigma = measure_drag_area(t, v, M, G, RHO, np.zeros(3), cov, 0.0)
    speed = 12.0 * math.sqrt(2.0)
    assert sigma == pytest.approx(math.hypot(MODEL_SIGMA, 2 * math.sqrt(0.5) / speed), rel=1e-9)


def test_too_short_a_window_or_no_airspeed_is_not_checked():
    t, v = window([0.0, -12.0, 0.0], [0.0, 0.0, 0.0], n=2)
    assert all(map(math.isnan, measure_drag_area(t, v, M, G, RHO, np.zeros(3), NO_WIND_COV, 0.0)))
    t, v = window([0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
    assert all(map(math.isnan, measure_drag_area(t, v, M, G, RHO, np.zeros(3), NO_WIND_COV, 0.0)))
    check = judge(math.nan, math.nan, np.array([0.3, 0.67]), 1, 3.0)
    assert check.consistent and check.match == -1 and math.isnan(check.measured)


@pytest.mark.parametrize(
    ("measured", "sigma", "flown", "consistent", "match"),
    [
        (0.31, 0.1, 1, False, 0),  # the disreef did not happen: 7.7 sigma off, reefed nearer
        (0.31, 0.1, 0, True, 0),
        (0.55, 0.1, 1, True, 1),  # between the two, nearer the full canopy (2.0 sigma)
        (0.40, 0.1, 1, False, 0),  # nearer the reefed one, 5.2 sigma off the full one
        (0.40, 0.2, 1, True, 0),  # the same in gusts: 2.3 sigma, not evidence enough
        (1.20, 0.1, 1, False, 1),  # far off (5.8 sigma), no stage nearer: still flagged
        (0.10, 0.1, 0, False, 0),  # a collapsed reefed canopy: 11 sigma off, none nearer
    ],
)
def test_a_stage_is_inconsistent_beyond_the_sigmas_with_another_nearer(
    measured, sigma, flown, consistent, match
):
    areas = np.array([0.30, 0.67])
    check = judge(measured, sigma, areas, flown, 3.0)
    assert check.consistent is consistent and check.match == match
    assert check.expected == areas[flown] and check.flown == flown


def test_two_stages_of_one_area_name_the_stage_flown():
    check = judge(0.31, 0.1, np.array([0.30, 0.67, 0.67]), 2, 3.0)
    assert check.match == 0 and not check.consistent
    tie = judge(0.67, 0.1, np.array([0.30, 0.67, 0.67]), 2, 3.0)
    assert tie.match == 2 and tie.consistent  # the tie with stage 1 is the stage flown


def test_a_single_canopy_is_judged_on_its_sigmas_alone():
    assert not judge(0.40, 0.1, np.array([0.67]), 0, 3.0).consistent  # 5.2 sigma
    assert judge(0.52, 0.1, np.array([0.67]), 0, 3.0).consistent  # 2.5 sigma


def test_an_inconsistent_canopy_makes_the_advice_wait_and_says_why():
    names = ["reefed", "full"]
    bad = judge(0.31, 0.1, np.array([0.30, 0.67]), 1, 3.0)
    rec, why = advice(bad, names, "cut", "criteria hold within 0.1 s")
    assert rec == "wait" and "\n" not in why
    assert why.startswith("canopy: measured C_D S 0.31 m^2") and "'reefed'" in why
    assert why.endswith("criteria hold within 0.1 s")
    assert advice(bad, names, "abort", "below the floor") == ("abort", "below the floor")
    good = judge(0.66, 0.1, np.array([0.30, 0.67]), 1, 3.0)
    assert advice(good, names, "cut", "x") == ("cut", "x")
    collapsed = judge(0.10, 0.1, np.array([0.30, 0.67]), 0, 3.0)
    assert "is no stage's: not 'reefed''s 0.3 m^2" in advice(collapsed, names, "cut", "x")[1]
    single = judge(0.40, 0.1, np.array([0.67]), 0, 3.0)
    assert "is not the canopy's 0.67 m^2" in advice(single, ["stage 0"], "cut", "x")[1]


def test_a_check_made_in_calm_air_says_so_when_it_flags():
    """With no gust allowed (a scenario without turbulence) an inconsistent canopy's
    reason says the check was made in calm air; a consistent one, or one judged with
    gusts, says nothing of it."""
    bad = judge(0.40, 0.1, np.array([0.67]), 0, 3.0)
    rec, why = advice(bad, ["stage 0"], "cut", "criteria hold", calm=True)
    assert rec == "wait" and CALM_AIR_CAVEAT in why and "\n" not in why
    assert why.endswith("; criteria hold")
    assert CALM_AIR_CAVEAT not in advice(bad, ["stage 0"], "cut", "criteria hold")[1]
    good = judge(0.66, 0.1, np.array([0.67]), 0, 3.0)
    assert advice(good, ["stage 0"], "cut", "x", calm=True) == ("cut", "x")


def _airspeeds(v0, accel, gust):
    """Measured drag area and log sigma of a window, with its airspeed and force."""
    t, v = window(v0, accel)
    area, sigma = measure_drag_area(t, v, M, G, RHO, np.zeros(3), NO_WIND_COV, gust)
    force = M * np.linalg.norm(np.asarray(accel) - np.array([0.0, -G, 0.0]))
    return area, sigma, float(np.linalg.norm(v0)), force


@pytest.mark.parametrize(
    ("v0", "accel"),
    [
        ([0.0, -17.0, 0.0], [0.0, 0.0, 0.0]),  # a downdraft under the full canopy
        ([2.0, -7.0, 0.0], [0.0, 0.0, 0.0]),  # an updraft
        ([0.0, -35.0, 0.0], [0.0, -0.95 * G, 0.0]),  # a collapse: 5 % of m g, accelerating
    ],
)
def test_each_stage_is_judged_by_its_airspeed_residual(v0, accel):
    """Independent formulation, in airspeed instead of ln(C_D S): without the floor the
    distance of stage k in its own sigmas is exactly ``|V - V_k| / sigma_V``, ``V_k``
    the airspeed at which stage k gives the measured force (gust sd 2.4 m/s, no wind
    error, an exact line so no fit noise)."""
    measured, sigma, speed, force = _airspeeds(v0, accel, 2.4)
    areas = np.array([0.30, 0.67, 1.5])
    each = stage_sigmas(measured, sigma, areas)
    for area, sd in zip(areas, each, strict=True):
        v_k = math.sqrt(2 * force / (RHO * area))
        airspeed_part = math.sqrt(sd**2 - MODEL_SIGMA**2)
        off = abs(math.log(area / measured)) / airspeed_part
        assert off == pytest.approx(abs(speed - v_k) / 2.4, rel=1e-9)
    assert stage_sigmas(measured, sigma, np.array([measured]))[0] == pytest.approx(sigma)


def test_gusts_of_two_sigma_are_not_taken_for_another_canopy():
    """Moderate turbulence, gust sd 2.4 m/s, the full canopy's 12 m/s: a 5 m/s downdraft
    (17 m/s through the ground, half the drag area) and a 5 m/s updraft (7 m/s, three
    times it) are 2.1 sigma_V events, consistent at the default 3 sigmas.  A reading as
    low as the false alarms' on the truth flights (0.46 of the canopy's drag area: 19.3
    m/s through the ground, a 7.3 m/s downdraft, 3.0 sigma_V) is consistent at its own
    airspeeds (2.9 sd) and was flagged at the measured one (3.5 sd).  In calm air the
    same downdraft reading is a smaller canopy."""
    full = 2 * M * G / (RHO * 12.0**2)
    areas = np.array([0.45 * full, full])
    for v0 in ([0.0, -17.0, 0.0], [0.0, -7.0, 0.0], [0.0, -19.3, 0.0]):
        measured, sigma, _, _ = _airspeeds(v0, [0.0, 0.0, 0.0], 2.4)
        assert judge(measured, sigma, areas, 1, 3.0).consistent
    at_measured = abs(math.log(full / measured)) / sigma  # the 19.3 m/s reading
    assert at_measured > 3.0
    calm, calm_sigma, _, _ = _airspeeds([0.0, -17.0, 0.0], [0.0, 0.0, 0.0], 0.0)
    assert not judge(calm, calm_sigma, areas, 1, 3.0).consistent


def test_a_collapse_is_flagged_once_its_airspeed_is_three_gust_sd_off():
    """A canopy that collapsed: the force 5 % of m g, the system accelerating at 0.95 g.
    Every stage's airspeed at that force is small (2.7 m/s for the full canopy), so the
    check flags it once the measured airspeed is 3 sigma_V above: at the full canopy's
    12 m/s in moderate turbulence (sigma_V 2.4 m/s), but in severe turbulence (4.2 m/s)
    only after the system has sped up (the documented limit, module docstring)."""
    full = 2 * M * G / (RHO * 12.0**2)
    areas = np.array([0.45 * full, full])
    falling = [0.0, -0.95 * G, 0.0]
    for speed, gust, flagged in ((12.0, 2.4, True), (12.0, 4.2, False), (20.0, 4.2, True)):
        measured, sigma, _, force = _airspeeds([0.0, -speed, 0.0], falling, gust)
        v_full = math.sqrt(2 * force / (RHO * full))
        assert (abs(speed - v_full) > 3 * gust) is flagged  # the rule, in airspeed
        assert judge(measured, sigma, areas, 1, 3.0).consistent is not flagged
