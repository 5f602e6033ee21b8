"""Integration tests of airdropsim.report.plots on real (short) simulations."""

from __future__ import annotations

import ast
import threading
from pathlib import Path

import pytest

import airdropsim.report.plots as plots_module
from airdropsim.integrate.simulate import simulate
from airdropsim.report.comparison_plot import plot_model_comparison
from airdropsim.report.plots import plot_trajectory
from airdropsim.scenario.load import reference_scenario
from tests.reference.png import assert_png


@pytest.fixture(scope="module")
def short_runs():
    """Runs of the reference scenario with each model, cut at 15 s."""
    scenario = reference_scenario(["integrator.t_end=15"])
    return {model: simulate(scenario, model) for model in ("multibody", "rigid", "pointmass")}


def test_trajectory_plot_multibody(tmp_path, short_runs):
    out = plot_trajectory(short_runs["multibody"], tmp_path / "trajectory.png")
    assert out == tmp_path / "trajectory.png"
    assert_png(out)


def test_trajectory_plot_with_markers(tmp_path, short_runs):
    markers = {"stabilised": 5.5, "release": 8.0, "after the run": 99.0}
    out = plot_trajectory(
        short_runs["multibody"],
        tmp_path / "marked.png",
        title="reference drop with events",
        markers=markers,
    )
    assert_png(out)


def test_trajectory_plot_without_modal_columns(tmp_path, short_runs):
    traj = short_runs["pointmass"]
    assert "q1" not in traj.columns
    out = plot_trajectory(traj, tmp_path / "pointmass.png", markers={"stabilised": 6.0})
    assert_png(out)


def test_trajectory_plot_into_directory(tmp_path, short_runs):
    out = plot_trajectory(short_runs["multibody"], tmp_path)
    assert out == tmp_path / "trajectory.png"
    assert_png(out)


def test_trajectory_plot_rejects_bad_marker(tmp_path, short_runs):
    with pytest.raises(ValueError, match="marker"):
        plot_trajectory(short_runs["multibody"], tmp_path / "bad.png", markers={"x": "soon"})
    with pytest.raises(ValueError, match="finite"):
        plot_trajectory(short_runs["multibody"], tmp_path / "bad.png", markers={"x": float("nan")})


def test_model_comparison_plot(tmp_path, short_runs):
    out = plot_model_comparison(short_runs, tmp_path / "comparison.png")
    assert out == tmp_path / "comparison.png"
    assert_png(out)


def test_model_comparison_creates_parents_and_fills_directory(tmp_path, short_runs):
    out = plot_model_comparison(short_runs, tmp_path / "nested" / "cmp.png")
    assert out == tmp_path / "nested" / "cmp.png"
    assert_png(out)
    out = plot_model_comparison(short_runs, tmp_path)
    assert out == tmp_path / "model_comparison.png"
    assert_png(out)


def test_model_comparison_rejects_empty(tmp_path):
    with pytest.raises(ValueError):
        plot_model_comparison({}, tmp_path / "empty.png")


def test_plots_render_from_threads(tmp_path, short_runs):
    errors: list[BaseException] = []

    def render(i: int) -> None:
        try:
            plot_trajectory(short_runs["multibody"], tmp_path / f"thread{i}.png")
        except BaseException as exc:  # reported by the assertion below
            errors.append(exc)

    threads = [threading.Thread(target=render, args=(i,)) for i in range(3)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert not errors
    for i in range(3):
        assert_png(tmp_path / f"thread{i}.png")


def test_plots_import_only_results():
    """The report layer reads result objects; it never imports physics or models."""
    tree = ast.parse(Path(plots_module.__file__).read_text())
    imported = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module:
            imported.add(node.module)
        elif isinstance(node, ast.Import):
            imported.update(alias.name for alias in node.names)
    ours = {m for m in imported if m.split(".")[0] == "airdropsim"}
    # results, and the report layer's file-name helper (no physics in either)
    allowed = ("airdropsim.results", "airdropsim.report.paths")
    assert ours and all(m.startswith(allowed) for m in ours), ours
