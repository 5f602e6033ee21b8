"""The post-release flight model's parameter vector and initial state, from a scenario.

:func:`pack_flight_params` is the only reader of the scenario for the flight model
(``models/flight.py``): the UAV's mass properties, its folded and deployed aerodynamics,
the propeller, the pull-up law and the wing-deployment clock, in the order of
``flight.FLIGHT_PARAMS``.  :func:`initial_flight_state` builds the flight state from the
UAV's own state at the release.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from airdropsim.models.flight import (
    F_Q,
    F_R,
    F_V,
    F_W,
    FLIGHT_STATE_SIZE,
    FP_ACT_LIMIT,
    FP_ACT_TAU,
    FP_AERO,
    FP_ALPHA_CLMAX,
    FP_CL_MAX,
    FP_CTRL,
    FP_DEPLOY_OMEGA,
    FP_DEPLOY_PRELOAD,
    FP_ENGAGE,
    FP_FOLDED,
    FP_GRAVITY,
    FP_I_DEPLOYED,
    FP_I_FOLDED,
    FP_MASS,
    FP_MOTOR_START,
    FP_PROP,
    FP_T_DEPLOY,
    FP_T_RELEASE,
    N_FLIGHT_PARAMS,
)
from airdropsim.models.flight_trim import TRIM_RESIDUAL, trim_level_flight
from airdropsim.physics import control as C
from airdropsim.physics import uav_flight as A
from airdropsim.physics.environment import calm_environment
from airdropsim.physics.rotation import quat_from_pitch_yaw_roll, quat_to_dcm
from airdropsim.scenario.schema import Scenario

__all__ = [
    "initial_flight_state",
    "pack_flight_params",
    "release_heading",
    "release_state_from_ground",
]


def _aero_vector(scenario: Scenario) -> np.ndarray:
    fl = scenario.flight
    a, wing = fl.aero, fl.wing
    v = np.zeros(A.N_AERO)
    v[A.A_S] = wing.reference_area
    v[A.A_B] = wing.span
    v[A.A_C] = wing.chord
    v[A.A_CL0] = a.cl0
    v[A.A_CLA] = a.cl_alpha
    v[A.A_CLQ] = a.cl_q
    v[A.A_CLDE] = a.cl_delta_e
    v[A.A_CD0] = a.cd0
    v[A.A_OSWALD] = a.oswald
    v[A.A_CDDE] = a.cd_delta_e
    v[A.A_ALPHA0] = math.radians(a.alpha_stall)
    v[A.A_STALL_M] = a.stall_sharpness
    v[A.A_CN_FLAT] = a.flat_plate_normal
    v[A.A_CM0] = a.cm0
    v[A.A_CMA] = a.cm_alpha
    v[A.A_CMQ] = a.cm_q
    v[A.A_CMDE] = a.cm_delta_e
    v[A.A_CYB] = a.cy_beta
    v[A.A_CYP] = a.cy_p
    v[A.A_CYR] = a.cy_r
    v[A.A_CYDA] = a.cy_delta_a
    v[A.A_CELLB] = a.cl_beta
    v[A.A_CELLP] = a.cl_p
    v[A.A_CELLR] = a.cl_r
    v[A.A_CELLDA] = a.cl_delta_a
    v[A.A_CNB] = a.cn_beta
    v[A.A_CNP] = a.cn_p
    v[A.A_CNR] = a.cn_r
    v[A.A_CNDA] = a.cn_delta_a
    return v


def _prop_vector(scenario: Scenario) -> np.ndarray:
    pr = scenario.flight.propeller
    v = np.zeros(A.N_PROP)
    v[A.PR_DIAMETER] = pr.diameter
    v[A.PR_CT0] = pr.ct0
    v[A.PR_CT1] = pr.ct1
    v[A.PR_CT2] = pr.ct2
    v[A.PR_CQ0] = pr.cq0
    v[A.PR_CQ1] = pr.cq1
    v[A.PR_CQ2] = pr.cq2
    v[A.PR_N_MAX] = pr.max_speed
    v[A.PR_TAU] = pr.spin_up_time
    v[A.PR_SPIN] = float(pr.spin_direction)
    return v


def _ctrl_vector(scenario: Scenario) -> np.ndarray:
    c = scenario.flight.control
    v = np.zeros(C.N_CTRL)
    v[C.K_MODE] = C.MODE_PULLUP
    v[C.K_GAMMA_CMD] = 0.0
    v[C.K_K_GAMMA] = c.flight_path_gain
    v[C.K_K_GAMMA_I] = c.flight_path_integral_gain
    v[C.K_GAMMA_BAND] = math.radians(c.integral_band)
    v[C.K_GAMMA_LEAK] = c.integral_leak
    v[C.K_N_MAX] = c.load_factor_max
    v[C.K_N_MIN] = c.load_factor_min
    v[C.K_ALPHA_MAX] = math.radians(c.alpha_max)
    v[C.K_ALPHA_MIN] = math.radians(c.alpha_min)
    v[C.K_K_ALPHA] = c.pitch_stiffness
    v[C.K_K_Q] = c.pitch_damping
    v[C.K_K_ROLL] = c.roll_gain
    v[C.K_K_P] = c.roll_damping
    v[C.K_V_CMD] = c.cruise_speed
    v[C.K_K_V] = c.speed_gain
    v[C.K_THR_TRIM] = 0.8  # replaced by the cruise trim in pack_flight_params
    v[C.K_HEAD_X] = 1.0
    v[C.K_HEAD_Z] = 0.0
    v[C.K_SURFACE_LIMIT] = math.radians(c.surface_limit)
    v[C.K_ROLL_SHARE] = c.roll_authority
    v[C.K_K_HEADING] = c.heading_gain
    v[C.K_BANK_MAX] = math.radians(c.bank_max)
    v[C.K_P_MAX] = math.radians(c.roll_rate_max)
    return v


def release_heading(quaternion) -> tuple[float, float]:
    """Natural pull-up heading (unit ground ``x``, ``z``) of a release attitude.

    The nose swings toward the top (body ``y``) in a pull-up, so the UAV levels off
    along the horizontal vector of the plane of ``b_x`` and ``b_y``:
    ``b_y,vert b_x - b_x,vert b_y`` (nose-down: the top's direction; level: the nose's).
    Degenerate (wings vertical, nose level): the nose's horizontal direction.
    """
    c = np.empty((3, 3))
    quat_to_dcm(np.asarray(quaternion, dtype=float), c)
    bx, by = c[:, 0], c[:, 1]
    h = by[1] * bx - bx[1] * by
    h[1] = 0.0
    n = math.hypot(h[0], h[2])
    if n < 1e-6:
        h = bx.copy()
        h[1] = 0.0
        n = math.hypot(h[0], h[2])
    if n < 1e-9:
        return 1.0, 0.0
    return float(h[0] / n), float(h[2] / n)


_REQUIRED = ("position", "quaternion", "body_velocity", "body_rates", "t_release")


def _check_release_state(release_state: dict[str, Any]) -> None:
    missing = [k for k in _REQUIRED if k not in release_state]
    if missing:
        raise ValueError(f"release_state lacks {', '.join(missing)} (needs {', '.join(_REQUIRED)})")
    for k, n in (("position", 3), ("quaternion", 4), ("body_velocity", 3), ("body_rates", 3)):
        a = np.asarray(release_state[k], dtype=float)
        if a.shape != (n,) or not np.all(np.isfinite(a)):
            raise ValueError(f"release_state[{k!r}] must be {n} finite numbers")
    if np.linalg.norm(release_state["quaternion"]) < 1e-9:
        raise ValueError("release_state['quaternion'] must be non-zero")


def pack_flight_params(
    scenario: Scenario, release_state: dict[str, Any] | None = None, *, trim: bool = True
) -> np.ndarray:
    """The flight parameter vector (:data:`FLIGHT_PARAMS`) of ``scenario``.

    ``release_state`` (see :func:`initial_flight_state`) sets the release time and, with
    ``flight.control.heading_mode = "release"``, the pull-up heading; without it the
    release is at t = 0 and the heading is +x.  With ``trim`` the throttle feed-forward
    of the speed loop is the level-flight trim at the cruise speed (at the release
    height, else the ejection altitude).
    """
    fl = scenario.flight
    p = np.zeros(N_FLIGHT_PARAMS)
    p[FP_MASS] = scenario.uav.mass
    p[FP_I_FOLDED : FP_I_FOLDED + 3] = scenario.uav.inertia
    p[FP_I_DEPLOYED : FP_I_DEPLOYED + 3] = fl.wing.inertia_deployed
    p[FP_GRAVITY] = scenario.atmosphere.gravity
    ua = scenario.uav.aero
    p[FP_FOLDED : FP_FOLDED + 8] = (
        scenario.uav.length,
        scenario.uav.diameter,
        ua.axial_coefficient,
        ua.normal_force_slope,
        ua.crossflow_drag,
        ua.centre_of_pressure,
        ua.pitch_damping,
        ua.roll_damping,
    )
    aero = _aero_vector(scenario)
    p[FP_AERO : FP_AERO + A.N_AERO] = aero
    p[FP_PROP : FP_PROP + A.N_PROP] = _prop_vector(scenario)
    ctrl = _ctrl_vector(scenario)
    omega = A.deployment_omega(fl.wing.spring_stiffness, fl.wing.panel_inertia)
    preload = math.radians(fl.wing.spring_preload)
    t_dep = A.deployment_time(omega, preload)
    p[FP_DEPLOY_OMEGA] = omega
    p[FP_DEPLOY_PRELOAD] = preload
    p[FP_T_DEPLOY] = t_dep
    p[FP_MOTOR_START] = t_dep + fl.propeller.start_delay
    p[FP_ENGAGE] = t_dep + fl.control.engage_delay
    p[FP_ACT_TAU] = fl.control.actuator_time_constant
    p[FP_ACT_LIMIT] = math.radians(fl.control.surface_limit)
    alpha_clmax, cl_max = A.alpha_at_cl_max(aero)
    p[FP_ALPHA_CLMAX] = alpha_clmax
    p[FP_CL_MAX] = cl_max
    height = scenario.deployment.altitude
    if release_state is not None:
        _check_release_state(release_state)
        p[FP_T_RELEASE] = float(release_state["t_release"])
        height = float(release_state["position"][1])
    if fl.control.heading_mode == "fixed":
        psi = math.radians(fl.control.heading)
        ctrl[C.K_HEAD_X], ctrl[C.K_HEAD_Z] = math.cos(psi), math.sin(psi)
    elif release_state is not None:
        ctrl[C.K_HEAD_X], ctrl[C.K_HEAD_Z] = release_heading(release_state["quaternion"])
    p[FP_CTRL : FP_CTRL + C.N_CTRL] = ctrl
    if trim and scenario.atmosphere.model != "vacuum":
        air = calm_environment(ground_elevation=scenario.atmosphere.ground_elevation)
        tr = trim_level_flight(p, fl.control.cruise_speed, max(height, 0.0), air)
        if np.isfinite(tr.throttle) and tr.residual < TRIM_RESIDUAL:  # solved (the throttle may
            # lie outside [0, 1]: the cruise needs more than full power, or less than none)
            p[FP_CTRL + C.K_THR_TRIM] = min(max(tr.throttle, 0.0), 1.0)
    return p


# ------------------------------------------------------------------ initial state


def release_state_from_ground(
    position,
    pitch: float,
    ground_velocity,
    *,
    yaw: float = 0.0,
    roll: float = 0.0,
    body_rates=(0.0, 0.0, 0.0),
    t_release: float = 0.0,
) -> dict[str, Any]:
    """A release state from the output chart (radians) and a ground-frame velocity."""
    q = quat_from_pitch_yaw_roll(pitch, yaw, roll)
    c = np.empty((3, 3))
    quat_to_dcm(q, c)
    return {
        "position": np.asarray(position, dtype=float),
        "quaternion": q,
        "body_velocity": c.T @ np.asarray(ground_velocity, dtype=float),
        "body_rates": np.asarray(body_rates, dtype=float),
        "t_release": float(t_release),
    }


def initial_flight_state(release_state: dict[str, Any]) -> np.ndarray:
    """Flight state at release: the UAV's motion, surfaces neutral, propeller stopped.

    ``release_state`` keys: ``position`` (UAV mass centre, ground frame, m), ``quaternion``
    (ground -> body, scalar first, as ``physics/rotation.py``; normalised here),
    ``body_velocity`` (m/s) and ``body_rates`` (rad/s) in UAV body axes, ``t_release``
    (s).  The multibody state's ``r_uav_ground``, ``quat_uav``, ``v_uav_body`` and
    ``omega_uav_body`` blocks are exactly these.
    """
    _check_release_state(release_state)
    y = np.zeros(FLIGHT_STATE_SIZE)
    y[F_R : F_R + 3] = release_state["position"]
    q = np.asarray(release_state["quaternion"], dtype=float)
    y[F_Q : F_Q + 4] = q / np.linalg.norm(q)
    y[F_V : F_V + 3] = release_state["body_velocity"]
    y[F_W : F_W + 3] = release_state["body_rates"]
    return y
