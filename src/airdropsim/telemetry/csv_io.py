"""Estimates as a CSV with a ``#`` header that maps columns and units.

The convention of the reference files of ``airdropsim compare``
(``scenario/annotated_csv.py``): a header line of column names, each with its unit in
brackets, ``# column: quantity = file_column [unit]`` and ``# units: name=unit``
directives to map other files, ``# track: DEG`` and ``# origin: latitude=..,
longitude=.., altitude=..`` for the frame.  ``write_estimates_csv`` writes::

    # airdropsim telemetry estimates (docs/telemetry.md)
    # track: 0
    t [s],x [m],y [m],z [m],vx [m/s],vy [m/s],vz [m/s],qw [-],qx [-],qy [-],qz [-],
    wx_body [deg/s],wy_body [deg/s],wz_body [deg/s],sigma_x [m],...

Floats are written with 17 significant digits, so a file reads back to the same bits
(the rates, written in deg/s, to within one rounding of the deg <-> rad factor).

The reader accepts, per state, one of (first found wins):

* position: ``x, y, z`` (ground frame) or ``latitude, longitude, altitude`` (needs the
  scenario's geodetic ``[site]`` or a ``# origin:`` line);
* velocity: ``vx, vy, vz`` (ground) or ``v_north, v_east, v_down``;
* attitude: ``qw, qx, qy, qz`` (ground to body), ``q_ned_w, q_ned_x, q_ned_y, q_ned_z``
  (FRD in NED), ``roll_ned, pitch_ned, yaw_ned`` (aircraft angles) or ``pitch, yaw, roll``
  (the output chart of ``trajectory.csv``);
* body rates: ``wx_body, wy_body, wz_body`` (model axes) or ``p_frd, q_frd, r_frd``;
* optional 1-sigma: ``sigma_x.. sigma_z`` (m), ``sigma_vx.. sigma_vz`` (m/s),
  ``sigma_att_x.. sigma_att_z`` (deg, about the ground axes), ``sigma_wx_body..
  sigma_wz_body`` (deg/s).

A file is used whole or not at all: a missing state, an unknown unit, NaN, a row that is
not a number, or time not increasing raises :class:`TelemetryError` with one line naming
the file, the line and the column.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from airdropsim.physics import frames
from airdropsim.physics.rotation import quat_from_pitch_yaw_roll
from airdropsim.scenario.annotated_csv import (
    ReferenceDataError,
    parse_assignments,
    parse_number,
    read_annotated_csv,
)
from airdropsim.telemetry.estimate import (
    EstimateSeries,
    TelemetryError,
    TelemetryFrame,
    check_geodetic,
    unit_quaternions,
)

__all__ = ["ESTIMATE_QUANTITIES", "read_estimates_csv", "write_estimates_csv"]

_GROUPS: dict[str, tuple[tuple[str, ...], ...]] = {
    "position": (("x", "y", "z"), ("latitude", "longitude", "altitude")),
    "velocity": (("vx", "vy", "vz"), ("v_north", "v_east", "v_down")),
    "attitude": (
        ("qw", "qx", "qy", "qz"),
        ("q_ned_w", "q_ned_x", "q_ned_y", "q_ned_z"),
        ("roll_ned", "pitch_ned", "yaw_ned"),
        ("pitch", "yaw", "roll"),
    ),
    "body rates": (("wx_body", "wy_body", "wz_body"), ("p_frd", "q_frd", "r_frd")),
}
_SIGMAS = {
    "position_sigma": (("sigma_x", "sigma_y", "sigma_z"), "length", 1.0),
    "velocity_sigma": (("sigma_vx", "sigma_vy", "sigma_vz"), "speed", 1.0),
    "attitude_sigma": (("sigma_att_x", "sigma_att_y", "sigma_att_z"), "angle", math.pi / 180),
    "rate_sigma": (
        ("sigma_wx_body", "sigma_wy_body", "sigma_wz_body"),
        "angular_rate",
        math.pi / 180,
    ),
}
_KINDS = {
    "x": "length", "y": "length", "z": "length", "latitude": "angle", "longitude": "angle",
    "altitude": "length", "vx": "speed", "vy": "speed", "vz": "speed", "v_north": "speed",
    "v_east": "speed", "v_down": "speed", "qw": "-", "qx": "-", "qy": "-", "qz": "-",
    "q_ned_w": "-", "q_ned_x": "-", "q_ned_y": "-", "q_ned_z": "-", "roll_ned": "angle",
    "pitch_ned": "angle", "yaw_ned": "angle", "pitch": "angle", "yaw": "angle", "roll": "angle",
    "wx_body": "angular_rate", "wy_body": "angular_rate", "wz_body": "angular_rate",
    "p_frd": "angular_rate", "q_frd": "angular_rate", "r_frd": "angular_rate",
}  # fmt: skip

#: Quantities an estimates CSV may hold, with their kinds (``scenario.annotated_csv.UNITS``).
ESTIMATE_QUANTITIES: dict[str, str] = {
    "t": "time",
    **_KINDS,
    **{n: kind for names, kind, _ in _SIGMAS.values() for n in names},
}

_ALIASES = {"time": "t", "lat": "latitude", "lon": "longitude", "alt": "altitude"}

#: Written columns: (quantity, unit, values from a series).
_WRITTEN = (
    ("t", "s"),
    ("x", "m"), ("y", "m"), ("z", "m"),
    ("vx", "m/s"), ("vy", "m/s"), ("vz", "m/s"),
    ("qw", "-"), ("qx", "-"), ("qy", "-"), ("qz", "-"),
    ("wx_body", "deg/s"), ("wy_body", "deg/s"), ("wz_body", "deg/s"),
)  # fmt: skip


def write_estimates_csv(
    path: str | Path, series: EstimateSeries, frame: TelemetryFrame, comment: str = ""
) -> Path:
    """Write ``series`` as an estimates CSV (module docstring); return the path."""
    path = Path(path)
    names = [f"{q} [{u}]" for q, u in _WRITTEN]
    data = [
        series.t[:, None],
        series.position,
        series.velocity,
        series.quaternion,
        np.degrees(series.body_rates),
    ]
    for attr, (cols, kind, to_si) in _SIGMAS.items():
        values = getattr(series, attr)
        if values is None:
            continue
        unit = {"length": "m", "speed": "m/s", "angle": "deg", "angular_rate": "deg/s"}[kind]
        names += [f"{c} [{unit}]" for c in cols]
        data.append(values / to_si)
    table = np.hstack(data)
    lines = ["# airdropsim telemetry estimates (docs/telemetry.md)"]
    if comment:
        lines.append(f"# {comment}")
    lines.append(
        "# frames: position and velocity in the ground frame (x along track, y up, z right); "
        "q ground to body (scalar first); rates in body axes (x nose, y top, z right wing)"
    )
    lines.append(f"# track: {frame.track_heading!r}")
    if frame.origin is not None:
        lat, lon, alt = frame.origin
        lines.append(f"# origin: latitude={lat!r}, longitude={lon!r}, altitude={alt!r}")
    header = "\n".join(lines) + "\n" + ",".join(names)
    np.savetxt(path, table, delimiter=",", header=header, comments="", fmt="%.17g")
    return path


def _pick(table, source: str, what: str) -> tuple[str, ...]:
    for names in _GROUPS[what]:
        if table.has(*names):
            return names
        found = [n for n in names if n in table.columns]
        if found:
            missing = [n for n in names if n not in table.columns]
            raise TelemetryError(
                f"{source}: {what}: column(s) {', '.join(missing)} missing (has {', '.join(found)})"
            )
    options = " or ".join(", ".join(g) for g in _GROUPS[what])
    raise TelemetryError(f"{source}: missing {what} columns: need {options}")


def _frame_directives(table, frame: TelemetryFrame, source: str) -> tuple[float, tuple | None]:
    psi = frame.track_heading
    if table.directives["track"]:
        file_psi = parse_number(table.directives["track"][-1], "angle", f"{source}: '# track:'")
        if abs(((file_psi - psi) + 180.0) % 360.0 - 180.0) > 1e-9:
            raise TelemetryError(
                f"{source}: '# track: {file_psi:g}' differs from the scenario's "
                f"deployment.track_heading {psi:g} deg (the ground frames differ)"
            )
    origin = frame.origin
    if table.directives["origin"]:
        items = parse_assignments(table.directives["origin"][-1], f"{source}: '# origin:'")
        try:
            file_origin = tuple(
                parse_number(items[k], kind, f"{source}: '# origin: {k}'")
                for k, kind in (
                    ("latitude", "angle"),
                    ("longitude", "angle"),
                    ("altitude", "length"),
                )
            )
        except KeyError as err:
            raise TelemetryError(
                f"{source}: '# origin:' needs latitude=, longitude=, altitude= (missing {err})"
            ) from None
        check_geodetic(*file_origin[:2], f"{source}: '# origin:'", ("latitude", "longitude"))
        if origin is None:
            origin = file_origin
    return psi, origin


def read_estimates_csv(path: str | Path, frame: TelemetryFrame | None = None) -> EstimateSeries:
    """Read an estimates CSV into a time-ordered series (module docstring for the columns).

    ``frame`` (default: track heading 0, no site) orients north-referenced and geodetic
    columns; a ``# track:`` line that disagrees with it is an error.

    Raises
    ------
    TelemetryError
        The one-line reason the file cannot be used.
    """
    frame = TelemetryFrame() if frame is None else frame
    try:
        table = read_annotated_csv(path, ESTIMATE_QUANTITIES, _ALIASES, ("origin", "track"))
        src = str(table.path)
        psi, origin = _frame_directives(table, frame, src)
    except ReferenceDataError as err:
        raise TelemetryError(str(err)) from None
    cols, lines = table.columns, table.lines
    if "t" not in cols:
        raise TelemetryError(
            f"{src}: missing time column 't' (map one with '# column: t = NAME [s]')"
        )
    if len(lines) == 0:
        raise TelemetryError(f"{src}: no estimate rows")
    t = cols["t"]
    step = np.diff(t)
    if np.any(step <= 0):
        i = int(np.flatnonzero(step <= 0)[0]) + 1
        what = "repeats" if step[i - 1] == 0 else "goes backwards from"
        raise TelemetryError(
            f"{src}: line {lines[i]}: time t = {t[i]:.6g} s {what} {t[i - 1]:.6g} s "
            "(estimates must be in increasing time)"
        )

    def stack(names):
        return np.column_stack([cols[n] for n in names])

    pos_names = _pick(table, src, "position")
    if pos_names[0] == "x":
        pos = stack(pos_names)
    else:
        if origin is None:
            raise TelemetryError(
                f"{src}: geodetic positions need a geodetic [site] in the scenario or an "
                "'# origin:' line"
            )
        geo = stack(pos_names).T
        check_geodetic(geo[0], geo[1], src, (pos_names[0], pos_names[1]), lines=lines)
        pos = np.column_stack(frames.geodetic_to_ground(*geo, origin, psi))
    vel_names = _pick(table, src, "velocity")
    vel = stack(vel_names)
    if vel_names[0] == "v_north":
        vel = np.column_stack(frames.ned_to_ground(*vel.T, psi))
    att_names = _pick(table, src, "attitude")
    att = stack(att_names)
    if att_names[0] == "q_ned_w":
        att = frames.quat_ground_from_ned(att, psi)
    elif att_names[0] == "roll_ned":
        att = frames.quat_ground_from_ned(frames.quat_from_euler_ned(*np.radians(att).T), psi)
    elif att_names[0] == "pitch":
        att = np.array([quat_from_pitch_yaw_roll(*a) for a in np.radians(att)])
    rate_names = _pick(table, src, "body rates")
    rates = np.radians(stack(rate_names))
    if rate_names[0] == "p_frd":
        rates = frames.rates_frd_to_body(rates)
    sig = {}
    for attr, (names, _, to_si) in _SIGMAS.items():
        sig[attr] = stack(names) * to_si if table.has(*names) else None
    att, norms, bad = unit_quaternions(att)
    if bad is not None:
        raise TelemetryError(f"{src}: line {lines[bad]}: quaternion norm {norms[bad]:.6g} is not 1")
    for attr, values in sig.items():
        if values is not None and np.any(values < 0):
            i = int(np.flatnonzero(np.any(values < 0, axis=1))[0])
            raise TelemetryError(f"{src}: line {lines[i]}: {attr} is negative")
    return EstimateSeries(t, pos, vel, att, rates, **sig, source=src)
