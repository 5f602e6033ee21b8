"""Stop events of a segment and their location inside a step (compiled).

A segment of the mission ends at the earliest of: ground contact (always armed: the
UAV mass centre falling through zero height), the segment's end time, and its *stop
event* -- a zero crossing, in a given direction, of one of

* :data:`EVENT_LINE_STRETCH`: ``models.pack.line_margin`` (the lines come taut);
* :data:`EVENT_CRITERIA`: the smallest margin of a criteria set -- the release or the
  level-flight criteria, or any set packed by ``models.criteria.pack_set``
  (``models.criteria.smallest_margin``; up: all hold, down: one is lost).

Crossings are checked at the step ends, as ``solve_ivp`` does, and located on the
step's dense output by Brent's method to about 1e-12 s.  The ``solve_ivp`` reference
engine evaluates the same compiled :func:`event_value`.

A criteria event is also tested inside a step longer than its set's interval
(``release.watch_interval``, default ``models.criteria.WATCH_INTERVAL``), on its dense
output at equally spaced points (:func:`watch_points`, both engines): a window in which
the criteria hold (or are lost) that opens and closes between two step ends is then
seen when it lasts the interval or more.  Without it the watch depended
on the step size: under a discrete gust a 10-ms window of holding was seen by DOP853
at 1e-10 and not by RK45 at the default tolerance, whose release came 2.7 s later
(docs/mission.md, "Event functions").

References
----------
Brent, R. P., *Algorithms for Minimization without Derivatives*, Prentice-Hall, 1973,
ch. 4 (the zero finder).
"""

from __future__ import annotations

import numba
import numpy as np

from airdropsim.integrate.rk45 import dense_eval
from airdropsim.models import criteria, dispatch, pack
from airdropsim.models import work as W

__all__ = [
    "EVENT_CRITERIA",
    "EVENT_LINE_STRETCH",
    "EVENT_NAMES",
    "EVENT_NONE",
    "crossed",
    "crossing_inside",
    "event_value",
    "locate",
    "watch_points",
]

EVENT_NONE = 0
EVENT_LINE_STRETCH = 1
EVENT_CRITERIA = 2
EVENT_NAMES = {
    EVENT_NONE: "none",
    EVENT_LINE_STRETCH: "line_stretch",
    EVENT_CRITERIA: "criteria",
}

#: absolute tolerance of an event time, s (Brent adds 2 eps |t|)
EVENT_XTOL = 1e-12
EVENT_MAX_ITER = 200


@numba.njit(cache=True, nogil=True)
def watch_points(h, direction, dwell, interval):
    """How many equally spaced interior points of a step of length ``h`` (s) a criteria
    event is tested at: enough that no two tests are more than ``interval`` (s) apart
    (point ``j`` of ``n`` at ``t + h j/(n+1)``), none when ``h <= interval`` or when
    ``interval`` is 0 (the step ends only, as ``solve_ivp``).

    Also none for the start of a watch (``direction`` > 0) whose criteria must then hold
    for a ``dwell`` (s) of at least ``h``: a window that opens and closes inside the step
    is shorter than the dwell and could not have released (the loss of the criteria
    during a dwell, ``direction`` < 0, is always tested).
    """
    if not (interval > 0.0 and h > interval) or (direction > 0 and dwell >= h):
        return 0
    return int(np.ceil(h / interval)) - 1


@numba.njit(cache=True, nogil=True)
def event_value(event_id, model_id, t, y, p, env, c, work):
    """Value of stop event ``event_id`` at ``(t, y)``; ``c``: the criteria row, ``work``:
    the scratch vector of ``models/work.py``.

    ``EVENT_LINE_STRETCH``: ``pack.line_margin`` (m); ``EVENT_CRITERIA``: the smallest
    margin of the packed criteria set ``c`` (deg, m/s, s; >= 0 when all hold).
    """
    if event_id == EVENT_LINE_STRETCH:
        dcm = work[W.WK_MOTION_DCM : W.WK_MOTION_DCM + 9].reshape((3, 3))
        return pack.line_margin(y, p, dcm)
    return criteria.smallest_margin(model_id, t, y, p, env, c, work)


@numba.njit(cache=True, nogil=True)
def crossed(g_old, g_new, direction):
    """A zero crossing between the step ends in ``direction`` (as ``solve_ivp``)."""
    up = g_old <= 0.0 and g_new >= 0.0
    down = g_old >= 0.0 and g_new <= 0.0
    if direction > 0:
        return up
    if direction < 0:
        return down
    return up or down


