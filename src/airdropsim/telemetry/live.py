"""A live MAVLink stream (``udpin:127.0.0.1:14550``) as a stream of estimates.

:class:`LiveMavlink` opens the connection (pymavlink ``mavutil``) and iterates estimates
as the messages arrive, decoded by ``telemetry/mavlink_codec.py`` in lenient mode: a bad
message (NaN, time going backwards, a position without a recent attitude, a zero
quaternion) is skipped with a one-line warning the first time each kind of fault occurs,
and counted in ``skipped``; the stream goes on.  Those faults spoil one message, not the
stream, so stopping would throw away the good estimates that follow.

Only network connections are accepted (:data:`ADDRESS_FORMS`): pymavlink would open any
other string as a log file or a serial port, and a log file read as a stream never ends
(its blocking read ignores the timeout at the end of the file); files are replayed whole
by the file readers instead.

The iteration ends, without hanging, once no estimate has come for ``timeout`` seconds
(messages that form none, such as heartbeats, do not keep it going): when the stream has
been silent for ``timeout`` s, or at the first message after that if messages still
arrive (``end_reason`` says which), so at most 2 ``timeout`` after the last estimate; or
after ``max_estimates`` estimates.  An address that is not a network connection or cannot
be opened, or a timeout that is not a finite number of seconds > 0, is unusable:
:class:`TelemetryError` at once.
"""

from __future__ import annotations

import contextlib
import io
import math
import time
from collections import Counter
from collections.abc import Callable, Iterator

from airdropsim.telemetry.estimate import Estimate, TelemetryError, TelemetryFrame
from airdropsim.telemetry.mavlink_codec import EstimateAssembler, mavutil

__all__ = ["ADDRESS_FORMS", "LiveMavlink", "check_stream_options"]

#: The pymavlink connection strings accepted, by prefix: UDP (listen, send to, legacy
#: ``udp:`` listens) and TCP (connect, listen).
ADDRESS_FORMS = ("udpin:", "udpout:", "udp:", "tcp:", "tcpin:")


def check_stream_options(address: str, timeout: float) -> None:
    """Refuse an address that is not a network connection string, or a timeout that is not
    a finite number of seconds > 0 (:class:`TelemetryError`, one line naming the CLI's
    ``--mavlink`` or ``--timeout``)."""
    if not address.startswith(ADDRESS_FORMS):  # pymavlink's prefixes are lower case
        forms = ", ".join(f"{p}HOST:PORT" for p in ADDRESS_FORMS)
        raise TelemetryError(
            f"--mavlink {address}: not a network connection (give one of {forms}, e.g. "
            "udpin:127.0.0.1:14550); a log file is read whole: give it as the FILE of "
            "estimates or as --replay FILE of predict"
        )
    try:
        seconds = float(timeout)
    except (TypeError, ValueError):
        seconds = math.nan
    if not (math.isfinite(seconds) and seconds > 0):
        raise TelemetryError(
            f"--timeout: the live stream's silence timeout must be a finite number of "
            f"seconds > 0, got {timeout!r}"
        )


class LiveMavlink:
    """Estimates from a live MAVLink connection.

    Parameters
    ----------
    address : str
        A pymavlink network connection string (:data:`ADDRESS_FORMS`), e.g.
        ``udpin:127.0.0.1:14550`` (port 0 binds a free port; see :attr:`local_port`).
    frame : TelemetryFrame, optional
        Track heading and optional geodetic site.
    timeout : float
        Seconds without an estimate after which the stream is declared stopped (module
        docstring); finite and > 0.
    warn : callable, optional
        Receives each one-line warning (default :func:`warnings.warn`).
    max_estimates : int, optional
        Stop after this many estimates.
    """

    def __init__(
        self,
        address: str,
        frame: TelemetryFrame | None = None,
        *,
        timeout: float = 5.0,
        warn: Callable[[str], None] | None = None,
        max_estimates: int | None = None,
        max_attitude_age: float = 0.25,
    ) -> None:
        check_stream_options(address, timeout)
        self.address = address
        self.timeout = float(timeout)
        self.max_estimates = max_estimates
        self.end_reason: str | None = None
        self.n_estimates = 0
        self._asm = EstimateAssembler(
            TelemetryFrame() if frame is None else frame,
            strict=False,
            source=address,
            max_attitude_age=max_attitude_age,
            warn=warn,
        )
        try:
            with contextlib.redirect_stdout(io.StringIO()):  # pymavlink prints its retries
                self._conn = mavutil().mavlink_connection(address, dialect="common")
        except (OSError, ValueError, OverflowError, ImportError) as err:
            raise TelemetryError(
                f"--mavlink {address}: cannot open the MAVLink connection "
                f"({err.__class__.__name__}: {err})"
            ) from None

    @property
    def skipped(self):
        """Counts of skipped messages by kind of fault."""
        return self._asm.skipped

    @property
    def local_port(self) -> int:
        """The UDP port the connection listens on."""
        return int(self._conn.port.getsockname()[1])

    def close(self) -> None:
        self._conn.close()

    def __enter__(self) -> LiveMavlink:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _stopped(self, why: str) -> None:
        skipped = sum(self.skipped.values())
        self.end_reason = (
            f"{self.address}: {why}: the stream has stopped ({self.n_estimates} estimates "
            "received" + (f", {skipped} messages skipped)" if skipped else ")")
        )

    def __iter__(self) -> Iterator[Estimate]:
        # the silence counts from the last estimate (or the start), not from any message:
        # heartbeats and other messages that form no estimate do not keep the stream alive
        last_estimate = last_message = time.monotonic()
        others: Counter[str] = Counter()  # messages since the last estimate, by type
        while True:
            if self.max_estimates is not None and self.n_estimates >= self.max_estimates:
                self.end_reason = f"{self.n_estimates} estimates received (the limit)"
                return
            now = time.monotonic()
            quiet = now - last_message
            if quiet >= self.timeout:
                self._stopped(f"no MAVLink message for {self.timeout:g} s")
                return
            if last_message - last_estimate > self.timeout:
                # messages still arrive, and none formed an estimate for the whole timeout
                kinds = ", ".join(f"{k} x{n}" for k, n in others.most_common(3))
                more = ", ..." if len(others) > 3 else ""
                self._stopped(f"no estimate for {self.timeout:g} s, only {kinds}{more}")
                return
            # a message ends the wait early; without one the stream is silent for timeout
            wait = min(self.timeout - quiet, 0.5)
            msg = self._conn.recv_match(blocking=True, timeout=wait)
            if msg is None:
                continue
            last_message = time.monotonic()
            est = self._asm.feed(msg)
            if est is None:
                others[msg.get_type()] += 1
                continue
            self.n_estimates += 1
            yield est
            # the time the consumer spends on an estimate is not silence of the stream
            last_estimate = last_message = time.monotonic()
            others.clear()
