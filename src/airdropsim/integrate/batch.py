"""Many samples' segments at once: the compiled batch integrator and its Python API.

Every sample is integrated independently by ``segment.integrate_segment`` (adaptive
Dormand-Prince RK45 with its own step control, ``rk45.py``; stop events located on the
dense output, ``events.py``), inside one ``numba.prange`` loop, so a batch runs on all
cores and a sample's result does not depend on which other samples share the batch
(bit for bit).  Per-sample inputs travel as one :class:`BatchInputs` structure, the
per-sample air as one :class:`~airdropsim.physics.environment.EnvironmentBatch` (its own
wind and turbulence table for each sample), the options as :class:`SolverOptions` and
:class:`StopRule`, the outputs as :class:`BatchOutputs`.

The first call in a fresh environment compiles the integrator (tens of seconds); later
processes load it from numba's on-disk cache.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import NamedTuple

import numba
import numpy as np

from airdropsim.integrate.events import EVENT_CRITERIA, EVENT_LINE_STRETCH, EVENT_NAMES, EVENT_NONE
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
    STATUS_NAMES,
    STATUS_T_END,
    STATUS_WATCH,
    SolverOptions,
    StopRule,
    integrate_segment,
)
from airdropsim.models import criteria
from airdropsim.models.registry import MODELS, get_model
from airdropsim.physics.environment import (
    Environment,
    EnvironmentBatch,
    sample_environment,
    stack_environments,
)

__all__ = [
    "MONITOR_SIZE",
    "STATUS_EVENT",
    "STATUS_FAILED",
    "STATUS_GROUND",
    "STATUS_MAX_STEPS",
    "STATUS_NAMES",
    "STATUS_T_END",
    "STATUS_WATCH",
    "BatchResult",
    "integrate_batch",
    "integrate_scenarios",
    "uav_positions",
]

_ = (MON_MAX_ALPHA, MON_MAX_LOAD, MON_MIN_HEIGHT, MON_MIN_LOAD)  # re-exported names


class BatchInputs(NamedTuple):
    """Per-sample inputs of a batch (leading axis: the sample)."""

    y0: np.ndarray  # (n, m) initial states
    params: np.ndarray  # (n, w) parameter vectors
    t0: np.ndarray  # (n,) start times, s
    t_end: np.ndarray  # (n,) end times, s
    max_nfev: np.ndarray  # (n,) right-hand-side evaluation budgets
    criteria: np.ndarray  # (n, criteria.PARAMS_SIZE) stop-event / watch thresholds
    env_index: np.ndarray  # (n,) row of the environment batch each sample flies in
    row_start: np.ndarray  # (n,) first output row of each sample
    row_stop: np.ndarray  # (n,) past its last output row


class BatchOutputs(NamedTuple):
    """Per-sample outputs of a batch (filled by the kernel)."""

    t_final: np.ndarray  # (n,)
    y_final: np.ndarray  # (n, m)
    status: np.ndarray  # (n,) segment status codes
    nfev: np.ndarray  # (n,)
    n_steps: np.ndarray  # (n,)
    n_rejected: np.ndarray  # (n,)
    n_rows: np.ndarray  # (n,) index past the last output row filled
    y_grid: np.ndarray  # (n, k, m) states on the output grid
    monitors: np.ndarray  # (n, MONITOR_SIZE) flight-envelope monitors


@numba.njit(cache=True, nogil=True)
def _run_sample(j, model_id, inp, envs, opt, stop, t_grid, out):
    """Sample ``j`` of a batch, on private copies of its state and parameters."""
    res = integrate_segment(
        model_id,
        inp.y0[j].copy(),
        inp.params[j].copy(),
        sample_environment(envs, inp.env_index[j]),
        inp.t0[j],
        inp.t_end[j],
        opt,
        stop,
        inp.criteria[j],
        inp.max_nfev[j],
        t_grid,
        (inp.row_start[j], inp.row_stop[j]),
        out.y_grid[j],
        out.y_final[j],
        out.monitors[j],
    )
    out.t_final[j] = res[0]
    out.status[j] = res[1]
    out.nfev[j] = res[2]
    out.n_steps[j] = res[3]
    out.n_rejected[j] = res[4]
    out.n_rows[j] = res[5]


@numba.njit(cache=True, nogil=True, parallel=True)
def _integrate_parallel(model_id, inp, envs, opt, stop, t_grid, out):
    for j in numba.prange(inp.y0.shape[0]):
        _run_sample(j, model_id, inp, envs, opt, stop, t_grid, out)


@numba.njit(cache=True, nogil=True)
def _integrate_serial(model_id, inp, envs, opt, stop, t_grid, out):
    for j in range(inp.y0.shape[0]):
        _run_sample(j, model_id, inp, envs, opt, stop, t_grid, out)


@dataclass
class BatchResult:
    """Per-sample results of :func:`integrate_batch` (``n`` samples, ``m`` states).

    ``y_out[j, i]`` is sample ``j`` at ``t_out[i]``; rows a sample does not reach are NaN
    (unless ``fill_nan=False``); :meth:`rows` gives the rows sample ``j`` filled.
    Without an output grid ``t_out`` is empty and ``y_out`` has shape (n, 0, m).
    """

    model: str
    t_final: np.ndarray  # (n,) time of ground contact / t_end / stop / failure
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
    monitors: np.ndarray | None = None  # (n, MONITOR_SIZE) flight-envelope monitors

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


def _per_sample(a, n: int, width: int, what: str) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=np.float64)
    if a.ndim == 1:
        a = np.broadcast_to(a, (n, a.shape[0])).copy()
    if a.shape != (n, width):
        raise ValueError(f"{what}: expected shape ({n}, {width}) or ({width},), got {a.shape}")
    return a


def _environments(env, n: int, rows) -> tuple[EnvironmentBatch, np.ndarray]:
    """The batch's air and each sample's row of it (one shared row for one Environment)."""
    if isinstance(env, EnvironmentBatch):
        if rows is not None:
            rows = np.ascontiguousarray(rows, dtype=np.int64)
            if rows.shape != (n,) or rows.min() < 0 or rows.max() >= env.wind.shape[0]:
                raise ValueError(f"env_rows: {n} rows of the environment batch are needed")
            return env, rows
        if env.wind.shape[0] != n:
            raise ValueError(f"env: an EnvironmentBatch of {n} samples is needed")
        return env, np.arange(n, dtype=np.int64)
    if isinstance(env, Environment):
        return stack_environments([env]), np.zeros(n, dtype=np.int64)
    raise TypeError("env: an Environment (shared) or an EnvironmentBatch (one per sample)")


def _output_grid(n, t0s, t_ends, per_sample, output_dt, t_grid, t0, t_end):
    if output_dt is not None and t_grid is not None:
        raise ValueError("give output_dt or t_grid, not both")
    if output_dt is not None:
        if per_sample:
            raise ValueError("an output grid needs one scalar t0 and t_end for the batch")
        if not output_dt > 0:
            raise ValueError("output_dt must be positive")
        n_out = int(math.floor((t_end - t0) / output_dt + 1e-9)) + 1
        grid = t0 + output_dt * np.arange(n_out)
        return grid, np.zeros(n, dtype=np.int64), np.full(n, n_out, dtype=np.int64)
    if t_grid is not None:
        grid = np.ascontiguousarray(t_grid, dtype=np.float64)
        if grid.ndim != 1 or not np.all(np.diff(grid) > 0):
            raise ValueError("t_grid must be a 1-D increasing array of times")
        starts = np.searchsorted(grid, t0s, side="left").astype(np.int64)
        stops = np.searchsorted(grid, t_ends, side="right").astype(np.int64)
        return grid, starts, stops
    return np.empty(0), np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)


def integrate_batch(
    model_name: str,
    y0s: np.ndarray,
    params: np.ndarray,
    env: Environment | EnvironmentBatch,
    t0: float | np.ndarray = 0.0,
    t_end: float | np.ndarray = 60.0,
    rtol: float = 1e-6,
    atol: float = 1e-6,
    max_step: float = 1.0,
    output_dt: float | None = None,
    *,
    max_steps: int = 100_000,
    max_nfev: int | np.ndarray | None = None,
    blowup: float = BLOWUP,
    threads: int | None = None,
    fill_nan: bool = True,
    t_grid: np.ndarray | None = None,
    event: int = EVENT_NONE,
    event_direction: int = 1,
    watch: bool = False,
    criteria_rows: np.ndarray | None = None,
    monitor: bool = False,
    env_rows: np.ndarray | None = None,
    knots: bool = True,
) -> BatchResult:
    """Integrate ``n`` independent samples of one model from ``t0`` to their stop.

    Parameters
    ----------
    model_name
        A model of the registry (``models/registry.py``).
    y0s, params
        Initial states (n, state) and parameter vectors (n, width), or one shared
        parameter vector.
    env
        The air: one :class:`Environment` shared by every sample, or an
        :class:`EnvironmentBatch` of one per sample (their own turbulence tables).
    t0, t_end
        Start and (absolute) end time, s: scalars, or (without ``output_dt``) arrays of
        one value per sample.
    rtol, atol, max_step
        As ``solve_ivp``: scalar tolerances and the largest step, s.
    output_dt
        Spacing of an output grid ``t0 + output_dt * i`` up to ``t_end``; ``None``: none.
    max_steps, max_nfev
        Accepted steps, and right-hand-side evaluations (scalar or per sample; default
        no limit), after which a sample stops with ``STATUS_MAX_STEPS``.
    blowup
        A state magnitude above this (or a non-finite state) is ``STATUS_FAILED``.
    threads
        Threads for the ``prange`` loop (default: numba's, all cores; 1: serial).
    fill_nan
        Fill the output rows a sample does not reach with NaN (default); ``False`` leaves
        them undefined, for callers that read only the rows each sample filled.
    t_grid
        An explicit, increasing output grid of absolute times (instead of
        ``output_dt``): sample ``j`` fills the grid points in ``[t0[j], t_end[j]]``.
    event, event_direction
        A stop event of ``integrate/events.py`` and its crossing direction (+1 up, -1
        down, 0 both): a sample it stops has status ``STATUS_EVENT``.
    watch
        Test each sample's criteria set at the output rows: a sample stops with
        ``STATUS_WATCH`` at the first row from which its criteria have held for the
        set's dwell.
    criteria_rows
        The packed criteria sets of the criteria event or the watch
        (``models.criteria.pack_set``), (n, ``criteria.PARAMS_SIZE``) or shared.
    monitor
        Follow the flight envelope (:attr:`BatchResult.monitors`, ``segment.MONITORS``)
        over the start, every accepted step end and the stop.
    env_rows
        With an :class:`EnvironmentBatch`: the row of it each sample flies in (default:
        row ``j`` for sample ``j``).
    knots
        End every step on the next knot of the wind (a turbulence-table sample, the
        discrete gust's start or end; default): needed where the model reads the air's
        acceleration, which has a kink there (``segment.StopRule``).
    """
    spec = MODELS.get(model_name) or get_model(model_name)
    state_size, n_params = spec.state_size, spec.n_params
    y0s = np.ascontiguousarray(y0s, dtype=np.float64)
    if y0s.ndim != 2 or y0s.shape[1] != state_size:
        raise ValueError(f"y0s: expected shape (n, {state_size}), got {y0s.shape}")
    n = y0s.shape[0]
    params = _per_sample(params, n, n_params, "params")
    envs, env_index = _environments(env, n, env_rows)
    per_sample = np.ndim(t0) > 0 or np.ndim(t_end) > 0
    t0s = np.ascontiguousarray(np.broadcast_to(np.asarray(t0, dtype=np.float64), (n,)))
    t_ends = np.ascontiguousarray(np.broadcast_to(np.asarray(t_end, dtype=np.float64), (n,)))
    if not np.all(t_ends > t0s):
        raise ValueError("t_end must be greater than t0")
    grid, row_starts, row_stops = _output_grid(
        n, t0s, t_ends, per_sample, output_dt, t_grid, t0, t_end
    )
    if watch and grid.shape[0] == 0:
        raise ValueError("the watch tests output rows: it needs output_dt or t_grid")
    if event not in EVENT_NAMES:
        raise ValueError(f"unknown stop event {event!r}")
    if event == EVENT_LINE_STRETCH and model_name != "pack":
        raise ValueError("the line-stretch event is the line-stretch (pack) model's")
    if criteria_rows is None:
        if event == EVENT_CRITERIA or watch:
            raise ValueError("a criteria event or watch needs its criteria_rows")
        criteria_rows = np.zeros(criteria.PARAMS_SIZE)
    crit = _per_sample(criteria_rows, n, criteria.PARAMS_SIZE, "criteria_rows")
    monitors = np.empty((n, MONITOR_SIZE))
    monitors[:, [MON_MIN_HEIGHT, MON_MIN_LOAD]] = np.inf
    monitors[:, [MON_MAX_LOAD, MON_MAX_ALPHA]] = -np.inf
    big = np.iinfo(np.int64).max
    max_nfevs = np.ascontiguousarray(
        np.broadcast_to(np.asarray(big if max_nfev is None else max_nfev, dtype=np.int64), (n,))
    )
    shape = (n, grid.shape[0], state_size)
    inputs = BatchInputs(
        y0s, params, t0s, t_ends, max_nfevs, crit, env_index, row_starts, row_stops
    )
    outputs = BatchOutputs(
        np.empty(n),
        np.empty((n, state_size)),
        np.empty(n, dtype=np.int64),
        np.empty(n, dtype=np.int64),
        np.empty(n, dtype=np.int64),
        np.empty(n, dtype=np.int64),
        np.empty(n, dtype=np.int64),
        np.full(shape, np.nan) if fill_nan else np.empty(shape),
        monitors,
    )
    opt = SolverOptions(float(rtol), float(atol), float(max_step), int(max_steps), float(blowup))
    stop = StopRule(
        int(event), int(event_direction), bool(watch), bool(monitor), spec.gravity_index,
        bool(knots),
    )  # fmt: skip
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
            kernel(spec.model_id, inputs, envs, opt, stop, grid, outputs)
        wall = time.perf_counter() - start
    finally:
        numba.set_num_threads(previous)
    return BatchResult(
        model_name,
        outputs.t_final,
        outputs.y_final,
        outputs.status,
        outputs.nfev,
        outputs.n_steps,
        outputs.n_rejected,
        grid,
        outputs.y_grid,
        outputs.n_rows,
        wall,
        row_starts,
        monitors if monitor else np.empty((n, 0)),
    )


def integrate_scenarios(
    scenarios,
    model: str = "multibody",
    *,
    output: bool = False,
    max_steps: int = 100_000,
    threads: int | None = None,
) -> BatchResult:
    """Integrate one sample per scenario from its ejection state (t = 0) to the ground.

    The scenarios may differ in anything but their ``integrator`` settings (one
    ``rtol``/``atol``/``max_step``/``t_end`` for the batch; method RK45); each flies in
    its own air.  With ``output=True`` the states on the ``output_dt`` grid are kept.
    """
    from airdropsim.models.air import environment
    from airdropsim.models.params import pack_params

    spec = get_model(model)
    if not scenarios:
        raise ValueError("no scenarios")
    ig = scenarios[0].integrator
    for s in scenarios[1:]:
        if s.integrator != ig:
            raise ValueError("all scenarios of a batch need the same integrator settings")
    if ig.method != "RK45":
        raise ValueError(f"the batch integrator is RK45 only (scenario asks {ig.method})")
    params = np.stack([pack_params(s) for s in scenarios])
    envs = [environment(s, ig.t_end) for s in scenarios]
    y0s = np.stack(
        [spec.initial_state(s, q, e) for s, q, e in zip(scenarios, params, envs, strict=True)]
    )
    return integrate_batch(
        spec.name,
        y0s,
        params,
        stack_environments(envs),
        0.0,
        ig.t_end,
        ig.rtol,
        ig.atol,
        ig.max_step,
        ig.output_dt if output else None,
        max_steps=max_steps,
        threads=threads,
    )


def uav_positions(model_name: str, y: np.ndarray, params: np.ndarray) -> np.ndarray:
    """Ground-frame UAV mass-centre positions (n, 3) of one state per sample."""
    spec = MODELS[model_name]
    y = np.atleast_2d(np.asarray(y, dtype=float))
    params = _per_sample(params, y.shape[0], spec.n_params, "params")
    return np.array([spec.uav_state(y[j], params[j]).r for j in range(y.shape[0])])
