"""The worked example of examples/validation/ runs as a test (issue 6, item 4).

It generates a synthetic drop test from a multibody run with known coefficients,
runs ``compare --reference`` and ``fit-aero`` on it through the CLI, and checks the
round trip with the tolerances stated in docs/validation.md:

- every fitted coefficient inside its simultaneous 95 % interval, at most 4 of 23
  outside their individual 95 % intervals, C_D0, C_Na and C_m0 within 1 %;
- the calibrated multibody model (and the same started from the hand-off state)
  within 1.5 times the GPS noise per axis, the calibration lowering the height error.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "validation" / "drop_test.py"


@pytest.mark.slow
def test_validation_example_round_trip(tmp_path):
    out = tmp_path / "example"
    proc = subprocess.run(
        [sys.executable, str(EXAMPLE), "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["passed"], summary["checks"]
    failed = [name for name, ok in summary["checks"].items() if not ok]
    assert failed == []
    rows = summary["coefficients"]
    assert len(rows) == 23 and all(r["identifiable"] for r in rows)
    by = {r["name"]: r for r in rows}
    assert by["C_D0"]["fitted"] == pytest.approx(0.80, rel=0.01)
    assert by["C_Na"]["fitted"] == pytest.approx(0.90, rel=0.01)
    assert by["C_m0"]["fitted"] == pytest.approx(-0.04, rel=0.01)
    # the GPS file had a dropout: it is excluded, not interpolated over
    cal = json.loads((out / "compare_calibrated" / "compare.json").read_text())
    assert cal["reference"]["gaps"] and cal["reference"]["kind"] == "geodetic"
    assert cal["reference"]["alignment"]["origin"] == "file"
    assert set(cal["models"]) == {"multibody", "rigid", "pointmass"}
    for name in ("report.md", "coefficients.png", "fit/aero_fit.toml", "fit/aero_fit.json"):
        assert (out / name).exists(), name
    assert "PASS" in proc.stdout
