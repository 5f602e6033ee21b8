"""Run a phase plan for a batch of samples on one engine: the mission sequence, once.

:func:`run_plan` takes the samples through the phases of a
:class:`~airdropsim.integrate.plan.Plan` together: each phase is one engine call
(``Engine.run(segment)``, ``integrate/engines.py``) for the samples still flying, and a
watch is the loop "criteria met -> held for the dwell, or lost -> watch again" over
calls for the samples still watching.  A sample that fails (ground contact where it is
not the end point, a horizon reached, a numerical failure) stops there with a category,
a mission outcome and a one-line reason; the others go on.  Every end is clipped to the
run's time limit (``mission.t_end``), and every sample keeps one evaluation budget
(``integrator.max_rhs_evaluations``) over the whole run.

Detection (``release.detection``; ``models/criteria.py``): ``"continuous"`` watches the
criteria on the dense output (located events); ``"sampled"`` tests them at the output
rows (``integrator.output_dt``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from airdropsim.integrate.engines import Engine, Outcome, Segment, Solver
from airdropsim.integrate.events import EVENT_CRITERIA
from airdropsim.integrate.plan import (
    DESCENT,
    FALL,
    Duration,
    Event,
    Phase,
    Plan,
    Trigger,
    Until,
    Watch,
)
from airdropsim.integrate.segment import (
    MON_MAX_ALPHA,
    MON_MAX_LOAD,
    MON_MIN_HEIGHT,
    MON_MIN_LOAD,
    MONITOR_SIZE,
    STATUS_EVENT,
    STATUS_GROUND,
    STATUS_T_END,
    STATUS_WATCH,
)
from airdropsim.integrate.stage_events import run_trigger
from airdropsim.models import criteria
from airdropsim.models.air import environment
from airdropsim.models.registry import MODELS, ModelSpec
from airdropsim.physics.environment import stack_environments
from airdropsim.scenario.schema import Scenario

__all__ = ["MAX_WATCH_CYCLES", "Run", "SegmentRecord", "run_plan"]

#: Most "criteria met, then lost within the dwell" cycles before a sample is declared stuck.
MAX_WATCH_CYCLES = 1000


@dataclass
class SegmentRecord:
    """One recorded segment of one sample: its phase label, model, rows and parameters."""

    phase: str
    model: ModelSpec
    p: np.ndarray
    t: np.ndarray
    y: np.ndarray


@dataclass
class Run:
    """The samples of one plan run: their current model, state and what happened.

    Per sample (index ``j``): ``t[j]``, ``y[j]`` (in the current model's layout),
    ``p[j]``; ``alive`` (still flying), ``done`` (reached the plan's end point);
    ``category``/``outcome``/``reason`` of a failure; ``events[j]`` (the mission's
    JSON-ready numbers), ``marks[j]`` (raw states at events), ``nfev[counter][j]``;
    ``data``: hand-off values shared between phases (per-sample arrays or lists).
    """

    plan: Plan
    scenarios: list[Scenario]
    descent: str
    engine: Engine
    record: bool
    n: int = 0
    spec: ModelSpec | None = None
    t: np.ndarray = field(default_factory=lambda: np.empty(0))
    y: np.ndarray = field(default_factory=lambda: np.empty((0, 0)))
    p: np.ndarray = field(default_factory=lambda: np.empty((0, 0)))
    envs: Any = None
    t_limit: np.ndarray = field(default_factory=lambda: np.empty(0))
    budget: np.ndarray = field(default_factory=lambda: np.empty(0, dtype=np.int64))
    alive: np.ndarray = field(default_factory=lambda: np.empty(0, dtype=bool))
    done: np.ndarray = field(default_factory=lambda: np.empty(0, dtype=bool))
    category: list[str] = field(default_factory=list)
    outcome: list[str] = field(default_factory=list)
    reason: list[str] = field(default_factory=list)
    events: list[dict] = field(default_factory=list)
    marks: list[dict] = field(default_factory=list)
    nfev: dict[str, np.ndarray] = field(default_factory=dict)
    monitors: np.ndarray = field(default_factory=lambda: np.empty((0, MONITOR_SIZE)))
    segments: list[list[SegmentRecord]] = field(default_factory=list)
    data: dict[str, Any] = field(default_factory=dict)
    phase: Phase | None = None

    # --- model and state ---------------------------------------------------------
    def model_of(self, phase: Phase) -> ModelSpec:
        if phase.model == DESCENT:
            return MODELS[self.descent]
        if phase.model == FALL:
            return MODELS[MODELS[self.descent].fall_model]
        return MODELS[phase.model]

    def switch(self, spec: ModelSpec, width: int | None = None) -> None:
        """Change every sample's model: ``y``/``p`` become arrays of the new layout."""
        self.spec = spec
        self.y = np.zeros((self.n, spec.state_size))
        self.p = np.zeros((self.n, width or spec.n_params))

    def live(self, idx: np.ndarray | None = None) -> np.ndarray:
        mask = self.alive & ~self.done
        return np.flatnonzero(mask) if idx is None else idx[mask[idx]]

    def used(self, j: int) -> int:
        return int(sum(c[j] for c in self.nfev.values()))

    # --- outcomes ---------------------------------------------------------------------
    def fail(self, j: int, category: str, outcome: str, reason: str) -> None:
        """Stop sample ``j``: failure ``category`` (Monte Carlo), mission ``outcome``."""
        self.alive[j] = False
        self.category[j] = category
        self.outcome[j] = outcome
        self.reason[j] = " ".join(str(reason).split())

    def ground(self, j: int, phase: str, t: float, category: str) -> None:
        self.events[j]["ground_impact"] = {"t": float(t), "phase": phase}
        self.fail(
            j, category, "ground_impact", f"ground contact in the {phase} phase at t = {t:.4g} s"
        )

    def numerical(self, j: int, phase: str, message: str) -> None:
        self.fail(j, "numerical", "numerical", f"{phase}: {message}")

    def solver(self, name: str) -> Solver:
        s = self.scenarios[0]
        if name == "flight":
            pu = s.flight.pullup
            return Solver(pu.method, pu.rtol, pu.atol, pu.max_step)
        ig = s.integrator
        return Solver(ig.method, ig.rtol, ig.atol, ig.max_step)

    # --- one engine call ------------------------------------------------------------
    def segment(
        self,
        phase: Phase,
        idx: np.ndarray,
        t1: np.ndarray,
        *,
        label: str | None = None,
        event: int = 0,
        direction: int = 1,
        watch: bool = False,
        rows: np.ndarray | None = None,
        grid_dt: float | None = None,
    ) -> tuple[np.ndarray, Outcome | None]:
        """Integrate samples ``idx`` of the current model to ``t1`` (clipped to the run's
        limit); returns ``(go, outcome)``: the samples actually integrated (a sample at
        its clipped end already is not) and their outcome.  ``t``/``y`` and the counters
        are advanced; records are kept when the run records."""
        t1 = np.minimum(np.broadcast_to(np.asarray(t1, dtype=float), idx.shape), self.t_limit[idx])
        go_mask = t1 > self.t[idx]
        go = idx[go_mask]
        if self.record:
            for j in idx[~go_mask]:  # an empty span: the start and end rows coincide
                self._keep(j, phase, label, np.array([self.t[j]] * 2), np.array([self.y[j]] * 2))
        if not go.size:
            return go, None
        t1 = t1[go_mask]
        dt = grid_dt
        if dt is None and (self.record or (watch and self.sampled)):
            dt = self.scenarios[0].integrator.output_dt
        grid = _multiples(self.t[go].min(), t1.max(), dt) if dt is not None else None
        budget = np.array([max(self.budget[j] - self.used(j), 1) for j in go], dtype=np.int64)
        seg = Segment(
            self.spec,
            self.y[go].copy(),
            self.p[go].copy(),
            self.envs,
            go.astype(np.int64),
            self.t[go].copy(),
            t1,
            self.solver(phase.solver),
            budget,
            event=event,
            direction=direction,
            watch=watch,
            criteria=rows,
            grid=grid,
            monitor=phase.monitor,
        )
        t0 = self.t[go].copy()
        y0 = self.y[go].copy()
        out = self.engine.run(seg)
        counter = self.nfev.setdefault(phase.counter, np.zeros(self.n, dtype=np.int64))
        for a, j in enumerate(go):
            counter[j] += int(out.nfev[a])
            self.t[j] = out.t[a]
            self.y[j] = out.y[a]
            if self.record:
                rt, ry = out.rows[a] if out.rows is not None else (np.empty(0), np.empty((0,)))
                inside = (rt > t0[a] + 1e-12) & (rt < out.t[a] - 1e-12) if rt.size else rt > 0
                t_rows = np.concatenate([[t0[a]], rt[inside], [out.t[a]]])
                y_rows = np.vstack(
                    [y0[a][None, :], ry[inside].reshape(-1, y0.shape[1]), out.y[a][None, :]]
                )
                self._keep(j, phase, label, t_rows, y_rows)
            if phase.monitor and out.monitors is not None:
                self._fold_monitors(j, out.monitors[a], phase.monitor_alpha)
            if self.used(j) > self.budget[j]:
                out.status[a] = 3  # the run's evaluation budget is spent
                out.messages[a] = (
                    f"step limit reached at t = {out.t[a]:.4g} s (integrator.max_rhs_evaluations)"
                )
        return go, out

    @property
    def sampled(self) -> bool:
        return self.scenarios[0].release.detection == "sampled"

    def _keep(self, j, phase, label, t_rows, y_rows) -> None:
        self.segments[j].append(
            SegmentRecord(label or phase.name, self.spec, self.p[j].copy(), t_rows, y_rows)
        )

    def _fold_monitors(self, j: int, new: np.ndarray, with_alpha: bool) -> None:
        m = self.monitors[j]
        m[MON_MIN_HEIGHT] = min(m[MON_MIN_HEIGHT], new[MON_MIN_HEIGHT])
        m[MON_MIN_LOAD] = min(m[MON_MIN_LOAD], new[MON_MIN_LOAD])
        m[MON_MAX_LOAD] = max(m[MON_MAX_LOAD], new[MON_MAX_LOAD])
        if with_alpha:
            m[MON_MAX_ALPHA] = max(m[MON_MAX_ALPHA], new[MON_MAX_ALPHA])

    def settle(self, phase: Phase, go: np.ndarray, out: Outcome, ok: tuple[int, ...]) -> np.ndarray:
        """Fail the samples whose outcome is not in ``ok``; return the rest of ``go``."""
        keep = []
        for a, j in enumerate(go):
            st = int(out.status[a])
            if st in ok:
                keep.append(j)
            elif st == STATUS_GROUND:
                self.ground(j, phase.name, float(out.t[a]), phase.on_ground)
            elif st == STATUS_T_END:
                keep.append(j)  # the caller decides what the end time means
            else:
                self.numerical(j, phase.name, out.messages[a])
        return np.array(keep, dtype=np.int64)


def _multiples(t0: float, t1: float, dt: float) -> np.ndarray:
    """Multiples of ``dt`` in ``[t0, t1]`` (the absolute output grid)."""
    k0 = math.floor(t0 / dt + 1e-9)
    k1 = math.floor(t1 / dt + 1e-9)
    grid = dt * np.arange(k0, k1 + 1)
    return grid[(grid >= t0 - 1e-12) & (grid <= t1 + 1e-12)]


# ----------------------------------------------------------------------- phase kinds
def _timed(run: Run, phase: Phase, idx: np.ndarray, t_end: np.ndarray) -> np.ndarray:
    """A phase that ends at a time (a span at or before its start is empty): returns the
    samples that reached it."""
    dt = phase.rows_dt(run, idx) if (phase.rows_dt is not None and run.record) else None
    go, out = run.segment(phase, idx, t_end, grid_dt=dt)
    if out is None:
        return idx
    kept = run.settle(phase, go, out, (STATUS_T_END,))
    return np.union1d(np.setdiff1d(idx, go), kept).astype(np.int64)


def _event(run: Run, phase: Phase, idx: np.ndarray) -> np.ndarray:
    stop = phase.stop
    go, out = run.segment(
        phase, idx, run.t[idx] + stop.timeout, event=stop.event, direction=stop.direction
    )
    reached = []
    if out is None:
        return np.empty(0, dtype=np.int64)
    category, outcome, what = stop.missing
    for a, j in enumerate(go):
        st = int(out.status[a])
        if st == STATUS_EVENT:
            reached.append(j)
        elif st == STATUS_GROUND:
            run.ground(j, phase.name, float(out.t[a]), phase.on_ground)
        elif st == STATUS_T_END:
            run.fail(j, category, outcome, f"{what} by t = {out.t[a]:.4g} s")
        else:
            run.numerical(j, phase.name, out.messages[a])
    return np.array(reached, dtype=np.int64)


def _ground(run: Run, phase: Phase, idx: np.ndarray) -> np.ndarray:
    stop = phase.stop
    go, out = run.segment(phase, idx, stop.horizon(run, idx))
    landed = []
    if out is None:
        return np.empty(0, dtype=np.int64)
    category, outcome = stop.at_horizon
    for a, j in enumerate(go):
        st = int(out.status[a])
        if st == STATUS_GROUND:
            landed.append(j)
            run.marks[j]["end"] = "ground"
        elif st == STATUS_T_END:
            if category:
                run.fail(j, category, outcome, stop.reason(run, j) if stop.reason else outcome)
            else:
                landed.append(j)
                run.marks[j]["end"] = "t_end"
        else:
            run.numerical(j, phase.name, out.messages[a])
    return np.array(landed, dtype=np.int64)


def _watch(run: Run, phase: Phase, idx: np.ndarray) -> np.ndarray:
    """The watch (module docstring); returns the samples whose criteria held.

    Leaves ``run.data["watch_met"]`` (the time the verified interval started) and the
    state at its end (the dwell's) in ``run.t``/``run.y``.
    """
    stop: Watch = phase.stop
    rows = stop.rows(run, idx)
    crit = np.zeros((run.n, criteria.PARAMS_SIZE))
    crit[idx] = rows
    horizon = np.full(run.n, np.inf)
    horizon[idx] = stop.horizon(run, idx)
    t_met = run.data.setdefault("watch_met", np.full(run.n, math.nan))
    y_met = run.data["watch_met_y"] = np.full_like(run.y, math.nan)
    category, outcome = stop.missing
    if run.sampled:
        go, out = run.segment(phase, idx, horizon[idx], watch=True, rows=crit[idx])
        held = []
        if out is None:
            for j in idx:
                run.fail(j, category, outcome, stop.reason(run, j, True))
            return np.empty(0, dtype=np.int64)
        for j in np.setdiff1d(idx, go):  # at or past its horizon when the watch starts
            run.fail(j, category, outcome, stop.reason(run, j, horizon[j] > run.t_limit[j]))
        for a, j in enumerate(go):
            st = int(out.status[a])
            if st == STATUS_WATCH:
                held.append(j)
                t_met[j] = out.t[a]
                y_met[j] = out.y[a]
            elif st in (STATUS_GROUND, STATUS_T_END):
                # the rows the watch saw, for the record detector's diagnosis
                t_rows, y_rows = out.rows[a]
                run.data.setdefault("watch_rows", {})[j] = (t_rows, y_rows, run.p[j].copy())
                if st == STATUS_GROUND:
                    run.ground(j, phase.name, float(out.t[a]), phase.on_ground)
                else:
                    by_limit = horizon[j] > run.t_limit[j]
                    run.fail(j, category, outcome, stop.reason(run, j, by_limit))
            else:
                run.numerical(j, phase.name, out.messages[a])
        return np.array(held, dtype=np.int64)
    event = EVENT_CRITERIA
    dwell = crit[:, criteria.ST_DWELL]
    pending = np.zeros(run.n, dtype=bool)
    pending[idx] = True
    pending &= run.alive
    searching = np.zeros(run.n, dtype=bool)
    from airdropsim.integrate.events import event_value
    from airdropsim.models.work import new_work
    from airdropsim.physics.environment import sample_environment

    work = new_work()
    for j in np.flatnonzero(pending):
        env = sample_environment(run.envs, j)
        v = event_value(
            event,
            run.spec.model_id,
            float(run.t[j]),
            np.ascontiguousarray(run.y[j]),
            run.p[j],
            env,
            crit[j],
            work,
        )
        searching[j] = v < 0.0
    held = np.zeros(run.n, dtype=bool)
    for _ in range(MAX_WATCH_CYCLES):
        look = np.flatnonzero(pending & searching & run.alive)
        if look.size:
            go, out = run.segment(
                phase, look, horizon[look], event=event, direction=1, rows=crit[look]
            )
            if out is not None:
                for a, j in enumerate(go):
                    st = int(out.status[a])
                    if st == STATUS_GROUND:
                        run.ground(j, phase.name, float(out.t[a]), phase.on_ground)
                    elif st == STATUS_T_END:
                        run.fail(
                            j, category, outcome, stop.reason(run, j, horizon[j] > run.t_limit[j])
                        )
                    elif st == STATUS_EVENT:
                        searching[j] = False
                    else:
                        run.numerical(j, phase.name, out.messages[a])
            for j in np.setdiff1d(look, go):  # at the time limit already
                run.fail(j, category, outcome, stop.reason(run, j, True))
        pending &= run.alive
        met = np.flatnonzero(pending)
        t_met[met] = run.t[met]
        y_met[met] = run.y[met]
        hold = met[dwell[met] > 0]
        if hold.size:
            clipped = run.t[hold] + dwell[hold] > run.t_limit[hold]
            label = stop.dwell_label or phase.name
            go, out = run.segment(
                phase,
                hold,
                run.t[hold] + dwell[hold],
                label=label,
                event=event,
                direction=-1,
                rows=crit[hold],
            )
            gone = {int(j): k for k, j in enumerate(hold)}
            if out is not None:
                for a, j in enumerate(go):
                    st = int(out.status[a])
                    lost_or_clipped = st == STATUS_EVENT or (
                        st == STATUS_T_END and clipped[gone[int(j)]]
                    )
                    if run.record and lost_or_clipped and run.segments[j]:
                        run.segments[j][-1].phase = phase.name  # not verified after all
                    if st == STATUS_GROUND:
                        run.ground(j, phase.name, float(out.t[a]), phase.on_ground)
                    elif st == STATUS_EVENT:
                        searching[j] = True  # lost within the dwell: watch again
                    elif st == STATUS_T_END and clipped[gone[int(j)]]:
                        run.fail(j, category, outcome, stop.reason(run, j, True))
                    elif st == STATUS_T_END:
                        pending[j] = False
                        held[j] = True
                    else:
                        run.numerical(j, phase.name, out.messages[a])
            for j in np.setdiff1d(hold, go if out is not None else np.empty(0, dtype=np.int64)):
                run.fail(j, category, outcome, stop.reason(run, j, True))
        instant = met[dwell[met] <= 0]
        pending[instant] = False
        held[instant] = True
        pending &= run.alive
        if not pending.any():
            return np.flatnonzero(held & run.alive)
    for j in np.flatnonzero(pending):
        run.numerical(j, phase.name, f"criteria lost {MAX_WATCH_CYCLES} times")
    return np.flatnonzero(held & run.alive)


def _run_phase(run: Run, phase: Phase) -> None:
    run.phase = phase
    idx = run.live()
    if phase.applies is not None and idx.size:
        idx = idx[np.asarray(phase.applies(run, idx), dtype=bool)]
    if not idx.size:
        return
    if phase.enter is not None:
        phase.enter(run, idx)
        idx = run.live(idx)
    spec = run.model_of(phase)
    if run.spec is not spec:
        raise ValueError(f"phase {phase.name}: its hand-off left the {run.spec.name} model")
    stop = phase.stop
    if isinstance(stop, (Duration, Until)):
        if isinstance(stop, Duration):
            t_end = run.t[idx] + np.asarray(stop.seconds(run, idx), dtype=float)
        else:
            t_end = np.asarray(stop.at(run, idx), dtype=float)
        flies = t_end > run.t[idx]  # a phase of no duration is skipped
        ended = _timed(run, phase, idx[flies], t_end[flies])
    elif isinstance(stop, Event):
        ended = _event(run, phase, idx)
    elif isinstance(stop, Watch):
        ended = _watch(run, phase, idx)
    elif isinstance(stop, Trigger):
        ended = run_trigger(run, phase, idx)
    else:
        ended = _ground(run, phase, idx)
        run.done[ended] = True
    ended = ended[run.alive[ended]] if len(ended) else np.empty(0, dtype=np.int64)
    if phase.leave is not None and ended.size:
        phase.leave(run, ended)


def run_plan(
    plan: Plan,
    scenarios: list[Scenario],
    descent: str,
    engine: Engine,
    *,
    record: bool = False,
    envs=None,
) -> Run:
    """Run ``plan`` for the samples ``scenarios`` (one each) with the descent model
    ``descent`` on ``engine``; ``record`` keeps every segment's rows (missions).

    ``envs``: their air (default: each scenario's own, over ``plan.air_duration``).
    Returns the :class:`Run` with every sample's end (``alive`` and ``done``, or the
    failure), its events, marks and counters.
    """
    n = len(scenarios)
    ig = scenarios[0].integrator
    for s in scenarios[1:]:
        if s.integrator != ig or s.flight.pullup != scenarios[0].flight.pullup:
            raise ValueError("all samples of a batch need the same solver settings")
    if envs is None:
        envs = stack_environments([environment(s, plan.air_duration(s)) for s in scenarios])
    run = Run(plan, list(scenarios), descent, engine, record, n=n, envs=envs)
    run.t = np.zeros(n)
    run.t_limit = np.array([plan.t_limit(s) for s in scenarios], dtype=float)
    run.budget = np.array([s.integrator.max_rhs_evaluations for s in scenarios], dtype=np.int64)
    run.alive = np.ones(n, dtype=bool)
    run.done = np.zeros(n, dtype=bool)
    run.category = [""] * n
    run.outcome = [""] * n
    run.reason = [""] * n
    run.events = [{} for _ in range(n)]
    run.marks = [{} for _ in range(n)]
    run.nfev = {"descent": np.zeros(n, dtype=np.int64), "fall": np.zeros(n, dtype=np.int64)}
    run.monitors = np.empty((n, MONITOR_SIZE))
    run.monitors[:, [MON_MIN_HEIGHT, MON_MIN_LOAD]] = np.inf
    run.monitors[:, [MON_MAX_LOAD, MON_MAX_ALPHA]] = -np.inf
    run.segments = [[] for _ in range(n)]
    start = time.perf_counter()
    plan.start(run)
    for phase in plan.phases:
        _run_phase(run, phase)
    for j in np.flatnonzero(run.alive & ~run.done):
        run.done[j] = True
    for j in range(n):
        if run.alive[j]:
            run.outcome[j] = plan.success
    run.data["wall_time"] = time.perf_counter() - start
    return run
