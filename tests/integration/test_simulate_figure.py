"""``airdropsim simulate`` draws ``trajectory.png`` (``mission.png`` with ``--mission``) in
a process forked before the run (``report.outputs.prepare_figure``): the plotting modules
load there while the trajectory is integrated, the command's own process never imports
matplotlib, and the figure is the one drawn in line, byte for byte.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

from airdropsim.analysis.descent import analyse_descent
from airdropsim.analysis.mission import analyse_mission
from airdropsim.integrate.mission import run_mission
from airdropsim.integrate.simulate import simulate
from airdropsim.report.outputs import prepare_figure, write_mission, write_simulation
from airdropsim.scenario.load import reference_scenario
from tests.integration.test_cli import assert_one_line_error, run

#: Runs the CLI; says on stderr whether the figure was forked and whether this process
#: imported matplotlib.
_PROBE = """
import sys
from airdropsim.analysis import beside
real = beside.prepare_beside
def probe(*args, **kwargs):
    job = real(*args, **kwargs)
    print("figure: forked" if job.pid is not None else "figure: in line", file=sys.stderr)
    return job
beside.prepare_beside = probe
from airdropsim.cli.main import run
sys.argv = ["airdropsim", *sys.argv[1:]]
try:
    run()
finally:
    print(f"matplotlib here: {'matplotlib' in sys.modules}", file=sys.stderr)
"""


def _in_line_descent(s, out):
    traj = simulate(s, "pointmass")
    write_simulation(traj, out, analysis=analyse_descent(traj, s))


def _in_line_mission(s, out):
    result = run_mission(s, "pointmass")
    write_mission(result.trajectory, out, analyse_mission(result, s).to_dict())


@pytest.mark.parametrize(
    ("flags", "name", "in_line"),
    [([], "trajectory.png", _in_line_descent), (["--mission"], "mission.png", _in_line_mission)],
    ids=["descent", "mission"],
)
def test_simulate_forks_its_figure_and_never_imports_matplotlib_itself(
    tmp_path, flags, name, in_line
):
    out = tmp_path / "sim"
    args = ["simulate", *flags, "--model", "pointmass", "--out", str(out)]
    done = subprocess.run(
        [sys.executable, "-c", _PROBE, *args], capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stderr
    assert "figure: forked" in done.stderr
    assert "matplotlib here: False" in done.stderr
    # the same figure as drawn in line from the same run (Agg is deterministic)
    in_line(reference_scenario(), tmp_path / "in_line")
    assert (out / name).read_bytes() == (tmp_path / "in_line" / name).read_bytes()
    assert f"wrote {out / name}" in done.stdout


def test_a_figure_that_cannot_be_written_is_one_line_with_the_other_files_written(tmp_path):
    """A folder where the figure goes (``trajectory.png`` a folder holds it, as in line,
    and here that is a folder too): the child's ``OSError`` comes back as itself, exit
    2, no traceback."""
    out = tmp_path / "sim"
    (out / "trajectory.png" / "trajectory.png").mkdir(parents=True)
    proc = run("simulate", "--model", "pointmass", "--out", str(out))
    assert_one_line_error(proc, f"{out / 'trajectory.png' / 'trajectory.png'}: Is a directory")
    assert (out / "trajectory.csv").is_file() and (out / "summary.json").is_file()


def test_a_figure_prepared_for_one_file_refuses_to_draw_another(tmp_path):
    traj = simulate(reference_scenario(), "pointmass")
    with prepare_figure("trajectory.png") as figure:
        with pytest.raises(ValueError, match="trajectory.png was prepared, not the figure mission"):
            write_mission(traj, tmp_path, None, figure=figure)
    assert not (tmp_path / "mission.png").exists()
