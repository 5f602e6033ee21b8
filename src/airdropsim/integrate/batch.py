"""Compiled adaptive Dormand-Prince RK45 for many samples at once (Monte Carlo base).

Every sample is integrated independently, with its own step-size control, inside one
``numba.prange`` loop, so a batch runs on all cores and the result of a sample does
not depend on which other samples share the batch (bit for bit).

Method
------
* Dormand & Prince (1980) RK5(4)7M: seven stages, FSAL, the fifth-order solution is
  propagated and the embedded fourth-order one estimates the error.
* Error norm and step-size control as in scipy's ``RK45`` (Hairer, Norsett & Wanner,
  *Solving ODEs I*, sec. II.4): the RMS norm of ``err / (atol + rtol max(|y|, |y_new|))``;
  a step is accepted when the norm is below 1; new step ``h * factor`` with ``factor =
  0.9 norm^(-1/5)`` clipped to ``[0.2, 10]`` (no growth right after a rejection); the
  first step chosen as in Hairer-Norsett-Wanner II.4 (scipy's ``select_initial_step``);
  steps limited by ``max_step``; a step shorter than ten floating-point spacings of
  ``t`` is a failure.  For the same ``rtol``/``atol`` this takes the same steps as
  ``solve_ivp(method="RK45")`` up to rounding.
* Dense output: the fourth-order continuous extension of Dormand & Prince (1986) as
  given in Hairer-Norsett-Wanner II.6 (the ``dopri5`` coefficients), a quartic in the
  step fraction that matches ``y``, ``y'`` at both ends.  It fills the optional output
  grid and locates ground contact.
* Ground contact is a terminal event on the UAV mass-centre height (falling through
  zero, checked at the step ends as ``solve_ivp`` does), located inside the step by
  Brent's method on the dense output to about 1e-12 s; the state returned is the dense
  output at that time.

* Stop event (optional, one per call): a terminal event function of :data:`EVENT_NONE`
  .. :data:`EVENT_RELEASE` (:func:`event_value`: line stretch, level flight, release
  criteria) with a crossing direction, checked at the step ends and located like ground
  contact; the earlier of the two stops the sample.  These are the mission's events
  (``integrate/phases.py`` evaluates the same compiled function inside ``solve_ivp``).

Per-sample status (:data:`STATUS_NAMES`): 0 ground contact, 1 ``t_end`` reached, 2
failure, 3 ``max_steps`` (or ``max_nfev``) exceeded, 4 the release watch fired
(below), 5 the stop event fired.  A failure is a step-size underflow, a non-finite
initial derivative, or an accepted state that is non-finite or exceeds ``blowup``
(2e6, as ``solve.integrate``).  A trial step with a non-finite error is rejected with
the smallest factor, as scipy does, so a sample that stays NaN fails by underflow after
a few dozen cheap rejections; an exception inside a right-hand side (e.g. a singular
mass matrix) counts as NaN.  Only that sample stops.

Model dispatch
--------------
The right-hand side is chosen by an integer model id inside the compiled code
(:data:`MODEL_IDS`): the three descent models, the UAV's flight model after release
(``models/flight.py``) and the line-stretch model (``models/pack.py``), so every phase of
the mission runs here.  Passing the ``rhs`` dispatcher as a first-class function argument,
or closing over it in a per-model factory, compiles just as well but numba cannot
cache either (the cache key holds the dispatcher's identity, new in every process), so
every new process would pay the full compilation again; the id switch caches with
``cache=True`` and costs nothing measurable at run time.

Per-sample start and end times
    ``t0`` and ``t_end`` may be arrays, one value per sample (the Monte Carlo engine
    continues every sample from its own release or cut time), without an output grid
    or with an explicit absolute one (``t_grid``).

Release watch (optional)
    With ``release_watch`` (one row of :data:`WATCH_SIZE` thresholds per sample, in the
    order of the ``W_*`` constants) every output row is tested against the paper's
    release criteria (``|pitch - hanging| < pitch_max``, ``vx < vx_max``,
    ``|vz| <= vz_max``, ``dr_min <= descent_rate <= dr_max``, held for ``dwell``), on the
    UAV mass centre's ground velocity (relative to the air at the UAV with ``W_AIR``,
    ``release.velocity_frame = "air"``) and the Z-Y-X output pitch, as
    ``analysis/release.py`` evaluates them.  The first row at which they hold stops the
    sample with status 4: ``t_final`` is that row's time, ``y_final`` its state, and the
    rows up to it are filled.  The watch is only a stopping rule: every threshold is
    tightened by :data:`WATCH_MARGIN` (and the dwell lengthened by a relative 1e-9), so
    it fires at or after the row that ``analysis.release.find_release`` picks from the
    same rows, never before; the caller runs that detector on the rows.  The rows and the
    steps before the stop are those of the run without a watch, bit for bit.

The first call in a fresh environment compiles the integrator (tens of seconds); later
processes load it from numba's on-disk cache.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np

from airdropsim.models import flight, multibody, pack, pointmass, rigid
from airdropsim.models import layout as L
from airdropsim.models.params import pack_params
from airdropsim.models.system import Model, get_model, no_turbulence, wind_params
from airdropsim.physics.rotation import quat_to_dcm
from airdropsim.physics.wind import wind_at
from airdropsim.scenario.schema import Scenario

__all__ = [
    "MODEL_IDS",
    "STATUS_FAILED",
    "STATUS_GROUND",
    "STATUS_MAX_STEPS",
    "STATUS_NAMES",
    "STATUS_T_END",
    "STATUS_WATCH",
    "WATCH_SIZE",
    "BatchResult",
    "event_value",
    "integrate_batch",
    "level_event_params",
    "release_event_params",
    "integrate_scenarios",
    "uav_positions",
]

# --- model ids (compile-time constants of the dispatch switch) ---------------------
MULTIBODY = 0
RIGID = 1
POINTMASS = 2
FLIGHT = 3  # the UAV alone after release (models/flight.py)
PACK = 4  # line stretch: free UAV and trailing pack (models/pack.py)
MODEL_IDS = {
    "multibody": MULTIBODY,
    "rigid": RIGID,
    "pointmass": POINTMASS,
    "flight": FLIGHT,
    "pack": PACK,
}
#: State size and parameter-vector width of each model of the batch.
MODEL_SIZES = {
    "multibody": (L.MULTIBODY_STATE_SIZE, L.N_PARAMS),
    "rigid": (L.RIGID_STATE_SIZE, L.N_PARAMS),
    "pointmass": (L.POINTMASS_STATE_SIZE, L.N_PARAMS),
    "flight": (flight.FLIGHT_STATE_SIZE, flight.N_FLIGHT_PARAMS),
    "pack": (pack.PACK_STATE_SIZE, L.N_PARAMS),
}

# --- stop events (one per call, besides ground contact; module docstring) -------------
EVENT_NONE = 0
EVENT_LINE_STRETCH = 1  # pack.line_margin crosses zero (pack model)
EVENT_LEVEL = 2  # the level-flight margin crosses zero (flight model)
EVENT_RELEASE = 3  # the release-criteria margin crosses zero (descent models)
#: Per-sample event parameters (unused entries ignored): EVENT_LEVEL (level_gamma deg,
#: level_rate deg/s, t_engage s); EVENT_RELEASE (pitch_max deg, hanging pitch deg,
#: vx_max, vz_max, descent-rate min, max m/s, 1.0 for air-relative speeds), i.e. the
#: watch row without the dwell.
EVENT_SIZE = 7

# --- per-sample status codes ------------------------------------------------------
STATUS_GROUND = 0  # ground contact (terminal event)
STATUS_T_END = 1  # reached t_end in the air
STATUS_FAILED = 2  # step-size underflow, non-finite state or blow-up
STATUS_MAX_STEPS = 3  # max_steps accepted steps without finishing
STATUS_WATCH = 4  # the release watch fired on an output row
STATUS_EVENT = 5  # the stop event fired
STATUS_NAMES = {
    STATUS_GROUND: "ground",
    STATUS_T_END: "t_end",
    STATUS_FAILED: "failed",
    STATUS_MAX_STEPS: "max_steps",
    STATUS_WATCH: "watch",
    STATUS_EVENT: "event",
}

# --- release watch thresholds (one row per sample; see the module docstring) ---------
W_PITCH_MAX = 0  # |pitch - hanging pitch| < this, deg
W_HANGING = 1  # hanging pitch, deg
W_VX_MAX = 2  # along-track speed vx < this, m/s
W_VZ_MAX = 3  # |cross-track speed vz| <= this, m/s
W_DR_MIN = 4  # descent rate >= this, m/s
W_DR_MAX = 5  # descent rate <= this, m/s
W_DWELL = 6  # all criteria held this long, s
W_AIR = 7  # 1.0: the speeds relative to the air at the UAV (release.velocity_frame)
WATCH_SIZE = 8
#: every watch threshold is tightened by this (deg, m/s): the watch never fires early
WATCH_MARGIN = 1e-9

# --- flight monitors (one row per sample, ``monitor=True``, flight model only) --------
MON_MIN_HEIGHT = 0  # lowest UAV height, m
MON_MAX_LOAD = 1  # largest load factor along the body top axis, -
MON_MIN_LOAD = 2  # smallest load factor, -
MON_MAX_ALPHA = 3  # largest angle of attack, rad
MONITOR_SIZE = 4

#: A state magnitude above this is a blow-up (as ``solve.RUNAWAY_SPEED * 1e3``).
BLOWUP = 2.0e6

# --- Dormand-Prince RK5(4)7M tableau (Dormand & Prince 1980) -----------------------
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

#: absolute tolerance of the ground-contact time, s (Brent adds 2 eps |t|)
EVENT_XTOL = 1e-12
EVENT_MAX_ITER = 200


# ----------------------------------------------------------------------------------
# compiled kernels
# ----------------------------------------------------------------------------------
@numba.njit(cache=True, nogil=True)
def _rhs(model_id, t, y, p, wp, tt0, tdt, table, dydt):
    """``dydt = f(t, y)`` of model ``model_id``; NaN if the model raises."""
    try:
        if model_id == MULTIBODY:
            multibody.rhs(t, y, p, wp, tt0, tdt, table, dydt)
        elif model_id == RIGID:
            rigid.rhs(t, y, p, wp, tt0, tdt, table, dydt)
        elif model_id == FLIGHT:
            flight.rhs(t, y, p, wp, tt0, tdt, table, dydt)
        elif model_id == PACK:
            pack.rhs(t, y, p, wp, tt0, tdt, table, dydt)
        else:
            pointmass.rhs(t, y, p, wp, tt0, tdt, table, dydt)
    except Exception:  # e.g. a singular mass matrix: report it as a failed sample
        dydt[:] = np.nan


@numba.njit(cache=True, nogil=True)
def _uav_height(model_id, y, p, dcm):
    """Height of the UAV mass centre above ground (``system.uav_height``)."""
    if model_id == MULTIBODY:
        return y[L.S_R_UAV + 1]
    if model_id == POINTMASS:
        return y[L.M_R + 1]
    if model_id == FLIGHT:
        return y[flight.F_HEIGHT]
    quat_to_dcm(y[L.R_Q : L.R_Q + 4], dcm)
    return y[L.R_R_CM + 1] + p[L.P_RB_X_UAV] * dcm[1, 0]


@numba.njit(cache=True, nogil=True)
def _release_signals(model_id, t, y, p, wp, tt0, tdt, table, air, dcm):
    """``(vx, vy, vz, pitch)``: UAV velocity (m/s) and Z-Y-X pitch (rad).

    The ground velocity, or with ``air`` the velocity relative to the air at the UAV.
    """
    vx, vy, vz, pitch = _ground_signals(model_id, y, p, dcm)
    if air:
        wind = wind_at(t, _uav_height(model_id, y, p, dcm), wp, tt0, tdt, table)
        vx -= wind[0]
        vy -= wind[1]
        vz -= wind[2]
    return vx, vy, vz, pitch


@numba.njit(cache=True, nogil=True)
def _ground_signals(model_id, y, p, dcm):
    """``(vx, vy, vz, pitch)``: UAV ground velocity (m/s) and Z-Y-X pitch (rad)."""
    if model_id == POINTMASS:
        vx = y[L.M_V]
        vy = y[L.M_V + 1]
        vz = y[L.M_V + 2]
        pitch = math.atan2(vy, vx)  # the point mass points along its velocity
    else:
        if model_id == MULTIBODY:
            quat_to_dcm(y[L.S_Q_UAV : L.S_Q_UAV + 4], dcm)
            bx = y[L.S_V_UAV]
            by = y[L.S_V_UAV + 1]
            bz = y[L.S_V_UAV + 2]
        else:  # rigid: velocity of the UAV point, v + w x (x_uav, 0, 0)
            quat_to_dcm(y[L.R_Q : L.R_Q + 4], dcm)
            x_u = p[L.P_RB_X_UAV]
            bx = y[L.R_V]
            by = y[L.R_V + 1] + y[L.R_W + 2] * x_u
            bz = y[L.R_V + 2] - y[L.R_W + 1] * x_u
        vx = dcm[0, 0] * bx + dcm[0, 1] * by + dcm[0, 2] * bz
        vy = dcm[1, 0] * bx + dcm[1, 1] * by + dcm[1, 2] * bz
        vz = dcm[2, 0] * bx + dcm[2, 1] * by + dcm[2, 2] * bz
        pitch = math.atan2(dcm[1, 0], dcm[0, 0])
    return vx, vy, vz, pitch


@numba.njit(cache=True, nogil=True)
def _watch_holds(model_id, t, y, p, wp, tt0, tdt, table, watch, dcm):
    """Whether the (tightened) release criteria hold at state ``y`` (module docstring)."""
    air = watch[W_AIR] > 0.5
    vx, vy, vz, pitch = _release_signals(model_id, t, y, p, wp, tt0, tdt, table, air, dcm)
    deviation = math.degrees(pitch) - watch[W_HANGING]
    m = WATCH_MARGIN
    return (
        abs(deviation) < watch[W_PITCH_MAX] - m
        and vx < watch[W_VX_MAX] - m
        and abs(vz) <= watch[W_VZ_MAX] - m
        and -vy >= watch[W_DR_MIN] + m
        and -vy <= watch[W_DR_MAX] - m
    )


@numba.njit(cache=True, nogil=True)
def _release_margin(model_id, t, y, p, wp, tt0, tdt, table, ev, dcm):
    """Smallest margin of the release criteria (deg, m/s; >= 0 when all hold)."""
    air = ev[6] > 0.5
    vx, vy, vz, pitch = _release_signals(model_id, t, y, p, wp, tt0, tdt, table, air, dcm)
    return min(
        ev[0] - abs(math.degrees(pitch) - ev[1]),
        ev[2] - vx,
        ev[3] - abs(vz),
        -vy - ev[4],
        ev[5] + vy,
    )


@numba.njit(cache=True, nogil=True)
def event_value(event_id, model_id, t, y, p, wp, tt0, tdt, table, ev, dcm):
    """Value of stop event ``event_id`` at ``(t, y)``; ``dcm`` is (3, 3) scratch.

    ``EVENT_RELEASE``: the smallest margin of the release criteria of descent model
    ``model_id`` (as ``analysis/release.py``: deg and m/s, >= 0 when all hold), with
    ``ev`` = (pitch_max, hanging pitch, vx_max, vz_max, descent_rate_min,
    descent_rate_max, air) -- ``air`` 1.0: speeds relative to the air at the UAV.
    ``EVENT_LINE_STRETCH``: ``pack.line_margin`` (m).
    ``EVENT_LEVEL``: the level-flight margin ``min(level_gamma - |gamma|,
    level_rate - |q|, t - t_engage)`` of the flight model (deg, deg/s, s; >= 0 when
    level), with ``ev = (level_gamma, level_rate,
    t_engage)`` and ``gamma`` the air-relative flight-path angle at the UAV's height.
    """
    if event_id == EVENT_LINE_STRETCH:
        return pack.line_margin(y, p, dcm)
    if event_id == EVENT_RELEASE:
        return _release_margin(model_id, t, y, p, wp, tt0, tdt, table, ev, dcm)
    fq = flight.F_Q
    fv = flight.F_V
    quat_to_dcm(y[fq : fq + 4], dcm)
    wind = wind_at(t, y[flight.F_HEIGHT], wp, tt0, tdt, table)
    vx = dcm[0, 0] * y[fv] + dcm[0, 1] * y[fv + 1] + dcm[0, 2] * y[fv + 2] - wind[0]
    vy = dcm[1, 0] * y[fv] + dcm[1, 1] * y[fv + 1] + dcm[1, 2] * y[fv + 2] - wind[1]
    vz = dcm[2, 0] * y[fv] + dcm[2, 1] * y[fv + 1] + dcm[2, 2] * y[fv + 2] - wind[2]
    speed = math.sqrt(vx * vx + vy * vy + vz * vz)
    sin_gamma = max(-1.0, min(1.0, vy / speed))
    gamma = math.degrees(math.asin(sin_gamma))
    q = math.degrees(y[flight.F_W + 2])
    return min(ev[0] - abs(gamma), ev[1] - abs(q), t - ev[2])


@numba.njit(cache=True, nogil=True)
def _monitor(t, y, dydt, p, wp, tt0, tdt, table, mon, dcm):
    """Update the flight monitors with the state ``y`` and its derivative ``dydt``.

    Load factor ``n = (a - g) . b_y / g`` of the mass centre (``a = dv/dt + w x v`` in
    body axes), the aerodynamic and thrust force along the top axis over the weight, as
    ``models/flight.py``'s ``load_factor`` diagnostic; angle of attack ``atan2(-v_y,
    v_x)`` of the air-relative body velocity, as ``physics.uav_flight.air_angles``.
    """
    fq = flight.F_Q
    fv = flight.F_V
    fw = flight.F_W
    quat_to_dcm(y[fq : fq + 4], dcm)
    h = y[flight.F_HEIGHT]
    g = p[flight.FP_GRAVITY]
    vx = y[fv]
    vy = y[fv + 1]
    vz = y[fv + 2]
    a_y = dydt[fv + 1] + y[fw + 2] * vx - y[fw] * vz
    n = (a_y + g * dcm[1, 1]) / g
    wind = wind_at(t, h, wp, tt0, tdt, table)
    rx = vx - (dcm[0, 0] * wind[0] + dcm[1, 0] * wind[1] + dcm[2, 0] * wind[2])
    ry = vy - (dcm[0, 1] * wind[0] + dcm[1, 1] * wind[1] + dcm[2, 1] * wind[2])
    alpha = math.atan2(-ry, rx)
    mon[MON_MIN_HEIGHT] = min(mon[MON_MIN_HEIGHT], h)
    mon[MON_MAX_LOAD] = max(mon[MON_MAX_LOAD], n)
    mon[MON_MIN_LOAD] = min(mon[MON_MIN_LOAD], n)
    mon[MON_MAX_ALPHA] = max(mon[MON_MAX_ALPHA], alpha)


@numba.njit(cache=True, nogil=True)
def _crossed(g_old, g_new, direction):
    """A zero crossing between the step ends in ``direction`` (as ``solve_ivp``)."""
    up = g_old <= 0.0 and g_new >= 0.0
    down = g_old >= 0.0 and g_new <= 0.0
    if direction > 0:
        return up
    if direction < 0:
        return down
    return up or down


@numba.njit(cache=True, nogil=True)
def _rms(x_sq_sum, n):
    return math.sqrt(x_sq_sum / n)


@numba.njit(cache=True, nogil=True)
def _initial_step(model_id, t0, y0, f0, p, wp, tt0, tdt, table, t_end, max_step, rtol, atol, work):
    """First step size (Hairer-Norsett-Wanner II.4, as scipy's ``select_initial_step``).

    Uses one extra right-hand-side evaluation; ``work`` is (2, n) scratch.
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
    y1 = work[0]
    f1 = work[1]
    for i in range(n):
        y1[i] = y0[i] + h0 * f0[i]
    _rhs(model_id, t0 + h0, y1, p, wp, tt0, tdt, table, f1)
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
def _dense_coefficients(y, y_new, k, h, r):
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
def _dense_eval(y, r, theta, out):
    """State at fraction ``theta`` of the step from the dense-output coefficients."""
    s = 1.0 - theta
    for i in range(y.shape[0]):
        out[i] = y[i] + theta * (r[0, i] + s * (r[1, i] + theta * (r[2, i] + s * r[3, i])))


@numba.njit(cache=True, nogil=True)
def _value_at(event_id, model_id, t, t_old, h, y, r, p, wp, tt0, tdt, table, ev, ybuf, dcm):
    """UAV height (``event_id`` 0) or stop-event value on the step's dense output."""
    _dense_eval(y, r, (t - t_old) / h, ybuf)
    if event_id == EVENT_NONE:
        return _uav_height(model_id, ybuf, p, dcm)
    return event_value(event_id, model_id, t, ybuf, p, wp, tt0, tdt, table, ev, dcm)


@numba.njit(cache=True, nogil=True)
def _locate(
    event_id, model_id, t_old, t_new, g_old, g_new, h, y, r, p, wp, tt0, tdt, table, ev, ybuf, dcm
):
    """Time of the zero of the UAV height (``event_id`` 0) or of the stop event inside the
    step, by Brent's method (1973).  The bracket is ``[t_old, t_new]``, signs opposite.
    """
    a = t_old
    b = t_new
    fa = g_old
    fb = g_new
    if fa == 0.0:
        return a
    if fb == 0.0:
        return b
    c = a
    fc = fa
    d = b - a
    e = d
    eps = np.finfo(np.float64).eps
    for _ in range(EVENT_MAX_ITER):
        if (fb > 0.0 and fc > 0.0) or (fb < 0.0 and fc < 0.0):
            # keep the root between b (best estimate) and c
            c = a
            fc = fa
            d = b - a
            e = d
        if abs(fc) < abs(fb):
            a = b
            b = c
            c = a
            fa = fb
            fb = fc
            fc = fa
        tol = 2.0 * eps * abs(b) + 0.5 * EVENT_XTOL
        m = 0.5 * (c - b)
        if abs(m) <= tol or fb == 0.0:
            return b
        if abs(e) >= tol and abs(fa) > abs(fb):
            s = fb / fa
            if a == c:  # secant
                pp = 2.0 * m * s
                qq = 1.0 - s
            else:  # inverse quadratic interpolation
                qq = fa / fc
                rr = fb / fc
                pp = s * (2.0 * m * qq * (qq - rr) - (b - a) * (rr - 1.0))
                qq = (qq - 1.0) * (rr - 1.0) * (s - 1.0)
            if pp > 0.0:
                qq = -qq
            else:
                pp = -pp
            if 2.0 * pp < min(3.0 * m * qq - abs(tol * qq), abs(e * qq)):
                e = d
                d = pp / qq
            else:  # interpolation rejected: bisect
                d = m
                e = m
        else:
            d = m
            e = m
        a = b
        fa = fb
        if abs(d) > tol:
            b += d
        else:
            b += tol if m > 0.0 else -tol
        fb = _value_at(event_id, model_id, b, t_old, h, y, r, p, wp, tt0, tdt, table, ev, ybuf, dcm)
    return b


@numba.njit(cache=True, nogil=True)
def _all_finite_below(y, limit):
    for i in range(y.shape[0]):
        if not (abs(y[i]) <= limit):  # also catches NaN
            return False
    return True


@numba.njit(cache=True, nogil=True)
def _integrate_one(
    model_id,
    y0,
    p,
    wp,
    tt0,
    tdt,
    table,
    t0,
    t_end,
    rtol,
    atol,
    max_step,
    max_steps,
    max_nfev,
    blowup,
    t_grid,
    y_grid,
    y_final,
    watch,
    event_id,
    event_dir,
    ev,
    row_start,
    row_stop,
    mon,
):
    """Integrate one sample; fill ``y_final`` and the rows of ``y_grid`` it reaches.

    ``watch`` holds the release-watch thresholds (``WATCH_SIZE``), or is empty;
    ``event_id``/``event_dir``/``ev`` the stop event, its direction and parameters.
    The sample's output rows are ``row_start .. row_stop - 1`` of the grid.  Returns
    ``(t_final, status, nfev, n_steps, n_rejected, n_grid)`` where ``n_grid`` is the
    index past the last output row filled.  A non-empty ``mon`` (``MONITOR_SIZE``) is
    updated by the flight monitors at the start, every accepted step end and the stop.
    """
    n = y0.shape[0]
    monitor_on = mon.shape[0] >= MONITOR_SIZE and model_id == FLIGHT
    n_out = row_stop
    k = np.empty((7, n))
    y = y0.copy()
    y_new = np.empty(n)
    ytmp = np.empty(n)
    r = np.empty((4, n))
    work = np.empty((2, n))
    dcm = np.empty((3, 3))
    k1 = k[0]
    k2 = k[1]
    k3 = k[2]
    k4 = k[3]
    k5 = k[4]
    k6 = k[5]
    k7 = k[6]

    t = t0
    nfev = 0
    n_steps = 0
    n_rejected = 0
    i_grid = row_start
    y_final[:] = y
    watch_on = watch.shape[0] >= WATCH_SIZE
    run_open = False  # the watch's current run of rows meeting all criteria
    run_start = t0
    dwell_needed = 0.0
    if watch_on and watch[W_DWELL] > 0.0:
        dwell_needed = watch[W_DWELL] + 1e-9 * max(1.0, watch[W_DWELL])
    if i_grid < n_out and t_grid[i_grid] == t0:
        y_grid[i_grid, :] = y
        i_grid += 1
        if watch_on and _watch_holds(model_id, t, y, p, wp, tt0, tdt, table, watch, dcm):
            run_open = True
            run_start = t0
            if dwell_needed == 0.0:
                return t, STATUS_WATCH, nfev, n_steps, n_rejected, i_grid

    _rhs(model_id, t, y, p, wp, tt0, tdt, table, k1)
    nfev += 1
    if not (_all_finite_below(y, blowup) and _all_finite_below(k1, np.inf)):
        return t, STATUS_FAILED, nfev, n_steps, n_rejected, i_grid
    if monitor_on:
        _monitor(t, y, k1, p, wp, tt0, tdt, table, mon, dcm)
    h_abs = _initial_step(
        model_id, t, y, k1, p, wp, tt0, tdt, table, t_end, max_step, rtol, atol, work
    )
    nfev += 1
    if not (h_abs > 0.0):  # NaN initial step: the second evaluation was non-finite
        return t, STATUS_FAILED, nfev, n_steps, n_rejected, i_grid
    g_old = _uav_height(model_id, y, p, dcm)
    e_old = 0.0
    if event_id != EVENT_NONE:
        e_old = event_value(event_id, model_id, t, y, p, wp, tt0, tdt, table, ev, dcm)

    while True:
        if t >= t_end:
            y_final[:] = y
            return t, STATUS_T_END, nfev, n_steps, n_rejected, i_grid
        if n_steps >= max_steps or nfev >= max_nfev:
            y_final[:] = y
            return t, STATUS_MAX_STEPS, nfev, n_steps, n_rejected, i_grid
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        if h_abs > max_step:
            h_abs = max_step
        elif h_abs < min_step:
            h_abs = min_step

        # --- one accepted step (after any number of rejections) --------------------
        rejected = False
        while True:
            if h_abs < min_step:
                y_final[:] = y
                return t, STATUS_FAILED, nfev, n_steps, n_rejected, i_grid
            t_new = t + h_abs
            if t_new > t_end:
                t_new = t_end
            h = t_new - t
            h_abs = abs(h)

            for i in range(n):
                ytmp[i] = y[i] + h * (A21 * k1[i])
            _rhs(model_id, t + C2 * h, ytmp, p, wp, tt0, tdt, table, k2)
            for i in range(n):
                ytmp[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i])
            _rhs(model_id, t + C3 * h, ytmp, p, wp, tt0, tdt, table, k3)
            for i in range(n):
                ytmp[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i])
            _rhs(model_id, t + C4 * h, ytmp, p, wp, tt0, tdt, table, k4)
            for i in range(n):
                ytmp[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i])
            _rhs(model_id, t + C5 * h, ytmp, p, wp, tt0, tdt, table, k5)
            for i in range(n):
                ytmp[i] = y[i] + h * (
                    A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]
                )
            _rhs(model_id, t + h, ytmp, p, wp, tt0, tdt, table, k6)
            for i in range(n):
                y_new[i] = y[i] + h * (
                    B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i]
                )
            _rhs(model_id, t + h, y_new, p, wp, tt0, tdt, table, k7)
            nfev += 6

            s = 0.0
            for i in range(n):
                err = h * (
                    E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]
                )
                sc = atol + rtol * max(abs(y[i]), abs(y_new[i]))
                s += (err / sc) ** 2
            error_norm = _rms(s, n)

            if error_norm < 1.0:
                if error_norm == 0.0:
                    factor = MAX_FACTOR
                else:
                    factor = min(MAX_FACTOR, SAFETY * error_norm**ERROR_EXPONENT)
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                break
            # rejected (a NaN norm is a rejection too, with the smallest factor)
            factor = SAFETY * error_norm**ERROR_EXPONENT
            if not (factor > MIN_FACTOR):
                factor = MIN_FACTOR
            h_abs *= factor
            rejected = True
            n_rejected += 1

        n_steps += 1
        if not _all_finite_below(y_new, blowup):
            y_final[:] = y_new
            return t_new, STATUS_FAILED, nfev, n_steps, n_rejected, i_grid

        # --- ground contact: falling through zero between the step ends -------------
        g_new = _uav_height(model_id, y_new, p, dcm)
        ground = g_old >= 0.0 and g_new <= 0.0
        fired = False
        e_new = 0.0
        if event_id != EVENT_NONE:
            e_new = event_value(event_id, model_id, t_new, y_new, p, wp, tt0, tdt, table, ev, dcm)
            fired = _crossed(e_old, e_new, event_dir)
        last = t_new >= t_end  # (any grid point left then is past t_end by rounding)
        if ground or fired or (i_grid < n_out and (t_grid[i_grid] <= t_new or last)):
            _dense_coefficients(y, y_new, k, h, r)
        t_stop = t_new
        if ground:
            t_stop = _locate(
                EVENT_NONE, model_id, t, t_new, g_old, g_new, h, y, r, p, wp, tt0, tdt,
                table, ev, ytmp, dcm,
            )  # fmt: skip
        if fired:
            t_event = _locate(
                event_id, model_id, t, t_new, e_old, e_new, h, y, r, p, wp, tt0, tdt,
                table, ev, ytmp, dcm,
            )  # fmt: skip
            if ground and t_stop <= t_event:
                fired = False  # the ground comes first
            else:
                ground = False
                t_stop = t_event
        stopped = ground or fired
        # --- output rows inside (t, t_stop] -----------------------------------------
        while i_grid < n_out and (t_grid[i_grid] <= t_stop or (last and not stopped)):
            theta = (t_grid[i_grid] - t) / h
            if theta > 1.0:  # a last grid point past t_end by rounding
                theta = 1.0
            _dense_eval(y, r, theta, y_grid[i_grid])
            i_grid += 1
            if watch_on:
                t_row = t_grid[i_grid - 1]
                yr = y_grid[i_grid - 1]
                if _watch_holds(model_id, t_row, yr, p, wp, tt0, tdt, table, watch, dcm):
                    if not run_open:
                        run_open = True
                        run_start = t_row
                    if t_row - run_start >= dwell_needed:
                        y_final[:] = y_grid[i_grid - 1]
                        return t_row, STATUS_WATCH, nfev, n_steps, n_rejected, i_grid
                else:
                    run_open = False
        if stopped:
            _dense_eval(y, r, (t_stop - t) / h, y_final)
            code = STATUS_GROUND if ground else STATUS_EVENT
            if monitor_on:  # the stop point inside the step (one more evaluation)
                _rhs(model_id, t_stop, y_final, p, wp, tt0, tdt, table, ytmp)
                nfev += 1
                _monitor(t_stop, y_final, ytmp, p, wp, tt0, tdt, table, mon, dcm)
            return t_stop, code, nfev, n_steps, n_rejected, i_grid
        if monitor_on:
            _monitor(t_new, y_new, k7, p, wp, tt0, tdt, table, mon, dcm)

        t = t_new
        g_old = g_new
        e_old = e_new
        y[:] = y_new
        k1[:] = k7  # first same as last


