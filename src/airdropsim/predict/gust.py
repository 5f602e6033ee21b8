"""Each sample's gust conditioned on the history: the gust of the last seconds persists.

At the heights of a descent the Dryden gusts are correlated over ``tau = L / V``, the
scale length over the parachute's speed through the air mass: tens of seconds
(``models.air.turbulence_settings``), far longer than the few seconds to the release.
Under a settled canopy the window mean ``m`` of the horizontal ground velocity
(``telemetry.wind_estimate``) measures the air's horizontal velocity over the last
window: the steady wind plus the gust of now.  Right after the opening only some axes
are settled (the carrier's speed still decays along the track while the cross-track
velocity has followed the air); ``H`` holds the rows of the settled axes.  Sample ``k``
measures its gust of now as ``y_k = H (m - w_k) + eps_k``, ``w_k`` its steady wind (after
the ensemble update, ``predict/start.py``) and ``eps_k ~ N(0, R)`` the perturbed
observation's error.  ``R = H (C + v I) H^T``: the wind estimate's covariance ``C`` plus
the variance ``v`` of the gust of now about its window mean, for a first-order process
``sigma_u^2 [1 - 2 (1 - e^-a) / a + 2 (a - 1 + e^-a) / a^2]``, ``a = W / tau_u`` (``W``
the wind window, an upper bound of the window used).  Each sample's own turbulence table
``g_k`` (its own Dryden draw, ground axes) becomes

    g'_k(t) = g_k(t) + S(t - t0) H^T (H S(0) H^T + R)^-1 (y_k - H g_k(t0))

with ``S(s)`` the gust's horizontal covariance at lag ``s``: ``sigma_u^2 rho_u(s)`` along
the mean wind and ``sigma_v^2 rho_v(s)`` across it, the Dryden autocorrelations
``rho_u(s) = exp(-|s| / tau_u)`` and ``rho_v(s) = (1 - |s| / (2 tau_v)) exp(-|s| / tau_v)``
(MIL-F-8785C).  For a stationary Gaussian process this is an exact draw of the process
given the noisy measurement (a constrained realisation, Hoffman & Ribak 1991); with an
exact measurement of both axes it passes through ``m - w_k`` at ``t0``.  The vertical
gust keeps the sample's own draw: the descent rate that would measure it depends as
much on the unknown drag area and mass.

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

__all__ = [
    "AirCorrection",
    "GustModel",
    "condition_gusts",
    "gust_model",
    "gust_time_constants",
    "gust_u_heading",
    "window_variance",
]


@dataclass(frozen=True)
class GustModel:
    """The Dryden time constants ``tau`` (n, 2: u, v), s, and intensities ``sigma``
    (n, 2: u, v), m/s, of ``n`` samples' turbulence."""

    tau: np.ndarray
    sigma: np.ndarray

    def take(self, index) -> GustModel:
        return GustModel(self.tau[index], self.sigma[index])


def gust_u_heading(envs: EnvironmentBatch) -> np.ndarray:
    """Direction (n,) of each sample's ``u`` gust axis, rad from ground ``x`` towards
    ``z``: where its steady wind blows to (its from-heading + 180 deg), ``x`` without one."""
    return np.where(
        envs.wind[:, W_SPEED] > 0, np.radians(envs.wind[:, W_FROM_HEADING] + 180.0), 0.0
    )


def _dryden_constants(scenarios) -> np.ndarray | None:
    """Per scenario ``(tau_u, tau_v, tau_w, sigma_u, sigma_v)``: the Dryden time constants
    ``L / V`` (s, each sample's own descent speed ``V``) and the horizontal intensities
    (m/s) of its turbulence; None when one has none."""
    rows = []
    for s in scenarios:
        d = turbulence_settings(s)
        if "sigma_u" not in d:
            return None
        v = float(d["airspeed"])
        taus = [float(d[k]) / v for k in ("length_u", "length_v", "length_w")]
        rows.append([*taus, float(d["sigma_u"]), float(d["sigma_v"])])
    return np.array(rows, dtype=float)


