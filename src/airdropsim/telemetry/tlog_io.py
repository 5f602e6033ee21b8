"""MAVLink telemetry logs (``.tlog``): write estimates, replay a log as estimates.

A tlog is what a ground station records: each MAVLink frame preceded by its arrival
time, a big-endian ``uint64`` of microseconds since the Unix epoch.  The written log's
arrival times are :data:`TLOG_EPOCH` plus the estimate time (so they are reproducible to
the bit); the flight controller's own clock (``time_boot_ms``) is the estimate time.
The messages and the decoding rules are those of ``telemetry/mavlink_codec.py``.
"""

from __future__ import annotations

import struct
from pathlib import Path

from airdropsim.telemetry.estimate import EstimateSeries, TelemetryError, TelemetryFrame
from airdropsim.telemetry.mavlink_codec import (
    HEARTBEAT_PERIOD,
    EstimateAssembler,
    encode_estimate,
    heartbeat,
    mavlink2,
    mavutil,
    opening_messages,
)

__all__ = ["TLOG_EPOCH", "read_tlog", "write_tlog"]

#: Arrival time of the estimate time 0 in a written tlog: 2026-01-01T00:00:00Z, s.
TLOG_EPOCH = 1767225600.0


def write_tlog(path: str | Path, series: EstimateSeries, frame: TelemetryFrame) -> Path:
    """Write ``series`` as a MAVLink 2 telemetry log (system 1, component 1)."""
    path = Path(path)
    m = mavlink2()
    mav = m.MAVLink(None, srcSystem=1, srcComponent=1)
    next_heartbeat = float(series.t[0]) + HEARTBEAT_PERIOD
    with path.open("wb") as fh:

        def put(msg, t: float) -> None:
            stamp = round((TLOG_EPOCH + t) * 1e6)
            fh.write(struct.pack(">Q", stamp) + msg.pack(mav))

        for msg in opening_messages(frame, float(series.t[0])):
            put(msg, float(series.t[0]))
        for est in series:
            if est.t >= next_heartbeat:
                put(heartbeat(), est.t)
                next_heartbeat += HEARTBEAT_PERIOD
            for msg in encode_estimate(est, frame):
                put(msg, est.t)
    return path


def read_tlog(
    path: str | Path, frame: TelemetryFrame | None = None, max_attitude_age: float = 0.25
) -> EstimateSeries:
    """Replay a ``.tlog`` as a time-ordered series of estimates (strict: a bad message
    refuses the log with one line).

    Raises
    ------
    TelemetryError
        The file is missing or unreadable; a frame is damaged (a bad checksum or bytes that
        are no frame: pymavlink's ``BAD_DATA``, named by message number and byte offset);
        a message is bad (``mavlink_codec``); or the log yields no estimate.  A log cut
        short inside its last record (power lost at impact) is read to its last whole
        frame, and the series' ``warnings`` say what was dropped.
    """
    p = Path(path)
    if not p.is_file():
        raise TelemetryError(f"{p}: file not found" if not p.exists() else f"{p}: not a file")
    frame = TelemetryFrame() if frame is None else frame
    asm = EstimateAssembler(frame, strict=True, source=str(p), max_attitude_age=max_attitude_age)
    conn = mavutil().mavlink_connection(str(p), dialect="common")
    estimates = []
    end = 0  # the byte just after the last whole frame
    try:
        while True:
            start = conn.f.tell()  # the frame's arrival time, then the frame
            msg = conn.recv_match()
            if msg is None:
                break
            if msg.get_type() == "BAD_DATA":
                # pymavlink hands a frame with a bad checksum, or bytes that are no frame,
                # on as BAD_DATA: the log is damaged there and is refused, not skipped
                reason = getattr(msg, "reason", "") or "not a MAVLink frame"
                raise TelemetryError(
                    f"{p}: message {asm.n_messages + 1} at byte {start}: bad MAVLink data "
                    f"({reason}); a damaged log is refused whole"
                )
            end = conn.f.tell()
            est = asm.feed(msg)
            if est is not None:
                estimates.append(est)
    finally:
        conn.close()
    size = p.stat().st_size
    # a log that ends inside a record (power lost at impact, a copy cut short): the
    # partial record is dropped and said so; a damaged record inside is refused above
    tail = None
    if end < size and asm.n_messages:
        tail = (
            f"{p}: the log ends inside a record: the last {size - end} byte(s), after the "
            f"last whole MAVLink frame (message {asm.n_messages}, byte {end}), were dropped"
        )
    if not estimates:
        found = "no position message" if asm.position_type is None else "no usable position"
        raise TelemetryError(
            f"{p}: no estimate in {asm.n_messages} MAVLink message(s) ({found}; needs "
            "LOCAL_POSITION_NED or GLOBAL_POSITION_INT and ATTITUDE_QUATERNION or ATTITUDE)"
        )
    series = EstimateSeries.from_estimates(estimates, source=str(p))
    series.notes.append(f"position from {asm.position_type}, attitude from {asm.attitude_type}")
    if tail is not None:
        series.warnings.append(tail)
    return series