@numba.njit(cache=True, nogil=True)
def crossing_inside(
    event_id, model_id, t, h, e_old, direction, n, y, r, p, env, c, ybuf, dcm, work
):  # fmt: skip
    """The first part of the step from ``t`` (length ``h``, dense output ``y``, ``r``)
    where the stop event crosses in ``direction``, tested at its ``n`` interior points
    (:func:`watch_points`).

    Returns ``(found, t_a, t_b, e_a, e_b)``: the bracket and its values when ``found``;
    otherwise ``(t_a, e_a)`` is the last interior point, from which the caller tests the
    step's end.
    """
    t_a = t
    e_a = e_old
    for j in range(1, n + 1):
        t_j = t + h * (j / (n + 1))
        e_j = _value_at(event_id, model_id, t_j, t, h, y, r, p, env, c, ybuf, dcm, work)
        if crossed(e_a, e_j, direction):
            return True, t_a, t_j, e_a, e_j
        t_a = t_j
        e_a = e_j
    return False, t_a, t_a, e_a, e_a


@numba.njit(cache=True, nogil=True)
def _value_at(event_id, model_id, t, t_step, h, y, r, p, env, c, ybuf, dcm, work):
    """UAV height (``event_id`` 0) or stop-event value on the dense output of the step
    from ``t_step``.

    The plain RK45 interpolant (``rk45.dense_eval``), also on a step whose oscillator
    rows are propagated exactly (``integrate/lawson.py``): those rows are then wrong in
    ``ybuf``, which no event reads (the height, the lines' margin and the criteria read
    the UAV's motion and the pack; the oscillators are the canopy's modes).
    """
    dense_eval(y, r, (t - t_step) / h, ybuf)
    if event_id == EVENT_NONE:
        return dispatch.uav_height(model_id, ybuf, p, dcm)
    return event_value(event_id, model_id, t, ybuf, p, env, c, work)


@numba.njit(cache=True, nogil=True)
def locate(
    event_id, model_id, t_step, t_old, t_new, g_old, g_new, h, y, r, p, env, c, ybuf, dcm,
    side, work,
):  # fmt: skip
    """Time of the zero of the UAV height (``event_id`` 0) or of the stop event inside the
    step from ``t_step`` (its dense output: ``y``, ``r``, ``h``), by Brent's method.  The
    bracket is ``[t_old, t_new]`` (the step, or a part of it), signs opposite.

    ``side`` 0 returns Brent's best estimate; +1 (-1) the end of the final bracket (at
    most ``EVENT_XTOL`` wide) where the function is positive (negative): after a
    criteria event the criteria then hold (or are lost) at the located time itself,
    strict inequalities included.
    """
    a = t_old
    b = t_new
    fa = g_old
    fb = g_new
    if fa == 0.0 and side == 0:
        return a
    if fb == 0.0 and side == 0:
        return b
    c_ = a
    fc = fa
    d = b - a
    e = d
    eps = np.finfo(np.float64).eps
    for _ in range(EVENT_MAX_ITER):
        if (fb > 0.0 and fc > 0.0) or (fb < 0.0 and fc < 0.0):
            # keep the root between b (best estimate) and c
            c_ = a
            fc = fa
            d = b - a
            e = d
        if abs(fc) < abs(fb):
            a = b
            b = c_
            c_ = a
            fa = fb
            fb = fc
            fc = fa
        tol = 2.0 * eps * abs(b) + 0.5 * EVENT_XTOL
        m = 0.5 * (c_ - b)
        if abs(m) <= tol or fb == 0.0:
            if side == 0 or (fb != 0.0 and (side > 0) == (fb > 0.0)):
                return b
            if fb != 0.0:
                return c_
            # on a plateau of exact zeros (the function's rounding): step past it
            step = 4.0 * eps * max(1.0, abs(b))
            for k in range(1, 257):
                tk = min(b + k * step, t_new)
                gk = _value_at(event_id, model_id, tk, t_step, h, y, r, p, env, c, ybuf, dcm, work)
                if (side > 0 and gk > 0.0) or (side < 0 and gk < 0.0) or tk >= t_new:
                    return tk
            return t_new
        if abs(e) >= tol and abs(fa) > abs(fb):
            s = fb / fa
            if a == c_:  # secant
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
        fb = _value_at(event_id, model_id, b, t_step, h, y, r, p, env, c, ybuf, dcm, work)
    return b
