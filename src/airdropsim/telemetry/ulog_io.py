"""PX4 ULog flight logs (``.ulg``) replayed as estimates, read with pyulog.

Topics (PX4 uORB messages; timestamps in microseconds since boot):

* ``vehicle_local_position``: ``x, y, z`` (m) and ``vx, vy, vz`` (m/s), NED about the
  EKF origin ``ref_lat, ref_lon`` (deg), ``ref_alt`` (m); ``eph, epv`` (m) and ``evh,
  evv`` (m/s), the 1-sigma position and velocity, horizontal and vertical.  It is the
  clock of the estimates and gives the velocity and the uncertainties.
* ``vehicle_global_position``: ``lat, lon`` (deg), ``alt`` (m).  With a geodetic site
  the position comes from it (converted about the site); without one, from the local
  topic, with the EKF origin as the ground frame's origin.
* ``vehicle_attitude``: ``q[0..3]``, the rotation of FRD into NED (scalar first).
* ``vehicle_angular_velocity``: ``xyz[0..2]``, the FRD body rates (rad/s).

Each estimate takes the latest attitude and rate samples at or before its time, no older
than ``max_age``, and so does the position from ``vehicle_global_position``.  A log is
used whole or refused with one line (:class:`TelemetryError`): a file pyulog finds corrupt,
a missing topic or field, NaN, a negative uncertainty, time not increasing, no sample
recent enough.  A log that ends inside a message (power lost at impact) is read to its
last whole message, and the series' ``warnings`` say what was dropped.
"""

from __future__ import annotations

import contextlib
import io
import mmap
import struct
from pathlib import Path

import numpy as np

from airdropsim.physics import frames
from airdropsim.telemetry.estimate import (
    EstimateSeries,
    TelemetryError,
    TelemetryFrame,
    check_geodetic,
    unit_quaternions,
)

__all__ = ["ULOG_TOPICS", "read_ulog"]

#: Topics read, with the fields each must have.
ULOG_TOPICS: dict[str, tuple[str, ...]] = {
    "vehicle_local_position": (
        "x", "y", "z", "vx", "vy", "vz", "ref_lat", "ref_lon", "ref_alt", "eph", "epv", "evh", "evv"
    ),
    "vehicle_attitude": ("q[0]", "q[1]", "q[2]", "q[3]"),
    "vehicle_angular_velocity": ("xyz[0]", "xyz[1]", "xyz[2]"),
    "vehicle_global_position": ("lat", "lon", "alt", "eph", "epv"),
}  # fmt: skip


def _topic(ulog, name: str, src: str, required: bool) -> dict[str, np.ndarray] | None:
    found = [d for d in ulog.data_list if d.name == name and d.multi_id == 0]
    if not found:
        if required:
            raise TelemetryError(f"{src}: missing topic {name}")
        return None
    data = found[0].data
    missing = [f for f in ("timestamp", *ULOG_TOPICS[name]) if f not in data]
    if missing:
        raise TelemetryError(f"{src}: topic {name}: missing field(s) {', '.join(missing)}")
    t = data["timestamp"].astype(float) * 1e-6
    if np.any(np.diff(t) <= 0):
        i = int(np.flatnonzero(np.diff(t) <= 0)[0]) + 1
        raise TelemetryError(
            f"{src}: topic {name}: sample {i}: time {t[i]:.6g} s does not follow {t[i - 1]:.6g} s"
        )
    out = {"t": t}
    for f in ULOG_TOPICS[name]:
        values = data[f].astype(float)
        if not np.all(np.isfinite(values)):
            i = int(np.flatnonzero(~np.isfinite(values))[0])
            raise TelemetryError(
                f"{src}: topic {name}: field {f} is {values[i]} at t = {t[i]:.6g} s"
            )
        out[f] = values
    return out


def _latest(topic: dict, t: np.ndarray, max_age: float, name: str, src: str) -> np.ndarray:
    """Index of the latest sample of ``topic`` at or before each time of ``t``."""
    idx = np.searchsorted(topic["t"], t, side="right") - 1
    stale = (idx < 0) | (t - topic["t"][np.maximum(idx, 0)] > max_age)
    if np.any(stale):
        i = int(np.flatnonzero(stale)[0])
        raise TelemetryError(
            f"{src}: no {name} sample within {max_age:g} s before t = {t[i]:.6g} s"
        )
    return idx


