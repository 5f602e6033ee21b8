"""Line stretch: the UAV as a free body and the packed canopy trailing on its own drag.

Between the pack leaving the tail and the lines coming taut (MODEL.md section 5) the
lines pay out without tension, so the two bodies do not interact:

* the UAV with its bearing is a free rigid body: the ``rigid`` kernel with the
  parameters of ``integrate.phases.free_uav_params`` (no canopy area, no apparent mass);
* the pack is a point mass ``m_chute`` on its drag area ``C_D S`` (``P_PACK_CDS``,
  ``inflation.pack_drag_area``) in the air at its own height:
  ``a = g - rho |v_rel| v_rel C_D S / (2 m)`` (``physics.inflation.pack_acceleration``).

State (:data:`PACK_STATE_SIZE` = 19): the rigid state (``layout.R_*``, 13) followed by
the pack's ground position (3, m) and velocity (3, m/s), from :data:`K_R` on.

Line stretch is the moment the pack is ``riser_length + canopy_offset_ratio D0``
(``P_L_ADDED``, the canopy-centre distance of the descent model) from the riser joint:
:func:`line_margin` crosses zero upward.  Used by the mission phases
(``integrate/phases.py``) and the compiled batch (``integrate/batch.py``) alike.

References
----------
Knacke, T. W. (1992), *Parachute Recovery Systems Design Manual*, sec. 5 (deployment:
the pack trails on its own drag until line stretch).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from airdropsim.models import layout as L
from airdropsim.models import rigid
from airdropsim.physics.atmosphere import isa_density
from airdropsim.physics.inflation import pack_acceleration
from airdropsim.physics.rotation import quat_to_dcm
from airdropsim.physics.wind import wind_at

__all__ = ["K_R", "K_V", "PACK_STATE_SIZE", "line_margin", "rhs"]

#: First index of the pack's position and of its velocity in the state.
K_R = L.RIGID_STATE_SIZE
K_V = L.RIGID_STATE_SIZE + 3
PACK_STATE_SIZE = L.RIGID_STATE_SIZE + 6


@numba.njit(cache=True, nogil=True)
def rhs(t, y, p, wind_p, turb_t0, turb_dt, turb_table, dydt):
    """Right-hand side of the line-stretch model (module docstring); fills ``dydt``."""
    n = L.RIGID_STATE_SIZE
    rigid.rhs(t, y[:n], p, wind_p, turb_t0, turb_dt, turb_table, dydt[:n])
    h = y[K_R + 1]
    rho = 0.0 if p[L.P_VACUUM] > 0.5 else isa_density(max(h, 0.0) + p[L.P_GROUND_ELEVATION])
    wind = wind_at(t, h, wind_p, turb_t0, turb_dt, turb_table)
    v_rel = np.empty(3)
    for k in range(3):
        v_rel[k] = y[K_V + k] - wind[k]
        dydt[K_R + k] = y[K_V + k]
    acc = np.empty(3)
    pack_acceleration(v_rel, rho, p[L.P_PACK_CDS], p[L.P_M_CHUTE], p[L.P_GRAVITY], acc)
    for k in range(3):
        dydt[K_V + k] = acc[k]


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
        d = y[K_R + k] - (y[L.R_R_CM + k] + back * dcm[k, 0])
        s += d * d
    return math.sqrt(s) - p[L.P_L_ADDED]
