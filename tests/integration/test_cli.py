"""The ``airdropsim`` console script, run as a real subprocess.

Bad input must give exit status 2 and exactly one line on stderr, with no traceback;
a normal run must write its files.
"""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import pytest

CLI = [sys.executable, "-m", "airdropsim.cli.main"]


def run(*args, cwd=None):
    return subprocess.run([*CLI, *args], capture_output=True, text=True, cwd=cwd, timeout=600)


def assert_one_line_error(proc, fragment):
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = [ln for ln in proc.stderr.strip().splitlines() if ln.strip()]
    assert len(lines) == 1, proc.stderr
    assert fragment in lines[0]


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["simulate", "does-not-exist.toml"], "not found"),
        (["simulate", "--set", "uav.mass=-2"], "uav.mass"),
        (["simulate", "--set", "parachute.diameter=0"], "parachute.diameter"),
        (["simulate", "--set", "uav.inertia=[1.0,0.1,0.1]"], "triangle inequality"),
        (["simulate", "--set", "uav.colour=1"], "unknown key"),
        (["simulate", "--set", "deployment.altitude=nan"], "finite"),
        (["simulate", "--set", 'uav.mass="x"'], "valid number"),
        (["simulate", "--model", "ballistic"], "unknown model"),
        (["example", "--set", "parachute.mass=-1"], "parachute.mass"),
    ],
)
def test_bad_input_exits_2_with_one_line(args, fragment):
    assert_one_line_error(run(*args), fragment)


def test_malformed_and_wrong_type_toml(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[uav]\nmass = = 3\n")
    assert_one_line_error(run("simulate", str(bad)), "malformed TOML")
    wrong = tmp_path / "wrong.toml"
    wrong.write_text('[parachute]\ndiameter = "big"\n')
    assert_one_line_error(run("simulate", str(wrong)), "parachute.diameter")


def test_example_prints_loadable_commented_toml(tmp_path):
    proc = run("example")
    assert proc.returncode == 0
    assert "# [kg]" in proc.stdout
    f = tmp_path / "ref.toml"
    f.write_text(proc.stdout)
    assert run("example", str(f)).stdout == proc.stdout


@pytest.mark.slow
def test_simulate_writes_csv_summary_and_plot(tmp_path):
    out = tmp_path / "run"
    proc = run(
        "simulate", "--model", "pointmass", "--out", str(out), "--set", "deployment.altitude=150"
    )
    assert proc.returncode == 0, proc.stderr
    with (out / "trajectory.csv").open() as fh:
        header = next(csv.reader(fh))
    for col in ["t", "x", "y", "z", "vx", "vy", "vz", "descent_rate", "pitch", "roll", "yaw"]:
        assert col in header
    summary = json.loads((out / "summary.json").read_text())
    assert summary["model"] == "pointmass"
    assert summary["scenario"]["deployment"]["altitude"] == 150
    assert summary["stop"] == "ground"
    assert (out / "trajectory.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
def test_demo_prints_the_three_models():
    proc = run("demo", "--set", "deployment.altitude=120")
    assert proc.returncode == 0, proc.stderr
    for name in ("multibody", "rigid", "pointmass"):
        assert name in proc.stdout


def test_numerical_failure_exits_3_with_a_clear_message(tmp_path):
    proc = run(
        "simulate",
        "--model",
        "pointmass",
        "--out",
        str(tmp_path / "x"),
        "--set",
        "integrator.max_rhs_evaluations=100",
    )
    assert proc.returncode == 3, proc.stderr
    assert "Traceback" not in proc.stderr
    assert "numerical failure" in proc.stderr and "step limit" in proc.stderr
    assert not (tmp_path / "x" / "trajectory.csv").exists()


@pytest.mark.slow
def test_release_prints_state_or_exits_1_with_the_failed_criterion(tmp_path):
    ok = run("release", "--out", str(tmp_path / "a"), "--set", "deployment.altitude=150")
    assert ok.returncode == 0, ok.stderr
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    rel = summary["descent_analysis"]["release"]
    assert abs(rel["pitch_deviation"]) < 5.0 and rel["vx"] < 3.0
    assert 10.0 <= rel["descent_rate"] <= 20.0
    # a 1.2 m canopy descends just under 10 m/s near the ground: the window is missed
    bad = run(
        "release",
        "--out",
        str(tmp_path / "b"),
        "--set",
        "parachute.diameter=1.2",
        "--set",
        "deployment.altitude=150",
    )
    assert bad.returncode == 1
    assert "descent_rate_min" in bad.stdout


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["sweep", "--diameter", ""], "empty"),
        (["sweep", "--diameter", "0.6,,1.0"], "empty"),
        (["sweep", "--diameter", "-0.6,1.0"], "parachute.diameter"),
        (["sweep", "--horizontal-speed", "30,abc"], "not a number"),
        (["sweep", "--vary", "parachute.colour=1,2"], "unknown scenario key"),
        (["sweep", "--vary", "parachute=1,2"], "table"),
        (["sweep"], "nothing to sweep"),
    ],
)
def test_bad_sweep_input_exits_2(args, fragment):
    assert_one_line_error(run(*args), fragment)


@pytest.mark.slow
def test_sweep_writes_csv_netcdf_and_figures(tmp_path):
    out = tmp_path / "sw"
    proc = run(
        "sweep",
        "--horizontal-speed",
        "30,50",
        "--diameter",
        "0.6,1.0",
        "--workers",
        "2",
        "--out",
        str(out),
        "--set",
        "deployment.altitude=200",
    )
    assert proc.returncode == 0, proc.stderr
    with (out / "sweep.csv").open() as fh:
        header = next(csv.reader(fh))
    for col in (
        "horizontal_speed diameter stabilization_time stabilization_x stabilization_drop "
        "release_found release_t release_x release_drop release_z release_descent_rate "
        "release_pitch extreme_regime"
    ).split():
        assert col in header, col
    import xarray as xr

    with xr.open_dataset(out / "sweep.nc", engine="h5netcdf") as ds:
        assert ds["x"].dims == ("horizontal_speed", "diameter", "t")
    for png in ("sweep_trajectories.png", "sweep_metrics.png"):
        assert (out / png).read_bytes()[:4] == b"\x89PNG"


@pytest.mark.slow
def test_compare_writes_table_json_and_plot(tmp_path):
    proc = run("compare", "--out", str(tmp_path / "c"), "--set", "deployment.altitude=200")
    assert proc.returncode == 0, proc.stderr
    data = json.loads((tmp_path / "c" / "compare.json").read_text())
    models = {r["model"] for r in data["rows"]}
    assert models == {"multibody", "rigid", "pointmass"}
    assert (tmp_path / "c" / "model_comparison.png").exists()


@pytest.mark.slow
def test_study_paper_writes_report_with_every_statement(tmp_path):
    out = tmp_path / "study"
    proc = run("study", "paper", "--out", str(out), "--workers", "2")
    assert proc.returncode == 0, proc.stderr
    report = (out / "report.md").read_text()
    for fragment in ("15.2", "59.3", "320-410", "38.7", "40 %", "< 5 %", "extreme regime"):
        assert fragment in report, fragment
    for model in ("multibody", "rigid", "pointmass"):
        assert (out / model / "sweep.csv").exists()
        assert (out / model / "sweep_trajectories.png").exists()
