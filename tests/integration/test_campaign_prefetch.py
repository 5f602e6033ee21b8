"""The output stage's modules are imported while a campaign's workers run.

``run_campaign`` imports its summary's and files' modules (and the caller's ``prefetch``)
in a thread started by the executor's ``started`` hook: once every chunk is submitted
and, for a forked pool, every worker exists, so that no worker inherits a half-done
import; the thread is joined before the summary, and also when the run fails, so that
nothing forked later inherits one either.  Real process pool, real chunks; the module to
prefetch is a file written here.

After the workers, the caller's ``beside`` job (the CLI's figure) runs in a forked child
while the driver writes the files: it sees the whole result, and its failure is raised
once the files are written.
"""

from __future__ import annotations

import json
import multiprocessing
import subprocess
import sys
import threading

import pytest

from airdropsim.analysis import montecarlo as mc
from airdropsim.analysis.montecarlo import campaign as campaign_module
from airdropsim.analysis.montecarlo.chunks import ChunkTask
from airdropsim.analysis.montecarlo.executors import _InProcess, _Pool
from airdropsim.scenario.load import reference_scenario
from tests.integration.test_cli import assert_one_line_error, run

MODULE = "figure_module_for_test"


def _tasks(n_chunks: int, size: int = 2) -> list[ChunkTask]:
    s = json.dumps(reference_scenario().to_dict())
    return [
        ChunkTask(s, 5, "multibody", "batch", "folded_fall", c, c * size, (c + 1) * size)
        for c in range(n_chunks)
    ]


def _prefetching() -> list[threading.Thread]:
    return [t for t in threading.enumerate() if t.name == "airdropsim-prefetch"]


