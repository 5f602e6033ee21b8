"""A campaign's identity, its samples' draws, and one chunk of samples as plain data.

Sample ``k`` of a campaign with seed ``S`` is the deterministic scenario with the draws of
``SeedSequence(S)`` child ``k`` written in and validated (``scenario/dispersion.py``; a
chunk's samples are drawn and checked together, ``scenario/sampling.py``); a draw that
breaks a scenario bound makes the sample an ``invalid_draw``.  A chunk is the
samples ``start .. stop-1``, one batch of the plan (``samples.simulate_samples``) and one
task of an executor; its result is a dict of columns in index order.
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from airdropsim.analysis.montecarlo.samples import (
    END_POINTS,
    RESULT_KEYS,
    empty_result,
    fail,
    simulate_samples,
)
from airdropsim.integrate.engines import ENGINES
from airdropsim.models.registry import get_model
from airdropsim.scenario.dispersion import check_spec, draws_of
from airdropsim.scenario.load import validate
from airdropsim.scenario.sampling import ChunkSampler
from airdropsim.scenario.schema import Scenario

__all__ = [
    "DEFAULT_CHUNK_SIZE",
    "Campaign",
    "CampaignError",
    "ChunkTask",
    "deterministic",
    "run_chunk",
    "run_nominal",
    "run_one",
    "sample_scenario",
    "sample_scenarios",
]

DEFAULT_CHUNK_SIZE = 256


class CampaignError(ValueError):
    """Bad campaign input (one line; exit status 2 in the CLI)."""


@dataclass(frozen=True)
class Campaign:
    """What defines a campaign's samples (its identity for ``--resume``).

    ``scenario`` carries the dispersion spec; ``tolerance`` and the sample count only
    affect the summary.
    """

    scenario: Scenario
    seed: int = 0
    model: str = "multibody"
    engine: str = "batch"
    end_point: str = "folded_fall"
    chunk_size: int = DEFAULT_CHUNK_SIZE
    tolerance: float = 10.0

    def __post_init__(self) -> None:
        get_model(self.model)  # ModelError for an unknown name
        if self.engine not in ENGINES:
            raise CampaignError(f"--engine: unknown engine {self.engine!r}; choose {ENGINES}")
        if self.end_point not in END_POINTS:
            raise CampaignError(
                f"--end-point: unknown end point {self.end_point!r}; choose {END_POINTS}"
            )
        if not isinstance(self.seed, int) or self.seed < 0:
            raise CampaignError(f"--seed: must be a non-negative integer, got {self.seed!r}")
        if self.chunk_size < 1:
            raise CampaignError(f"--chunk-size: must be at least 1, got {self.chunk_size}")
        if not (self.tolerance > 0 and math.isfinite(self.tolerance)):
            raise CampaignError(f"--tolerance: must be a positive radius, got {self.tolerance}")
        check_spec(self.scenario)
        if self.engine == "batch" and self.scenario.integrator.method != "RK45":
            raise CampaignError(
                f"integrator.method: the batch engine is RK45 only (scenario asks "
                f"{self.scenario.integrator.method}); use --engine scipy"
            )
        mission = self.end_point == "level_flight"
        if mission and self.scenario.mission.end_point != "level_flight":
            raise CampaignError(
                "mission.end_point: a payload (ground) has no level flight; use "
                "--end-point folded_fall or mission.end_point = 'level_flight'"
            )
        pullup = self.scenario.flight.pullup
        if self.engine == "batch" and mission and pullup.method != "RK45":
            raise CampaignError(
                f"flight.pullup.method: the batch engine is RK45 only (scenario asks "
                f"{pullup.method}); use --engine scipy"
            )

    def identity(self) -> dict[str, Any]:
        return {
            "scenario": self.scenario.to_dict(),
            "seed": self.seed,
            "model": self.model,
            "engine": self.engine,
            "end_point": self.end_point,
            "chunk_size": self.chunk_size,
        }

    def key(self) -> str:
        """The identity as JSON text; key order kept (the dispersion order sets the draws)."""
        return json.dumps(self.identity())

    @property
    def dispersed(self) -> list[str]:
        return list(self.scenario.dispersion)


@functools.lru_cache(maxsize=8)
def _sampler(scenario_json: str) -> ChunkSampler:
    """The samples of a scenario (as JSON text): its spec prepared once."""
    return ChunkSampler(validate(json.loads(scenario_json)))


def deterministic(scenario: Scenario) -> Scenario:
    """The scenario without its dispersion spec (the nominal case)."""
    data = scenario.to_dict()
    data["dispersion"] = {}
    return validate(data)


def sample_scenarios(
    scenario: Scenario, seed: int, indices: Any
) -> tuple[np.ndarray, list[Scenario | None], list[str]]:
    """The draws of samples ``indices`` (a row each, in the order of the spec) and their
    scenarios (None with the one-line reason for an invalid draw)."""
    return _chunk(_sampler(json.dumps(scenario.to_dict())), seed, indices)


def _chunk(sampler: ChunkSampler, seed: int, indices: Any):
    """Draws, scenarios and reasons of samples ``indices`` (``ChunkSampler``)."""
    draws = sampler.draw(seed, indices)
    scenarios, reasons = sampler.scenarios(draws)
    return draws, scenarios, reasons


def sample_scenario(
    scenario: Scenario, seed: int, index: int
) -> tuple[dict[str, float], Scenario | None, str]:
    """The draws of sample ``index`` and its scenario (None with the reason if invalid)."""
    draws, scenarios, reasons = sample_scenarios(scenario, seed, [index])
    return draws_of(scenario.dispersion, draws[0]), scenarios[0], reasons[0]


@dataclass(frozen=True)
class ChunkTask:
    """One chunk's work, as plain data (sent to workers)."""

    scenario_json: str
    seed: int
    model: str
    engine: str
    end_point: str
    number: int
    start: int
    stop: int


