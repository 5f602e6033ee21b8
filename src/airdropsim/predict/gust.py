"""Each sample's gust conditioned on the history: the gust of the last seconds persists.

At the heights of a descent the Dryden gusts are correlated over ``tau = L / V``, the
scale length over the parachute's speed through the air mass: tens of seconds
(``models.air.turbulence_settings``), far longer than the few seconds to the release.
Under a settled canopy the window mean ``m`` of the horizontal ground velocity
(``telemetry.wind_estimate``) measures the air's horizontal velocity over the last
window: the steady wind plus the gust of now.  Each sample's own turbulence table
``g_k`` (its own Dryden draw, ground axes) is replaced by a draw of the same process
given that its horizontal gust at the estimate's time ``t0`` is ``h_k``:

    g'_k(t) = g_k(t) + rho(|t - t0|) (h_k - g_k(t0))       per turbulence axis u, v

For a stationary Gaussian process ``g(t) - rho(|t - t0|) g(t0)`` is independent of
``g(t0)``, so ``g'_k`` is an exact draw of the process given ``g(t0) = h_k`` (a
constrained realisation, Hoffman & Ribak 1991).  ``rho`` is the Dryden autocorrelation
of each axis (MIL-F-8785C): ``rho_u(s) = exp(-s / tau_u)`` along the mean wind,
``rho_v(s) = (1 - s / (2 tau_v)) exp(-s / tau_v)`` across it.  The value is
``h_k = m + e_k - w_k``, ``w_k`` the sample's steady wind (after the ensemble update,
``predict/start.py``) and ``e_k ~ N(0, C_k)``, ``C_k`` the wind estimate's covariance
plus the variance of the gust of now about its window mean, for a first-order process
``sigma_u^2 [1 - 2 (1 - e^-a) / a + 2 (a - 1 + e^-a) / a^2]``, ``a = W / tau_u`` (the
window ``W``).  The vertical gust keeps the sample's own draw: the descent rate that
would measure it depends as much on the unknown drag area and mass.

References
----------
Hoffman, Y. and Ribak, E., "Constrained realizations of Gaussian fields: a simple
algorithm", *Astrophys. J.* 380, L5-L8, 1991.
MIL-F-8785C, *Flying Qualities of Piloted Airplanes*, 1980, sec. 3.7 (the Dryden forms).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from airdropsim.models.air import turbulence_settings
from airdropsim.physics.environment import EnvironmentBatch
from airdropsim.physics.turbulence_table import table_value
from airdropsim.physics.wind import W_FROM_HEADING, W_SPEED, W_TURB_ON

__all__ = ["GustModel", "condition_gusts", "gust_model", "window_variance"]


@dataclass(frozen=True)
class GustModel:
    """The Dryden time constants ``tau`` (n, 2: u, v), s, and ``sigma_u`` (n,), m/s, of
    ``n`` samples' turbulence."""

    tau: np.ndarray
    sigma_u: np.ndarray

    def take(self, index) -> GustModel:
        return GustModel(self.tau[index], self.sigma_u[index])


def gust_model(scenarios) -> GustModel | None:
    """The gust model of the samples' scenarios; None when they have no turbulence."""
    rows = []
    for s in scenarios:
        d = turbulence_settings(s)
        if "sigma_u" not in d:
            return None
        v = float(d["airspeed"])
        rows.append((float(d["length_u"]) / v, float(d["length_v"]) / v, float(d["sigma_u"])))
    a = np.array(rows, dtype=float)
    return GustModel(np.ascontiguousarray(a[:, :2]), a[:, 2].copy())


def window_variance(sigma: np.ndarray, tau: np.ndarray, window: float) -> np.ndarray:
    """Variance of a first-order gust now about its mean over the last ``window`` s,
    m^2/s^2 (module docstring)."""
    a = window / np.asarray(tau, dtype=float)
    return sigma**2 * (1.0 - 2.0 * (-np.expm1(-a)) / a + 2.0 * (a + np.expm1(-a)) / a**2)


def _rho(s: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Dryden autocorrelations (k, 2) at lags ``s`` (k,) for ``tau = (tau_u, tau_v)``."""
    x = np.abs(s)[:, None] / tau[None, :]
    return np.column_stack([np.exp(-x[:, 0]), (1.0 - 0.5 * x[:, 1]) * np.exp(-x[:, 1])])


def condition_gusts(
    envs: EnvironmentBatch,
    gusts: GustModel,
    t0: float,
    measured: np.ndarray,
    cov: np.ndarray,
    window: float,
    steady: np.ndarray,
    normals: np.ndarray,
) -> np.ndarray:
    """Condition the turbulence tables of ``envs`` (changed in place) on the measured air.

    Parameters
    ----------
    envs : EnvironmentBatch
        The samples' own air (their tables are rewritten); its packed wind must still be
        the prior (the u axis of a table is along the prior wind).
    gusts : GustModel
        The samples' Dryden constants.
    t0 : float
        The estimate's time, s.
    measured, cov : ndarray (2,), (2, 2)
        The window mean of the horizontal ground velocity (x, z), m/s, and its covariance.
    window : float
        The window's length, s.
    steady : ndarray (n, 3)
        The samples' steady winds, ground axes, m/s.
    normals : ndarray (n, 2)
        Standard normal draws of the measurement error.

    Returns
    -------
    ndarray (n, 3)
        Each sample's air at ``t0`` (steady wind plus its conditioned gust), m/s.
    """
    n = steady.shape[0]
    air = steady.copy()
    extra = window_variance(gusts.sigma_u, gusts.tau[:, 0], window)
    for j in range(n):
        if envs.wind[j, W_TURB_ON] == 0.0:
            continue
        c = np.asarray(cov, dtype=float) + extra[j] * np.eye(2)
        h = measured + np.linalg.cholesky(c + 1e-12 * np.eye(2)) @ normals[j] - steady[j, [0, 2]]
        rows = int(envs.turb_rows[j])
        table = envs.turbulence[j, :rows]
        g0 = np.asarray(table_value(t0, envs.turb_t0[j], envs.turb_dt[j], table))
        toward = np.radians(envs.wind[j, W_FROM_HEADING] + 180.0 if envs.wind[j, W_SPEED] > 0
                            else 0.0)  # fmt: skip
        e_u = np.array([np.cos(toward), 0.0, np.sin(toward)])
        e_v = np.array([-np.sin(toward), 0.0, np.cos(toward)])
        dh = np.array([h[0], 0.0, h[1]]) - np.array([g0[0], 0.0, g0[2]])
        lag = envs.turb_t0[j] + envs.turb_dt[j] * np.arange(rows) - t0
        rho = _rho(lag, gusts.tau[j])
        table += (rho[:, :1] * (dh @ e_u)) * e_u + (rho[:, 1:] * (dh @ e_v)) * e_v
        air[j, [0, 2]] = steady[j, [0, 2]] + h
        air[j, 1] += g0[1]
    return air
