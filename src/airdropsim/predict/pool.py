"""The scenario's dispersed samples, drawn once when a predictor is made.

Every update of a predictor flies some of these samples from the current estimate: their
parameters (canopy drag, masses, release-mechanism delay, ...: the scenario's
``[dispersion]``), their air (each sample's own turbulence seed when the scenario has
turbulence) and their wind (the prior: the scenario's wind with its dispersion, used
until the history gives a settled wind estimate).  Drawing and checking the sample
scenarios and packing their parameters and air is too long to repeat inside a 200 ms
update, so the pool is drawn once (sample ``k`` is the Monte Carlo campaign's sample
``k`` of the pool seed, ``analysis.montecarlo.sample_scenarios``, drawn ``size`` at a
time); a draw that breaks a scenario bound is replaced by the next index.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from airdropsim.analysis.montecarlo import deterministic, sample_scenarios
from airdropsim.integrate.stage_events import stage_start_params
from airdropsim.models.air import environment
from airdropsim.physics.environment import EnvironmentBatch, stack_environments
from airdropsim.scenario.schema import Scenario

__all__ = ["SamplePool", "draw_pool"]

#: Sample indices tried per pool member before the pool gives up on invalid draws.
MAX_TRIES_PER_SAMPLE = 10


@dataclass(frozen=True)
class SamplePool:
    """``size`` sample scenarios with their packed parameters and air.

    Attributes
    ----------
    scenarios : list of Scenario
        The deterministic sample scenarios (draws written in).
    params : ndarray (size, layout.N_PARAMS)
        Each one's parameters at line stretch: its first stage's canopy
        (``integrate.stage_events.stage_start_params``).
    envs : EnvironmentBatch
        Their air over the plan's air duration (turbulence tables from t = 0).
    indices : ndarray (size,)
        The campaign sample index each member was drawn as.
    """

    scenarios: list[Scenario]
    params: np.ndarray
    envs: EnvironmentBatch
    indices: np.ndarray

    @property
    def size(self) -> int:
        return len(self.scenarios)


def draw_pool(scenario: Scenario, size: int, seed: int, duration: float) -> SamplePool:
    """``size`` valid samples of ``scenario``'s dispersion (its nominal without one), with
    their air over ``duration`` seconds from t = 0.

    Raises
    ------
    ValueError
        When too many draws break the scenario's bounds to fill the pool.
    """
    scenarios, indices = [], []
    if not scenario.dispersion:
        base = deterministic(scenario)
        scenarios = [base] * size
        indices = list(range(size))
    k = 0
    while len(scenarios) < size:
        if k >= MAX_TRIES_PER_SAMPLE * size:
            raise ValueError(
                f"dispersion: only {len(scenarios)} of {k} draws are valid scenarios; "
                "narrow the dispersion"
            )
        _, drawn, _ = sample_scenarios(scenario, seed, range(k, k + size))
        for i, sample in enumerate(drawn):
            if sample is not None and len(scenarios) < size:
                scenarios.append(sample)
                indices.append(k + i)
        k += size
    envs = stack_environments([environment(s, duration) for s in scenarios])
    params = np.stack([stage_start_params(s) for s in scenarios])
    return SamplePool(scenarios, params, envs, np.array(indices, dtype=np.int64))
