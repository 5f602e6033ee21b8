"""Estimates to MAVLink messages and back (pymavlink, MAVLink 2, the ``common`` dialect).

**Encoding** (one estimate, in this order, all with the estimate's time as
``time_boot_ms`` / ``time_usec``): ``ATTITUDE_QUATERNION`` (FRD in NED, body rates FRD),
``ATTITUDE`` (Z-Y-X aircraft angles; at pitch -90 deg roll is 0 and yaw carries the
rotation), ``HIGHRES_IMU`` (the gyro in FRD, ``fields_updated`` = gyro only),
``GPS_RAW_INT`` (the 1-sigma position and velocity as ``h_acc``, ``v_acc``,
``vel_acc``), ``LOCAL_POSITION_NED`` (about the ground frame's origin) and
``GLOBAL_POSITION_INT``.  A ``HEARTBEAT`` precedes the first estimate and every
``HEARTBEAT_PERIOD`` after it, and a ``GPS_GLOBAL_ORIGIN`` (the ground frame's geodetic
origin) the first.  Without a geodetic site the origin is :data:`DEFAULT_ORIGIN`.
Altitudes are written in the site's datum (no geoid separation is modelled).

**Decoding** (:class:`EstimateAssembler`, shared by the file replay and the live stream):
an estimate is formed at each position message with the latest attitude message no older
than ``max_attitude_age``.  Of each pair (``LOCAL_POSITION_NED`` / ``GLOBAL_POSITION_INT``
and ``ATTITUDE_QUATERNION`` / ``ATTITUDE``) the type seen first is used and the other
ignored.  ``LOCAL_POSITION_NED`` is about the EKF origin (``GPS_GLOBAL_ORIGIN``): with a
geodetic site it goes through geodetic coordinates to the site's ground frame; without
one, the EKF origin is the ground frame's origin.  ``GLOBAL_POSITION_INT`` needs a site or
a ``GPS_GLOBAL_ORIGIN``.  The uncertainties are those of the latest ``GPS_RAW_INT`` (0:
unknown); attitude and rate uncertainties are not carried by these messages.

A bad message (a non-finite field, time not increasing within its type, a position
without a recent attitude, a zero quaternion, a geodetic position without an origin, a
latitude or longitude out of range)
raises :class:`TelemetryError` in ``strict`` mode (file replay: the log is refused with
one line naming the message) and is skipped otherwise (live stream), with a one-line
warning the first time each kind of fault occurs and a count in ``skipped``.
"""

from __future__ import annotations

import math
import os
import warnings
from collections import Counter
from collections.abc import Callable

import numpy as np

from airdropsim.physics import frames
from airdropsim.telemetry.estimate import (
    QUATERNION_NORM_TOLERANCE,
    Estimate,
    TelemetryError,
    TelemetryFrame,
)

__all__ = [
    "DEFAULT_ORIGIN",
    "EstimateAssembler",
    "TelemetryWarning",
    "encode_estimate",
    "mavlink2",
    "mavutil",
    "opening_messages",
]

#: Geodetic origin written without a site: the ``[site]`` table's defaults (0 N, 0 E, 0 m).
DEFAULT_ORIGIN = (0.0, 0.0, 0.0)
#: Seconds between heartbeats in a written log.
HEARTBEAT_PERIOD = 1.0
_GYRO_FIELDS = 0b111000  # HIGHRES_IMU fields_updated: xgyro, ygyro, zgyro


class TelemetryWarning(UserWarning):
    """A telemetry message skipped by a lenient reader."""


def mavlink2():
    """The MAVLink 2 ``common`` dialect module of pymavlink."""
    from pymavlink.dialects.v20 import common

    return common


def mavutil():
    """pymavlink's ``mavutil`` set to MAVLink 2 (it parses MAVLink 1 frames as well).

    pymavlink selects the protocol through the ``MAVLINK20`` environment variable (its
    own auto-detection sets it on the first MAVLink 2 frame); it is set here up front.
    """
    os.environ.setdefault("MAVLINK20", "1")
    from pymavlink import mavutil as mu

    return mu


def _origin(frame: TelemetryFrame) -> tuple[float, float, float]:
    return DEFAULT_ORIGIN if frame.origin is None else frame.origin


def opening_messages(frame: TelemetryFrame, t: float) -> list:
    """``HEARTBEAT`` and ``GPS_GLOBAL_ORIGIN`` that open a written log."""
    m = mavlink2()
    lat, lon, alt = _origin(frame)
    return [
        heartbeat(),
        m.MAVLink_gps_global_origin_message(
            round(lat * 1e7), round(lon * 1e7), round(alt * 1e3), round(t * 1e6)
        ),
    ]


def heartbeat():
    """A fixed-wing PX4-style ``HEARTBEAT``."""
    m = mavlink2()
    return m.MAVLink_heartbeat_message(
        m.MAV_TYPE_FIXED_WING, m.MAV_AUTOPILOT_PX4, 0, 0, m.MAV_STATE_ACTIVE, 3
    )


