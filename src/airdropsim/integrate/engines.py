"""The one seam between a phase plan and an integrator: ``Engine.run(segment)``.

A :class:`Segment` asks for ``n`` samples of one model to be integrated from their own
``(t0, y0)`` to the first of ground contact, their own ``t1``, a stop event or a watch
(``integrate/segment.py``), with their own parameters, air and evaluation budget, and
optionally the states on an output grid.  Two engines answer it with the same
:class:`Outcome`:

``CompiledEngine`` (``"batch"``)
    one call of the compiled batch integrator (``integrate/batch.py``) for all samples:
    Dormand-Prince RK45 in numba, ``prange`` over samples.
``ScipyEngine`` (``"scipy"``)
    ``scipy.integrate.solve_ivp`` per sample, any method (the reference), with the same
    compiled right-hand sides and event functions.  This is the only module that calls
    ``solve_ivp``.

For RK45 at the same tolerances both take the same steps up to rounding; each locates
the events on its own dense output.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np

from airdropsim.integrate import batch as _batch
from airdropsim.integrate.events import (
    EVENT_CRITERIA,
    EVENT_NONE,
    crossed,
    event_value,
    watch_points,
)
from airdropsim.integrate.segment import (
    BLOWUP,
    MON_MAX_ALPHA,
    MON_MAX_LOAD,
    MON_MIN_HEIGHT,
    MON_MIN_LOAD,
    MONITOR_SIZE,
    STATUS_EVENT,
    STATUS_FAILED,
    STATUS_GROUND,
    STATUS_MAX_STEPS,
    STATUS_T_END,
    STATUS_WATCH,
    _monitor,
)
from airdropsim.models import criteria, dispatch
from airdropsim.models.registry import ModelSpec
from airdropsim.models.work import new_work
from airdropsim.physics.environment import EnvironmentBatch, sample_environment

__all__ = ["ENGINES", "CompiledEngine", "Engine", "Outcome", "ScipyEngine", "Segment", "Solver"]

#: Engine names (``--engine``).
ENGINES = ("batch", "scipy")


@dataclass(frozen=True)
class Solver:
    """Step control of a segment: ``solve_ivp``'s method and tolerances."""

    method: str
    rtol: float
    atol: float
    max_step: float


@dataclass
class Segment:
    """``n`` samples of one model to integrate (module docstring)."""

    model: ModelSpec
    y0: np.ndarray  # (n, m)
    p: np.ndarray  # (n, w)
    envs: EnvironmentBatch
    env_rows: np.ndarray  # (n,) each sample's row of envs
    t0: np.ndarray  # (n,)
    t1: np.ndarray  # (n,)
    solver: Solver
    budget: np.ndarray  # (n,) right-hand-side evaluations the samples may still spend
    event: int = EVENT_NONE
    direction: int = 1
    watch: bool = False  # test the criteria sets at the output rows (models.criteria)
    criteria: np.ndarray | None = None  # (n, criteria.PARAMS_SIZE): packed criteria sets
    grid: np.ndarray | None = None  # absolute output times
    monitor: bool = False


@dataclass
class Outcome:
    """What an engine returns for a :class:`Segment` (one entry per sample)."""

    status: np.ndarray  # segment.STATUS_* codes
    t: np.ndarray  # end time
    y: np.ndarray  # end state
    nfev: np.ndarray  # right-hand-side evaluations spent
    rows: list[tuple[np.ndarray, np.ndarray]] | None = None  # grid rows in [t0, t]
    monitors: np.ndarray | None = None  # (n, segment.MONITOR_SIZE)
    messages: list[str] = field(default_factory=list)  # why a failed sample failed


class Engine(ABC):
    """Integrates :class:`Segment` s."""

    name: str

    @abstractmethod
    def run(self, seg: Segment) -> Outcome:
        """Integrate every sample of ``seg``."""


