"""Elevon mixing, first-order actuators with saturation, and the pull-up law's limits."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from airdropsim.models import flight as F
from airdropsim.models import flight_params as FP
from airdropsim.models.work import new_work
from airdropsim.physics import control as C
from airdropsim.physics import uav_flight as A
from airdropsim.physics.environment import calm_environment
from airdropsim.physics.rotation import quat_from_pitch_yaw_roll, quat_to_dcm
from airdropsim.scenario.load import ScenarioError, reference_scenario
from airdropsim.scenario.schema import Scenario

LIMIT = math.radians(30.0)

#: Calm standard air, and vacuum (the right-hand sides' environment).
AIR = calm_environment()
VACUUM = calm_environment(vacuum=True)


@pytest.fixture(scope="module")
def params() -> np.ndarray:
    return FP.pack_flight_params(Scenario(), trim=False)


def test_elevon_mixing_round_trip_and_meaning():
    dl, dr = C.elevon_mix(0.1, 0.02)
    assert (dl, dr) == pytest.approx((0.12, 0.08))
    assert C.elevon_split(dl, dr) == pytest.approx((0.1, 0.02))
    assert C.elevon_split(0.2, 0.2) == pytest.approx((0.2, 0.0))  # symmetric: pitch only
    assert C.elevon_split(0.2, -0.2) == pytest.approx((0.0, 0.2))  # differential: roll only


def test_actuator_time_constant_is_at_most_50_ms():
    tau = Scenario().flight.control.actuator_time_constant
    assert 0 < tau <= 0.05
    with pytest.raises(ScenarioError, match="actuator_time_constant"):
        reference_scenario(["flight.control.actuator_time_constant=0.06"])
    with pytest.raises(ScenarioError, match="surface_limit"):
        reference_scenario(["flight.control.surface_limit=35"])


@pytest.mark.parametrize("command_deg", [10.0, -20.0])
def test_actuator_is_first_order(params, command_deg):
    """Step response 1 - exp(-t/tau): 63.2 % at tau, 95 % at 3 tau (1e-6 relative)."""
    tau, lim = params[F.FP_ACT_TAU], params[F.FP_ACT_LIMIT]
    cmd = math.radians(command_deg)
    sol = solve_ivp(
        lambda t, d: [C.actuator_rate(d[0], cmd, tau, lim)],
        (0.0, 3 * tau),
        [0.0],
        t_eval=[tau, 3 * tau],
        rtol=1e-11,
        atol=1e-13,
    )
    np.testing.assert_allclose(sol.y[0], cmd * (1 - np.exp(-np.array([1.0, 3.0]))), rtol=1e-6)


def test_actuators_saturate_at_30_deg_in_the_model(params):
    """An open-loop command of 50 deg: both surfaces settle at 30 deg and never exceed it."""
    p = params.copy()
    p[F.FP_T_RELEASE] = -100.0
    p[F.FP_CTRL + C.K_MODE] = C.MODE_OPEN_LOOP
    p[F.FP_CTRL + C.K_OL_DE] = math.radians(50.0)
    p[F.FP_CTRL + C.K_OL_DA] = 0.0
    AIR = VACUUM  # the surfaces alone (no air, no loads from them)
    y0 = np.zeros(F.FLIGHT_STATE_SIZE)
    y0[F.F_R + 1] = 1000.0
    y0[F.F_Q] = 1.0

    def fun(t, y):
        d = np.empty_like(y)
        F.rhs(t, y, p, AIR, d, new_work())
        return d

    tau = p[F.FP_ACT_TAU]
    sol = solve_ivp(fun, (0, 10 * tau), y0, rtol=1e-10, atol=1e-12, max_step=tau / 5)
    for k in (F.F_DL, F.F_DR):
        assert np.max(sol.y[k]) <= LIMIT * (1 + 1e-12)
        assert sol.y[k, -1] == pytest.approx(LIMIT * (1 - math.exp(-10)), rel=1e-6)
        i = np.searchsorted(sol.t, tau)
        assert np.interp(tau, sol.t, sol.y[k]) == pytest.approx(
            LIMIT * (1 - math.exp(-1)), rel=1e-4
        ), i


def _ctrl(params):
    return params[F.FP_CTRL : F.FP_CTRL + C.N_CTRL].copy()


def _aero(params):
    return params[F.FP_AERO : F.FP_AERO + A.N_AERO].copy()


def _body_axes(pitch, yaw=0.0, roll=0.0):
    c = np.empty((3, 3))
    quat_to_dcm(quat_from_pitch_yaw_roll(pitch, yaw, roll), c)
    return c[:, 0].copy(), c[:, 1].copy(), c[:, 2].copy()


def test_roll_error_is_regular_nose_down_and_minus_bank_in_level_flight():
    for roll in (-0.5, 0.0, 0.3):
        bx, by, bz = _body_axes(0.0, 0.0, roll)
        assert C.roll_error(bx, by, bz, 1.0, 0.0) == pytest.approx(-roll, abs=1e-12)
    # nose straight down, top toward +x: in the +x pull-up plane already
    bx, by, bz = _body_axes(-math.pi / 2)
    assert C.roll_error(bx, by, bz, 1.0, 0.0) == pytest.approx(0.0, abs=1e-12)
    # toward -x it must roll half a turn, toward +z a quarter turn
    assert abs(C.roll_error(bx, by, bz, -1.0, 0.0)) == pytest.approx(math.pi, abs=1e-9)
    assert abs(C.roll_error(bx, by, bz, 0.0, 1.0)) == pytest.approx(math.pi / 2, abs=1e-9)
    # heading error: zero on heading, weight zero nose-down
    e, w = C.heading_error(_body_axes(0.0, 0.0)[0], 1.0, 0.0)
    assert e == pytest.approx(0.0, abs=1e-12) and w == pytest.approx(1.0)
    assert C.heading_error(bx, 1.0, 0.0)[1] == pytest.approx(0.0, abs=1e-12)


def _law(params, *, engaged=True, gamma, airspeed, alpha=0.05, pitch=None, rho=1.2):
    aero, ctrl = _aero(params), _ctrl(params)
    bx, by, bz = _body_axes(gamma + alpha if pitch is None else pitch)
    qbar = 0.5 * rho * airspeed**2
    return C.pullup_law(
        engaged,
        gamma,
        0.0,
        airspeed,
        qbar,
        alpha,
        np.zeros(3),
        bx,
        by,
        bz,
        5.6,
        9.80665,
        aero,
        ctrl,
    )


def test_stall_protection_caps_alpha_command_at_low_dynamic_pressure(params):
    """Vertical dive at 13 m/s: the law asks for alpha_max, and only the lift it can give."""
    de, da, thr, _, n_cmd, alpha_cmd = _law(params, gamma=-math.pi / 2, airspeed=13.0)
    alpha_max = _ctrl(params)[C.K_ALPHA_MAX]
    assert alpha_cmd == pytest.approx(alpha_max, rel=1e-12)
    assert alpha_max < params[F.FP_ALPHA_CLMAX]
    aero = _aero(params)
    cl0_t = aero[A.A_CL0] - aero[A.A_CLDE] * aero[A.A_CM0] / aero[A.A_CMDE]
    cla_t = aero[A.A_CLA] - aero[A.A_CLDE] * aero[A.A_CMA] / aero[A.A_CMDE]
    n_can = 0.5 * 1.2 * 13.0**2 * aero[A.A_S] * (cl0_t + cla_t * alpha_max) / (5.6 * 9.80665)
    assert n_cmd == pytest.approx(n_can, rel=1e-12)
    assert de < 0  # trailing edges up: nose up
    assert thr == 1.0  # far below the cruise speed


def test_load_factor_command_is_limited(params):
    """Fast and steep: the command stops at load_factor_max."""
    n_max = _ctrl(params)[C.K_N_MAX]
    assert _law(params, gamma=-1.0, airspeed=45.0)[4] == pytest.approx(n_max)
    assert _law(params, gamma=1.0, airspeed=45.0)[4] == pytest.approx(_ctrl(params)[C.K_N_MIN])


def test_not_engaged_means_neutral_surfaces(params):
    out = _law(params, engaged=False, gamma=-1.2, airspeed=14.0)
    assert out[:4] == (0.0, 0.0, 0.0, 0.0)


def test_level_flight_command_is_one_g(params):
    n_cmd = _law(params, gamma=0.0, airspeed=22.0)[4]
    assert n_cmd == pytest.approx(1.0, abs=1e-12)


def test_roll_first_no_pull_while_facing_away(params):
    """Nose down with the top facing away from the heading: zero-lift command."""
    aero, ctrl = _aero(params), _ctrl(params)
    ctrl[C.K_HEAD_X], ctrl[C.K_HEAD_Z] = -1.0, 0.0
    bx, by, bz = _body_axes(-math.pi / 2)
    out = C.pullup_law(
        True, -math.pi / 2, 0.0, 15.0, 135.0, 0.0, np.zeros(3), bx, by, bz, 5.6, 9.81, aero, ctrl
    )
    cl0_t = aero[A.A_CL0] - aero[A.A_CLDE] * aero[A.A_CM0] / aero[A.A_CMDE]
    cla_t = aero[A.A_CLA] - aero[A.A_CLDE] * aero[A.A_CMA] / aero[A.A_CMDE]
    assert out[5] == pytest.approx(-cl0_t / cla_t, abs=1e-9)
    assert abs(out[1]) > 0.05  # and rolls