def encode_estimate(est: Estimate, frame: TelemetryFrame) -> list:
    """The MAVLink messages of one estimate (module docstring), in writing order."""
    m = mavlink2()
    psi = frame.track_heading
    ms = round(est.t * 1e3)
    us = round(est.t * 1e6)
    q = frames.quat_ned_from_ground(est.quaternion, psi)[0]
    roll, pitch, yaw = (float(a[0]) for a in frames.euler_ned_from_quat(q))
    p, qr, r = (float(v) for v in frames.rates_body_to_frd(est.body_rates))
    n, e, d = (float(v) for v in frames.ground_to_ned(*est.position, psi))
    vn, ve, vd = (float(v) for v in frames.ground_to_ned(*est.velocity, psi))
    origin = _origin(frame)
    lat, lon, alt = (float(v) for v in frames.ground_to_geodetic(*est.position, origin, psi))
    speed_h = math.hypot(vn, ve)
    h_acc = v_acc = vel_acc = 0
    if est.position_sigma is not None:
        h_acc = round(1e3 * max(est.position_sigma[0], est.position_sigma[2]))
        v_acc = round(1e3 * est.position_sigma[1])
    if est.velocity_sigma is not None:
        vel_acc = round(1e3 * float(np.max(est.velocity_sigma)))
    hdg = round(100.0 * (math.degrees(yaw) % 360.0)) % 36000
    ilat, ilon, ialt = round(lat * 1e7), round(lon * 1e7), round(alt * 1e3)
    return [
        m.MAVLink_attitude_quaternion_message(ms, *(float(c) for c in q), p, qr, r, [0.0] * 4),
        m.MAVLink_attitude_message(ms, roll, pitch, yaw, p, qr, r),
        m.MAVLink_highres_imu_message(
            us, 0.0, 0.0, 0.0, p, qr, r, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, _GYRO_FIELDS, 0
        ),
        m.MAVLink_gps_raw_int_message(
            us,
            3,
            ilat,
            ilon,
            ialt,
            65535,
            65535,
            min(round(speed_h * 100), 65534),
            round(100.0 * (math.degrees(math.atan2(ve, vn)) % 360.0)) % 36000,
            12,
            ialt,
            h_acc,
            v_acc,
            vel_acc,
            0,
            0,
        ),  # fmt: skip
        m.MAVLink_local_position_ned_message(ms, n, e, d, vn, ve, vd),
        m.MAVLink_global_position_int_message(
            ms,
            ilat,
            ilon,
            ialt,
            round(est.position[1] * 1e3),
            round(vn * 100),
            round(ve * 100),
            round(vd * 100),
            hdg,
        ),  # fmt: skip
    ]


class _Bad(Exception):
    """A message the assembler cannot use: (kind of fault, detail)."""


def _geodetic(lat: float, lon: float, lat_field: str) -> tuple[float, float]:
    """``(lat, lon)`` in degrees, refused outside [-90, 90] x [-180, 180] (a damaged field,
    or INT32_MAX, MAVLink's 'unknown')."""
    lon_field = "lon" if lat_field == "lat" else "longitude"
    if not -90.0 <= lat <= 90.0:
        raise _Bad("bad coordinate", f"field {lat_field} is {lat:.7g} deg, outside -90..90")
    if not -180.0 <= lon <= 180.0:
        raise _Bad("bad coordinate", f"field {lon_field} is {lon:.7g} deg, outside -180..180")
    return lat, lon


