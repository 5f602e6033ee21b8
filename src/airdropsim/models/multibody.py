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
from airdropsim.models._generated.multibody_eom import dcm_uav_chute, mass_forcing
from airdropsim.physics.apparent_mass import apparent_inertia, apparent_mass
from airdropsim.physics.atmosphere import isa_density
from airdropsim.physics.canopy import canopy_loads, modal_accelerations
from airdropsim.physics.rotation import quat_rate, quat_to_dcm
from airdropsim.physics.uav_aero import folded_uav_loads
from airdropsim.physics.wind import wind_at


@numba.njit(cache=True, nogil=True)
def air_density(p, height_agl):
    """Density at ``height_agl`` (m above ground), 0 in vacuum, kg/m^3."""
    if p[L.P_VACUUM] > 0.5:
        return 0.0
    return isa_density(height_agl + p[L.P_GROUND_ELEVATION])


@numba.njit(cache=True, nogil=True)
def _cross(a, b, out):
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@numba.njit(cache=True, nogil=True)
def _normalised(e):
    n = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2] + e[3] * e[3])
    return e / n


@numba.njit(cache=True, nogil=True)
def _frames(y):
    """Direction cosines: ground<-UAV and ground<-chute, and the chute coords."""
    c_nb = np.empty((3, 3))
    quat_to_dcm(y[L.S_Q_UAV : L.S_Q_UAV + 4], c_nb)
    coords = np.empty(5)
    coords[0] = y[L.S_BEARING_ANGLE]
    coords[1:5] = _normalised(y[L.S_Q_CHUTE : L.S_Q_CHUTE + 4])
    c_bc = np.empty((3, 3))
    dcm_uav_chute(coords, c_bc)
    c_nc = c_nb @ c_bc
    return c_nb, c_nc, coords


@numba.njit(cache=True, nogil=True)
def kinematics(y, p):
    """Ground-frame positions and velocities of the joint and canopy centre.

    Returns ``(c_nb, c_nc, coords, v_uav, w_b, w_c, r_joint, r_can, v_can)`` where
    ``r_joint`` and ``r_can`` are relative to the UAV mass centre (joint) and to the
    joint (canopy centre), all in ground axes.
    """
    c_nb, c_nc, coords = _frames(y)
    v_uav = c_nb @ y[L.S_V_UAV : L.S_V_UAV + 3]
    w_b = c_nb @ y[L.S_W_UAV : L.S_W_UAV + 3]
    w_c = w_b + y[L.S_BEARING_RATE] * c_nb[:, 0] + c_nc @ y[L.S_W_REL : L.S_W_REL + 3]
    r_joint = -p[L.P_L_JOINT] * c_nb[:, 0]
    r_can = -p[L.P_L_ADDED] * c_nc[:, 0]
    tmp = np.empty(3)
    _cross(w_b, r_joint, tmp)
    v_joint = v_uav + tmp
    _cross(w_c, r_can, tmp)
    v_can = v_joint + tmp
    return c_nb, c_nc, coords, v_uav, w_b, w_c, r_joint, r_can, v_can