class CompiledEngine(Engine):
    """The compiled batch integrator (RK45 only)."""

    name = "batch"

    def __init__(self, threads: int | None = None) -> None:
        self.threads = threads

    def run(self, seg: Segment) -> Outcome:
        if seg.solver.method != "RK45":
            raise ValueError(f"the compiled engine is RK45 only (asked {seg.solver.method})")
        n = seg.y0.shape[0]
        grid = seg.grid if seg.grid is not None and seg.grid.size else None
        r = _batch.integrate_batch(
            seg.model.name,
            seg.y0,
            seg.p,
            seg.envs,
            seg.t0,
            seg.t1,
            seg.solver.rtol,
            seg.solver.atol,
            seg.solver.max_step,
            max_steps=int(max(1, seg.budget.max())),
            max_nfev=np.maximum(seg.budget, 1),
            threads=self.threads,
            fill_nan=False,
            t_grid=grid,
            event=seg.event,
            event_direction=seg.direction,
            watch=seg.watch and grid is not None,
            criteria_rows=seg.criteria,
            monitor=seg.monitor,
            env_rows=seg.env_rows,
            # steps end on the wind's knots (the turbulence samples, the discrete gust's
            # start and end) only where the model reads the air's acceleration, which
            # has a kink there (ModelSpec.reads_air_acceleration)
            knots=seg.model.reads_air_acceleration is not None
            and seg.model.reads_air_acceleration(seg.p),
        )
        rows = [r.rows(j) for j in range(n)] if grid is not None else None
        messages = [
            _failure_message(int(r.status[j]), float(r.t_final[j]), self.name) for j in range(n)
        ]
        return Outcome(
            r.status.copy(),
            r.t_final.copy(),
            r.y_final.copy(),
            r.nfev.copy(),
            rows,
            r.monitors if seg.monitor else None,
            messages,
        )


def _failure_message(status: int, t: float, engine: str, detail: str = "") -> str:
    if status == STATUS_MAX_STEPS:
        return f"step limit reached at t = {t:.4g} s (integrator.max_rhs_evaluations)"
    if status == STATUS_FAILED:
        why = detail or "step-size underflow, non-finite state or blow-up"
        return f"integration failed at t = {t:.4g} s ({why})"
    return ""


class _BudgetSpent(Exception):
    """Raised inside the right-hand side when a sample's evaluation budget is spent."""


