"""Error metrics of simulated trajectories against a reference (the paper's Table 4).

The reference is aligned on an event (``analysis.reference.align_reference``), both
series are put on one time base (the reference's own samples inside the overlap, or a
uniform grid), the simulation is interpolated linearly onto it, and the UAV position
errors ``simulation - reference`` are summarised per axis:

- ``max_abs_<axis>``: the largest absolute error, m;
- ``rms_<axis>``: the root-mean-square error, m;
- ``range_<axis>``: the range travelled along that axis by the reference over the
  compared interval (max - min), m, and ``rms_<axis>_percent`` /
  ``max_abs_<axis>_percent``, the errors in percent of it;
- ``max_abs``: the largest of the three ``max_abs_<axis>``; ``rms_3d`` and
  ``max_abs_3d`` of the distance.

At the model's stabilisation and release times the errors are also given per axis, in
metres and in percent of the reference's travel along that axis from the event to that
time.  Velocities and attitude angles are compared too when the reference has them
(angles wrapped to +-180 deg).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from airdropsim.analysis.compare import compare_models
from airdropsim.analysis.descent import analyse_descent
from airdropsim.analysis.reference import (
    AlignedReference,
    ReferenceDataError,
    ReferenceTrajectory,
    align_reference,
    check_gaps,
    interpolate_inside,
    read_reference,
    time_base,
)
from airdropsim.integrate.simulate import simulate
from airdropsim.models.registry import DESCENT_MODELS
from airdropsim.results.trajectory import Trajectory
from airdropsim.scenario.schema import Scenario

__all__ = [
    "AXES",
    "ReferenceComparison",
    "axis_errors",
    "compare_to_reference",
    "model_errors",
    "run_reference_comparison",
    "simulate_descent",
    "simulation_event_time",
]

AXES = ("x", "y", "z")
VELOCITIES = ("vx", "vy", "vz")
ANGLES = ("pitch", "yaw", "roll")


def _wrap_deg(a: np.ndarray) -> np.ndarray:
    return (np.asarray(a) + 180.0) % 360.0 - 180.0


def axis_errors(
    ref: Mapping[str, np.ndarray], sim: Mapping[str, np.ndarray], axes: Sequence[str] = AXES
) -> dict[str, float]:
    """Per-axis error metrics of ``sim - ref`` on a common time base (module docstring)."""
    out: dict[str, float] = {}
    dist2 = 0.0
    for a in axes:
        e = np.asarray(sim[a], dtype=float) - np.asarray(ref[a], dtype=float)
        r = np.asarray(ref[a], dtype=float)
        rng = float(r.max() - r.min()) if r.size else 0.0
        out[f"max_abs_{a}"] = float(np.max(np.abs(e)))
        out[f"rms_{a}"] = float(np.sqrt(np.mean(e * e)))
        out[f"mean_{a}"] = float(np.mean(e))
        out[f"range_{a}"] = rng
        out[f"rms_{a}_percent"] = 100.0 * out[f"rms_{a}"] / rng if rng > 0 else None
        out[f"max_abs_{a}_percent"] = 100.0 * out[f"max_abs_{a}"] / rng if rng > 0 else None
        dist2 = dist2 + e * e
    out["max_abs"] = max(out[f"max_abs_{a}"] for a in axes)
    d = np.sqrt(dist2)
    out["rms_3d"] = float(np.sqrt(np.mean(d * d)))
    out["max_abs_3d"] = float(np.max(d))
    return out


def simulation_event_time(traj: Trajectory, event: str) -> float:
    """Simulation time of ``event``, s.

    Ejection is t = 0: every airdropsim time is a time since ejection, also for a
    descent started from an external inflated state at a later time.  Line stretch is
    read from a mission run's summary (``summary["events"]["line_stretch"]["t"]``, or
    the end of the phase named ``line_stretch`` in ``summary["phases"]``).  The plain
    descent starts with the canopy inflated at the end of its lines, so its line
    stretch is t = 0 too (docs/model.md §13).

    Raises
    ------
    ReferenceDataError
        For line stretch in a descent started from an external state (its line
        stretch is not known to the simulation).
    """
    if event == "ejection":
        return 0.0
    summary = traj.summary or {}
    ev = (summary.get("events") or {}).get(event)
    if isinstance(ev, Mapping) and isinstance(ev.get("t"), int | float):
        return float(ev["t"])
    for ph in summary.get("phases") or []:
        if isinstance(ph, Mapping) and ph.get("name") == event:
            v = ph.get("t_end")
            if isinstance(v, int | float) and math.isfinite(v):
                return float(v)
    if summary.get("initial_state_file"):
        raise ReferenceDataError(
            f"the {traj.model} descent starts from the external state "
            f"{summary['initial_state_file']}: its {event} time is unknown; align on ejection"
        )
    return 0.0


def simulate_descent(scenario: Scenario, model: str) -> Trajectory:
    """The descent of ``model``; from ``inflation.external_state`` when the scenario names one.

    The hand-off reuses ``integrate.simulate.descent_from_inflated_state`` (the inflated
    state of an external solver, read by ``scenario.inflated_state.load_inflated_state``).
    """
    infl = getattr(scenario, "inflation", None)
    if infl is not None and getattr(infl, "external_state", ""):
        from airdropsim.integrate.simulate import descent_from_inflated_state

        return descent_from_inflated_state(scenario, model)
    return simulate(scenario, model)


@dataclass
class ReferenceComparison:
    """Errors of each model against one reference (``to_dict`` is compare.json)."""

    reference: dict[str, Any]
    models: dict[str, dict[str, Any]]
    aligned: dict[str, AlignedReference]
    series: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    model_differences: dict[str, Any] | None = None
    trajectories: dict[str, Trajectory] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"reference": self.reference, "models": self.models}
        if self.model_differences is not None:
            out["model_differences"] = self.model_differences
        return out

    def table(self) -> list[dict[str, Any]]:
        """One row per model: the paper's Table 4 (RMS and maximum errors, m)."""
        keys = ("rms_x", "rms_y", "rms_z", "max_abs", "rms_3d", "n_samples")
        return [{"model": m, **{k: e.get(k) for k in keys}} for m, e in self.models.items()]