@numba.njit(cache=True, nogil=True)
def _run_sample(
    j,
    model_id,
    y0s,
    params,
    wps,
    tt0,
    tdt,
    table,
    t0s,
    t_ends,
    rtol,
    atol,
    max_step,
    max_steps,
    max_nfevs,
    blowup,
    t_grid,
    y_grid,
    t_final,
    y_final,
    status,
    nfev,
    n_steps,
    n_rejected,
    n_grid,
    watches,
    event_id,
    event_dir,
    evs,
    row_starts,
    row_stops,
    monitors,
):
    """Sample ``j`` of a batch, on private copies of its inputs."""
    res = _integrate_one(
        model_id,
        y0s[j].copy(),
        params[j].copy(),
        wps[j].copy(),
        tt0,
        tdt,
        table,
        t0s[j],
        t_ends[j],
        rtol,
        atol,
        max_step,
        max_steps,
        max_nfevs[j],
        blowup,
        t_grid,
        y_grid[j],
        y_final[j],
        watches[j],
        event_id,
        event_dir,
        evs[j],
        row_starts[j],
        row_stops[j],
        monitors[j],
    )
    t_final[j] = res[0]
    status[j] = res[1]
    nfev[j] = res[2]
    n_steps[j] = res[3]
    n_rejected[j] = res[4]
    n_grid[j] = res[5]


