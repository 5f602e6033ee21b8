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
``models/flight_params.py`` packs them (the only reader of the scenario) and
``models/flight_trim.py`` trims and linearises the airframe.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from airdropsim.models import work as W
from airdropsim.models._generated.rigid_eom import mass_forcing, solve_mass
from airdropsim.models.linalg import mtv_into, mv_into
from airdropsim.physics import control as C
from airdropsim.physics import uav_flight as A
from airdropsim.physics.environment import (
    Environment,
    air_density,
    calm_environment,
    wind_velocity_into,
)
from airdropsim.physics.layout import Layout
from airdropsim.physics.rotation import dcm_to_pitch_yaw_roll, quat_rate, quat_to_dcm
from airdropsim.physics.uav_aero import folded_uav_loads

__all__ = [
    "DIAGNOSTICS",
    "FLIGHT_PARAMS",
    "FLIGHT_STATE",
    "FLIGHT_STATE_SIZE",
    "N_FLIGHT_PARAMS",
    "attitude_columns",
    "diagnostics",
    "rhs",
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
DIAG = Layout()
D_AIRSPEED = DIAG.add("airspeed")  # m/s
D_ALPHA = DIAG.add("alpha")  # rad
D_BETA = DIAG.add("beta")  # rad
D_GAMMA = DIAG.add("gamma")  # rad, air-relative flight-path angle
D_LOAD_FACTOR = DIAG.add("load_factor")  # g, along body y (lift axis)
D_ETA = DIAG.add("wing_fraction")  # 0 folded .. 1 latched
D_DELTA_E = DIAG.add("delta_e")  # rad
D_DELTA_A = DIAG.add("delta_a")  # rad
D_THROTTLE = DIAG.add("throttle")  # 0..1
D_THRUST = DIAG.add("thrust")  # N
D_N_CMD = DIAG.add("n_cmd")  # g
D_ALPHA_CMD = DIAG.add("alpha_cmd")  # rad
D_QBAR = DIAG.add("qbar")  # Pa
D_DE_CMD = DIAG.add("delta_e_cmd")  # rad
D_DA_CMD = DIAG.add("delta_a_cmd")  # rad
#: The diagnostics' names, in their order (the output columns of the flight phase).
DIAGNOSTICS = tuple(DIAG.names())
N_DIAG = DIAG.size


@numba.njit(cache=True, nogil=True)
def _evaluate(t, y, p, env, dydt, diag, work):
    c_nb = work[W.WK_FL_DCM : W.WK_FL_DCM + 9].reshape((3, 3))
    quat_to_dcm(y[F_Q : F_Q + 4], c_nb)
    vecs = work[W.WK_FL_VECTORS : W.WK_FL_VECTORS + 36].reshape((12, 3))
    wind_g = vecs[0]  # the wind, ground axes
    wind_b = vecs[1]  # the wind, body axes
    v_rel = vecs[2]  # the velocity relative to the air, body axes
    f = vecs[3]  # the force and moment, body axes
    m = vecs[4]
    f_fold = vecs[5]  # the folded body's and the deployed aircraft's loads
    m_fold = vecs[6]
    f_dep = vecs[7]
    m_dep = vecs[8]
    b_x = vecs[9]  # the body axes in the ground frame (the pull-up law's)
    b_y = vecs[10]
    b_z = vecs[11]
    v = y[F_V : F_V + 3]
    w = y[F_W : F_W + 3]
    h = y[F_HEIGHT]
    rho = air_density(env, h)
    wind_velocity_into(env, t, h, wind_g)
    mtv_into(c_nb, wind_g, wind_b)
    for k in range(3):
        v_rel[k] = v[k] - wind_b[k]
    tau = t - p[FP_T_RELEASE]
    eta, eta_rate = A.wing_fraction(tau, p[FP_DEPLOY_OMEGA], p[FP_DEPLOY_PRELOAD])
    d_l = y[F_DL]
    d_r = y[F_DR]
    de, da = C.elevon_split(d_l, d_r)
    aero = p[FP_AERO : FP_AERO + A.N_AERO]
    prop = p[FP_PROP : FP_PROP + A.N_PROP]
    ctrl = p[FP_CTRL : FP_CTRL + C.N_CTRL]

    for k in range(3):
        f[k] = 0.0
        m[k] = 0.0
    if eta < 1.0:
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
        for k in range(3):
            f[k] += (1.0 - eta) * f_fold[k]
            m[k] += (1.0 - eta) * m_fold[k]
    if eta > 0.0:
        A.deployed_loads(v_rel, w, rho, aero, de, da, f_dep, m_dep)
        for k in range(3):
            f[k] += eta * f_dep[k]
            m[k] += eta * m_dep[k]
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
    kernel = work[W.WK_FL_KERNEL : W.WK_FL_KERNEL + 17]
    kp = kernel[0:7]
    loads = kernel[7:16]
    coords = kernel[16:17]  # the kernel has no coordinates (its one entry is unread)
    for k in range(7):
        kp[k] = 0.0
    coords[0] = 0.0
    kp[0] = mass
    kp[1] = ix
    kp[2] = iz
    loads[0] = -g * c_nb[1, 0]
    loads[1] = -g * c_nb[1, 1]
    loads[2] = -g * c_nb[1, 2]
    for k in range(3):
        loads[3 + k] = f[k]
        loads[6 + k] = m[k]
    mf = work[W.WK_FL_MASS : W.WK_FL_MASS + 42].reshape((7, 6))
    mm = mf[:6]
    ff = mf[6]
    mass_forcing(coords, y[F_V : F_V + 6], kp, loads, mm, ff)
    d_i = iy - iz
    mm[4, 4] += d_i
    ff[3] += d_i * w[1] * w[2]
    ff[5] -= d_i * w[0] * w[1]
    mv_into(c_nb, v, dydt[F_R : F_R + 3])
    quat_rate(y[F_Q : F_Q + 4], w, dydt[F_Q : F_Q + 4])
    solve_mass(mm, ff, dydt[F_V : F_V + 6])  # the rigid body's M, symmetric positive definite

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
def rhs(t, y, p, env, dydt, work):
    """Right-hand side of the post-release flight model; fills ``dydt`` (``work``: the
    scratch vector, ``models/work.py``)."""
    _evaluate(t, y, p, env, dydt, work[W.WK_FL_DIAG : W.WK_FL_DIAG + N_DIAG], work)


@numba.njit(cache=True, nogil=True)
def _diagnostics_many(t, y, p, env, out):
    d = np.empty(y.shape[1])
    row = np.empty(y.shape[1])
    diag = np.empty(N_DIAG)
    work = np.empty(W.WORK_SIZE)
    for i in range(y.shape[0]):
        row[:] = y[i]
        _evaluate(t[i], row, p, env, d, diag, work)
        out[i, :] = diag


@numba.njit(cache=True, nogil=True)
def uav_motion(y, p, dcm, r, v, w):
    """The UAV's motion: ``dcm`` (ground <- body), position and ground velocity (ground
    axes, m, m/s), body rates (body axes, rad/s)."""
    quat_to_dcm(y[F_Q : F_Q + 4], dcm)
    vb0 = y[F_V]
    vb1 = y[F_V + 1]
    vb2 = y[F_V + 2]
    for i in range(3):
        r[i] = y[F_R + i]
        v[i] = dcm[i, 0] * vb0 + dcm[i, 1] * vb1 + dcm[i, 2] * vb2
        w[i] = y[F_W + i]


@numba.njit(cache=True, nogil=True)
def uav_frame(y, p, q, vb):
    """The UAV's attitude quaternion (as integrated) and body-axis velocity, m/s."""
    for i in range(4):
        q[i] = y[F_Q + i]
    for i in range(3):
        vb[i] = y[F_V + i]


@numba.njit(cache=True, nogil=True)
def uav_height(y, p, dcm):
    """Height of the UAV mass centre above ground, m."""
    return y[F_HEIGHT]


@numba.njit(cache=True, nogil=True)
def canopy_point(y, p, r, v, work):
    """The canopy has left with the riser: not part of this model (NaN)."""
    for i in range(3):
        r[i] = np.nan
        v[i] = np.nan


@numba.njit(cache=True, nogil=True)
def acceleration_from(y, p, dydt, a, work):
    """Ground-frame acceleration of the UAV mass centre from ``dydt`` (of :func:`rhs`)."""
    dcm = work[W.WK_POINT_DCM : W.WK_POINT_DCM + 9].reshape((3, 3))
    quat_to_dcm(y[F_Q : F_Q + 4], dcm)
    w0 = y[F_W]
    w1 = y[F_W + 1]
    w2 = y[F_W + 2]
    v0 = y[F_V]
    v1 = y[F_V + 1]
    v2 = y[F_V + 2]
    ab0 = dydt[F_V] + (w1 * v2 - w2 * v1)
    ab1 = dydt[F_V + 1] + (w2 * v0 - w0 * v2)
    ab2 = dydt[F_V + 2] + (w0 * v1 - w1 * v0)
    for i in range(3):
        a[i] = dcm[i, 0] * ab0 + dcm[i, 1] * ab1 + dcm[i, 2] * ab2


@numba.njit(cache=True, nogil=True)
def riser_load(t, y, p, env, out, work):
    """No riser after the cut, N."""
    for i in range(3):
        out[i] = 0.0


def diagnostics(
    t: np.ndarray, y: np.ndarray, p: np.ndarray, env: Environment | None = None
) -> dict[str, np.ndarray]:
    """Output quantities (SI, radians) of :data:`DIAGNOSTICS` for states ``y`` (n, 17).

    ``env`` is the air (default: calm standard atmosphere above sea level).
    """
    t = np.atleast_1d(np.asarray(t, dtype=float))
    y = np.atleast_2d(np.asarray(y, dtype=float))
    env = calm_environment() if env is None else env
    out = np.empty((len(t), N_DIAG))
    _diagnostics_many(t, y, p, env, out)
    return {name: out[:, i] for i, name in enumerate(DIAGNOSTICS)}


def attitude_columns(y: np.ndarray) -> dict[str, np.ndarray]:
    """Pitch, yaw, roll (rad) of the output chart and ground velocity for states (n, 17)."""
    n = y.shape[0]
    dcm = np.empty((n, 3, 3))
    for i in range(n):
        quat_to_dcm(y[i, F_Q : F_Q + 4], dcm[i])
    pitch, yaw, roll = dcm_to_pitch_yaw_roll(dcm)
    v_ground = np.einsum("nij,nj->ni", dcm, y[:, F_V : F_V + 3])
    return {"pitch": pitch, "yaw": yaw, "roll": roll, "v_ground": v_ground, "dcm": dcm}


@numba.njit(cache=True, nogil=True)
def oscillators(t, y, p, env, osc, work):
    """No damped linear oscillators in this model's state (``models/oscillators.py``)."""
    return 0
