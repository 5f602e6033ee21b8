"""The predictor over a replayed log, a live UDP stream of the same log, and bad input.

A short descent of the reference vehicle (120 m, 1 m/s of wind) becomes 10 Hz noisy
telemetry; its first estimates are written as a ``.tlog`` and an estimates CSV.  The
predictor flies the point-mass model with a fixed sample count (8), so that a replay is
reproducible on any machine and cheap.  A pymavlink sender streams the tlog over real
UDP on 127.0.0.1; the predictions from the stream must equal those of the replay
(every field but the wall time), because every estimate is one update and the draws of
update ``u`` depend only on the seed and ``u``.  Every wait is bounded (the stream's
silence timeout, joins with a timeout, subprocess timeouts).
"""

from __future__ import annotations

import csv
import math
import subprocess
import sys
import threading
import time
from dataclasses import asdict

import numpy as np
import pytest

from airdropsim.integrate.simulate import simulate
from airdropsim.predict import Predictor, PredictorSettings
from airdropsim.predict.stream import run_stream
from airdropsim.scenario.load import reference_scenario
from airdropsim.telemetry.csv_io import write_estimates_csv
from airdropsim.telemetry.estimate import TelemetryFrame
from airdropsim.telemetry.flight_log import simulated_telemetry
from airdropsim.telemetry.live import LiveMavlink
from airdropsim.telemetry.mavlink_codec import mavutil
from airdropsim.telemetry.tlog_io import read_tlog, write_tlog
from tests.reference.udp import free_port

SETS = ["deployment.altitude=120", "wind.speed=1", "deployment.track_heading=70"]
N_ESTIMATES = 12
SETTINGS = PredictorSettings(seed=5, model="pointmass", min_samples=8, max_samples=8,
                             horizon=5.0, threads=1)  # fmt: skip
#: Fields that are wall-clock measurements, not predictions.
TIMING = ("latency", "late")


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    s = reference_scenario(SETS)
    traj = simulate(s, "multibody")
    frame = TelemetryFrame.from_scenario(s)
    est = simulated_telemetry(traj.columns, 10.0, seed=3).estimates
    short = est.select(np.arange(20, 20 + N_ESTIMATES))  # under the open canopy
    out = tmp_path_factory.mktemp("predict")
    tlog = write_tlog(out / "flight.tlog", short, frame)
    csv_path = write_estimates_csv(out / "flight.csv", short, frame, "test flight")
    return s, frame, tlog, csv_path


def tlog_messages(path):
    conn = mavutil().mavlink_connection(str(path), dialect="common")
    out = []
    while (msg := conn.recv_match()) is not None:
        out.append(msg)
    conn.close()
    return out


def send(messages, port: int, speedup: float = 20.0) -> threading.Thread:
    def run():
        out = mavutil().mavlink_connection(f"udpout:127.0.0.1:{port}", dialect="common")
        t0, start = messages[0]._timestamp, time.monotonic()
        for msg in messages:
            delay = (msg._timestamp - t0) / speedup - (time.monotonic() - start)
            if delay > 0:
                time.sleep(delay)
            out.write(msg.get_msgbuf())
        out.close()

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return thread


def predictions(preds):
    return [{k: v for k, v in asdict(p).items() if k not in TIMING} for p in preds]


def same(a, b) -> bool:
    return all(
        (x == y) or (isinstance(x, float) and math.isnan(x) and math.isnan(y))
        for ra, rb in zip(a, b, strict=True)
        for x, y in zip(ra.values(), rb.values(), strict=True)
    )


