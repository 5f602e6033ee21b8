"""The UAV alone after release: 6-DOF flight with unfolding wings, propeller and control.

State (:data:`FLIGHT_STATE`, 17)
--------------------------------
======================  ====  ==========================================================
``r_ground``            3     mass centre, ground frame (x along track, y up, z cross), m
``quat``                4     ground -> body quaternion, scalar first (``physics/rotation``)
``v_body``              3     mass-centre velocity, body axes, m/s
``omega_body``          3     angular velocity, body axes, rad/s
``delta_left``          1     left surface deflection, rad (trailing edge down +)
``delta_right``         1     right surface deflection, rad
``rotor_speed``         1     propeller speed, rev/s
``gamma_integral``      1     integrator of the flight-path loop, rad s
======================  ====  ==========================================================

Body axes are the project's (x nose, y top, z right wing); the height is ``y[1]``, so
the ground event and the batch integrator read it directly (:data:`F_HEIGHT`).  The
wing deployment fraction is not a state: it is the closed-form torsion-spring law of
``physics.uav_flight.wing_fraction`` of the time since release ``p[FP_T_RELEASE]``.

Equations of motion
-------------------
The generated one-body Kane kernel ``_generated/rigid_eom.mass_forcing`` with zero
added mass, ``m_total`` = UAV mass, ``i_total_ax`` = ``I_xx`` and ``i_total_tr`` =
``I_zz`` (pitch).  That kernel is axisymmetric; the deployed UAV is not (``I_yy !=
I_zz``), so the exact principal-axis Euler terms of the difference ``dI = I_yy - I_zz``
are added to its output::

    M[4, 4] += dI,   f[3] += dI w_y w_z,   f[5] -= dI w_x w_y

(``tests/unit/test_uav_flight_eom.py`` checks the sum against Newton-Euler with a full
principal inertia).  The inertia moves linearly with the deployment fraction from the
folded ``uav.inertia`` to ``flight.wing.inertia_deployed``; its rate enters as
``-dI/dt w`` in the moment, and the panels' own relative angular momentum is taken to
cancel (the paper's complementary spring torques).  The mass centre does not move.

Loads: ``(1 - eta)`` folded-body loads (``physics.uav_aero``) + ``eta`` deployed
aerodynamics (``physics.uav_flight``) from the velocity relative to the air at the
mass centre (``wind_at`` at the UAV's height), propeller thrust along ``+x`` and its
reaction torque about ``x``, gravity.

Parameters (:data:`FLIGHT_PARAMS`) are a separate vector from ``layout.PARAMS``;
:func:`pack_flight_params` is the only reader of the scenario.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from airdropsim.models._generated.rigid_eom import mass_forcing
from airdropsim.models.layout import Layout
from airdropsim.physics import control as C
from airdropsim.physics import uav_flight as A
from airdropsim.physics.atmosphere import isa_density
from airdropsim.physics.rotation import (
    dcm_to_pitch_yaw_roll,
    quat_from_axis_angle,
    quat_from_pitch_yaw_roll,
    quat_multiply,
    quat_rate,
    quat_to_dcm,
)
from airdropsim.physics.uav_aero import folded_uav_loads
from airdropsim.physics.wind import pack_wind_params, wind_at
from airdropsim.scenario.schema import Scenario

__all__ = [
    "FLIGHT_PARAMS",
    "FLIGHT_STATE",
    "FLIGHT_STATE_SIZE",
    "N_FLIGHT_PARAMS",
    "DIAGNOSTICS",
    "TrimResult",
    "diagnostics",
    "initial_flight_state",
    "linear_modes",
    "pack_flight_params",
    "release_heading",
    "release_state_from_ground",
    "rhs",
    "trim_level_flight",
]

# --- state -------------------------------------------------------------------------
FLIGHT_STATE = Layout()
F_R = FLIGHT_STATE.add("r_ground", 3)
F_Q = FLIGHT_STATE.add("quat", 4)
F_V = FLIGHT_STATE.add("v_body", 3)
F_W = FLIGHT_STATE.add("omega_body", 3)
F_DL = FLIGHT_STATE.add("delta_left")
F_DR = FLIGHT_STATE.add("delta_right")
F_N = FLIGHT_STATE.add("rotor_speed")
F_GI = FLIGHT_STATE.add("gamma_integral")
FLIGHT_STATE_SIZE = FLIGHT_STATE.size
F_HEIGHT = F_R + 1

# --- parameters --------------------------------------------------------------------
FLIGHT_PARAMS = Layout()
FP_MASS = FLIGHT_PARAMS.add("mass")
FP_I_FOLDED = FLIGHT_PARAMS.add("inertia_folded", 3)
FP_I_DEPLOYED = FLIGHT_PARAMS.add("inertia_deployed", 3)
FP_GRAVITY = FLIGHT_PARAMS.add("gravity")
FP_VACUUM = FLIGHT_PARAMS.add("vacuum")
FP_GROUND_ELEVATION = FLIGHT_PARAMS.add("ground_elevation")
FP_FOLDED = FLIGHT_PARAMS.add("folded_aero", 8)  # length, diameter, CA, CNa, Cdc, xcp, Cmq, Clp
FP_AERO = FLIGHT_PARAMS.add("aero", A.N_AERO)
FP_PROP = FLIGHT_PARAMS.add("propeller", A.N_PROP)
FP_CTRL = FLIGHT_PARAMS.add("control", C.N_CTRL)
FP_T_RELEASE = FLIGHT_PARAMS.add("t_release")  # s
FP_DEPLOY_OMEGA = FLIGHT_PARAMS.add("deploy_omega")  # rad/s
FP_DEPLOY_PRELOAD = FLIGHT_PARAMS.add("deploy_preload")  # rad
FP_T_DEPLOY = FLIGHT_PARAMS.add("t_deploy")  # s after release (derived)
FP_MOTOR_START = FLIGHT_PARAMS.add("motor_start")  # s after release
FP_ENGAGE = FLIGHT_PARAMS.add("control_engage")  # s after release
FP_ACT_TAU = FLIGHT_PARAMS.add("actuator_tau")  # s
FP_ACT_LIMIT = FLIGHT_PARAMS.add("actuator_limit")  # rad
FP_ALPHA_CLMAX = FLIGHT_PARAMS.add("alpha_cl_max")  # rad (derived)
FP_CL_MAX = FLIGHT_PARAMS.add("cl_max")  # - (derived)
N_FLIGHT_PARAMS = FLIGHT_PARAMS.size

# --- diagnostics (outputs of the right-hand side) ----------------------------------
DIAGNOSTICS = (
    "airspeed",
    "alpha",
    "beta",
    "gamma",
    "load_factor",
    "wing_fraction",
    "delta_e",
    "delta_a",
    "throttle",
    "thrust",
    "n_cmd",
    "alpha_cmd",
    "qbar",
    "delta_e_cmd",
    "delta_a_cmd",
)
D_AIRSPEED = 0
D_ALPHA = 1
D_BETA = 2
D_GAMMA = 3
D_LOAD_FACTOR = 4
D_ETA = 5
D_DELTA_E = 6
D_DELTA_A = 7
D_THROTTLE = 8
D_THRUST = 9
D_N_CMD = 10
D_ALPHA_CMD = 11
D_QBAR = 12
D_DE_CMD = 13
D_DA_CMD = 14
N_DIAG = len(DIAGNOSTICS)


@numba.njit(cache=True, nogil=True)
def _evaluate(t, y, p, wind_p, turb_t0, turb_dt, turb_table, dydt, diag):
    c_nb = np.empty((3, 3))
    quat_to_dcm(y[F_Q : F_Q + 4], c_nb)
    v = y[F_V : F_V + 3]
    w = y[F_W : F_W + 3]
    h = y[F_HEIGHT]
    rho = 0.0 if p[FP_VACUUM] > 0.5 else isa_density(h + p[FP_GROUND_ELEVATION])
    wind_g = wind_at(t, h, wind_p, turb_t0, turb_dt, turb_table)
    v_rel = v - c_nb.T @ wind_g
    tau = t - p[FP_T_RELEASE]
    eta, eta_rate = A.wing_fraction(tau, p[FP_DEPLOY_OMEGA], p[FP_DEPLOY_PRELOAD])
    d_l = y[F_DL]
    d_r = y[F_DR]
    de, da = C.elevon_split(d_l, d_r)
    aero = p[FP_AERO : FP_AERO + A.N_AERO]
    prop = p[FP_PROP : FP_PROP + A.N_PROP]
    ctrl = p[FP_CTRL : FP_CTRL + C.N_CTRL]

    f = np.zeros(3)
    m = np.zeros(3)
    if eta < 1.0:
        f_fold = np.empty(3)
        m_fold = np.empty(3)
        fp = FP_FOLDED
        folded_uav_loads(
            v_rel,
            w,
            rho,
            p[fp],
            p[fp + 1],
            p[fp + 2],
            p[fp + 3],
            p[fp + 4],
            p[fp + 5],
            p[fp + 6],
            p[fp + 7],
            f_fold,
            m_fold,
        )
        f += (1.0 - eta) * f_fold
        m += (1.0 - eta) * m_fold
    if eta > 0.0:
        f_dep = np.empty(3)
        m_dep = np.empty(3)
        A.deployed_loads(v_rel, w, rho, aero, de, da, f_dep, m_dep)
        f += eta * f_dep
        m += eta * m_dep
    n_rot = y[F_N]
    thrust, torque = A.propeller_thrust_torque(rho, n_rot, v_rel[0], prop)
    f[0] += thrust
    m[0] -= prop[A.PR_SPIN] * torque

    speed, alpha, beta = A.air_angles(v_rel)
    qbar = 0.5 * rho * speed * speed
    gamma = 0.0
    if speed > 1e-9:
        vy_air = c_nb[1, 0] * v_rel[0] + c_nb[1, 1] * v_rel[1] + c_nb[1, 2] * v_rel[2]
        gamma = math.asin(max(-1.0, min(1.0, vy_air / speed)))
    mass = p[FP_MASS]
    g = p[FP_GRAVITY]
    running = tau >= p[FP_MOTOR_START]
    if ctrl[C.K_MODE] < 0.5:
        de_cmd = ctrl[C.K_OL_DE]
        da_cmd = ctrl[C.K_OL_DA]
        thr = ctrl[C.K_OL_THR]
        gi_rate = 0.0
        n_cmd = math.nan
        alpha_cmd = math.nan
    else:
        engaged = tau >= p[FP_ENGAGE]
        b_x = np.empty(3)
        b_y = np.empty(3)
        b_z = np.empty(3)
        for k in range(3):
            b_x[k] = c_nb[k, 0]
            b_y[k] = c_nb[k, 1]
            b_z[k] = c_nb[k, 2]
        de_cmd, da_cmd, thr, gi_rate, n_cmd, alpha_cmd = C.pullup_law(
            engaged, gamma, y[F_GI], speed, qbar, alpha, w, b_x, b_y, b_z, mass, g, aero, ctrl
        )
    dl_cmd, dr_cmd = C.elevon_mix(de_cmd, da_cmd)
    tau_a = p[FP_ACT_TAU]
    lim = p[FP_ACT_LIMIT]
    dydt[F_DL] = C.actuator_rate(d_l, dl_cmd, tau_a, lim)
    dydt[F_DR] = C.actuator_rate(d_r, dr_cmd, tau_a, lim)
    dydt[F_N] = A.rotor_speed_rate(n_rot, thr, running, prop)
    dydt[F_GI] = gi_rate

    # inertia, linear in the deployment fraction; -dI/dt w in the moment
    ix = p[FP_I_FOLDED] + eta * (p[FP_I_DEPLOYED] - p[FP_I_FOLDED])
    iy = p[FP_I_FOLDED + 1] + eta * (p[FP_I_DEPLOYED + 1] - p[FP_I_FOLDED + 1])
    iz = p[FP_I_FOLDED + 2] + eta * (p[FP_I_DEPLOYED + 2] - p[FP_I_FOLDED + 2])
    for k in range(3):
        m[k] -= eta_rate * (p[FP_I_DEPLOYED + k] - p[FP_I_FOLDED + k]) * w[k]
    kp = np.zeros(7)
    kp[0] = mass
    kp[1] = ix
    kp[2] = iz
    loads = np.empty(9)
    loads[0] = -g * c_nb[1, 0]
    loads[1] = -g * c_nb[1, 1]
    loads[2] = -g * c_nb[1, 2]
    loads[3:6] = f
    loads[6:9] = m
    mm = np.empty((6, 6))
    ff = np.empty(6)
    mass_forcing(np.zeros(1), y[F_V : F_V + 6], kp, loads, mm, ff)
    d_i = iy - iz
    mm[4, 4] += d_i
    ff[3] += d_i * w[1] * w[2]
    ff[5] -= d_i * w[0] * w[1]
    udot = np.linalg.solve(mm, ff)
    dydt[F_R : F_R + 3] = c_nb @ v
    qd = np.empty(4)
    quat_rate(y[F_Q : F_Q + 4], w, qd)
    dydt[F_Q : F_Q + 4] = qd
    dydt[F_V : F_V + 6] = udot

    diag[D_AIRSPEED] = speed
    diag[D_ALPHA] = alpha
    diag[D_BETA] = beta
    diag[D_GAMMA] = gamma
    diag[D_LOAD_FACTOR] = f[1] / (mass * g)
    diag[D_ETA] = eta
    diag[D_DELTA_E] = de
    diag[D_DELTA_A] = da
    diag[D_THROTTLE] = thr if running else 0.0
    diag[D_THRUST] = thrust
    diag[D_N_CMD] = n_cmd
    diag[D_ALPHA_CMD] = alpha_cmd
    diag[D_QBAR] = qbar
    diag[D_DE_CMD] = de_cmd
    diag[D_DA_CMD] = da_cmd


@numba.njit(cache=True, nogil=True)
def rhs(t, y, p, wind_p, turb_t0, turb_dt, turb_table, dydt):
    """Right-hand side of the post-release flight model; fills ``dydt``."""
    diag = np.empty(N_DIAG)
    _evaluate(t, y, p, wind_p, turb_t0, turb_dt, turb_table, dydt, diag)


@numba.njit(cache=True, nogil=True)
def _diagnostics_many(t, y, p, wind_p, turb_t0, turb_dt, turb_table, out):
    d = np.empty(y.shape[1])
    row = np.empty(y.shape[1])
    diag = np.empty(N_DIAG)
    for i in range(y.shape[0]):
        row[:] = y[i]
        _evaluate(t[i], row, p, wind_p, turb_t0, turb_dt, turb_table, d, diag)
        out[i, :] = diag


def diagnostics(
    t: np.ndarray,
    y: np.ndarray,
    p: np.ndarray,
    wind_p: np.ndarray | None = None,
    turbulence: tuple[float, float, np.ndarray] | None = None,
) -> dict[str, np.ndarray]:
    """Output quantities (SI, radians) of :data:`DIAGNOSTICS` for states ``y`` (n, 17)."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    y = np.atleast_2d(np.asarray(y, dtype=float))
    wp = pack_wind_params() if wind_p is None else wind_p
    t0, dt, table = (0.0, 1.0, np.zeros((1, 3))) if turbulence is None else turbulence
    out = np.empty((len(t), N_DIAG))
    _diagnostics_many(t, y, p, wp, t0, dt, table, out)
    return {name: out[:, i] for i, name in enumerate(DIAGNOSTICS)}


