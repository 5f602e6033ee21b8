"""Truth flights and the calibration of the predictor against them (issue 16's check).

A truth flight is sample ``index`` of the scenario's dispersion under the campaign seed
``seed`` (``analysis.montecarlo.sample_scenario``), flown as the Monte Carlo flies it
with its rows recorded: its release and end point are the truth, and its states until
the cut become noisy telemetry at ``rate`` (``telemetry.flight_log.simulated_telemetry``, noise seed
``seed + index``).  :func:`check_at` feeds a predictor the telemetry up to a checkpoint
and scores the prediction there against the truth:

* the median release time within ``tolerance`` (0.3 s) of the true one;
* the 90 % interval containing it;
* the true end point inside the (predictive) 2-sigma ellipse (``Prediction.sigma_distance``
  <= 2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from airdropsim.analysis.montecarlo import sample_scenario
from airdropsim.analysis.montecarlo.samples import sample_rows
from airdropsim.integrate.engines import engine_for
from airdropsim.integrate.plans import folded_fall_plan
from airdropsim.integrate.runner import run_plan
from airdropsim.models.columns import trajectory_columns
from airdropsim.physics.environment import EnvironmentBatch, sample_environment
from airdropsim.predict.prediction import Prediction
from airdropsim.predict.predictor import Predictor
from airdropsim.scenario.schema import Scenario
from airdropsim.telemetry.estimate import EstimateSeries
from airdropsim.telemetry.flight_log import REQUIRED_COLUMNS, simulated_telemetry, truth_series

__all__ = ["Check", "TruthFlight", "check_at", "truth_flight"]


@dataclass(frozen=True)
class TruthFlight:
    """One truth flight: its scenario, true release and end, and its telemetry.

    ``envs`` is its air (a batch of one: steady wind and turbulence table), ``states``
    its descent rows ``(t, y)`` in the descent model's layout and ``exact`` its
    telemetry without noise: what the error budget (``benchmarks/prediction_budget.py``)
    hands the predictor in place of what it cannot know.
    """

    index: int
    scenario: Scenario
    release_t: float
    release_y: float
    end_x: float
    end_z: float
    telemetry: EstimateSeries
    envs: EnvironmentBatch
    states: tuple[np.ndarray, np.ndarray]
    exact: EstimateSeries


def truth_flight(
    scenario: Scenario, seed: int, index: int, model: str = "multibody", rate: float = 10.0
) -> TruthFlight | None:
    """Truth flight ``index`` (module docstring); None if its draw or its flight fails."""
    _, sample, _ = sample_scenario(scenario, seed, index)
    if sample is None:
        return None
    run = run_plan(folded_fall_plan(), [sample], model, engine_for("batch", 1), record=True)
    row = sample_rows(run, "folded_fall")[0]
    if row["failure"]:
        return None
    env = sample_environment(run.envs, 0)
    segs = [sg for sg in run.segments[0] if sg.phase in ("descent", "release")]
    parts = [
        trajectory_columns(sg.model, sg.t, sg.y, sg.p, env,
                           hanging_pitch=sample.release.hanging_pitch, loads=False)
        for sg in segs
    ]  # fmt: skip
    cols = {c: np.concatenate([pt[c] for pt in parts]) for c in REQUIRED_COLUMNS}
    tel = simulated_telemetry(cols, rate, seed=seed + index).estimates
    descent = [sg for sg in segs if sg.phase == "descent"]
    states = (np.concatenate([sg.t for sg in descent]), np.concatenate([sg.y for sg in descent]))
    return TruthFlight(
        index, sample, row["release_t"], row["release_y"], row["end_x"], row["end_z"], tel,
        run.envs, states, truth_series(cols, rate),
    )  # fmt: skip


@dataclass(frozen=True)
class Check:
    """A prediction at a checkpoint scored against the truth."""

    flight: int
    lead: float  # s before the true release
    prediction: Prediction
    release_error: float  # predicted median minus truth, s
    covered: bool  # the truth in the 90 % interval
    end_distance: float  # the predictive sigma level of the true end point

    @property
    def within(self) -> bool:
        return abs(self.release_error) <= 0.3


def check_at(predictor: Predictor, flight: TruthFlight, lead: float) -> Check | None:
    """Feed ``predictor`` (fresh) the telemetry up to ``lead`` s before the true release;
    the prediction there, scored (None if the flight releases before ``lead``)."""
    tel = flight.telemetry
    k = int(np.searchsorted(tel.t, flight.release_t - lead, side="right")) - 1
    if k < 0:
        return None
    pred = None
    for i in range(k + 1):
        est = tel[i]
        if i < k:
            predictor.observe(est)
        else:
            pred = predictor.update(est)
    assert pred is not None
    return Check(
        flight.index,
        lead,
        pred,
        pred.release_t - flight.release_t,
        bool(pred.release_t_lo <= flight.release_t <= pred.release_t_hi),
        pred.sigma_distance(flight.end_x, flight.end_z),
    )