def test_live_stream_gives_the_predictions_of_the_replay(logs, tmp_path):
    s, frame, tlog, _ = logs
    replay, _ = run_stream(Predictor(s, SETTINGS), read_tlog(tlog, frame), tmp_path / "r.csv")
    assert len(replay) == N_ESTIMATES
    with LiveMavlink("udpin:127.0.0.1:0", frame, timeout=3.0) as live:
        sender = send(tlog_messages(tlog), live.local_port)
        streamed, _ = run_stream(Predictor(s, SETTINGS), live, tmp_path / "l.csv")
        sender.join(timeout=30)
    assert not sender.is_alive()
    assert "stream has stopped" in live.end_reason
    assert same(predictions(streamed), predictions(replay))
    # the predictions are real ones: a release time not before now, an end point
    last = replay[-1]
    assert last.samples == 8 and last.released + last.undecided + last.failed == 8
    assert last.t <= last.release_t_hi and math.isfinite(last.end_x)
    rows = list(csv.DictReader((tmp_path / "l.csv").open()))
    assert len(rows) == N_ESTIMATES and rows[-1]["recommendation"] in ("cut", "wait", "abort")


def test_replay_is_reproducible_from_the_seed_and_changes_with_it(logs, tmp_path):
    s, frame, tlog, _ = logs
    series = read_tlog(tlog, frame)
    a, _ = run_stream(Predictor(s, SETTINGS), series.select(np.arange(3)), tmp_path / "a.csv")
    b, _ = run_stream(Predictor(s, SETTINGS), series.select(np.arange(3)), tmp_path / "b.csv")
    other = PredictorSettings(**{**asdict(SETTINGS), "seed": 6})
    c, _ = run_stream(Predictor(s, other), series.select(np.arange(3)), tmp_path / "c.csv")
    assert same(predictions(a), predictions(b))
    assert predictions(a)[-1]["end_x"] != predictions(c)[-1]["end_x"]


def test_samples_flown_in_batches_give_the_prediction_of_one_call(logs, tmp_path):
    # the floor of 3 then batches of 1 under a deadline that never binds (1000 s) must
    # fly the same 8 samples as one call of 8: a sample depends on (seed, u, k) only
    s, frame, tlog, _ = logs
    series = read_tlog(tlog, frame).select(np.arange(3))
    roomy = {**asdict(SETTINGS), "deadline": 1000.0}  # the deadline is a field too
    one, _ = run_stream(Predictor(s, PredictorSettings(**roomy)), series, tmp_path / "a.csv")
    batched = PredictorSettings(**{**roomy, "min_samples": 3, "batch": 1})
    many, _ = run_stream(Predictor(s, batched), series, tmp_path / "b.csv")
    assert [p.samples for p in many] == [8, 8, 8]
    assert same(predictions(many), predictions(one))


def test_a_deadline_that_cannot_be_met_flies_the_floor_and_flags_every_update(logs, tmp_path):
    s, frame, tlog, _ = logs
    series = read_tlog(tlog, frame).select(np.arange(4))
    tight = PredictorSettings(**{**asdict(SETTINGS), "min_samples": 3, "max_samples": 64,
                                 "deadline": 1e-6})  # fmt: skip
    preds, _ = run_stream(Predictor(s, tight), series, tmp_path / "t.csv")
    assert len(preds) == 4  # none dropped
    assert all(p.samples == 3 and p.late and p.latency > p.deadline for p in preds)
    rows = list(csv.DictReader((tmp_path / "t.csv").open()))
    assert [r["late"] for r in rows] == ["1"] * 4 and rows[-1]["samples"] == "3"
    k = int(rows[-1]["released"]) + int(rows[-1]["undecided"])  # the times ranked
    assert float(rows[-1]["release_t_content"]) == pytest.approx((k - 1) / (k + 1))


# ------------------------------------------------------------------------ the CLI
def cli(*args, timeout=600):
    return subprocess.run(
        [sys.executable, "-m", "airdropsim.cli.main", "predict", *args],
        capture_output=True, text=True, timeout=timeout,
    )  # fmt: skip


def one_line_error(proc, fragment):
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:"), proc.stderr
    assert "Traceback" not in proc.stderr
    assert fragment in lines[0]


def edited_csv(src, tmp_path, edit):
    lines = src.read_text().splitlines()
    out = tmp_path / "bad.csv"
    out.write_text("\n".join(edit(lines)) + "\n")
    return out


