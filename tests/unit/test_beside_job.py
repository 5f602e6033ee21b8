"""A job run beside the process's work (``analysis/beside.py``): in a forked child when
that is safe, in line otherwise, and its failure raised in the driver; a prepared job
(forked before its argument exists) imports its modules in the child and runs once given.

The fork is made only in a process without other Python threads, which a test runner's
worker (after other test files) need not be, so the forking cases run in a fresh
interpreter of their own (:data:`CASES`); the in-line cases start a thread themselves.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time

import pytest

from airdropsim.analysis.beside import prepare_beside, start_beside

#: Each case runs in a fresh interpreter and prints one JSON line of what it saw.
CASES = r"""
import errno, json, os, signal, sys, threading, time
from pathlib import Path
from airdropsim.analysis.beside import prepare_beside, start_beside

case, tmp = sys.argv[1], Path(sys.argv[2])
seen = {"threads": threading.active_count(), "driver": os.getpid()}

def write_pid(path):
    path.write_text(str(os.getpid()))

def fail(_arg):
    raise ValueError("no ink left")

def disk_full(_arg):
    raise OSError(errno.ENOSPC, "No space left on device", "dispersion.png")

def interrupt(signum, frame):
    raise KeyboardInterrupt

def gone(pid):  # ended and reaped (a zombie still answers kill 0)
    try:
        os.kill(pid, 0)
        return False
    except ProcessLookupError:
        return True

if case == "once":
    job = start_beside("the test file", write_pid, tmp / "pid.txt")
    seen["forked"] = job.pid is not None
    job.wait()
    seen["child"] = int((tmp / "pid.txt").read_text())
    seen["reaped"] = job.pid is None
    job.wait()  # a second wait neither blocks nor runs it again
elif case in ("bug", "oserror"):
    job = start_beside("the dispersion figure", fail if case == "bug" else disk_full, None)
    seen["forked"] = job.pid is not None
    try:
        job.wait()
    except Exception as err:
        seen["raised"] = [type(err).__name__, str(err), getattr(err, "errno", None),
                          getattr(err, "filename", None)]
        seen["notes"] = getattr(err, "__notes__", [])
elif case == "two_alive":  # each child reads its argument's length, not to the pipe's end
    t0 = time.perf_counter()
    a = prepare_beside("job a", write_pid)
    b = prepare_beside("job b", write_pid)
    c = start_beside("job c", write_pid, tmp / "c.txt")
    seen["forked"] = None not in (a.pid, b.pid, c.pid)
    a.give(tmp / "a.txt")
    a.wait()
    c.wait()
    b.give(tmp / "b.txt")
    b.wait()
    seen["seconds"] = time.perf_counter() - t0
    seen["ran"] = sorted(p.name for p in tmp.iterdir())
elif case == "orphan":  # the parent dies, another process holds the pipe open
    job = prepare_beside("the test file", lambda _arg: write_pid(tmp / "pid.txt"))
    holder = os.fork()
    if holder == 0:  # off the test's output pipes, which it would hold open too
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, 1)
        os.dup2(null, 2)
        time.sleep(60)
        os._exit(0)
    seen["forked"] = job.pid is not None
    seen["child"], seen["holder"] = job.pid, holder
    print(json.dumps(seen), flush=True)
    os._exit(0)  # without giving, waiting or cancelling
elif case in ("long_message", "unpicklable"):
    class PathError(Exception):  # pickles, but its __init__ cannot be called back
        def __init__(self, path, why):
            super().__init__(f"{path}: {why}")
    def long_message(_arg):
        raise ValueError("x" * 70000)
    def unpicklable(_arg):
        raise PathError("dispersion.png", "no ink left")
    job = prepare_beside("the test figure", long_message if case == "long_message" else unpicklable)
    seen["forked"] = job.pid is not None
    job.give(None)
    try:
        job.wait()
    except Exception as err:
        seen["raised"] = [type(err).__name__, str(err)]
        seen["notes"] = getattr(err, "__notes__", [])
elif case == "killed":
    job = start_beside("the dispersion figure", lambda _a: os.kill(os.getpid(), 9), None)
    seen["forked"] = job.pid is not None
    try:
        job.wait()
    except RuntimeError as err:
        seen["raised"] = str(err)
