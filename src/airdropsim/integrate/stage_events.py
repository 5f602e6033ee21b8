"""Canopy stage changes as events of a phase plan (``[[parachute.stages]]``).

Every plan that flies a canopy carries, after the first stage's opening and before its
descent phase, a pair of phases for each later stage ``k`` (``scenario/stages.py``):

* ``descent`` under stage ``k - 1``, ended by stage ``k``'s trigger (:class:`Trigger`:
  a time after line stretch or after the stage before, or the UAV's height or descent
  rate falling to the trigger value, a continuous criteria event located on the dense
  output by either engine);
* ``inflation`` of stage ``k`` over its filling time.

At the trigger the parameter vector becomes ``models.stages.stage_params(s, k)`` with
the inflation slots of ``stage_inflation`` (the filling starts at the event) and the
model's state is rebuilt from the UAV's state and the canopy's direction and rate
(``from_uav``: the stage's geometry and masses; the canopy modes start undeformed).
Stage ``k + 1``'s trigger is armed once stage ``k`` is fully open.  The samples with
fewer stages skip these phases, so a run without stages (or with one) is unchanged to
the bit.  ``events["stages"]`` records each stage's opening: the time, height, airspeed
and density at its trigger, its filling and the Pflanz estimate
(``models.stages.stage_opening_estimate``); ``analysis/stages.py`` adds the simulated
peak.  docs/mission.md, "Staged canopies".
"""

from __future__ import annotations

import math

import numpy as np

from airdropsim.integrate.events import EVENT_CRITERIA, event_value
from airdropsim.integrate.plan import DESCENT, Duration, Phase, Trigger
from airdropsim.integrate.segment import STATUS_EVENT, STATUS_GROUND, STATUS_T_END
from airdropsim.models import criteria
from airdropsim.models import layout as L
from airdropsim.models.linalg import cross3
from airdropsim.models.stages import (
    stage_count,
    stage_inflation,
    stage_name,
    stage_opening_estimate,
    stage_params,
    trigger_set,
    trigger_time,
)
from airdropsim.models.work import new_work
from airdropsim.physics.environment import air_density, sample_environment, wind_velocity
from airdropsim.scenario.stages import MAX_STAGES, TRIGGER_UNITS

__all__ = [
    "first_stage_opens",
    "opened_stage_params",
    "run_trigger",
    "stage_phases",
    "stage_start_params",
    "state_under_stage",
]


def stage_start_params(scenario) -> np.ndarray:
    """The parameter vector a run starts with: the first stage's (``pack_params`` of a
    scenario without stages)."""
    return stage_params(scenario, 0)


def opened_stage_params(scenario, k: int, t_open: float, speed: float):
    """Stage ``k`` fired at ``t_open`` (s) at the airspeed ``speed`` (m/s): its parameter
    vector with the inflation slots of its filling (which starts at ``t_open``), its
    filling time (0 without the reduced-order inflation) and its ``StageInflation``."""
    opening = stage_inflation(scenario, k, max(speed, 0.1))
    p_new = stage_params(scenario, k).copy()
    t_f = opening.fill_time if scenario.inflation.model == "reduced_order" else 0.0
    if t_f > 0:
        p_new[L.P_INFL_T0] = t_open
        p_new[L.P_INFL_TF] = t_f
        p_new[L.P_INFL_EXP] = opening.growth_exponent
        p_new[L.P_INFL_F0] = opening.initial_fraction
        p_new[L.P_INFL_MOMENTUM] = 1.0 if scenario.inflation.added_mass_momentum else 0.0
    return p_new, t_f, opening


def state_under_stage(spec, y_old: np.ndarray, p_old: np.ndarray, p_new: np.ndarray):
    """The model's state under a new stage's parameters ``p_new``: rebuilt from the
    UAV's state and the canopy's direction and rate in ``y_old`` (``from_uav``: the
    stage's geometry and masses; the canopy modes start undeformed)."""
    u = spec.uav_state(y_old, p_old)
    r_can, v_can = spec.canopy_state(y_old, p_old)
    d = r_can - u.r
    dist = float(np.linalg.norm(d))
    if dist > 1e-9:
        axis = -d / dist
        omega = cross3(d, v_can - u.v) / dist**2
    else:  # a model whose canopy is the point itself
        axis, omega = np.array([0.0, -1.0, 0.0]), np.zeros(3)
    return spec.from_uav(u, axis, omega, p_new)


