"""Line stretch: the UAV as a free body and the packed canopy trailing on its own drag.

Between the pack leaving the tail and the lines coming taut (docs/mission.md) the
lines pay out without tension, so the two bodies do not interact:

* the UAV with its bearing is a free rigid body: the ``rigid`` kernel with the
  parameters of ``integrate.handoffs.free_uav_params`` (no canopy area, no apparent mass);
* the pack is a point mass ``m_chute`` on its drag area ``C_D S`` (``P_PACK_CDS``,
  ``inflation.pack_drag_area``) in the air at its own height:
  ``a = g - rho |v_rel| v_rel C_D S / (2 m)`` (``physics.inflation.pack_acceleration``).

State (``layout.PACK_STATE``, 19): the rigid state (``layout.R_*``, 13) followed by
the pack's ground position (3, m, ``layout.PK_R``) and velocity (3, m/s, ``layout.PK_V``).

Line stretch is the moment the pack is ``riser_length + canopy_offset_ratio D0``
(``P_L_ADDED``, the canopy-centre distance of the descent model) from the riser joint:
:func:`line_margin` crosses zero upward.  Used by the mission phases
(``integrate/plans.py``) on either engine.

References
----------
Knacke, T. W. (1992), *Parachute Recovery Systems Design Manual*, sec. 5 (deployment:
the pack trails on its own drag until line stretch).
"""

from __future__ import annotations

import math

import numba

from airdropsim.models import layout as L
from airdropsim.models import rigid
from airdropsim.models import work as W
from airdropsim.models.layout import PK_R, PK_V
from airdropsim.physics.environment import air_density, air_relative_velocity_into
from airdropsim.physics.inflation import pack_acceleration
from airdropsim.physics.rotation import quat_to_dcm

__all__ = [
    "acceleration_from",
    "canopy_point",
    "line_margin",
    "rhs",
    "uav_frame",
    "uav_height",
    "uav_motion",
]


@numba.njit(cache=True, nogil=True)
def rhs(t, y, p, env, dydt, work):
    """Right-hand side of the line-stretch model (module docstring); fills ``dydt``
    (``work``: the scratch vector, ``models/work.py``)."""
    n = L.RIGID_STATE_SIZE
    rigid.rhs(t, y[:n], p, env, dydt[:n], work)
    h = y[PK_R + 1]
    rho = air_density(env, h)
    vecs = work[W.WK_PK_VECTORS : W.WK_PK_VECTORS + 9]
    wind = vecs[0:3]
    v_rel = vecs[3:6]
    acc = vecs[6:9]
    air_relative_velocity_into(env, t, h, y[PK_V : PK_V + 3], wind, v_rel)
    for k in range(3):
        dydt[PK_R + k] = y[PK_V + k]
    pack_acceleration(v_rel, rho, p[L.P_PACK_CDS], p[L.P_M_CHUTE], p[L.P_GRAVITY], acc)
    for k in range(3):
        dydt[PK_V + k] = acc[k]


@numba.njit(cache=True, nogil=True)
def line_margin(y, p, dcm):
    """Pack distance from the riser joint minus the line length, m (zero: line stretch).

    ``dcm`` is (3, 3) scratch.  The UAV point is ``r_cm + x_uav b_x`` and the joint
    ``l_joint`` behind it along the UAV axis.
    """
    quat_to_dcm(y[L.R_Q : L.R_Q + 4], dcm)
    back = p[L.P_RB_X_UAV] - p[L.P_L_JOINT]
    s = 0.0
    for k in range(3):
        d = y[PK_R + k] - (y[L.R_R_CM + k] + back * dcm[k, 0])
        s += d * d
    return math.sqrt(s) - p[L.P_L_ADDED]


@numba.njit(cache=True, nogil=True)
def uav_motion(y, p, dcm, r, v, w):
    """The free UAV's motion (``rigid.uav_motion`` of the first 13 states)."""
    rigid.uav_motion(y[: L.RIGID_STATE_SIZE], p, dcm, r, v, w)


@numba.njit(cache=True, nogil=True)
def uav_frame(y, p, q, vb):
    """The free UAV's attitude quaternion and body-axis velocity (``rigid.uav_frame``)."""
    rigid.uav_frame(y[: L.RIGID_STATE_SIZE], p, q, vb)


@numba.njit(cache=True, nogil=True)
def uav_height(y, p, dcm):
    """Height of the UAV mass centre above ground, m."""
    return rigid.uav_height(y[: L.RIGID_STATE_SIZE], p, dcm)


@numba.njit(cache=True, nogil=True)
def canopy_point(y, p, r, v, work):
    """The packed canopy's position and velocity, m and m/s."""
    for i in range(3):
        r[i] = y[PK_R + i]
        v[i] = y[PK_V + i]


@numba.njit(cache=True, nogil=True)
def acceleration_from(y, p, dydt, a, work):
    """Ground-frame acceleration of the UAV mass centre from ``dydt`` (of :func:`rhs`)."""
    rigid.point_acceleration(y[: L.RIGID_STATE_SIZE], dydt, p[L.P_RB_X_UAV], a, work)


@numba.njit(cache=True, nogil=True)
def riser_load(t, y, p, env, out, work):
    """The lines are slack while they pay out: no riser force, N."""
    for i in range(3):
        out[i] = 0.0


@numba.njit(cache=True, nogil=True)
def oscillators(t, y, p, env, osc, work):
    """No damped linear oscillators in this model's state (``models/oscillators.py``)."""
    return 0