class ScipyEngine(Engine):
    """``scipy.integrate.solve_ivp`` per sample (the reference; any method)."""

    name = "scipy"

    def run(self, seg: Segment) -> Outcome:
        n = seg.y0.shape[0]
        m = seg.model.state_size
        status = np.empty(n, dtype=np.int64)
        t_end = np.empty(n)
        y_end = np.empty((n, m))
        nfev = np.zeros(n, dtype=np.int64)
        rows: list[tuple[np.ndarray, np.ndarray]] | None = [] if seg.grid is not None else None
        monitors = np.empty((n, MONITOR_SIZE)) if seg.monitor else None
        messages = []
        for j in range(n):
            st, t, y, k, sample_rows, msg, mon = self._one(seg, j)
            status[j], t_end[j], y_end[j], nfev[j] = st, t, y, k
            if rows is not None:
                rows.append(sample_rows)
            if monitors is not None:
                monitors[j] = mon
            messages.append(msg)
        return Outcome(status, t_end, y_end, nfev, rows, monitors, messages)

    def _one(self, seg: Segment, j: int):
        from scipy.integrate import solve_ivp

        model_id = seg.model.model_id
        p = np.ascontiguousarray(seg.p[j])
        env = sample_environment(seg.envs, int(seg.env_rows[j]))
        c = (
            np.ascontiguousarray(seg.criteria[j])
            if seg.criteria is not None
            else np.zeros(criteria.PARAMS_SIZE)
        )
        t0, t1 = float(seg.t0[j]), float(seg.t1[j])
        y0 = np.array(seg.y0[j], dtype=float)
        limit = int(seg.budget[j])
        calls = [0]
        work = new_work()

        def fun(t, y):
            calls[0] += 1
            if calls[0] > limit:
                raise _BudgetSpent(t)
            d = np.empty_like(y)
            dispatch.rhs(model_id, t, y, p, env, d, work)
            return d

        dcm = np.empty((3, 3))

        def ground(t, y):
            return dispatch.uav_height(model_id, np.ascontiguousarray(y), p, dcm)

        ground.terminal = True
        ground.direction = -1
        funcs = [ground]
        if seg.event != EVENT_NONE:

            def stop(t, y):
                y = np.ascontiguousarray(y)
                return event_value(seg.event, model_id, t, y, p, env, c, work)

            stop.terminal = True
            stop.direction = seg.direction
            funcs.append(stop)
        grid = np.empty(0) if seg.grid is None else seg.grid[(seg.grid >= t0) & (seg.grid <= t1)]
        try:
            with np.errstate(all="ignore"):
                sol = solve_ivp(
                    fun,
                    (t0, t1),
                    y0,
                    method=seg.solver.method,
                    rtol=seg.solver.rtol,
                    atol=seg.solver.atol,
                    max_step=seg.solver.max_step,
                    events=funcs,
                    dense_output=bool(grid.size) or seg.event == EVENT_CRITERIA or seg.monitor,
                )
        except _BudgetSpent as spent:
            t_at = float(spent.args[0])
            msg = (
                f"step limit: {limit} right-hand-side evaluations spent by t = {t_at:.4g} s "
                f"(the system is too stiff or chaotic for {seg.solver.method} at rtol "
                f"{seg.solver.rtol:g}; raise integrator.max_rhs_evaluations or change the "
                "method)"
            )
            empty = (np.empty(0), y0[None, :0])
            return STATUS_MAX_STEPS, t_at, y0, limit, empty, msg, _no_monitors()
        k = int(sol.nfev)
        sol_t = np.asarray(sol.t, dtype=float)
        sol_y = np.asarray(sol.y, dtype=float).reshape(len(y0), len(sol_t)).T
        fired = [(float(sol.t_events[i][0]), i) for i in range(len(funcs)) if len(sol.t_events[i])]
        if sol.status == 1 and fired:
            t_stop, i = min(fired)
            y_stop = np.asarray(sol.y_events[i][0], dtype=float)
            status = STATUS_GROUND if i == 0 else STATUS_EVENT
        elif len(sol_t):  # the solver's own last step end, not an interpolation
            t_stop, y_stop = float(sol_t[-1]), sol_y[-1].copy()
            status = STATUS_T_END
        else:
            t_stop, y_stop, status = t0, y0, STATUS_T_END
        inside = None  # a criteria window the solver's step ends missed (events.py)
        if seg.event == EVENT_CRITERIA and sol.sol is not None and len(sol_t) > 1:
            inside = _crossing_inside_steps(
                sol.sol, stop, seg.direction, criteria.dwell_of(c),
                float(c[criteria.ST_INTERVAL]), t_stop, status == STATUS_EVENT,
            )  # fmt: skip
        if sol.status == -1 and inside is None:  # (a window before the failure: the watch's)
            msg = f"integration failed: {sol.message}"
            return STATUS_FAILED, t_stop, y0, k, (sol_t, sol_y), msg, _no_monitors()
        if inside is not None:
            t_stop, y_stop, status = inside, np.asarray(sol.sol(inside)), STATUS_EVENT
        if status == STATUS_EVENT and seg.event == EVENT_CRITERIA:
            t_stop, y_stop = _past_the_crossing(
                sol.sol, t_stop, y_stop, seg.direction, seg.event, model_id, p, env, c
            )
        # each row on its own (a row's bits must not depend on which others are asked)
        row_t = grid[grid <= t_stop]
        row_y = np.array([sol.sol(tk) for tk in row_t]).reshape(len(row_t), len(y0))
        if row_t.size and row_t[0] == t0:
            row_y[0] = y0
        bad = self._bad_state(row_y, y_stop)
        if bad:
            return STATUS_FAILED, t_stop, y_stop, k, (row_t, row_y), bad, _no_monitors()
        mon = _no_monitors()
        if seg.monitor:  # at the start, every step end and the stop, as the compiled engine
            times = np.append(sol.sol.ts[sol.sol.ts < t_stop], t_stop)
            states = [y0] + [sol.sol(tk) for tk in times[1:-1]] + [y_stop]
            d = np.empty_like(y0)
            for tk, yk in zip(times, states, strict=True):
                yk = np.ascontiguousarray(yk, dtype=float)
                dispatch.rhs(model_id, float(tk), yk, p, env, d, work)
                _monitor(model_id, float(tk), yk, d, p, env, seg.model.gravity_index, mon, work)
        if seg.watch and row_t.size:
            hit = _first_watch_row(model_id, row_t, row_y, p, env, c)
            if hit >= 0:
                kept = (row_t[: hit + 1], row_y[: hit + 1])
                return STATUS_WATCH, float(row_t[hit]), row_y[hit].copy(), k, kept, "", mon
        return status, t_stop, y_stop, k, (row_t, row_y), "", mon

    @staticmethod
    def _bad_state(rows: np.ndarray, y_end: np.ndarray) -> str:
        values = np.concatenate([rows.ravel(), y_end.ravel()])
        if not np.all(np.isfinite(values)):
            return "integration produced a non-finite state"
        if values.size and np.max(np.abs(values)) > BLOWUP:
            return f"integration blew up (a state exceeded {BLOWUP:g})"
        return ""


def _no_monitors() -> np.ndarray:
    mon = np.empty(MONITOR_SIZE)
    mon[[MON_MIN_HEIGHT, MON_MIN_LOAD]] = np.inf
    mon[[MON_MAX_LOAD, MON_MAX_ALPHA]] = -np.inf
    return mon


