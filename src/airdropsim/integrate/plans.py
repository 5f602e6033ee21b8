"""The plans of the house: each a list of phase rows over the hand-offs of ``handoffs.py``.

``mission_plan``
    The whole airdrop (``simulate --mission``, CARP, the Monte Carlo end point
    ``level_flight``): ejection -> line_stretch -> inflation -> descent -> release ->
    wing_deployment -> pull_up -> level_flight; ground contact anywhere before level
    flight is the failure.  With ``mission.end_point = "ground"`` (a payload) the
    descent runs to the ground instead.
``folded_fall_plan``
    The Monte Carlo end point ``folded_fall``: the descent from the ``[deployment]``
    state (canopy inflated, the paper's hand-off) to the release, the mechanism delay,
    and the folded UAV's fall to the ground.
``descent_plan``
    ``simulate``: the descent alone, to ground contact or ``integrator.t_end``.

Phase dynamics and the mission's events are described in ``docs/mission.md``.
"""

from __future__ import annotations

import math

import numpy as np

from airdropsim.integrate import handoffs as H
from airdropsim.integrate.events import EVENT_LINE_STRETCH
from airdropsim.integrate.plan import (
    DESCENT,
    FALL,
    Duration,
    Event,
    Ground,
    Phase,
    Plan,
    Until,
    Watch,
)
from airdropsim.integrate.stage_events import first_stage_opens, stage_phases, stage_start_params
from airdropsim.models import criteria
from airdropsim.models import layout as L
from airdropsim.models.registry import MODELS
from airdropsim.models.stages import stage_inflation
from airdropsim.physics.environment import sample_environment
from airdropsim.scenario.inflated_state import load_inflated_state

__all__ = [
    "LINE_STRETCH_TIMEOUT",
    "RELEASE_NOT_HELD",
    "descent_plan",
    "folded_fall_plan",
    "mission_plan",
    "no_level_flight_reason",
    "release_rows",
]

#: Seconds the line stretch may take before the sample is declared stuck.
LINE_STRETCH_TIMEOUT = 60.0

#: Why there is no release when ``mission.t_end`` comes first.
RELEASE_NOT_HELD = "the release criteria did not hold for release.dwell before mission.t_end"


def no_level_flight_reason(duration: float, t_limit: float, by_limit: bool) -> str:
    """Why there is no verified level flight."""
    if by_limit:
        return f"no verified level flight before mission.t_end = {t_limit:g} s"
    return f"no level flight within flight.pullup.duration = {duration:g} s"


def release_rows(run, idx) -> np.ndarray:
    """The packed release criteria (``models.criteria.release_set``) of samples idx."""
    out = np.empty((len(idx), criteria.PARAMS_SIZE))
    for a, j in enumerate(idx):
        r = run.scenarios[j].release
        out[a] = criteria.release_set(
            r.pitch_max,
            r.hanging_pitch,
            r.along_track_speed_max,
            r.cross_track_speed_max,
            r.descent_rate_min,
            r.descent_rate_max,
            r.velocity_frame == "air",
            r.dwell,
            r.watch_interval,
        )
    return out


def _level_rows(run, idx) -> np.ndarray:
    out = np.empty((len(idx), criteria.PARAMS_SIZE))
    for a, j in enumerate(idx):
        pu = run.scenarios[j].flight.pullup
        start = run.data["flight"][j]
        out[a] = criteria.level_set(
            pu.level_gamma,
            pu.level_rate,
            start.t_engage,
            pu.level_dwell,
            run.scenarios[j].release.watch_interval,
        )
    return out


def _each(values):
    return lambda run, idx: np.array([values(run, j) for j in idx], dtype=float)


# ----------------------------------------------------------------- the hand-offs
def _start_at_ejection(run) -> None:
    """Every sample at ejection (t = 0): the folded UAV with the stowed pack."""
    external = run.scenarios[0].inflation.external_state
    p = np.stack([stage_start_params(s) for s in run.scenarios])
    run.data["p"] = p
    if external:
        _start_inflated(run, load_inflated_state(external), p)
        return
    run.data["p_free"] = np.stack([H.free_uav_params(q) for q in p])
    p_stowed = np.stack([H.free_uav_params(q, pack_mass=q[L.P_M_CHUTE]) for q in p])
    run.switch(MODELS["rigid"])
    run.p[:] = p_stowed
    for j, s in enumerate(run.scenarios):
        run.y[j] = H.ejection_state(s, p_stowed[j])


