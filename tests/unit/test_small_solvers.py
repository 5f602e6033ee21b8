"""The small compiled solvers off the right-hand sides: pivoted elimination and the trim.

``models.linalg.solve_pivoted_into`` against numpy's LAPACK solve, and the trim's
Newton iteration (``models.flight_trim._newton_trim``) against scipy's MINPACK ``hybr``
on the same compiled residual: two independent solvers of the same equations.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import root

from airdropsim.models import flight_trim as FT
from airdropsim.models.flight_params import pack_flight_params
from airdropsim.models.linalg import solve_pivoted_into
from airdropsim.physics.environment import calm_environment
from airdropsim.scenario.load import reference_scenario


def test_pivoted_elimination_solves_as_lapack_does():
    rng = np.random.default_rng(11)
    for n in (1, 2, 3, 6, 10):
        for _ in range(40):
            a = rng.normal(size=(n, n))
            b = rng.normal(size=n)
            x = np.empty(n)
            solve_pivoted_into(a.copy(), b.copy(), x)
            # backward stable: relative error within condition number x a few eps
            bound = 50 * np.finfo(float).eps * np.linalg.cond(a)
            ref = np.linalg.solve(a, b)
            assert np.max(np.abs(x - ref)) <= bound * max(1.0, np.max(np.abs(ref)))


def test_pivoting_takes_a_zero_leading_entry():
    a = np.array([[0.0, 2.0, 1.0], [1.0, 0.0, 0.0], [3.0, 1.0, 4.0]])
    b = np.array([1.0, 2.0, 3.0])
    x = np.empty(3)
    solve_pivoted_into(a.copy(), b.copy(), x)
    np.testing.assert_allclose(a @ x, b, rtol=0, atol=1e-14)


def test_a_singular_system_gives_nan():
    a = np.array([[1.0, 2.0], [2.0, 4.0]])
    x = np.empty(2)
    solve_pivoted_into(a.copy(), np.array([1.0, 1.0]), x)
    assert np.all(np.isnan(x))
    solve_pivoted_into(np.full((2, 2), np.nan), np.ones(2), x)
    assert np.all(np.isnan(x))


def _start(p, speed, height, env):
    """The trim's own start (the linear lift and pitching-moment estimate), written out."""
    aero = p[FT.FP_AERO : FT.FP_AERO + FT.A.N_AERO]
    rho = float(FT.air_density(env, height))
    cl = p[FT.FP_MASS] * p[FT.FP_GRAVITY] / (0.5 * rho * speed**2 * aero[FT.A.A_S])
    alpha0 = (cl - aero[FT.A.A_CL0]) / aero[FT.A.A_CLA]
    de0 = -(aero[FT.A.A_CM0] + aero[FT.A.A_CMA] * alpha0) / aero[FT.A.A_CMDE]
    return np.array([alpha0, 0.0, 0.0, de0, 0.0, 0.7])


@pytest.mark.parametrize(
    ("mass", "speed", "height"),
    [(5.85, 22.0, 400.0), (4.6, 18.0, 0.0), (7.5, 24.0, 1500.0), (6.2, 26.0, 800.0)],
)
def test_newton_trim_agrees_with_minpack_hybr(mass, speed, height):
    env = calm_environment()
    p = pack_flight_params(reference_scenario([f"uav.mass={mass}"]), trim=False)
    tr = FT.trim_level_flight(p, speed, height, env)
    assert tr.converged and tr.residual < 1e-10

    def residual(x):
        out = np.empty(6)
        FT._trim_residual(x, p, speed, height, env, out)
        return out

    x = np.array([tr.pitch, tr.yaw, tr.roll, tr.delta_e, tr.delta_a, tr.throttle])
    ref = root(residual, _start(p, speed, height, env), method="hybr", options={"xtol": 1e-13})
    assert ref.success
    # both solve the same equations to round-off: 1e-10 rad or throttle units (seen 1e-14)
    np.testing.assert_allclose(x, ref.x, rtol=0, atol=1e-10)


def test_a_trim_that_fails_near_the_stall_leaves_the_default_throttle():
    # 7.54 kg at 1.5 km and 15.5 m/s: Newton meets a singular Jacobian (the rotor stops
    # at a negative throttle) and MINPACK does not solve it either; the speed loop's
    # feed-forward must not take the failed iterate (it became 0, idle, before)
    from airdropsim.models import flight as F
    from airdropsim.physics import control as C

    s = reference_scenario(
        ["uav.mass=7.54", "deployment.altitude=1510", "flight.control.cruise_speed=15.5"]
    )
    p = pack_flight_params(s, trim=False)
    tr = FT.trim_level_flight(p, 15.5, 1510.0)
    assert not tr.converged and not tr.residual < FT.TRIM_RESIDUAL
    assert pack_flight_params(s)[F.FP_CTRL + C.K_THR_TRIM] == p[F.FP_CTRL + C.K_THR_TRIM]
    # next to it the trim is solved, needing more than full power: full throttle
    s16 = reference_scenario(
        ["uav.mass=7.54", "deployment.altitude=1510", "flight.control.cruise_speed=16"]
    )
    tr16 = FT.trim_level_flight(pack_flight_params(s16, trim=False), 16.0, 1510.0)
    assert tr16.residual < FT.TRIM_RESIDUAL and tr16.throttle > 1.0
    assert pack_flight_params(s16)[F.FP_CTRL + C.K_THR_TRIM] == 1.0