# ------------------------------------------------------------------ parameters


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
    p[FP_VACUUM] = 1.0 if scenario.atmosphere.model == "vacuum" else 0.0
    p[FP_GROUND_ELEVATION] = scenario.atmosphere.ground_elevation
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
    if trim and p[FP_VACUUM] < 0.5:
        tr = trim_level_flight(p, fl.control.cruise_speed, max(height, 0.0))
        if np.isfinite(tr.throttle):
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


# ------------------------------------------------------------------ trim


@dataclass
class TrimResult:
    """Steady, straight, level flight with fixed controls (open loop)."""

    speed: float  # m/s
    height: float  # m
    alpha: float  # rad
    beta: float  # rad
    pitch: float  # rad (output chart)
    yaw: float  # rad
    roll: float  # rad
    delta_e: float  # rad
    delta_a: float  # rad
    throttle: float  # -
    rotor_speed: float  # rev/s
    thrust: float  # N
    state: np.ndarray  # flight state
    params: np.ndarray  # open-loop parameter vector holding the trim controls
    residual: float  # largest |acceleration| left, m/s^2 or rad/s^2
    converged: bool


def _open_loop(p: np.ndarray, delta_e: float, delta_a: float, throttle: float) -> np.ndarray:
    q = p.copy()
    _set_open_loop(q, delta_e, delta_a, throttle)
    return q