def _start_inflated(run, state, p) -> None:
    """Every sample at an externally computed inflated state (the descent model)."""
    spec = MODELS[run.descent]
    run.switch(spec)
    run.p[:] = p
    run.t[:] = state.t
    for j, s in enumerate(run.scenarios):
        env = sample_environment(run.envs, j)
        run.y[j] = H.initial_state_from_inflated(s, run.descent, state, p[j], env)
        run.events[j]["initial_state_file"] = state.source
        first_stage_opens(run, j, 0.0, 1.0)
    run.data["skip_front"] = True


def _start_deployed(run) -> None:
    """Every sample at the ``[deployment]`` state with the canopy inflated (t = 0)."""
    spec = MODELS[run.descent]
    run.switch(spec)
    for j, s in enumerate(run.scenarios):
        run.p[j] = stage_start_params(s)
        run.y[j] = spec.initial_state(s, run.p[j], sample_environment(run.envs, j))
        first_stage_opens(run, j, 0.0, 1.0)


def _pack_out(run, idx) -> None:
    """The pack leaves the tail: the line-stretch model (``models/pack.py``)."""
    y_free = run.y.copy()
    p_stowed = run.p.copy()
    run.switch(MODELS["pack"])
    for j in idx:
        run.p[j] = run.data["p_free"][j]
        run.y[j] = H.line_stretch_state(run.scenarios[j], y_free[j], p_stowed[j], run.p[j])


def _snatch(run, idx) -> None:
    """Line stretch: the snatch and the inflation schedule; the descent model from here."""
    y_pack = run.y.copy()
    spec = MODELS[run.descent]
    run.switch(spec)
    t_fill = run.data.setdefault("t_fill", np.zeros(run.n))
    for j in idx:
        env = sample_environment(run.envs, j)
        hand = H.line_stretch_handoff(
            run.scenarios[j], run.descent, run.data["p"][j], run.data["p_free"][j], y_pack[j],
            float(run.t[j]), env,
        )  # fmt: skip
        run.y[j], run.p[j], t_fill[j] = hand.y, hand.p, hand.fill_time
        run.events[j]["line_stretch"] = hand.line_stretch
        run.events[j]["inflation"] = hand.inflation
        run.marks[j]["line_stretch_t"] = float(run.t[j])
        first_stage_opens(run, j, hand.fill_time, hand.inflation["initial_area_fraction"])


def _fully_open(run, idx) -> None:
    for j in idx:
        if run.data["t_fill"][j] > 0:
            run.events[j]["inflation"]["t_full_open"] = float(run.t[j])


def _released(run, idx) -> None:
    """The release criteria held: the release point (the end of the verified dwell)."""
    for j in idx:
        dwell = run.scenarios[j].release.dwell
        t_met = float(run.data["watch_met"][j])
        run.events[j]["criteria_met"] = {"t": t_met, "t_verified": float(run.t[j]), "dwell": dwell}
        run.marks[j]["release"] = (float(run.t[j]), run.y[j].copy(), run.p[j].copy())


def _delay_starts(run, idx) -> None:
    for j in idx:
        run.events[j]["mechanism_delay"] = float(run.scenarios[j].release.mechanism_delay)


def _cut_to_flight(run, idx) -> None:
    """The riser and straps cut: the UAV alone, wings unfolding (``models/flight.py``)."""
    spec = run.spec
    y_desc, p_desc = run.y.copy(), run.p.copy()
    starts = run.data.setdefault("flight", {})
    cut_state = {}
    for j in idx:
        u = spec.uav_state(y_desc[j], p_desc[j])
        t = float(run.t[j])
        starts[j] = H.flight_start(run.scenarios[j], u, t)
        state = starts[j].release_state
        run.events[j]["cut"] = {
            "t": t,
            "height": float(u.r[1]),
            "state": {k: (v.tolist() if hasattr(v, "tolist") else v) for k, v in state.items()},
        }
        run.marks[j]["cut"] = (t, u)
        r_can, v_can = spec.canopy_state(y_desc[j], p_desc[j])
        run.marks[j]["canopy_at_cut"] = (
            t,
            np.concatenate([r_can, v_can]),
            H.canopy_debris_params(p_desc[j]),
        )
        cut_state[j] = starts[j]
    flight = MODELS["flight"]
    run.switch(flight)
    for j in idx:
        run.y[j] = cut_state[j].y
        run.p[j] = cut_state[j].p


def _latched(run, idx) -> None:
    for j in idx:
        start = run.data["flight"][j]
        run.events[j]["wings_latched"] = {"t": float(run.t[j]), "height": float(run.y[j][1])}
        run.events[j]["alpha_stall"] = start.alpha_stall


