"""Write the files of a simulation: trajectory.csv, summary.json, trajectory.png."""

from __future__ import annotations

from pathlib import Path

from airdropsim.analysis.descent import DescentAnalysis
from airdropsim.report.plots import plot_trajectory
from airdropsim.results.trajectory import Trajectory


def write_simulation(
    traj: Trajectory,
    out_dir: str | Path,
    *,
    analysis: DescentAnalysis | None = None,
    plot: bool = True,
) -> dict[str, Path]:
    """Write the standard outputs of one run into ``out_dir``; return their paths.

    With ``analysis``, the stabilisation and release points go into summary.json
    (key ``descent_analysis``) and are marked on the plot.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    extra = {"descent_analysis": analysis.to_dict()} if analysis is not None else None
    paths = {
        "trajectory.csv": traj.write_csv(out / "trajectory.csv"),
        "summary.json": traj.write_summary(out / "summary.json", extra),
    }
    if plot:
        markers = {}
        if analysis is not None and analysis.stabilization.found:
            markers["stabilised"] = analysis.stabilization.t
        if analysis is not None and analysis.release.found:
            markers["release point"] = analysis.release.t
        paths["trajectory.png"] = plot_trajectory(
            traj, out / "trajectory.png", markers=markers or None
        )
    return paths