@numba.njit(cache=True, nogil=True)
def _set_open_loop(q, delta_e, delta_a, throttle):
    """Turn the parameter vector ``q`` (in place) into the open-loop trim vector."""
    q[FP_T_RELEASE] = -1e6  # long after release: wings deployed, motor running
    q[FP_CTRL + C.K_MODE] = C.MODE_OPEN_LOOP
    q[FP_CTRL + C.K_OL_DE] = delta_e
    q[FP_CTRL + C.K_OL_DA] = delta_a
    q[FP_CTRL + C.K_OL_THR] = throttle


@numba.njit(cache=True, nogil=True)
def _hamilton(a1, b1, c1, d1, a2, b2, c2, d2, out):
    """``out = p q`` (scalar first), term for term as ``physics.rotation.quat_multiply``."""
    out[0] = a1 * a2 - b1 * b2 - c1 * c2 - d1 * d2
    out[1] = a1 * b2 + b1 * a2 + c1 * d2 - d1 * c2
    out[2] = a1 * c2 - b1 * d2 + c1 * a2 + d1 * b2
    out[3] = a1 * d2 + b1 * c2 - c1 * b2 + d1 * a2


@numba.njit(cache=True, nogil=True)
def _quat_pitch_yaw_roll(pitch, yaw, roll, out):
    """Compiled ``physics.rotation.quat_from_pitch_yaw_roll`` (Z-Y-X chart) into ``out``.

    ``qz(pitch) qy(yaw) qx(roll)``: about ground z, then the new y, then the new x.
    """
    cz = math.cos(pitch / 2)
    sz = math.sin(pitch / 2)
    cy = math.cos(yaw / 2)
    sy = math.sin(yaw / 2)
    cx = math.cos(roll / 2)
    sx = math.sin(roll / 2)
    zy = np.empty(4)
    _hamilton(cz, 0.0 * sz, 0.0 * sz, 1.0 * sz, cy, 0.0 * sy, 1.0 * sy, 0.0 * sy, zy)
    _hamilton(zy[0], zy[1], zy[2], zy[3], cx, 1.0 * sx, 0.0 * sx, 0.0 * sx, out)