@numba.njit(cache=True, nogil=True, parallel=True)
def _integrate_parallel(
    model_id,
    y0s,
    params,
    wps,
    tt0,
    tdt,
    table,
    t0s,
    t_ends,
    rtol,
    atol,
    max_step,
    max_steps,
    max_nfevs,
    blowup,
    t_grid,
    y_grid,
    t_final,
    y_final,
    status,
    nfev,
    n_steps,
    n_rejected,
    n_grid,
    watches,
    event_id,
    event_dir,
    evs,
    row_starts,
    row_stops,
    monitors,
):
    for j in numba.prange(y0s.shape[0]):
        _run_sample(
            j,
            model_id,
            y0s,
            params,
            wps,
            tt0,
            tdt,
            table,
            t0s,
            t_ends,
            rtol,
            atol,
            max_step,
            max_steps,
            max_nfevs,
            blowup,
            t_grid,
            y_grid,
            t_final,
            y_final,
            status,
            nfev,
            n_steps,
            n_rejected,
            n_grid,
            watches,
            event_id,
            event_dir,
            evs,
            row_starts,
            row_stops,
            monitors,
        )


@numba.njit(cache=True, nogil=True)
def _integrate_serial(
    model_id,
    y0s,
    params,
    wps,
    tt0,
    tdt,
    table,
    t0s,
    t_ends,
    rtol,
    atol,
    max_step,
    max_steps,
    max_nfevs,
    blowup,
    t_grid,
    y_grid,
    t_final,
    y_final,
    status,
    nfev,
    n_steps,
    n_rejected,
    n_grid,
    watches,
    event_id,
    event_dir,
    evs,
    row_starts,
    row_stops,
    monitors,
):
    for j in range(y0s.shape[0]):
        _run_sample(
            j,
            model_id,
            y0s,
            params,
            wps,
            tt0,
            tdt,
            table,
            t0s,
            t_ends,
            rtol,
            atol,
            max_step,
            max_steps,
            max_nfevs,
            blowup,
            t_grid,
            y_grid,
            t_final,
            y_final,
            status,
            nfev,
            n_steps,
            n_rejected,
            n_grid,
            watches,
            event_id,
            event_dir,
            evs,
            row_starts,
            row_stops,
            monitors,
        )


