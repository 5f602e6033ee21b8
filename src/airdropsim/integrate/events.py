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
    "event_value",
    "locate",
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
def _value_at(event_id, model_id, t, t_old, h, y, r, p, env, c, ybuf, dcm, work):
    """UAV height (``event_id`` 0) or stop-event value on the step's dense output."""
    dense_eval(y, r, (t - t_old) / h, ybuf)
    if event_id == EVENT_NONE:
        return dispatch.uav_height(model_id, ybuf, p, dcm)
    return event_value(event_id, model_id, t, ybuf, p, env, c, work)


@numba.njit(cache=True, nogil=True)
def locate(
    event_id, model_id, t_old, t_new, g_old, g_new, h, y, r, p, env, c, ybuf, dcm, side, work
):
    """Time of the zero of the UAV height (``event_id`` 0) or of the stop event inside the
    step, by Brent's method.  The bracket is ``[t_old, t_new]``, signs opposite.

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
                gk = _value_at(event_id, model_id, tk, t_old, h, y, r, p, env, c, ybuf, dcm, work)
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
        fb = _value_at(event_id, model_id, b, t_old, h, y, r, p, env, c, ybuf, dcm, work)
    return b
