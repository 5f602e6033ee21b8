"""Write the files of a simulation: trajectory.csv, summary.json, trajectory.png."""

from __future__ import annotations

from pathlib import Path

from airdropsim.analysis.descent import DescentAnalysis
from airdropsim.report.plots import plot_trajectory
from airdropsim.results.trajectory import Trajectory


def write_simulation(
    traj: Trajectory, out_dir: str | Path, *, plot: bool = True
) -> dict[str, Path]:
    """Write the standard outputs of one run into ``out_dir``; return their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {
        "trajectory.csv": traj.write_csv(out / "trajectory.csv"),
        "summary.json": traj.write_summary(out / "summary.json"),
    }
    if plot:
        paths["trajectory.png"] = plot_trajectory(traj, out / "trajectory.png")
    return paths