def _level(run, idx) -> None:
    for j in idx:
        pu = run.scenarios[j].flight.pullup
        t_met = float(run.data["watch_met"][j])
        run.events[j]["level_flight"] = {
            "t": t_met,
            "t_verified": float(run.t[j]),
            "height": float(run.y[j][1]),
            "dwell": pu.level_dwell,
        }
        run.marks[j]["level"] = (t_met, run.data["watch_met_y"][j].copy(), run.p[j].copy())


def _landed(run, idx) -> None:
    for j in idx:
        run.events[j]["landing"] = {"t": float(run.t[j])}
        run.marks[j]["impact"] = (float(run.t[j]), run.y[j].copy(), run.p[j].copy())


def _cut_to_fall(run, idx) -> None:
    """The cut for the folded fall: the UAV alone, a free folded body."""
    spec = run.spec
    fall = MODELS[spec.fall_model]
    y_desc, p_desc = run.y.copy(), run.p.copy()
    run.switch(fall)
    for j in idx:
        u = spec.uav_state(y_desc[j], p_desc[j])
        run.marks[j]["cut"] = (float(run.t[j]), u)
        run.p[j] = H.uav_only_params(p_desc[j])
        run.y[j] = H.folded_fall_state(u, run.p[j], fall.name)


def _impact(run, idx) -> None:
    for j in idx:
        run.marks[j]["impact"] = (float(run.t[j]), run.y[j].copy(), run.p[j].copy())


def _not_external(run, idx):
    """The front of the mission (ejection to inflation) is skipped after a start from an
    externally computed inflated state."""
    return np.full(len(idx), not run.data.get("skip_front", False))


# ----------------------------------------------------------------------- the plans
def _mission_front() -> tuple[Phase, ...]:
    return (
        Phase(
            "ejection",
            "rigid",
            Duration(_each(lambda run, j: run.scenarios[j].mission.pack_release_delay)),
            applies=_not_external,
        ),
        Phase(
            "line_stretch",
            "pack",
            Event(
                EVENT_LINE_STRETCH,
                1,
                LINE_STRETCH_TIMEOUT,
                ("numerical", "t_end", "no line stretch"),
            ),
            enter=_pack_out,
            leave=_snatch,
            applies=_not_external,
        ),
        Phase(
            "inflation",
            DESCENT,
            Duration(_each(lambda run, j: run.data["t_fill"][j])),
            leave=_fully_open,
            applies=_not_external,
            rows_dt=lambda run, idx: min(
                run.scenarios[0].integrator.output_dt,
                min((run.data["t_fill"][j] for j in idx if run.data["t_fill"][j] > 0), default=1.0)
                / 50.0,
            ),
        ),
    )


def mission_plan(end_point: str = "level_flight", hold: bool = True) -> Plan:
    """The whole airdrop to level flight (``hold``: and ``mission.level_flight_hold``), or
    for ``end_point = "ground"`` the payload's descent to the ground."""
    release_watch = Watch(
        "release",
        release_rows,
        lambda run, idx: run.t_limit[idx],
        ("no_release", "t_end"),
        lambda run, j, by_limit: RELEASE_NOT_HELD,
    )
    if end_point == "ground":
        descent = Phase(
            "descent",
            DESCENT,
            Ground(
                lambda run, idx: run.t_limit[idx],
                ("no_impact", "t_end"),
                lambda run, j: "mission.t_end before ground contact",
            ),
            leave=_landed,
        )
        staged = stage_phases(lambda run, idx: run.t_limit[idx])
        phases = (*_mission_front(), *staged, descent)
        success = "landed"
    else:
        flight = (
            Phase("descent", DESCENT, release_watch, leave=_released, on_ground="no_release"),
            Phase(
                "release",
                DESCENT,
                Duration(_each(lambda run, j: run.scenarios[j].release.mechanism_delay)),
                enter=_delay_starts,
                counter="fall",
                on_ground="ground_before_cut",
            ),
            Phase(
                "wing_deployment",
                "flight",
                Until(_each(lambda run, j: run.data["flight"][j].t_latch)),
                enter=_cut_to_flight,
                leave=_latched,
                solver="flight",
                counter="fall",
                monitor=True,
                monitor_alpha=False,
            ),
            Phase(
                "pull_up",
                "flight",
                Watch(
                    "level",
                    _level_rows,
                    _each(
                        lambda run, j: (
                            run.data["flight"][j].t_cut + run.scenarios[j].flight.pullup.duration
                        )
                    ),
                    ("no_level_flight", "no_level_flight"),
                    lambda run, j, by_limit: no_level_flight_reason(
                        run.scenarios[j].flight.pullup.duration, run.t_limit[j], by_limit
                    ),
                    dwell_label="level_flight",
                ),
                leave=_level,
                solver="flight",
                counter="fall",
                monitor=True,
            ),
        )
        if hold:
            flight = (
                *flight,
                Phase(
                    "level_flight",
                    "flight",
                    Duration(_each(lambda run, j: run.scenarios[j].mission.level_flight_hold)),
                    solver="flight",
                    counter="fall",
                    monitor=True,
                ),
            )
        staged = stage_phases(lambda run, idx: run.t_limit[idx])
        phases = (*_mission_front(), *staged, *flight)
        success = "level_flight"
    return Plan(
        f"mission_{end_point}",
        phases,
        _start_at_ejection,
        lambda s: s.mission.t_end,
        lambda s: s.mission.t_end,
        success,
    )


