"""Lightly damped linear oscillators propagated exactly: Dormand-Prince with an integrating factor.

A model may declare some of its state as damped linear oscillators (``dispatch.oscillators``:
the canopy's six vibration modes of the multibody model),

    q'' = -2 zeta w q' - w^2 q + F(t, y),

whose natural frequencies (2.5-7 Hz at the descent's dynamic pressure, up to about 25 Hz
at ejection) would otherwise set the explicit integrator's step.  Their linear part
``A`` is taken out and propagated exactly by ``Phi(tau) = exp(A tau)`` (a 2x2 matrix per
oscillator, closed form); the integrator then steps the rest, the forcing ``F`` and the
change of the stiffness over the step, which vary on the slow scales of the flight.
This is the Lawson (integrating-factor) form of the Dormand-Prince 5(4) pair
(Lawson 1967; Hochbruck & Ostermann 2010, sec. 2.7): with ``v(tau) = Phi(-tau) y(t_n + tau)``
the stages are

    V_i = y_n + h sum_j a_ij Phi(-c_j h) N_j,     Y_i = Phi(c_i h) V_i,
    N_j = f(t_n + c_j h, Y_j) - A Y_j,

the new state ``y_n+1 = Phi(h) (y_n + h sum_j b_j Phi(-c_j h) N_j)``, the error estimate
the same sum with the error weights, and the dense output the Dormand-Prince
continuous extension of ``v`` mapped back by ``Phi(theta h)``.  ``A`` is frozen over a
step at its value at the step's start (``w`` follows the canopy's dynamic pressure, so it
changes between steps; the remainder ``N`` holds the change within the step).  Rows that
are not oscillators are stepped exactly as by ``rk45.step`` (``Phi`` is the identity
there), so the UAV's own rows, which the events read, keep the plain dense output.

Oscillator table ``osc`` (``models/oscillators.py``): per oscillator the row of ``q``,
the row of ``q'``, ``w`` (rad/s) and ``zeta`` (-); at most ``MAX_OSCILLATORS``.

References
----------
Lawson, J. D., "Generalized Runge-Kutta processes for stable systems with large
Lipschitz constants", SIAM J. Numer. Anal. 4(3), 372-380, 1967.  Hochbruck, M. &
Ostermann, A., "Exponential integrators", Acta Numerica 19, 209-286, 2010.
"""

from __future__ import annotations

import math

import numba

from airdropsim.integrate import rk45
from airdropsim.integrate.rk45 import (
    A21,
    A31,
    A32,
    A41,
    A42,
    A43,
    A51,
    A52,
    A53,
    A54,
    A61,
    A62,
    A63,
    A64,
    A65,
    B1,
    B3,
    B4,
    B5,
    B6,
    C2,
    C3,
    C4,
    C5,
    D1,
    D3,
    D4,
    D5,
    D6,
    D7,
    E1,
    E3,
    E4,
    E5,
    E6,
    E7,
)
from airdropsim.models.oscillators import (
    MAX_OSCILLATORS,
    OS_OMEGA,
    OS_Q,
    OS_QD,
    OS_ZETA,
    OSC_SIZE,
)

__all__ = [
    "MAX_OSCILLATORS",
    "N_NODES",
    "dense_coefficients",
    "dense_eval",
    "propagators",
    "step",
]

#: The stage abscissae with their own propagator: C2, C3, C4, C5 and 1 (stages 6, 7).
N_NODES = 5


