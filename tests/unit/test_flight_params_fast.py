"""The compiled pieces of ``pack_flight_params``: lift-maximum scan and trim residual."""

from __future__ import annotations

import numpy as np
import pytest

from airdropsim.models import flight as F
from airdropsim.models import flight_params as FP
from airdropsim.models import flight_trim as FT
from airdropsim.models.work import new_work
from airdropsim.physics import uav_flight as A
from airdropsim.physics.environment import calm_environment
from airdropsim.physics.rotation import quat_from_pitch_yaw_roll
from airdropsim.scenario.schema import Scenario

#: Calm standard air, and vacuum (the right-hand sides' environment).
AIR = calm_environment()
VACUUM = calm_environment(vacuum=True)


@pytest.fixture(scope="module")
def params() -> np.ndarray:
    return FP.pack_flight_params(Scenario(), trim=False)


def _aero_variants(aero: np.ndarray) -> list[np.ndarray]:
    """The default coefficients and a few with another stall angle and sharpness."""
    out = [aero.copy()]
    for alpha0, sharp in ((0.15, 30.0), (0.35, 10.0), (0.6, 50.0), (0.9, 5.0)):
        a = aero.copy()
        a[A.A_ALPHA0] = alpha0
        a[A.A_STALL_M] = sharp
        out.append(a)
    return out


def test_cl_max_scan_matches_a_python_scan_on_the_same_grid(params):
    """Same grid, same first maximum (equal index, equal values) as a brute-force scan."""
    aero = params[F.FP_AERO : F.FP_AERO + A.N_AERO]
    for a in _aero_variants(aero):
        grid = np.linspace(0.0, min(2.0 * a[A.A_ALPHA0] + 0.2, 1.2), A.CL_MAX_GRID)
        cl = np.array([A.lift_drag_static(x, a)[0] for x in grid])
        i_ref = int(np.argmax(cl))
        i, alpha, cl_max = A._cl_max_scan(a, A.CL_MAX_GRID)
        assert i == i_ref
        assert alpha == grid[i_ref] and cl_max == cl[i_ref]
        assert A.alpha_at_cl_max(a) == (float(grid[i_ref]), float(cl[i_ref]))
        assert A.alpha_at_cl_max(a) == (float(grid[i_ref]), float(cl[i_ref]))  # remembered


def test_compiled_attitude_quaternion_equals_the_python_chart():
    rng = np.random.default_rng(7)
    out = np.empty(4)
    for pitch, yaw, roll in rng.uniform(-3.0, 3.0, (50, 3)):
        FT._quat_pitch_yaw_roll(pitch, yaw, roll, out)
        np.testing.assert_allclose(out, quat_from_pitch_yaw_roll(pitch, yaw, roll), atol=1e-15)


def test_trim_residual_vanishes_at_the_trim(params):
    speed, height = 22.0, 400.0
    tr = FT.trim_level_flight(params, speed, height)
    assert tr.converged and tr.residual < 1e-8
    out = np.empty(6)
    x = np.array([tr.pitch, tr.yaw, tr.roll, tr.delta_e, tr.delta_a, tr.throttle])
    FT._trim_residual(x, params, speed, height, AIR, out)
    assert np.max(np.abs(out)) < 1e-8
    # the compiled residual is the right-hand side of the returned state and parameters
    d = np.empty(F.FLIGHT_STATE_SIZE)
    F.rhs(0.0, tr.state, tr.params, AIR, d, new_work())
    np.testing.assert_array_equal(out, d[F.F_V : F.F_V + 6])