def _cut_at(path: Path, ulog) -> int | None:
    """The offset of a message the file ends inside (a truncated log), or ``None``.

    Every ULog message after the 16-byte file header is ``uint16 msg_size``, ``uint8
    msg_type`` and ``msg_size`` bytes, so walking the sizes from the header (or from the
    last appended-data offset) must land on the end of the file; pyulog stops quietly at a
    message cut short.  A log cut exactly between two messages cannot be told from one
    that ended there (the format has no end marker or count).
    """
    size = path.stat().st_size
    starts = [o for o in getattr(ulog, "_appended_offsets", ()) if 16 < o < size]
    pos = max(starts, default=16)
    with path.open("rb") as fh, mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as data:
        while pos + 3 <= size:
            (msg_size,) = struct.unpack_from("<H", data, pos)
            if pos + 3 + msg_size > size:
                return pos
            pos += 3 + msg_size
    return pos if pos != size else None


def read_ulog(
    path: str | Path, frame: TelemetryFrame | None = None, max_age: float = 0.25
) -> EstimateSeries:
    """Replay a PX4 ULog as a time-ordered series of estimates (module docstring).

    Raises
    ------
    TelemetryError
        Unreadable or corrupt file, missing topic or field, NaN, a negative
        uncertainty, time not increasing, stale samples.
    """
    from pyulog import ULog

    p = Path(path)
    src = str(p)
    if not p.is_file():
        raise TelemetryError(f"{src}: file not found" if not p.exists() else f"{src}: not a file")
    frame = TelemetryFrame() if frame is None else frame
    try:
        with contextlib.redirect_stdout(io.StringIO()):  # pyulog prints its findings
            ulog = ULog(src, list(ULOG_TOPICS))
    except Exception as err:  # pyulog raises several types for a corrupt file
        raise TelemetryError(
            f"{src}: not a readable ULog file ({err.__class__.__name__}: {err})"
        ) from None
    if ulog.file_corruption:
        raise TelemetryError(
            f"{src}: corrupt ULog file (pyulog found messages it could not parse and skipped "
            "bytes to recover): a damaged log is refused whole"
        )
    cut = _cut_at(p, ulog)  # a log that ends inside a message: the partial one is dropped
    tail = None
    if cut is not None:
        tail = (
            f"{src}: the log ends inside a message: the last {p.stat().st_size - cut} "
            f"byte(s), after the last whole message (byte {cut}), were dropped"
        )
    local = _topic(ulog, "vehicle_local_position", src, required=True)
    att = _topic(ulog, "vehicle_attitude", src, required=True)
    rates = _topic(ulog, "vehicle_angular_velocity", src, required=True)
    psi = frame.track_heading
    t = local["t"]
    ref = (float(local["ref_lat"][0]), float(local["ref_lon"][0]), float(local["ref_alt"][0]))
    if frame.origin is not None:
        glob = _topic(ulog, "vehicle_global_position", src, required=True)
        ig = _latest(glob, t, max_age, "vehicle_global_position", src)
        geo = (glob["lat"][ig], glob["lon"][ig], glob["alt"][ig])
        names = ("vehicle_global_position.lat", "vehicle_global_position.lon")
        check_geodetic(geo[0], geo[1], src, names, t)
        pos = np.column_stack(frames.geodetic_to_ground(*geo, frame.origin, psi))
    else:
        pos = np.column_stack(frames.ned_to_ground(local["x"], local["y"], local["z"], psi))
    vel = np.column_stack(frames.ned_to_ground(local["vx"], local["vy"], local["vz"], psi))
    ia = _latest(att, t, max_age, "vehicle_attitude", src)
    q_ned = np.column_stack([att[f"q[{k}]"][ia] for k in range(4)])
    q_unit, norms, bad = unit_quaternions(q_ned)
    if bad is not None:
        raise TelemetryError(f"{src}: vehicle_attitude: quaternion norm {norms[bad]:.6g} is not 1")
    q = frames.quat_ground_from_ned(q_unit, psi)
    ir = _latest(rates, t, max_age, "vehicle_angular_velocity", src)
    w = frames.rates_frd_to_body(np.column_stack([rates[f"xyz[{k}]"][ir] for k in range(3)]))
    eph, epv, evh, evv = (local[f] for f in ("eph", "epv", "evh", "evv"))
    for f, values in zip(("eph", "epv", "evh", "evv"), (eph, epv, evh, evv), strict=True):
        if np.any(values < 0):
            i = int(np.flatnonzero(values < 0)[0])
            what = "position_sigma" if f.startswith("ep") else "velocity_sigma"
            raise TelemetryError(
                f"{src}: topic vehicle_local_position: field {f} is {values[i]:g} at "
                f"t = {t[i]:.6g} s: a 1-sigma uncertainty ({what}) cannot be negative"
            )
    series = EstimateSeries(
        t,
        pos,
        vel,
        q,
        w,
        position_sigma=np.column_stack([eph, epv, eph]),
        velocity_sigma=np.column_stack([evh, evv, evh]),
        source=src,
    )
    series.notes.append(f"EKF origin {ref}; {len(t)} vehicle_local_position samples")
    if tail is not None:
        series.warnings.append(tail)
    return series
