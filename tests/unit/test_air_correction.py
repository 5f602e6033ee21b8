"""The ensemble filter's air corrections (``predict/gust.py``, ``AirCorrection``).

A correction of the air at ``t_a`` is the Dryden process's constrained realisation with an
exact measurement: per gust axis ``rho(s) delta`` at lag ``s``, ``u`` along the sample's
steady wind with the first-order autocorrelation, ``v`` and ``w`` with the second-order
one (MIL-F-8785C).  The accumulators must give the direct sum of the corrections'
kernels; a wrong recurrence, axis or rotation shows as an O(0.1-1) m/s difference,
against the 1e-12 m/s asserted (the closed forms in double precision).
"""

from __future__ import annotations

import numpy as np

from airdropsim.physics.environment import EnvironmentBatch
from airdropsim.physics.wind import N_WIND_PARAMS, W_FROM_HEADING, W_SPEED, W_TURB_ON
from airdropsim.predict.gust import AirCorrection

TAU = np.array([30.0, 20.0, 12.0])  # s: u, v, w


def _envs(n: int, rows: int, dt: float, speed: float, heading: float) -> EnvironmentBatch:
    rng = np.random.default_rng(5)
    wind = np.zeros((n, N_WIND_PARAMS))
    wind[:, W_SPEED] = speed
    wind[:, W_FROM_HEADING] = heading
    wind[:, W_TURB_ON] = 1.0 if rows > 1 else 0.0
    return EnvironmentBatch(
        wind, np.zeros(n), np.zeros(n), np.zeros(n), np.full(n, dt),
        rng.normal(size=(n, rows, 3)), np.full(n, rows, dtype=np.int64),
        np.zeros((n, 1, 5)), np.zeros(n),
    )  # fmt: skip


def _kernel(lag: np.ndarray) -> np.ndarray:
    """(k, 3) Dryden autocorrelations u, v, w at lags >= 0."""
    x = lag[:, None] / TAU[None, :]
    out = np.exp(-x)
    out[:, 1:] *= 1.0 - 0.5 * x[:, 1:]
    return out


def test_two_corrections_are_the_sum_of_their_gust_kernels_along_the_wind_axes():
    heading = 60.0  # the wind comes from 60 deg: u points to 240 deg
    envs = _envs(2, 400, 0.1, 3.0, heading)
    base = envs.turbulence.copy()
    corr = AirCorrection(envs, np.tile(TAU, (envs.wind.shape[0], 1)))
    d1 = np.array([[1.0, -0.5, 2.0], [0.3, 0.2, -0.1]])
    d2 = np.array([[-0.4, 0.7, 0.1], [1.5, 0.0, 0.0]])
    corr.add(2.0, d1)
    corr.add(3.5, d2)
    corr.write(envs, np.arange(2), 3.5, np.inf)
    toward = np.radians(heading + 180.0)
    c, s = np.cos(toward), np.sin(toward)
    t = 0.1 * np.arange(400)
    for j in range(2):
        expect = np.zeros((400, 3))
        for ta, d in ((2.0, d1[j]), (3.5, d2[j])):
            uvw = np.array([c * d[0] + s * d[2], -s * d[0] + c * d[2], d[1]])
            g = _kernel(np.abs(t - ta)) * uvw  # (k, 3) in u, v, w
            expect += np.column_stack(
                [c * g[:, 0] - s * g[:, 1], g[:, 2], s * g[:, 0] + c * g[:, 1]]
            )
        later = t >= 3.5 - 1e-9
        got = envs.turbulence[j, later] - base[j, later]
        np.testing.assert_allclose(got, expect[later], atol=1e-12, rtol=0)
        # the correction at the last time is the sum of both, decayed by the first's lag
        k = int(round(3.5 / 0.1))
        assert abs(got[0, 1] - (d2[j, 1] + d1[j, 1] * _kernel(np.array([1.5]))[0, 2])) < 1e-12
        assert np.array_equal(envs.turbulence[j, : k - 2], base[j, : k - 2])  # past untouched


def test_a_window_writes_only_its_rows_and_their_spline_neighbours():
    envs = _envs(1, 200, 0.1, 0.0, 0.0)
    base = envs.turbulence.copy()
    corr = AirCorrection(envs, np.tile(TAU, (envs.wind.shape[0], 1)))
    corr.add(5.0, np.array([[1.0, 1.0, 1.0]]))
    corr.write(envs, np.array([0]), 5.0, 5.1)
    changed = np.flatnonzero(np.any(envs.turbulence[0] != base[0], axis=1))
    assert changed.min() >= 48 and changed.max() <= 54  # rows 50-51 and neighbours


def test_without_turbulence_a_correction_is_a_constant_wind_switched_on():
    envs = _envs(1, 1, 0.0, 2.0, 0.0)
    envs.turbulence[:] = 0.0
    corr = AirCorrection(envs, None)
    corr.add(1.0, np.array([[0.5, -0.2, 1.0]]))
    corr.add(40.0, np.array([[0.5, 0.0, 0.0]]))
    corr.write(envs, np.array([0]), 40.0, np.inf)
    assert envs.wind[0, W_TURB_ON] == 1.0
    np.testing.assert_allclose(envs.turbulence[0, 0], [1.0, -0.2, 1.0], atol=1e-15)