# ----------------------------------------------------------------------------------
# Python API
# ----------------------------------------------------------------------------------
@dataclass
class BatchResult:
    """Per-sample results of :func:`integrate_batch` (``n`` samples, ``m`` states).

    ``y_out[j, i]`` is sample ``j`` at ``t_out[i]``; rows after its ground contact (or
    failure) are NaN, ``n_out[j]`` is the index past the last row it filled (the number
    of rows it filled when the samples share a start time; :meth:`rows` gives them).
    Without an output grid ``t_out`` is empty and ``y_out`` has shape (n, 0, m).
    """

    model: str
    t_final: np.ndarray  # (n,) time of ground contact / t_end / failure
    y_final: np.ndarray  # (n, m) state at t_final
    status: np.ndarray  # (n,) STATUS_* codes
    nfev: np.ndarray  # (n,) right-hand-side evaluations
    n_steps: np.ndarray  # (n,) accepted steps
    n_rejected: np.ndarray  # (n,) rejected steps
    t_out: np.ndarray  # (k,) output grid
    y_out: np.ndarray  # (n, k, m) states on the grid
    n_out: np.ndarray  # (n,) index past the last grid row filled
    wall_time: float  # s, the compiled call only
    row_start: np.ndarray | None = None  # (n,) first grid row of each sample
    monitors: np.ndarray | None = None  # (n, MONITOR_SIZE) flight monitors, or (n, 0)

    def rows(self, j: int) -> tuple[np.ndarray, np.ndarray]:
        """``(t, y)`` of the output rows sample ``j`` filled."""
        i0 = 0 if self.row_start is None else int(self.row_start[j])
        i1 = int(self.n_out[j])
        return self.t_out[i0:i1], self.y_out[j, i0:i1]

    @property
    def n_samples(self) -> int:
        return int(self.status.shape[0])

    @property
    def ok(self) -> np.ndarray:
        """Samples that reached the ground or ``t_end``."""
        return (self.status == STATUS_GROUND) | (self.status == STATUS_T_END)

    def status_name(self, j: int) -> str:
        return STATUS_NAMES[int(self.status[j])]