def run_chunk(task: ChunkTask, threads: int | None = 1) -> dict[str, np.ndarray]:
    """Samples ``start .. stop-1``: their draws and results as columns (index order)."""
    sampler = _sampler(task.scenario_json)
    indices = list(range(task.start, task.stop))
    draws, scenarios, reasons = _chunk(sampler, task.seed, indices)
    results: list[dict[str, Any] | None] = []
    run_idx, run_sc = [], []
    for i, (sc, reason) in enumerate(zip(scenarios, reasons, strict=True)):
        if sc is None:
            res = empty_result()
            fail(res, "invalid_draw", reason)
            results.append(res)
            continue
        results.append(None)
        run_idx.append(i)
        run_sc.append(sc)
    for i, res in zip(
        run_idx,
        simulate_samples(run_sc, task.model, task.engine, task.end_point, threads),
        strict=True,
    ):
        results[i] = res
    cols: dict[str, np.ndarray] = {"index": np.array(indices, dtype=np.int64)}
    for j, key in enumerate(sampler.keys):
        cols[key] = draws[:, j].copy()
    for key in RESULT_KEYS:
        values = [r[key] for r in results]
        if key in ("status", "failure"):
            cols[key] = np.array(values, dtype=str)
        elif key.endswith("evaluations"):
            cols[key] = np.array(values, dtype=np.int64)
        else:
            cols[key] = np.array(values, dtype=float)
    return cols


def run_one(
    scenario: Scenario,
    seed: int,
    index: int,
    model: str = "multibody",
    engine: str = "batch",
    end_point: str = "folded_fall",
) -> dict[str, Any]:
    """Sample ``index`` alone: its row of ``samples.csv`` (``simulate --sample K``)."""
    task = ChunkTask(
        json.dumps(scenario.to_dict()),
        seed,
        model,
        engine,
        end_point,
        0,
        index,
        index + 1,
    )
    cols = run_chunk(task, threads=1)
    return {k: v[0].item() if hasattr(v[0], "item") else v[0] for k, v in cols.items()}


def run_nominal(campaign: Campaign) -> dict[str, Any]:
    """The undispersed scenario through the pipeline (the aim point)."""
    res = simulate_samples(
        [deterministic(campaign.scenario)],
        campaign.model,
        campaign.engine,
        campaign.end_point,
        threads=1,
    )[0]
    return res
