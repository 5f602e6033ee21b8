"""A job that runs beside the process's own work, in a forked child process.

Two uses, one mechanism:

* :func:`start_beside`: after a campaign's workers end, the driver writes
  ``samples.csv`` and ``montecarlo.nc`` on one core while the other idles; the caller's
  own output (the CLI's dispersion figure, about as long as those two files) is drawn on
  the other core meanwhile.  The child sees the result as it is at the fork
  (copy-on-write; it writes only its own files).
* :func:`prepare_beside`: the child is forked before the job's argument exists, imports
  the modules the job needs (matplotlib, say) while the process computes, and waits for
  the argument, which :meth:`BesideJob.give` sends it (pickled, through a pipe).
  ``airdropsim simulate`` draws ``trajectory.png`` so: the plotting modules load while
  the trajectory is integrated (about 0.45 s of the command), and the figure is drawn
  while ``trajectory.csv`` and ``summary.json`` are written; the page, which lists the
  folder's files, is written once the figure is there.

The fork is made only when it is safe: on a platform with ``os.fork`` and when this
process runs no other Python thread (a Dask client's event loop or a progress bar's
refresh, say, would leave their locks held in the child).  The native threads of numba's
parallel loops and of OpenBLAS are not counted; the job must not use them (a figure does
not).  When no fork is made (or it fails: no memory, a process limit), the job runs in
line when it is waited for, as it would without this module.  Either way it runs once,
and its exception is raised in the process that waits, as the job raised it.
"""

from __future__ import annotations

import importlib
import os
import pickle
import select
import signal
import struct
import sys
import threading
import traceback
from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["BesideJob", "prepare_beside", "start_beside"]

#: Most characters of the child's traceback passed back with its exception.
TRACEBACK_CHARS = 1 << 15
#: The argument's length, ahead of its pickled bytes on the pipe: the child reads that
#: many, not to the pipe's end, which any process forked since holds open too (a short
#: read is a parent that died while sending: the child then ends quietly).
_LENGTH = struct.Struct("<Q")
#: How often a prepared child waiting for its argument checks that its parent lives, s.
ORPHAN_CHECK_SECONDS = 1.0


