"""The one-body model (the paper's RBD): UAV, bearing and chute locked in line.

State layout: ``layout.RIGID_STATE`` (13).  Equations of motion: the generated Kane
kernel ``_generated/rigid_eom.py``.  The loads are the same UAV and canopy models as
the multibody system, evaluated at the UAV mass centre and the canopy centre; the
canopy has no modes.
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np

from airdropsim.models import layout as L
from airdropsim.models import work as W
from airdropsim.models._generated.rigid_eom import mass_forcing, solve_mass
from airdropsim.models.deployment import deployment_attitude, deployment_velocity
from airdropsim.models.linalg import cross3, cross_into, mtv_into, mv_into, mv_tuple
from airdropsim.models.loads import (
    chute_apparent_inertia,
    chute_apparent_mass,
    chute_loads,
    uav_folded_loads,
)
from airdropsim.models.uav_state import UavState
from airdropsim.physics.environment import (
    Environment,
    air_density,
    wind_acceleration_into,
    wind_velocity_into,
)
from airdropsim.physics.inflation import apparent_mass_scale, inflation_factor
from airdropsim.physics.rotation import quat_rate, quat_to_dcm
from airdropsim.scenario.schema import Scenario


@numba.njit(cache=True, nogil=True)
def rhs(t, y, p, env, dydt, work):
    """Right-hand side of the rigid model; fills ``dydt`` (``work``: the scratch vector,
    ``models/work.py``).

    Returns the chute aerodynamic force in ground axes (a tuple of three floats, N) and
    the apparent mass, kg.
    """
    c_nb = work[W.WK_RB_DCM : W.WK_RB_DCM + 9].reshape((3, 3))
    quat_to_dcm(y[L.R_Q : L.R_Q + 4], c_nb)
    vecs = work[W.WK_RB_VECTORS : W.WK_RB_VECTORS + 45].reshape((15, 3))
    wind_u = vecs[0]  # the wind at the UAV and at the canopy, body axes
    wind_c = vecs[1]
    r_u = vecs[2]  # the UAV and canopy points from the mass centre, body axes
    r_c = vecs[3]
    tmp = vecs[4]
    v_u = vecs[5]  # their velocities, body axes
    v_c = vecs[6]
    f_u = vecs[7]
    t_u = vecs[8]
    f_c = vecs[9]
    t_c = vecs[10]
    rel_u = vecs[11]  # their velocities relative to the air, body axes
    rel_c = vecs[12]
    air = vecs[13]  # wind and the air's acceleration, ground axes
    m_tot = vecs[14]
    v = y[L.R_V : L.R_V + 3]
    w = y[L.R_W : L.R_W + 3]
    x_u = p[L.P_RB_X_UAV]
    x_c = p[L.P_RB_X_CANOPY]
    h_cm = y[L.R_R_CM + 1]
    h_u = h_cm + x_u * c_nb[1, 0]
    h_c = h_cm + x_c * c_nb[1, 0]
    rho_u = air_density(env, h_u)
    rho_c = air_density(env, h_c)
    wind_velocity_into(env, t, h_u, air)
    mtv_into(c_nb, air, wind_u)
    wind_velocity_into(env, t, h_c, air)
    mtv_into(c_nb, air, wind_c)
    for i in range(3):
        r_u[i] = 0.0
        r_c[i] = 0.0
    r_u[0] = x_u
    r_c[0] = x_c
    cross_into(w, r_u, tmp)
    for i in range(3):
        v_u[i] = v[i] + tmp[i]
    cross_into(w, r_c, tmp)
    for i in range(3):
        v_c[i] = v[i] + tmp[i]
        rel_u[i] = v_u[i] - wind_u[i]
        rel_c[i] = v_c[i] - wind_c[i]
    uav_folded_loads(p, rel_u, w, rho_u, f_u, t_u)
    modal = work[W.WK_RB_MODAL : W.WK_RB_MODAL + 12]
    f_modal = modal[0:6]
    zeros6 = modal[6:12]
    zeros6[:] = 0.0
    # reduced-order inflation: drag area f S0, apparent mass f^1.5 m_a (factor 1 when off)
    f_infl, df_infl = inflation_factor(
        t, p[L.P_INFL_T0], p[L.P_INFL_TF], p[L.P_INFL_EXP], p[L.P_INFL_F0]
    )
    chute_loads(p, rel_c, rho_c, f_infl, False, zeros6, zeros6, f_c, t_c, f_modal)  # no modes
    kernel = work[W.WK_RB_KERNEL : W.WK_RB_KERNEL + 17]
    kp = kernel[0:7]
    loads = kernel[7:16]
    coords = kernel[16:17]  # the kernel has no coordinates (its one entry is unread)
    coords[0] = 0.0
    kp[0] = p[L.P_M_TOTAL]
    kp[1] = p[L.P_RB_I_AX]
    kp[2] = p[L.P_RB_I_TR]
    kp[3] = 0.0
    kp[4] = 0.0
    kp[5] = 0.0
    kp[6] = -x_c
    if p[L.P_CH_APPARENT] > 0.5:
        m_a = chute_apparent_mass(p, rho_c)
        s_a, ds_a = apparent_mass_scale(f_infl, df_infl)
        if ds_a != 0.0 and p[L.P_INFL_MOMENTUM] > 0.5:
            for i in range(3):  # momentum of the air taken up
                f_c[i] -= (m_a * ds_a) * rel_c[i]
        m_a *= s_a
        # reaction on the acceleration relative to the air (+m_a Dw/Dt, body axes)
        wind_acceleration_into(env, t, h_c, air)
        mtv_into(c_nb, air, tmp)
        for i in range(3):
            f_c[i] += m_a * tmp[i]
        i_a_ax, i_a_tr = chute_apparent_inertia(p, m_a)
        kp[3] = m_a
        kp[4] = i_a_ax
        kp[5] = i_a_tr
    g = p[L.P_GRAVITY]
    loads[0] = -g * c_nb[1, 0]
    loads[1] = -g * c_nb[1, 1]
    loads[2] = -g * c_nb[1, 2]
    for i in range(3):
        loads[3 + i] = f_u[i] + f_c[i]
        m_tot[i] = t_u[i] + t_c[i]
    cross_into(r_u, f_u, tmp)
    for i in range(3):
        m_tot[i] += tmp[i]
    cross_into(r_c, f_c, tmp)
    for i in range(3):
        m_tot[i] += tmp[i]
        loads[6 + i] = m_tot[i]
    mf = work[W.WK_RB_MASS : W.WK_RB_MASS + 42].reshape((7, 6))
    mass = mf[:6]
    forcing = mf[6]
    mass_forcing(coords, y[L.R_V : L.R_V + 6], kp, loads, mass, forcing)
    mv_into(c_nb, v, dydt[L.R_R_CM : L.R_R_CM + 3])
    quat_rate(y[L.R_Q : L.R_Q + 4], w, dydt[L.R_Q : L.R_Q + 4])
    solve_mass(mass, forcing, dydt[L.R_V : L.R_V + 6])  # M is symmetric positive definite
    return mv_tuple(c_nb, f_c), kp[3]


@numba.njit(cache=True, nogil=True)
def _body_point(y, dcm, x, r, v):
    """Ground position ``r`` and velocity ``v`` of the body point ``x`` m along the axis."""
    bx = y[L.R_V]
    by = y[L.R_V + 1] + y[L.R_W + 2] * x  # v + w x (x, 0, 0)
    bz = y[L.R_V + 2] - y[L.R_W + 1] * x
    for i in range(3):
        r[i] = y[L.R_R_CM + i] + x * dcm[i, 0]
        v[i] = dcm[i, 0] * bx + dcm[i, 1] * by + dcm[i, 2] * bz


@numba.njit(cache=True, nogil=True)
def uav_motion(y, p, dcm, r, v, w):
    """The UAV's own motion (``multibody.uav_motion``): the point ``rigid_x_uav`` of the
    locked body, whose attitude and rates are the UAV's."""
    quat_to_dcm(y[L.R_Q : L.R_Q + 4], dcm)
    _body_point(y, dcm, p[L.P_RB_X_UAV], r, v)
    for i in range(3):
        w[i] = y[L.R_W + i]


