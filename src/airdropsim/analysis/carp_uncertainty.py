"""How far a CARP solution misses in an uncertain forecast: its end points' ellipse.

The computed air release point (``analysis/carp.py``) is solved in the nominal forecast
(:func:`nominal_forecast`: the scenario without its ``[wind.uncertainty]``).  The
forecast is not the weather: with ``[wind.uncertainty]`` (docs/weather.md §3b) each of
``n`` missions from the same ejection point flies its own perturbed profile (its own
seed, drawn from ``numpy.random.default_rng(seed)``), and the spread of their end
points is the CARP's uncertainty: the sample mean and covariance in the target frame and
the kσ error ellipses of ``analysis.dispersion_stats.error_ellipses`` (bivariate
normal: 39.3 %, 86.5 %, 98.9 % of the points inside for k = 1, 2, 3).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from airdropsim.analysis.carp import (
    CarpError,
    CarpSolution,
    _displacement,
    _mission,
    _unit_vectors,
    track_scenario,
)
from airdropsim.analysis.dispersion_stats import error_ellipses
from airdropsim.scenario.profiles.uncertainty import uncertainty_active
from airdropsim.scenario.schema import Scenario

__all__ = ["carp_uncertainty", "ellipse_outline", "nominal_forecast"]


def nominal_forecast(scenario: Scenario) -> Scenario:
    """The scenario in its nominal profile: ``[wind.uncertainty]`` switched off."""
    off = scenario.wind.uncertainty.model_copy(
        update={"speed_sd": 0.0, "direction_sd": 0.0, "time_window": 0.0, "draw_member": False}
    )
    wind = scenario.wind.model_copy(update={"uncertainty": off})
    return scenario.model_copy(update={"wind": wind})


def carp_uncertainty(
    scenario: Scenario, sol: CarpSolution, n: int, seed: int, model: str = "multibody"
) -> dict[str, Any]:
    """End points of ``n`` missions from ``sol``'s ejection point in perturbed profiles.

    Returns the end points (target frame, m), their mean and covariance, the 1-3σ error
    ellipses and the seeds of the samples.

    Raises
    ------
    CarpError
        Without a profile and ``[wind.uncertainty]`` to draw from, or ``n < 3``.
    """
    if not scenario.wind.profile or not uncertainty_active(scenario.wind.uncertainty):
        raise CarpError(
            "--uncertainty: needs a wind profile ([wind] profile) and its forecast "
            "uncertainty ([wind.uncertainty] speed_sd, direction_sd, time_window or "
            "draw_member)"
        )
    if n < 3:
        raise CarpError(f"--uncertainty: at least 3 samples for a covariance (got {n})")
    rng = np.random.default_rng(seed)
    seeds = rng.integers(0, 2**62, size=n)
    u, r = _unit_vectors(sol.heading)
    ejection = np.array([sol.ejection_x, sol.ejection_z])
    ends = np.empty((n, 2))
    for i, sd in enumerate(seeds):
        w = scenario.wind.model_copy(
            update={"uncertainty": scenario.wind.uncertainty.model_copy(update={"seed": int(sd)})}
        )
        sample = track_scenario(scenario.model_copy(update={"wind": w}), sol.heading)
        d = _displacement(
            _mission(sample, model, sol.end_point), sol.end_point, sample, sol.heading
        )
        ends[i] = ejection + d[0] * u + d[1] * r
    mean = ends.mean(axis=0)
    cov = np.cov(ends.T)
    return {
        "samples": int(n),
        "seed": int(seed),
        "sample_seeds": [int(s) for s in seeds],
        "end_points": ends.tolist(),
        "mean": mean.tolist(),
        "covariance": cov.tolist(),
        "mean_miss": float(math.hypot(*(mean - np.asarray(sol.target)))),
        "ellipses": error_ellipses(cov),
    }


def ellipse_outline(mean, ellipse: dict[str, float], points: int = 73) -> np.ndarray:
    """The outline (points, 2) of an error ellipse about ``mean`` (target frame x, z)."""
    a = math.radians(ellipse["orientation_deg"])
    major = np.array([math.cos(a), math.sin(a)])
    minor = np.array([-math.sin(a), math.cos(a)])
    s = np.linspace(0.0, 2.0 * math.pi, points)
    return (
        np.asarray(mean, dtype=float)[None, :]
        + ellipse["semi_major"] * np.cos(s)[:, None] * major[None, :]
        + ellipse["semi_minor"] * np.sin(s)[:, None] * minor[None, :]
    )
