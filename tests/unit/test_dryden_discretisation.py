"""The Dryden shaping filters' exact discretisation, against independent formulations.

``physics/dryden.py`` runs each gust component compiled: the Van Loan transition and
noise covariance of a step, the closed-form stationary covariance and the two roots.
These tests check each against a different way of computing it:

* the stationary covariance against scipy's Bartels-Stewart Lyapunov solver, to 1e-13
  relative (scipy's Schur solve of the defective companion matrix leaves off-diagonal
  round-off near 1e-16 of the diagonal's geometric mean; the diagonal agrees to a few
  ulp: 2e-15 relative at worst over 600 random filters);
* the stationary covariance carried over one exact step, ``Phi P Phi^T + Q_d = P``, to
  1e-12 relative: a wrong noise covariance or transition matrix breaks the identity;
* the output variance ``c P c^T`` against the specification's ``sigma**2``, to 1e-12;
* the step's noise covariance against the integral ``int expm(A s) B B^T expm(A^T s) ds``
  by adaptive quadrature (``scipy.integrate.quad_vec``, tolerance 1e-13);
* a whole series against a plain-numpy recursion of the same draws with scipy's
  ``expm``, to 1e-10 of sigma over 600 samples (the recursion is stable: |Phi| < 1).
"""

import math

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import quad_vec

from airdropsim.physics import dryden

#: (sigma m/s, scale length m, airspeed m/s): low and high altitude, slow and fast,
#: tau = L / V from 0.3 s to 230 s.
CASES = [
    (0.9, 30.0, 12.0),
    (2.1, 300.0, 11.0),
    (1.5, 533.0, 40.0),
    (3.0, 2300.0, 10.0),
    (0.5, 3.05, 10.0),
]
FILTERS = (dryden._filter_first_order, dryden._filter_second_order)
DT = 0.1


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("make", FILTERS, ids=("first_order", "second_order"))
def test_stationary_covariance_is_the_lyapunov_solution(make, case):
    a, b, c = make(*case)
    root = dryden._stationary_root(a, b)
    p = root @ root.T
    ref = scipy.linalg.solve_continuous_lyapunov(a, -(b @ b.T))
    scale = math.sqrt(ref[0, 0] * ref[-1, -1])
    np.testing.assert_allclose(p, ref, rtol=1e-13, atol=1e-13 * scale)
    assert float(c @ p @ c) == pytest.approx(case[0] ** 2, rel=1e-12)


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("make", FILTERS, ids=("first_order", "second_order"))
def test_one_exact_step_keeps_the_stationary_covariance(make, case):
    a, b, _ = make(*case)
    phi, q = dryden._discretize(a, b, DT)
    root = dryden._stationary_root(a, b)
    p = root @ root.T
    carried = phi @ p @ phi.T + q
    np.testing.assert_allclose(carried, p, rtol=1e-12, atol=1e-12 * np.max(np.abs(p)))
    np.testing.assert_allclose(phi, scipy.linalg.expm(a * DT), rtol=1e-13, atol=1e-15)


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("make", FILTERS, ids=("first_order", "second_order"))
def test_step_noise_covariance_is_the_van_loan_integral(make, case):
    a, b, _ = make(*case)
    _, q = dryden._discretize(a, b, DT)

    def integrand(s):
        e = scipy.linalg.expm(a * s)
        return e @ b @ b.T @ e.T

    ref, _ = quad_vec(integrand, 0.0, DT, epsabs=0.0, epsrel=1e-13)
    np.testing.assert_allclose(q, ref, rtol=1e-11, atol=1e-13 * np.max(np.abs(ref)))
    root = dryden._cholesky_small(q)
    assert np.all(np.diag(root) > 0.0)
    assert np.all(np.triu(root, 1) == 0.0)
    np.testing.assert_allclose(root @ root.T, q, rtol=1e-13, atol=1e-15 * np.max(np.abs(q)))


def test_series_is_the_recursion_of_its_draws():
    sigma_u, sigma_v, sigma_w, length_u, length_v, length_w = 1.7, 1.7, 1.1, 200.0, 200.0, 60.0
    airspeed, n = 12.0, 600
    _, gusts = dryden.dryden_series(
        np.random.default_rng(3),
        (n - 1) * DT,
        DT,
        airspeed,
        (sigma_u, sigma_v, sigma_w, length_u, length_v, length_w),
    )
    rng = np.random.default_rng(3)
    for j, (make, sigma, length) in enumerate(
        zip(
            FILTERS[:1] + FILTERS[1:] * 2,
            (sigma_u, sigma_v, sigma_w),
            (length_u, length_v, length_w),
            strict=True,
        )
    ):
        a, b, c = make(sigma, length, airspeed)
        m = a.shape[0]
        p = scipy.linalg.solve_continuous_lyapunov(a, -(b @ b.T))
        x = np.sqrt(np.diag(p)) * rng.standard_normal(m)
        noise = rng.standard_normal((n - 1, m))
        phi = scipy.linalg.expm(a * DT)
        q, _ = quad_vec(
            lambda s, a=a, b=b: scipy.linalg.expm(a * s) @ b @ b.T @ scipy.linalg.expm(a * s).T,
            0.0,
            DT,
            epsabs=0.0,
            epsrel=1e-13,
        )
        root = np.linalg.cholesky(0.5 * (q + q.T))
        out = [c @ x]
        for k in range(n - 1):
            x = phi @ x + root @ noise[k]
            out.append(c @ x)
        np.testing.assert_allclose(gusts[:, j], out, rtol=0, atol=1e-10 * sigma)


def test_cholesky_root_of_a_degenerate_covariance_is_clamped_not_nan():
    # no noise (sigma 0) gives a zero covariance; round-off can leave the second pivot
    # a hair below zero: both give a finite root with a zero there
    np.testing.assert_array_equal(dryden._cholesky_small(np.zeros((2, 2))), np.zeros((2, 2)))
    c = np.array([[4.0, 2.0], [2.0, 1.0 - 2.0**-52]])  # pivot 1 - 2^-52 - 1 < 0
    root = dryden._cholesky_small(c)
    np.testing.assert_array_equal(root, [[2.0, 0.0], [1.0, 0.0]])
    assert dryden._cholesky_small(np.array([[-1e-300]]))[0, 0] == 0.0


@pytest.mark.parametrize(
    ("a", "b"),
    [
        (np.array([[0.0, 1.0], [-0.01, -0.2]]), np.array([[1.0], [0.0]])),  # B not canonical
        (np.array([[0.0, 1.0], [0.01, -0.2]]), np.array([[0.0], [1.0]])),  # unstable
        (np.array([[0.1]]), np.array([[1.0]])),  # unstable first order
        (-np.eye(3), np.ones((3, 1))),  # three states
    ],
)
def test_a_filter_outside_the_closed_forms_is_refused(a, b):
    with pytest.raises(ValueError, match="shaping filter"):
        dryden._sample_component(np.random.default_rng(0), 10, DT, a, b, np.ones(a.shape[0]))
