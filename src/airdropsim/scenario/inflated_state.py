"""The inflated-state hand-off: an externally computed state to start the descent from.

:func:`load_inflated_state` reads an externally computed inflated state (the paper's
LS-DYNA-to-descent hand-off) from JSON or CSV into plain numbers; every error is one
line naming the file and the field (a :class:`~airdropsim.scenario.errors.ScenarioError`).
The file format is described in ``docs/mission.md``.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from airdropsim.scenario.errors import ScenarioError

__all__ = [
    "ANGULAR_RATE_MAX",
    "INFLATED_STATE_CSV_COLUMNS",
    "SPEED_MAX",
    "InflatedState",
    "load_inflated_state",
]


#: Columns of an inflated-state CSV (angles in deg, rates in deg/s; units as the JSON).
INFLATED_STATE_CSV_COLUMNS = (
    ("t",),
    ("uav_x", "uav_y", "uav_z"),
    ("uav_vx", "uav_vy", "uav_vz"),
    ("uav_pitch", "uav_yaw", "uav_roll"),
    ("uav_wx", "uav_wy", "uav_wz"),
)
_CSV_OPTIONAL = {
    "chute_position": ("chute_x", "chute_y", "chute_z"),
    "chute_angular_rate": ("chute_wx", "chute_wy", "chute_wz"),
    "bearing": ("bearing_angle", "bearing_rate"),
    "modal_q": tuple(f"q{i}" for i in range(1, 7)),
    "modal_qdot": tuple(f"qd{i}" for i in range(1, 7)),
}


#: Largest speed of a handed-over state, m/s: the UAV's velocity and each modal rate.
#: 340 m/s is the speed of sound at sea level (ISA, 15 degC): more than twice the fastest
#: deployment the scenario accepts (``deployment.horizontal_speed`` up to 150 m/s; a
#: tube-launched UAV deploys at 30-50 m/s) and the edge of the incompressible aerodynamics
#: every model uses, yet far below a typo's 1e6 m/s.
SPEED_MAX = 340.0
#: Largest angular rate of a handed-over state, deg/s (UAV, canopy and bearing): 3600
#: deg/s, ten revolutions a second, is several times the spin of a UAV leaving its tube or
#: tumbling under a canopy (the stabilisation criterion's rate limit is at most 1000 deg/s)
#: and far below an absurd 1e7 deg/s.
ANGULAR_RATE_MAX = 3600.0


@dataclass(frozen=True)
class InflatedState:
    """An externally computed state of the inflated system (ground frame, SI, degrees).

    Attributes
    ----------
    t : float
        Time of the state since ejection, s.
    uav_position, uav_velocity : numpy.ndarray
        UAV mass centre in the ground frame (x track, y up, z cross track), m and m/s.
    uav_attitude : numpy.ndarray
        ``(pitch, yaw, roll)`` of the UAV in the output chart (docs/model.md section 13),
        deg.
    uav_angular_rate : numpy.ndarray
        UAV angular velocity in UAV body axes, deg/s.
    chute_position : numpy.ndarray or None
        Canopy centre in the ground frame, m (None: trailing in line behind the UAV).
    chute_angular_rate : numpy.ndarray or None
        Canopy angular velocity in ground axes, deg/s (None: no rate relative to the
        bearing).
    bearing_angle, bearing_rate : float
        Swivel angle (deg) and rate (deg/s) relative to the UAV.
    modal_q, modal_qdot : numpy.ndarray or None
        Canopy modal displacements (m) and rates (m/s); None: static equilibrium / 0.
    source : str
        The file it was read from.
    """

    t: float
    uav_position: np.ndarray
    uav_velocity: np.ndarray
    uav_attitude: np.ndarray
    uav_angular_rate: np.ndarray
    chute_position: np.ndarray | None = None
    chute_angular_rate: np.ndarray | None = None
    bearing_angle: float = 0.0
    bearing_rate: float = 0.0
    modal_q: np.ndarray | None = None
    modal_qdot: np.ndarray | None = None
    source: str = ""


def _error(path: Path, message: str) -> Exception:
    return ScenarioError(f"{path}: {message}")


def _vector(path: Path, name: str, value: Any, length: int) -> np.ndarray:
    if not isinstance(value, list | tuple) or len(value) != length:
        raise _error(path, f"{name}: expected a list of {length} numbers")
    out = []
    for i, v in enumerate(value):
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise _error(path, f"{name}[{i}]: expected a number, got {v!r}")
        out.append(_finite(path, f"{name}[{i}]", v))
    return np.array(out)


def _finite(path: Path, name: str, value: int | float) -> float:
    """``value`` as a finite float (an integer too large for a float is not finite)."""
    try:
        v = float(value)
    except OverflowError:
        v = math.inf
    if not math.isfinite(v):
        raise _error(path, f"{name}: must be a finite number")
    return v


def _number(path: Path, name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise _error(path, f"{name}: expected a number, got {value!r}")
    return _finite(path, name, value)


def _table(path: Path, data: dict, name: str, required: bool) -> dict:
    value = data.get(name)
    if value is None:
        if required:
            raise _error(path, f"missing table {name!r}")
        return {}
    if not isinstance(value, dict):
        raise _error(path, f"{name}: expected a table (JSON object)")
    return value


def _check_keys(path: Path, where: str, table: dict, allowed: set[str]) -> None:
    for key in table:
        if key not in allowed:
            raise _error(
                path, f"{where}.{key}: unknown key (allowed: {', '.join(sorted(allowed))})"
            )


def _no_duplicates(path: Path):
    """``object_pairs_hook`` of :func:`json.loads`: an object giving a key twice is
    refused (plain JSON keeps the last silently)."""

    def hook(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for key, value in pairs:
            if key in out:
                raise _error(path, f"{key}: duplicate key (each key may be given once)")
            out[key] = value
        return out

    return hook


def _from_json(path: Path, text: str) -> InflatedState:
    try:
        data = json.loads(text, object_pairs_hook=_no_duplicates(path))
    except json.JSONDecodeError as err:
        raise _error(path, f"malformed JSON: {err.msg} (line {err.lineno})") from None
    if not isinstance(data, dict):
        raise _error(path, "expected a JSON object at the top level")
    _check_keys(path, "state", data, {"t", "uav", "chute", "bearing", "modes", "comment"})
    uav = _table(path, data, "uav", True)
    _check_keys(path, "uav", uav, {"position", "velocity", "attitude", "angular_rate"})
    for key in ("position", "velocity", "attitude", "angular_rate"):
        if key not in uav:
            raise _error(path, f"uav.{key}: missing")
    chute = _table(path, data, "chute", False)
    _check_keys(path, "chute", chute, {"position", "angular_rate"})
    bearing = _table(path, data, "bearing", False)
    _check_keys(path, "bearing", bearing, {"angle", "rate"})
    modes = _table(path, data, "modes", False)
    _check_keys(path, "modes", modes, {"q", "qdot"})
    state = InflatedState(
        t=_number(path, "t", data.get("t", 0.0)),
        uav_position=_vector(path, "uav.position", uav["position"], 3),
        uav_velocity=_vector(path, "uav.velocity", uav["velocity"], 3),
        uav_attitude=_vector(path, "uav.attitude", uav["attitude"], 3),
        uav_angular_rate=_vector(path, "uav.angular_rate", uav["angular_rate"], 3),
        chute_position=(
            _vector(path, "chute.position", chute["position"], 3) if "position" in chute else None
        ),
        chute_angular_rate=(
            _vector(path, "chute.angular_rate", chute["angular_rate"], 3)
            if "angular_rate" in chute
            else None
        ),
        bearing_angle=_number(path, "bearing.angle", bearing.get("angle", 0.0)),
        bearing_rate=_number(path, "bearing.rate", bearing.get("rate", 0.0)),
        modal_q=_vector(path, "modes.q", modes["q"], 6) if "q" in modes else None,
        modal_qdot=_vector(path, "modes.qdot", modes["qdot"], 6) if "qdot" in modes else None,
        source=str(path),
    )
    _check_physical(path, state, _JSON_FIELDS)
    return state


def _from_csv(path: Path, text: str) -> InflatedState:
    reader = csv.reader(text.splitlines())
    rows: list[tuple[int, list[str]]] = []  # (file line, cells)
    for r in reader:
        if r and not r[0].lstrip().startswith("#"):
            rows.append((reader.line_num, r))
    if len(rows) < 2:
        raise _error(path, "expected a header row and at least one data row")
    header = [h.strip() for h in rows[0][1]]
    if len(set(header)) != len(header):
        raise _error(path, "duplicate column names in the header")
    known = {c for group in INFLATED_STATE_CSV_COLUMNS for c in group}
    known |= {c for group in _CSV_OPTIONAL.values() for c in group}
    for h in header:
        if h not in known:
            raise _error(path, f"column {h!r}: unknown (see docs/mission.md)")
    # every row of a time history is checked (field count, numbers, time order); the
    # last is the hand-off
    values: dict[str, float] = {}
    previous_t: float | None = None
    for line_no, row in rows[1:]:
        if len(row) != len(header):
            raise _error(path, f"line {line_no}: {len(row)} values for {len(header)} columns")
        values = {}
        for h, raw in zip(header, row, strict=True):
            try:
                v = float(raw)
            except ValueError:
                raise _error(path, f"line {line_no}, column {h!r}: not a number: {raw!r}") from None
            if not math.isfinite(v):
                raise _error(path, f"line {line_no}, column {h!r}: must be a finite number")
            values[h] = v
        t = values.get("t")
        if t is not None and previous_t is not None and not t > previous_t:
            raise _error(
                path,
                f"line {line_no}, column 't': time {t:g} s after {previous_t:g} s "
                "(the rows of a time history must have increasing times)",
            )
        previous_t = t
    line_no = rows[-1][0]

    def group(names: tuple[str, ...], required: bool) -> np.ndarray | None:
        present = [n in values for n in names]
        if not any(present):
            if required:
                raise _error(path, f"missing column {names[0]!r}")
            return None
        if not all(present):
            missing = names[present.index(False)]
            raise _error(path, f"missing column {missing!r} (the group {', '.join(names)})")
        return np.array([values[n] for n in names])

    req = [group(g, True) for g in INFLATED_STATE_CSV_COLUMNS]
    opt = {k: group(g, False) for k, g in _CSV_OPTIONAL.items()}
    bearing = opt["bearing"]
    state = InflatedState(
        t=float(req[0][0]),
        uav_position=req[1],
        uav_velocity=req[2],
        uav_attitude=req[3],
        uav_angular_rate=req[4],
        chute_position=opt["chute_position"],
        chute_angular_rate=opt["chute_angular_rate"],
        bearing_angle=0.0 if bearing is None else float(bearing[0]),
        bearing_rate=0.0 if bearing is None else float(bearing[1]),
        modal_q=opt["modal_q"],
        modal_qdot=opt["modal_qdot"],
        source=str(path),
    )
    fields = {k: f"line {line_no}, {v}" for k, v in _CSV_FIELDS.items()}
    _check_physical(path, state, fields)
    return state


#: How the physical checks name the fields of a JSON file and of a CSV file.
_JSON_FIELDS = {
    "height": "uav.position[1]",
    "chute_height": "chute.position[1]",
    "velocity": "uav.velocity",
    "angular_rate": "uav.angular_rate",
    "chute_angular_rate": "chute.angular_rate",
    "bearing_rate": "bearing.rate",
    "modal_qdot": "modes.qdot[{i}]",
}
_CSV_FIELDS = {
    "height": "column 'uav_y'",
    "chute_height": "column 'chute_y'",
    "velocity": "columns 'uav_vx', 'uav_vy', 'uav_vz'",
    "angular_rate": "columns 'uav_wx', 'uav_wy', 'uav_wz'",
    "chute_angular_rate": "columns 'chute_wx', 'chute_wy', 'chute_wz'",
    "bearing_rate": "column 'bearing_rate'",
    "modal_qdot": "column 'qd{n}'",
}


def _check_physical(path: Path, state: InflatedState, fields: dict[str, str]) -> None:
    """Refuse a state no UAV under a canopy can be in, naming the field: the UAV or the
    canopy below the ground (height ``y`` < 0 in the ground frame, whose ``y = 0`` is the
    ground), a speed above :data:`SPEED_MAX` (the UAV's velocity, a modal rate) or an
    angular rate above :data:`ANGULAR_RATE_MAX` (UAV, canopy, bearing)."""
    if state.uav_position[1] < 0:
        raise _error(
            path,
            f"{fields['height']}: height {state.uav_position[1]:g} m is below the ground "
            "(y = 0; must be >= 0)",
        )
    if state.chute_position is not None and state.chute_position[1] < 0:
        raise _error(
            path,
            f"{fields['chute_height']}: canopy height {state.chute_position[1]:g} m is below "
            "the ground (y = 0; must be >= 0)",
        )
    speed = float(np.linalg.norm(state.uav_velocity))
    if not speed <= SPEED_MAX:
        raise _error(
            path,
            f"{fields['velocity']}: speed {speed:g} m/s is above {SPEED_MAX:g} m/s (the speed "
            "of sound at sea level: no UAV under a canopy is that fast)",
        )
    for key, rate in (
        ("angular_rate", state.uav_angular_rate),
        ("chute_angular_rate", state.chute_angular_rate),
        ("bearing_rate", [state.bearing_rate]),
    ):
        if rate is None:
            continue
        magnitude = float(np.linalg.norm(rate))
        if not magnitude <= ANGULAR_RATE_MAX:
            raise _error(
                path,
                f"{fields[key]}: angular rate {magnitude:g} deg/s is above "
                f"{ANGULAR_RATE_MAX:g} deg/s (ten revolutions a second)",
            )
    if state.modal_qdot is not None:
        for i, qd in enumerate(state.modal_qdot):
            if not abs(qd) <= SPEED_MAX:
                name = fields["modal_qdot"].format(i=i, n=i + 1)
                raise _error(
                    path,
                    f"{name}: modal rate {qd:g} m/s is above {SPEED_MAX:g} m/s in magnitude",
                )


def load_inflated_state(path: str | Path) -> InflatedState:
    """Read an externally computed inflated state from a JSON or CSV file.

    Parameters
    ----------
    path : str or pathlib.Path
        ``.json``: an object ``{"t", "uav": {"position", "velocity", "attitude",
        "angular_rate"}, "chute": {"position", "angular_rate"}, "bearing": {"angle",
        "rate"}, "modes": {"q", "qdot"}}`` (only ``uav`` is required).  ``.csv``: a
        header row with the columns of :data:`INFLATED_STATE_CSV_COLUMNS` (required) and
        ``chute_x..z``, ``chute_wx..wz``, ``bearing_angle, bearing_rate``, ``q1..q6``,
        ``qd1..qd6`` (optional groups); with several data rows the last is the hand-off,
        and every row must have one value per column, numbers only, at increasing times.
        Units: m, m/s, deg (``pitch, yaw, roll`` of the output chart), deg/s (UAV rates
        in body axes, canopy rates in ground axes).

    Returns
    -------
    InflatedState

    Raises
    ------
    airdropsim.scenario.errors.ScenarioError
        One line naming the file and the field (and the line of a CSV), for a missing
        file, a malformed file, a key given twice in a JSON object, a missing or unknown
        field, a wrong length, a non-finite number, a CSV row with the wrong number of
        values or a time not after the previous row's, or a physically impossible state:

        * the UAV (``uav.position[1]``, ``uav_y``) or the canopy below the ground
          (``y < 0``; ``y = 0`` is the ground of the ground frame);
        * a UAV speed above :data:`SPEED_MAX` = 340 m/s, the speed of sound at sea level:
          more than twice the fastest deployment the scenario accepts (150 m/s; a
          tube-launched UAV deploys at 30-50 m/s) and the limit of the incompressible
          aerodynamics of every model, so no state under a canopy is faster, while a
          typo (1e6 m/s) is far above it; the same bound holds for each modal rate;
        * an angular rate (UAV, canopy, bearing) above :data:`ANGULAR_RATE_MAX` = 3600
          deg/s, ten revolutions a second.
    """
    p = Path(path)
    if not p.exists():
        raise _error(p, "inflated-state file not found")
    if p.is_dir():
        raise _error(p, "is a directory, expected a JSON or CSV file")
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise _error(p, f"cannot read ({err.__class__.__name__})") from None
    suffix = p.suffix.lower()
    if suffix == ".json":
        return _from_json(p, text)
    if suffix == ".csv":
        return _from_csv(p, text)
    raise _error(p, f"unknown format {suffix or '(no suffix)'!r}: expected .json or .csv")
