"""Each sample's start: the descent state from the current estimate, and its wind.

The estimate gives the UAV's position, velocity, attitude and body rates with their
1-sigma uncertainties.  Sample ``k`` draws its own measurement errors (independent
normal per axis; the attitude error a small rotation about the ground axes applied on
the left, as the noise model makes it, docs/telemetry.md) and its wind: the settled
wind estimate from the history (mean and covariance, ``telemetry.wind_estimate``)
updates the sample's prior steady wind (the scenario's wind with its dispersion) as a
measurement whose error adds the turbulence's gust variance, which a window mean does
not resolve (an ensemble Kalman update, Evensen 1994): in calm air the estimate rules,
in turbulence the prior keeps most of its weight.  The updated wind is constant with
height; the sample's own turbulence adds to it.  While the history is not settled the
sample keeps its prior wind; with it, each sample's gust of now is conditioned on it too
(``predict/gust.py``: the gust persists for tens of seconds).  The canopy is taut along the riser
(``telemetry.canopy_estimate``) with its direction dispersed in a cone of the estimated
1-sigma angle, and swings with the UAV as one pendulum (the chute's angular velocity the
UAV's); the swivel starts at rest, the canopy modes at their static equilibrium
(``modes.initial``).

References
----------
Evensen, G., "Sequential data assimilation with a nonlinear quasi-geostrophic model
using Monte Carlo methods to forecast error statistics", *J. Geophys. Res.* 99(C5),
10143-10162, 1994 (the ensemble Kalman update of the wind).
Knacke, T. W., *Parachute Recovery Systems Design Manual*, NWC TP 6575, 1992, sec. 7
(the suspended system as a pendulum about the canopy under a taut riser).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from airdropsim.models import layout as L
from airdropsim.models.registry import ModelSpec
from airdropsim.models.uav_state import UavState
from airdropsim.physics.environment import EnvironmentBatch, sample_environment
from airdropsim.physics.wind import SHEAR_NONE, W_FROM_HEADING, W_SHEAR_MODEL, W_SPEED
from airdropsim.predict.gust import GustModel, condition_gusts
from airdropsim.telemetry.canopy_estimate import canopy_along_riser
from airdropsim.telemetry.estimate import Estimate

#: Number of standard normal draws per sample (:func:`draw_starts`).
N_NORMALS = 18

__all__ = [
    "N_NORMALS",
    "SampleStarts",
    "draw_starts",
    "stated_sigma",
    "steady_wind",
    "wind_speed_heading",
]


def steady_wind(speed, from_heading_deg) -> np.ndarray:
    """Ground-frame steady wind (n, 3), m/s, of the packed speed and from-heading.

    ``physics.wind``: the from-heading is clockwise from +x seen from above (towards +z),
    and the air moves towards the opposite direction.
    """
    speed = np.asarray(speed, dtype=float).reshape(-1)
    h = np.radians(np.asarray(from_heading_deg, dtype=float).reshape(-1))
    return np.column_stack([-speed * np.cos(h), np.zeros_like(speed), -speed * np.sin(h)])


def wind_speed_heading(wind: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Speed (m/s) and from-heading (deg, ``physics.wind``) of ground-frame winds (n, 3)."""
    w = np.atleast_2d(wind)
    speed = np.hypot(w[:, 0], w[:, 2])
    heading = np.degrees(np.arctan2(-w[:, 2], -w[:, 0]))
    return speed, heading


@dataclass(frozen=True)
class SampleStarts:
    """The start of ``n`` samples (one row each).

    ``y``: states in the descent model's layout; ``envs``: their air with the wind
    written in; ``wind``: each sample's steady wind, ground axes, m/s.
    """

    y: np.ndarray
    envs: EnvironmentBatch
    wind: np.ndarray


def stated_sigma(value, default) -> np.ndarray:
    """An estimate's stated 1-sigma ``value``, or ``default`` when it states none."""
    return np.asarray(default if value is None else value, dtype=float)


