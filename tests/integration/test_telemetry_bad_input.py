"""Bad telemetry input: one line on stderr naming the option or field, exit 2, no traceback;
a live stream that stops ends with a clear message, never a hang.

Real things only: the CLI as a subprocess, MAVLink over real UDP on 127.0.0.1 from a
pymavlink sender, tlogs written with pymavlink (``write_tlog``) and ULogs with the
specification-made writer of ``tests/reference/ulog_writer.py``.  Every wait is bounded.
"""

from __future__ import annotations

import socket
import struct
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from airdropsim.telemetry.estimate import EstimateSeries, TelemetryError, TelemetryFrame
from airdropsim.telemetry.live import LiveMavlink
from airdropsim.telemetry.mavlink_codec import encode_estimate, heartbeat, mavutil
from airdropsim.telemetry.tlog_io import read_tlog, write_tlog
from airdropsim.telemetry.ulog_io import read_ulog
from tests.integration.test_cli import CLI, assert_one_line_error
from tests.reference.tlog_edit import rewrite_tlog
from tests.reference.udp import free_port, wait_until_bound
from tests.reference.ulog_writer import write_ulog

#: Bound on a command that must fail at once (it imports the library: a few seconds).
QUICK = 60


def run(*args, cwd, timeout=QUICK):
    """The CLI as a subprocess; a hang fails the test (``TimeoutExpired``) instead."""
    return subprocess.run([*CLI, *args], capture_output=True, text=True, cwd=cwd, timeout=timeout)


def series(n: int = 30, rate: float = 10.0) -> EstimateSeries:
    """A straight, steady descent: n estimates at ``rate`` Hz with their 1-sigma."""
    t = np.arange(n) / rate
    pos = np.column_stack([3.0 * t, 500.0 - 6.0 * t, 0.5 * t])
    vel = np.tile([3.0, -6.0, 0.5], (n, 1))
    quat = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
    return EstimateSeries(
        t,
        pos,
        vel,
        quat,
        np.zeros((n, 3)),
        position_sigma=np.tile([2.0, 3.0, 2.0], (n, 1)),
        velocity_sigma=np.full((n, 3), 0.1),
        source="synthetic",
    )


# ------------------------------------------------------------ 1. --mavlink takes a network


def _tlog(tmp_path: Path) -> Path:
    return write_tlog(tmp_path / "flight.tlog", series(), TelemetryFrame())


@pytest.mark.parametrize("kind", ["tlog", "missing", "dev-null", "directory"])
def test_mavlink_refuses_a_file_a_device_or_a_folder(tmp_path, kind):
    address = {
        "tlog": lambda: str(_tlog(tmp_path)),  # was: read as a stream, hung at its end
        "missing": lambda: "bad/nonexist.tlog",  # was: a serial port, a traceback
        "dev-null": lambda: "/dev/null",
        "directory": lambda: str(tmp_path),
    }[kind]()
    proc = run("estimates", "--mavlink", address, "--timeout", "2", "--out", "o", cwd=tmp_path)
    assert_one_line_error(proc, f"--mavlink {address}: not a network connection")
    assert "udpin:HOST:PORT" in proc.stderr and "--replay" in proc.stderr
    assert not (tmp_path / "o").exists()


def test_predict_mavlink_refuses_a_file(tmp_path):
    path = str(_tlog(tmp_path))
    proc = run("predict", "--mavlink", path, "--timeout", "2", "--out", "p", cwd=tmp_path)
    assert_one_line_error(proc, f"--mavlink {path}: not a network connection")


def test_live_mavlink_takes_network_addresses_only(tmp_path):
    for address in (str(_tlog(tmp_path)), "/dev/null", "COM3", "UDPIN:127.0.0.1:0"):
        with pytest.raises(TelemetryError, match="--mavlink .*: not a network connection"):
            LiveMavlink(address)
    with pytest.raises(TelemetryError, match=r"--mavlink tcp:127.0.0.1:\d+: cannot open"):
        LiveMavlink(f"tcp:127.0.0.1:{free_port(socket.SOCK_STREAM)}")  # nobody listens