elif case in ("interrupted", "cancelled", "left_block"):  # a slow job, ended early
    t0 = time.perf_counter()
    if case == "left_block":  # the run fails inside the with block of a prepared job
        try:
            with prepare_beside("a slow job", lambda _a: time.sleep(30)) as job:
                seen["forked"], pid = job.pid is not None, job.pid
                job.give(None)
                raise ValueError("the run failed")
        except ValueError:
            pass
    else:
        job = start_beside("a slow job", lambda _a: time.sleep(30), None)
        seen["forked"], pid = job.pid is not None, job.pid
        if case == "interrupted":  # Ctrl-C while the driver waits
            signal.signal(signal.SIGALRM, interrupt)
            signal.setitimer(signal.ITIMER_REAL, 0.2)
            try:
                job.wait()
            except KeyboardInterrupt:
                seen["raised"] = "KeyboardInterrupt"
        else:
            job.cancel()
            job.cancel()  # idempotent
    seen["seconds"] = time.perf_counter() - t0
    seen["reaped"] = gone(pid)
elif case == "prepared":
    def report(arg):  # writes to a fixed file: it could run before it is given
        (tmp / "seen.json").write_text(
            json.dumps([os.getpid(), "xml.dom.minidom" in sys.modules, arg]))
    job = prepare_beside("the test file", report, imports=("xml.dom.minidom",))
    seen["forked"] = job.pid is not None
    time.sleep(0.2)
    seen["ran_before_given"] = (tmp / "seen.json").exists()
    job.give("the argument")
    job.wait()
    seen["child"], seen["imported_in_child"], seen["arg"] = json.loads(
        (tmp / "seen.json").read_text())
    seen["imported_here"] = "xml.dom.minidom" in sys.modules
    seen["reaped"] = job.pid is None
elif case == "never_given":
    job = prepare_beside("the test file", lambda path: path.write_text("ran"))
    seen["forked"] = job.pid is not None
    pid = job.pid
    job.wait()  # ends the waiting child: it runs nothing
    seen["ran"] = any(tmp.iterdir())
    seen["reaped"] = job.pid is None and gone(pid)
elif case == "prepared_bug":
    job = prepare_beside("the trajectory figure", fail)
    seen["forked"] = job.pid is not None
    job.give(b"x" * (1 << 21))  # more than a pipe holds: written while the child reads
    try:
        job.wait()
    except ValueError as err:
        seen["raised"] = str(err)
elif case == "died_before_given":
    job = prepare_beside("the trajectory figure", write_pid)
    seen["forked"] = job.pid is not None
    os.kill(job.pid, signal.SIGKILL)
    time.sleep(0.2)
    job.give(b"x" * (1 << 21))  # no reader: not an error here
    try:
        job.wait()
    except RuntimeError as err:
        seen["raised"] = str(err)