def _point_errors(
    aligned: AlignedReference, traj: Trajectory, state: Mapping[str, Any] | None, what: str
) -> dict[str, Any]:
    if state is None:
        return {"found": False, "reason": f"the model has no {what} point"}
    t = float(state["t"])
    t_event = aligned.alignment.simulation_event_time
    axes = aligned.reference.axes
    try:
        ref = {
            a: float(interpolate_inside(aligned.t, aligned[a], [t], aligned.gaps)[0]) for a in axes
        }
        ref0 = {
            a: float(interpolate_inside(aligned.t, aligned[a], [t_event], aligned.gaps)[0])
            for a in axes
        }
    except ValueError as err:
        return {"found": True, "t": t, "covered": False, "reason": f"reference: {err}"}
    out: dict[str, Any] = {"found": True, "t": t, "covered": True}
    for a in axes:
        d = float(state[a]) - ref[a]
        travel = abs(ref[a] - ref0[a])
        out[a] = float(state[a])
        out[f"ref_{a}"] = ref[a]
        out[f"d{a}"] = d
        out[f"d{a}_percent"] = 100.0 * abs(d) / travel if travel > 1e-9 else None
    return out


def model_errors(
    aligned: AlignedReference,
    traj: Trajectory,
    analysis: Mapping[str, Any] | None = None,
    dt: float | None = None,
) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """Errors of one trajectory against an aligned reference; also the series plotted.

    Raises
    ------
    ReferenceDataError
        If the two do not overlap in time.
    """
    t_sim = np.asarray(traj["t"], dtype=float)
    base = time_base(aligned.t, t_sim, aligned.gaps, dt)
    if base.size < 2:
        raise ReferenceDataError(
            f"{aligned.reference.source}: after alignment the reference covers "
            f"[{aligned.t[0]:.4g}, {aligned.t[-1]:.4g}] s and the {traj.model} run "
            f"[{t_sim[0]:.4g}, {t_sim[-1]:.4g}] s: fewer than 2 common samples "
            "(check the event time)"
        )
    if dt is None:
        keep = np.isin(aligned.t, base)
        ref_cols = {k: np.asarray(v)[keep] for k, v in aligned.columns.items()}
    else:
        ref_cols = {
            k: interpolate_inside(aligned.t, v, base, aligned.gaps)
            for k, v in aligned.columns.items()
        }
    sim_cols = {}
    for k in ref_cols:
        if k in traj.columns:
            sim_cols[k] = interpolate_inside(t_sim, traj[k], base)
    errors: dict[str, Any] = {
        "model": traj.model,
        "n_samples": int(base.size),
        "t_start": float(base[0]),
        "t_end": float(base[-1]),
        "excluded_gaps": [[g.t0, g.t1] for g in aligned.gaps],
        **axis_errors(ref_cols, sim_cols, aligned.reference.axes),
    }
    for group in (VELOCITIES, ANGLES):
        for k in group:
            if k in ref_cols and k in sim_cols:
                e = sim_cols[k] - ref_cols[k]
                if group is ANGLES:
                    e = _wrap_deg(e)
                errors[f"rms_{k}"] = float(np.sqrt(np.mean(e * e)))
                errors[f"max_abs_{k}"] = float(np.max(np.abs(e)))
    an = analysis or {}
    errors["at_stabilization"] = _point_errors(
        aligned, traj, an.get("stabilization"), "stabilisation"
    )
    errors["at_release"] = _point_errors(aligned, traj, an.get("release"), "release")
    series = {"t": base, **{f"ref_{k}": v for k, v in ref_cols.items()}}
    series.update({f"sim_{k}": v for k, v in sim_cols.items()})
    return errors, series


