"""Write the files of the commands: a simulation (trajectory.csv, summary.json,
trajectory.png), a mission (mission.png), a sweep, a model comparison, a computed air
release point."""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any

from airdropsim.report.paths import DEFAULT_TRAJECTORY_NAME, MISSION_FIGURE_NAME, output_path

if TYPE_CHECKING:  # annotations only: importing this module loads no plotting module
    from airdropsim.analysis.beside import BesideJob
    from airdropsim.analysis.carp import CarpSolution
    from airdropsim.analysis.compare import ModelComparison
    from airdropsim.analysis.descent import DescentAnalysis
    from airdropsim.results.sweep import SweepResult
    from airdropsim.results.trajectory import Trajectory

#: The figures a prepared process draws (:func:`prepare_figure`): file name -> the
#: module (imported by that process) and its function ``f(traj, path, ...) -> Path``.
FIGURES = {
    DEFAULT_TRAJECTORY_NAME: ("airdropsim.report.plots", "plot_trajectory"),
    MISSION_FIGURE_NAME: ("airdropsim.report.mission_plot", "plot_mission"),
}


def prepare_figure(name: str) -> BesideJob:
    """Start the process that will draw figure ``name`` of :data:`FIGURES`, before the
    run it shows; use it as a context manager (leaving the block ends it).

    It imports the plotting modules (about 0.45 s) while this process integrates, and
    draws the figure once :func:`write_simulation` or :func:`write_mission` hands it the
    trajectory (``analysis.beside.prepare_beside``; in line where a fork is not safe).
    A run that fails never gives it one, and the ``with`` block ends it.
    """
    from airdropsim.analysis.beside import prepare_beside

    module, _ = FIGURES[name]
    return prepare_beside(_label(name), partial(_draw, name), imports=(module,))


def _label(name: str) -> str:
    return f"the figure {name}"


def _draw(name: str, arg: tuple[tuple, dict]) -> None:
    module, function = FIGURES[name]
    args, kwargs = arg
    getattr(importlib.import_module(module), function)(*args, **kwargs)


def _write_run(
    traj: Trajectory,
    out: Path,
    extra: dict | None,
    figure_name: str | None,
    figure: BesideJob | None,
    *args: Any,
    **kwargs: Any,
) -> dict[str, Path]:
    """Write trajectory.csv and summary.json (with ``extra``) and, unless
    ``figure_name`` is None, that figure of ``traj`` with ``args`` and ``kwargs``: by
    ``figure``'s process (given the trajectory first, so that it draws while the files
    are written) or here, after them."""
    out.mkdir(parents=True, exist_ok=True)
    job = None
    if figure_name is not None:
        path = out / figure_name
        written = output_path(path, figure_name)  # where the figure's function writes
        job = ((traj, path, *args), kwargs)
        if figure is not None:
            if figure.label != _label(figure_name):
                raise ValueError(f"{figure.label} was prepared, not {_label(figure_name)}")
            figure.give(job)
    paths = {
        "trajectory.csv": traj.write_csv(out / "trajectory.csv"),
        "summary.json": traj.write_summary(out / "summary.json", extra),
    }
    if job is not None:
        if figure is None:
            _draw(figure_name, job)
        else:
            figure.wait()
        paths[figure_name] = written
    return paths


def write_simulation(
    traj: Trajectory,
    out_dir: str | Path,
    *,
    analysis: DescentAnalysis | None = None,
    plot: bool = True,
    figure: BesideJob | None = None,
) -> dict[str, Path]:
    """Write the standard outputs of one run into ``out_dir``; return their paths.

    With ``analysis``, the stabilisation and release points go into summary.json
    (key ``descent_analysis``) and are marked on the plot.  With ``figure`` (from
    :func:`prepare_figure`), the plot is drawn by that process, and is written when
    this returns.
    """
    extra = {"descent_analysis": analysis.to_dict()} if analysis is not None else None
    markers = {}
    if analysis is not None and analysis.stabilization.found:
        markers["stabilised"] = analysis.stabilization.t
    if analysis is not None and analysis.release.found:
        markers["release point"] = analysis.release.t
    name = DEFAULT_TRAJECTORY_NAME if plot else None
    return _write_run(traj, Path(out_dir), extra, name, figure, markers=markers or None)


def write_mission(
    traj: Trajectory,
    out_dir: str | Path,
    analysis: Mapping[str, Any] | None = None,
    *,
    plot: bool = True,
    figure: BesideJob | None = None,
) -> dict[str, Path]:
    """Write trajectory.csv (with its integer ``phase`` column), summary.json (with
    ``mission_analysis``: each phase's start and end state, the opening-load and pull-up
    reports) and mission.png (drawn by ``figure``'s process when given, as
    :func:`write_simulation`)."""
    extra = {"mission_analysis": dict(analysis)} if analysis is not None else None
    name = MISSION_FIGURE_NAME if plot else None
    return _write_run(traj, Path(out_dir), extra, name, figure, analysis)


def write_sweep(result: SweepResult, out_dir: str | Path, *, plots: bool = True) -> dict[str, Path]:
    """Write sweep.csv, sweep.nc and the sweep figures into ``out_dir``."""
    from airdropsim.report.sweep_metrics_plot import plot_sweep_metrics
    from airdropsim.report.sweep_plots import plot_sweep_trajectories

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {
        "sweep.csv": result.write_csv(out / "sweep.csv"),
        "sweep.nc": result.write_netcdf(out / "sweep.nc"),
    }
    if plots:
        paths["sweep_trajectories.png"] = plot_sweep_trajectories(
            result, out / "sweep_trajectories.png"
        )
        paths["sweep_metrics.png"] = plot_sweep_metrics(result, out / "sweep_metrics.png")
    return paths


def write_comparison(result: ModelComparison, out_dir: str | Path) -> dict[str, Path]:
    """Write compare.json and model_comparison.png into ``out_dir``."""
    import json

    from airdropsim.report.comparison_plot import plot_model_comparison

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "compare.json"
    path.write_text(json.dumps(result.to_dict(), indent=2) + "\n")
    png = plot_model_comparison(result.trajectories, out / "model_comparison.png")
    paths = {"compare.json": path, "model_comparison.png": png}
    for model, traj in result.trajectories.items():
        name = f"trajectory_{model}.csv"
        paths[name] = traj.write_csv(out / name)
    return paths


def write_carp(
    solution: CarpSolution, out_dir: str | Path, extra: dict | None = None
) -> dict[str, Path]:
    """Write carp.json (the solution, with the entries of ``extra``: the wind per height
    band, the end point's uncertainty) and carp_trajectory.csv (the path from the ejection
    point to the end point in the target frame: t, x, y, z in s and m, and the phase
    code)."""
    import json

    import numpy as np

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "carp.json"
    path.write_text(json.dumps({**solution.to_dict(), **(extra or {})}, indent=2) + "\n")
    paths = {"carp.json": path}
    traj = solution.trajectory
    if traj:
        names = [n for n in ("t", "x", "y", "z", "phase") if n in traj]
        data = np.column_stack([np.asarray(traj[n], dtype=float) for n in names])
        tpath = out / "carp_trajectory.csv"
        np.savetxt(tpath, data, delimiter=",", header=",".join(names), comments="", fmt="%.10g")
        paths["carp_trajectory.csv"] = tpath
    return paths