@numba.njit(cache=True, nogil=True)
def _phi(w, z, tau, out):
    """``exp(A tau)`` of ``A = [[0, 1], [-w^2, -2 z w]]`` into ``out = (a, b, c, d)``.

    ``exp(-s tau) [cos(wd tau) I + sin(wd tau) / wd (A + s I)]`` with ``s = z w`` and
    ``wd = w sqrt(1 - z^2)`` (hyperbolic for ``z > 1``, the limit for ``z = 1`` and
    ``w = 0``).
    """
    if not w > 0.0:
        out[0] = 1.0
        out[1] = tau
        out[2] = 0.0
        out[3] = 1.0
        return
    s = z * w
    disc = 1.0 - z * z
    if disc > 1e-12:
        wd = w * math.sqrt(disc)
        cs = math.cos(wd * tau)
        sn = math.sin(wd * tau) / wd
    elif disc < -1e-12:
        wd = w * math.sqrt(-disc)
        cs = math.cosh(wd * tau)
        sn = math.sinh(wd * tau) / wd
    else:
        cs = 1.0
        sn = tau
    e = math.exp(-s * tau)
    out[0] = e * (cs + s * sn)
    out[1] = e * sn
    out[2] = -e * w * w * sn
    out[3] = e * (cs - s * sn)


@numba.njit(cache=True, nogil=True)
def propagators(h, osc, m, phi):
    """``Phi(c h)`` (``phi[0]``) and ``Phi(-c h)`` (``phi[1]``) at the nodes, per oscillator.

    ``phi`` is (2, N_NODES, MAX_OSCILLATORS, 4); the inverse is the 2x2 adjugate over
    the determinant ``exp(-2 z w c h)``.
    """
    nodes = (C2, C3, C4, C5, 1.0)
    for j in range(N_NODES):
        for i in range(m):
            row = i * OSC_SIZE
            w = osc[row + OS_OMEGA]
            z = osc[row + OS_ZETA]
            fwd = phi[0, j, i]
            _phi(w, z, nodes[j] * h, fwd)
            det = fwd[0] * fwd[3] - fwd[1] * fwd[2]
            inv = phi[1, j, i]
            inv[0] = fwd[3] / det
            inv[1] = -fwd[1] / det
            inv[2] = -fwd[2] / det
            inv[3] = fwd[0] / det


@numba.njit(cache=True, nogil=True)
def _transformed_rate(f, y, osc, m, inv, g):
    """``g = Phi(-c h) (f - A y)`` on each oscillator's pair (``inv`` None: ``c = 0``)."""
    for i in range(m):
        row = i * OSC_SIZE
        iq = int(osc[row + OS_Q])
        iqd = int(osc[row + OS_QD])
        w = osc[row + OS_OMEGA]
        z = osc[row + OS_ZETA]
        nq = f[iq] - y[iqd]
        nqd = f[iqd] + 2.0 * z * w * y[iqd] + w * w * y[iq]
        if inv is None:
            g[i, 0] = nq
            g[i, 1] = nqd
        else:
            g[i, 0] = inv[i, 0] * nq + inv[i, 1] * nqd
            g[i, 1] = inv[i, 2] * nq + inv[i, 3] * nqd


@numba.njit(cache=True, nogil=True)
def _map_back(v0, v1, fwd, i, y, iq, iqd):
    """``y[(iq, iqd)] = Phi v`` for the transformed pair ``(v0, v1)``."""
    y[iq] = fwd[i, 0] * v0 + fwd[i, 1] * v1
    y[iqd] = fwd[i, 2] * v0 + fwd[i, 3] * v1