def _cone(axis: np.ndarray, sigma: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Unit vectors about ``axis`` (n, 3) tilted by ``sigma`` (n,) times two normals."""
    helper = np.where(np.abs(axis[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    e1 = np.cross(axis, helper)
    e1 /= np.linalg.norm(e1, axis=1)[:, None]
    e2 = np.cross(axis, e1)
    d = axis + sigma[:, None] * (normals[:, :1] * e1 + normals[:, 1:2] * e2)
    return d / np.linalg.norm(d, axis=1)[:, None]


def _wind_update(prior, prior_cov, mean, cov, gust_sigma, normals, axes) -> np.ndarray:
    """Each sample's prior wind (n, 2) updated with the wind estimate's settled ``axes``
    (ensemble Kalman filter with perturbed observations, Evensen 1994):
    ``w = w_p + K (m_k - H w_p)``, ``K = P H^T (H P H^T + R)^-1``, ``H`` the rows of the
    settled axes, ``m_k`` the estimate plus its own error draw, ``R`` the estimate's
    covariance plus the unresolved gust's variance."""
    h = np.eye(2)[axes]
    r = h @ (np.asarray(cov, dtype=float) + gust_sigma**2 * np.eye(2)) @ h.T
    p = np.zeros((2, 2)) if prior_cov is None else np.asarray(prior_cov, dtype=float)
    jitter = 1e-12 * np.eye(h.shape[0])
    gain = p @ h.T @ np.linalg.inv(h @ p @ h.T + r + jitter)
    meas = mean[axes] + normals[:, : h.shape[0]] @ np.linalg.cholesky(r + jitter).T
    return prior + (meas - prior @ h.T) @ gain.T


def draw_starts(
    est: Estimate,
    spec: ModelSpec,
    params: np.ndarray,
    envs: EnvironmentBatch,
    normals: np.ndarray,
    settings,
    wind_mean: np.ndarray | None,
    wind_cov: np.ndarray | None,
    prior_cov: np.ndarray | None = None,
    gust_sigma: float = 0.0,
    gusts: GustModel | None = None,
    settled: np.ndarray | None = None,
) -> SampleStarts:
    """The descent states and air of the samples (module docstring).

    Parameters
    ----------
    est : Estimate
        The current estimate.
    spec : ModelSpec
        The descent model.
    params : ndarray (n, N_PARAMS)
        The samples' packed parameters.
    envs : EnvironmentBatch
        The samples' air (a copy is returned with the wind written in).
    normals : ndarray (n, 18)
        Standard normal draws of each sample (columns: position 0-2, velocity 3-5,
        attitude 6-8, rates 9-11, canopy cone 12-13, wind 14-15, gust 16-17).
    settings : PredictorSettings
        The default sigmas.
    wind_mean, wind_cov : ndarray (3,), (2, 2) or None
        The settled wind estimate (horizontal ``x, z``), or None: the samples' priors.
    prior_cov : ndarray (2, 2), optional
        Covariance of the prior steady winds (``x, z``) over the whole sample pool.
    gust_sigma : float
        1-sigma of the turbulence's horizontal gust (Dryden), m/s: what a window mean
        of the ground velocity does not resolve.
    gusts : GustModel or None
        The samples' Dryden constants: with a settled wind estimate each sample's gust
        is conditioned on it (``predict/gust.py``); None: the samples keep their own.
    settled : ndarray (2,) of bool, optional
        The settled axes (x, z) of the wind estimate, the only ones used (default both).
    """
    n = params.shape[0]
    pos = est.position + normals[:, 0:3] * stated_sigma(est.position_sigma, settings.position_sigma)
    vel = est.velocity + normals[:, 3:6] * stated_sigma(est.velocity_sigma, settings.velocity_sigma)
    tilt = normals[:, 6:9] * stated_sigma(est.attitude_sigma, settings.attitude_sigma)
    dcm = Rotation.from_rotvec(tilt).as_matrix() @ est.dcm  # R(dtheta) C_meas
    rates = est.body_rates + normals[:, 9:12] * stated_sigma(est.rate_sigma, settings.rate_sigma)
    envs = envs.take(np.arange(n))  # own copy (its tables may be conditioned in place)
    prior = steady_wind(envs.wind[:, W_SPEED], envs.wind[:, W_FROM_HEADING])
    axes = np.ones(2, dtype=bool) if settled is None else np.asarray(settled, dtype=bool)
    if wind_mean is not None:
        wh = _wind_update(prior[:, [0, 2]], prior_cov, wind_mean[[0, 2]], wind_cov,
                          gust_sigma, normals[:, 14:16], axes)  # fmt: skip
        wind = np.column_stack([wh[:, 0], np.zeros(n), wh[:, 1]])
        air = wind
        if gusts is not None:  # before the prior wind is overwritten: the tables' u axes
            air = condition_gusts(envs, gusts, est.t, wind_mean[[0, 2]], wind_cov, axes,
                                  settings.wind_window, wind, normals[:, 16:18])  # fmt: skip
        speed, heading = wind_speed_heading(wind)
        envs.wind[:, W_SPEED] = speed
        envs.wind[:, W_FROM_HEADING] = heading
        envs.wind[:, W_SHEAR_MODEL] = SHEAR_NONE
        envs.profile_levels[:] = 0.0  # a constant wind replaces a profile
    else:
        wind = air = prior
    xyzw = Rotation.from_matrix(dcm).as_quat()  # as models.uav_state.dcm_to_quat, batched
    quats = np.column_stack([xyzw[:, 3], xyzw[:, :3]])
    quats = np.where(quats[:, :1] < 0.0, -quats, quats)
    v_sigma = float(
        np.hypot(
            np.max(stated_sigma(est.velocity_sigma, settings.velocity_sigma)), settings.air_sigma
        )
    )
    # the air's spread per axis: the estimate's on a settled axis, else the prior winds'
    # over the pool (not this batch's, so that a sample does not depend on its batch)
    spread = np.zeros(2) if prior_cov is None else np.diag(prior_cov).copy()
    if wind_cov is not None:
        spread[axes] = np.diag(wind_cov)[axes]
    v_sigma = float(np.hypot(v_sigma, np.sqrt(np.max(spread))))
    a_sigma = float(np.max(stated_sigma(est.attitude_sigma, settings.attitude_sigma)[[0, 2]]))
    # the direction only: ``from_uav`` puts the canopy at the model's own riser length
    canopy = canopy_along_riser(
        pos, vel, quats, rates, air, 1.0, attitude_sigma=a_sigma, velocity_sigma=v_sigma
    )
    axis = -_cone(canopy.direction, canopy.angle_sigma, normals[:, 12:14])
    y = np.empty((n, spec.state_size))
    for j in range(n):
        u = UavState(pos[j], quats[j], vel[j], rates[j])
        omega = dcm[j] @ rates[j]
        y[j] = spec.from_uav(u, axis[j], omega, params[j])
        if spec.equilibrium is not None and params[j, L.P_MODES_ON] > 0.5:
            spec.equilibrium(y[j], params[j], sample_environment(envs, j), est.t)
    return SampleStarts(y, envs, wind)
