"""One sample's segment: the adaptive RK45 loop from ``t0`` to its stop (compiled).

A segment integrates one model from ``(t0, y0)`` with step control (``rk45.py``) until
the first of

* ground contact (the UAV mass-centre height falling through zero; always armed),
* the stop event of :class:`StopRule` (``events.py``), in its direction,
* the sampled watch of :class:`StopRule` (the criteria set of the sample tested at the
  output rows, held for the set's dwell, as ``models.criteria.first_held`` on the rows
  as they are written),
* ``t_end``,

or a failure: a step-size underflow, a non-finite initial derivative, an accepted state
that is non-finite or exceeds the blow-up bound, or the evaluation budget spent.  The
rows of the output grid inside the segment are filled by dense output.  The optional
monitors follow the UAV's flight envelope (lowest height, extreme load factor along the
UAV's top axis, largest angle of attack) at the start, every accepted step end and the
stop point.

Status codes (:data:`STATUS_NAMES`) are the segment's outcome; ``integrate/batch.py``
runs many segments at once and ``integrate/engines.py`` turns the outcome into the
plan's.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np

from airdropsim.integrate import lawson, rk45
from airdropsim.integrate.events import (
    EVENT_CRITERIA,
    EVENT_NONE,
    crossed,
    crossing_inside,
    event_value,
    locate,
    watch_points,
)
from airdropsim.models import criteria, dispatch
from airdropsim.models import work as W
from airdropsim.models.oscillators import MAX_OSCILLATORS, OSC_SIZE
from airdropsim.physics.environment import next_wind_knot, wind_velocity_into
from airdropsim.physics.layout import Layout

__all__ = [
    "MONITORS",
    "STATUS_EVENT",
    "STATUS_FAILED",
    "STATUS_GROUND",
    "STATUS_MAX_STEPS",
    "STATUS_NAMES",
    "STATUS_T_END",
    "STATUS_WATCH",
    "SolverOptions",
    "StopRule",
    "integrate_segment",
]

# --- outcome of a segment ------------------------------------------------------------
STATUS_GROUND = 0  # ground contact
STATUS_T_END = 1  # reached t_end in the air
STATUS_FAILED = 2  # step-size underflow, non-finite state or blow-up
STATUS_MAX_STEPS = 3  # the step or evaluation budget was spent
STATUS_WATCH = 4  # the sampled watch fired on an output row
STATUS_EVENT = 5  # the stop event fired
STATUS_NAMES = {
    STATUS_GROUND: "ground",
    STATUS_T_END: "t_end",
    STATUS_FAILED: "failed",
    STATUS_MAX_STEPS: "max_steps",
    STATUS_WATCH: "watch",
    STATUS_EVENT: "event",
}

# --- flight-envelope monitors ----------------------------------------------------------
MONITORS = Layout()
MON_MIN_HEIGHT = MONITORS.add("min_height")  # lowest UAV height, m
MON_MAX_LOAD = MONITORS.add("max_load_factor")  # largest load factor along the top axis
MON_MIN_LOAD = MONITORS.add("min_load_factor")  # smallest load factor, -
MON_MAX_ALPHA = MONITORS.add("max_alpha")  # largest angle of attack, rad
MONITOR_SIZE = MONITORS.size

#: A state magnitude above this is a blow-up (runaway).
BLOWUP = 2.0e6


class SolverOptions(NamedTuple):
    """Step control of a batch of segments (as ``solve_ivp``'s)."""

    rtol: float
    atol: float
    max_step: float
    max_steps: int
    blowup: float


class StopRule(NamedTuple):
    """What ends a batch of segments besides the ground and ``t_end``.

    ``event_id``/``direction``: a stop event of ``events.py`` and its crossing direction
    (+1 up, -1 down, 0 both); ``watch``: test the sample's criteria set at the output
    rows; ``monitor``: follow the flight envelope; ``gravity_index``: where the model's
    parameter vector holds g (for the load factor); ``knots``: end every step on the next
    knot of the wind's time history (a turbulence-table sample, the discrete gust's start
    or end: ``physics.environment.next_wind_knot``), where the air's acceleration (which
    the canopy's apparent-mass reaction reads) has a kink (False: the model reads the
    air's velocity only, smooth across them).
    """

    event_id: int
    direction: int
    watch: bool
    monitor: bool
    gravity_index: int
    knots: bool


@numba.njit(cache=True, nogil=True)
def _all_finite_below(y, limit):
    for i in range(y.shape[0]):
        if not (abs(y[i]) <= limit):  # also catches NaN
            return False
    return True


@numba.njit(cache=True, nogil=True)
def _monitor(model_id, t, y, dydt, p, env, g_index, mon, work):
    """Fold the state ``y`` (its derivative ``dydt``) into the flight-envelope monitors.

    Load factor ``n = (a - g) . b_y / g`` of the UAV mass centre (the aerodynamic and
    thrust force along the top axis over the weight); angle of attack ``atan2(-v_y,
    v_x)`` of the air-relative velocity in body axes.  ``work``: the model's scratch
    vector (``models/work.py``).
    """
    dcm = work[W.WK_MOTION_DCM : W.WK_MOTION_DCM + 9].reshape((3, 3))
    r = work[W.WK_MOTION_R : W.WK_MOTION_R + 3]
    v = work[W.WK_MOTION_V : W.WK_MOTION_V + 3]
    w = work[W.WK_MOTION_W : W.WK_MOTION_W + 3]
    a = work[W.WK_MOTION_A : W.WK_MOTION_A + 3]
    dispatch.uav_motion(model_id, y, p, dcm, r, v, w)
    dispatch.acceleration_from(model_id, y, p, dydt, a, work)
    g = p[g_index]
    n = (a[0] * dcm[0, 1] + (a[1] + g) * dcm[1, 1] + a[2] * dcm[2, 1]) / g
    wind = work[W.WK_MOTION_WIND : W.WK_MOTION_WIND + 3]
    wind_velocity_into(env, t, r[1], wind)
    rx = 0.0
    ry = 0.0
    for k in range(3):
        rx += dcm[k, 0] * (v[k] - wind[k])
        ry += dcm[k, 1] * (v[k] - wind[k])
    alpha = math.atan2(-ry, rx)
    mon[MON_MIN_HEIGHT] = min(mon[MON_MIN_HEIGHT], r[1])
    mon[MON_MAX_LOAD] = max(mon[MON_MAX_LOAD], n)
    mon[MON_MIN_LOAD] = min(mon[MON_MIN_LOAD], n)
    mon[MON_MAX_ALPHA] = max(mon[MON_MAX_ALPHA], alpha)


@numba.njit(cache=True, nogil=True)
def integrate_segment(
    model_id, y0, p, env, t0, t_end, opt, stop, c, max_nfev, t_grid, rows, y_grid, y_final, mon
):
    """Integrate one sample; fill ``y_final`` and the output rows it reaches.

    ``rows = (first, stop)``: the sample's rows of ``t_grid``/``y_grid``; ``c``: its
    criteria row (the stop event's and the watch's thresholds); ``mon``: its monitors
    (read when ``stop.monitor``).  Returns ``(t_final, status, nfev, n_steps,
    n_rejected, n_rows)`` with ``n_rows`` the index past the last row filled.

    Every work array is allocated here, once per sample (the model's scratch vector of
    ``models/work.py`` among them): a step allocates nothing.
    """
    n = y0.shape[0]
    monitor_on = stop.monitor
    event_id = stop.event_id
    watch_on = stop.watch
    row_stop = rows[1]
    k = np.empty((7, n))
    y = y0.copy()
    y_new = np.empty(n)
    ytmp = np.empty(n)
    r = np.empty((4, n))
    scratch = np.empty((2, n))
    work = np.empty(W.WORK_SIZE)  # the model's scratch vector (models/work.py)
    fwd = np.empty((1, 4))  # a propagator of the dense output (integrate/lawson.py)
    dcm = np.empty((3, 3))
    margins = np.empty(criteria.MAX_CRITERIA)
    osc = np.empty(MAX_OSCILLATORS * OSC_SIZE)  # the model's oscillators (integrate/lawson.py)
    phi = np.empty((2, lawson.N_NODES, MAX_OSCILLATORS, 4))
    g = np.empty((7, MAX_OSCILLATORS, 2))
    k1 = k[0]
    k7 = k[6]

    t = t0
    nfev = 0
    n_steps = 0
    n_rejected = 0
    i_grid = rows[0]
    y_final[:] = y
    run_open = False  # the watch's current run of rows meeting every criterion
    run_start = t0
    dwell = c[criteria.ST_DWELL] if watch_on else 0.0
    if i_grid < row_stop and t_grid[i_grid] == t0:
        y_grid[i_grid, :] = y
        i_grid += 1
        if watch_on:
            criteria.margins(model_id, t, y, p, env, c, margins, work)
            if criteria.all_hold(c, margins):
                run_open = True
                run_start = t0
                if criteria.dwell_reached(run_start, t0, dwell):
                    return t, STATUS_WATCH, nfev, n_steps, n_rejected, i_grid

    rk45.evaluate(model_id, t, y, p, env, k1, work)
    nfev += 1
    if not (_all_finite_below(y, opt.blowup) and _all_finite_below(k1, np.inf)):
        return t, STATUS_FAILED, nfev, n_steps, n_rejected, i_grid
    if monitor_on:
        _monitor(model_id, t, y, k1, p, env, stop.gravity_index, mon, work)
    h_abs = rk45.initial_step(
        model_id, t, y, k1, p, env, t_end, opt.max_step, opt.rtol, opt.atol, scratch, work
    )
    nfev += 1
    if not (h_abs > 0.0):  # NaN initial step: the second evaluation was non-finite
        return t, STATUS_FAILED, nfev, n_steps, n_rejected, i_grid
    g_old = dispatch.uav_height(model_id, y, p, dcm)
    e_old = 0.0
    if event_id != EVENT_NONE:
        e_old = event_value(event_id, model_id, t, y, p, env, c, work)

    while True:
        if t >= t_end:
            y_final[:] = y
            return t, STATUS_T_END, nfev, n_steps, n_rejected, i_grid
        if n_steps >= opt.max_steps or nfev >= max_nfev:
            y_final[:] = y
            return t, STATUS_MAX_STEPS, nfev, n_steps, n_rejected, i_grid
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        if h_abs > opt.max_step:
            h_abs = opt.max_step
        elif h_abs < min_step:
            h_abs = min_step

        # --- one accepted step (after any number of rejections) --------------------
        # a step ends at the next piece of the wind's time history (the turbulence
        # samples, the gust's start and end), so that it integrates a smooth right-hand
        # side, where the model reads the air's acceleration (``stop.knots``); the
        # step-size proposal is kept across such a shortened step
        t_knot = next_wind_knot(env, t, min_step) if stop.knots else math.inf
        # the model's damped linear oscillators, frozen over the step: propagated exactly
        m_osc = dispatch.oscillators(model_id, t, y, p, env, osc, work)
        rejected = False
        while True:
            if h_abs < min_step:
                y_final[:] = y
                return t, STATUS_FAILED, nfev, n_steps, n_rejected, i_grid
            t_new = t + h_abs
            if t_new > t_end:
                t_new = t_end
            shortened = t_new > t_knot
            if shortened:
                t_new = t_knot
            h = t_new - t
            if m_osc > 0:
                lawson.propagators(h, osc, m_osc, phi)
                error_norm = lawson.step(
                    model_id, t, h, y, k, g, y_new, ytmp, p, env, opt.rtol, opt.atol, osc,
                    m_osc, phi, work,
                )  # fmt: skip
            else:
                error_norm = rk45.step(
                    model_id, t, h, y, k, y_new, ytmp, p, env, opt.rtol, opt.atol, work
                )
            nfev += 6
            factor = rk45.next_factor(error_norm, rejected)
            if shortened and error_norm < 1.0:
                h_abs = max(h_abs, abs(h) * factor)
            else:
                h_abs = abs(h) * factor
            if error_norm < 1.0:
                break
            rejected = True
            n_rejected += 1

        n_steps += 1
        if not _all_finite_below(y_new, opt.blowup):
            y_final[:] = y_new
            return t_new, STATUS_FAILED, nfev, n_steps, n_rejected, i_grid

        # --- ground contact: falling through zero between the step ends -------------
        g_new = dispatch.uav_height(model_id, y_new, p, dcm)
        ground = g_old >= 0.0 and g_new <= 0.0
        fired = False
        e_new = 0.0
        if event_id != EVENT_NONE:
            e_new = event_value(event_id, model_id, t_new, y_new, p, env, c, work)
            fired = crossed(e_old, e_new, stop.direction)
        # a criteria event is also tested inside a long step (events.watch_points)
        n_inside = 0
        if event_id == EVENT_CRITERIA:
            n_inside = watch_points(
                h, stop.direction, c[criteria.ST_DWELL], c[criteria.ST_INTERVAL]
            )
        last = t_new >= t_end  # (any grid point left then is past t_end by rounding)
        if (
            ground or fired or n_inside > 0
            or (i_grid < row_stop and (t_grid[i_grid] <= t_new or last))
        ):  # fmt: skip
            if m_osc > 0:
                lawson.dense_coefficients(y, y_new, k, g, h, r, osc, m_osc, phi)
            else:
                rk45.dense_coefficients(y, y_new, k, h, r)
        inside = False  # a crossing the interior points see first, in [t_a, t_b]
        t_a, t_b, e_a, e_b = t, t_new, e_old, e_new
        if n_inside > 0:
            inside, t_a, t_b, e_a, e_b = crossing_inside(
                event_id, model_id, t, h, e_old, stop.direction, n_inside, y, r, p, env, c,
                ytmp, dcm, work,
            )  # fmt: skip
            if not inside and not fired and crossed(e_a, e_new, stop.direction):
                inside, t_b, e_b = True, t_new, e_new  # between the last point and the end
        t_stop = t_new
        if ground:
            t_stop = locate(
                EVENT_NONE, model_id, t, t, t_new, g_old, g_new, h, y, r, p, env, c, ytmp, dcm,
                0, work,
            )  # fmt: skip
        if fired or inside:
            side = stop.direction if event_id == EVENT_CRITERIA else 0
            t_event = math.inf
            if fired:  # the step ends' crossing, located over the whole step
                t_event = locate(
                    event_id, model_id, t, t, t_new, e_old, e_new, h, y, r, p, env, c, ytmp,
                    dcm, side, work,
                )  # fmt: skip
            if inside and t_event > t_b:  # a window the step ends miss, before it
                t_event = locate(
                    event_id, model_id, t, t_a, t_b, e_a, e_b, h, y, r, p, env, c, ytmp, dcm,
                    side, work,
                )  # fmt: skip
            fired = True
            if ground and t_stop <= t_event:
                fired = False  # the ground comes first
            else:
                ground = False
                t_stop = t_event
        stopped = ground or fired
        # --- output rows inside (t, t_stop] -----------------------------------------
        while i_grid < row_stop and (t_grid[i_grid] <= t_stop or (last and not stopped)):
            theta = (t_grid[i_grid] - t) / h
            if theta > 1.0:  # a last grid point past t_end by rounding
                theta = 1.0
            lawson.dense_eval(y, r, theta, y_grid[i_grid], h, osc, m_osc, fwd)
            i_grid += 1
            if watch_on:
                t_row = t_grid[i_grid - 1]
                yr = y_grid[i_grid - 1]
                criteria.margins(model_id, t_row, yr, p, env, c, margins, work)
                if criteria.all_hold(c, margins):
                    if not run_open:
                        run_open = True
                        run_start = t_row
                    if criteria.dwell_reached(run_start, t_row, dwell):
                        y_final[:] = yr
                        return t_row, STATUS_WATCH, nfev, n_steps, n_rejected, i_grid
                else:
                    run_open = False
        if stopped:
            lawson.dense_eval(y, r, (t_stop - t) / h, y_final, h, osc, m_osc, fwd)
            code = STATUS_GROUND if ground else STATUS_EVENT
            if monitor_on:  # the stop point inside the step (one more evaluation)
                rk45.evaluate(model_id, t_stop, y_final, p, env, ytmp, work)
                nfev += 1
                _monitor(model_id, t_stop, y_final, ytmp, p, env, stop.gravity_index, mon, work)
            return t_stop, code, nfev, n_steps, n_rejected, i_grid
        if monitor_on:
            _monitor(model_id, t_new, y_new, k7, p, env, stop.gravity_index, mon, work)

        t = t_new
        g_old = g_new
        e_old = e_new
        y[:] = y_new
        k1[:] = k7  # first same as last