@pytest.fixture
def figure_module(tmp_path, monkeypatch):
    """A module no one has imported yet, on the path, whose import takes 1 s (longer
    than the runs below take to fail), as matplotlib's does."""
    (tmp_path / f"{MODULE}.py").write_text("import time\n\ntime.sleep(1.0)\nLOADED = True\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, MODULE, raising=False)
    yield MODULE
    sys.modules.pop(MODULE, None)


def test_started_comes_once_after_the_pool_has_its_workers_before_any_result():
    ex = _Pool(2)
    events: list[object] = []
    try:
        started = lambda: events.append(("started", len(multiprocessing.active_children())))  # noqa: E731
        for task, cols in ex.run(_tasks(3), started):
            events.append(task.number)
            assert len(cols["index"]) == 2
    finally:
        ex.close()
    assert events[0] == ("started", 2)  # both workers forked before the hook ran
    assert sorted(events[1:]) == [0, 1, 2]


def test_in_process_executor_calls_started_before_its_first_chunk():
    events = []
    for task, _cols in _InProcess(1).run(_tasks(2), lambda: events.append("started")):
        events.append(task.number)
    assert events == ["started", 0, 1]


def test_the_callers_modules_are_imported_by_the_time_the_summary_is_made(
    tmp_path, monkeypatch, figure_module
):
    seen = {}
    real = campaign_module.summarize

    def summarize(*args, **kwargs):
        seen["loaded"] = figure_module in sys.modules
        seen["threads"] = _prefetching()
        return real(*args, **kwargs)

    monkeypatch.setattr(campaign_module, "summarize", summarize)
    camp = mc.Campaign(reference_scenario(), 5, chunk_size=2)
    mc.run_campaign(camp, 4, tmp_path / "out", workers=2, prefetch=(figure_module,))
    assert seen == {"loaded": True, "threads": []}  # imported here, and the thread joined
    assert sys.modules[figure_module].LOADED


def test_a_failing_run_joins_the_import_thread_before_it_raises(
    tmp_path, monkeypatch, figure_module
):
    def broken_disk(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(campaign_module, "write_chunk", broken_disk)
    camp = mc.Campaign(reference_scenario(), 5, chunk_size=2)
    with pytest.raises(OSError, match="disk full"):
        mc.run_campaign(camp, 4, tmp_path / "out", workers=2, prefetch=(figure_module,))
    assert _prefetching() == []
    assert figure_module in sys.modules  # the thread ran to its end


#: A campaign whose beside job writes its process id and the result's sample indices; in
#: a fresh interpreter, as the CLI runs (a test runner's worker may hold other threads,
#: which keep the job in line).
_BESIDE_CAMPAIGN = """
import json, os, sys, threading
from pathlib import Path
from airdropsim.analysis import montecarlo as mc
from airdropsim.scenario.load import reference_scenario

tmp = Path(sys.argv[1])

def job(result):
    index = [int(i) for i in result.columns["index"]]
    (tmp / "beside.json").write_text(json.dumps({"pid": os.getpid(), "index": index}))

camp = mc.Campaign(reference_scenario(), 5, chunk_size=2)
run = mc.run_campaign(camp, 4, tmp / "out", workers=2, beside=("the test file", job))
print(json.dumps({"driver": os.getpid(), "index": [int(i) for i in run.result.columns["index"]]}))
"""


def test_the_beside_job_sees_the_whole_result_in_another_process(tmp_path):
    done = subprocess.run(
        [sys.executable, "-c", _BESIDE_CAMPAIGN, str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr
    driver = json.loads(done.stdout.strip().splitlines()[-1])
    seen = json.loads((tmp_path / "beside.json").read_text())
    assert seen["index"] == [0, 1, 2, 3] == driver["index"]
    assert seen["pid"] != driver["driver"]
    assert (tmp_path / "out" / "samples.csv").is_file()


def test_a_failing_beside_job_is_raised_after_the_files_are_written(tmp_path):
    out = tmp_path / "out"

    def job(result):
        raise ValueError("no ink left")

    camp = mc.Campaign(reference_scenario(), 5, chunk_size=2)
    with pytest.raises(ValueError, match="no ink left"):  # as the job raised it
        mc.run_campaign(camp, 4, out, workers=1, beside=("the dispersion figure", job))
    assert all((out / name).is_file() for name in ("samples.csv", "montecarlo.nc"))


#: Runs the CLI, saying on stderr whether the figure's job was forked.
_FORK_PROBE = """
import sys
from airdropsim.analysis.montecarlo import campaign
real = campaign.start_beside
def probe(*args):
    job = real(*args)
    print("beside: forked" if job.pid is not None else "beside: in line", file=sys.stderr)
    return job
campaign.start_beside = probe
from airdropsim.cli.main import run
sys.argv = ["airdropsim", *sys.argv[1:]]
run()
"""


def test_the_cli_draws_its_figure_in_a_child_with_its_progress_bar_on(tmp_path):
    """Without ``--quiet`` the progress bar's refresh thread runs during the campaign; it
    is stopped and joined when the workers end, so the figure is still forked (a live
    thread would make it run in line, after the files)."""
    out = tmp_path / "mc"
    args = ["montecarlo", "--samples", "8", "--chunk-size", "4", "--workers", "2"]
    done = subprocess.run(
        [sys.executable, "-c", _FORK_PROBE, *args, "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr
    assert "beside: forked" in done.stderr
    assert (out / "dispersion.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(out.glob("*.tmp"))


def test_a_figure_that_cannot_be_written_is_one_line_naming_it_with_the_files_written(tmp_path):
    """A folder where the figure goes: the child's ``OSError`` comes back as itself and
    names the figure's own path (not its temporary name), exit 2, no traceback."""
    out = tmp_path / "mc"
    (out / "dispersion.png").mkdir(parents=True)
    proc = run("montecarlo", "--samples", "8", "--chunk-size", "4", "--quiet", "--out", str(out))
    assert_one_line_error(proc, f"{out / 'dispersion.png'}: Is a directory")
    assert (out / "samples.csv").is_file() and not list(out.glob("*.tmp"))
