"""A job run beside a campaign's files (``analysis/montecarlo/beside.py``): in a forked
child when that is safe, in line otherwise, and its failure raised in the driver."""

from __future__ import annotations

import errno
import os
import signal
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


def test_a_failing_job_raises_its_own_exception_in_the_driver(capfd):
    """As the job would in line: a bug with its traceback on stderr, an ``OSError``
    (a full disk) as itself, for the CLI's one-line message."""

    def fail(_arg):
        raise ValueError("no ink left")

    job = start_beside("the dispersion figure", fail, None)
    with pytest.raises(ValueError, match="no ink left"):
        job.wait()
    assert "Traceback" in capfd.readouterr().err

    def disk_full(_arg):
        raise OSError(errno.ENOSPC, "No space left on device", "dispersion.png")

    job = start_beside("the dispersion figure", disk_full, None)
    with pytest.raises(OSError) as caught:
        job.wait()
    assert (caught.value.errno, caught.value.filename) == (errno.ENOSPC, "dispersion.png")
    assert "Traceback" not in capfd.readouterr().err


def test_a_child_that_dies_is_reported_naming_the_job():
    job = start_beside("the dispersion figure", lambda _arg: os.kill(os.getpid(), 9), None)
    with pytest.raises(RuntimeError, match=r"the dispersion figure failed .*ended with -9"):
        job.wait()


def test_an_interruption_while_waiting_ends_the_child_at_once():
    """Ctrl-C in the driver during ``wait`` kills and reaps the child, not waits for it."""

    def interrupt(signum, frame):
        raise KeyboardInterrupt

    job = start_beside("a slow job", lambda _arg: time.sleep(30), None)
    pid = job.pid
    previous = signal.signal(signal.SIGALRM, interrupt)
    t0 = time.perf_counter()
    try:
        signal.setitimer(signal.ITIMER_REAL, 0.2)
        with pytest.raises(KeyboardInterrupt):
            job.wait()
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    assert time.perf_counter() - t0 < 5.0
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)  # reaped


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
