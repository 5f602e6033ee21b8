"""The UAV's own kinematic state: the currency of every hand-off between models.

``ModelSpec.uav_state`` (``models/registry.py``) reads it from any model's state through
the compiled ``uav_motion`` and ``uav_attitude``; each descent model builds its own
state from it (``state_from_uav`` of ``multibody``, ``rigid`` and ``pointmass``; the
chute's direction and rate are given beside it, as they are not the UAV's).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from airdropsim.physics.rotation import quat_to_dcm

__all__ = ["UavState", "dcm_to_quat", "rot_x"]


@dataclass
class UavState:
    """The UAV's own state.

    ``r`` mass centre (ground, m), ``e`` ground-to-body quaternion (scalar first; as
    integrated, so not exactly of unit norm: every reader normalises), ``v`` mass-centre
    velocity (ground axes, m/s), ``w`` angular velocity (body axes, rad/s), ``v_body``
    the same velocity in body axes when the source model integrates it (copied exactly
    by the hand-offs; None: ``dcm.T v``).
    """

    r: np.ndarray
    e: np.ndarray
    v: np.ndarray
    w: np.ndarray
    v_body: np.ndarray | None = None

    @property
    def body_velocity(self) -> np.ndarray:
        """Mass-centre velocity in body axes, m/s."""
        return self.dcm.T @ self.v if self.v_body is None else self.v_body

    @property
    def dcm(self) -> np.ndarray:
        c = np.empty((3, 3))
        quat_to_dcm(np.ascontiguousarray(self.e, dtype=float), c)
        return c

    def release_state(self, t: float) -> dict[str, Any]:
        """The flight model's release state (``models.flight_params``) at time ``t``."""
        return {
            "position": self.r.copy(),
            "quaternion": self.e.copy(),
            "body_velocity": np.array(self.body_velocity, dtype=float),
            "body_rates": self.w.copy(),
            "t_release": float(t),
        }


def dcm_to_quat(c: np.ndarray) -> np.ndarray:
    """Scalar-first unit quaternion of the DCM ``c``, with a non-negative scalar part.

    scipy's ``Rotation.from_matrix(c).as_quat()`` in plain float arithmetic: the same
    branch on the largest of the diagonal and the trace and the same sums, normalised by
    the same Euclidean norm (Shepperd 1978), at about 7 µs a call against scipy 1.17's
    120 µs; the unit tests hold it equal to scipy's to the bit (20,000 rotations, and
    100,000 when it was written).  That holds where scipy's compiled norm is not
    contracted to fused multiply-adds (x86-64 wheels; the tests would show it elsewhere).
    A matrix that scipy would not take as it is goes to scipy: one whose Gram matrix is
    off the identity beyond ``np.isclose(..., atol=1e-12)`` (scipy's own test, there on
    a BLAS product that can differ in the last bit) is orthogonalised by scipy first,
    and one with a non-positive determinant (a reflection) is refused by scipy with its
    ``ValueError``.

    Parameters
    ----------
    c : array (3, 3)
        Direction cosines: columns are the child axes in parent axes.

    Returns
    -------
    array (4,)
        ``(w, x, y, z)``, unit norm, ``w >= 0``.

    References
    ----------
    Shepperd, S. W., "Quaternion from rotation matrix", J. Guidance and Control 1(3),
    1978, pp. 223-224.
    """
    m = np.asarray(c, dtype=float).tolist()
    for i in range(3):
        for j in range(i, 3):
            gram = m[i][0] * m[j][0] + m[i][1] * m[j][1] + m[i][2] * m[j][2]
            if not abs(gram - (i == j)) <= 1e-12 + 1e-5 * (i == j):
                return _dcm_to_quat_scipy(c)
    det = (
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    )
    if not det > 0.0:
        return _dcm_to_quat_scipy(c)
    trace = m[0][0] + m[1][1] + m[2][2]
    decision = (m[0][0], m[1][1], m[2][2], trace)
    choice = 0  # the first largest, as argmax
    for i in (1, 2, 3):
        if decision[i] > decision[choice]:
            choice = i
    xyzw = [0.0, 0.0, 0.0, 0.0]
    if choice != 3:
        i = choice
        j = (i + 1) % 3
        k = (j + 1) % 3
        xyzw[i] = 1 - trace + 2 * m[i][i]
        xyzw[j] = m[j][i] + m[i][j]
        xyzw[k] = m[k][i] + m[i][k]
        xyzw[3] = m[k][j] - m[j][k]
    else:
        xyzw[0] = m[2][1] - m[1][2]
        xyzw[1] = m[0][2] - m[2][0]
        xyzw[2] = m[1][0] - m[0][1]
        xyzw[3] = 1 + trace
    x, y, z, w = xyzw
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    q = np.array([w / norm, x / norm, y / norm, z / norm])
    return q if q[0] >= 0 else -q


def _dcm_to_quat_scipy(c: np.ndarray) -> np.ndarray:
    """:func:`dcm_to_quat` by scipy (which orthogonalises a matrix that is not)."""
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(c).as_quat()
    q = np.array([w, x, y, z])
    return q if q[0] >= 0 else -q


def rot_x(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
