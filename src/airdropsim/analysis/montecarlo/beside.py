"""A job on a campaign's result that runs beside the writing of its files.

After the workers end, the driver writes ``samples.csv`` and ``montecarlo.nc`` on one
core while the other idles; the caller's own output (the CLI's dispersion figure, about
as long as those two files) can be drawn on the other core meanwhile.  It runs in a
forked child process, which sees the result as it is at the fork (copy-on-write; the
child writes only its own files).

The fork is made only when it is safe: on a platform with ``os.fork`` and when this
process runs no other Python thread (a Dask client's event loop or a progress bar's
refresh, say, would leave their locks held in the child).  The native threads of numba's
parallel loops and of OpenBLAS are not counted; the job must not use them (a figure does
not).  When no fork is made (or it fails: no memory, a process limit), the job runs in
line when it is waited for, after the files, as it would without this module.  Either
way it runs once, and its exception is raised in the driver as the job raised it.
"""

from __future__ import annotations

import os
import pickle
import signal
import sys
import threading
import traceback
from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["BesideJob", "start_beside"]

#: Most bytes of the child's pickled exception read back by the driver.
REASON_BYTES = 1 << 16


@dataclass
class BesideJob:
    """A started job: :meth:`wait` returns once it is done, raising if it failed.

    ``pid`` is None when no child was forked: ``wait`` then runs ``in_line`` itself.
    """

    label: str
    pid: int | None = None
    reason_fd: int | None = None
    in_line: Callable[[], object] | None = None

    def wait(self) -> None:
        """Wait for the job and raise its exception, if any (as the job raised it; one
        that cannot be passed back becomes a ``RuntimeError`` naming the job).  An
        interruption while waiting ends the child first (:meth:`cancel`)."""
        if self.pid is None:
            if self.in_line is not None:
                run, self.in_line = self.in_line, None
                run()
            return
        try:
            reason = b""
            while chunk := os.read(self.reason_fd, REASON_BYTES):
                reason += chunk
            _, status = os.waitpid(self.pid, 0)
        except BaseException:
            self.cancel()
            raise
        os.close(self.reason_fd)
        self.pid = None
        code = os.waitstatus_to_exitcode(status)
        if code == 0:
            return
        try:
            err = pickle.loads(reason)
        except Exception:
            err = None
        if isinstance(err, Exception):
            raise err
        why = f"its process ended with {code}" + (" (a signal)" if code < 0 else "")
        raise RuntimeError(f"{self.label} failed (in its child process): {why}")

    def cancel(self) -> None:
        """End a job still running (the driver is failing or being interrupted)."""
        self.in_line = None
        if self.pid is None:
            return
        try:
            os.kill(self.pid, signal.SIGKILL)
            os.waitpid(self.pid, 0)
        except (ProcessLookupError, ChildProcessError):  # already gone and reaped
            pass
        os.close(self.reason_fd)
        self.pid = None


def start_beside(label: str, job: Callable[[object], object], arg: object) -> BesideJob:
    """Start ``job(arg)`` in a forked child, or keep it for :meth:`BesideJob.wait` when a
    fork is not safe or fails.

    Parameters
    ----------
    label : str
        What the job makes (``"the dispersion figure"``), for an error message.
    job : callable
        Called with ``arg``; its return value is discarded.  In the child an exception
        is passed back to :meth:`BesideJob.wait` (pickled; with its traceback on stderr
        when it is not an ``OSError``, as a failure there is a bug).
    arg : object
        The job's argument (the campaign's result).
    """
    if not hasattr(os, "fork") or threading.active_count() > 1:
        return BesideJob(label, in_line=lambda: job(arg))
    sys.stdout.flush()  # nothing buffered is written twice
    sys.stderr.flush()
    read_fd, write_fd = os.pipe()
    try:
        pid = os.fork()
    except OSError:  # no memory for the copy, a process limit: the job runs in line
        os.close(read_fd)
        os.close(write_fd)
        return BesideJob(label, in_line=lambda: job(arg))
    if pid == 0:
        _child(job, arg, read_fd, write_fd)  # never returns
    os.close(write_fd)
    return BesideJob(label, pid, read_fd)


def _child(job, arg, read_fd: int, write_fd: int) -> None:
    """Run the job and leave with ``os._exit``, whatever happens: never the parent's
    exit handlers, its error paths or its messages.  Ctrl-C and SIGTERM end the child
    (the driver, which receives them too, reports them)."""
    code = 1
    try:
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        os.close(read_fd)
        try:
            job(arg)
            code = 0
        except Exception as err:
            if not isinstance(err, OSError):
                traceback.print_exc()
            try:
                message = pickle.dumps(err)
            except Exception:
                message = b""
            os.write(write_fd, message[:REASON_BYTES])
        try:
            sys.stderr.flush()
        except Exception:
            pass
    finally:
        os._exit(code)
