"""The measurement-noise model of simulated telemetry: a u-blox class GNSS and a MEMS IMU.

The errors added to the true states (docs/telemetry.md, "The noise model", gives the reasons
and sources of every magnitude):

* **GNSS position**: a first-order Gauss-Markov process per ground axis, stationary
  1-sigma ``position_sigma_horizontal`` (x, z) and ``position_sigma_vertical`` (y),
  correlation time ``position_correlation_time``.  The first value is drawn from the
  stationary distribution, so every sample has the stated sigma.
* **GNSS velocity**: white, 1-sigma ``velocity_sigma`` per axis.
* **Attitude**: a small rotation about the *ground* axes applied on the left,
  ``C_meas = R(dtheta) C_true``, each component a Gauss-Markov process of correlation
  time ``attitude_correlation_time``: ``attitude_sigma_tilt`` about the horizontal axes
  (x, z), ``attitude_sigma_heading`` about the vertical (y).  Defined at any attitude,
  nose-down included.
* **Gyro**: a constant bias per axis and flight, ``N(0, gyro_bias_sigma^2)``, plus white
  noise ``gyro_noise_sigma`` per sample, in body axes.

The uncertainties stated with each estimate are the model's 1-sigma values: position
``(h, v, h)``, velocity ``velocity_sigma``, attitude ``(tilt, heading, tilt)`` and rates
``sqrt(gyro_bias_sigma^2 + gyro_noise_sigma^2)`` (the bias is unknown to the reader).

Every draw comes from the one ``numpy.random.Generator`` given, in a fixed order:
position, velocity, attitude, gyro bias, gyro noise.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from airdropsim.telemetry.estimate import EstimateSeries

__all__ = ["NoiseModel", "NoiseRealisation", "add_noise", "gauss_markov"]


@dataclass(frozen=True)
class NoiseModel:
    """1-sigma magnitudes of the telemetry errors (SI: m, m/s, rad, rad/s, s)."""

    position_sigma_horizontal: float = 2.1
    position_sigma_vertical: float = 3.5
    position_correlation_time: float = 60.0
    velocity_sigma: float = 0.1
    attitude_sigma_tilt: float = math.radians(0.5)
    attitude_sigma_heading: float = math.radians(2.0)
    attitude_correlation_time: float = 5.0
    gyro_bias_sigma: float = math.radians(0.1)
    gyro_noise_sigma: float = math.radians(0.1)

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"noise model: {name} must be a finite number >= 0")
        for name in ("position_correlation_time", "attitude_correlation_time"):
            if getattr(self, name) <= 0:
                raise ValueError(f"noise model: {name} must be > 0")

    @classmethod
    def off(cls) -> NoiseModel:
        """No noise: the estimates are the true states (sigmas zero)."""
        return cls(0.0, 0.0, 60.0, 0.0, 0.0, 0.0, 5.0, 0.0, 0.0)

    @property
    def position_sigma(self) -> np.ndarray:
        """Stated position 1-sigma in ground axes (x, y, z), m."""
        h, v = self.position_sigma_horizontal, self.position_sigma_vertical
        return np.array([h, v, h])

    @property
    def attitude_sigma(self) -> np.ndarray:
        """Stated attitude 1-sigma about the ground axes (x, y, z), rad."""
        t, h = self.attitude_sigma_tilt, self.attitude_sigma_heading
        return np.array([t, h, t])

    @property
    def rate_sigma(self) -> float:
        """Stated body-rate 1-sigma per axis (bias and noise together), rad/s."""
        return math.hypot(self.gyro_bias_sigma, self.gyro_noise_sigma)

    def to_dict(self) -> dict[str, float]:
        """The magnitudes, JSON-ready (SI units)."""
        return asdict(self)


@dataclass(frozen=True)
class NoiseRealisation:
    """What one draw of the noise was: the gyro bias (body axes, rad/s) and the seed."""

    seed: int | None
    gyro_bias: tuple[float, float, float]

    def to_dict(self) -> dict:
        return {"seed": self.seed, "gyro_bias_rad_s": list(self.gyro_bias)}


def gauss_markov(n: int, dt: float, sigma, tau: float, rng: np.random.Generator) -> np.ndarray:
    """``n`` samples (n, k) of stationary first-order Gauss-Markov processes.

    ``x[0] ~ N(0, sigma^2)``, ``x[i+1] = phi x[i] + sigma sqrt(1 - phi^2) w[i]`` with
    ``phi = exp(-dt / tau)`` and ``w`` standard normal: the exact discretisation of
    ``dx/dt = -x / tau + noise``, so every sample has variance ``sigma^2`` and the lag-j
    correlation is ``phi^j`` (Gelb 1974, *Applied Optimal Estimation*, sec. 3.8).
    """
    sigma = np.atleast_1d(np.asarray(sigma, dtype=float))
    phi = math.exp(-dt / tau)
    w = rng.standard_normal((n, sigma.size))
    x = np.empty((n, sigma.size))
    x[0] = w[0]
    gain = math.sqrt(1.0 - phi * phi)
    for i in range(1, n):
        x[i] = phi * x[i - 1] + gain * w[i]
    return x * sigma


def add_noise(
    truth: EstimateSeries, model: NoiseModel, rng: np.random.Generator, seed: int | None = None
) -> tuple[EstimateSeries, NoiseRealisation]:
    """The estimates a flight controller would report for the true states ``truth``.

    ``truth`` must be on a uniform time grid (its step sets the correlation of the
    Gauss-Markov terms).  Returns the noisy series, with the model's 1-sigma values as
    its uncertainties, and the drawn gyro bias.
    """
    n = len(truth)
    dt = float(np.median(np.diff(truth.t))) if n > 1 else 1.0
    pos_err = gauss_markov(n, dt, model.position_sigma, model.position_correlation_time, rng)
    vel_err = model.velocity_sigma * rng.standard_normal((n, 3))
    rotvec = gauss_markov(n, dt, model.attitude_sigma, model.attitude_correlation_time, rng)
    bias = model.gyro_bias_sigma * rng.standard_normal(3)
    gyro = model.gyro_noise_sigma * rng.standard_normal((n, 3))

    q = truth.quaternion
    r_true = Rotation.from_quat(np.column_stack([q[:, 1:], q[:, 0]]))
    xyzw = (Rotation.from_rotvec(rotvec) * r_true).as_quat()
    q_meas = np.column_stack([xyzw[:, 3], xyzw[:, :3]])
    q_meas = np.where(q_meas[:, :1] < 0.0, -q_meas, q_meas)
    ones = np.ones((n, 1))
    noisy = EstimateSeries(
        truth.t.copy(),
        truth.position + pos_err,
        truth.velocity + vel_err,
        q_meas,
        truth.body_rates + bias + gyro,
        position_sigma=ones * model.position_sigma,
        velocity_sigma=ones * np.full(3, model.velocity_sigma),
        attitude_sigma=ones * model.attitude_sigma,
        rate_sigma=ones * np.full(3, model.rate_sigma),
        source=truth.source,
        notes=list(truth.notes),
    )
    return noisy, NoiseRealisation(seed, tuple(float(b) for b in bias))
