"""The Dormand-Prince RK5(4)7M method as data over one step function (compiled).

* Dormand & Prince (1980): seven stages, FSAL; the fifth-order solution is propagated
  and the embedded fourth-order one estimates the error.
* Error norm and step-size control as scipy's ``RK45`` (Hairer, Norsett & Wanner,
  *Solving ODEs I*, sec. II.4): the RMS norm of ``err / (atol + rtol max(|y|, |y_new|))``;
  a step is accepted when the norm is below 1; new step ``h * factor`` with
  ``factor = 0.9 norm^(-1/5)`` clipped to ``[0.2, 10]`` (no growth right after a
  rejection); the first step as Hairer-Norsett-Wanner II.4 (scipy's
  ``select_initial_step``).  For the same ``rtol``/``atol`` this takes the same steps as
  ``solve_ivp(method="RK45")`` up to rounding.
* Dense output: the fourth-order continuous extension of Dormand & Prince (1986) given
  in Hairer-Norsett-Wanner II.6 (the ``dopri5`` coefficients), a quartic in the step
  fraction that matches ``y``, ``y'`` at both ends.

The right-hand side is the model registry's compiled dispatch
(``models/dispatch.py``); an exception inside it (e.g. a singular mass
matrix) makes the derivative NaN, so the step is rejected and the sample fails cleanly.

References
----------
Dormand, J. R. & Prince, P. J., "A family of embedded Runge-Kutta formulae", J. Comput.
Appl. Math. 6(1), 19-26, 1980.  Hairer, E., Norsett, S. P. & Wanner, G., *Solving
Ordinary Differential Equations I*, 2nd ed., Springer, 1993, sec. II.4-II.6.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from airdropsim.models import dispatch

__all__ = ["dense_coefficients", "dense_eval", "evaluate", "initial_step", "step"]

# --- the tableau ------------------------------------------------------------------
C2 = 1.0 / 5.0
C3 = 3.0 / 10.0
C4 = 4.0 / 5.0
C5 = 8.0 / 9.0
A21 = 1.0 / 5.0
A31 = 3.0 / 40.0
A32 = 9.0 / 40.0
A41 = 44.0 / 45.0
A42 = -56.0 / 15.0
A43 = 32.0 / 9.0
A51 = 19372.0 / 6561.0
A52 = -25360.0 / 2187.0
A53 = 64448.0 / 6561.0
A54 = -212.0 / 729.0
A61 = 9017.0 / 3168.0
A62 = -355.0 / 33.0
A63 = 46732.0 / 5247.0
A64 = 49.0 / 176.0
A65 = -5103.0 / 18656.0
# fifth-order weights (= the last row of A: FSAL); b2 = b7 = 0
B1 = 35.0 / 384.0
B3 = 500.0 / 1113.0
B4 = 125.0 / 192.0
B5 = -2187.0 / 6784.0
B6 = 11.0 / 84.0
# error weights: fifth- minus fourth-order weights (b4 = 5179/57600, 0, 7571/16695,
# 393/640, -92097/339200, 187/2100, 1/40)
E1 = 71.0 / 57600.0
E3 = -71.0 / 16695.0
E4 = 71.0 / 1920.0
E5 = -17253.0 / 339200.0
E6 = 22.0 / 525.0
E7 = -1.0 / 40.0
# dense output (Hairer-Norsett-Wanner II.6, dopri5); d2 = 0
D1 = -12715105075.0 / 11282082432.0
D3 = 87487479700.0 / 32700410799.0
D4 = -10690763975.0 / 1880347072.0
D5 = 701980252875.0 / 199316789632.0
D6 = -1453857185.0 / 822651844.0
D7 = 69997945.0 / 29380423.0

# --- step-size control (as scipy's RK45) -----------------------------------------------
SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
ERROR_EXPONENT = -1.0 / 5.0  # -1 / (error estimator order + 1)
ESTIMATOR_ORDER = 4


@numba.njit(cache=True, nogil=True)
def evaluate(model_id, t, y, p, env, dydt, work):
    """``dydt = f(t, y)`` of model ``model_id``; NaN if the model raises (``work``: the
    scratch vector of ``models/work.py``)."""
    try:
        dispatch.rhs(model_id, t, y, p, env, dydt, work)
    except Exception:  # e.g. a singular mass matrix: report it as a failed sample
        dydt[:] = np.nan


@numba.njit(cache=True, nogil=True)
def _rms(x_sq_sum, n):
    return math.sqrt(x_sq_sum / n)


@numba.njit(cache=True, nogil=True)
def initial_step(model_id, t0, y0, f0, p, env, t_end, max_step, rtol, atol, scratch, work):
    """First step size (Hairer-Norsett-Wanner II.4, as scipy's ``select_initial_step``).

    Uses one extra right-hand-side evaluation; ``scratch`` is (2, n), ``work`` the
    model's scratch vector.
    """
    n = y0.shape[0]
    interval = abs(t_end - t0)
    if interval == 0.0:
        return 0.0
    s0 = 0.0
    s1 = 0.0
    for i in range(n):
        sc = atol + abs(y0[i]) * rtol
        s0 += (y0[i] / sc) ** 2
        s1 += (f0[i] / sc) ** 2
    d0 = _rms(s0, n)
    d1 = _rms(s1, n)
    if d0 < 1e-5 or d1 < 1e-5:
        h0 = 1e-6
    else:
        h0 = 0.01 * d0 / d1
    h0 = min(h0, interval)
    y1 = scratch[0]
    f1 = scratch[1]
    for i in range(n):
        y1[i] = y0[i] + h0 * f0[i]
    evaluate(model_id, t0 + h0, y1, p, env, f1, work)
    s2 = 0.0
    for i in range(n):
        sc = atol + abs(y0[i]) * rtol
        s2 += ((f1[i] - f0[i]) / sc) ** 2
    d2 = _rms(s2, n) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / (ESTIMATOR_ORDER + 1))
    h = min(100.0 * h0, h1)
    h = min(h, interval)
    return min(h, max_step)


@numba.njit(cache=True, nogil=True)
def step(model_id, t, h, y, k, y_new, ytmp, p, env, rtol, atol, work):
    """One trial step of size ``h`` from ``(t, y)`` with ``k[0] = f(t, y)``.

    Fills the stages ``k[1..6]`` (``k[6] = f(t + h, y_new)``) and ``y_new``; returns the
    error norm (NaN for a non-finite trial).  ``work``: the model's scratch vector.
    """
    n = y.shape[0]
    k1 = k[0]
    k2 = k[1]
    k3 = k[2]
    k4 = k[3]
    k5 = k[4]
    k6 = k[5]
    k7 = k[6]
    for i in range(n):
        ytmp[i] = y[i] + h * (A21 * k1[i])
    evaluate(model_id, t + C2 * h, ytmp, p, env, k2, work)
    for i in range(n):
        ytmp[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i])
    evaluate(model_id, t + C3 * h, ytmp, p, env, k3, work)
    for i in range(n):
        ytmp[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i])
    evaluate(model_id, t + C4 * h, ytmp, p, env, k4, work)
    for i in range(n):
        ytmp[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i])
    evaluate(model_id, t + C5 * h, ytmp, p, env, k5, work)
    for i in range(n):
        ytmp[i] = y[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i])
    evaluate(model_id, t + h, ytmp, p, env, k6, work)
    for i in range(n):
        y_new[i] = y[i] + h * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i])
    evaluate(model_id, t + h, y_new, p, env, k7, work)
    s = 0.0
    for i in range(n):
        err = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i])
        sc = atol + rtol * max(abs(y[i]), abs(y_new[i]))
        s += (err / sc) ** 2
    return _rms(s, n)


@numba.njit(cache=True, nogil=True)
def next_factor(error_norm, rejected):
    """Step-size factor after a trial with ``error_norm`` (accepted when < 1)."""
    if error_norm < 1.0:
        if error_norm == 0.0:
            factor = MAX_FACTOR
        else:
            factor = min(MAX_FACTOR, SAFETY * error_norm**ERROR_EXPONENT)
        if rejected:
            factor = min(1.0, factor)
        return factor
    # rejected (a NaN norm is a rejection too, with the smallest factor)
    factor = SAFETY * error_norm**ERROR_EXPONENT
    if not (factor > MIN_FACTOR):
        factor = MIN_FACTOR
    return factor


@numba.njit(cache=True, nogil=True)
def dense_coefficients(y, y_new, k, h, r):
    """Continuous-extension coefficients of the step (``r`` is (4, n))."""
    n = y.shape[0]
    for i in range(n):
        r2 = y_new[i] - y[i]
        r3 = h * k[0, i] - r2
        r[0, i] = r2
        r[1, i] = r3
        r[2, i] = r2 - h * k[6, i] - r3
        r[3, i] = h * (
            D1 * k[0, i] + D3 * k[2, i] + D4 * k[3, i] + D5 * k[4, i] + D6 * k[5, i] + D7 * k[6, i]
        )


@numba.njit(cache=True, nogil=True)
def dense_eval(y, r, theta, out):
    """State at fraction ``theta`` of the step from the dense-output coefficients."""
    s = 1.0 - theta
    for i in range(y.shape[0]):
        out[i] = y[i] + theta * (r[0, i] + s * (r[1, i] + theta * (r[2, i] + s * r[3, i])))
