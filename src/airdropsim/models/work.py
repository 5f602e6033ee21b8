"""The scratch vector of the compiled model functions: one named layout.

Every compiled function on the integrator's hot path that needs small arrays (the
right-hand sides and their loads, the oscillator tables, the readouts of the UAV's
motion for the events, the release watch and the flight-envelope monitors) takes them
as views of one float vector ``work`` of :data:`WORK_SIZE` entries.  Its caller
allocates it once: the compiled integrator once per sample (``integrate/segment.py``),
a Python caller once per trajectory (:func:`new_work`).  A right-hand side then
allocates nothing per call (``tests/unit/test_allocation_free.py`` counts numba's
allocations).

The blocks never overlap, so a function may call another with the same vector (the
line-stretch right-hand side calls the rigid one, the riser force the multibody one)
without either overwriting the other's numbers; the vector's contents between calls
mean nothing.  Matrices are blocks of ``rows * cols`` entries, viewed row-major with
``reshape`` (a view, not a copy).
"""

from __future__ import annotations

import numpy as np

from airdropsim.models.layout import MULTIBODY_STATE_SIZE
from airdropsim.physics.layout import Layout

__all__ = ["WORK", "WORK_SIZE", "new_work"]

WORK = Layout()

# --- multibody right-hand side (models/multibody.py) ----------------------------------
WK_MB_FRAMES = WORK.add("mb_frames", 27)  # ground<-UAV, UAV<-chute, ground<-chute (3x3 each)
WK_MB_COORDS = WORK.add("mb_coords", 5)  # the Kane kernel's coordinates
WK_MB_VECTORS = WORK.add("mb_vectors", 18)  # v_uav, w_b, w_c, r_joint, r_can, v_can
WK_MB_AIR = WORK.add("mb_air", 9)  # wind at the UAV and at the canopy, the air's acceleration
WK_MB_LOADS = WORK.add("mb_loads", 57)  # loads, relative velocities, kernel parameters
WK_MB_MASS = WORK.add("mb_mass_forcing", 110)  # mass matrix (10x10) and forcing (10)

# --- rigid right-hand side (models/rigid.py; the line-stretch model's UAV) -------------
WK_RB_DCM = WORK.add("rb_dcm", 9)  # ground <- body
WK_RB_VECTORS = WORK.add("rb_vectors", 45)  # 15 vectors of 3 (rigid.rhs names them)
WK_RB_MODAL = WORK.add("rb_modal", 12)  # modal forces (unread) and zero modal state
WK_RB_KERNEL = WORK.add("rb_kernel", 7 + 9 + 1)  # kernel parameters, loads, coordinate
WK_RB_MASS = WORK.add("rb_mass_forcing", 42)  # mass matrix (6x6) and forcing (6)

# --- point-mass right-hand side (models/pointmass.py) ----------------------------------
WK_PM_VECTORS = WORK.add("pm_vectors", 9)  # wind, velocity relative to the air, force
WK_PM_AIR = WORK.add("pm_air", 3)  # the air's acceleration

# --- line-stretch right-hand side (models/pack.py) -------------------------------------
WK_PK_VECTORS = WORK.add("pk_vectors", 9)  # wind, relative velocity, acceleration

# --- flight right-hand side (models/flight.py) -----------------------------------------
WK_FL_DCM = WORK.add("fl_dcm", 9)  # ground <- body
WK_FL_VECTORS = WORK.add("fl_vectors", 36)  # 12 vectors of 3 (flight._evaluate names them)
WK_FL_DIAG = WORK.add("fl_diagnostics", 16)  # the diagnostics (flight.N_DIAG)
WK_FL_KERNEL = WORK.add("fl_kernel", 7 + 9 + 1)  # kernel parameters, loads, coordinate
WK_FL_MASS = WORK.add("fl_mass_forcing", 42)  # mass matrix (6x6) and forcing (6)

# --- readouts of a state (acceleration, canopy point, riser force) --------------------
WK_POINT_DCM = WORK.add("point_dcm", 9)
WK_POINT_VECTOR = WORK.add("point_vector", 3)
WK_DYDT = WORK.add("dydt", MULTIBODY_STATE_SIZE)  # a state derivative (the largest state)

# --- the UAV's motion for the criteria signals and the monitors ------------------------
WK_MOTION_DCM = WORK.add("motion_dcm", 9)
WK_MOTION_R = WORK.add("motion_r", 3)
WK_MOTION_V = WORK.add("motion_v", 3)
WK_MOTION_W = WORK.add("motion_w", 3)
WK_MOTION_A = WORK.add("motion_a", 3)
WK_MOTION_WIND = WORK.add("motion_wind", 3)
WK_SIGNALS = WORK.add("signals", 16)  # criteria.N_SIGNALS
WK_MARGINS = WORK.add("margins", 8)  # criteria.MAX_CRITERIA

#: Entries of the scratch vector.
WORK_SIZE = WORK.size


def new_work() -> np.ndarray:
    """A scratch vector for the compiled model functions (Python callers: one per loop)."""
    return np.empty(WORK_SIZE)