@numba.njit(cache=True, nogil=True)
def _fill_trim_state(q, x, speed, height, y):
    """Level-flight state of the trim unknowns ``x`` (pitch, yaw, roll, de, da, thr)."""
    for k in range(FLIGHT_STATE_SIZE):
        y[k] = 0.0
    y[F_R + 1] = height
    e = np.empty(4)
    _quat_pitch_yaw_roll(x[0], x[1], x[2], e)
    c = np.empty((3, 3))
    quat_to_dcm(e, c)
    for k in range(4):
        y[F_Q + k] = e[k]
    for k in range(3):  # c.T @ (speed, 0, 0)
        y[F_V + k] = c[0, k] * speed
    y[F_DL] = x[3] + x[4]
    y[F_DR] = x[3] - x[4]
    y[F_N] = x[5] * q[FP_PROP + A.PR_N_MAX]


@numba.njit(cache=True, nogil=True)
def _trim_residual(x, p, speed, height, wp, table, out):
    """Body accelerations (6) of the open-loop level-flight state of ``x``, into ``out``."""
    q = p.copy()
    _set_open_loop(q, x[3], x[4], x[5])
    y = np.empty(FLIGHT_STATE_SIZE)
    _fill_trim_state(q, x, speed, height, y)
    d = np.empty(FLIGHT_STATE_SIZE)
    rhs(0.0, y, q, wp, 0.0, 1.0, table, d)
    for k in range(6):
        out[k] = d[F_V + k]


