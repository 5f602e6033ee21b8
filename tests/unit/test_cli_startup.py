"""The CLI starts at once: its help and its bad-input errors import no heavy module.

Structural, not a wall-time test (issue 13, item 5): ``airdropsim.cli.main`` is imported
in a fresh interpreter, the help and a bad-input error are produced in it, and none of
the modules that take seconds to import (matplotlib, scipy.integrate, xarray, dask,
numba and the package's kernels) may be in ``sys.modules`` afterwards.  The times are
printed by ``benchmarks/startup.py``.
"""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys

import pytest

HEAVY = (
    "matplotlib",
    "scipy.integrate",
    "scipy.optimize",
    "xarray",
    "dask",
    "pandas",
    "numba",
    "numpy",
    "airdropsim.models.registry",
    "airdropsim.integrate.batch",
    "airdropsim.integrate.simulate",
    "airdropsim.analysis.montecarlo",
    "airdropsim.report.plots",
)

PROBE = """
import contextlib, io, json, sys
from airdropsim.cli.main import app
with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
    try:
        app(sys.argv[1:])
    except SystemExit as exit:
        code = exit.code
print(json.dumps({"code": code, "heavy": [m for m in HEAVY if m in sys.modules]}))
"""


def _probe(*args: str) -> dict:
    code = f"HEAVY = {HEAVY!r}\n{PROBE}"
    proc = subprocess.run(
        [sys.executable, "-c", code, *args], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


def test_every_heavy_module_named_exists():
    # a renamed module would leave its entry unable to fail
    assert [m for m in HEAVY if importlib.util.find_spec(m) is None] == []


def test_importing_the_cli_imports_no_heavy_module():
    code = f"import sys, airdropsim.cli.main\nprint([m for m in {HEAVY!r} if m in sys.modules])"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"


@pytest.mark.parametrize(
    "args",
    [
        ["--help"],
        ["simulate", "--help"],
        ["montecarlo", "--help"],
        ["study", "paper", "--help"],
        ["warmup", "--help"],
        ["predict", "--help"],
    ],
)
def test_help_imports_no_heavy_module(args):
    result = _probe(*args)
    assert result["code"] == 0
    assert result["heavy"] == []


@pytest.mark.parametrize(
    "args",
    [
        ["simulate", "--set", "uav.mas=5"],
        ["montecarlo", "--set", "parachute.diameter=1e-9"],
        ["stability", "--height", "1e9"],
        ["sweep", "--out", __file__],
        ["example", "--set", "wind.speed=-1"],
        ["simulate", "--engine", "warp"],
        ["report", "/nonexistent-airdropsim-folder"],
        ["predict"],
    ],
)
def test_a_bad_input_error_imports_no_heavy_module(args):
    result = _probe(*args)
    assert result["code"] == 2
    assert result["heavy"] == []