def compare_to_reference(
    ref: ReferenceTrajectory,
    trajectories: Mapping[str, Trajectory],
    analyses: Mapping[str, Mapping[str, Any]] | None = None,
    *,
    event: str = "ejection",
    event_time: float | None = None,
    origin: str = "auto",
    max_gap: float | None = None,
    dt: float | None = None,
) -> ReferenceComparison:
    """Align ``ref`` with each trajectory and compute its errors (module docstring)."""
    models: dict[str, dict[str, Any]] = {}
    aligned_by_model: dict[str, AlignedReference] = {}
    series: dict[str, dict[str, np.ndarray]] = {}
    for name, traj in trajectories.items():
        sim_xyz = np.column_stack([traj[a] for a in AXES])
        aligned = align_reference(
            ref,
            traj["t"],
            sim_xyz,
            event=event,
            event_time=event_time,
            simulation_event_time=simulation_event_time(traj, event),
            origin=origin,
            max_gap=max_gap,
        )
        errors, s = model_errors(aligned, traj, (analyses or {}).get(name), dt)
        errors["alignment"] = aligned.alignment.to_dict()
        models[name] = errors
        aligned_by_model[name] = aligned
        series[name] = s
    info = ref.info()
    first = next(iter(aligned_by_model.values()), None)
    if first is not None:
        info["alignment"] = first.alignment.to_dict()
        info["gaps"] = [[g.t0, g.t1] for g in first.gaps]
    info["time_base"] = "reference samples" if dt is None else f"uniform, dt = {dt:g} s"
    info["interpolation"] = "linear, inside each series' coverage, never across a gap"
    return ReferenceComparison(info, models, aligned_by_model, series, None, dict(trajectories))


def run_reference_comparison(
    scenario: Scenario,
    reference: str | Path | ReferenceTrajectory,
    models: Sequence[str] = DESCENT_MODELS,
    **kwargs: Any,
) -> ReferenceComparison:
    """Read the reference, simulate each model on ``scenario`` and compare.

    The reference is read and its gaps checked before any simulation runs, so bad
    input fails fast.  The model-to-model differences of
    :func:`~airdropsim.analysis.compare.compare_models` are kept in
    ``model_differences`` and the trajectories in ``trajectories``.  ``kwargs`` go to
    :func:`compare_to_reference`.
    """
    ref = reference if isinstance(reference, ReferenceTrajectory) else read_reference(reference)
    check_gaps(ref, kwargs.get("max_gap"))
    infl = getattr(scenario, "inflation", None)
    if infl is not None and getattr(infl, "external_state", ""):
        trajs = {m: simulate_descent(scenario, m) for m in models}
        analyses = {m: analyse_descent(t, scenario).to_dict() for m, t in trajs.items()}
        comparison = compare_to_reference(ref, trajs, analyses, **kwargs)
        comparison.reference["initial_state_file"] = str(infl.external_state)
        return comparison
    result = compare_models(scenario, tuple(models))
    comparison = compare_to_reference(ref, result.trajectories, result.analyses, **kwargs)
    comparison.model_differences = result.to_dict()
    return comparison