def _data_start(lines):
    return next(i for i, ln in enumerate(lines) if ln.startswith("t ["))


def _backwards(lines):
    i = _data_start(lines)
    lines[i + 2], lines[i + 3] = lines[i + 3], lines[i + 2]
    return lines


def _nan(lines):
    i = _data_start(lines) + 4
    cells = lines[i].split(",")
    cells[4] = "nan"
    lines[i] = ",".join(cells)
    return lines


def _unit(lines):
    i = _data_start(lines)
    lines[i] = lines[i].replace("vx [m/s]", "vx [furlong/s]")
    return lines


def _missing(lines):
    i = _data_start(lines)
    head = lines[i].split(",")
    keep = [k for k, h in enumerate(head) if not h.startswith("vz")]
    return lines[:i] + [",".join(r.split(",")[k] for k in keep) for r in lines[i:]]


@pytest.mark.parametrize(
    "edit, fragment",
    [(_backwards, "goes backwards"), (_nan, "vx"), (_unit, "furlong"), (_missing, "vz")],
    ids=["time-backwards", "nan", "unknown-unit", "missing-field"],
)
def test_bad_replay_is_one_line_and_exit_2(logs, tmp_path, edit, fragment):
    _, _, _, csv_path = logs
    bad = edited_csv(csv_path, tmp_path, edit)
    proc = cli("--replay", str(bad), *sum((["--set", x] for x in SETS), []), "--out",
               str(tmp_path / "o"))  # fmt: skip
    one_line_error(proc, fragment)


@pytest.mark.parametrize(
    ("option", "value", "fragment"),
    [
        ("--ensemble-size", "2", "--ensemble-size: must be an integer >= 16, got 2"),
        ("--canopy-sigmas", "0", "--canopy-sigmas: must be a positive number (inf: no check)"),
        ("--canopy-sigmas", "nan", "--canopy-sigmas: must be a positive number"),
        ("--deadline", "-5", "--deadline: must be a positive number of milliseconds, got -5.0"),
    ],
)
def test_a_bad_predictor_setting_is_one_line_and_exit_2(logs, tmp_path, option, value, fragment):
    _, _, _, csv_path = logs
    proc = cli("--replay", str(csv_path), option, value, "--out", str(tmp_path / "o"))
    one_line_error(proc, fragment)


def test_stream_that_stops_ends_with_the_last_prediction_written(logs, tmp_path):
    _, _, tlog, _ = logs
    port = free_port()
    out = tmp_path / "live"
    sets = sum((["--set", x] for x in SETS), [])
    args = ["--mavlink", f"udpin:127.0.0.1:{port}", "--model", "pointmass", "--samples", "8",
            "--timeout", "2", "--out", str(out), *sets]  # fmt: skip
    proc = subprocess.Popen(
        [sys.executable, "-m", "airdropsim.cli.main", "predict", *args],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    # predictions.csv appears once the port is bound: only then can the sender be heard
    deadline = time.monotonic() + 240.0
    while not (out / "predictions.csv").exists():
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.2)
    messages = tlog_messages(tlog)
    sender = send(messages[: len(messages) // 2], port)  # then the stream stops
    sender.join(timeout=30)
    stdout, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 0, stderr
    assert "stream has stopped" in stderr
    rows = list(csv.DictReader((out / "predictions.csv").open()))
    assert 1 <= len(rows) < N_ESTIMATES  # half the log: the updates it carried, no more
    assert rows[-1]["recommendation"] in ("cut", "wait", "abort")
    assert (out / "prediction.png").stat().st_size > 10_000


def test_a_stream_with_nothing_in_it_is_one_line_and_exit_2(tmp_path):
    proc = cli("--mavlink", f"udpin:127.0.0.1:{free_port()}", "--timeout", "1", "--samples",
               "8", "--model", "pointmass", "--out", str(tmp_path / "o"))  # fmt: skip
    one_line_error(proc, "no MAVLink message")
