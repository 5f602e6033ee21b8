"""The 10-DOF parachute-UAV model with six canopy modes (Guo et al. 2026).

State layout: ``layout.MULTIBODY_STATE`` (34 entries).  The equations of motion are
the generated Kane kernel (``_generated/multibody_eom.py``); this module evaluates
the loads, assembles ``M u' = f``, and adds the attitude and modal kinematics.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from airdropsim.models import layout as L
from airdropsim.models import work as W
from airdropsim.models._generated.multibody_eom import dcm_uav_chute, mass_forcing, solve_mass
from airdropsim.models.deployment import deployment_attitude, deployment_velocity
from airdropsim.models.linalg import cross3, cross_into, mv_tuple
from airdropsim.models.loads import (
    chute_apparent_inertia,
    chute_apparent_mass,
    chute_loads,
    uav_folded_loads,
)
from airdropsim.models.oscillators import OS_OMEGA, OS_Q, OS_QD, OS_ZETA, OSC_SIZE
from airdropsim.models.uav_state import UavState, dcm_to_quat, rot_x
from airdropsim.physics.canopy import modal_accelerations
from airdropsim.physics.environment import (
    Environment,
    air_density,
    wind_acceleration_into,
    wind_velocity_into,
)
from airdropsim.physics.inflation import apparent_mass_scale, inflation_factor
from airdropsim.physics.rotation import (
    quat_from_pitch_yaw_roll,
    quat_multiply,
    quat_rate,
    quat_to_dcm,
)
from airdropsim.scenario.schema import Scenario


@numba.njit(cache=True, nogil=True)
def _frames(y, work):
    """Direction cosines: ground<-UAV and ground<-chute, and the chute coords.

    Views of the scratch vector ``work`` (``models/work.py``); nothing is allocated.
    """
    mats = work[W.WK_MB_FRAMES : W.WK_MB_FRAMES + 27].reshape((3, 3, 3))
    c_nb = mats[0]
    c_bc = mats[1]
    c_nc = mats[2]
    quat_to_dcm(y[L.S_Q_UAV : L.S_Q_UAV + 4], c_nb)
    coords = work[W.WK_MB_COORDS : W.WK_MB_COORDS + 5]
    coords[0] = y[L.S_BEARING_ANGLE]
    e = y[L.S_Q_CHUTE : L.S_Q_CHUTE + 4]
    n = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2] + e[3] * e[3])
    for i in range(4):
        coords[1 + i] = e[i] / n
    dcm_uav_chute(coords, c_bc)
    for i in range(3):
        for j in range(3):
            c_nc[i, j] = c_nb[i, 0] * c_bc[0, j] + c_nb[i, 1] * c_bc[1, j] + c_nb[i, 2] * c_bc[2, j]
    return c_nb, c_nc, coords


@numba.njit(cache=True, nogil=True)
def kinematics(y, p, work):
    """Ground-frame positions and velocities of the joint and canopy centre.

    Returns ``(c_nb, c_nc, coords, v_uav, w_b, w_c, r_joint, r_can, v_can)`` where
    ``r_joint`` and ``r_can`` are relative to the UAV mass centre (joint) and to the
    joint (canopy centre), all in ground axes: views of the scratch vector ``work``.
    """
    c_nb, c_nc, coords = _frames(y, work)
    vecs = work[W.WK_MB_VECTORS : W.WK_MB_VECTORS + 18].reshape((6, 3))
    v_uav = vecs[0]
    w_b = vecs[1]
    w_c = vecs[2]
    r_joint = vecs[3]
    r_can = vecs[4]
    v_can = vecs[5]
    vb = y[L.S_V_UAV : L.S_V_UAV + 3]
    wb = y[L.S_W_UAV : L.S_W_UAV + 3]
    wr = y[L.S_W_REL : L.S_W_REL + 3]
    rate = y[L.S_BEARING_RATE]
    for i in range(3):
        v_uav[i] = c_nb[i, 0] * vb[0] + c_nb[i, 1] * vb[1] + c_nb[i, 2] * vb[2]
        w_b[i] = c_nb[i, 0] * wb[0] + c_nb[i, 1] * wb[1] + c_nb[i, 2] * wb[2]
        w_rel = c_nc[i, 0] * wr[0] + c_nc[i, 1] * wr[1] + c_nc[i, 2] * wr[2]
        w_c[i] = w_b[i] + rate * c_nb[i, 0] + w_rel
        r_joint[i] = -p[L.P_L_JOINT] * c_nb[i, 0]
        r_can[i] = -p[L.P_L_ADDED] * c_nc[i, 0]
    # v_can = (v_uav + w_b x r_joint) + w_c x r_can
    v_can[0] = v_uav[0] + (w_b[1] * r_joint[2] - w_b[2] * r_joint[1])
    v_can[1] = v_uav[1] + (w_b[2] * r_joint[0] - w_b[0] * r_joint[2])
    v_can[2] = v_uav[2] + (w_b[0] * r_joint[1] - w_b[1] * r_joint[0])
    v_can[0] += w_c[1] * r_can[2] - w_c[2] * r_can[1]
    v_can[1] += w_c[2] * r_can[0] - w_c[0] * r_can[2]
    v_can[2] += w_c[0] * r_can[1] - w_c[1] * r_can[0]
    return c_nb, c_nc, coords, v_uav, w_b, w_c, r_joint, r_can, v_can


@numba.njit(cache=True, nogil=True)
def rhs(t, y, p, env, dydt, work):
    """Right-hand side ``dy/dt`` of the multibody model; fills ``dydt``.

    ``work`` is the scratch vector (``models/work.py``).  Returns the chute aerodynamic
    force in ground axes (a tuple of three floats, N; for the riser force) and the
    apparent mass, kg.
    """
    c_nb, c_nc, coords, v_uav, w_b, w_c, r_joint, r_can, v_can = kinematics(y, p, work)
    h_uav = y[L.S_R_UAV + 1]
    h_can = h_uav + r_joint[1] + r_can[1]
    rho_u = air_density(env, h_uav)
    rho_c = air_density(env, h_can)
    air = work[W.WK_MB_AIR : W.WK_MB_AIR + 9]
    wind_u = air[0:3]
    wind_c = air[3:6]
    a_air = air[6:9]
    wind_velocity_into(env, t, h_uav, wind_u)
    wind_velocity_into(env, t, h_can, wind_c)

    ws = work[W.WK_MB_LOADS : W.WK_MB_LOADS + 57]  # the loads and the kernel inputs
    f_u = ws[0:3]
    t_u = ws[3:6]
    f_c = ws[6:9]
    t_c = ws[9:12]
    f_modal = ws[12:18]
    v_rel_u = ws[18:21]  # UAV velocity relative to the air, UAV axes
    v_rel_c = ws[21:24]  # canopy-centre velocity relative to the air, chute axes
    kp = ws[24 : 24 + L.N_KERNEL_PARAMS]
    loads = ws[41:57]
    for i in range(3):
        v_rel_u[i] = (
            c_nb[0, i] * (v_uav[0] - wind_u[0])
            + c_nb[1, i] * (v_uav[1] - wind_u[1])
            + c_nb[2, i] * (v_uav[2] - wind_u[2])
        )
        v_rel_c[i] = (
            c_nc[0, i] * (v_can[0] - wind_c[0])
            + c_nc[1, i] * (v_can[1] - wind_c[1])
            + c_nc[2, i] * (v_can[2] - wind_c[2])
        )
    uav_folded_loads(p, v_rel_u, y[L.S_W_UAV : L.S_W_UAV + 3], rho_u, f_u, t_u)
    q_m = y[L.S_MODE_Q : L.S_MODE_Q + 6]
    qd_m = y[L.S_MODE_QD : L.S_MODE_QD + 6]
    modes_on = p[L.P_MODES_ON] > 0.5
    # reduced-order inflation: drag area f S0, apparent mass f^1.5 m_a (factor 1 when off)
    f_infl, df_infl = inflation_factor(
        t, p[L.P_INFL_T0], p[L.P_INFL_TF], p[L.P_INFL_EXP], p[L.P_INFL_F0]
    )
    qbar_c = chute_loads(p, v_rel_c, rho_c, f_infl, modes_on, q_m, qd_m, f_c, t_c, f_modal)

    kp[:] = p[: L.N_KERNEL_PARAMS]
    if p[L.P_CH_APPARENT] > 0.5:
        m_a = chute_apparent_mass(p, rho_c)
        s_a, ds_a = apparent_mass_scale(f_infl, df_infl)
        if ds_a != 0.0 and p[L.P_INFL_MOMENTUM] > 0.5:
            for i in range(3):  # momentum of the air taken up, -dm_a/dt v_rel
                f_c[i] -= (m_a * ds_a) * v_rel_c[i]
        m_a *= s_a
        # reaction on the acceleration relative to the air: the kernel's added_mass
        # body holds -m_a a, the air's own acceleration enters as +m_a Dw/Dt
        wind_acceleration_into(env, t, h_can, a_air)
        for i in range(3):
            f_c[i] += m_a * (c_nc[0, i] * a_air[0] + c_nc[1, i] * a_air[1] + c_nc[2, i] * a_air[2])
        i_a_ax, i_a_tr = chute_apparent_inertia(p, m_a)
        kp[L.P_M_ADDED] = m_a
        kp[L.P_I_ADDED_AX] = i_a_ax
        kp[L.P_I_ADDED_TR] = i_a_tr
    g = p[L.P_GRAVITY]
    loads[0] = -g * c_nb[1, 0]
    loads[1] = -g * c_nb[1, 1]
    loads[2] = -g * c_nb[1, 2]
    loads[3:6] = f_u
    loads[6:9] = t_u
    loads[9] = -p[L.P_BEARING_FRICTION] * y[L.S_BEARING_RATE]
    loads[10:13] = f_c
    loads[13:16] = t_c
    mf = work[W.WK_MB_MASS : W.WK_MB_MASS + 110].reshape((11, 10))
    mass = mf[:10]
    forcing = mf[10]
    mass_forcing(coords, y[L.S_SPEEDS : L.S_SPEEDS + 10], kp, loads, mass, forcing)
    solve_mass(mass, forcing, dydt[L.S_SPEEDS : L.S_SPEEDS + 10])

    dydt[L.S_R_UAV : L.S_R_UAV + 3] = v_uav
    quat_rate(
        y[L.S_Q_UAV : L.S_Q_UAV + 4], y[L.S_W_UAV : L.S_W_UAV + 3], dydt[L.S_Q_UAV : L.S_Q_UAV + 4]
    )
    dydt[L.S_BEARING_ANGLE] = y[L.S_BEARING_RATE]
    quat_rate(
        y[L.S_Q_CHUTE : L.S_Q_CHUTE + 4],
        y[L.S_W_REL : L.S_W_REL + 3],
        dydt[L.S_Q_CHUTE : L.S_Q_CHUTE + 4],
    )
    dydt[L.S_MODE_Q : L.S_MODE_Q + 6] = qd_m
    acc = dydt[L.S_MODE_QD : L.S_MODE_QD + 6]
    if modes_on:
        modal_accelerations(
            q_m,
            qd_m,
            f_modal,
            p[L.P_OMEGA_N : L.P_OMEGA_N + 6],
            p[L.P_ZETA : L.P_ZETA + 6],
            p[L.P_MODAL_MASS : L.P_MODAL_MASS + 6],
            qbar_c / p[L.P_MODE_QBAR],
            acc,
        )
    else:
        acc[:] = 0.0
    return mv_tuple(c_nc, f_c), kp[L.P_M_ADDED]


@numba.njit(cache=True, nogil=True)
def oscillators(t, y, p, env, osc, work):
    """The six canopy modes as damped linear oscillators (``models/oscillators.py``).

    ``w = w_n sqrt(qbar / qbar_ref)`` at the canopy's dynamic pressure in the state
    ``(t, y)``, as ``physics.canopy.modal_accelerations``; 0 oscillators with the modes
    off.
    """
    if p[L.P_MODES_ON] < 0.5:
        return 0
    c_nb, c_nc, coords, v_uav, w_b, w_c, r_joint, r_can, v_can = kinematics(y, p, work)
    h_can = y[L.S_R_UAV + 1] + r_joint[1] + r_can[1]
    rho = air_density(env, h_can)
    wind = work[W.WK_MB_AIR + 3 : W.WK_MB_AIR + 6]
    wind_velocity_into(env, t, h_can, wind)
    speed2 = 0.0
    for i in range(3):
        speed2 += (v_can[i] - wind[i]) ** 2
    ratio = 0.5 * rho * speed2 / p[L.P_MODE_QBAR]
    r = math.sqrt(ratio) if ratio > 0.0 else 0.0
    for i in range(6):
        row = i * OSC_SIZE
        osc[row + OS_Q] = L.S_MODE_Q + i
        osc[row + OS_QD] = L.S_MODE_QD + i
        osc[row + OS_OMEGA] = p[L.P_OMEGA_N + i] * r
        osc[row + OS_ZETA] = p[L.P_ZETA + i]
    return 6


@numba.njit(cache=True, nogil=True)
def riser_force(t, y, p, env, work):
    """Force of the riser on the chute at the joint, ground axes, N (a new array: an
    output column, off the integrator's hot path).

    From the chute's momentum balance: ``(m_c + m_a) a_c = m_c g + F_aero + F_riser``.
    """
    dydt = work[W.WK_DYDT : W.WK_DYDT + y.shape[0]]
    f_ground, m_a = rhs(t, y, p, env, dydt, work)
    f_aero = np.empty(3)
    for i in range(3):
        f_aero[i] = f_ground[i]
    c_nb, c_nc, coords, v_uav, w_b, w_c, r_joint, r_can, v_can = kinematics(y, p, work)
    ud = dydt[L.S_SPEEDS : L.S_SPEEDS + 10]
    tmp = np.empty(3)
    tmp2 = np.empty(3)
    cross_into(y[L.S_W_UAV : L.S_W_UAV + 3], y[L.S_V_UAV : L.S_V_UAV + 3], tmp)
    a_uav = c_nb @ (ud[0:3] + tmp)
    alpha_b = c_nb @ ud[3:6]
    x_b = c_nb[:, 0]
    cross_into(alpha_b, r_joint, tmp)
    cross_into(w_b, r_joint, tmp2)
    a_joint = a_uav + tmp
    cross_into(w_b, tmp2, tmp)
    a_joint += tmp
    w_r = w_b + y[L.S_BEARING_RATE] * x_b
    cross_into(w_b, y[L.S_BEARING_RATE] * x_b, tmp)
    alpha_r = alpha_b + ud[6] * x_b + tmp
    w_rel = c_nc @ y[L.S_W_REL : L.S_W_REL + 3].copy()  # contiguous for numba matmul
    cross_into(w_r, w_rel, tmp)
    alpha_c = alpha_r + c_nc @ ud[7:10] + tmp
    cross_into(alpha_c, r_can, tmp)
    cross_into(w_c, r_can, tmp2)
    a_can = a_joint + tmp
    cross_into(w_c, tmp2, tmp)
    a_can += tmp
    gvec = np.zeros(3)
    gvec[1] = -p[L.P_GRAVITY]
    return (p[L.P_M_CHUTE] + m_a) * a_can - p[L.P_M_CHUTE] * gvec - f_aero


@numba.njit(cache=True, nogil=True)
def uav_motion(y, p, dcm, r, v, w):
    """The UAV's own motion: ``dcm`` (ground <- UAV axes), mass-centre position ``r`` and
    ground velocity ``v`` (ground axes, m, m/s), angular velocity ``w`` (UAV axes, rad/s)."""
    quat_to_dcm(y[L.S_Q_UAV : L.S_Q_UAV + 4], dcm)
    vb0 = y[L.S_V_UAV]
    vb1 = y[L.S_V_UAV + 1]
    vb2 = y[L.S_V_UAV + 2]
    for i in range(3):
        r[i] = y[L.S_R_UAV + i]
        v[i] = dcm[i, 0] * vb0 + dcm[i, 1] * vb1 + dcm[i, 2] * vb2
        w[i] = y[L.S_W_UAV + i]


@numba.njit(cache=True, nogil=True)
def uav_frame(y, p, q, vb):
    """The UAV's attitude quaternion (ground -> body, as integrated) into ``q`` and its
    mass-centre velocity in body axes into ``vb`` (m/s): the state's own numbers."""
    for i in range(4):
        q[i] = y[L.S_Q_UAV + i]
    for i in range(3):
        vb[i] = y[L.S_V_UAV + i]


@numba.njit(cache=True, nogil=True)
def uav_height(y, p, dcm):
    """Height of the UAV mass centre above ground, m (``dcm`` unused scratch)."""
    return y[L.S_R_UAV + 1]


@numba.njit(cache=True, nogil=True)
def canopy_point(y, p, r, v, work):
    """Ground position ``r`` and velocity ``v`` of the canopy centre, m and m/s."""
    c_nb, c_nc, coords, v_uav, w_b, w_c, r_joint, r_can, v_can = kinematics(y, p, work)
    for i in range(3):
        r[i] = y[L.S_R_UAV + i] + r_joint[i] + r_can[i]
        v[i] = v_can[i]


@numba.njit(cache=True, nogil=True)
def acceleration_from(y, p, dydt, a, work):
    """Ground-frame acceleration ``a`` of the UAV mass centre from the state derivative
    ``dydt`` (of :func:`rhs`), m/s^2."""
    dcm = work[W.WK_POINT_DCM : W.WK_POINT_DCM + 9].reshape((3, 3))
    quat_to_dcm(y[L.S_Q_UAV : L.S_Q_UAV + 4], dcm)
    wb = y[L.S_W_UAV : L.S_W_UAV + 3]
    vb = y[L.S_V_UAV : L.S_V_UAV + 3]
    ab = work[W.WK_POINT_VECTOR : W.WK_POINT_VECTOR + 3]
    cross_into(wb, vb, ab)
    for i in range(3):
        ab[i] += dydt[L.S_V_UAV + i]
    for i in range(3):
        a[i] = dcm[i, 0] * ab[0] + dcm[i, 1] * ab[1] + dcm[i, 2] * ab[2]


@numba.njit(cache=True, nogil=True)
def riser_load(t, y, p, env, out, work):
    """The riser force on the chute (:func:`riser_force`, ground axes, N) into ``out``."""
    f = riser_force(t, y, p, env, work)
    for i in range(3):
        out[i] = f[i]


def extra_columns(y: np.ndarray) -> dict[str, np.ndarray]:
    """Output columns of this model only: the swivel angle (deg) and the six modes (m)."""
    cols = {"bearing_angle": np.degrees(y[:, L.S_BEARING_ANGLE])}
    for i in range(6):
        cols[f"q{i + 1}"] = y[:, L.S_MODE_Q + i]
    return cols


def initial_state(scenario: Scenario, p: np.ndarray, env: Environment) -> np.ndarray:
    """State at ejection: the ``[deployment]`` state, the chute at its given angles, the
    modes at static equilibrium under the initial load (``modes.initial``)."""
    d = scenario.deployment
    y = np.zeros(L.MULTIBODY_STATE_SIZE)
    y[L.S_R_UAV + 1] = d.altitude
    q = deployment_attitude(scenario)
    y[L.S_Q_UAV : L.S_Q_UAV + 4] = q
    y[L.S_Q_CHUTE : L.S_Q_CHUTE + 4] = quat_multiply(
        quat_from_pitch_yaw_roll(math.radians(d.chute_pitch), 0.0, 0.0),
        quat_from_pitch_yaw_roll(0.0, math.radians(d.chute_yaw), 0.0),
    )
    c_nb = np.empty((3, 3))
    quat_to_dcm(q, c_nb)
    y[L.S_V_UAV : L.S_V_UAV + 3] = c_nb.T @ deployment_velocity(scenario)
    modes = scenario.parachute.modes
    if modes.enabled and modes.initial == "equilibrium":
        modal_equilibrium(y, p, env)
    return y


def modal_equilibrium(
    y: np.ndarray, p: np.ndarray, env: Environment, t: float = 0.0, iterations: int = 8
) -> None:
    """Set the modal displacements to their static equilibrium under the load of ``y``
    at time ``t`` (s).

    Fixed-point iteration ``q <- q + q''(q) / w^2`` (the load depends weakly on ``q``
    through the incidence shift), in the air of ``env`` without its turbulence (the
    equilibrium is that of the mean load; a discrete gust active at ``t`` is in it).
    ``w`` is each mode's stiffness in the state ``y``, ``w_n sqrt(qbar / qbar_ref)`` at
    the canopy's dynamic pressure (:func:`oscillators`): with ``w_n`` alone the
    iteration contracts only by ``1 - qbar / qbar_ref`` per step, which left a start
    under a settled canopy (``qbar`` a tenth of the ejection's) at 44 % of its
    equilibrium after the 8 steps, and diverges above twice the reference pressure.
    Modes without stiffness (no air) keep their displacement.
    """
    steady = env._replace(turb_t0=0.0, turb_dt=1.0, turbulence=np.zeros((1, 3)))
    _settle_modes(float(t), y, p, steady, int(iterations))


@numba.njit(cache=True, nogil=True)
def _settle_modes(t, y, p, env, iterations):
    """The iteration of :func:`modal_equilibrium` (compiled: it calls the right-hand
    side ``iterations`` times)."""
    d = np.empty_like(y)
    work = np.empty(W.WORK_SIZE)
    osc = np.zeros(6 * OSC_SIZE)
    if oscillators(t, y, p, env, osc, work) == 0:
        return
    omega2 = np.empty(6)
    for i in range(6):
        omega2[i] = osc[i * OSC_SIZE + OS_OMEGA] ** 2
    for _ in range(iterations):
        rhs(t, y, p, env, d, work)
        for i in range(6):
            if omega2[i] > 0.0:
                y[L.S_MODE_Q + i] += d[L.S_MODE_QD + i] / omega2[i]


def state_from_uav(
    u: UavState,
    chute_axis: np.ndarray,
    omega_chute: np.ndarray | None,
    p: np.ndarray,
    *,
    bearing_angle: float = 0.0,
    bearing_rate: float = 0.0,
    modal_q: np.ndarray | None = None,
    modal_qdot: np.ndarray | None = None,
) -> np.ndarray:
    """Multibody state from the UAV state and the chute's direction and rate.

    Parameters
    ----------
    u : UavState
    chute_axis : (3,) array
        Chute axis ``c_x`` in ground axes (from the canopy toward the payload).
    omega_chute : (3,) array or None
        Chute angular velocity in ground axes, rad/s (None: no rate relative to the
        bearing).
    p : numpy.ndarray
        Parameter vector.
    bearing_angle, bearing_rate : float
        Swivel angle (rad) and rate (rad/s).
    modal_q, modal_qdot : (6,) arrays or None
        Canopy modal state (None: zero).
    """
    c_nb = u.dcm
    c_nr = c_nb @ rot_x(bearing_angle)
    c_x = np.asarray(chute_axis, dtype=float)
    c_x = c_x / np.linalg.norm(c_x)
    ref = c_nr[:, 1] - (c_nr[:, 1] @ c_x) * c_x
    if np.linalg.norm(ref) < 1e-6:
        ref = c_nr[:, 2] - (c_nr[:, 2] @ c_x) * c_x
    c_y = ref / np.linalg.norm(ref)
    c_nc = np.column_stack([c_x, c_y, cross3(c_x, c_y)])
    y = np.zeros(L.MULTIBODY_STATE_SIZE)
    y[L.S_R_UAV : L.S_R_UAV + 3] = u.r
    y[L.S_Q_UAV : L.S_Q_UAV + 4] = u.e
    y[L.S_BEARING_ANGLE] = bearing_angle
    y[L.S_Q_CHUTE : L.S_Q_CHUTE + 4] = dcm_to_quat(c_nr.T @ c_nc)
    y[L.S_V_UAV : L.S_V_UAV + 3] = u.body_velocity
    y[L.S_W_UAV : L.S_W_UAV + 3] = u.w
    y[L.S_BEARING_RATE] = bearing_rate
    if omega_chute is not None:
        w_rel = np.asarray(omega_chute) - c_nb @ u.w - bearing_rate * c_nb[:, 0]
        y[L.S_W_REL : L.S_W_REL + 3] = c_nc.T @ w_rel
    if modal_q is not None:
        y[L.S_MODE_Q : L.S_MODE_Q + 6] = modal_q
    if modal_qdot is not None:
        y[L.S_MODE_QD : L.S_MODE_QD + 6] = modal_qdot
    return y


def positions(y: np.ndarray, p: np.ndarray) -> dict[str, np.ndarray]:
    """Ground-frame positions of the bodies for states ``y`` (n, 34)."""
    n = y.shape[0]
    out = {k: np.empty((n, 3)) for k in ("uav", "bearing", "chute", "cm")}
    dcm_b = np.empty((n, 3, 3))
    m_u, m_b, m_c = p[L.P_M_UAV], p[L.P_M_BEARING], p[L.P_M_CHUTE]
    work = W.new_work()
    for i in range(n):
        c_nb, c_nc, _ = _frames(y[i], work)
        r_u = y[i, L.S_R_UAV : L.S_R_UAV + 3]
        r_b = r_u - p[L.P_L_BEARING] * c_nb[:, 0]
        r_c = r_u - p[L.P_L_JOINT] * c_nb[:, 0] - p[L.P_L_CHUTE] * c_nc[:, 0]
        out["uav"][i] = r_u
        out["bearing"][i] = r_b
        out["chute"][i] = r_c
        out["cm"][i] = (m_u * r_u + m_b * r_b + m_c * r_c) / (m_u + m_b + m_c)
        dcm_b[i] = c_nb
    out["dcm_uav"] = dcm_b
    return out


def energy(y: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Total mechanical energy (kinetic + gravitational) of the material bodies, J.

    The apparent mass is excluded (it is zero in vacuum, where energy is conserved).
    """
    n = y.shape[0]
    e = np.empty(n)
    g = p[L.P_GRAVITY]
    i_u = np.diag(p[L.P_I_UAV : L.P_I_UAV + 3])
    work = W.new_work()
    for i in range(n):
        c_nb, c_nc, coords, v_uav, w_b, w_c, r_joint, r_can, v_can = kinematics(y[i], p, work)
        r_b = -p[L.P_L_BEARING] * c_nb[:, 0]
        v_b = v_uav + np.cross(w_b, r_b)
        r_c_rel = -p[L.P_L_CHUTE] * c_nc[:, 0]
        v_c = v_uav + np.cross(w_b, r_joint) + np.cross(w_c, r_c_rel)
        w_r = w_b + y[i, L.S_BEARING_RATE] * c_nb[:, 0]
        wb_body = y[i, L.S_W_UAV : L.S_W_UAV + 3]
        wr_r = c_nb.T @ w_r  # bearing inertia is axisymmetric about UAV x: B axes suffice
        wc_c = c_nc.T @ w_c
        t_kin = 0.5 * p[L.P_M_UAV] * v_uav @ v_uav + 0.5 * wb_body @ i_u @ wb_body
        t_kin += 0.5 * p[L.P_M_BEARING] * v_b @ v_b
        t_kin += 0.5 * (
            p[L.P_I_BEARING_AX] * wr_r[0] ** 2 + p[L.P_I_BEARING_TR] * (wr_r[1] ** 2 + wr_r[2] ** 2)
        )
        t_kin += 0.5 * p[L.P_M_CHUTE] * v_c @ v_c
        t_kin += 0.5 * (
            p[L.P_I_CHUTE_AX] * wc_c[0] ** 2 + p[L.P_I_CHUTE_TR] * (wc_c[1] ** 2 + wc_c[2] ** 2)
        )
        h_u = y[i, L.S_R_UAV + 1]
        h_b = h_u + r_b[1]
        h_c = h_u + r_joint[1] + r_c_rel[1]
        e[i] = t_kin + g * (p[L.P_M_UAV] * h_u + p[L.P_M_BEARING] * h_b + p[L.P_M_CHUTE] * h_c)
    return e
