"""Trimmed level flight of the deployed UAV and its linear modes (open loop).

:func:`trim_level_flight` finds the steady, straight, level flight of the flight model
(``models/flight.py``) with fixed controls; :func:`linear_modes` linearises the
airframe about it (short period, phugoid, lateral modes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from airdropsim.models import work as W
from airdropsim.models.flight import (
    D_ALPHA,
    D_BETA,
    D_THRUST,
    F_DL,
    F_DR,
    F_N,
    F_Q,
    F_R,
    F_V,
    F_W,
    FLIGHT_STATE_SIZE,
    FP_AERO,
    FP_CTRL,
    FP_GRAVITY,
    FP_MASS,
    FP_PROP,
    FP_T_RELEASE,
    N_DIAG,
    _diagnostics_many,
    rhs,
)
from airdropsim.models.linalg import solve_pivoted_into
from airdropsim.physics import control as C
from airdropsim.physics import uav_flight as A
from airdropsim.physics.environment import Environment, air_density, calm_environment
from airdropsim.physics.rotation import quat_from_axis_angle, quat_multiply, quat_to_dcm

__all__ = ["LATERAL", "LONGITUDINAL", "TrimResult", "linear_modes", "trim_level_flight"]


@dataclass
class TrimResult:
    """Steady, straight, level flight with fixed controls (open loop)."""

    speed: float  # m/s
    height: float  # m
    alpha: float  # rad
    beta: float  # rad
    pitch: float  # rad (output chart)
    yaw: float  # rad
    roll: float  # rad
    delta_e: float  # rad
    delta_a: float  # rad
    throttle: float  # -
    rotor_speed: float  # rev/s
    thrust: float  # N
    state: np.ndarray  # flight state
    params: np.ndarray  # open-loop parameter vector holding the trim controls
    residual: float  # largest |acceleration| left, m/s^2 or rad/s^2
    converged: bool


def _open_loop(p: np.ndarray, delta_e: float, delta_a: float, throttle: float) -> np.ndarray:
    q = p.copy()
    _set_open_loop(q, delta_e, delta_a, throttle)
    return q


@numba.njit(cache=True, nogil=True)
def _set_open_loop(q, delta_e, delta_a, throttle):
    """Turn the parameter vector ``q`` (in place) into the open-loop trim vector."""
    q[FP_T_RELEASE] = -1e6  # long after release: wings deployed, motor running
    q[FP_CTRL + C.K_MODE] = C.MODE_OPEN_LOOP
    q[FP_CTRL + C.K_OL_DE] = delta_e
    q[FP_CTRL + C.K_OL_DA] = delta_a
    q[FP_CTRL + C.K_OL_THR] = throttle


@numba.njit(cache=True, nogil=True)
def _hamilton(a1, b1, c1, d1, a2, b2, c2, d2, out):
    """``out = p q`` (scalar first), term for term as ``physics.rotation.quat_multiply``."""
    out[0] = a1 * a2 - b1 * b2 - c1 * c2 - d1 * d2
    out[1] = a1 * b2 + b1 * a2 + c1 * d2 - d1 * c2
    out[2] = a1 * c2 - b1 * d2 + c1 * a2 + d1 * b2
    out[3] = a1 * d2 + b1 * c2 - c1 * b2 + d1 * a2


@numba.njit(cache=True, nogil=True)
def _quat_pitch_yaw_roll(pitch, yaw, roll, out):
    """Compiled ``physics.rotation.quat_from_pitch_yaw_roll`` (Z-Y-X chart) into ``out``.

    ``qz(pitch) qy(yaw) qx(roll)``: about ground z, then the new y, then the new x.
    """
    cz = math.cos(pitch / 2)
    sz = math.sin(pitch / 2)
    cy = math.cos(yaw / 2)
    sy = math.sin(yaw / 2)
    cx = math.cos(roll / 2)
    sx = math.sin(roll / 2)
    zy = np.empty(4)
    _hamilton(cz, 0.0 * sz, 0.0 * sz, 1.0 * sz, cy, 0.0 * sy, 1.0 * sy, 0.0 * sy, zy)
    _hamilton(zy[0], zy[1], zy[2], zy[3], cx, 1.0 * sx, 0.0 * sx, 0.0 * sx, out)


@numba.njit(cache=True, nogil=True)
def _fill_trim_state(q, x, speed, height, y):
    """Level-flight state of the trim unknowns ``x`` (pitch, yaw, roll, de, da, thr)."""
    for k in range(FLIGHT_STATE_SIZE):
        y[k] = 0.0
    y[F_R + 1] = height
    e = np.empty(4)
    _quat_pitch_yaw_roll(x[0], x[1], x[2], e)
    c = np.empty((3, 3))
    quat_to_dcm(e, c)
    for k in range(4):
        y[F_Q + k] = e[k]
    for k in range(3):  # c.T @ (speed, 0, 0)
        y[F_V + k] = c[0, k] * speed
    y[F_DL] = x[3] + x[4]
    y[F_DR] = x[3] - x[4]
    y[F_N] = x[5] * q[FP_PROP + A.PR_N_MAX]


@numba.njit(cache=True, nogil=True)
def _trim_residual(x, p, speed, height, env, out):
    """Body accelerations (6) of the open-loop level-flight state of ``x``, into ``out``."""
    q = p.copy()
    _set_open_loop(q, x[3], x[4], x[5])
    y = np.empty(FLIGHT_STATE_SIZE)
    _fill_trim_state(q, x, speed, height, y)
    d = np.empty(FLIGHT_STATE_SIZE)
    rhs(0.0, y, q, env, d, np.empty(W.WORK_SIZE))
    for k in range(6):
        out[k] = d[F_V + k]


#: Newton's method on the trim (:func:`_newton_trim`): the step below which it stops
#: (relative to 1 + the largest unknown), and its most iterations.
TRIM_XTOL = 1e-12
TRIM_MAX_ITER = 50
#: The largest residual acceleration of a solved trim, m/s^2 or rad/s^2.
TRIM_RESIDUAL = 1e-8


@numba.njit(cache=True, nogil=True)
def _newton_trim(x, p, speed, height, env, xtol, max_iter):
    """Newton's method on :func:`_trim_residual` from ``x`` (updated in place).

    The Jacobian by forward differences (step ``1e-7 (1 + |x_j|)``), the step by
    :func:`~airdropsim.models.linalg.solve_pivoted_into`, halved while it does not lower
    the largest residual (at most 30 times); only a step that lowers it is taken, so
    ``x`` is always the best iterate.  Stops when a step is below ``xtol`` (1 + the
    largest ``|x|``), when no step lowers the residual, after ``max_iter`` iterations,
    or on a singular Jacobian.  Returns the largest ``|residual|`` left (NaN when the
    Jacobian was singular).

    References
    ----------
    Dennis, J. E., Schnabel, R. B., *Numerical Methods for Unconstrained Optimization and
    Nonlinear Equations*, SIAM, 1996, ch. 5-6 (Newton's method, finite-difference
    Jacobians, backtracking).
    """
    n = 6
    r = np.empty(n)
    r_try = np.empty(n)
    jac = np.empty((n, n))
    step = np.empty(n)
    x_try = np.empty(n)
    _trim_residual(x, p, speed, height, env, r)
    worst = np.max(np.abs(r))
    for _ in range(max_iter):
        for j in range(n):
            h = 1e-7 * (1.0 + abs(x[j]))
            for k in range(n):
                x_try[k] = x[k]
            x_try[j] += h
            _trim_residual(x_try, p, speed, height, env, r_try)
            for i in range(n):
                jac[i, j] = (r_try[i] - r[i]) / h
        for i in range(n):
            r_try[i] = r[i]
        solve_pivoted_into(jac, r_try, step)
        if not np.all(np.isfinite(step)):
            return math.nan
        scale = 1.0
        lowered = False
        for _ in range(30):
            for k in range(n):
                x_try[k] = x[k] - scale * step[k]
            _trim_residual(x_try, p, speed, height, env, r_try)
            if np.max(np.abs(r_try)) < worst:
                lowered = True
                break
            scale *= 0.5
        if not lowered:
            break  # no step along the Newton direction lowers it: x is the best iterate
        moved = 0.0
        size = 0.0
        for k in range(n):
            moved = max(moved, abs(x_try[k] - x[k]))
            x[k] = x_try[k]
            r[k] = r_try[k]
            size = max(size, abs(x[k]))
        worst = np.max(np.abs(r))
        if moved <= xtol * (1.0 + size):
            break
    return worst


def _trim_by_minpack(x0, p, speed, height, env, x_newton, res_newton):
    """The trim by scipy's MINPACK ``hybr`` (trust region) from ``x0``, where Newton's
    method did not solve it (a singular Jacobian near the stall, or no step lowering
    the residual): the better of the two, as ``(x, residual)``."""
    from scipy.optimize import root

    def residual(x):
        out = np.empty(6)
        _trim_residual(x, p, speed, height, env, out)
        return out

    sol = root(residual, x0, method="hybr", options={"xtol": 1e-12})
    res = float(np.max(np.abs(residual(sol.x))))
    if np.isfinite(res) and not res >= res_newton:  # a NaN Newton residual loses
        return sol.x, res
    return x_newton, res_newton


def _trim_state(p, x, speed, height):
    y = np.empty(FLIGHT_STATE_SIZE)
    _fill_trim_state(p, np.asarray(x, dtype=np.float64), float(speed), float(height), y)
    return y


def trim_level_flight(
    p: np.ndarray, speed: float, height: float, env: Environment | None = None
) -> TrimResult:
    """Trim straight and level flight along +x at ``speed`` (airspeed, calm air).

    ``env`` gives the density (its wind is ignored: calm air); default: the standard
    atmosphere above sea level.

    Unknowns: pitch, yaw and roll of the output chart, the symmetric and differential
    deflections and the throttle; equations: the six body accelerations vanish with
    zero body rates (the propeller torque needs a little aileron and bank).  Solved by
    Newton's method in one compiled call (:func:`_newton_trim`) from the linear
    lift and pitching-moment estimate; where that does not solve it (near the stall),
    by scipy's MINPACK ``hybr`` from the same estimate (:func:`_trim_by_minpack`).
    """
    p = np.ascontiguousarray(p, dtype=np.float64)
    speed = float(speed)
    height = float(height)
    env = calm_environment() if env is None else env
    env = calm_environment(env.vacuum > 0.5, env.ground_elevation)  # calm air
    aero = p[FP_AERO : FP_AERO + A.N_AERO]
    rho = float(air_density(env, height))
    qs = 0.5 * rho * speed**2 * aero[A.A_S]
    cl = p[FP_MASS] * p[FP_GRAVITY] / qs
    alpha0 = (cl - aero[A.A_CL0]) / aero[A.A_CLA]
    de0 = -(aero[A.A_CM0] + aero[A.A_CMA] * alpha0) / aero[A.A_CMDE]
    x0 = np.array([alpha0, 0.0, 0.0, de0, 0.0, 0.7])

    x = x0.copy()
    res = float(_newton_trim(x, p, speed, height, env, TRIM_XTOL, TRIM_MAX_ITER))
    if not res < TRIM_RESIDUAL:
        x, res = _trim_by_minpack(x0, p, speed, height, env, x, res)
    q = _open_loop(p, x[3], x[4], x[5])
    y = _trim_state(q, x, speed, height)
    diag = np.empty((1, N_DIAG))
    _diagnostics_many(np.zeros(1), y[None, :], q, env, diag)
    return TrimResult(
        speed=speed,
        height=height,
        alpha=float(diag[0, D_ALPHA]),
        beta=float(diag[0, D_BETA]),
        pitch=float(x[0]),
        yaw=float(x[1]),
        roll=float(x[2]),
        delta_e=float(x[3]),
        delta_a=float(x[4]),
        throttle=float(x[5]),
        rotor_speed=float(y[F_N]),
        thrust=float(diag[0, D_THRUST]),
        state=y,
        params=q,
        residual=res,
        converged=bool(res < TRIM_RESIDUAL and 0.0 <= x[5] <= 1.0),
    )


# ------------------------------------------------------------------ linearisation

LONGITUDINAL = ("u", "w", "q", "theta")
LATERAL = ("v", "p", "r", "phi")


def _perturbed(y: np.ndarray, index: str, delta: float) -> np.ndarray:
    z = y.copy()
    e = z[F_Q : F_Q + 4]
    if index == "u":
        z[F_V] += delta
    elif index == "w":  # aircraft w is down: body -y
        z[F_V + 1] -= delta
    elif index == "v":  # aircraft v is right: body z
        z[F_V + 2] += delta
    elif index == "q":
        z[F_W + 2] += delta
    elif index == "p":
        z[F_W] += delta
    elif index == "r":  # aircraft r is about down: body -y
        z[F_W + 1] -= delta
    elif index == "theta":  # nose up about ground z
        z[F_Q : F_Q + 4] = quat_multiply(quat_from_axis_angle((0, 0, 1), delta), e)
    elif index == "phi":  # right wing down about the body x axis
        z[F_Q : F_Q + 4] = quat_multiply(e, quat_from_axis_angle((1, 0, 0), delta))
    return z


def _rates(d: np.ndarray) -> dict[str, float]:
    return {
        "u": d[F_V],
        "w": -d[F_V + 1],
        "v": d[F_V + 2],
        "q": d[F_W + 2],
        "p": d[F_W],
        "r": -d[F_W + 1],
    }


def linear_modes(trim: TrimResult, step: float = 1e-5) -> dict[str, Any]:
    """Numeric linearisation (central differences) of the open-loop airframe at ``trim``.

    Longitudinal states ``(u, w, q, theta)`` and lateral ``(v, p, r, phi)`` in aircraft
    axes; the controls are frozen at trim (actuator and rotor states unperturbed) and
    ``theta' = q``, ``phi' = p + r tan(theta)`` (small bank).  Returns both matrices, their
    eigenvalues and the short-period and phugoid frequency (rad/s) and damping ratio.
    """
    p = trim.params
    y0 = trim.state
    env = calm_environment()
    d = np.empty(FLIGHT_STATE_SIZE)
    work = W.new_work()

    def jac(names):
        n = len(names)
        a = np.zeros((n, n))
        for j, name in enumerate(names):
            cols = []
            for s in (step, -step):
                rhs(0.0, _perturbed(y0, name, s), p, env, d, work)
                cols.append(_rates(d))
            for i, row in enumerate(names):
                if row in ("theta", "phi"):
                    continue
                a[i, j] = (cols[0][row] - cols[1][row]) / (2.0 * step)
        return a

    a_lon = jac(LONGITUDINAL)
    a_lon[3, 2] = 1.0
    a_lat = jac(LATERAL)
    a_lat[3, 1] = 1.0
    a_lat[3, 2] = math.tan(trim.pitch)
    ev_lon = np.linalg.eigvals(a_lon)
    ev_lat = np.linalg.eigvals(a_lat)
    cplx = sorted([e for e in ev_lon if e.imag > 0], key=abs)
    out: dict[str, Any] = {
        "A_longitudinal": a_lon,
        "A_lateral": a_lat,
        "eig_longitudinal": ev_lon,
        "eig_lateral": ev_lat,
    }
    if len(cplx) == 2:
        for name, e in (("phugoid", cplx[0]), ("short_period", cplx[1])):
            out[name] = {"omega_n": float(abs(e)), "zeta": float(-e.real / abs(e))}
    return out