def gust_model(scenarios) -> GustModel | None:
    """The gust model of the samples' scenarios; None when they have no turbulence."""
    a = _dryden_constants(scenarios)
    if a is None:
        return None
    return GustModel(np.ascontiguousarray(a[:, :2]), np.ascontiguousarray(a[:, 3:]))


def window_variance(sigma: np.ndarray, tau: np.ndarray, window: float) -> np.ndarray:
    """Variance of a first-order gust now about its mean over the last ``window`` s,
    m^2/s^2 (module docstring)."""
    a = window / np.asarray(tau, dtype=float)
    v = 1.0 - 2.0 * (-np.expm1(-a)) / a + 2.0 * (a + np.expm1(-a)) / a**2
    return np.asarray(sigma, dtype=float) ** 2 * np.clip(v, 0.0, None)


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
    axes: np.ndarray,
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
    axes : ndarray (2,) of bool
        The settled axes (x, z): the measurement's rows ``H``.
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
    h = np.eye(2)[np.asarray(axes, dtype=bool)]
    k = h.shape[0]
    extra = window_variance(gusts.sigma[:, 0], gusts.tau[:, 0], window)
    for j in range(n):
        if envs.wind[j, W_TURB_ON] == 0.0:
            continue
        rows = int(envs.turb_rows[j])
        table = envs.turbulence[j, :rows]
        g0 = np.asarray(table_value(t0, envs.turb_t0[j], envs.turb_dt[j], table))[[0, 2]]
        toward = gust_u_heading(envs)[j]
        e = np.array([[np.cos(toward), np.sin(toward)], [-np.sin(toward), np.cos(toward)]])
        var = gusts.sigma[j] ** 2  # (u, v)
        s0 = e.T @ np.diag(var) @ e  # the gust's covariance in (x, z)
        r = h @ (np.asarray(cov, dtype=float) + extra[j] * np.eye(2)) @ h.T
        c = h @ s0 @ h.T + r + 1e-12 * np.eye(k)
        y = h @ (measured - steady[j, [0, 2]]) + np.linalg.cholesky(r + 1e-12 * np.eye(k)) @ (
            normals[j, :k]
        )  # fmt: skip
        gain = np.linalg.solve(c, y - h @ g0)  # (H S0 H^T + R)^-1 (y + eps - H g0)
        lag = envs.turb_t0[j] + envs.turb_dt[j] * np.arange(rows) - t0
        rho = _rho(lag, gusts.tau[j])  # (rows, 2)
        # Sigma(s) H^T gain, Sigma(s) = E^T diag(var rho(s)) E, per row: (rows, 2) in (x, z)
        coef = (e @ (h.T @ gain)) * var  # (2,): u, v weights
        dxz = (rho * coef) @ e
        table[:, 0] += dxz[:, 0]
        table[:, 2] += dxz[:, 1]
        g_now = g0 + (coef @ e)  # rho(0) = 1
        air[j, [0, 2]] = steady[j, [0, 2]] + g_now
        air[j, 1] += np.asarray(table_value(t0, envs.turb_t0[j], envs.turb_dt[j], table))[1]
    return air


def gust_time_constants(scenarios) -> np.ndarray | None:
    """The Dryden time constants ``(tau_u, tau_v, tau_w) = L / V`` (n, 3) of the
    scenarios' turbulence, s (each sample's own descent speed ``V``); None when they
    have none."""
    a = _dryden_constants(scenarios)
    return None if a is None else np.ascontiguousarray(a[:, :3])