# ------------------------------------------------ 2. heartbeats do not keep a stream alive


def _send_then_heartbeats(
    port: int, n_estimates: int, heartbeats_for: float, start_after: float = 0.0
) -> threading.Thread:
    """From a pymavlink ``udpout`` connection: n estimates at 50 Hz, then only HEARTBEATs,
    every 0.2 s for ``heartbeats_for`` s."""
    frame = TelemetryFrame()

    def run_sender():
        out = mavutil().mavlink_connection(f"udpout:127.0.0.1:{port}", dialect="common")
        time.sleep(start_after)
        for est in series(n_estimates):
            for msg in encode_estimate(est, frame):
                out.write(msg.pack(out.mav))
            time.sleep(0.02)
        end = time.monotonic() + heartbeats_for
        while time.monotonic() < end:
            out.write(heartbeat().pack(out.mav))
            time.sleep(0.2)
        out.close()

    thread = threading.Thread(target=run_sender, daemon=True)
    thread.start()
    return thread


def test_heartbeats_alone_do_not_keep_the_stream_alive():
    with LiveMavlink("udpin:127.0.0.1:0", timeout=1.0) as live:
        sender = _send_then_heartbeats(live.local_port, 10, heartbeats_for=8.0)
        received = []
        for est in live:
            received.append(est)
            if len(received) == 10:
                last = time.monotonic()
        ended = time.monotonic()
    assert len(received) == 10
    # was: the stream went on as long as the heartbeats (8 s) and ended 1 s after them
    assert ended - last < 1.0 + 1.0
    assert "no estimate for 1 s, only HEARTBEAT x" in live.end_reason
    assert "the stream has stopped (10 estimates received)" in live.end_reason
    sender.join(timeout=10)


