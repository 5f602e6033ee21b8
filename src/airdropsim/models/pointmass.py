"""The 3-DOF point-mass model: what RocketPy and OpenRocket do under canopy.

``(m + m_a) v' = m g - 1/2 rho |v_rel| v_rel (C_D0 S0 + C_A A_uav)`` with the
apparent mass of the canopy (RocketPy's ``a = D / (m_p + m_a)``).  The system is
taken as aligned with its relative wind; the attitude outputs are those of the
velocity vector (nose along the flight path, no roll).
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

from airdropsim.models import layout as L
from airdropsim.models import work as W
from airdropsim.models.deployment import deployment_velocity
from airdropsim.models.loads import chute_apparent_mass
from airdropsim.models.uav_state import UavState
from airdropsim.physics.environment import (
    Environment,
    air_density,
    air_relative_velocity_into,
    wind_acceleration_into,
)
from airdropsim.physics.inflation import apparent_mass_scale, inflation_factor
from airdropsim.scenario.schema import Scenario


@numba.njit(cache=True, nogil=True)
def drag_area(p):
    """System drag area: canopy C_D0 S0 plus the UAV's axial C_A A, m^2."""
    a_uav = 0.25 * math.pi * p[L.P_UAV_DIAMETER] ** 2
    return p[L.P_CH_CD0] * p[L.P_CH_AREA] + p[L.P_UAV_CA] * a_uav


@numba.njit(cache=True, nogil=True)
def rhs(t, y, p, env, dydt, work):
    """Right-hand side of the point-mass model; fills ``dydt`` (``work``: the scratch
    vector, ``models/work.py``).

    Returns the aerodynamic force in ground axes (a tuple of three floats, N) and the
    apparent mass, kg.
    """
    h = y[L.M_R + 1]
    rho = air_density(env, h)
    v = y[L.M_V : L.M_V + 3]
    vecs = work[W.WK_PM_VECTORS : W.WK_PM_VECTORS + 9]
    wind = vecs[0:3]
    v_rel = vecs[3:6]
    f = vecs[6:9]
    air_relative_velocity_into(env, t, h, v, wind, v_rel)
    speed = math.sqrt(v_rel[0] ** 2 + v_rel[1] ** 2 + v_rel[2] ** 2)
    m = p[L.P_M_TOTAL]
    # reduced-order inflation: canopy drag area f S0, apparent mass f^1.5 m_a
    f_infl, df_infl = inflation_factor(
        t, p[L.P_INFL_T0], p[L.P_INFL_TF], p[L.P_INFL_EXP], p[L.P_INFL_F0]
    )
    cds = drag_area(p)
    if f_infl != 1.0:
        cds += (f_infl - 1.0) * p[L.P_CH_CD0] * p[L.P_CH_AREA]
    scale = -0.5 * rho * speed * cds
    for i in range(3):
        f[i] = scale * v_rel[i]
    m_a = 0.0
    if p[L.P_CH_APPARENT] > 0.5:
        m_a = chute_apparent_mass(p, rho)
        s_a, ds_a = apparent_mass_scale(f_infl, df_infl)
        if ds_a != 0.0 and p[L.P_INFL_MOMENTUM] > 0.5:
            for i in range(3):  # momentum of the air taken up, -dm_a/dt v_rel
                f[i] -= (m_a * ds_a) * v_rel[i]
        m_a *= s_a
        # reaction on the acceleration relative to the air: +m_a Dw/Dt
        a_air = work[W.WK_PM_AIR : W.WK_PM_AIR + 3]
        wind_acceleration_into(env, t, h, a_air)
        for i in range(3):
            f[i] += m_a * a_air[i]
    for i in range(3):
        dydt[L.M_R + i] = v[i]
        dydt[L.M_V + i] = f[i] / (m + m_a)
    dydt[L.M_V + 1] -= m * p[L.P_GRAVITY] / (m + m_a)
    return (f[0], f[1], f[2]), m_a