class AirCorrection:
    """Corrections of ``n`` samples' air, each a gust of the sample's own process.

    A correction ``delta`` (ground axes, m/s) of the air at ``t_a`` is, for a stationary
    Gaussian gust given its value there, the sample's own draw plus
    ``Sigma(s) Sigma(0)^-1 delta`` at the lag ``s`` (Hoffman & Ribak 1991, an exact
    measurement): per gust axis ``rho(s) delta``, ``u`` along the sample's steady wind
    (ground ``x`` without one) with ``exp(-s / tau_u)``, the lateral ``v`` and the
    vertical ``w`` with ``(1 - s / (2 tau)) exp(-s / tau)`` (MIL-F-8785C).  Corrections add
    up; for lags ``s >= 0`` after the last one their sum is kept in two accumulators per
    axis, ``A = sum delta_a e^(-(t - t_a)/tau)`` and ``B = sum delta_a (t - t_a)
    e^(-(t - t_a)/tau)``, so that adding one costs nothing and writing the air of a time
    window (:meth:`write`) costs only its table rows.  Without turbulence (``tau`` None)
    a correction is constant in time (a steady-wind error).

    Parameters
    ----------
    envs : EnvironmentBatch
        The samples' air: their own tables are kept as the base; their steady winds set
        the ``u`` axes.
    tau : ndarray (n, 3) or None
        Each sample's Dryden time constants ``(tau_u, tau_v, tau_w)``, s
        (:func:`gust_time_constants`).
    """

    def __init__(self, envs: EnvironmentBatch, tau: np.ndarray | None) -> None:
        n = envs.wind.shape[0]
        self.base = envs.turbulence.copy()
        self.tau = np.full((n, 3), np.inf) if tau is None else np.asarray(tau, dtype=float)
        toward = gust_u_heading(envs)
        self.cos, self.sin = np.cos(toward), np.sin(toward)
        self.t = 0.0
        self.a = np.zeros((n, 3))  # u, v, w
        self.b = np.zeros((n, 3))

    def add(self, t: float, delta: np.ndarray) -> None:
        """Add the corrections ``delta`` (n, 3: ground axes) of the air at ``t`` (s, not
        before the last correction)."""
        self._decay(t)
        d = np.asarray(delta, dtype=float)
        self.a[:, 0] += self.cos * d[:, 0] + self.sin * d[:, 2]
        self.a[:, 1] += -self.sin * d[:, 0] + self.cos * d[:, 2]
        self.a[:, 2] += d[:, 1]

    def forget(self, index: np.ndarray) -> None:
        """Drop the corrections of samples ``index``: their air is their own again."""
        self.a[index] = 0.0
        self.b[index] = 0.0

    def _decay(self, t: float) -> None:
        lag = t - self.t
        if lag <= 0.0:
            return
        f = np.exp(-lag / self.tau)
        self.b = (self.b + lag * self.a) * f
        self.a = self.a * f
        self.t = t

    def write(self, envs: EnvironmentBatch, index: np.ndarray, t_from: float, t_to: float) -> None:
        """Write the corrected air of samples ``index`` over ``[t_from, t_to]`` (s, from
        the last correction on) into the tables of ``envs`` (their rows, in order), with
        the spline's neighbour rows around it."""
        envs.wind[:, W_TURB_ON] = 1.0
        for i, j in enumerate(np.asarray(index)):
            rows = int(envs.turb_rows[i])
            dt = float(envs.turb_dt[i]) if rows > 1 else 1.0
            k0 = max(int(np.floor((t_from - envs.turb_t0[i]) / dt)) - 2, 0)
            k1 = (
                min(int(np.ceil((t_to - envs.turb_t0[i]) / dt)) + 3, rows)
                if np.isfinite(t_to)
                else rows
            )
            k0 = min(k0, k1 - 1)
            # the rows before the last correction are the spline's neighbours only: they
            # hold its value there
            lag = np.maximum(envs.turb_t0[i] + dt * np.arange(k0, k1) - self.t, 0.0)
            tau = self.tau[j]
            e = np.exp(-lag[:, None] / tau[None, :])
            a, b = self.a[j], self.b[j]
            # per gust axis: u the first-order form, v and w the second-order one
            g = e * a[None, :]
            g[:, 1:] -= (
                e[:, 1:] * (b[None, 1:] + lag[:, None] * a[None, 1:]) / (2.0 * tau[None, 1:])
            )
            c, s = self.cos[j], self.sin[j]
            table = envs.turbulence[i, k0:k1]
            table[:] = self.base[j, k0:k1]
            table[:, 0] += c * g[:, 0] - s * g[:, 1]
            table[:, 2] += s * g[:, 0] + c * g[:, 1]
            table[:, 1] += g[:, 2]