def folded_fall_plan() -> Plan:
    """Descent from the deployment state to the release, the delay, the folded fall."""

    def still_up(run, j):
        t_end = run.scenarios[j].integrator.t_end
        return (
            f"still {run.y[j][1]:.4g} m above the ground {t_end:g} s after the cut "
            "(raise integrator.t_end)"
        )

    staged = stage_phases(
        lambda run, idx: np.array([run.scenarios[j].integrator.t_end for j in idx]),
        on_ground="no_release",
    )
    phases = (
        *staged,
        Phase(
            "descent",
            DESCENT,
            Watch(
                "release",
                release_rows,
                lambda run, idx: np.array([run.scenarios[j].integrator.t_end for j in idx]),
                ("no_release", "t_end"),
                lambda run, j, by_limit: "descent ended by integrator.t_end",
            ),
            leave=_released,
            on_ground="no_release",
        ),
        Phase(
            "release",
            DESCENT,
            Duration(_each(lambda run, j: run.scenarios[j].release.mechanism_delay)),
            counter="fall",
            on_ground="ground_before_cut",
        ),
        Phase(
            "folded_fall",
            FALL,
            Ground(
                lambda run, idx: (
                    run.t[idx] + np.array([run.scenarios[j].integrator.t_end for j in idx])
                ),
                ("no_impact", "t_end"),
                still_up,
            ),
            enter=_cut_to_fall,
            leave=_impact,
            counter="fall",
        ),
    )
    return Plan(
        "folded_fall",
        phases,
        _start_deployed,
        lambda s: math.inf,
        lambda s: 2.0 * s.integrator.t_end,
        "impact",
    )


def _first_stage_fill(s, p: np.ndarray, t0: float) -> tuple[float, float]:
    """A descent that starts with the first stage of a stage list opening: its own
    ``fill_time`` (a drogue deployed at the start state) sets the inflation slots of
    ``p`` in place; without one the canopy is open from the start, as the single
    canopy's.  Returns the filling time and the initial fraction."""
    stages = s.parachute.stages
    if not stages or stages[0].fill_time <= 0 or s.inflation.model != "reduced_order":
        return 0.0, 1.0
    opening = stage_inflation(s, 0, 1.0)  # its own filling time: the speed is not read
    p[L.P_INFL_T0] = t0
    p[L.P_INFL_TF] = opening.fill_time
    p[L.P_INFL_EXP] = opening.growth_exponent
    p[L.P_INFL_F0] = opening.initial_fraction
    p[L.P_INFL_MOMENTUM] = 1.0 if s.inflation.added_mass_momentum else 0.0
    return opening.fill_time, opening.initial_fraction


def descent_plan(t0: float = 0.0, y0: np.ndarray | None = None, params=None) -> Plan:
    """``simulate``: the descent alone, to the ground or ``integrator.t_end`` after ``t0``.

    From the ``[deployment]`` state at ``t0 = 0``, or from the state ``y0`` at ``t0``
    (``params``: its parameter vector, default the scenario's).
    """

    def start(run) -> None:
        spec = MODELS[run.descent]
        run.switch(spec)
        run.t[:] = t0
        for j, s in enumerate(run.scenarios):
            run.p[j] = stage_start_params(s) if params is None else params
            env = sample_environment(run.envs, j)
            run.y[j] = spec.initial_state(s, run.p[j], env) if y0 is None else y0
            fill, f0 = _first_stage_fill(s, run.p[j], t0)
            first_stage_opens(run, j, fill, f0)

    horizon = _each(lambda run, j: t0 + run.scenarios[j].integrator.t_end)
    phases = (
        *stage_phases(horizon, lands=True),
        Phase(
            "descent",
            DESCENT,
            Ground(horizon, ("", "t_end")),
        ),
    )
    return Plan(
        "descent", phases, start, lambda s: math.inf, lambda s: t0 + s.integrator.t_end, "ground"
    )