def _opening_record(run, j: int, k: int, opening, fill: float, f0: float, speed, rho) -> dict:
    """The ``events["stages"]`` record of stage ``k`` of sample ``j`` opening now
    (``opening``: its ``StageInflation`` at the airspeed ``speed``)."""
    s = run.scenarios[j]
    # the estimate of the opening the run flies (none for a canopy open from the start)
    flies = fill > 0 or opening.fill_time <= 0
    est = stage_opening_estimate(s, k, max(speed, 0.1), rho) if flies else None
    return {
        "index": k,
        "name": opening.name,
        "trigger": opening.trigger,
        "trigger_value": opening.trigger_value,
        "t": float(run.t[j]),
        "height": None,
        "airspeed": float(speed),
        "density": float(rho),
        "drag_area": opening.drag_area,
        "previous_drag_area": opening.previous_drag_area,
        "fill_time": float(fill),
        "initial_fraction": float(f0),
        "growth_exponent": opening.growth_exponent,
        "pflanz": est,
    }


def _air(run, j: int, y: np.ndarray, p: np.ndarray):
    u = run.spec.uav_state(y, p)
    env = sample_environment(run.envs, j)
    wind = wind_velocity(env, float(run.t[j]), float(u.r[1]))
    speed = float(np.linalg.norm(u.v - wind))
    return u, speed, float(air_density(env, float(u.r[1])))


def first_stage_opens(run, j: int, fill_time: float, f0: float) -> None:
    """Record stage 0's opening at the current state of sample ``j`` (a scenario with a
    stage list only): at line stretch, or at the start of a descent."""
    s = run.scenarios[j]
    t_open = run.data.setdefault("stage_t", np.full(run.n, math.nan))
    t_ls = run.data.setdefault("stage_t_ls", np.full(run.n, math.nan))
    t_open[j] = t_ls[j] = float(run.t[j])
    if not s.parachute.stages:
        return
    u, speed, rho = _air(run, j, run.y[j], run.p[j])
    opening = stage_inflation(s, 0, max(speed, 0.1))
    rec = _opening_record(run, j, 0, opening, fill_time, f0, speed, rho)
    rec["height"] = float(u.r[1])
    run.events[j]["stages"] = [rec]


def _has_stage(k: int, filling: bool = False):
    """Whether stage ``k``'s trigger (or, ``filling``, its inflation) is ahead of each
    sample: the sample has the stage, and it had not fired when the run started
    (``run.data["stage_opened"]``: the stage open at the start, a run from a mid-flight
    state; absent, stage 0).  A stage open at the start whose filling is still under way
    (``stage_fill`` > 0) flies the rest of its inflation.  No stage after
    ``run.data["stage_last"]`` fires (when set: a run from a stream whose canopy stayed in
    a stage its rules had left, ``predict/stages.py``)."""

    def applies(run, idx):
        opened = run.data.get("stage_opened")
        last = run.data.get("stage_last")
        out = np.zeros(len(idx), dtype=bool)
        for a, j in enumerate(idx):
            if stage_count(run.scenarios[j]) <= k or (last is not None and k > last[j]):
                continue
            k0 = 0 if opened is None else int(opened[j])
            out[a] = k > k0 or (filling and k == k0 and run.data["stage_fill"][j] > 0)
        return out

    return applies


def _trigger_at(k: int):
    def at(run, idx):
        return np.array(
            [
                trigger_time(run.scenarios[j], k, run.data["stage_t_ls"][j], run.data["stage_t"][j])
                for j in idx
            ],
            dtype=float,
        )

    return at


def _trigger_rows(k: int):
    def rows(run, idx):
        out = np.zeros((len(idx), criteria.PARAMS_SIZE))
        for a, j in enumerate(idx):
            c = trigger_set(run.scenarios[j], k)
            if c is not None:
                out[a] = c
        return out

    return rows


def _trigger_reason(k: int):
    def reason(run, j: int) -> str:
        st = run.scenarios[j].parachute.stages[k]
        name = stage_name(run.scenarios[j], k)
        unit = TRIGGER_UNITS[st.trigger]
        return f"stage {k} ({name}) {st.trigger} trigger at {st.trigger_value:g} {unit}"

    return reason


def _stage_fires(k: int):
    """Stage ``k``'s trigger fired: its parameters, its inflation, the state rebuilt."""

    def leave(run, idx) -> None:
        spec = run.spec
        fill = run.data.setdefault("stage_fill", np.zeros(run.n))
        for j in idx:
            s = run.scenarios[j]
            y_old, p_old = run.y[j].copy(), run.p[j].copy()
            u, speed, rho = _air(run, j, y_old, p_old)
            t = float(run.t[j])
            p_new, t_f, opening = opened_stage_params(s, k, t, speed)
            run.y[j] = state_under_stage(spec, y_old, p_old, p_new)
            run.p[j] = p_new
            fill[j] = t_f
            run.data["stage_t"][j] = t
            rec = _opening_record(run, j, k, opening, t_f, opening.initial_fraction, speed, rho)
            rec["height"] = float(u.r[1])
            run.events[j].setdefault("stages", []).append(rec)

    return leave


