"""The release and level-flight criteria, defined once, as data over one compiled kernel.

A *criterion* bounds one *signal* of the UAV's state (:data:`SIGNALS`: its pitch, ground
or air-relative velocity components, descent rate, height, flight-path angle, pitch
rate, time) from above or below, optionally as a magnitude about an offset:

    margin = bound - |s - offset|    (upper bound)      margin = |s - offset| - bound
                                                         (lower bound; no ``|..|``
                                                         without ``magnitude``)

The criterion holds where its margin is positive (strict) or non-negative.  A
*criteria set* is a packed row (:data:`SET`): the dwell and up to
:data:`MAX_CRITERIA` criterion rows (:data:`CRITERION`); :func:`margins` returns a
margin per criterion from a model state through the registry's compiled
``uav_motion`` (:func:`signals`), :func:`smallest_margin` the continuous watch's event
function, :func:`all_hold` the sampled watch's test.  The record detectors
(``analysis/release.py``, ``analysis/pullup.py``), the failure messages and the reports
read the same definitions (:data:`RELEASE_CRITERIA`, :data:`LEVEL_CRITERIA`).

The two sets of the house
    **release** (Guo et al. 2026, "Parachute jettison points selection"):
    ``|theta| < 5 deg`` (the UAV pitch from its steady hanging attitude),
    ``vx < 3 m/s`` (along track, signed), ``|vz| <= 1 m/s`` (cross track),
    ``10 <= descent_rate <= 20 m/s`` (split in its two sides so that a failure names the
    side that is missed); the speeds are ground speeds or relative to the air at the UAV
    (``release.velocity_frame``).
    **level flight** (``[flight.pullup]``): ``|gamma| < level_gamma`` (air-relative
    flight-path angle), ``|q| < level_rate`` (pitch rate), ``t >= t_engage`` (the pull-up
    law engaged).

Detection (``release.detection``: one option for every command)
    ``"continuous"`` (default): the criteria are watched on the integrator's dense
    output; the first time they all hold is located to ~1e-12 s (on the side where they
    hold), and they must then hold for the dwell without a break (a "criteria lost" event
    restarts the watch).  The result does not depend on the output grid.  The smallest
    margin is tested at the step ends (as ``solve_ivp`` tests its events) and, in a step
    longer than ``release.watch_interval`` (:data:`WATCH_INTERVAL`, 10 ms), at interior
    points no more than that apart: a window of holding that long or longer is seen
    whatever the step (docs/mission.md).
    ``"sampled"``: the criteria are tested at the output rows (``integrator.output_dt``),
    as on a sampled record: the first row from which they have held at every row for the
    dwell (the paper's reading of a trajectory; a release computer sampling at the
    output rate).

Adding a criterion: one :class:`Criterion` in its set's tuple and its bound in
``release_set``/``level_set`` (this file), its threshold in the scenario table, its line
in the docs.  A test can build a set of its own (:func:`pack_set`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np

from airdropsim.models import dispatch
from airdropsim.models import work as W
from airdropsim.physics.environment import wind_velocity_into
from airdropsim.physics.layout import Layout
from airdropsim.scenario.schema import WATCH_INTERVAL  # the default, s

__all__ = [
    "CRITERION",
    "Criterion",
    "DETECTIONS",
    "LEVEL_CRITERIA",
    "MAX_CRITERIA",
    "PARAMS_SIZE",
    "RELEASE_CRITERIA",
    "SET",
    "SIGNALS",
    "all_hold",
    "dwell_reached",
    "first_held",
    "level_set",
    "margins",
    "margins_of_signals",
    "pack_set",
    "release_set",
    "signals",
    "signals_of",
    "smallest_margin",
]

#: How a watch detects its criteria (module docstring); the first is the default.
DETECTIONS = ("continuous", "sampled")

# --- the signals a criterion may bound --------------------------------------------------
SIGNALS = Layout()
SG_TIME = SIGNALS.add("time")  # s
SG_HEIGHT = SIGNALS.add("height")  # m above ground
SG_PITCH = SIGNALS.add("pitch")  # deg, output chart
SG_VX = SIGNALS.add("vx")  # m/s, ground
SG_VY = SIGNALS.add("vy")
SG_VZ = SIGNALS.add("vz")
SG_DESCENT_RATE = SIGNALS.add("descent_rate")  # m/s, -vy
SG_VX_AIR = SIGNALS.add("vx_air")  # m/s, relative to the air at the UAV
SG_VY_AIR = SIGNALS.add("vy_air")
SG_VZ_AIR = SIGNALS.add("vz_air")
SG_DESCENT_RATE_AIR = SIGNALS.add("descent_rate_air")  # m/s, -vy_air
SG_AIRSPEED = SIGNALS.add("airspeed")  # m/s
SG_GAMMA = SIGNALS.add("gamma")  # deg, air-relative flight-path angle, up positive
SG_PITCH_RATE = SIGNALS.add("pitch_rate")  # deg/s, body z rate
SG_X = SIGNALS.add("x")  # m, along track (ground)
SG_Z = SIGNALS.add("z")  # m, cross track
N_SIGNALS = SIGNALS.size

# --- one criterion and a set of them, packed -------------------------------------------
CRITERION = Layout()
CR_SIGNAL = CRITERION.add("signal")  # index into SIGNALS
CR_OFFSET = CRITERION.add("offset")  # subtracted from the signal
CR_MAGNITUDE = CRITERION.add("magnitude")  # 1.0: bound |signal - offset|
CR_BOUND = CRITERION.add("bound")
CR_LOWER = CRITERION.add("lower")  # 1.0: a lower bound (holds above it)
CR_STRICT = CRITERION.add("strict")  # 1.0: the margin must be positive, not only >= 0
CRITERION_SIZE = CRITERION.size

MAX_CRITERIA = 8
if W.WORK.blocks["signals"][1] < N_SIGNALS or W.WORK.blocks["margins"][1] < MAX_CRITERIA:
    raise ImportError("models/work.py: the signals and margins blocks are too small")
SET = Layout()
ST_DWELL = SET.add("dwell")  # s
ST_COUNT = SET.add("count")
ST_INTERVAL = SET.add("interval")  # s: the continuous watch's test spacing inside a step
ST_CRITERIA = SET.add("criteria", MAX_CRITERIA * CRITERION_SIZE)
#: Width of a packed criteria set.
PARAMS_SIZE = SET.size

#: Relative round-off allowed when a sampled dwell is tested (``dwell = 0.3`` on a
#: 0.1 s grid takes three intervals, not four).
DWELL_RTOL = 1e-9


@dataclass(frozen=True)
class Criterion:
    """One criterion: what it bounds and how, and how a failure names it."""

    name: str
    signal: str
    unit: str
    lower: bool
    strict: bool
    magnitude: bool
    description: str


RELEASE_CRITERIA = (
    Criterion("pitch", "pitch", "deg", False, True, True, "|pitch - hanging pitch| < pitch_max"),
    Criterion("along_track_speed", "vx", "m/s", False, True, False, "vx < along_track_speed_max"),
    Criterion(
        "cross_track_speed", "vz", "m/s", False, False, True, "|vz| <= cross_track_speed_max"
    ),
    Criterion("descent_rate_min", "descent_rate", "m/s", True, False, False, "descent_rate >= min"),
    Criterion(
        "descent_rate_max", "descent_rate", "m/s", False, False, False, "descent_rate <= max"
    ),
)
LEVEL_CRITERIA = (
    Criterion("flight_path_angle", "gamma", "deg", False, True, True, "|gamma| < level_gamma"),
    Criterion("pitch_rate", "pitch_rate", "deg/s", False, True, True, "|q| < level_rate"),
    Criterion("control_engaged", "time", "s", True, False, False, "t >= t_engage"),
)


def pack_set(
    criteria: Sequence[Criterion],
    bounds: Sequence[float],
    offsets: Sequence[float] | None = None,
    dwell: float = 0.0,
    *,
    air: bool = False,
    interval: float = WATCH_INTERVAL,
) -> np.ndarray:
    """Pack a criteria set (:data:`SET`): each criterion with its bound and offset.

    ``air``: the velocity signals relative to the air at the UAV (``vx`` -> ``vx_air``...);
    ``interval``: the continuous watch's longest spacing of tests inside a step, s (0: at
    the step ends only).
    """
    if len(criteria) > MAX_CRITERIA:
        raise ValueError(f"a criteria set holds at most {MAX_CRITERIA} criteria")
    c = np.zeros(PARAMS_SIZE)
    c[ST_DWELL] = dwell
    c[ST_COUNT] = len(criteria)
    c[ST_INTERVAL] = interval
    offsets = [0.0] * len(criteria) if offsets is None else offsets
    for k, (cr, bound, offset) in enumerate(zip(criteria, bounds, offsets, strict=True)):
        name = cr.signal
        if air and f"{name}_air" in SIGNALS.blocks:
            name = f"{name}_air"
        row = ST_CRITERIA + k * CRITERION_SIZE
        c[row + CR_SIGNAL] = SIGNALS.index(name)
        c[row + CR_OFFSET] = offset
        c[row + CR_MAGNITUDE] = 1.0 if cr.magnitude else 0.0
        c[row + CR_BOUND] = bound
        c[row + CR_LOWER] = 1.0 if cr.lower else 0.0
        c[row + CR_STRICT] = 1.0 if cr.strict else 0.0
    return c


def release_set(
    pitch_max: float,
    hanging_pitch: float,
    along_track_speed_max: float,
    cross_track_speed_max: float,
    descent_rate_min: float,
    descent_rate_max: float,
    air_frame: bool,
    dwell: float,
    interval: float = WATCH_INTERVAL,
) -> np.ndarray:
    """The release criteria (:data:`RELEASE_CRITERIA`) packed with their thresholds."""
    bounds = (
        pitch_max,
        along_track_speed_max,
        cross_track_speed_max,
        descent_rate_min,
        descent_rate_max,
    )
    offsets = (hanging_pitch, 0.0, 0.0, 0.0, 0.0)
    return pack_set(RELEASE_CRITERIA, bounds, offsets, dwell, air=air_frame, interval=interval)


def level_set(
    level_gamma: float,
    level_rate: float,
    t_engage: float,
    dwell: float,
    interval: float = WATCH_INTERVAL,
):
    """The level-flight criteria (:data:`LEVEL_CRITERIA`) with their thresholds."""
    bounds = (level_gamma, level_rate, t_engage)
    return pack_set(LEVEL_CRITERIA, bounds, None, dwell, interval=interval)


def dwell_of(c: np.ndarray) -> float:
    """The dwell of a packed set, s."""
    return float(c[ST_DWELL])


# --- compiled kernels -------------------------------------------------------------------
@numba.njit(cache=True, nogil=True)
def signals(model_id, t, y, p, env, out, work):
    """Every signal of :data:`SIGNALS` at the state ``(t, y)`` of model ``model_id``
    (``work``: the scratch vector of ``models/work.py``)."""
    dcm = work[W.WK_MOTION_DCM : W.WK_MOTION_DCM + 9].reshape((3, 3))
    r = work[W.WK_MOTION_R : W.WK_MOTION_R + 3]
    v = work[W.WK_MOTION_V : W.WK_MOTION_V + 3]
    w = work[W.WK_MOTION_W : W.WK_MOTION_W + 3]
    dispatch.uav_motion(model_id, y, p, dcm, r, v, w)
    wind = work[W.WK_MOTION_WIND : W.WK_MOTION_WIND + 3]
    wind_velocity_into(env, t, r[1], wind)
    ax = v[0] - wind[0]
    ay = v[1] - wind[1]
    az = v[2] - wind[2]
    speed = math.sqrt(ax * ax + ay * ay + az * az)
    out[SG_TIME] = t
    out[SG_HEIGHT] = r[1]
    out[SG_PITCH] = math.degrees(math.atan2(dcm[1, 0], dcm[0, 0]))
    out[SG_VX] = v[0]
    out[SG_VY] = v[1]
    out[SG_VZ] = v[2]
    out[SG_DESCENT_RATE] = -v[1]
    out[SG_VX_AIR] = ax
    out[SG_VY_AIR] = ay
    out[SG_VZ_AIR] = az
    out[SG_DESCENT_RATE_AIR] = -ay
    out[SG_AIRSPEED] = speed
    out[SG_GAMMA] = math.degrees(math.asin(max(-1.0, min(1.0, ay / speed)))) if speed > 0.0 else 0.0
    out[SG_PITCH_RATE] = math.degrees(w[2])
    out[SG_X] = r[0]
    out[SG_Z] = r[2]


@numba.njit(cache=True, nogil=True)
def margins_of_signals(sig, c, out):
    """The margin of every criterion of the packed set ``c`` from the signals ``sig``."""
    for k in range(int(c[ST_COUNT])):
        row = ST_CRITERIA + k * CRITERION_SIZE
        v = sig[int(c[row + CR_SIGNAL])] - c[row + CR_OFFSET]
        if c[row + CR_MAGNITUDE] > 0.5:
            v = abs(v)
        if c[row + CR_LOWER] > 0.5:
            out[k] = v - c[row + CR_BOUND]
        else:
            out[k] = c[row + CR_BOUND] - v


@numba.njit(cache=True, nogil=True)
def margins(model_id, t, y, p, env, c, out, work):
    """The margin of every criterion of ``c`` at the state ``(t, y)``, into ``out``."""
    sig = work[W.WK_SIGNALS : W.WK_SIGNALS + N_SIGNALS]
    signals(model_id, t, y, p, env, sig, work)
    margins_of_signals(sig, c, out)


@numba.njit(cache=True, nogil=True)
def smallest_margin(model_id, t, y, p, env, c, work):
    """The smallest margin of the set ``c``: the continuous watch's event function."""
    out = work[W.WK_MARGINS : W.WK_MARGINS + MAX_CRITERIA]
    margins(model_id, t, y, p, env, c, out, work)
    m = out[0]
    for k in range(1, int(c[ST_COUNT])):
        m = min(m, out[k])
    return m