@numba.njit(cache=True, nogil=True)
def velocity_attitude(v, dcm):
    """Direction cosines of the attitude aligned with ``v``: nose (body x) along ``v``, no
    roll, in the output chart (``physics.rotation.quat_from_pitch_yaw_roll``); the
    identity for ``v = 0``.  The first column is exactly ``v / |v|``."""
    speed = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    if not speed > 0.0:
        for i in range(3):
            for j in range(3):
                dcm[i, j] = 1.0 if i == j else 0.0
        return
    n0 = v[0] / speed
    n1 = v[1] / speed
    n2 = v[2] / speed
    pitch = math.atan2(n1, n0)
    sin_yaw = -n2
    cos_yaw = math.sqrt(max(0.0, 1.0 - sin_yaw * sin_yaw))
    dcm[0, 0] = n0
    dcm[1, 0] = n1
    dcm[2, 0] = n2
    dcm[0, 1] = -math.sin(pitch)
    dcm[1, 1] = math.cos(pitch)
    dcm[2, 1] = 0.0
    dcm[0, 2] = math.cos(pitch) * sin_yaw
    dcm[1, 2] = math.sin(pitch) * sin_yaw
    dcm[2, 2] = cos_yaw


@numba.njit(cache=True, nogil=True)
def uav_motion(y, p, dcm, r, v, w):
    """The point's motion; its attitude is that of its velocity, it does not rotate."""
    for i in range(3):
        r[i] = y[L.M_R + i]
        v[i] = y[L.M_V + i]
        w[i] = 0.0
    velocity_attitude(v, dcm)


@numba.njit(cache=True, nogil=True)
def uav_frame(y, p, q, vb):
    """The attitude of the velocity (:func:`velocity_attitude`) as a quaternion in ``q``
    (``qz(pitch) qy(yaw)`` of the output chart, no roll; identity at rest) and the
    velocity in those axes, ``(|v|, 0, 0)``, in ``vb``."""
    v0 = y[L.M_V]
    v1 = y[L.M_V + 1]
    v2 = y[L.M_V + 2]
    speed = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    vb[0] = speed
    vb[1] = 0.0
    vb[2] = 0.0
    if not speed > 1e-12:
        q[0] = 1.0
        q[1] = 0.0
        q[2] = 0.0
        q[3] = 0.0
        vb[0] = v0
        vb[1] = v1
        vb[2] = v2
        return
    pitch = math.atan2(v1 / speed, v0 / speed)
    yaw = math.asin(max(-1.0, min(1.0, -v2 / speed)))
    cz = math.cos(pitch / 2)
    sz = math.sin(pitch / 2)
    cy = math.cos(yaw / 2)
    sy = math.sin(yaw / 2)
    q[0] = cz * cy
    q[1] = -sz * sy
    q[2] = cz * sy
    q[3] = sz * cy


@numba.njit(cache=True, nogil=True)
def uav_height(y, p, dcm):
    """Height of the point above ground, m (``dcm`` unused scratch)."""
    return y[L.M_R + 1]


@numba.njit(cache=True, nogil=True)
def canopy_point(y, p, r, v, work):
    """The canopy coincides with the point."""
    for i in range(3):
        r[i] = y[L.M_R + i]
        v[i] = y[L.M_V + i]


@numba.njit(cache=True, nogil=True)
def acceleration_from(y, p, dydt, a, work):
    """Acceleration of the point from ``dydt`` (of :func:`rhs`), m/s^2."""
    for i in range(3):
        a[i] = dydt[L.M_V + i]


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
    """State at ejection: the ``[deployment]`` position and velocity."""
    y = np.zeros(L.POINTMASS_STATE_SIZE)
    y[L.M_R + 1] = scenario.deployment.altitude
    y[L.M_V : L.M_V + 3] = deployment_velocity(scenario)
    return y


def state_from_uav(
    u: UavState, chute_axis=None, omega_chute=None, p: np.ndarray | None = None, **_: Any
) -> np.ndarray:
    """The point's state: the UAV's position and velocity."""
    y = np.zeros(L.POINTMASS_STATE_SIZE)
    y[L.M_R : L.M_R + 3] = u.r
    y[L.M_V : L.M_V + 3] = u.v
    return y


def positions(y: np.ndarray, p: np.ndarray) -> dict[str, np.ndarray]:
    """The point is the system mass centre; UAV and chute coincide with it."""
    r = y[:, L.M_R : L.M_R + 3].copy()
    return {"cm": r, "uav": r, "chute": r}


@numba.njit(cache=True, nogil=True)
def oscillators(t, y, p, env, osc, work):
    """No damped linear oscillators in this model's state (``models/oscillators.py``)."""
    return 0