def _past_the_crossing(dense, t, y, direction, event, model_id, p, env, c):
    """The first point at or just after a located criteria crossing on the side the
    crossing goes to (as the compiled engine's event location), within ~1e-11 s."""
    step = 1e-13 * max(1.0, abs(t))
    work = new_work()
    for k in range(101):
        tk = t + k * step
        yk = y if k == 0 else np.asarray(dense(tk), dtype=float)
        g = event_value(event, model_id, tk, np.ascontiguousarray(yk), p, env, c, work)
        if (g > 0.0) if direction > 0 else (g < 0.0):
            return tk, yk
    return t, y


def _crossing_inside_steps(dense, value, direction, dwell, interval, t_stop, solver_event):
    """The first crossing of the criteria event ``value(t, y)`` in ``direction`` that the
    solver's step ends miss, before ``t_stop`` (``dwell``, ``interval``: the criteria
    set's, s); None when there is none.

    Tested at the interior points of each step of ``dense`` (an ``OdeSolution``) by the
    compiled engine's rule (``events.watch_points``; ``segment.integrate_segment``), on
    ``solve_ivp``'s own steps, located by Brent's method with ``solve_ivp``'s own
    tolerance; the last segment of a solution stopped by an event ends at the event, so
    its points differ from the whole step's (a window of at least the interval is seen
    either way).  ``solver_event``: the solver's own crossing of the event at
    ``t_stop``, kept when it is in the same part of a step (so that a run with no window
    missed keeps its bits).  A run whose evaluation budget ran out has no solution to
    scan: a window before that is not looked for.
    """
    from scipy.optimize import brentq

    def f(t):
        return value(t, dense(t))

    ts = dense.ts
    for i in range(len(ts) - 1):
        t0, t1 = float(ts[i]), float(ts[i + 1])
        if t0 >= t_stop:
            return None
        n = watch_points(t1 - t0, direction, dwell, interval)
        if n == 0:
            continue
        times = [t0] + [t0 + (t1 - t0) * (j / (n + 1)) for j in range(1, n + 1)] + [t1]
        values = [f(t) for t in times]
        bracket = None
        for j in range(1, n + 1):  # the interior points first
            if crossed(values[j - 1], values[j], direction):
                bracket = (times[j - 1], times[j])
                break
        if bracket is None and not crossed(values[0], values[-1], direction):
            if crossed(values[n], values[-1], direction):  # the last part, missed by the ends
                bracket = (times[n], t1)
        if bracket is None:
            continue
        lo, hi = bracket
        if lo >= t_stop or (solver_event and t_stop <= hi):  # the solver's crossing first
            return None
        t_root = float(lo if f(lo) == 0.0 else brentq(f, lo, hi, xtol=4 * EPS, rtol=4 * EPS))
        return t_root if t_root < t_stop else None
    return None


def _first_watch_row(model_id, t, y, p, env, c) -> int:
    """The row at which the sampled watch fires (``models.criteria.first_held``), or -1."""
    margins = np.empty(criteria.MAX_CRITERIA)
    holds = np.empty(len(t), dtype=bool)
    work = new_work()
    for i in range(len(t)):
        yi = np.ascontiguousarray(y[i])
        criteria.margins(model_id, float(t[i]), yi, p, env, c, margins, work)
        holds[i] = criteria.all_hold(c, margins)
    return int(criteria.first_held(t, holds, criteria.dwell_of(c))[1])


#: machine epsilon: ``solve_ivp``'s event tolerance is 4 of it
EPS = float(np.finfo(float).eps)

#: What ``--engine`` accepts: ``auto`` picks the compiled engine when it can.
ENGINE_CHOICES = ("auto", *ENGINES)


def resolve_engine(engine: str, *methods: str) -> str:
    """``"batch"`` or ``"scipy"`` for the solver ``methods`` a run uses.

    ``auto`` is the compiled engine when every method is RK45 (the compiled integrator's
    only method), else ``solve_ivp``.

    Raises
    ------
    ValueError
        For an unknown engine, or ``batch`` with a method other than RK45.
    """
    if engine not in ENGINE_CHOICES:
        raise ValueError(f"--engine: unknown engine {engine!r}; choose {', '.join(ENGINE_CHOICES)}")
    rk45 = all(m == "RK45" for m in methods)
    if engine == "batch" and not rk45:
        raise ValueError(
            f"--engine batch: the compiled integrator is RK45 only (the run asks "
            f"{', '.join(methods)}); use --engine scipy"
        )
    if engine == "auto":
        return "batch" if rk45 else "scipy"
    return engine


def engine_for(name: str, threads: int | None = None) -> Engine:
    """The engine called ``name`` (:data:`ENGINES`)."""
    if name == "batch":
        return CompiledEngine(threads)
    if name == "scipy":
        return ScipyEngine()
    raise ValueError(f"--engine: unknown engine {name!r}; choose {', '.join(ENGINES)}")
