"""Monte Carlo dispersion of the end point and the success probability (paper: Fig 15).

* ``samples``: a batch of sample scenarios through the end point's phase plan, one row of
  ``samples.csv`` each (``folded_fall``: the impact point; ``level_flight``: the
  level-flight point);
* ``chunks``: the campaign's identity, the samples' draws, a chunk of samples;
* ``executors``: this process, a process pool or a Dask cluster;
* ``summary``: ``summary.json``;
* ``campaign``: run or resume a campaign and write its files.

Reproducible whatever the chunking, worker count or scheduler: a sample's draws depend
only on ``(seed, index)`` and the samples of a batch never interact (bit for bit).
"""

from airdropsim.analysis.montecarlo.campaign import (
    EXIT_AFTER_CHUNKS_ENV,
    CampaignInterrupted,
    CampaignRun,
    run_campaign,
)
from airdropsim.analysis.montecarlo.chunks import (
    DEFAULT_CHUNK_SIZE,
    Campaign,
    CampaignError,
    ChunkTask,
    deterministic,
    run_chunk,
    run_nominal,
    run_one,
    sample_scenario,
    sample_scenarios,
)
from airdropsim.analysis.montecarlo.executors import check_options, parse_cluster, plan_workers
from airdropsim.analysis.montecarlo.samples import END_POINTS, FAILURES, simulate_samples
from airdropsim.analysis.montecarlo.summary import summarize
from airdropsim.integrate.engines import ENGINES

__all__ = [
    "DEFAULT_CHUNK_SIZE",
    "END_POINTS",
    "ENGINES",
    "EXIT_AFTER_CHUNKS_ENV",
    "FAILURES",
    "Campaign",
    "CampaignError",
    "CampaignInterrupted",
    "CampaignRun",
    "ChunkTask",
    "check_options",
    "deterministic",
    "parse_cluster",
    "plan_workers",
    "run_campaign",
    "run_chunk",
    "run_nominal",
    "run_one",
    "sample_scenario",
    "sample_scenarios",
    "simulate_samples",
    "summarize",
]