@numba.njit(cache=True, nogil=True)
def all_hold(c, m):
    """Whether every criterion of ``c`` holds for the margins ``m`` (strictness kept)."""
    for k in range(int(c[ST_COUNT])):
        if c[ST_CRITERIA + k * CRITERION_SIZE + CR_STRICT] > 0.5:
            if not m[k] > 0.0:
                return False
        elif not m[k] >= 0.0:
            return False
    return True


@numba.njit(cache=True, nogil=True)
def dwell_reached(t_start, t, dwell):
    """Whether a run of rows that hold from ``t_start`` has lasted ``dwell`` at ``t``."""
    tol = DWELL_RTOL * max(1.0, abs(t_start), dwell)
    return t >= t_start + dwell - tol


@numba.njit(cache=True, nogil=True)
def first_held(t, holds, dwell):
    """``(start, end)`` rows of the first run of ``holds`` lasting ``dwell``, or (-1, -1).

    The end is the release (or level) row: the first row at which the criteria have
    held at every row for the dwell (:func:`dwell_reached`).
    """
    start = -1
    for i in range(t.shape[0]):
        if not holds[i]:
            start = -1
            continue
        if start < 0:
            start = i
        if dwell_reached(t[start], t[i], dwell):
            return start, i
    return -1, -1


