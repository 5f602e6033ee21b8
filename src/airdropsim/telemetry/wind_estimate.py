"""The horizontal wind estimated from a window of recent estimates under the canopy.

Model of the air-relative motion: the hanging system (UAV, riser, stable canopy) descends
along the air's vertical, so its mean horizontal air-relative velocity is zero and its
ground velocity is the wind plus a swing of zero mean::

    v_ground_h(t) = w_h + v_swing(t) + noise(t)

This holds once the system has settled under the canopy (after the carrier's forward
speed has decayed, a few seconds after line stretch: docs/telemetry.md); it does not
hold for a gliding (trimmed flat circular) canopy, whose mean air-relative speed is the
glide.  The estimate is the window mean of the horizontal ground velocity; its variance
per axis is that of a mean of autocorrelated samples plus an allowance for the residual
mean air-relative speed::

    sigma^2 = s^2 / n_eff + sigma_air^2,   n_eff = n (1 - rho) / (1 + rho)

with ``s`` the sample standard deviation in the window (swing and measurement noise),
``rho`` the lag-1 autocorrelation (clipped to [0, 0.99]; the AR(1) effective sample size,
Bretherton et al. 1999, *J. Climate* 12, 1990-2009) and ``sigma_air`` the allowance
(default :data:`AIR_RELATIVE_SIGMA`).  Ground axes: ``x`` along track, ``z`` to its right.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["AIR_RELATIVE_SIGMA", "WindEstimate", "estimate_wind"]

#: Allowance for the mean horizontal air-relative speed of the hanging system, m/s: a
#: stable canopy's steady descent is vertical in the air, but asymmetries of a real canopy
#: make it wander; 0.2 m/s is 2 % of the 10 m/s descent (a 1 deg mean riser tilt).
AIR_RELATIVE_SIGMA = 0.2


@dataclass(frozen=True)
class WindEstimate:
    """A horizontal wind estimate.

    Attributes
    ----------
    wind : ndarray (3,)
        Wind in ground axes, m/s (``y`` = 0: no vertical air motion is estimated).
    covariance : ndarray (2, 2)
        Covariance of the ``(x, z)`` components, m^2/s^2.
    t_start, t_end : float
        The window, s.
    n : int
        Estimates used.
    n_effective : ndarray (2,)
        Effective sample sizes of the ``x`` and ``z`` means.
    drift : ndarray (2,)
        Mean of the window's second half minus its first half, m/s: well above the sigma,
        the system has not settled (or the wind changes along the fall).
    """

    wind: np.ndarray
    covariance: np.ndarray
    t_start: float
    t_end: float
    n: int
    n_effective: np.ndarray
    drift: np.ndarray

    @property
    def sigma(self) -> np.ndarray:
        """1-sigma of the ``(x, z)`` components, m/s."""
        return np.sqrt(np.diag(self.covariance))

    @property
    def speed(self) -> float:
        """Horizontal wind speed, m/s."""
        return float(math.hypot(self.wind[0], self.wind[2]))

    def from_heading(self, track_heading_deg: float) -> float:
        """Meteorological direction the wind comes from, deg clockwise from true north."""
        to_north = math.degrees(math.atan2(self.wind[2], self.wind[0])) + track_heading_deg
        return (to_north + 180.0) % 360.0


def _n_effective(x: np.ndarray) -> float:
    n = x.size
    d = x - x.mean()
    denom = float(d @ d)
    rho = float(d[1:] @ d[:-1]) / denom if denom > 0 else 0.0
    rho = min(max(rho, 0.0), 0.99)
    return n * (1.0 - rho) / (1.0 + rho)


def estimate_wind(
    t,
    v_ground,
    window: float = 5.0,
    t_end: float | None = None,
    air_relative_sigma: float = AIR_RELATIVE_SIGMA,
) -> WindEstimate:
    """Horizontal wind from the ground velocities of the last ``window`` seconds.

    Parameters
    ----------
    t : array (n,)
        Estimate times, s, increasing.
    v_ground : array (n, 3)
        UAV ground velocities, ground axes, m/s.
    window : float
        Length of the window ending at ``t_end``, s.
    t_end : float, optional
        End of the window (default: the last time).
    air_relative_sigma : float
        Allowance for the mean horizontal air-relative speed, m/s.

    Raises
    ------
    ValueError
        Fewer than 3 estimates in the window.
    """
    t = np.asarray(t, dtype=float)
    v = np.asarray(v_ground, dtype=float).reshape(-1, 3)
    t1 = float(t[-1]) if t_end is None else float(t_end)
    inside = (t >= t1 - window) & (t <= t1)
    n = int(inside.sum())
    if n < 3:
        raise ValueError(
            f"wind estimate: {n} estimate(s) in the window [{t1 - window:.6g}, {t1:.6g}] s, need 3"
        )
    vh = v[inside][:, [0, 2]]
    mean = vh.mean(axis=0)
    s2 = vh.var(axis=0, ddof=1)
    n_eff = np.array([_n_effective(vh[:, k]) for k in range(2)])
    var = s2 / n_eff + air_relative_sigma**2
    half = n // 2
    drift = vh[half:].mean(axis=0) - vh[:half].mean(axis=0)
    tw = t[inside]
    return WindEstimate(
        np.array([mean[0], 0.0, mean[1]]),
        np.diag(var),
        float(tw[0]),
        float(tw[-1]),
        n,
        n_eff,
        drift,
    )
