"""A job run beside a campaign's files (``analysis/montecarlo/beside.py``): in a forked
child when that is safe, in line otherwise, and its failure raised in the driver."""

from __future__ import annotations

import os
import threading
import time
from pathlib import Path

import pytest

from airdropsim.analysis.montecarlo.beside import start_beside


def _write_pid(path: Path) -> None:
    path.write_text(str(os.getpid()))


def test_the_job_runs_once_in_a_child_process_and_is_done_when_waited_for(tmp_path):
    out = tmp_path / "pid.txt"
    job = start_beside("the test file", _write_pid, out)
    assert job.pid is not None
    job.wait()
    assert int(out.read_text()) not in (os.getpid(), 0)
    assert job.pid is None
    job.wait()  # a second wait neither blocks nor runs it again
    assert int(out.read_text()) != os.getpid()


def test_a_failing_job_is_raised_in_the_driver_naming_it_and_its_reason(tmp_path, capfd):
    def fail(_arg):
        raise ValueError("no ink left")

    job = start_beside("the dispersion figure", fail, None)
    with pytest.raises(RuntimeError, match=r"the dispersion figure failed .*ValueError: no ink"):
        job.wait()
    assert "Traceback" in capfd.readouterr().err  # a failure here is a bug: its traceback


def test_with_another_thread_alive_the_job_runs_in_line_when_waited_for(tmp_path):
    """A fork would leave the other thread's locks held in the child: no fork then."""
    out = tmp_path / "pid.txt"
    stop = threading.Event()
    other = threading.Thread(target=stop.wait)
    other.start()
    try:
        job = start_beside("the test file", _write_pid, out)
        assert job.pid is None
        assert not out.exists()  # not before the files: when waited for, as before
        job.wait()
        assert int(out.read_text()) == os.getpid()
    finally:
        stop.set()
        other.join()


def test_an_in_line_failure_raises_its_own_exception():
    stop = threading.Event()
    other = threading.Thread(target=stop.wait)
    other.start()
    try:

        def fail(_arg):
            raise ValueError("no ink left")

        job = start_beside("the dispersion figure", fail, None)
        with pytest.raises(ValueError, match="no ink left"):
            job.wait()
    finally:
        stop.set()
        other.join()


def test_cancel_ends_a_running_child_at_once():
    job = start_beside("a slow job", lambda _arg: time.sleep(60), None)
    pid = job.pid
    t0 = time.perf_counter()
    job.cancel()
    assert time.perf_counter() - t0 < 5.0
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)  # reaped, not a zombie
    job.cancel()  # idempotent