def test_cli_stream_of_heartbeats_only_ends_after_its_timeout(tmp_path):
    port = free_port()
    proc = subprocess.Popen(
        [*CLI, "estimates", "--mavlink", f"udpin:127.0.0.1:{port}", "--timeout", "1"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
    )
    wait_until_bound(port, proc)
    start = time.monotonic()
    sender = _send_then_heartbeats(port, 0, heartbeats_for=8.0)
    try:
        out, err = proc.communicate(timeout=QUICK)
    finally:
        proc.kill()
    waited = time.monotonic() - start
    sender.join(timeout=10)
    done = subprocess.CompletedProcess(proc.args, proc.returncode, out, err)
    assert_one_line_error(done, "no estimate for 1 s, only HEARTBEAT x")
    assert "the stream has stopped (0 estimates received)" in err
    assert waited < 1.0 + 1.0 + 1.0  # was: the 8 s of heartbeats, then 1 s of silence


# --------------------------------------------------------- 3. --timeout finite and positive


@pytest.mark.parametrize("value", ["inf", "nan", "0", "-1"])
def test_estimates_timeout_must_be_finite_and_positive(tmp_path, value):
    address = f"udpin:127.0.0.1:{free_port()}"
    proc = run("estimates", "--mavlink", address, "--timeout", value, cwd=tmp_path)
    assert_one_line_error(proc, "--timeout: the live stream's silence timeout must be a finite")


def test_predict_timeout_must_be_finite(tmp_path):
    address = f"udpin:127.0.0.1:{free_port()}"
    proc = run("predict", "--mavlink", address, "--timeout", "inf", "--out", "p", cwd=tmp_path)
    assert_one_line_error(proc, "--timeout: the live stream's silence timeout must be a finite")


def test_live_mavlink_timeout_must_be_finite():
    for value in (float("inf"), float("nan"), 0.0, -1.0):
        with pytest.raises(TelemetryError, match="--timeout"):
            LiveMavlink("udpin:127.0.0.1:0", timeout=value)


# ------------------------------------------------------ 4. a damaged tlog is refused whole


def _records(raw: bytes) -> list[tuple[int, int, int]]:
    """(offset of the record, frame length, message id) of each tlog record: an 8-byte
    arrival time and a MAVLink 2 frame (12 bytes around its payload, unsigned)."""
    out, i = [], 0
    while i < len(raw):
        assert raw[i + 8] == 0xFD
        size = 12 + raw[i + 9]
        msgid = raw[i + 15] | raw[i + 16] << 8 | raw[i + 17] << 16
        out.append((i, size, msgid))
        i += 8 + size
    return out


def test_tlog_with_a_bad_checksum_is_refused(tmp_path):
    path = _tlog(tmp_path)
    raw = bytearray(path.read_bytes())
    local_position = [r for r in _records(bytes(raw)) if r[2] == 32]  # LOCAL_POSITION_NED
    offset, _, _ = local_position[12]
    raw[offset + 8 + 10 + 5] ^= 0x10  # one bit of its payload: the checksum no longer fits
    bad = tmp_path / "bitflip.tlog"
    bad.write_bytes(bytes(raw))
    index = _records(bytes(raw)).index(local_position[12]) + 1
    proc = run("estimates", str(bad), "--out", "o", cwd=tmp_path)
    # was: the frame dropped in silence, one estimate fewer, exit 0
    assert_one_line_error(proc, f"{bad}: message {index} at byte {offset}: bad MAVLink data")
    assert "CRC" in proc.stderr and not (tmp_path / "o").exists()


def test_tlog_with_bytes_that_are_no_frame_is_refused(tmp_path):
    raw = _tlog(tmp_path).read_bytes()
    offset = _records(raw)[40][0]
    bad = tmp_path / "junk.tlog"
    bad.write_bytes(raw[:offset] + bytes(range(1, 40)) + raw[offset:])
    with pytest.raises(TelemetryError, match=f"message 41 at byte {offset}: bad MAVLink data"):
        read_tlog(bad)


def test_tlog_cut_inside_a_frame_is_read_to_its_last_frame_with_a_warning(tmp_path):
    # a log ends inside a record when the power goes at impact: the partial record is
    # dropped and said so (it was dropped silently at first, then the log was refused)
    raw = _tlog(tmp_path).read_bytes()
    bad = tmp_path / "cut.tlog"
    bad.write_bytes(raw[:-7])
    last = _records(raw)[-1][0]
    proc = run("estimates", str(bad), "--out", "o", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert f"warning: {bad}: the log ends inside a record" in proc.stderr
    assert f"byte {last}), were dropped" in proc.stderr
    assert (tmp_path / "o" / "estimates.csv").exists()


def test_whole_tlog_still_reads(tmp_path):
    assert len(read_tlog(_tlog(tmp_path))) == 30


# ------------------------------------- 5. a ULog: negative sigma, a file cut in the middle


def _ulog(path: Path, eph=None, ref=(0.0, 0.0, 0.0), extra=None) -> Path:
    """A ULog of the four topics the reader uses, 30 samples at 10 Hz (EKF origin
    ``ref``), with the ``extra`` topics."""
    s = series()
    us = [int(1_000_000 + round(t * 1e6)) for t in s.t]
    eph = [2.0] * len(us) if eph is None else eph
    local_fields = [("float", k) for k in ("x", "y", "z", "vx", "vy", "vz")]
    local_fields += [("double", "ref_lat"), ("double", "ref_lon"), ("float", "ref_alt")]
    local_fields += [("float", k) for k in ("eph", "epv", "evh", "evv")]
    local = [
        (u, p[0], p[2], -p[1], v[0], v[2], -v[1], *ref, e, 3.0, 0.1, 0.1)
        for u, p, v, e in zip(us, s.position, s.velocity, eph, strict=True)
    ]
    topics = {
        "vehicle_attitude": ([("float[4]", "q")], [(u, 1.0, 0.0, 0.0, 0.0) for u in us]),
        "vehicle_angular_velocity": ([("float[3]", "xyz")], [(u, 0.0, 0.0, 0.0) for u in us]),
        "vehicle_local_position": (local_fields, local),
        **(extra or {}),
    }
    return write_ulog(path, topics)


def test_ulog_with_a_negative_sigma_is_refused(tmp_path):
    eph = [2.0] * 30
    eph[17] = -5.0
    bad = _ulog(tmp_path / "negeph.ulg", eph)
    proc = run("estimates", str(bad), "--out", "o", cwd=tmp_path)
    # was: sigma_x = -5 written to estimates.csv, exit 0
    assert_one_line_error(proc, "topic vehicle_local_position: field eph is -5 at t = 2.7 s")
    assert "cannot be negative" in proc.stderr and not (tmp_path / "o").exists()


def test_ulog_cut_in_the_middle_is_read_to_its_last_message_with_a_warning(tmp_path):
    raw = _ulog(tmp_path / "good.ulg").read_bytes()
    assert len(read_ulog(tmp_path / "good.ulg")) == 30
    # walk the messages (uint16 size, uint8 type, payload) to cut one in half
    starts, pos = [], 16
    while pos < len(raw):
        starts.append(pos)
        pos += 3 + struct.unpack_from("<H", raw, pos)[0]
    cut_at = starts[len(starts) // 2]
    bad = tmp_path / "cut.ulg"
    bad.write_bytes(raw[: cut_at + 7])
    proc = run("estimates", str(bad), "--out", "o", cwd=tmp_path)
    # was: read with fewer estimates and no word, exit 0
    assert proc.returncode == 0, proc.stderr
    assert f"warning: {bad}: the log ends inside a message" in proc.stderr
    assert f"(byte {cut_at}), were dropped" in proc.stderr
    assert 0 < len(read_ulog(bad)) < 30


# ------------------------------------------------------- 6-8. options checked before work


def test_telemetry_seed_must_not_be_negative(tmp_path):
    proc = run("simulate", "--telemetry", "T", "--telemetry-seed", "-1", "--out", "s", cwd=tmp_path)
    # was: a numpy SeedSequence traceback after the whole simulation
    assert_one_line_error(proc, "--telemetry-seed: must be 0 or more, got -1")
    assert not (tmp_path / "s").exists() and not (tmp_path / "T").exists()


@pytest.mark.parametrize("value", ["-1", "0", "nan", "inf"])
def test_estimates_window_must_be_finite_and_positive(tmp_path, value):
    path = _tlog(tmp_path)
    proc = run("estimates", str(path), "--window", value, "--out", "o", cwd=tmp_path)
    # was: exit 2 only after estimates.csv was written, with the wind estimate's message
    assert_one_line_error(proc, f"--window: must be a finite number of seconds > 0, got {value}")
    assert not (tmp_path / "o").exists()


def test_telemetry_folder_under_a_file_is_refused_before_the_run(tmp_path):
    (tmp_path / "afile").write_text("x")
    proc = run("simulate", "--telemetry", "afile/sub", "--out", "s", cwd=tmp_path)
    # was: "afile/sub: Not a directory" after the whole simulation
    assert_one_line_error(proc, "--telemetry afile/sub: afile is a file, not a directory")
    assert not (tmp_path / "s").exists()


# ------------------------------- 9. a latitude or longitude outside its range is refused
#
# A damaged GLOBAL_POSITION_INT (or INT32_MAX, MAVLink's 'unknown') went through the
# geodetic conversion unchecked: lat = 214.7 deg became a position 1,180 km along track.


def test_tlog_with_a_latitude_out_of_range_is_refused(tmp_path):
    frame = TelemetryFrame(origin=(47.39, 8.54, 420.0))
    good = write_tlog(tmp_path / "good.tlog", series(), frame)
    count = {"n": 0}

    def damage(msg):
        if msg.get_type() == "GLOBAL_POSITION_INT":
            count["n"] += 1
            if count["n"] == 12:
                msg.lat = 2**31 - 1

    only_global = rewrite_tlog(
        good, tmp_path / "g.tlog", keep=lambda m: m.get_type() != "LOCAL_POSITION_NED"
    )
    assert len(read_tlog(only_global, frame)) == 30  # undamaged, the global positions read
    bad = rewrite_tlog(
        good,
        tmp_path / "badlat.tlog",
        keep=lambda m: m.get_type() != "LOCAL_POSITION_NED",
        change=damage,
    )
    with pytest.raises(TelemetryError, match=r"field lat is 214\.7484 deg, outside -90\.\.90"):
        read_tlog(bad, frame)


def test_csv_with_a_latitude_out_of_range_is_refused(tmp_path):
    rows = ["t [s],lat [deg],lon [deg],alt [m],vx [m/s],vy [m/s],vz [m/s],pitch [deg],"
            "yaw [deg],roll [deg],wx_body [deg/s],wy_body [deg/s],wz_body [deg/s]"]  # fmt: skip
    for i in range(5):
        lat = 47.39 if i != 3 else 147.39
        rows.append(f"{0.1 * i},{lat},8.54,900,3,-6,0,-80,0,0,0,0,0")
    path = tmp_path / "geo.csv"
    path.write_text("# origin: latitude=47.39, longitude=8.54, altitude=420\n" + "\n".join(rows))
    proc = run("estimates", str(path), "--out", "o", cwd=tmp_path)
    # was: read, the fourth estimate 11,100 km north of the others, exit 0
    assert_one_line_error(proc, "latitude = 147.39 deg on line 6 is outside -90..90")
    path.write_text("# origin: latitude=47.39, longitude=188.54, altitude=420\n" + "\n".join(rows))
    proc = run("estimates", str(path), "--out", "o", cwd=tmp_path)
    assert_one_line_error(proc, "'# origin:': longitude = 188.54 deg is outside -180..180")


def test_ulog_with_a_longitude_out_of_range_is_refused(tmp_path):
    site = (47.39, 8.54, 420.0)
    frame = TelemetryFrame(origin=site)

    def global_position(bad_row=None):
        rows = [
            (int(1_000_000 + round(t * 1e6)), 47.39, -500.0 if i == bad_row else 8.54, 900.0,
             2.0, 3.0)
            for i, t in enumerate(series().t)
        ]  # fmt: skip
        fields = [("double", "lat"), ("double", "lon"), ("float", "alt"), ("float", "eph")]
        return {"vehicle_global_position": ([*fields, ("float", "epv")], rows)}

    good = _ulog(tmp_path / "good.ulg", ref=site, extra=global_position())
    assert len(read_ulog(good, frame)) == 30
    bad = _ulog(tmp_path / "badlon.ulg", ref=site, extra=global_position(7))
    # was: read, the eighth estimate thousands of km away (the log's time is 1 s ahead)
    with pytest.raises(TelemetryError, match=r"position\.lon = -500 deg at t = 1\.7 s is outside"):
        read_ulog(bad, frame)


@pytest.mark.parametrize(
    ("field", "row", "value", "rule"),
    [
        ("position", 3, np.nan, "position is not finite"),
        ("velocity", 1, np.inf, "velocity is not finite"),
        ("quaternion", 2, [0.9, 0.0, 0.0, 0.0], "quaternion has a norm that is not 1"),
        ("position_sigma", 4, [-1.0, 3.0, 2.0], "position_sigma is negative"),
    ],
)
def test_a_series_built_from_arrays_refuses_what_an_estimate_refuses(field, row, value, rule):
    """The net under every reader and the Python API: the checks of ``Estimate`` on the
    arrays, naming the source and the row's time."""
    good = series(8)
    arrays = {name: getattr(good, name).copy() for name in ("t", "position", "velocity")}
    arrays |= {name: getattr(good, name).copy() for name in ("quaternion", "body_rates")}
    sigmas = {"position_sigma": good.position_sigma.copy()}
    (sigmas if field in sigmas else arrays)[field][row] = value
    with pytest.raises(
        TelemetryError, match=rf"^synthetic: estimate at t = {row / 10:g} s: {rule}"
    ):
        EstimateSeries(**arrays, **sigmas, source="synthetic")
