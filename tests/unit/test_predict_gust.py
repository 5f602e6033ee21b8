"""The gust conditioning of the predictor's samples (``predict/gust.py``).

Many independent Dryden tables of the reference scenario in moderate turbulence (drawn
with ``physics.dryden.dryden_series``, the generator of the samples' own tables) are
conditioned on one horizontal gust at ``t0``.  The conditioned tables must pass through
it at ``t0`` (through the compiled spline the integrator reads), and at other lags have
the conditional law of the Dryden process: mean ``rho(s) h`` and variance
``sigma^2 (1 - rho(s)^2)`` per turbulence axis.  The variance of the gust of now about
its window mean is checked against the same draws.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from airdropsim.models.air import environment, turbulence_settings
from airdropsim.physics.dryden import dryden_series, gust_uvw_to_ground
from airdropsim.physics.environment import stack_environments
from airdropsim.physics.turbulence_table import table_value
from airdropsim.physics.wind import W_FROM_HEADING
from airdropsim.predict.gust import _rho, condition_gusts, gust_model, window_variance
from airdropsim.predict.start import steady_wind
from airdropsim.scenario.load import reference_scenario

N = 3000  # tables: a mean's standard error is sigma sqrt(1 - rho^2) / 55
T0 = 20.0
H = np.array([1.5, -2.0])  # the gust of now (x, z), m/s
DRYDEN = ("sigma_u", "sigma_v", "sigma_w", "length_u", "length_v", "length_w")


@pytest.fixture(scope="module")
def air():
    s = reference_scenario(["wind.turbulence=moderate", "wind.speed=4"])
    env = environment(s, 40.0)
    d = turbulence_settings(s)
    params = tuple(float(d[k]) for k in DRYDEN)
    rng = np.random.default_rng(11)
    toward = float(env.wind[W_FROM_HEADING]) + 180.0
    tables = np.stack([
        gust_uvw_to_ground(dryden_series(rng, 41.0, env.turb_dt, float(d["airspeed"]), params)[1],
                           toward)
        for _ in range(N)
    ])  # fmt: skip
    envs = stack_environments([env]).take(np.zeros(N, dtype=int))
    envs = envs._replace(turbulence=tables, turb_rows=np.full(N, tables.shape[1]))
    gusts = gust_model([s] * N)
    steady = steady_wind(np.full(N, s.wind.speed), np.full(N, s.wind.from_heading))
    return envs, gusts, steady, math.radians(toward), d


def conditioned(air, normals, t0=T0, axes=(True, True)):
    # an exact measurement: no covariance, a window of 1 ms (no gust change within it)
    envs, gusts, steady, _, _ = air
    envs = envs.take(np.arange(N))  # a copy (a slice would be a view)
    out = condition_gusts(envs, gusts, t0, steady[0, [0, 2]] + H, np.zeros((2, 2)),
                          np.array(axes), 1e-3, steady, normals)  # fmt: skip
    return envs, out


def test_conditioned_tables_pass_through_the_measured_gust_now(air):
    for t in (T0, T0 + 0.03):  # on a knot and between knots
        envs, out = conditioned(air, np.zeros((N, 2)), t)
        for j in range(0, N, 500):
            g = table_value(t, envs.turb_t0[j], envs.turb_dt[j], envs.turbulence[j])
            # the 1 ms window leaves a variance ratio ~2e-5: ~1e-4 m/s on a knot; between
            # knots the spline of rho's cusp loses ~dt / tau = 0.2 %: 0.01 m/s
            np.testing.assert_allclose([g[0], g[2]], H, atol=1e-3 if t == T0 else 0.01)
        np.testing.assert_allclose(out[:, [0, 2]], air[2][:, [0, 2]] + H, atol=0.01)


def test_one_settled_axis_conditions_the_other_through_their_covariance(air):
    envs, _ = conditioned(air, np.zeros((N, 2)), axes=(False, True))  # z only
    _, gusts, _, toward, d = air
    k = int(round(T0 / envs.turb_dt[0]))
    g = envs.turbulence[:, k]
    e = np.array([[math.cos(toward), math.sin(toward)], [-math.sin(toward), math.cos(toward)]])
    s0 = e.T @ np.diag([d["sigma_u"] ** 2, d["sigma_v"] ** 2]) @ e  # (x, z)
    np.testing.assert_allclose(g[:, 2], H[1], atol=1e-3)  # as above
    want = s0[0, 1] / s0[1, 1] * H[1]  # E[g_x | g_z]
    sd = math.sqrt(s0[0, 0] - s0[0, 1] ** 2 / s0[1, 1])
    assert np.mean(g[:, 0]) == pytest.approx(want, abs=4 * sd / math.sqrt(N))
    assert np.std(g[:, 0]) == pytest.approx(sd, rel=0.1)


@pytest.mark.parametrize("lag", [-3.0, 2.0, 8.0])
def test_conditioned_gust_has_the_dryden_conditional_law_at_other_lags(air, lag):
    envs, _ = conditioned(air, np.zeros((N, 2)))
    _, gusts, _, toward, d = air
    k = int(round((T0 + lag) / envs.turb_dt[0]))
    g = envs.turbulence[:, k]
    e_u = np.array([math.cos(toward), 0.0, math.sin(toward)])
    e_v = np.array([-math.sin(toward), 0.0, math.cos(toward)])
    h3 = np.array([H[0], 0.0, H[1]])
    rho = _rho(np.array([lag]), gusts.tau[0])[0]
    for axis, r, sigma in ((e_u, rho[0], d["sigma_u"]), (e_v, rho[1], d["sigma_v"])):
        x = g @ axis
        sd = sigma * math.sqrt(1.0 - r * r)
        # 4 standard errors of a mean of N; 10 % on the standard deviation (4 SE: 5 %)
        assert np.mean(x) == pytest.approx(r * (h3 @ axis), abs=4 * sd / math.sqrt(N))
        assert np.std(x) == pytest.approx(sd, rel=0.1)


def test_window_variance_is_that_of_the_gust_now_about_its_window_mean(air):
    envs, gusts, _, toward, d = air
    e_u = np.array([math.cos(toward), 0.0, math.sin(toward)])
    rows = int(round(5.0 / envs.turb_dt[0]))
    k = int(round(T0 / envs.turb_dt[0]))
    u = envs.turbulence[:, k - rows : k + 1] @ e_u  # the window's samples, own draws
    dev = u[:, -1] - u.mean(axis=1)  # a sampled mean: the trapezoid error is O(dt / W)
    want = window_variance(np.array([d["sigma_u"]]), gusts.tau[:1, 0], 5.0)[0]
    # the variance of N draws has a 2.6 % standard error; 4 of it plus the sampling: 15 %
    assert np.var(dev) == pytest.approx(want, rel=0.15)
