"""A simulated flight written as telemetry reads back as the same estimates.

Precision of each format (the tolerances below):

* CSV: 17 significant digits, so the same bits, except the rates, written in deg/s:
  one rounding of the deg <-> rad factor (relative 4e-16);
* MAVLink (tlog): ``LOCAL_POSITION_NED``, ``ATTITUDE_QUATERNION`` and the rates are
  float32 (relative 2^-24 = 6e-8 of the value); ``GLOBAL_POSITION_INT`` is 1e-7 deg
  (1.1 cm) and mm, velocities cm/s; ``GPS_RAW_INT`` accuracies mm and mm/s; times ms;
* ULog: the PX4 topics' float32 fields (as the tlog), latitude and longitude float64.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from airdropsim.integrate.simulate import simulate
from airdropsim.physics import frames
from airdropsim.scenario.load import reference_scenario
from airdropsim.telemetry.csv_io import read_estimates_csv
from airdropsim.telemetry.estimate import TelemetryError, TelemetryFrame
from airdropsim.telemetry.flight_log import simulated_telemetry, write_telemetry
from airdropsim.telemetry.tlog_io import read_tlog
from airdropsim.telemetry.ulog_io import read_ulog
from tests.reference.tlog_edit import rewrite_tlog
from tests.reference.ulog_writer import write_ulog

F32 = 2.0**-24
SITE = ("site.geodetic=true", "site.latitude=47.39", "site.longitude=8.54", "site.altitude=420")


def attitude_error(q1, q2) -> np.ndarray:
    r1, r2 = (Rotation.from_quat(np.asarray(q)[:, [1, 2, 3, 0]]) for q in (q1, q2))
    return (r1.inv() * r2).magnitude()


@pytest.fixture(scope="module", params=["no_site", "site"])
def flight(request, tmp_path_factory):
    extra = SITE if request.param == "site" else ()
    s = reference_scenario(
        [
            "deployment.altitude=150",
            "wind.speed=5",
            "wind.from_heading=120",
            "deployment.track_heading=35",
            *extra,
        ]
    )
    traj = simulate(s, "multibody")
    tel = simulated_telemetry(traj.columns, 10.0, seed=7)
    frame = TelemetryFrame.from_scenario(s)
    out = tmp_path_factory.mktemp(f"telemetry-{request.param}")
    paths = write_telemetry(out, tel, frame)
    return tel.estimates, frame, paths


def test_csv_reads_back_to_the_same_estimates(flight):
    est, frame, paths = flight
    back = read_estimates_csv(paths["csv"], frame)
    np.testing.assert_array_equal(back.t, est.t)
    np.testing.assert_array_equal(back.position, est.position)
    np.testing.assert_array_equal(back.velocity, est.velocity)
    np.testing.assert_allclose(back.quaternion, est.quaternion, rtol=0, atol=4e-16)
    np.testing.assert_allclose(back.body_rates, est.body_rates, rtol=4e-16, atol=1e-300)
    for name in ("position_sigma", "velocity_sigma", "attitude_sigma", "rate_sigma"):
        np.testing.assert_allclose(getattr(back, name), getattr(est, name), rtol=4e-16)


def test_tlog_reads_back_to_the_same_estimates(flight):
    est, frame, paths = flight
    back = read_tlog(paths["tlog"], frame)
    assert back.notes == ["position from LOCAL_POSITION_NED, attitude from ATTITUDE_QUATERNION"]
    np.testing.assert_allclose(back.t, est.t, rtol=0, atol=1e-12)
    scale = np.abs(est.position).max()
    np.testing.assert_allclose(back.position, est.position, rtol=0, atol=2 * F32 * scale)
    np.testing.assert_allclose(back.velocity, est.velocity, rtol=0, atol=2 * F32 * 60.0)
    assert attitude_error(back.quaternion, est.quaternion).max() < 4 * F32
    np.testing.assert_allclose(back.body_rates, est.body_rates, rtol=2 * F32, atol=1e-12)
    np.testing.assert_allclose(back.position_sigma, est.position_sigma, atol=5e-4)
    np.testing.assert_allclose(back.velocity_sigma, est.velocity_sigma, atol=5e-4)
    assert back.attitude_sigma is None and back.rate_sigma is None  # not in these messages


def test_global_position_int_alone_gives_the_positions_to_its_resolution(flight, tmp_path):
    est, frame, paths = flight
    only_global = rewrite_tlog(
        paths["tlog"], tmp_path / "g.tlog", keep=lambda m: m.get_type() != "LOCAL_POSITION_NED"
    )
    back = read_tlog(only_global, frame)
    assert back.notes[0].startswith("position from GLOBAL_POSITION_INT")
    # 1e-7 deg of latitude is 1.1 cm; altitude mm; round-off on both ends
    np.testing.assert_allclose(back.position, est.position, rtol=0, atol=0.02)
    np.testing.assert_allclose(back.velocity, est.velocity, rtol=0, atol=0.01)


def _ulog_topics(est, frame):
    psi = frame.track_heading
    origin = frame.origin or (0.0, 0.0, 0.0)
    us = np.round(est.t * 1e6).astype(np.int64) + 1_000_000  # booted 1 s before
    n, e, d = frames.ground_to_ned(*est.position.T, psi)
    vn, ve, vd = frames.ground_to_ned(*est.velocity.T, psi)
    lat, lon, alt = frames.ground_to_geodetic(*est.position.T, origin, psi)
    q = frames.quat_ned_from_ground(est.quaternion, psi)
    w = frames.rates_body_to_frd(est.body_rates)
    ps, vs = est.position_sigma, est.velocity_sigma
    local_fields = [("float", k) for k in ("x", "y", "z", "vx", "vy", "vz")]
    local_fields += [("double", "ref_lat"), ("double", "ref_lon"), ("float", "ref_alt")]
    local_fields += [("float", k) for k in ("eph", "epv", "evh", "evv")]
    local = [
        (
            int(us[i]),
            n[i],
            e[i],
            d[i],
            vn[i],
            ve[i],
            vd[i],
            *origin,
            ps[i, 0],
            ps[i, 1],
            vs[i, 0],
            vs[i, 1],
        )
        for i in range(len(us))
    ]
    glob = [(int(us[i]), lat[i], lon[i], alt[i], ps[i, 0], ps[i, 1]) for i in range(len(us))]
    return {
        "vehicle_attitude": (
            [("float[4]", "q")],
            [(int(u), *qi) for u, qi in zip(us, q, strict=True)],
        ),
        "vehicle_angular_velocity": (
            [("float[3]", "xyz")],
            [(int(u), *wi) for u, wi in zip(us, w, strict=True)],
        ),
        "vehicle_local_position": (local_fields, local),
        "vehicle_global_position": (
            [
                ("double", "lat"),
                ("double", "lon"),
                ("float", "alt"),
                ("float", "eph"),
                ("float", "epv"),
            ],
            glob,
        ),
    }


def test_ulog_reads_back_to_the_same_estimates(flight, tmp_path):
    est, frame, _ = flight
    path = write_ulog(tmp_path / "flight.ulg", _ulog_topics(est, frame))
    back = read_ulog(path, frame)
    np.testing.assert_allclose(back.t, est.t + 1.0, rtol=0, atol=1e-9)
    scale = np.abs(est.position).max()
    # without a site the float32 local NED; with one, float64 lat/lon and float32 alt
    np.testing.assert_allclose(back.position, est.position, rtol=0, atol=2 * F32 * max(scale, 600))
    np.testing.assert_allclose(back.velocity, est.velocity, rtol=0, atol=2 * F32 * 60.0)
    assert attitude_error(back.quaternion, est.quaternion).max() < 4 * F32
    np.testing.assert_allclose(back.body_rates, est.body_rates, rtol=2 * F32, atol=1e-12)
    np.testing.assert_allclose(back.position_sigma, est.position_sigma, rtol=F32)


# ----------------------------------------------------------------------------- bad input


def _csv_with(src, dst, edit):
    lines = src.read_text().splitlines()
    dst.write_text("\n".join(edit(lines)) + "\n")
    return dst


def _header_index(lines):
    return next(i for i, ln in enumerate(lines) if ln.startswith("t [s]"))


def _unknown_unit(ls, h):
    return ls[:h] + [ls[h].replace("vx [m/s]", "vx [furlong/s]")] + ls[h + 1 :]


def _time_backwards(ls, h):
    return ls[: h + 4] + [ls[h + 5], ls[h + 4]] + ls[h + 6 :]


def _nan(ls, h):
    cells = ls[h + 2].split(",")
    cells[4] = "nan"  # vx of the second estimate
    return ls[: h + 2] + [",".join(cells)] + ls[h + 3 :]


def _no_quaternion(ls, h):
    def drop(row):
        cells = row.split(",")
        return ",".join(cells[:7] + cells[11:])  # qw, qx, qy, qz

    return ls[:h] + [drop(r) for r in ls[h:]]


def _other_track(ls, h):
    return [ln.replace("# track: 35.0", "# track: 10") for ln in ls]


@pytest.mark.parametrize(
    ("edit", "fragment"),
    [
        (_unknown_unit, "unknown unit 'furlong/s'"),
        (_time_backwards, "goes backwards"),
        (_nan, "NaN and inf are not allowed"),
        (_no_quaternion, "missing attitude columns"),
        (_other_track, "differs from"),
    ],
    ids=["unknown-unit", "time-backwards", "nan", "missing-field", "other-track"],
)
def test_bad_csv_is_refused_with_one_line(flight, tmp_path, edit, fragment):
    _, frame, paths = flight
    bad = _csv_with(paths["csv"], tmp_path / "bad.csv", lambda ls: edit(ls, _header_index(ls)))
    with pytest.raises(TelemetryError) as info:
        read_estimates_csv(bad, frame)
    message = str(info.value)
    assert fragment in message and "\n" not in message and str(bad) in message


def _nan_x(msg):
    if msg.get_type() == "LOCAL_POSITION_NED" and msg.time_boot_ms == 500:
        msg.x = math.nan


def _backwards(msg):
    if msg.get_type() == "LOCAL_POSITION_NED" and msg.time_boot_ms == 700:
        msg.time_boot_ms = 400


@pytest.mark.parametrize(
    ("keep", "change", "fragment"),
    [
        (lambda m: True, _nan_x, "field x is nan"),
        (lambda m: True, _backwards, "goes backwards"),
        (lambda m: m.get_type() not in ("ATTITUDE", "ATTITUDE_QUATERNION"), None, "no attitude"),
    ],
    ids=["nan", "time-backwards", "missing-attitude"],
)
def test_bad_tlog_is_refused_with_one_line(flight, tmp_path, keep, change, fragment):
    _, frame, paths = flight
    bad = rewrite_tlog(paths["tlog"], tmp_path / "bad.tlog", keep, change)
    with pytest.raises(TelemetryError) as info:
        read_tlog(bad, frame)
    assert fragment in str(info.value) and "\n" not in str(info.value)


def test_bad_ulog_is_refused_with_one_line(flight, tmp_path):
    est, frame, _ = flight
    topics = _ulog_topics(est, frame)
    no_rates = {k: v for k, v in topics.items() if k != "vehicle_angular_velocity"}
    with pytest.raises(TelemetryError, match="missing topic vehicle_angular_velocity"):
        read_ulog(write_ulog(tmp_path / "a.ulg", no_rates), frame)
    fields, rows = topics["vehicle_attitude"]
    rows = list(rows)
    rows[3] = (rows[3][0], math.nan, *rows[3][2:])
    with pytest.raises(TelemetryError, match=r"field q\[0\] is nan"):
        read_ulog(
            write_ulog(tmp_path / "b.ulg", {**topics, "vehicle_attitude": (fields, rows)}), frame
        )
    (tmp_path / "c.ulg").write_bytes(b"not a ulog file at all")
    with pytest.raises(TelemetryError, match="not a readable ULog"):
        read_ulog(tmp_path / "c.ulg", frame)


def test_telemetry_files_are_reproducible_from_the_seed(tmp_path):
    s = reference_scenario(["deployment.altitude=100", "wind.speed=3"])
    cols = simulate(s, "multibody").columns
    frame = TelemetryFrame.from_scenario(s)
    a = write_telemetry(tmp_path / "a", simulated_telemetry(cols, 10.0, seed=5), frame)
    b = write_telemetry(tmp_path / "b", simulated_telemetry(cols, 10.0, seed=5), frame)
    c = write_telemetry(tmp_path / "c", simulated_telemetry(cols, 10.0, seed=6), frame)
    for kind in ("csv", "tlog", "json"):
        assert a[kind].read_bytes() == b[kind].read_bytes()
        assert a[kind].read_bytes() != c[kind].read_bytes()
