"""Integration tests of airdropsim.report.sweep_plots on real (small) sweeps."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

import airdropsim.report.sweep_plots as sweep_plots_module
from airdropsim.analysis.sweep import run_sweep
from airdropsim.report.sweep_metrics_plot import plot_sweep_metrics
from airdropsim.report.sweep_plots import abbreviate_reason, plot_sweep_trajectories
from airdropsim.scenario.load import reference_scenario
from tests.reference.png import assert_png


@pytest.fixture(scope="module")
def paper_sweep():
    """Two ejection speeds x two canopy diameters (the paper's axes)."""
    axes = {"horizontal_speed": [30.0, 50.0], "diameter": [0.6, 1.2]}
    return run_sweep(reference_scenario([]), axes, workers=2)


@pytest.fixture(scope="module")
def vary_sweep():
    """A one-axis ``--vary``-style sweep over a key that is not a paper axis."""
    return run_sweep(reference_scenario([]), {"parachute.mass": [0.08, 0.12]}, workers=2)


def test_paper_sweep_has_expected_shape(paper_sweep):
    assert list(paper_sweep.axes) == ["deployment.horizontal_speed", "parachute.diameter"]
    assert len(paper_sweep.rows) == 4
    assert paper_sweep.trajectories["x"].shape[:2] == (2, 2)


def test_sweep_trajectories_plot(tmp_path, paper_sweep):
    out = plot_sweep_trajectories(paper_sweep, tmp_path / "trajectories.png")
    assert out == tmp_path / "trajectories.png"
    assert_png(out)


def test_sweep_metrics_plot(tmp_path, paper_sweep):
    out = plot_sweep_metrics(paper_sweep, tmp_path / "metrics.png")
    assert out == tmp_path / "metrics.png"
    assert_png(out)


def test_sweep_plots_into_directory(tmp_path, paper_sweep):
    out = plot_sweep_trajectories(paper_sweep, tmp_path)
    assert out == tmp_path / "sweep_trajectories.png"
    assert_png(out)
    out = plot_sweep_metrics(paper_sweep, tmp_path / "nested" / "m.png")
    assert out == tmp_path / "nested" / "m.png"
    assert_png(out)


def test_one_axis_vary_sweep_plots(tmp_path, vary_sweep):
    assert list(vary_sweep.axes) == ["parachute.mass"]
    assert_png(plot_sweep_trajectories(vary_sweep, tmp_path / "vary_trajectories.png"))
    assert_png(plot_sweep_metrics(vary_sweep, tmp_path / "vary_metrics.png"))


def test_sweep_plots_with_missing_points(tmp_path, paper_sweep):
    """Cases without stabilisation/release points, or without a run, are omitted."""
    rows = [dict(r) for r in paper_sweep.rows]
    rows[0].update(
        stabilization_time=None,
        stabilization_x=None,
        stabilization_drop=None,
        release_found=False,
        release_x=None,
        release_drop=None,
        release_reason="criteria never satisfied at any sample: pitch, descent_rate_min",
    )
    rows[1] = {
        k: rows[1][k] for k in ("horizontal_speed", "diameter", "model", "extreme_regime")
    } | {"status": "numerical failure: step size too small", "release_found": False}
    trajectories = {k: np.array(v, copy=True) for k, v in paper_sweep.trajectories.items()}
    for values in trajectories.values():
        values[0, 1, :] = np.nan
    broken = type(paper_sweep)(
        paper_sweep.model, paper_sweep.axes, rows, paper_sweep.t, trajectories
    )
    assert_png(plot_sweep_trajectories(broken, tmp_path / "broken_trajectories.png"))
    assert_png(plot_sweep_metrics(broken, tmp_path / "broken_metrics.png"))


def test_sweep_plots_reject_mismatched_rows(tmp_path, paper_sweep):
    short = type(paper_sweep)(
        paper_sweep.model,
        paper_sweep.axes,
        paper_sweep.rows[:3],
        paper_sweep.t,
        paper_sweep.trajectories,
    )
    with pytest.raises(ValueError, match="rows"):
        plot_sweep_metrics(short, tmp_path / "bad.png")
    with pytest.raises(ValueError, match="rows"):
        plot_sweep_trajectories(short, tmp_path / "bad.png")


def test_abbreviate_reason():
    reason = (
        "each criterion holds at some sample but never all at once; descent_rate_min "
        "overlaps least with the others (0.05 s of coincidence summed over the other "
        "criteria); at t = 3 s, where 4 of 5 criteria hold, violated: descent_rate_min: "
        "9.875 m/s at t = 3 s, below 10 m/s by 0.1247 m/s"
    )
    assert abbreviate_reason({"release_reason": reason}) == "descent rate below 10 m/s"
    exceeds = "... violated: pitch: 7.5 deg at t = 2 s, exceeds 5 deg by 2.5 deg"
    assert abbreviate_reason({"release_reason": exceeds}) == "pitch deviation above 5 deg"
    assert abbreviate_reason({"status": "numerical failure: x"}) == "numerical failure"
    never = "criteria never satisfied at any sample: pitch, cross_track_speed"
    assert abbreviate_reason({"release_reason": never}) == (
        "never met: pitch deviation, cross-track speed"
    )


def test_sweep_plots_import_only_results():
    """The report layer reads result objects; it never imports the pipeline stages."""
    tree = ast.parse(Path(sweep_plots_module.__file__).read_text())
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
    assert "matplotlib.pyplot" not in imported
