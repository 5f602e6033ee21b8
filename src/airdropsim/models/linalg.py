"""Small dense linear algebra of the right-hand sides, in plain loops (compiled).

numba sends ``@`` on small arrays to BLAS; at the size of a right-hand side (3-vectors,
3x3 direction cosines, a 6x6 or 10x10 mass matrix) the call costs more than the
arithmetic, and it allocates its result.  These helpers write into arrays the caller
gives (views of the scratch vector, ``models/work.py``) or return tuples of floats, so
they allocate nothing.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = [
    "cross3",
    "cross_into",
    "mtv_into",
    "mv_into",
    "mv_tuple",
    "solve_pivoted_into",
    "solve_spd_into",
]


@numba.njit(cache=True, nogil=True)
def cross_into(a, b, out):
    """``out = a x b`` for 3-vectors."""
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


def cross3(a, b) -> np.ndarray:
    """``np.cross(a, b)`` of two 3-vectors from Python: :func:`cross_into` into a new
    array.

    The same products and differences in the same order as numpy's (so the same numbers
    to the bit) without ``np.cross``'s axis handling, which costs 25-40 µs a call against
    about 1 µs here: the hand-offs between models call it a few times a sample.

    Parameters
    ----------
    a, b : sequence of 3 floats
        The two vectors (any sequence; not batched).

    Returns
    -------
    array (3,)
        ``a x b``.
    """
    out = np.empty(3)
    cross_into(np.asarray(a, dtype=float), np.asarray(b, dtype=float), out)
    return out


@numba.njit(cache=True, nogil=True)
def mv_into(a, x, out):
    """``out = a @ x`` for a 3x3 ``a`` and a 3-vector ``x``."""
    for i in range(3):
        out[i] = a[i, 0] * x[0] + a[i, 1] * x[1] + a[i, 2] * x[2]


@numba.njit(cache=True, nogil=True)
def mv_tuple(a, x):
    """``a @ x`` for a 3x3 ``a`` and a 3-vector ``x``, as a tuple of three floats."""
    return (
        a[0, 0] * x[0] + a[0, 1] * x[1] + a[0, 2] * x[2],
        a[1, 0] * x[0] + a[1, 1] * x[1] + a[1, 2] * x[2],
        a[2, 0] * x[0] + a[2, 1] * x[1] + a[2, 2] * x[2],
    )


@numba.njit(cache=True, nogil=True)
def mtv_into(a, x, out):
    """``out = a.T @ x`` for a 3x3 ``a`` and a 3-vector ``x``."""
    for i in range(3):
        out[i] = a[0, i] * x[0] + a[1, i] * x[1] + a[2, i] * x[2]


@numba.njit(cache=True, nogil=True)
def solve_spd_into(a, b, x):
    """Solve ``a x = b`` for a symmetric positive-definite ``a`` (Cholesky, in place).

    The reference of the generated solvers (``models.codegen._cholesky_source``: these
    operations unrolled at a model's size, ``solve_mass`` of ``models/_generated``),
    which the right-hand sides call; a unit test holds them equal to the bit.

    The mass matrix of the Kane equations is symmetric positive definite (a kinetic
    energy metric), so a Cholesky factorisation replaces LAPACK's pivoted LU: it reads
    the lower triangle of ``a`` only and overwrites it with the factor; the solution
    goes into ``x`` (e.g. a slice of ``dydt``).  A matrix that is not positive definite
    gives NaN (a failed sample, not an exception).
    """
    n = b.shape[0]
    for j in range(n):
        s = a[j, j]
        for k in range(j):
            s -= a[j, k] * a[j, k]
        if not s > 0.0:
            x[:] = np.nan
            return
        d = math.sqrt(s)
        a[j, j] = d
        for i in range(j + 1, n):
            s = a[i, j]
            for k in range(j):
                s -= a[i, k] * a[j, k]
            a[i, j] = s / d
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= a[i, k] * x[k]
        x[i] = s / a[i, i]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, n):
            s -= a[k, i] * x[k]
        x[i] = s / a[i, i]


@numba.njit(cache=True, nogil=True)
def solve_pivoted_into(a, b, x):
    """Solve ``a x = b`` for a general square ``a`` by Gaussian elimination with partial
    pivoting (row interchanges on the largest pivot of each column), in place.

    For the small non-symmetric systems off the right-hand sides (the trim's Newton
    step, ``models/flight_trim.py``): ``a`` is overwritten by its LU factors and ``b``
    by the permuted, forward-substituted right-hand side; the solution goes into ``x``.
    A singular or non-finite system gives NaN.

    References
    ----------
    Golub, G. H., Van Loan, C. F., *Matrix Computations*, 4th ed., Johns Hopkins, 2013,
    sec. 3.4 (Gaussian elimination with partial pivoting).
    """
    n = b.shape[0]
    for k in range(n):
        piv = k
        big = abs(a[k, k])
        for i in range(k + 1, n):
            if abs(a[i, k]) > big:
                big = abs(a[i, k])
                piv = i
        if not big > 0.0 or not math.isfinite(big):
            x[:] = np.nan
            return
        if piv != k:
            for j in range(n):
                a[k, j], a[piv, j] = a[piv, j], a[k, j]
            b[k], b[piv] = b[piv], b[k]
        for i in range(k + 1, n):
            f = a[i, k] / a[k, k]
            a[i, k] = f
            for j in range(k + 1, n):
                a[i, j] -= f * a[k, j]
            b[i] -= f * b[k]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= a[i, j] * x[j]
        x[i] = s / a[i, i]