class EstimateAssembler:
    """Turns MAVLink messages into estimates (module docstring for the rules).

    Parameters
    ----------
    frame : TelemetryFrame
        Track heading and optional geodetic site.
    strict : bool
        Raise :class:`TelemetryError` on a bad message (files) instead of skipping it.
    source : str
        Named in messages.
    max_attitude_age : float
        Oldest attitude (s before the position) an estimate may use.
    warn : callable, optional
        Receives each one-line warning (default: :func:`warnings.warn` with
        :class:`TelemetryWarning`).
    """

    def __init__(
        self,
        frame: TelemetryFrame,
        *,
        strict: bool,
        source: str,
        max_attitude_age: float = 0.25,
        warn: Callable[[str], None] | None = None,
    ) -> None:
        self.frame = frame
        self.strict = strict
        self.source = source
        self.max_attitude_age = max_attitude_age
        self._warn = warn or (lambda text: warnings.warn(text, TelemetryWarning, stacklevel=3))
        self.skipped: Counter[str] = Counter()
        self.n_messages = 0
        self.position_type: str | None = None
        self.attitude_type: str | None = None
        self.ekf_origin: tuple[float, float, float] | None = None
        self._attitude: tuple[float, np.ndarray, np.ndarray] | None = None
        self._sigmas: tuple[np.ndarray | None, np.ndarray | None] = (None, None)
        self._last_t: float | None = None

    def feed(self, msg) -> Estimate | None:
        """Take one message (any type: the unused ones are counted and ignored); return the
        estimate it completes, if any."""
        self.n_messages += 1
        kind = msg.get_type()
        try:
            if kind == "GPS_GLOBAL_ORIGIN":
                lat, lon = _geodetic(msg.latitude * 1e-7, msg.longitude * 1e-7, "latitude")
                self.ekf_origin = (lat, lon, msg.altitude * 1e-3)
            elif kind == "GPS_RAW_INT":
                self._gps(msg)
            elif kind in ("ATTITUDE_QUATERNION", "ATTITUDE"):
                self.attitude_type = self.attitude_type or kind
                if kind == self.attitude_type:
                    self._attitude_msg(msg)
            elif kind in ("LOCAL_POSITION_NED", "GLOBAL_POSITION_INT"):
                self.position_type = self.position_type or kind
                if kind == self.position_type:
                    return self._position(msg)
        except _Bad as bad:
            fault, detail = bad.args
            text = f"{self.source}: message {self.n_messages} ({kind}): {detail}"
            if self.strict:
                raise TelemetryError(text) from None
            if not self.skipped[fault]:
                self._warn(f"skipped {text} (further '{fault}' faults are counted, not shown)")
            self.skipped[fault] += 1
        return None

    @staticmethod
    def _finite(msg, fields) -> list[float]:
        values = [float(getattr(msg, f)) for f in fields]
        bad = [f for f, v in zip(fields, values, strict=True) if not math.isfinite(v)]
        if bad:
            raise _Bad("non-finite field", f"field {bad[0]} is {getattr(msg, bad[0])}")
        return values

    def _gps(self, msg) -> None:
        h, v, vel = (float(getattr(msg, f, 0) or 0) * 1e-3 for f in ("h_acc", "v_acc", "vel_acc"))
        pos = np.array([h, v, h]) if h > 0 and v > 0 else None
        self._sigmas = (pos, np.full(3, vel) if vel > 0 else None)

    def _attitude_msg(self, msg) -> None:
        psi = self.frame.track_heading
        t = msg.time_boot_ms * 1e-3
        if self._attitude is not None and t < self._attitude[0]:
            raise _Bad(
                "time backwards", f"time {t:.6g} s goes backwards from {self._attitude[0]:.6g} s"
            )
        rates = self._finite(msg, ("rollspeed", "pitchspeed", "yawspeed"))
        if msg.get_type() == "ATTITUDE_QUATERNION":
            q = np.array(self._finite(msg, ("q1", "q2", "q3", "q4")))
            norm = float(np.linalg.norm(q))
            if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
                raise _Bad("bad quaternion", f"quaternion norm {norm:.6g} is not 1")
            q_ned = q / norm
        else:
            q_ned = frames.quat_from_euler_ned(*self._finite(msg, ("roll", "pitch", "yaw")))[0]
        q_ground = frames.quat_ground_from_ned(q_ned, psi)[0]
        self._attitude = (t, q_ground, frames.rates_frd_to_body(np.array(rates)))

    def _position(self, msg) -> Estimate:
        psi = self.frame.track_heading
        t = msg.time_boot_ms * 1e-3
        if self._last_t is not None and t <= self._last_t:
            what = "repeats" if t == self._last_t else "goes backwards from"
            raise _Bad("time backwards", f"time {t:.6g} s {what} {self._last_t:.6g} s")
        if self._attitude is None or t - self._attitude[0] > self.max_attitude_age:
            have = (
                "none received"
                if self._attitude is None
                else f"latest at {self._attitude[0]:.6g} s"
            )
            raise _Bad(
                "missing attitude",
                f"no attitude (ATTITUDE_QUATERNION or ATTITUDE) within "
                f"{self.max_attitude_age:g} s before t = {t:.6g} s ({have})",
            )
        if msg.get_type() == "LOCAL_POSITION_NED":
            n, e, d, vn, ve, vd = self._finite(msg, ("x", "y", "z", "vx", "vy", "vz"))
            site, ekf = self.frame.origin, self.ekf_origin
            if site is not None and ekf is not None and site != ekf:
                import pymap3d

                lat, lon, alt = pymap3d.ned2geodetic(n, e, d, *ekf)
                pos = frames.geodetic_to_ground(lat, lon, alt, site, psi)
            else:
                pos = frames.ned_to_ground(n, e, d, psi)
        else:
            origin = self.frame.origin or self.ekf_origin
            if origin is None:
                raise _Bad(
                    "no origin",
                    "GLOBAL_POSITION_INT needs a geodetic [site] or a GPS_GLOBAL_ORIGIN message",
                )
            lat, lon = _geodetic(msg.lat * 1e-7, msg.lon * 1e-7, "lat")
            alt = msg.alt * 1e-3
            pos = frames.geodetic_to_ground(lat, lon, alt, origin, psi)
            vn, ve, vd = msg.vx * 1e-2, msg.vy * 1e-2, msg.vz * 1e-2
        vel = frames.ned_to_ground(vn, ve, vd, psi)
        _, q, w = self._attitude
        self._last_t = t
        return Estimate(
            t,
            np.array(pos, dtype=float),
            np.array(vel, dtype=float),
            q,
            w,
            position_sigma=self._sigmas[0],
            velocity_sigma=self._sigmas[1],
        )