#: Calm-air wind parameters of the trim (``pack_wind_params()``); only read by kernels.
_CALM_AIR = pack_wind_params()


def _trim_state(p, x, speed, height):
    y = np.empty(FLIGHT_STATE_SIZE)
    _fill_trim_state(p, np.asarray(x, dtype=np.float64), float(speed), float(height), y)
    return y


def trim_level_flight(p: np.ndarray, speed: float, height: float) -> TrimResult:
    """Trim straight and level flight along +x at ``speed`` (airspeed, calm air).

    Unknowns: pitch, yaw and roll of the output chart, the symmetric and differential
    deflections and the throttle; equations: the six body accelerations vanish with
    zero body rates (the propeller torque needs a little aileron and bank).  The
    residual is one compiled call (:func:`_trim_residual`).
    """
    from scipy.optimize import root

    p = np.ascontiguousarray(p, dtype=np.float64)
    speed = float(speed)
    height = float(height)
    wp = _CALM_AIR
    table = np.zeros((1, 3))
    aero = p[FP_AERO : FP_AERO + A.N_AERO]
    rho = float(isa_density(height + p[FP_GROUND_ELEVATION]))
    qs = 0.5 * rho * speed**2 * aero[A.A_S]
    cl = p[FP_MASS] * p[FP_GRAVITY] / qs
    alpha0 = (cl - aero[A.A_CL0]) / aero[A.A_CLA]
    de0 = -(aero[A.A_CM0] + aero[A.A_CMA] * alpha0) / aero[A.A_CMDE]
    x0 = np.array([alpha0, 0.0, 0.0, de0, 0.0, 0.7])

    def residual(x):
        out = np.empty(6)
        _trim_residual(x, p, speed, height, wp, table, out)
        return out

    sol = root(residual, x0, method="hybr", options={"xtol": 1e-12})
    x = sol.x
    res = float(np.max(np.abs(residual(x))))
    q = _open_loop(p, x[3], x[4], x[5])
    y = _trim_state(q, x, speed, height)
    diag = np.empty((1, N_DIAG))
    _diagnostics_many(np.zeros(1), y[None, :], q, wp, 0.0, 1.0, table, diag)
    return TrimResult(
        speed=speed,
        height=height,
        alpha=float(diag[0, D_ALPHA]),
        beta=float(diag[0, D_BETA]),
        pitch=float(x[0]),
        yaw=float(x[1]),
        roll=float(x[2]),
        delta_e=float(x[3]),
        delta_a=float(x[4]),
        throttle=float(x[5]),
        rotor_speed=float(y[F_N]),
        thrust=float(diag[0, D_THRUST]),
        state=y,
        params=q,
        residual=res,
        converged=bool(sol.success) and res < 1e-8 and 0.0 <= x[5] <= 1.0,
    )