def _stage_open(k: int):
    def leave(run, idx) -> None:
        for j in idx:
            if run.data["stage_fill"][j] > 0:
                run.events[j]["stages"][k]["t_full_open"] = float(run.t[j])

    return leave


def stage_phases(
    horizon, on_ground: str = "ground_impact", lands: bool = False
) -> tuple[Phase, ...]:
    """The stage phases of a plan (module docstring); ``horizon(run, idx)``: the latest
    time a stage may wait for its trigger; ``on_ground``: the failure category of ground
    contact, or ``lands``: ground contact is the plan's end point."""
    phases = []
    for k in range(1, MAX_STAGES):
        phases.append(
            Phase(
                "descent",
                DESCENT,
                Trigger(
                    _trigger_at(k),
                    _trigger_rows(k),
                    horizon,
                    ("no_stage", "t_end"),
                    _trigger_reason(k),
                    lands,
                ),
                leave=_stage_fires(k),
                applies=_has_stage(k),
                on_ground=on_ground,
            )
        )
        phases.append(
            Phase(
                "inflation",
                DESCENT,
                Duration(lambda run, idx: np.array([run.data["stage_fill"][j] for j in idx])),
                leave=_stage_open(k),
                applies=_has_stage(k, filling=True),
                on_ground=on_ground,
                rows_dt=_fill_rows_dt,
            )
        )
    return tuple(phases)


def _fill_rows_dt(run, idx) -> float:
    fills = [run.data["stage_fill"][j] for j in idx if run.data["stage_fill"][j] > 0]
    return min(run.scenarios[0].integrator.output_dt, min(fills, default=1.0) / 50.0)


def run_trigger(run, phase: Phase, idx: np.ndarray) -> np.ndarray:
    """A canopy stage's trigger (``plan.Trigger``); returns the samples where it fired.

    A timed trigger ends a segment at its time; a trigger on the state is the criteria
    event crossing up (located on the dense output, as the release watch), or fires at
    once when its criterion holds already at the start.
    """
    stop: Trigger = phase.stop
    at = np.asarray(stop.at(run, idx), dtype=float)
    rows = np.asarray(stop.rows(run, idx), dtype=float)
    horizon = np.asarray(stop.horizon(run, idx), dtype=float)
    category, outcome = stop.missing
    fired: list[int] = []
    timed = np.isfinite(at)
    # a timed trigger beyond the horizon is missed at the horizon
    late = timed & (at > horizon)
    ends = np.where(timed & ~late, at, horizon)
    due = idx[timed & ~late & (at <= run.t[idx])]  # at or before the start: at once
    fired.extend(int(j) for j in due)
    now = np.zeros(len(idx), dtype=bool)
    work = new_work()
    for a, j in enumerate(idx):
        if timed[a]:
            continue
        env = sample_environment(run.envs, int(j))
        v = event_value(
            EVENT_CRITERIA,
            run.spec.model_id,
            float(run.t[j]),
            np.ascontiguousarray(run.y[j]),
            run.p[j],
            env,
            rows[a],
            work,
        )
        now[a] = v >= 0.0
    fired.extend(int(j) for j in idx[now])
    for kind in ("timed", "state"):
        sel = (timed & ~np.isin(idx, due)) if kind == "timed" else (~timed & ~now)
        look = idx[sel]
        if not look.size:
            continue
        if kind == "timed":
            go, out = run.segment(phase, look, ends[sel])
        else:
            go, out = run.segment(
                phase, look, ends[sel], event=EVENT_CRITERIA, direction=1, rows=rows[sel]
            )
        gone = {int(j): a for a, j in enumerate(idx)}
        if out is not None:
            for a, j in enumerate(go):
                st = int(out.status[a])
                b = gone[int(j)]
                if st == STATUS_GROUND and stop.lands:
                    run.done[j] = True
                    run.marks[j]["end"] = "ground"
                elif st == STATUS_GROUND:
                    run.ground(j, phase.name, float(out.t[a]), phase.on_ground)
                    run.reason[j] = f"{run.reason[j]}, before {stop.reason(run, j)}"
                elif st == STATUS_EVENT:
                    fired.append(int(j))
                elif st == STATUS_T_END and timed[b] and not late[b] and out.t[a] >= at[b]:
                    fired.append(int(j))
                elif st == STATUS_T_END:
                    why = f"no {stop.reason(run, j)} by t = {out.t[a]:.4g} s"
                    run.fail(j, category, outcome, why)
                else:
                    run.numerical(j, phase.name, out.messages[a])
        for j in np.setdiff1d(look, go if out is not None else np.empty(0, dtype=np.int64)):
            run.fail(j, category, outcome, f"no {stop.reason(run, j)} by t = {run.t[j]:.4g} s")
    return np.array(sorted(fired), dtype=np.int64)
