"""Quaternion kinematics (scalar first, sympy's ``orient_quaternion`` convention).

``dcm(e)`` maps child-frame components to parent-frame components: its columns are
the child's axes in the parent.  ``e' = G(e) w`` with ``w`` the child's angular
velocity in child axes (Kane & Levinson 1985, Table 4.13.1).
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def quat_to_dcm(e, out):
    """Fill ``out`` (3x3) with the direction cosines of the normalised quaternion ``e``."""
    n = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2] + e[3] * e[3])
    a = e[0] / n
    b = e[1] / n
    c = e[2] / n
    d = e[3] / n
    out[0, 0] = a * a + b * b - c * c - d * d
    out[0, 1] = 2.0 * (b * c - a * d)
    out[0, 2] = 2.0 * (a * c + b * d)
    out[1, 0] = 2.0 * (a * d + b * c)
    out[1, 1] = a * a - b * b + c * c - d * d
    out[1, 2] = 2.0 * (c * d - a * b)
    out[2, 0] = 2.0 * (b * d - a * c)
    out[2, 1] = 2.0 * (a * b + c * d)
    out[2, 2] = a * a - b * b - c * c + d * d


def quat_to_dcm_many(quats):
    """Direction cosines (n, 3, 3) of quaternions (n, 4): :func:`quat_to_dcm`, vectorised.

    The same operations in the same order, so the same bits.
    """
    e = np.asarray(quats, dtype=float)
    nrm = np.sqrt(e[:, 0] * e[:, 0] + e[:, 1] * e[:, 1] + e[:, 2] * e[:, 2] + e[:, 3] * e[:, 3])
    a, b, c, d = e[:, 0] / nrm, e[:, 1] / nrm, e[:, 2] / nrm, e[:, 3] / nrm
    out = np.empty((e.shape[0], 3, 3))
    out[:, 0, 0] = a * a + b * b - c * c - d * d
    out[:, 0, 1] = 2.0 * (b * c - a * d)
    out[:, 0, 2] = 2.0 * (a * c + b * d)
    out[:, 1, 0] = 2.0 * (a * d + b * c)
    out[:, 1, 1] = a * a - b * b + c * c - d * d
    out[:, 1, 2] = 2.0 * (c * d - a * b)
    out[:, 2, 0] = 2.0 * (b * d - a * c)
    out[:, 2, 1] = 2.0 * (a * b + c * d)
    out[:, 2, 2] = a * a - b * b - c * c + d * d
    return out


@numba.njit(cache=True, nogil=True)
def quat_rate(e, w, out):
    """``out = G(e) w``: quaternion derivative for body-axis angular velocity ``w``."""
    out[0] = 0.5 * (-e[1] * w[0] - e[2] * w[1] - e[3] * w[2])
    out[1] = 0.5 * (e[0] * w[0] - e[3] * w[1] + e[2] * w[2])
    out[2] = 0.5 * (e[3] * w[0] + e[0] * w[1] - e[1] * w[2])
    out[3] = 0.5 * (-e[2] * w[0] + e[1] * w[1] + e[0] * w[2])


def quat_from_axis_angle(axis, angle):
    """Quaternion of a rotation by ``angle`` (rad) about the unit ``axis``.

    Plain float arithmetic (the cost of a call is that of its few flops, not of
    building small arrays): the axis is normalised by its Euclidean norm.
    """
    ax, ay, az = (float(a) for a in axis)
    norm = math.sqrt(ax * ax + ay * ay + az * az)
    c = math.cos(angle / 2)
    s = math.sin(angle / 2)
    return np.array([c, s * (ax / norm), s * (ay / norm), s * (az / norm)])


def quat_multiply(p, q):
    """Hamilton product ``p q`` (rotation q applied in the frame rotated by p)."""
    a1, b1, c1, d1 = (float(v) for v in p)
    a2, b2, c2, d2 = (float(v) for v in q)
    return np.array(
        [
            a1 * a2 - b1 * b2 - c1 * c2 - d1 * d2,
            a1 * b2 + b1 * a2 + c1 * d2 - d1 * c2,
            a1 * c2 - b1 * d2 + c1 * a2 + d1 * b2,
            a1 * d2 + b1 * c2 - c1 * b2 + d1 * a2,
        ]
    )


def quat_from_pitch_yaw_roll(pitch, yaw, roll):
    """Attitude from the body-fixed Z-Y-X chart used in the outputs (radians).

    Rotate about ground z (pitch, nose up positive), then the new y (yaw), then the
    new x (roll).  With y up this chart is regular at nose-down (pitch -90 deg); it is
    singular only at yaw = +-90 deg (nose pointing cross-track), which is used for
    output alone: the state is a quaternion.
    """
    qz = quat_from_axis_angle((0, 0, 1), pitch)
    qy = quat_from_axis_angle((0, 1, 0), yaw)
    qx = quat_from_axis_angle((1, 0, 0), roll)
    return quat_multiply(quat_multiply(qz, qy), qx)


def dcm_to_pitch_yaw_roll(dcm):
    """Inverse of :func:`quat_from_pitch_yaw_roll` for arrays of DCMs (..., 3, 3).

    Returns pitch, yaw, roll in radians.  ``dcm`` columns are body axes in ground axes.
    """
    dcm = np.asarray(dcm)
    # R = Rz(pitch) Ry(yaw) Rx(roll); R[2,0] = -sin(yaw)
    yaw = np.arcsin(np.clip(-dcm[..., 2, 0], -1.0, 1.0))
    pitch = np.arctan2(dcm[..., 1, 0], dcm[..., 0, 0])
    roll = np.arctan2(dcm[..., 2, 1], dcm[..., 2, 2])
    return pitch, yaw, roll
