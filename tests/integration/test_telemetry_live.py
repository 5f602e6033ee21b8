"""A tlog streamed over real UDP on 127.0.0.1 is received as the file replay's estimates.

The sender is pymavlink (``udpout``) in a thread of the test, pacing the frames by the
log's own arrival times, sped up.  The receiver binds a free port (port 0).  Every wait
is bounded: the stream's silence timeout ends the iteration, and the threads are joined
with a timeout.
"""

from __future__ import annotations

import math
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from airdropsim.integrate.simulate import simulate
from airdropsim.scenario.load import reference_scenario
from airdropsim.telemetry.estimate import EstimateSeries, TelemetryError, TelemetryFrame
from airdropsim.telemetry.flight_log import simulated_telemetry, write_telemetry
from airdropsim.telemetry.live import LiveMavlink
from airdropsim.telemetry.mavlink_codec import mavutil
from airdropsim.telemetry.tlog_io import read_tlog
from tests.reference.udp import free_port, wait_until_bound

SPEEDUP = 20.0


@pytest.fixture(scope="module")
def logged(tmp_path_factory):
    s = reference_scenario(
        ["deployment.altitude=120", "wind.speed=4", "deployment.track_heading=70"]
    )
    traj = simulate(s, "multibody")
    frame = TelemetryFrame.from_scenario(s)
    out = tmp_path_factory.mktemp("live")
    paths = write_telemetry(out, simulated_telemetry(traj.columns, 10.0, seed=3), frame)
    return paths["tlog"], frame


def tlog_messages(path):
    conn = mavutil().mavlink_connection(str(path), dialect="common")
    out = []
    while (msg := conn.recv_match()) is not None:
        out.append(msg)
    conn.close()
    return out


def send(messages, port: int, speedup: float = SPEEDUP, edit=None) -> threading.Thread:
    """Stream ``messages`` to 127.0.0.1:port from a pymavlink ``udpout`` connection."""

    def run():
        out = mavutil().mavlink_connection(f"udpout:127.0.0.1:{port}", dialect="common")
        t0, start = messages[0]._timestamp, time.monotonic()
        for msg in messages:
            if edit is not None:
                msg = edit(msg)
                if msg is None:
                    continue
            delay = (msg._timestamp - t0) / speedup - (time.monotonic() - start)
            if delay > 0:
                time.sleep(delay)
            out.write(msg.get_msgbuf() if edit is None else msg.pack(out.mav))
        out.close()

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return thread


def receive(live: LiveMavlink, sender: threading.Thread) -> list:
    received = list(live)
    sender.join(timeout=30)
    assert not sender.is_alive()
    return received


def assert_same(received, replay: EstimateSeries):
    got = EstimateSeries.from_estimates(received)
    np.testing.assert_array_equal(got.t, replay.t)
    for name in ("position", "velocity", "quaternion", "body_rates", "position_sigma"):
        np.testing.assert_array_equal(getattr(got, name), getattr(replay, name))


def test_live_stream_gives_the_estimates_of_the_file_replay(logged):
    path, frame = logged
    replay = read_tlog(path, frame)
    with LiveMavlink("udpin:127.0.0.1:0", frame, timeout=1.0) as live:
        sender = send(tlog_messages(path), live.local_port)
        start = time.monotonic()
        received = receive(live, sender)
        waited = time.monotonic() - start
    assert_same(received, replay)
    assert "no MAVLink message for 1 s: the stream has stopped" in live.end_reason
    assert not live.skipped
    # the stream lasts (t_end / SPEEDUP) and ends one timeout after the last message
    assert waited < replay.t[-1] / SPEEDUP + 1.0 + 10.0


def test_live_stream_survives_bad_messages(logged):
    path, frame = logged
    replay = read_tlog(path, frame)
    warnings_seen: list[str] = []

    def spoil(msg):
        kind, ms = msg.get_type(), getattr(msg, "time_boot_ms", None)
        if kind in ("ATTITUDE_QUATERNION", "ATTITUDE") and ms is not None and ms < 300:
            return None  # no attitude yet: the first positions lack one
        if kind == "LOCAL_POSITION_NED" and ms == 1000:
            msg.vx = math.nan
        if kind == "LOCAL_POSITION_NED" and ms == 1500:
            msg.time_boot_ms = 1200  # time going backwards
        return msg

    with LiveMavlink("udpin:127.0.0.1:0", frame, timeout=1.0, warn=warnings_seen.append) as live:
        received = receive(live, send(tlog_messages(path), live.local_port, edit=spoil))
    assert dict(live.skipped) == {"missing attitude": 3, "non-finite field": 1, "time backwards": 1}
    assert len(warnings_seen) == 3 and all("\n" not in w for w in warnings_seen)
    assert any("field vx is nan" in w for w in warnings_seen)
    # every other epoch arrives as in the file replay
    expected = [
        i for i, t in enumerate(replay.t) if round(t * 1000) not in (0, 100, 200, 1000, 1500)
    ]
    assert_same(received, replay.select(np.array(expected)))


def test_a_silent_stream_ends_after_its_timeout():
    with LiveMavlink("udpin:127.0.0.1:0", timeout=0.5) as live:
        start = time.monotonic()
        assert list(live) == []
        assert time.monotonic() - start < 5.0
    assert "the stream has stopped (0 estimates received)" in live.end_reason


def test_an_unusable_address_is_an_error():
    for address in ("udpin:127.0.0.1:99999", "udpin:127.0.0.1"):  # no such port; no port
        with pytest.raises(TelemetryError, match="cannot open"):
            LiveMavlink(address)
    with pytest.raises(TelemetryError, match="timeout"):
        LiveMavlink("udpin:127.0.0.1:0", timeout=0.0)


def test_cli_estimates_from_a_live_stream(logged, tmp_path):
    path, _ = logged
    messages = tlog_messages(path)  # parsed before the command's 3 s of silence start
    port = free_port()
    cmd = [sys.executable, "-m", "airdropsim.cli.main", "estimates", "--mavlink"]
    args = [f"udpin:127.0.0.1:{port}", "--timeout", "3", "--set", "deployment.track_heading=70"]
    proc = subprocess.Popen(
        [*cmd, *args, "--out", str(tmp_path / "live")],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    wait_until_bound(port, proc)  # the command has started and listens
    # at 5x real time: UDP drops what a receiver that is still starting up cannot take
    # (at 20x, a loaded machine lost the log's end and the wind window came up short)
    sender = send(messages, port, speedup=5.0)
    out, err = proc.communicate(timeout=120)
    sender.join(timeout=30)
    assert proc.returncode == 0, err
    assert "the stream has stopped" in err and "Traceback" not in err
    assert "estimates from udpin" in out and (tmp_path / "live" / "estimates.csv").is_file()


def test_cli_silent_stream_exits_2_with_one_line(tmp_path):
    cmd = [sys.executable, "-m", "airdropsim.cli.main", "estimates", "--mavlink"]
    proc = subprocess.run(
        [*cmd, f"udpin:127.0.0.1:{free_port()}", "--timeout", "1", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "the stream has stopped (0 estimates received)" in lines[0]
