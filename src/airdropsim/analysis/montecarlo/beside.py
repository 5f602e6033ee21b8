"""A job on a campaign's result that runs beside the writing of its files.

After the workers end, the driver writes ``samples.csv`` and ``montecarlo.nc`` on one
core while the other idles; the caller's own output (the CLI's dispersion figure, about
as long as those two files) can be drawn on the other core meanwhile.  It runs in a
forked child process, which sees the result as it is at the fork (copy-on-write; the
child writes only its own files).

The fork is made only when it is safe: on a platform with ``os.fork`` and when this
process runs no other thread (a Dask client's event loop, say, would leave its locks
held in the child).  Otherwise the job runs in line when it is waited for, after the
files, as it would without this module; either way it runs once, and its failure is
raised in the driver.
"""

from __future__ import annotations

import os
import sys
import threading
import traceback
from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["BesideJob", "start_beside"]

#: Most bytes of the child's one-line reason read back by the driver.
REASON_BYTES = 4096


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
        """Wait for the job; raise ``RuntimeError`` naming it if its child failed (an
        in-line job raises its own exception)."""
        if self.pid is None:
            if self.in_line is not None:
                run, self.in_line = self.in_line, None
                run()
            return
        reason = b""
        try:
            while chunk := os.read(self.reason_fd, REASON_BYTES):
                reason += chunk
        finally:
            os.close(self.reason_fd)
            _, status = os.waitpid(self.pid, 0)
            self.pid = None
        code = os.waitstatus_to_exitcode(status)
        if code != 0:
            why = reason.decode("utf-8", "replace").strip() or f"its process ended with {code}"
            raise RuntimeError(f"{self.label} failed (in its child process): {why}")

    def cancel(self) -> None:
        """End a job still running (the driver is failing or being interrupted)."""
        self.in_line = None
        if self.pid is None:
            return
        import signal

        try:
            os.kill(self.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        os.close(self.reason_fd)
        os.waitpid(self.pid, 0)
        self.pid = None


def start_beside(label: str, job: Callable[[object], object], arg: object) -> BesideJob:
    """Start ``job(arg)`` in a forked child, or keep it for :meth:`BesideJob.wait` when a
    fork is not safe.

    Parameters
    ----------
    label : str
        What the job makes (``"the dispersion figure"``), for the error message.
    job : callable
        Called with ``arg``; its return value is discarded.  In the child its exception
        is printed with its traceback on stderr (a failure here is a bug) and its one-line
        reason is passed back to :meth:`BesideJob.wait`.
    arg : object
        The job's argument (the campaign's result).
    """
    if not hasattr(os, "fork") or threading.active_count() > 1:
        return BesideJob(label, in_line=lambda: job(arg))
    sys.stdout.flush()  # nothing buffered is written twice
    sys.stderr.flush()
    read_fd, write_fd = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: run, report, and leave without the parent's exit handlers
        code = 0
        try:
            os.close(read_fd)
            job(arg)
        except BaseException as err:
            code = 1
            if not isinstance(err, KeyboardInterrupt):  # the driver reports an interruption
                traceback.print_exc()
            os.write(write_fd, f"{type(err).__name__}: {err}".encode()[:REASON_BYTES])
        finally:
            sys.stderr.flush()
            os._exit(code)
    os.close(write_fd)
    return BesideJob(label, pid, read_fd)