def release_event_params(scenario: Scenario) -> np.ndarray:
    """``EVENT_RELEASE`` parameters of the scenario's ``[release]`` criteria."""
    r = scenario.release
    ev = np.zeros(EVENT_SIZE)
    ev[:7] = (
        r.pitch_max,
        r.hanging_pitch,
        r.along_track_speed_max,
        r.cross_track_speed_max,
        r.descent_rate_min,
        r.descent_rate_max,
        1.0 if r.velocity_frame == "air" else 0.0,
    )
    return ev


def level_event_params(level_gamma: float, level_rate: float, t_engage: float) -> np.ndarray:
    """``EVENT_LEVEL`` parameters (deg, deg/s, s)."""
    ev = np.zeros(EVENT_SIZE)
    ev[:3] = (level_gamma, level_rate, t_engage)
    return ev


def _per_sample(a: np.ndarray, n: int, width: int, what: str) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=np.float64)
    if a.ndim == 1:
        a = np.broadcast_to(a, (n, a.shape[0])).copy()
    if a.shape != (n, width):
        raise ValueError(f"{what}: expected shape ({n}, {width}) or ({width},), got {a.shape}")
    return a


def integrate_batch(
    model_name: str,
    y0s: np.ndarray,
    params: np.ndarray,
    wind_p: np.ndarray,
    t0: float | np.ndarray = 0.0,
    t_end: float | np.ndarray = 60.0,
    rtol: float = 1e-6,
    atol: float = 1e-6,
    max_step: float = 1.0,
    turbulence: tuple[float, float, np.ndarray] | None = None,
    output_dt: float | None = None,
    *,
    max_steps: int = 100_000,
    max_nfev: int | np.ndarray | None = None,
    blowup: float = BLOWUP,
    threads: int | None = None,
    release_watch: np.ndarray | None = None,
    fill_nan: bool = True,
    t_grid: np.ndarray | None = None,
    event: int = EVENT_NONE,
    event_direction: int = 1,
    event_params: np.ndarray | None = None,
    monitor: bool = False,
) -> BatchResult:
    """Integrate ``n`` independent samples of one model from ``t0`` to ground or ``t_end``.

    Parameters
    ----------
    model_name
        ``"multibody"``, ``"rigid"``, ``"pointmass"``, ``"flight"`` (the UAV after
        release, ``models/flight.py``) or ``"pack"`` (line stretch, ``models/pack.py``).
    y0s, params, wind_p
        Initial states (n, state), parameter vectors (n, width of
        :data:`MODEL_SIZES`: ``layout.N_PARAMS``, or ``flight.N_FLIGHT_PARAMS``) and wind
        vectors (n, ``wind.N_WIND_PARAMS``); a 1-D ``params``/``wind_p`` is shared.
    t0, t_end
        Start and (absolute) end time, s: scalars, or (without ``output_dt``) arrays of
        one value per sample.
    rtol, atol, max_step
        As ``solve_ivp``: scalar tolerances and the largest step, s.
    turbulence
        ``(t0, dt, table)`` shared by all samples; ``None``: ``system.no_turbulence()``.
    output_dt
        Spacing of an output grid ``t0 + output_dt * i`` up to ``t_end`` (as
        ``solve.integrate``), filled by dense output; ``None``: no grid.
    max_steps
        Accepted steps per sample before it stops with ``STATUS_MAX_STEPS``.
    max_nfev
        Right-hand-side evaluations per sample (a scalar or one per sample; default no
        limit) after which it stops with ``STATUS_MAX_STEPS`` at the next step end.
    blowup
        A state magnitude above this (or a non-finite state) is ``STATUS_FAILED``.
    threads
        Threads for the ``prange`` loop (default: numba's, i.e. all cores).
    release_watch
        Release-watch thresholds, (n, ``WATCH_SIZE``) or (``WATCH_SIZE``,) shared, in the
        order of the ``W_*`` constants; needs ``output_dt``.  A sample stops with
        ``STATUS_WATCH`` at the first output row meeting them (module docstring).
    fill_nan
        Fill the output rows a sample does not reach with NaN (default).  ``False``
        leaves them undefined and saves writing the whole grid, for callers that read
        only the rows each sample filled.
    t_grid
        An explicit, increasing output grid of absolute times (instead of
        ``output_dt``), allowed with per-sample ``t0``/``t_end``: sample ``j`` fills the
        grid points in ``[t0[j], t_end[j]]`` (its first row index is
        :attr:`BatchResult.row_start`, ``n_out[j]`` the index past its last row).
    event, event_direction, event_params
        A terminal stop event besides ground contact (``EVENT_*``; :func:`event_value`),
        the direction of its zero crossing (+1 up, -1 down, 0 both, as ``solve_ivp``)
        and its parameters, (n, ``EVENT_SIZE``) or shared (``EVENT_SIZE``,).  It is
        checked at the step ends and located by Brent's method on the dense output,
        as ground contact; a sample it stops has status ``STATUS_EVENT``.
    monitor
        Flight model only: track the lowest height, the extreme load factors and the
        largest angle of attack over the start, every accepted step end and the stop
        (:attr:`BatchResult.monitors`, columns ``MON_*``).  Step ends sample the
        trajectory at the step size; a peak between two steps is missed.

    The first call in a fresh environment compiles the integrator (tens of seconds; then
    cached on disk by numba).  Samples never interact: sample ``j`` gives the same bits
    whatever the rest of the batch.
    """
    if model_name not in MODEL_SIZES:
        get_model(model_name)  # raises system.ModelError (a ValueError) naming the choices
    state_size, n_params = MODEL_SIZES[model_name]
    y0s = np.ascontiguousarray(y0s, dtype=np.float64)
    if y0s.ndim != 2 or y0s.shape[1] != state_size:
        raise ValueError(f"y0s: expected shape (n, {state_size}), got {y0s.shape}")
    n = y0s.shape[0]
    params = _per_sample(params, n, n_params, "params")
    wind_p = _per_sample(wind_p, n, np.shape(wind_p)[-1], "wind_p")
    tt0, tdt, table = no_turbulence() if turbulence is None else turbulence
    table = np.ascontiguousarray(table, dtype=np.float64)
    per_sample_times = np.ndim(t0) > 0 or np.ndim(t_end) > 0
    t0s = np.ascontiguousarray(np.broadcast_to(np.asarray(t0, dtype=np.float64), (n,)))
    t_ends = np.ascontiguousarray(np.broadcast_to(np.asarray(t_end, dtype=np.float64), (n,)))
    if not np.all(t_ends > t0s):
        raise ValueError("t_end must be greater than t0")
    if output_dt is not None and t_grid is not None:
        raise ValueError("give output_dt or t_grid, not both")
    if output_dt is not None:
        if per_sample_times:
            raise ValueError("an output grid needs one scalar t0 and t_end for the batch")
        if not output_dt > 0:
            raise ValueError("output_dt must be positive")
        n_out = int(math.floor((t_end - t0) / output_dt + 1e-9)) + 1
        t_grid = t0 + output_dt * np.arange(n_out)
        row_starts = np.zeros(n, dtype=np.int64)
        row_stops = np.full(n, n_out, dtype=np.int64)
    elif t_grid is not None:
        t_grid = np.ascontiguousarray(t_grid, dtype=np.float64)
        if t_grid.ndim != 1 or not np.all(np.diff(t_grid) > 0):
            raise ValueError("t_grid must be a 1-D increasing array of times")
        row_starts = np.searchsorted(t_grid, t0s, side="left").astype(np.int64)
        row_stops = np.searchsorted(t_grid, t_ends, side="right").astype(np.int64)
    else:
        t_grid = np.empty(0)
        row_starts = np.zeros(n, dtype=np.int64)
        row_stops = np.zeros(n, dtype=np.int64)
    if release_watch is None:
        watches = np.empty((n, 0))
    else:
        if t_grid.shape[0] == 0:
            raise ValueError("the release watch tests output rows: it needs output_dt or t_grid")
        watches = _per_sample(release_watch, n, WATCH_SIZE, "release_watch")
    if event not in (EVENT_NONE, EVENT_LINE_STRETCH, EVENT_LEVEL, EVENT_RELEASE):
        raise ValueError(f"unknown stop event {event!r}")
    wanted = {EVENT_LINE_STRETCH: ("pack",), EVENT_LEVEL: ("flight",)}.get(event)
    if event == EVENT_RELEASE:
        wanted = ("multibody", "rigid", "pointmass")
    if wanted is not None and model_name not in wanted:
        raise ValueError(f"stop event {event} is not defined for the {model_name} model")
    if event_params is None:
        evs = np.zeros((n, EVENT_SIZE))
    else:
        evs = _per_sample(event_params, n, EVENT_SIZE, "event_params")
    if monitor and model_name != "flight":
        raise ValueError("the monitors are the flight model's")
    if monitor:
        monitors = np.empty((n, MONITOR_SIZE))
        monitors[:, [MON_MIN_HEIGHT, MON_MIN_LOAD]] = np.inf
        monitors[:, [MON_MAX_LOAD, MON_MAX_ALPHA]] = -np.inf
    else:
        monitors = np.empty((n, 0))
    shape = (n, t_grid.shape[0], state_size)
    y_grid = np.full(shape, np.nan) if fill_nan else np.empty(shape)
    t_final = np.empty(n)
    y_final = np.empty((n, state_size))
    status = np.empty(n, dtype=np.int64)
    nfev = np.empty(n, dtype=np.int64)
    big = np.iinfo(np.int64).max
    max_nfevs = np.ascontiguousarray(
        np.broadcast_to(np.asarray(big if max_nfev is None else max_nfev, dtype=np.int64), (n,))
    )
    n_steps = np.empty(n, dtype=np.int64)
    n_rejected = np.empty(n, dtype=np.int64)
    n_grid = np.empty(n, dtype=np.int64)

    # one sample (or one thread): skip the thread pool, whose wake-up costs
    # milliseconds on a loaded machine; the per-sample code is the same either way
    kernel = _integrate_serial if n == 1 or threads == 1 else _integrate_parallel
    previous = numba.get_num_threads()
    if threads is not None and threads > 1:
        numba.set_num_threads(int(threads))
    try:
        start = time.perf_counter()
        # chunks of one sample balance the load: samples differ in cost
        with numba.parallel_chunksize(1):
            kernel(
                MODEL_IDS[model_name],
                y0s,
                params,
                wind_p,
                float(tt0),
                float(tdt),
                table,
                t0s,
                t_ends,
                float(rtol),
                float(atol),
                float(max_step),
                int(max_steps),
                max_nfevs,
                float(blowup),
                t_grid,
                y_grid,
                t_final,
                y_final,
                status,
                nfev,
                n_steps,
                n_rejected,
                n_grid,
                watches,
                int(event),
                int(event_direction),
                evs,
                row_starts,
                row_stops,
                monitors,
            )
        wall = time.perf_counter() - start
    finally:
        numba.set_num_threads(previous)
    return BatchResult(
        model_name,
        t_final,
        y_final,
        status,
        nfev,
        n_steps,
        n_rejected,
        t_grid,
        y_grid,
        n_grid,
        wall,
        row_starts,
        monitors,
    )