# ------------------------------------------------------------------ linearisation

LONGITUDINAL = ("u", "w", "q", "theta")
LATERAL = ("v", "p", "r", "phi")


def _perturbed(y: np.ndarray, index: str, delta: float) -> np.ndarray:
    z = y.copy()
    e = z[F_Q : F_Q + 4]
    if index == "u":
        z[F_V] += delta
    elif index == "w":  # aircraft w is down: body -y
        z[F_V + 1] -= delta
    elif index == "v":  # aircraft v is right: body z
        z[F_V + 2] += delta
    elif index == "q":
        z[F_W + 2] += delta
    elif index == "p":
        z[F_W] += delta
    elif index == "r":  # aircraft r is about down: body -y
        z[F_W + 1] -= delta
    elif index == "theta":  # nose up about ground z
        z[F_Q : F_Q + 4] = quat_multiply(quat_from_axis_angle((0, 0, 1), delta), e)
    elif index == "phi":  # right wing down about the body x axis
        z[F_Q : F_Q + 4] = quat_multiply(e, quat_from_axis_angle((1, 0, 0), delta))
    return z


def _rates(d: np.ndarray) -> dict[str, float]:
    return {
        "u": d[F_V],
        "w": -d[F_V + 1],
        "v": d[F_V + 2],
        "q": d[F_W + 2],
        "p": d[F_W],
        "r": -d[F_W + 1],
    }