@numba.njit(cache=True, nogil=True)
def rhs(t, y, p, wind_p, turb_t0, turb_dt, turb_table, dydt):
    """Right-hand side ``dy/dt`` of the multibody model; fills ``dydt``.

    Returns the chute aerodynamic force in ground axes (for the riser force).
    """
    c_nb, c_nc, coords, v_uav, w_b, w_c, r_joint, r_can, v_can = kinematics(y, p)
    h_uav = y[L.S_R_UAV + 1]
    h_can = h_uav + r_joint[1] + r_can[1]
    rho_u = air_density(p, h_uav)
    rho_c = air_density(p, h_can)
    wind_u = wind_at(t, h_uav, wind_p, turb_t0, turb_dt, turb_table)
    wind_c = wind_at(t, h_can, wind_p, turb_t0, turb_dt, turb_table)

    f_u = np.empty(3)
    t_u = np.empty(3)
    folded_uav_loads(
        c_nb.T @ (v_uav - wind_u),
        y[L.S_W_UAV : L.S_W_UAV + 3],
        rho_u,
        p[L.P_UAV_LENGTH],
        p[L.P_UAV_DIAMETER],
        p[L.P_UAV_CA],
        p[L.P_UAV_CNA],
        p[L.P_UAV_CDC],
        p[L.P_UAV_XCP],
        p[L.P_UAV_CMQ],
        p[L.P_UAV_CLP],
        f_u,
        t_u,
    )
    f_c = np.empty(3)
    t_c = np.empty(3)
    f_modal = np.empty(6)
    q_m = y[L.S_MODE_Q : L.S_MODE_Q + 6]
    qd_m = y[L.S_MODE_QD : L.S_MODE_QD + 6]
    modes_on = p[L.P_MODES_ON] > 0.5
    canopy_loads(
        c_nc.T @ (v_can - wind_c),
        rho_c,
        p[L.P_CH_AREA],
        p[L.P_CH_DIAMETER],
        p[L.P_CH_CD0],
        p[L.P_CH_CNA],
        int(p[L.P_CH_STABILITY]),
        p[L.P_CH_TRIM],
        p[L.P_CH_CM0],
        modes_on,
        q_m,
        qd_m,
        p[L.P_MODE_DIR : L.P_MODE_DIR + 6],
        p[L.P_PARTICIPATION : L.P_PARTICIPATION + 6],
        p[L.P_ETA : L.P_ETA + 6],
        p[L.P_ETA_ASYM],
        p[L.P_CD_I : L.P_CD_I + 6],
        p[L.P_CDR_I : L.P_CDR_I + 6],
        p[L.P_CL_I : L.P_CL_I + 6],
        p[L.P_CM_I : L.P_CM_I + 6],
        f_c,
        t_c,
        f_modal,
    )

    kp = p[: L.N_KERNEL_PARAMS].copy()
    if p[L.P_CH_APPARENT] > 0.5:
        m_a = apparent_mass(rho_c, p[L.P_CH_DIAMETER], p[L.P_CH_POROSITY])
        i_a_ax, i_a_tr = apparent_inertia(m_a, p[L.P_CH_DIAMETER], p[L.P_CH_AI_FACTOR])
        kp[L.P_M_ADDED] = m_a
        kp[L.P_I_ADDED_AX] = i_a_ax
        kp[L.P_I_ADDED_TR] = i_a_tr
    loads = np.empty(16)
    g = p[L.P_GRAVITY]
    loads[0] = -g * c_nb[1, 0]
    loads[1] = -g * c_nb[1, 1]
    loads[2] = -g * c_nb[1, 2]
    loads[3:6] = f_u
    loads[6:9] = t_u
    loads[9] = -p[L.P_BEARING_FRICTION] * y[L.S_BEARING_RATE]
    loads[10:13] = f_c
    loads[13:16] = t_c
    mass = np.empty((10, 10))
    forcing = np.empty(10)
    mass_forcing(coords, y[L.S_SPEEDS : L.S_SPEEDS + 10], kp, loads, mass, forcing)
    udot = np.linalg.solve(mass, forcing)

    dydt[L.S_R_UAV : L.S_R_UAV + 3] = v_uav
    qd = np.empty(4)
    quat_rate(y[L.S_Q_UAV : L.S_Q_UAV + 4], y[L.S_W_UAV : L.S_W_UAV + 3], qd)
    dydt[L.S_Q_UAV : L.S_Q_UAV + 4] = qd
    dydt[L.S_BEARING_ANGLE] = y[L.S_BEARING_RATE]
    quat_rate(y[L.S_Q_CHUTE : L.S_Q_CHUTE + 4], y[L.S_W_REL : L.S_W_REL + 3], qd)
    dydt[L.S_Q_CHUTE : L.S_Q_CHUTE + 4] = qd
    dydt[L.S_SPEEDS : L.S_SPEEDS + 10] = udot
    dydt[L.S_MODE_Q : L.S_MODE_Q + 6] = qd_m
    acc = np.empty(6)
    if modes_on:
        modal_accelerations(
            q_m,
            qd_m,
            f_modal,
            p[L.P_OMEGA_N : L.P_OMEGA_N + 6],
            p[L.P_ZETA : L.P_ZETA + 6],
            p[L.P_MODAL_MASS : L.P_MODAL_MASS + 6],
            acc,
        )
    else:
        acc[:] = 0.0
    dydt[L.S_MODE_QD : L.S_MODE_QD + 6] = acc
    return c_nc @ f_c, kp[L.P_M_ADDED]


@numba.njit(cache=True, nogil=True)
def riser_force(t, y, p, wind_p, turb_t0, turb_dt, turb_table):
    """Force of the riser on the chute at the joint, ground axes, N.

    From the chute's momentum balance: ``(m_c + m_a) a_c = m_c g + F_aero + F_riser``.
    """
    dydt = np.empty(y.shape[0])
    f_aero, m_a = rhs(t, y, p, wind_p, turb_t0, turb_dt, turb_table, dydt)
    c_nb, c_nc, coords, v_uav, w_b, w_c, r_joint, r_can, v_can = kinematics(y, p)
    ud = dydt[L.S_SPEEDS : L.S_SPEEDS + 10]
    tmp = np.empty(3)
    tmp2 = np.empty(3)
    _cross(y[L.S_W_UAV : L.S_W_UAV + 3], y[L.S_V_UAV : L.S_V_UAV + 3], tmp)
    a_uav = c_nb @ (ud[0:3] + tmp)
    alpha_b = c_nb @ ud[3:6]
    x_b = c_nb[:, 0]
    _cross(alpha_b, r_joint, tmp)
    _cross(w_b, r_joint, tmp2)
    a_joint = a_uav + tmp
    _cross(w_b, tmp2, tmp)
    a_joint += tmp
    w_r = w_b + y[L.S_BEARING_RATE] * x_b
    _cross(w_b, y[L.S_BEARING_RATE] * x_b, tmp)
    alpha_r = alpha_b + ud[6] * x_b + tmp
    w_rel = c_nc @ y[L.S_W_REL : L.S_W_REL + 3]
    _cross(w_r, w_rel, tmp)
    alpha_c = alpha_r + c_nc @ ud[7:10] + tmp
    _cross(alpha_c, r_can, tmp)
    _cross(w_c, r_can, tmp2)
    a_can = a_joint + tmp
    _cross(w_c, tmp2, tmp)
    a_can += tmp
    gvec = np.zeros(3)
    gvec[1] = -p[L.P_GRAVITY]
    return (p[L.P_M_CHUTE] + m_a) * a_can - p[L.P_M_CHUTE] * gvec - f_aero


def positions(y: np.ndarray, p: np.ndarray) -> dict[str, np.ndarray]:
    """Ground-frame positions of the bodies for states ``y`` (n, 34)."""
    n = y.shape[0]
    out = {k: np.empty((n, 3)) for k in ("uav", "bearing", "chute", "cm")}
    dcm_b = np.empty((n, 3, 3))
    m_u, m_b, m_c = p[L.P_M_UAV], p[L.P_M_BEARING], p[L.P_M_CHUTE]
    for i in range(n):
        c_nb, c_nc, _ = _frames(y[i])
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
    for i in range(n):
        c_nb, c_nc, coords, v_uav, w_b, w_c, r_joint, r_can, v_can = kinematics(y[i], p)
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