def integrate_scenarios(
    scenarios: Sequence[Scenario],
    model: str | Model = "multibody",
    *,
    output: bool = False,
    turbulence: tuple[float, float, np.ndarray] | None = None,
    max_steps: int = 100_000,
    threads: int | None = None,
) -> BatchResult:
    """Integrate one sample per scenario (from t = 0), like ``solve.integrate`` each.

    The scenarios may differ in anything but their ``integrator`` settings (one
    ``rtol``/``atol``/``max_step``/``t_end`` for the batch; method RK45).  With
    ``output=True`` the states on the scenarios' ``output_dt`` grid are kept.  The
    first call compiles (see :func:`integrate_batch`).
    """
    m = get_model(model) if isinstance(model, str) else model
    if not scenarios:
        raise ValueError("no scenarios")
    ig = scenarios[0].integrator
    for s in scenarios[1:]:
        if s.integrator != ig:
            raise ValueError("all scenarios of a batch need the same integrator settings")
    if ig.method != "RK45":
        raise ValueError(f"the batch integrator is RK45 only (scenario asks {ig.method})")
    params = np.stack([pack_params(s) for s in scenarios])
    wind = np.stack([wind_params(s) for s in scenarios])
    y0s = np.stack([m.initial_state(s, p) for s, p in zip(scenarios, params, strict=True)])
    return integrate_batch(
        m.name,
        y0s,
        params,
        wind,
        0.0,
        ig.t_end,
        ig.rtol,
        ig.atol,
        ig.max_step,
        turbulence,
        ig.output_dt if output else None,
        max_steps=max_steps,
        threads=threads,
    )


def uav_positions(model_name: str, y: np.ndarray, params: np.ndarray) -> np.ndarray:
    """Ground-frame UAV mass-centre positions (n, 3) of one state per sample.

    ``y`` (n, state) e.g. :attr:`BatchResult.y_final` (the impact points), ``params``
    (n, ``N_PARAMS``) or one shared vector.
    """
    m = get_model(model_name)
    y = np.atleast_2d(np.asarray(y, dtype=float))
    params = _per_sample(params, y.shape[0], L.N_PARAMS, "params")
    out = np.empty((y.shape[0], 3))
    for j in range(y.shape[0]):
        out[j] = m.positions(y[j : j + 1], params[j])["uav"][0]
    return out