print(json.dumps(seen))
"""


def _run(case: str, tmp_path) -> tuple[dict, str]:
    done = subprocess.run(
        [sys.executable, "-c", CASES, case, str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    seen = json.loads(done.stdout.strip().splitlines()[-1])
    assert seen["threads"] == 1 and seen["forked"], seen  # the case tests the fork
    return seen, done.stderr


def test_the_job_runs_once_in_a_child_process_and_is_done_when_waited_for(tmp_path):
    seen, _ = _run("once", tmp_path)
    assert seen["child"] not in (seen["driver"], 0)
    assert seen["reaped"]


def test_a_bug_in_the_job_is_raised_in_the_driver_with_the_childs_traceback_as_a_note(tmp_path):
    seen, err = _run("bug", tmp_path)
    assert seen["raised"][:2] == ["ValueError", "no ink left"]  # as the job raised it
    (note,) = seen["notes"]
    assert "in the child process of the dispersion figure" in note
    assert "Traceback" in note and "no ink left" in note
    assert "Traceback" not in err  # printed once, by whoever reports the error


def test_an_exception_with_a_long_message_comes_back_whole(tmp_path):
    seen, _ = _run("long_message", tmp_path)
    assert seen["raised"] == ["ValueError", "x" * 70000]
    (note,) = seen["notes"]
    assert "in the child process of the test figure" in note


def test_an_exception_that_does_not_unpickle_comes_back_with_its_type_and_message(tmp_path):
    seen, _ = _run("unpicklable", tmp_path)
    assert seen["raised"] == ["RuntimeError", "PathError: dispersion.png: no ink left"]


def test_two_live_jobs_do_not_wait_for_each_others_pipes(tmp_path):
    seen, _ = _run("two_alive", tmp_path)
    assert seen["ran"] == ["a.txt", "b.txt", "c.txt"]
    assert seen["seconds"] < 10.0


def _ended(pid: int) -> bool:
    """The process is gone, or a zombie (a container's init need not reap orphans)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] in ("Z", "X")
    except FileNotFoundError:
        return True


def test_a_prepared_child_whose_parent_died_ends_even_if_its_pipe_stays_open(tmp_path):
    """Another process forked from the parent holds the argument pipe open, so no end of
    file comes: the child notices that its parent is gone (it checks each second)."""
    t0 = time.monotonic()
    seen, _ = _run("orphan", tmp_path)  # returns when the child, holding its stdout, ends
    try:
        assert time.monotonic() - t0 < 20.0  # not the 60 s of the holder's sleep
        deadline = time.monotonic() + 15.0
        while not _ended(seen["child"]) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert _ended(seen["child"])
        assert not (tmp_path / "pid.txt").exists()  # it ran nothing
    finally:
        os.kill(seen["holder"], 9)


def test_an_oserror_of_the_job_comes_back_as_itself_for_the_one_line_message(tmp_path):
    """A full disk: the CLI's one line and exit 2, as when the figure is drawn in line."""
    seen, err = _run("oserror", tmp_path)
    assert seen["raised"][0] == "OSError"
    assert seen["raised"][2:] == [28, "dispersion.png"]  # ENOSPC, the file
    assert "Traceback" not in err


@pytest.mark.parametrize(
    ("case", "label"),
    [("killed", "the dispersion figure"), ("died_before_given", "the trajectory figure")],
    ids=["while_running", "before_it_was_given_its_argument"],
)
def test_a_child_that_dies_is_reported_naming_the_job_when_waited_for(tmp_path, case, label):
    """Killed while it runs, or (a prepared job) before it is given its argument: the
    giving is not an error, the wait is."""
    seen, _ = _run(case, tmp_path)
    assert f"{label} failed (in its child process)" in seen["raised"]
    assert "ended with -9" in seen["raised"]


@pytest.mark.parametrize("case", ["interrupted", "cancelled", "left_block"])
def test_ctrl_c_while_waiting_a_cancel_or_leaving_the_with_block_ends_the_child_at_once(
    tmp_path, case
):
    """The child is killed and reaped at once, not waited for over its 30 s; for Ctrl-C
    during ``wait``, the interruption is raised in the driver."""
    seen, _ = _run(case, tmp_path)
    assert seen["seconds"] < 5.0 and seen["reaped"]
    if case == "interrupted":
        assert seen["raised"] == "KeyboardInterrupt"


def test_a_prepared_job_imports_its_modules_in_the_child_and_runs_once_given(tmp_path):
    seen, _ = _run("prepared", tmp_path)
    assert not seen["ran_before_given"]
    assert seen["arg"] == "the argument"
    assert seen["child"] != seen["driver"]
    assert seen["imported_in_child"] and not seen["imported_here"]
    assert seen["reaped"]


def test_a_prepared_job_never_given_runs_nothing_and_its_child_ends(tmp_path):
    seen, _ = _run("never_given", tmp_path)
    assert not seen["ran"] and seen["reaped"]


def test_a_prepared_job_that_fails_on_a_large_argument_raises_in_the_driver(tmp_path):
    seen, _ = _run("prepared_bug", tmp_path)
    assert seen["raised"] == "no ink left"


@pytest.fixture
def other_thread():
    """A thread alive beside the test: a fork would leave its locks held in the child."""
    stop = threading.Event()
    thread = threading.Thread(target=stop.wait)
    thread.start()
    yield thread
    stop.set()
    thread.join()


def test_with_another_thread_alive_the_job_runs_in_line_when_waited_for(tmp_path, other_thread):
    out = tmp_path / "pid.txt"
    job = start_beside("the test file", lambda path: path.write_text(str(os.getpid())), out)
    assert job.pid is None
    assert not out.exists()  # not before the files: when waited for, as before
    job.wait()
    assert int(out.read_text()) == os.getpid()


def test_an_in_line_failure_raises_its_own_exception(other_thread):
    def fail(_arg):
        raise ValueError("no ink left")

    job = start_beside("the dispersion figure", fail, None)
    with pytest.raises(ValueError, match="no ink left"):
        job.wait()


def test_with_another_thread_alive_a_prepared_job_runs_in_line_when_waited_for(
    tmp_path, other_thread
):
    out = tmp_path / "pid.txt"
    job = prepare_beside("the test file", lambda path: path.write_text(str(os.getpid())))
    assert job.pid is None
    job.give(out)
    assert not out.exists()  # when waited for
    job.wait()
    assert int(out.read_text()) == os.getpid()
    never_out = tmp_path / "never.txt"
    never = prepare_beside("the test file", lambda _arg: never_out.write_text("ran"))
    never.wait()  # never given: nothing runs
    never.cancel()
    assert not never_out.exists()