@numba.njit(cache=True, nogil=True)
def uav_frame(y, p, q, vb):
    """The locked body's attitude quaternion (as integrated) into ``q`` and the UAV
    point's velocity in body axes, ``v + w x (rigid_x_uav, 0, 0)``, into ``vb``."""
    x = p[L.P_RB_X_UAV]
    for i in range(4):
        q[i] = y[L.R_Q + i]
    vb[0] = y[L.R_V]
    vb[1] = y[L.R_V + 1] + y[L.R_W + 2] * x
    vb[2] = y[L.R_V + 2] - y[L.R_W + 1] * x


@numba.njit(cache=True, nogil=True)
def uav_height(y, p, dcm):
    """Height of the UAV mass centre above ground, m (``dcm``: 3x3 scratch)."""
    quat_to_dcm(y[L.R_Q : L.R_Q + 4], dcm)
    return y[L.R_R_CM + 1] + p[L.P_RB_X_UAV] * dcm[1, 0]


@numba.njit(cache=True, nogil=True)
def canopy_point(y, p, r, v, work):
    """Ground position and velocity of the canopy centre (``rigid_x_canopy``), m, m/s."""
    dcm = work[W.WK_POINT_DCM : W.WK_POINT_DCM + 9].reshape((3, 3))
    quat_to_dcm(y[L.R_Q : L.R_Q + 4], dcm)
    _body_point(y, dcm, p[L.P_RB_X_CANOPY], r, v)