def linear_modes(trim: TrimResult, step: float = 1e-5) -> dict[str, Any]:
    """Numeric linearisation (central differences) of the open-loop airframe at ``trim``.

    Longitudinal states ``(u, w, q, theta)`` and lateral ``(v, p, r, phi)`` in aircraft
    axes; the controls are frozen at trim (actuator and rotor states unperturbed) and
    ``theta' = q``, ``phi' = p + r tan(theta)`` (small bank).  Returns both matrices, their
    eigenvalues and the short-period and phugoid frequency (rad/s) and damping ratio.
    """
    p = trim.params
    y0 = trim.state
    wp = pack_wind_params()
    table = np.zeros((1, 3))
    d = np.empty(FLIGHT_STATE_SIZE)

    def jac(names):
        n = len(names)
        a = np.zeros((n, n))
        for j, name in enumerate(names):
            cols = []
            for s in (step, -step):
                rhs(0.0, _perturbed(y0, name, s), p, wp, 0.0, 1.0, table, d)
                cols.append(_rates(d))
            for i, row in enumerate(names):
                if row in ("theta", "phi"):
                    continue
                a[i, j] = (cols[0][row] - cols[1][row]) / (2.0 * step)
        return a

    a_lon = jac(LONGITUDINAL)
    a_lon[3, 2] = 1.0
    a_lat = jac(LATERAL)
    a_lat[3, 1] = 1.0
    a_lat[3, 2] = math.tan(trim.pitch)
    ev_lon = np.linalg.eigvals(a_lon)
    ev_lat = np.linalg.eigvals(a_lat)
    cplx = sorted([e for e in ev_lon if e.imag > 0], key=abs)
    out: dict[str, Any] = {
        "A_longitudinal": a_lon,
        "A_lateral": a_lat,
        "eig_longitudinal": ev_lon,
        "eig_lateral": ev_lat,
    }
    if len(cplx) == 2:
        for name, e in (("phugoid", cplx[0]), ("short_period", cplx[1])):
            out[name] = {"omega_n": float(abs(e)), "zeta": float(-e.real / abs(e))}
    return out


def attitude_columns(y: np.ndarray) -> dict[str, np.ndarray]:
    """Pitch, yaw, roll (rad) of the output chart and ground velocity for states (n, 17)."""
    n = y.shape[0]
    dcm = np.empty((n, 3, 3))
    for i in range(n):
        quat_to_dcm(y[i, F_Q : F_Q + 4], dcm[i])
    pitch, yaw, roll = dcm_to_pitch_yaw_roll(dcm)
    v_ground = np.einsum("nij,nj->ni", dcm, y[:, F_V : F_V + 3])
    return {"pitch": pitch, "yaw": yaw, "roll": roll, "v_ground": v_ground, "dcm": dcm}
