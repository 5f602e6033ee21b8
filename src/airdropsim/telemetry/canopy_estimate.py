"""The unmeasured canopy, taken taut along the riser, from the UAV's estimate and the wind.

Under the canopy the riser is in tension, so the canopy's mass centre lies on the line
from the UAV's mass centre along the riser, at the distance ``riser_distance`` (UAV mass
centre to canopy mass centre, m: the model's hanging geometry, e.g. ``|chute - uav|`` of
``trajectory.csv`` in steady descent).  Two measurements give the riser's direction:

* the UAV's tail axis ``-x_body``: the hanging UAV lines up with the riser (the model's
  ``riser_angle`` is a few degrees while it swings, ~0 when settled), within
  ``attitude_sigma`` and the allowance ``riser_angle_sigma``;
* the air-relative velocity reversed, ``-(v - w) / |v - w|``: the canopy's drag pulls it
  upwind of the payload along the relative wind, within
  ``velocity_sigma / |v - w|`` (rad; velocity and wind uncertainty over the airspeed).

The estimate is their inverse-variance weighted mean direction; its dispersion (1-sigma
angle about it) adds half the angle between the two in quadrature, so two directions that
disagree widen it.  The canopy moves with the UAV as one pendulum:
``v_canopy = v_uav + omega x (r_canopy - r_uav)`` with ``omega`` the UAV's angular
velocity in ground axes.  Pure functions of arrays, one row per estimate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from airdropsim.physics.rotation import quat_to_dcm_many

__all__ = ["RISER_ANGLE_SIGMA", "CanopyEstimate", "canopy_along_riser"]

#: Allowance for the angle between the UAV's tail axis and the riser, rad (3 deg: the
#: model's riser_angle while the system still swings after opening, docs/telemetry.md).
RISER_ANGLE_SIGMA = math.radians(3.0)


@dataclass(frozen=True)
class CanopyEstimate:
    """The canopy taut along the riser (arrays with one row per estimate).

    Attributes
    ----------
    direction : ndarray (n, 3)
        Unit vector from the UAV's mass centre to the canopy's, ground axes.
    position, velocity : ndarray (n, 3)
        Canopy mass centre, ground frame, m and m/s.
    angle_sigma : ndarray (n,)
        1-sigma dispersion of the direction (a cone half-angle), rad.
    from_attitude, from_airflow : ndarray (n, 3)
        The two measured directions.
    """

    direction: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    angle_sigma: np.ndarray
    from_attitude: np.ndarray
    from_airflow: np.ndarray


def _rows(a, width: int) -> np.ndarray:
    return np.atleast_2d(np.asarray(a, dtype=float)).reshape(-1, width)


def canopy_along_riser(
    position,
    velocity,
    quaternion,
    body_rates,
    wind,
    riser_distance: float,
    *,
    attitude_sigma: float = math.radians(0.5),
    velocity_sigma: float = 0.1,
    riser_angle_sigma: float = RISER_ANGLE_SIGMA,
) -> CanopyEstimate:
    """The canopy's position and velocity from UAV estimates (module docstring).

    Parameters
    ----------
    position, velocity : array (n, 3) or (3,)
        UAV mass centre, ground frame, m and m/s.
    quaternion : array (n, 4) or (4,)
        Ground-to-body quaternions.
    body_rates : array (n, 3) or (3,)
        UAV angular velocity, body axes, rad/s.
    wind : array (n, 3) or (3,)
        Wind at the UAV, ground axes, m/s (e.g. :func:`estimate_wind`).
    riser_distance : float
        UAV mass centre to canopy mass centre, m.
    attitude_sigma, velocity_sigma, riser_angle_sigma : float
        1-sigma of the tilt (rad), of the air-relative velocity (m/s) and the allowance
        for the riser angle (rad).
    """
    r = _rows(position, 3)
    v = _rows(velocity, 3)
    dcm = quat_to_dcm_many(_rows(quaternion, 4))
    w_ground = np.einsum("nij,nj->ni", dcm, _rows(body_rates, 3))
    v_air = v - _rows(wind, 3)
    airspeed = np.linalg.norm(v_air, axis=1)
    d_att = -dcm[:, :, 0]
    d_air = -v_air / np.maximum(airspeed, 1e-9)[:, None]
    var_att = attitude_sigma**2 + riser_angle_sigma**2
    var_air = (velocity_sigma / np.maximum(airspeed, 1e-9)) ** 2
    w_att = 1.0 / var_att
    w_air = 1.0 / np.maximum(var_air, 1e-12)
    d = w_att * d_att + w_air[:, None] * d_air
    d /= np.linalg.norm(d, axis=1)[:, None]
    between = np.arccos(np.clip(np.einsum("ij,ij->i", d_att, d_air), -1.0, 1.0))
    angle_sigma = np.sqrt(1.0 / (w_att + w_air) + 0.25 * between**2)
    arm = riser_distance * d
    return CanopyEstimate(d, r + arm, v + np.cross(w_ground, arm), angle_sigma, d_att, d_air)