@numba.njit(cache=True, nogil=True)
def step(model_id, t, h, y, k, g, y_new, ytmp, p, env, rtol, atol, osc, m, phi, work):
    """One trial step as ``rk45.step``, the oscillators propagated exactly (module doc).

    ``k[0] = f(t, y)`` on entry; fills ``k[1..6]``, ``g`` (7, MAX_OSCILLATORS, 2: the
    transformed stage rates) and ``y_new``; ``phi`` from :func:`propagators` for this
    ``h``; ``work``: the model's scratch vector.  Returns the error norm.
    """
    n = y.shape[0]
    k1 = k[0]
    k2 = k[1]
    k3 = k[2]
    k4 = k[3]
    k5 = k[4]
    k6 = k[5]
    k7 = k[6]
    fwd = phi[0]
    inv = phi[1]
    _transformed_rate(k1, y, osc, m, None, g[0])
    # stage 2
    for i in range(n):
        ytmp[i] = y[i] + h * (A21 * k1[i])
    for i in range(m):
        iq, iqd = int(osc[i * OSC_SIZE + OS_Q]), int(osc[i * OSC_SIZE + OS_QD])
        v0 = y[iq] + h * (A21 * g[0, i, 0])
        v1 = y[iqd] + h * (A21 * g[0, i, 1])
        _map_back(v0, v1, fwd[0], i, ytmp, iq, iqd)
    rk45.evaluate(model_id, t + C2 * h, ytmp, p, env, k2, work)
    _transformed_rate(k2, ytmp, osc, m, inv[0], g[1])
    # stage 3
    for i in range(n):
        ytmp[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i])
    for i in range(m):
        iq, iqd = int(osc[i * OSC_SIZE + OS_Q]), int(osc[i * OSC_SIZE + OS_QD])
        v0 = y[iq] + h * (A31 * g[0, i, 0] + A32 * g[1, i, 0])
        v1 = y[iqd] + h * (A31 * g[0, i, 1] + A32 * g[1, i, 1])
        _map_back(v0, v1, fwd[1], i, ytmp, iq, iqd)
    rk45.evaluate(model_id, t + C3 * h, ytmp, p, env, k3, work)
    _transformed_rate(k3, ytmp, osc, m, inv[1], g[2])
    # stage 4
    for i in range(n):
        ytmp[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i])
    for i in range(m):
        iq, iqd = int(osc[i * OSC_SIZE + OS_Q]), int(osc[i * OSC_SIZE + OS_QD])
        v0 = y[iq] + h * (A41 * g[0, i, 0] + A42 * g[1, i, 0] + A43 * g[2, i, 0])
        v1 = y[iqd] + h * (A41 * g[0, i, 1] + A42 * g[1, i, 1] + A43 * g[2, i, 1])
        _map_back(v0, v1, fwd[2], i, ytmp, iq, iqd)
    rk45.evaluate(model_id, t + C4 * h, ytmp, p, env, k4, work)
    _transformed_rate(k4, ytmp, osc, m, inv[2], g[3])
    # stage 5
    for i in range(n):
        ytmp[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i])
    for i in range(m):
        iq, iqd = int(osc[i * OSC_SIZE + OS_Q]), int(osc[i * OSC_SIZE + OS_QD])
        v0 = y[iq] + h * (A51 * g[0, i, 0] + A52 * g[1, i, 0] + A53 * g[2, i, 0] + A54 * g[3, i, 0])
        v1 = y[iqd] + h * (
            A51 * g[0, i, 1] + A52 * g[1, i, 1] + A53 * g[2, i, 1] + A54 * g[3, i, 1]
        )
        _map_back(v0, v1, fwd[3], i, ytmp, iq, iqd)
    rk45.evaluate(model_id, t + C5 * h, ytmp, p, env, k5, work)
    _transformed_rate(k5, ytmp, osc, m, inv[3], g[4])
    # stage 6
    for i in range(n):
        ytmp[i] = y[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i])
    for i in range(m):
        iq, iqd = int(osc[i * OSC_SIZE + OS_Q]), int(osc[i * OSC_SIZE + OS_QD])
        v0 = y[iq] + h * (
            A61 * g[0, i, 0] + A62 * g[1, i, 0] + A63 * g[2, i, 0] + A64 * g[3, i, 0]
            + A65 * g[4, i, 0]
        )  # fmt: skip
        v1 = y[iqd] + h * (
            A61 * g[0, i, 1] + A62 * g[1, i, 1] + A63 * g[2, i, 1] + A64 * g[3, i, 1]
            + A65 * g[4, i, 1]
        )  # fmt: skip
        _map_back(v0, v1, fwd[4], i, ytmp, iq, iqd)
    rk45.evaluate(model_id, t + h, ytmp, p, env, k6, work)
    _transformed_rate(k6, ytmp, osc, m, inv[4], g[5])
    # the new state (stage 7, first same as last)
    for i in range(n):
        y_new[i] = y[i] + h * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i])
    for i in range(m):
        iq, iqd = int(osc[i * OSC_SIZE + OS_Q]), int(osc[i * OSC_SIZE + OS_QD])
        v0 = y[iq] + h * (
            B1 * g[0, i, 0] + B3 * g[2, i, 0] + B4 * g[3, i, 0] + B5 * g[4, i, 0]
            + B6 * g[5, i, 0]
        )  # fmt: skip
        v1 = y[iqd] + h * (
            B1 * g[0, i, 1] + B3 * g[2, i, 1] + B4 * g[3, i, 1] + B5 * g[4, i, 1]
            + B6 * g[5, i, 1]
        )  # fmt: skip
        _map_back(v0, v1, fwd[4], i, y_new, iq, iqd)
    rk45.evaluate(model_id, t + h, y_new, p, env, k7, work)
    _transformed_rate(k7, y_new, osc, m, inv[4], g[6])
    # error: plain rows as rk45.step, oscillator rows mapped by Phi(h)
    err = ytmp  # the stage buffer is free now
    for i in range(n):
        err[i] = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i])
    for i in range(m):
        iq, iqd = int(osc[i * OSC_SIZE + OS_Q]), int(osc[i * OSC_SIZE + OS_QD])
        e0 = 0.0
        e1 = 0.0
        for j, ej in ((0, E1), (2, E3), (3, E4), (4, E5), (5, E6), (6, E7)):
            e0 += ej * g[j, i, 0]
            e1 += ej * g[j, i, 1]
        _map_back(h * e0, h * e1, fwd[4], i, err, iq, iqd)
    s = 0.0
    for i in range(n):
        sc = atol + rtol * max(abs(y[i]), abs(y_new[i]))
        s += (err[i] / sc) ** 2
    return math.sqrt(s / n)


