"""Stabilisation and release point of one simulated descent.

Applies the detectors of ``stabilization.py`` and ``release.py`` to a
:class:`~airdropsim.results.trajectory.Trajectory` with the thresholds of the
scenario's ``[stabilization]`` and ``[release]`` tables (paper defaults:
|theta| < 5 deg, vx < 3 m/s, |vz| <= 1 m/s, 10 <= descent rate <= 20 m/s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from airdropsim.analysis.release import ReleaseCriteria, ReleasePoint, find_release
from airdropsim.analysis.stabilization import (
    Stabilization,
    StabilizationCriteria,
    find_stabilization,
)
from airdropsim.results.trajectory import Trajectory
from airdropsim.scenario.schema import Scenario

#: Columns reported for the stabilisation and release states.
STATE_COLUMNS = (
    "t",
    "x",
    "y",
    "z",
    "vx",
    "vy",
    "vz",
    "descent_rate",
    "pitch",
    "yaw",
    "roll",
    "pitch_deviation",
    "angular_rate",
)


def stabilization_criteria(scenario: Scenario) -> StabilizationCriteria:
    """The scenario's ``[stabilization]`` thresholds as detector criteria."""
    s = scenario.stabilization
    return StabilizationCriteria(
        pitch_band_deg=s.pitch_band,
        rate_limit_deg_s=s.rate_limit,
        descent_rate_tolerance=s.descent_rate_tolerance,
        steady_window_s=s.steady_window,
    )


def release_criteria(scenario: Scenario) -> ReleaseCriteria:
    """The scenario's ``[release]`` criteria as detector criteria."""
    r = scenario.release
    return ReleaseCriteria(
        pitch_max_deg=r.pitch_max,
        along_track_speed_max=r.along_track_speed_max,
        cross_track_speed_max=r.cross_track_speed_max,
        descent_rate_min=r.descent_rate_min,
        descent_rate_max=r.descent_rate_max,
        dwell_s=r.dwell,
    )


@dataclass(frozen=True)
class DescentAnalysis:
    """Where the descent settles and where the parachute can be released."""

    stabilization: Stabilization
    release: ReleasePoint
    stabilization_state: dict[str, float] | None
    release_state: dict[str, float] | None
    ejection_height: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (drops are below the ejection point, positive)."""
        out: dict[str, Any] = {
            "stabilization_found": self.stabilization.found,
            "stabilization": None,
            "release_found": self.release.found,
            "release": None,
        }
        if self.stabilization_state is not None:
            st = dict(self.stabilization_state)
            st["drop"] = self.ejection_height - st["y"]
            st["horizontal_distance"] = math.hypot(st["x"], st["z"])
            out["stabilization"] = st
        else:
            out["stabilization_reason"] = self.stabilization.reason
        if self.release_state is not None:
            rs = dict(self.release_state)
            rs["drop"] = self.ejection_height - rs["y"]
            out["release"] = rs
        else:
            out["release_reason"] = self.release.reason
            out["release_failures"] = [
                {
                    "criterion": f.name,
                    "margin": f.margin,
                    "value": f.value,
                    "limit": f.limit,
                    "t": f.t,
                    "message": f.message,
                }
                for f in self.release.failures
            ]
        return out


def analyse_descent(traj: Trajectory, scenario: Scenario) -> DescentAnalysis:
    """Find the stabilisation point and the first release point of ``traj``."""
    t = traj["t"]
    stab = find_stabilization(
        t,
        traj["pitch_deviation"],
        traj["angular_rate"],
        traj["descent_rate"],
        stabilization_criteria(scenario),
    )
    air = scenario.release.velocity_frame == "air"
    rel = find_release(
        t,
        traj["pitch_deviation"],
        traj["vx_air"] if air else traj["vx"],
        traj["vz_air"] if air else traj["vz"],
        -traj["vy_air"] if air else traj["descent_rate"],
        release_criteria(scenario),
    )

    def state(index: int | None) -> dict[str, float] | None:
        if index is None:
            return None
        return {k: float(traj[k][index]) for k in STATE_COLUMNS}

    return DescentAnalysis(
        stab,
        rel,
        state(stab.index if stab.found else None),
        state(rel.index if rel.found else None),
        float(traj["y"][0]),
    )