@numba.njit(cache=True, nogil=True)
def point_acceleration(y, dydt, x, a, work):
    """Ground acceleration of the body point ``x`` m along the axis from ``dydt``."""
    dcm = work[W.WK_POINT_DCM : W.WK_POINT_DCM + 9].reshape((3, 3))
    quat_to_dcm(y[L.R_Q : L.R_Q + 4], dcm)
    w0 = y[L.R_W]
    w1 = y[L.R_W + 1]
    w2 = y[L.R_W + 2]
    v = y[L.R_V : L.R_V + 3]
    # dv/dt + w x v + dw/dt x r + w x (w x r), with r = (x, 0, 0)
    ab = work[W.WK_POINT_VECTOR : W.WK_POINT_VECTOR + 3]
    ab[0] = dydt[L.R_V] + (w1 * v[2] - w2 * v[1]) - (w1 * w1 + w2 * w2) * x
    ab[1] = dydt[L.R_V + 1] + (w2 * v[0] - w0 * v[2]) + dydt[L.R_W + 2] * x + w0 * w1 * x
    ab[2] = dydt[L.R_V + 2] + (w0 * v[1] - w1 * v[0]) - dydt[L.R_W + 1] * x + w0 * w2 * x
    for i in range(3):
        a[i] = dcm[i, 0] * ab[0] + dcm[i, 1] * ab[1] + dcm[i, 2] * ab[2]


@numba.njit(cache=True, nogil=True)
def acceleration_from(y, p, dydt, a, work):
    """Ground-frame acceleration ``a`` of the UAV point from ``dydt`` (of :func:`rhs`)."""
    point_acceleration(y, dydt, p[L.P_RB_X_UAV], a, work)


@numba.njit(cache=True, nogil=True)
def riser_load(t, y, p, env, out, work):
    """Riser force from the payload's momentum balance ``m_payload (a_uav - g)``, N,
    into ``out`` (ground axes); zero without a canopy (the free or falling UAV).

    The payload (UAV and bearing) is taken at the UAV point; its own aerodynamic force
    is neglected against the riser load.
    """
    if not p[L.P_CH_AREA] > 0.0:
        for i in range(3):
            out[i] = 0.0
        return
    dydt = work[W.WK_DYDT : W.WK_DYDT + y.shape[0]]
    rhs(t, y, p, env, dydt, work)
    acceleration_from(y, p, dydt, out, work)
    out[1] += p[L.P_GRAVITY]
    m_payload = p[L.P_M_UAV] + p[L.P_M_BEARING]
    for i in range(3):
        out[i] *= m_payload


def initial_state(scenario: Scenario, p: np.ndarray, env: Environment) -> np.ndarray:
    """State at ejection: the UAV mass centre at the origin's vertical, as the multibody
    model's, with the ``[deployment]`` attitude and velocity."""
    d = scenario.deployment
    y = np.zeros(L.RIGID_STATE_SIZE)
    q = deployment_attitude(scenario)
    c_nb = np.empty((3, 3))
    quat_to_dcm(q, c_nb)
    y[L.R_R_CM : L.R_R_CM + 3] = np.array([0.0, d.altitude, 0.0]) - p[L.P_RB_X_UAV] * c_nb[:, 0]
    y[L.R_Q : L.R_Q + 4] = q
    y[L.R_V : L.R_V + 3] = c_nb.T @ deployment_velocity(scenario)
    return y


def state_from_uav(
    u: UavState, chute_axis=None, omega_chute=None, p: np.ndarray | None = None, **_: Any
) -> np.ndarray:
    """Rigid (or free-UAV) state whose UAV point (``rigid_x_uav``) moves as ``u``.

    The chute is locked in line: its direction and rate are not read.
    """
    y = np.zeros(L.RIGID_STATE_SIZE)
    c = u.dcm
    x_u = p[L.P_RB_X_UAV]
    y[L.R_R_CM : L.R_R_CM + 3] = u.r - x_u * c[:, 0]
    y[L.R_Q : L.R_Q + 4] = u.e
    y[L.R_V : L.R_V + 3] = u.body_velocity - cross3(u.w, (x_u, 0.0, 0.0))
    y[L.R_W : L.R_W + 3] = u.w
    return y


def positions(y: np.ndarray, p: np.ndarray) -> dict[str, np.ndarray]:
    """Ground-frame positions of UAV, chute and system mass centre for states (n, 13)."""
    n = y.shape[0]
    dcm = np.empty((n, 3, 3))
    for i in range(n):
        quat_to_dcm(y[i, L.R_Q : L.R_Q + 4], dcm[i])
    r_cm = y[:, L.R_R_CM : L.R_R_CM + 3]
    x_axis = dcm[:, :, 0]
    return {
        "cm": r_cm.copy(),
        "uav": r_cm + p[L.P_RB_X_UAV] * x_axis,
        "chute": r_cm + p[L.P_RB_X_CANOPY] * x_axis,
        "dcm_uav": dcm,
    }


@numba.njit(cache=True, nogil=True)
def oscillators(t, y, p, env, osc, work):
    """No damped linear oscillators in this model's state (``models/oscillators.py``)."""
    return 0
