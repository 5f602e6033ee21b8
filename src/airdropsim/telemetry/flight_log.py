"""What a flight controller would have logged during a simulated flight.

``simulated_telemetry`` samples a trajectory's columns (``trajectory.csv`` of
``simulate`` or ``simulate --mission``: ``t``, ``x``.. ``vz``, ``pitch``, ``yaw``, ``roll``
and the body rates ``wx_body``.. ``wz_body``) at a fixed rate and adds the noise of
``telemetry/noise.py``; ``write_telemetry`` writes the result as ``telemetry.csv``,
``telemetry.tlog`` and ``telemetry.json`` (the noise model and its draw).

Sampling: times ``t0 + k / rate`` inside the trajectory; positions, velocities and body
rates interpolated linearly, the attitude by spherical linear interpolation (scipy
``Slerp``) of the quaternions of the output chart.  Rows with a repeated time (phase
boundaries of a mission) keep the later row.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from airdropsim.physics.rotation import quat_from_pitch_yaw_roll
from airdropsim.telemetry.estimate import EstimateSeries, TelemetryError, TelemetryFrame
from airdropsim.telemetry.noise import NoiseModel, NoiseRealisation, add_noise

__all__ = [
    "DEFAULT_RATE",
    "REQUIRED_COLUMNS",
    "SimulatedTelemetry",
    "simulated_telemetry",
    "truth_series",
    "write_telemetry",
]

#: Default telemetry rate, Hz.
DEFAULT_RATE = 10.0

#: Trajectory columns the telemetry is made of.
REQUIRED_COLUMNS = (
    "t", "x", "y", "z", "vx", "vy", "vz", "pitch", "yaw", "roll", "wx_body", "wy_body", "wz_body"
)  # fmt: skip


@dataclass
class SimulatedTelemetry:
    """Estimates of a simulated flight with the noise that made them."""

    estimates: EstimateSeries
    rate: float
    noise: NoiseModel
    realisation: NoiseRealisation

    def info(self) -> dict:
        """JSON-ready description (``telemetry.json``)."""
        return {
            "rate_hz": self.rate,
            "n_estimates": len(self.estimates),
            "time_span_s": [float(self.estimates.t[0]), float(self.estimates.t[-1])],
            "noise_model": self.noise.to_dict(),
            "noise_draw": self.realisation.to_dict(),
        }


def truth_series(columns: dict[str, np.ndarray], rate: float = DEFAULT_RATE) -> EstimateSeries:
    """The true states of a trajectory sampled at ``rate`` (Hz), without uncertainties."""
    if not (math.isfinite(rate) and rate > 0):
        raise TelemetryError(f"telemetry rate must be a positive number of Hz, got {rate:g}")
    missing = [c for c in REQUIRED_COLUMNS if c not in columns]
    if missing:
        raise TelemetryError(f"trajectory lacks column(s) {', '.join(missing)} for telemetry")
    t_all = np.asarray(columns["t"], dtype=float)
    # keep the last of rows sharing a time (a phase boundary)
    keep = np.append(np.diff(t_all) > 0, True)
    t = t_all[keep]
    if t.size < 2:
        raise TelemetryError("trajectory has fewer than 2 distinct times")
    n = int(math.floor((t[-1] - t[0]) * rate + 1e-9)) + 1
    tk = t[0] + np.arange(n) / rate

    def col(name: str) -> np.ndarray:
        return np.interp(tk, t, np.asarray(columns[name], dtype=float)[keep])

    pos = np.column_stack([col("x"), col("y"), col("z")])
    vel = np.column_stack([col("vx"), col("vy"), col("vz")])
    rates = np.radians(np.column_stack([col("wx_body"), col("wy_body"), col("wz_body")]))
    angles = np.radians(
        np.column_stack([np.asarray(columns[c])[keep] for c in ("pitch", "yaw", "roll")])
    )
    q = np.array([quat_from_pitch_yaw_roll(*a) for a in angles])
    slerp = Slerp(t, Rotation.from_quat(np.column_stack([q[:, 1:], q[:, 0]])))
    xyzw = slerp(tk).as_quat()
    qk = np.column_stack([xyzw[:, 3], xyzw[:, :3]])
    qk = np.where(qk[:, :1] < 0.0, -qk, qk)
    return EstimateSeries(tk, pos, vel, qk, rates, source="simulation")


def simulated_telemetry(
    columns: dict[str, np.ndarray],
    rate: float = DEFAULT_RATE,
    noise: NoiseModel | None = None,
    seed: int = 0,
) -> SimulatedTelemetry:
    """Noisy estimates of a simulated flight at ``rate`` (Hz), reproducible from ``seed``."""
    model = NoiseModel() if noise is None else noise
    truth = truth_series(columns, rate)
    noisy, draw = add_noise(truth, model, np.random.default_rng(seed), seed)
    return SimulatedTelemetry(noisy, float(rate), model, draw)


def write_telemetry(
    out: str | Path, telemetry: SimulatedTelemetry, frame: TelemetryFrame
) -> dict[str, Path]:
    """Write ``telemetry.csv``, ``telemetry.tlog`` and ``telemetry.json`` into ``out``."""
    from airdropsim.telemetry.csv_io import write_estimates_csv
    from airdropsim.telemetry.tlog_io import write_tlog

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    comment = (
        f"simulated flight: estimates at {telemetry.rate:g} Hz, noise seed "
        f"{telemetry.realisation.seed} (docs/telemetry.md; telemetry.json)"
    )
    paths = {
        "csv": write_estimates_csv(out / "telemetry.csv", telemetry.estimates, frame, comment),
        "tlog": write_tlog(out / "telemetry.tlog", telemetry.estimates, frame),
    }
    info = {**telemetry.info(), "track_heading_deg": frame.track_heading, "origin": frame.origin}
    paths["json"] = out / "telemetry.json"
    paths["json"].write_text(json.dumps(info, indent=2) + "\n")
    return paths