@dataclass
class BesideJob:
    """A started job: :meth:`wait` returns once it is done, raising if it failed.

    ``pid`` is None when no child was forked: ``wait`` then runs ``in_line`` itself.  A
    prepared job (:func:`prepare_beside`) runs once it is given its argument
    (:meth:`give`); one never given does nothing.  In a ``with`` block, leaving the
    block ends a job not waited for (:meth:`cancel`).
    """

    label: str
    pid: int | None = None
    reason_fd: int | None = None
    in_line: Callable[[], object] | None = None
    #: A prepared job's pipe for its argument (forked), or the job itself (in line).
    arg_fd: int | None = None
    pending: Callable[[object], object] | None = None

    def __enter__(self) -> BesideJob:
        return self

    def __exit__(self, *exc: object) -> None:
        self.cancel()

    def give(self, arg: object) -> None:
        """Start a prepared job on ``arg`` (in line: keep it for :meth:`wait`).

        A child that died before reading it is reported by :meth:`wait`, not here.
        """
        if self.pending is not None:
            job, self.pending = self.pending, None
            self.in_line = lambda: job(arg)
        if self.arg_fd is None:
            return
        self._send(pickle.dumps(arg, protocol=pickle.HIGHEST_PROTOCOL))

    def _send(self, data: bytes) -> None:
        """Send the argument's bytes (empty: no argument, the child ends) and close."""
        view = memoryview(_LENGTH.pack(len(data)) + data)
        try:
            while view:
                view = view[os.write(self.arg_fd, view) :]
        except BrokenPipeError:  # the child is gone: wait() says how it ended
            pass
        finally:
            self._close_arg()

    def _close_arg(self) -> None:
        if self.arg_fd is not None:
            os.close(self.arg_fd)
            self.arg_fd = None

    def wait(self) -> None:
        """Wait for the job and raise its exception, if any (as the job raised it, with
        the child's traceback as a note; one that cannot be passed back becomes a
        ``RuntimeError`` naming the job).  An interruption while waiting ends the child
        first (:meth:`cancel`)."""
        self.pending = None
        if self.pid is None:
            if self.in_line is not None:
                run, self.in_line = self.in_line, None
                run()
            return
        if self.arg_fd is not None:  # a prepared job never given: its child ends
            self._send(b"")
        try:
            reason = _read_all(self.reason_fd)  # to the end: the child has exited
        except BaseException:
            self.cancel()
            raise
        status = self._reap()
        code = None if status is None else os.waitstatus_to_exitcode(status)
        if code == 0:
            return
        try:
            err, child_traceback = pickle.loads(reason)
        except Exception:
            err = None
        if isinstance(err, Exception):
            if child_traceback:
                err.add_note(f"in the child process of {self.label}:\n{child_traceback}")
            raise err
        if code is None:
            why = "its process was reaped by another part of this program"
        else:
            why = f"its process ended with {code}" + (" (a signal)" if code < 0 else "")
        raise RuntimeError(f"{self.label} failed (in its child process): {why}")

    def _reap(self) -> int | None:
        """Reap the child and return its wait status (None: another waiter reaped it).

        ``pid`` is cleared before the wait, so that an interruption during it leaves at
        worst a zombie of a child that has ended or been killed, and :meth:`cancel` never
        signals a reaped, perhaps reused, process id.  (Blocking the signals instead does
        not hold off Ctrl-C: with OpenBLAS's threads alive, another thread takes it.)"""
        pid, self.pid = self.pid, None
        self._close_reason()
        try:
            _, status = os.waitpid(pid, 0)
        except ChildProcessError:
            return None
        return status

    def _close_reason(self) -> None:
        if self.reason_fd is not None:
            os.close(self.reason_fd)
            self.reason_fd = None

    def cancel(self) -> None:
        """End a job still running (the driver is failing or being interrupted)."""
        self.in_line = self.pending = None
        self._close_arg()
        if self.pid is None:
            return
        try:
            os.kill(self.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        self._reap()


def start_beside(label: str, job: Callable[[object], object], arg: object) -> BesideJob:
    """Start ``job(arg)`` in a forked child, or keep it for :meth:`BesideJob.wait` when a
    fork is not safe or fails.

    Parameters
    ----------
    label : str
        What the job makes (``"the dispersion figure"``), for an error message.
    job : callable
        Called with ``arg``; its return value is discarded.  In the child an exception
        is passed back to :meth:`BesideJob.wait` (pickled, with its traceback as text).
    arg : object
        The job's argument (the campaign's result).
    """
    started = _fork(label, job, arg, arg_pipe=False, imports=())
    if started is None:
        return BesideJob(label, in_line=lambda: job(arg))
    return started


def prepare_beside(
    label: str, job: Callable[[object], object], imports: tuple[str, ...] = ()
) -> BesideJob:
    """Fork now a child that imports ``imports`` and then runs ``job`` on the argument
    given later (:meth:`BesideJob.give`); in line when a fork is not safe or fails.

    Parameters
    ----------
    label, job : str, callable
        As :func:`start_beside`; the argument must pickle (it crosses a pipe).
    imports : tuple of str
        Modules the job needs, imported in the child while it waits (one that fails to
        import fails again, with its own error, where the job imports it).
    """
    started = _fork(label, job, None, arg_pipe=True, imports=imports)
    if started is None:
        return BesideJob(label, pending=job)
    return started


def _fork(label, job, arg, arg_pipe: bool, imports) -> BesideJob | None:
    """Fork the child of a job; None when that is not safe or fails."""
    if not hasattr(os, "fork") or threading.active_count() > 1:
        return None
    sys.stdout.flush()  # nothing buffered is written twice
    sys.stderr.flush()
    read_fd, write_fd = os.pipe()
    arg_read, arg_write = os.pipe() if arg_pipe else (None, None)
    parent = os.getpid()
    try:
        pid = os.fork()
    except OSError:  # no memory for the copy, a process limit: the job runs in line
        for fd in (read_fd, write_fd, arg_read, arg_write):
            if fd is not None:
                os.close(fd)
        return None
    if pid == 0:
        for fd in (read_fd, arg_write):  # the ends that are not the child's
            if fd is not None:
                os.close(fd)
        _child(job, arg, write_fd, arg_read, imports, parent)  # never returns
    os.close(write_fd)
    if arg_read is not None:
        os.close(arg_read)
    return BesideJob(label, pid, read_fd, arg_fd=arg_write)


def _read_all(fd: int) -> bytes:
    data = bytearray()
    while chunk := os.read(fd, 1 << 20):
        data += chunk
    return bytes(data)


def _read_argument(fd: int, parent: int) -> bytes | None:
    """The argument's bytes, or None: none was given, or the parent (pid ``parent``, taken
    before the fork) died before or while sending it (checked each second: a process
    forked since may hold the pipe open)."""
    data = bytearray()
    poller = select.poll()
    poller.register(fd, select.POLLIN)
    while True:
        if not poller.poll(ORPHAN_CHECK_SECONDS * 1e3):
            if os.getppid() != parent:
                return None
            continue
        chunk = os.read(fd, 1 << 20)
        if not chunk:
            break
        data += chunk
        if len(data) >= _LENGTH.size and len(data) >= _LENGTH.size + _LENGTH.unpack_from(data)[0]:
            break
    if len(data) < _LENGTH.size:
        return None
    (n,) = _LENGTH.unpack_from(data)
    return bytes(data[_LENGTH.size :]) if n and len(data) == _LENGTH.size + n else None


def _reason(err: Exception) -> bytes:
    """``err`` and its traceback, pickled for :meth:`BesideJob.wait`: the traceback cut to
    its last :data:`TRACEBACK_CHARS`, and an exception that does not come back from its
    pickle replaced by a ``RuntimeError`` with its type and message."""
    text = traceback.format_exc()[-TRACEBACK_CHARS:]
    try:
        message = pickle.dumps((err, text))
        pickle.loads(message)  # noqa: S301 - our own bytes
        return message
    except Exception:
        return pickle.dumps((RuntimeError(f"{type(err).__name__}: {err}"), text))


def _child(job, arg, write_fd: int, arg_fd: int | None, imports, parent: int) -> None:
    """Run the job and leave with ``os._exit``, whatever happens: never the parent's
    exit handlers, its error paths or its messages.  Ctrl-C and SIGTERM end the child
    (the driver, which receives them too, reports them).  A prepared child first imports
    its modules and reads its argument; without one it ends at once, quietly."""
    code = 1
    try:
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        for name in imports:
            try:
                importlib.import_module(name)
            except Exception:  # noqa: BLE001, S110 - raised again where the job imports it
                pass
        try:
            if arg_fd is not None:
                data = _read_argument(arg_fd, parent)
                if data is None:
                    os._exit(0)
                arg = pickle.loads(data)  # noqa: S301 - our own parent's bytes
            job(arg)
            code = 0
        except Exception as err:
            message = memoryview(_reason(err))
            while message:  # the driver reads to the end while it waits
                message = message[os.write(write_fd, message) :]
    finally:
        os._exit(code)
