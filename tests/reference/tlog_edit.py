"""Editing a MAVLink telemetry log for the tests: copy it message by message, with each
message's arrival time, dropping or changing messages on the way (the damaged logs of
the bad-input tests)."""

from __future__ import annotations

import struct

from airdropsim.telemetry.mavlink_codec import mavlink2, mavutil


def rewrite_tlog(src, dst, keep=lambda msg: True, change=None):
    """Copy the tlog ``src`` to ``dst``, keeping the messages for which ``keep(msg)`` is
    true, each edited by ``change(msg)`` (which may edit in place and return None);
    returns ``dst``."""
    conn = mavutil().mavlink_connection(str(src), dialect="common")
    mav = mavlink2().MAVLink(None, srcSystem=1, srcComponent=1)
    frames_out = []
    while (msg := conn.recv_match()) is not None:
        if not keep(msg):
            continue
        if change is not None:
            msg = change(msg) or msg
        frames_out.append((msg._timestamp, msg.pack(mav, force_mavlink1=False)))
    conn.close()
    with open(dst, "wb") as fh:
        for stamp, buf in frames_out:
            fh.write(struct.pack(">Q", round(stamp * 1e6)) + buf)
    return dst
