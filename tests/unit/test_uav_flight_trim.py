"""Trimmed level flight, static stability and the linear modes of the deployed UAV."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from airdropsim.models import flight as F
from airdropsim.models import flight_params as FP
from airdropsim.models import flight_trim as FT
from airdropsim.models.work import new_work
from airdropsim.physics import control as C
from airdropsim.physics.atmosphere import isa_density
from airdropsim.physics.environment import calm_environment
from airdropsim.scenario.schema import Scenario

SPEED = 22.0
HEIGHT = 400.0

#: Calm standard air, and vacuum (the right-hand sides' environment).
AIR = calm_environment()
VACUUM = calm_environment(vacuum=True)


@pytest.fixture(scope="module")
def trim() -> FT.TrimResult:
    p = FP.pack_flight_params(Scenario(), trim=False)
    return FT.trim_level_flight(p, SPEED, HEIGHT)


def _fly(p, y0, duration, t0=0.0, rtol=1e-9, atol=1e-9):

    def fun(t, y):
        d = np.empty_like(y)
        F.rhs(t, y, p, AIR, d, new_work())
        return d

    return solve_ivp(fun, (t0, t0 + duration), y0, rtol=rtol, atol=atol, max_step=0.05)


def test_trim_converges_with_balanced_forces_and_moments(trim):
    """Residual accelerations < 1e-8 m/s^2 (rad/s^2); a plausible trim point."""
    assert trim.converged
    d = np.empty(F.FLIGHT_STATE_SIZE)
    F.rhs(0.0, trim.state, trim.params, AIR, d, new_work())
    assert np.max(np.abs(d[F.F_V : F.F_W + 3])) < 1e-8
    assert np.max(np.abs(d[F.F_DL : F.F_N + 1])) < 1e-9  # controls at rest
    np.testing.assert_allclose(d[F.F_R : F.F_R + 3], [SPEED, 0.0, 0.0], atol=1e-9)
    assert 2.0 < math.degrees(trim.alpha) < 6.0
    assert -5.0 < math.degrees(trim.delta_e) < 0.0
    assert 0.5 < trim.throttle < 1.0
    assert abs(math.degrees(trim.beta)) < 0.5 and abs(math.degrees(trim.roll)) < 1.0
    # lift = weight, thrust = drag (1 %)
    assert trim.thrust == pytest.approx(6.4, rel=0.05)


def test_open_loop_trim_holds_level_flight(trim):
    """10 s with fixed controls: height within 1 cm, airspeed within 1 mm/s."""
    sol = _fly(trim.params, trim.state, 10.0)
    assert sol.success
    y = sol.y.T
    assert np.max(np.abs(y[:, F.F_R + 1] - HEIGHT)) < 0.01
    speed = np.linalg.norm(y[:, F.F_V : F.F_V + 3], axis=1)
    assert np.max(np.abs(speed - SPEED)) < 1e-3


def test_closed_loop_holds_level_flight_from_trim(trim):
    """The pull-up law in level flight: 10 s, height within 0.5 m, |gamma| < 0.2 deg."""
    p = FP.pack_flight_params(Scenario())
    p[F.FP_T_RELEASE] = -100.0  # long after release: law engaged, motor running
    sol = _fly(p, trim.state, 10.0, rtol=1e-8, atol=1e-8)
    y = sol.y.T
    assert np.max(np.abs(y[:, F.F_R + 1] - HEIGHT)) < 0.5
    diag = F.diagnostics(sol.t, y, p)
    assert np.max(np.abs(np.degrees(diag["gamma"]))) < 0.2
    assert abs(diag["airspeed"][-1] - SPEED) < 0.3


def test_static_stability_about_trim(trim):
    """dC_m/dalpha < 0 at trim and +-3 deg around it (full model, thrust included)."""
    p = trim.params
    aero = p[F.FP_AERO : F.FP_AERO + 29]
    d = np.empty(F.FLIGHT_STATE_SIZE)
    izz = p[F.FP_I_DEPLOYED + 2]
    rho = isa_density(HEIGHT)
    qsc = 0.5 * rho * SPEED**2 * aero[0] * aero[2]

    def cm(alpha):
        y = trim.state.copy()
        y[F.F_V : F.F_V + 3] = SPEED * np.array([math.cos(alpha), -math.sin(alpha), 0.0])
        F.rhs(0.0, y, p, AIR, d, new_work())
        return d[F.F_W + 2] * izz / qsc

    for a0 in (trim.alpha - 0.05, trim.alpha, trim.alpha + 0.05):
        slope = (cm(a0 + 1e-4) - cm(a0 - 1e-4)) / 2e-4
        assert slope < -0.5
        assert slope == pytest.approx(-1.105, rel=0.05)


def test_short_period_and_phugoid_are_stable_and_plausible(trim):
    """Numeric linearisation: both modes stable; frequencies in textbook ranges."""
    modes = FT.linear_modes(trim)
    assert np.all(modes["eig_longitudinal"].real < 0)
    sp, ph = modes["short_period"], modes["phugoid"]
    # short period of a small UAV: 1-2 Hz class, well damped
    assert 3.0 < sp["omega_n"] < 15.0
    assert 0.3 < sp["zeta"] < 1.0
    # phugoid: Lanchester's sqrt(2) g / V within 30 %, lightly damped
    assert ph["omega_n"] == pytest.approx(math.sqrt(2) * 9.80665 / SPEED, rel=0.3)
    assert 0.0 < ph["zeta"] < 0.4
    # lateral: roll subsidence and Dutch roll stable (the spiral may diverge slowly)
    lat = modes["eig_lateral"]
    assert np.min(lat.real) < -10.0  # roll subsidence
    dutch = [e for e in lat if e.imag > 0]
    assert len(dutch) == 1 and dutch[0].real < 0
    assert np.max(lat.real) < 0.2  # spiral: time to double > 3.5 s


def test_linear_model_predicts_the_nonlinear_phugoid(trim):
    """A 0.3 m/s speed disturbance: the linear u(t) follows the nonlinear one within 5 %
    of the disturbance over 10 s, and the phugoid period within 3 % (first two periods,
    before the slowly divergent spiral couples in through the propeller-torque trim)."""
    from scipy.linalg import expm

    modes = FT.linear_modes(trim)
    ph = modes["phugoid"]
    period = 2 * math.pi / (ph["omega_n"] * math.sqrt(1 - ph["zeta"] ** 2))
    dv0 = 0.3
    y0 = trim.state.copy()
    y0[F.F_V : F.F_V + 3] *= (SPEED + dv0) / SPEED
    sol = _fly(trim.params, y0, 2.2 * period)
    t = sol.t
    dv = np.linalg.norm(sol.y[F.F_V : F.F_V + 3], axis=0) - SPEED
    x0 = dv0 * np.array([math.cos(trim.alpha), math.sin(trim.alpha), 0.0, 0.0])
    for tt in (1.0, 3.0, 5.0, 7.0, 10.0):
        u_lin = (expm(modes["A_longitudinal"] * tt) @ x0)[0]
        assert abs(u_lin - np.interp(tt, t, dv)) < 0.05 * dv0
    s = np.sign(dv)
    idx = np.nonzero((s[1:] != s[:-1]) & (t[1:] > 1.0))[0][:4]
    crossings = [t[i] - dv[i] * (t[i + 1] - t[i]) / (dv[i + 1] - dv[i]) for i in idx]
    assert len(crossings) == 4
    measured = 2 * np.mean(np.diff(crossings))
    assert measured == pytest.approx(period, rel=0.03)


def test_open_loop_mode_ignores_the_control_law(trim):
    """Mode switch: open loop holds the K_OL_* commands (the trim) exactly."""
    p = trim.params
    assert p[F.FP_CTRL + C.K_MODE] == C.MODE_OPEN_LOOP
    de = p[F.FP_CTRL + C.K_OL_DE]
    assert trim.state[F.F_DL] + trim.state[F.F_DR] == pytest.approx(2 * de, rel=1e-12)
