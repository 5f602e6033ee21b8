"""The hand-offs' small rotation helpers against the library routines they replace.

``models.linalg.cross3`` and ``models.uav_state.dcm_to_quat`` stand in for
``np.cross`` and scipy's ``Rotation.from_matrix`` on the per-sample path (for speed):
they must give the same numbers to the bit, or the golden outputs would move.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from airdropsim.models.linalg import cross3
from airdropsim.models.uav_state import dcm_to_quat
from airdropsim.physics.rotation import quat_to_dcm


def _scipy_quat(c):
    x, y, z, w = Rotation.from_matrix(c).as_quat()
    q = np.array([w, x, y, z])
    return q if q[0] >= 0 else -q


def test_cross3_is_numpys_cross_to_the_bit():
    rng = np.random.default_rng(3)
    a = rng.normal(size=(5000, 3)) * 10.0 ** rng.integers(-6, 6, size=(5000, 1))
    b = rng.normal(size=(5000, 3))
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(cross3(x, y), np.cross(x, y))
    assert np.array_equal(cross3([1, 0, 0], (0.0, 1.0, 0.0)), [0.0, 0.0, 1.0])


def test_dcm_to_quat_is_scipys_to_the_bit_on_random_rotations():
    """20,000 random rotations, a third of them composed with a 1e-9 rad turn (as the
    products of the hand-offs' DCMs are): every quaternion equal to scipy's."""
    rng = np.random.default_rng(11)
    mats = Rotation.random(20_000, random_state=5).as_matrix()
    for i, c in enumerate(mats):
        if i % 3 == 0:
            c = c @ Rotation.from_rotvec(1e-9 * rng.normal(size=3)).as_matrix()
        assert np.array_equal(dcm_to_quat(c), _scipy_quat(c))


@pytest.mark.parametrize(
    "diag", [(1.0, 1.0, 1.0), (1.0, -1.0, -1.0), (-1.0, 1.0, -1.0), (-1.0, -1.0, 1.0)]
)
def test_dcm_to_quat_on_each_branch(diag):
    """The identity (the trace branch) and the half turns about x, y, z (each diagonal
    branch): scipy's quaternion, of unit norm, with a non-negative scalar part, and it
    gives the matrix back."""
    c = np.diag(diag)
    q = dcm_to_quat(c)
    assert np.array_equal(q, _scipy_quat(c))
    assert q[0] >= 0 and np.linalg.norm(q) == pytest.approx(1.0, abs=1e-15)
    back = np.empty((3, 3))
    quat_to_dcm(q, back)
    np.testing.assert_allclose(back, c, atol=1e-15)


@pytest.mark.parametrize(
    "off",
    [
        np.diag([1.0 + 1e-4] * 3),  # the Gram diagonal 2e-4 off: beyond scipy's 1e-5
        np.eye(3) + 1e-10 * np.array([[0, 1, 0], [0, 0, 0], [0, 0, 0]]),  # a shear
    ],
    ids=["scaled", "sheared"],
)
def test_a_matrix_off_orthogonal_goes_to_scipys_orthogonalisation(off, monkeypatch):
    """A DCM that scipy would orthogonalise first (its Gram matrix off the identity
    beyond ``np.isclose(..., atol=1e-12)``) is handed to scipy: the result is scipy's,
    a unit quaternion, and the fallback did run."""
    import airdropsim.models.uav_state as us

    calls = []
    real = us._dcm_to_quat_scipy
    monkeypatch.setattr(us, "_dcm_to_quat_scipy", lambda c: calls.append(1) or real(c))
    c = Rotation.from_rotvec([0.3, -0.2, 1.1]).as_matrix() @ off
    q = us.dcm_to_quat(c)
    assert calls == [1]
    assert np.array_equal(q, _scipy_quat(c))
    assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-15)


def test_a_reflection_is_refused_as_scipy_refuses_it():
    """A matrix with a negative determinant is no rotation: scipy's ValueError."""
    with pytest.raises(ValueError, match="determinant"):
        dcm_to_quat(np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(ValueError, match="determinant"):
        dcm_to_quat(-Rotation.from_rotvec([0.3, -0.2, 1.1]).as_matrix())