@numba.njit(cache=True, nogil=True)
def dense_coefficients(y, y_new, k, g, h, r, osc, m, phi):
    """``rk45.dense_coefficients``; on the oscillator rows those of ``v`` (module doc)."""
    rk45.dense_coefficients(y, y_new, k, h, r)
    inv = phi[1][4]
    for i in range(m):
        iq, iqd = int(osc[i * OSC_SIZE + OS_Q]), int(osc[i * OSC_SIZE + OS_QD])
        v_end = (
            inv[i, 0] * y_new[iq] + inv[i, 1] * y_new[iqd],
            inv[i, 2] * y_new[iq] + inv[i, 3] * y_new[iqd],
        )
        for c, row in ((0, iq), (1, iqd)):
            r2 = v_end[c] - y[row]
            r3 = h * g[0, i, c] - r2
            r[0, row] = r2
            r[1, row] = r3
            r[2, row] = r2 - h * g[6, i, c] - r3
            r[3, row] = h * (
                D1 * g[0, i, c] + D3 * g[2, i, c] + D4 * g[3, i, c] + D5 * g[4, i, c]
                + D6 * g[5, i, c] + D7 * g[6, i, c]
            )  # fmt: skip


@numba.njit(cache=True, nogil=True)
def dense_eval(y, r, theta, out, h, osc, m, fwd):
    """State at fraction ``theta`` of the step: ``rk45.dense_eval``, then ``Phi(theta h)``
    on the oscillator rows (``fwd``: (1, 4) scratch)."""
    rk45.dense_eval(y, r, theta, out)
    for i in range(m):
        row = i * OSC_SIZE
        iq, iqd = int(osc[row + OS_Q]), int(osc[row + OS_QD])
        _phi(osc[row + OS_OMEGA], osc[row + OS_ZETA], theta * h, fwd[0])
        _map_back(out[iq], out[iqd], fwd, 0, out, iq, iqd)
