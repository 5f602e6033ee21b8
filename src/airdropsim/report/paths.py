"""Where a figure is written: a file, or a default name inside a directory.

Light on purpose (no plotting module): ``report.outputs`` names the file a figure's own
process writes without importing matplotlib (``prepare_figure``).
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["DEFAULT_TRAJECTORY_NAME", "MISSION_FIGURE_NAME", "output_path"]

#: The file name of one trajectory's figure (``report.plots.plot_trajectory``).
DEFAULT_TRAJECTORY_NAME = "trajectory.png"
#: The file name of a mission's figure (``report.mission_plot.plot_mission``).
MISSION_FIGURE_NAME = "mission.png"


def output_path(path: str | Path, default_name: str) -> Path:
    """``path`` itself, or ``path / default_name`` when ``path`` is a directory; its
    parent directory is made."""
    path = Path(path)
    if path.is_dir():
        path = path / default_name
    path.parent.mkdir(parents=True, exist_ok=True)
    return path
