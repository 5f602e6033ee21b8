"""Bad command lines and option values refused in one line (exit status 2, no traceback).

Found by an adversarial review of every command (2026-12-18): the parser's usage block
(four lines), a key with a line break (two lines), an option named by its setting
instead of the option the user gave, a traceback for a scheduler that is not an
address, a malformed campaign file reported as "a different campaign", an unbounded
read of a device as a scenario, ``true`` read as the number 1, and an output grid
that would fill the memory.  Each runs the real console script in a subprocess.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

CLI = [sys.executable, "-m", "airdropsim.cli.main"]


def _run(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [*CLI, *args], capture_output=True, text=True, timeout=300, cwd=cwd
    )  # fmt: skip


def _one_line_error(proc: subprocess.CompletedProcess, *fragments: str) -> str:
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    errors = [line for line in lines if line.startswith("error:")]
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr and "Usage:" not in proc.stderr, proc.stderr
    assert len(errors) == 1 and "\n" not in errors[0], proc.stderr
    for f in fragments:
        assert f in errors[0], (f, errors[0])
    return errors[0]


@pytest.mark.parametrize(
    ("args", "fragments"),
    [
        (["simulate", "--bogus-option", "1"], ["--bogus-option", "airdropsim simulate --help"]),
        (["frobnicate"], ["frobnicate", "airdropsim --help"]),
        (["predict", "--samples", "abc"], ["--samples"]),
        (["compare", "--max-gap", "-1"], ["--max-gap"]),
    ],
)
def test_a_usage_error_is_one_line(args, fragments):
    proc = _run(*args)
    assert proc.stderr.count("\n") == 1  # nothing but the error line
    _one_line_error(proc, *fragments)


def test_a_key_with_a_line_break_is_reported_on_one_line():
    _one_line_error(_run("example", "--set", "uav.ma\nss=5"), "uav.ma\\nss", "unknown key")


def test_help_still_exits_zero():
    proc = _run("simulate", "--help")
    assert proc.returncode == 0 and "Usage" in proc.stdout


@pytest.mark.parametrize(
    ("args", "option"),
    [
        (["--samples", "0"], "--samples:"),  # was named --min-samples
        (["--floor", "nan"], "--floor:"),  # was named --floor-height, no such option
        (["--threads", "0"], "--threads:"),  # was accepted
        (["--threads", "-2"], "--threads:"),  # was an IndexError traceback in the runner
        (["--threads", "100000"], "--threads:"),  # was numba's ValueError traceback
    ],
)
def test_predict_names_the_option_the_user_gave(args, option, tmp_path):
    proc = _run("predict", "--replay", str(tmp_path / "none.csv"), *args, "--out", str(tmp_path))
    _one_line_error(proc, option)


def test_a_scheduler_that_is_not_an_address_is_refused(tmp_path):
    proc = _run("montecarlo", "--samples", "4", "--scheduler", "notanaddr", "--out",
                str(tmp_path / "mc"))  # fmt: skip
    _one_line_error(proc, "--scheduler notanaddr", "not a scheduler address")


def test_resume_over_a_malformed_campaign_file_says_so(tmp_path):
    out = tmp_path / "mc"
    out.mkdir()
    (out / "campaign.json").write_text("{broken")
    proc = _run("montecarlo", "--samples", "4", "--resume", "--out", str(out))
    _one_line_error(proc, "campaign.json is not readable JSON")


def test_compare_refuses_a_non_finite_event_time(tmp_path):
    proc = _run("compare", "--reference", str(tmp_path / "ref.csv"), "--event-time", "nan")
    _one_line_error(proc, "--event-time", "finite")


def test_a_scenario_larger_than_the_cap_is_refused_without_reading_it_whole(tmp_path):
    big = tmp_path / "big.toml"
    big.write_text("# padding\n" * 500_000)  # 5 MB of comments
    _one_line_error(_run("example", str(big)), "big.toml", "not a scenario file")
    if os.path.exists("/dev/zero"):  # an endless device: read until the cap only
        _one_line_error(_run("example", "/dev/zero"), "/dev/zero")


@pytest.mark.parametrize(
    "setting",
    ["uav.mass=true", "wind.turbulence_seed=true", "uav.inertia=[0.0105, true, 0.4]"],
)
def test_a_boolean_is_not_a_number(setting):
    key = setting.split("=")[0].split(".")[1]
    _one_line_error(_run("example", "--set", setting), key, "a number, got a boolean")


def test_an_output_grid_that_would_fill_the_memory_is_refused():
    proc = _run("simulate", "--set", "integrator.output_dt=1e-7")
    _one_line_error(proc, "output_dt", "output rows", "at most 200,000")


@pytest.mark.parametrize("name", ['a"b', "C:\\temp\\new", "tab\there", "bell\x07", "naïve ✓"])
def test_a_scenario_name_survives_the_written_toml(name):
    # the printed TOML was unreadable for a quote, and turned "\\t" into a tab
    from airdropsim.scenario.load import reference_scenario

    expected = reference_scenario([f"name={name}"]).name
    proc = _run("example", "--set", f"name={name}")
    assert proc.returncode == 0, proc.stderr
    assert tomllib.loads(proc.stdout)["name"] == expected


def test_a_seed_without_a_sample_is_named_in_a_warning(tmp_path):
    proc = _run("simulate", "--model", "pointmass", "--seed", "5", "--out", str(tmp_path / "s"))
    assert proc.returncode == 0, proc.stderr
    assert "warning: --seed 5 is ignored without --sample" in proc.stderr


def test_steady_wind_keys_a_profile_replaces_are_named_in_a_warning(tmp_path):
    profile = tmp_path / "wind.csv"
    profile.write_text("height [m AGL],speed,direction\n0,5,270\n600,7,290\n")
    proc = _run("example", "--set", f"wind.profile={profile}", "--set", "wind.speed=8",
                "--set", 'wind.shear="power"')  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "warning: wind.speed, wind.shear: not used with wind.profile" in proc.stderr
    quiet = _run("example", "--set", f"wind.profile={profile}")
    assert quiet.returncode == 0 and "warning" not in quiet.stderr


def test_an_empty_out_folder_name_is_refused(tmp_path):
    # Path("") is the current folder: the run wrote there although no folder was named
    _one_line_error(_run("simulate", "--out", "", cwd=tmp_path), "--out", "empty folder name")
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("args", [[], ["study"]])
def test_no_command_prints_the_help_not_an_error(args):
    proc = _run(*args)
    assert proc.returncode == 2 and "error:" not in proc.stderr
    assert "Usage: airdropsim" in proc.stdout + proc.stderr
    assert "\\n" not in proc.stdout + proc.stderr  # not squeezed onto one line


def test_a_large_non_ascii_file_is_refused_for_its_size(tmp_path):
    big = tmp_path / "big.toml"
    big.write_text("# é\n" * 1_500_000, encoding="utf-8")  # 7.5 MB
    _one_line_error(_run("example", str(big)), "larger than 4 MiB")


def test_the_profile_surface_layer_keys_are_not_called_unused(tmp_path):
    profile = tmp_path / "wind.csv"
    profile.write_text("height [m AGL],speed,direction\n10,5,270\n600,7,290\n")
    proc = _run("example", "--set", f"wind.profile={profile}", "--set",
                'wind.profile_surface="power"', "--set", "wind.shear_exponent=0.25")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "warning" not in proc.stderr