@numba.njit(cache=True, nogil=True)
def margins_of_rows(sig_rows, c, out):
    """Margins (n, k) of the set ``c`` for signal rows (n, ``N_SIGNALS``)."""
    m = np.empty(MAX_CRITERIA)
    for i in range(sig_rows.shape[0]):
        margins_of_signals(sig_rows[i], c, m)
        for k in range(int(c[ST_COUNT])):
            out[i, k] = m[k]


def signals_of(model_id: int, t: float, y: np.ndarray, p: np.ndarray, env) -> np.ndarray:
    """:func:`signals` of one state, as a new array (the Monte Carlo rows read it)."""
    out = np.empty(N_SIGNALS)
    y, p = np.ascontiguousarray(y), np.ascontiguousarray(p)
    signals(model_id, float(t), y, p, env, out, W.new_work())
    return out


def margins_of_record(columns: dict[str, np.ndarray], c: np.ndarray) -> np.ndarray:
    """Margins (n, k) of the set ``c`` on a record's columns named as :data:`SIGNALS`.

    A signal the set does not read may be missing from ``columns``.
    """
    n = len(next(iter(columns.values())))
    rows = np.zeros((n, N_SIGNALS))
    for name, (index, _) in SIGNALS.blocks.items():
        if name in columns:
            rows[:, index] = np.asarray(columns[name], dtype=float)
    out = np.empty((n, int(c[ST_COUNT])))
    margins_of_rows(rows, c, out)
    return out


def strictness(c: np.ndarray) -> np.ndarray:
    """Which criteria of the packed set ``c`` are strict."""
    k = int(c[ST_COUNT])
    return np.array([c[ST_CRITERIA + i * CRITERION_SIZE + CR_STRICT] > 0.5 for i in range(k)])
