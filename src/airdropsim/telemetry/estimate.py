"""The state estimate a flight controller reports, and a time-ordered series of them.

Plain data in the simulation's frames (``physics/frames.py``): the ground frame for
position and velocity, the ground-to-body unit quaternion of ``physics/rotation.py`` for
the attitude and the model's body axes (x nose, y top, z right wing) for the body rates,
in SI units (rad/s).  The 1-sigma uncertainties are optional: ``None`` when the source does
not report them.  The readers (``csv_io``, ``tlog_io``, ``ulog_io``, ``live``) convert
whatever the source uses (NED, geodetic, FRD, Euler angles, deg/s) into these.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

import numpy as np

from airdropsim.physics.rotation import dcm_to_pitch_yaw_roll, quat_to_dcm_many

__all__ = [
    "QUATERNION_NORM_TOLERANCE",
    "SIGMA_NAMES",
    "Estimate",
    "EstimateSeries",
    "TelemetryError",
    "TelemetryFrame",
    "check_geodetic",
    "unit_quaternions",
]

#: Names of the optional 1-sigma uncertainties: position and velocity in ground axes (m,
#: m/s), attitude as a small rotation about the ground axes (rad), rates in body axes
#: (rad/s).
SIGMA_NAMES = ("position_sigma", "velocity_sigma", "attitude_sigma", "rate_sigma")

#: A quaternion whose norm is further than this from 1 is refused; one within it is
#: scaled to unit norm.
QUATERNION_NORM_TOLERANCE = 1e-3


class TelemetryError(ValueError):
    """Unusable telemetry input; the message is one line naming the source and the rule."""


@dataclass(frozen=True)
class TelemetryFrame:
    """How north-referenced and geodetic telemetry maps onto the ground frame.

    Attributes
    ----------
    track_heading : float
        Ground ``+x`` clockwise from true north, deg (``deployment.track_heading``).
    origin : tuple of float or None
        Geodetic origin of the ground frame (latitude, longitude in deg, altitude in m):
        the ``[site]`` when ``site.geodetic``; ``None`` when the scenario has no site.
    """

    track_heading: float = 0.0
    origin: tuple[float, float, float] | None = None

    @classmethod
    def from_scenario(cls, scenario) -> TelemetryFrame:
        """The frame of a :class:`~airdropsim.scenario.schema.Scenario`."""
        site = scenario.site
        origin = (site.latitude, site.longitude, site.altitude) if site.geodetic else None
        return cls(float(scenario.deployment.track_heading), origin)


def unit_quaternions(q: np.ndarray) -> tuple[np.ndarray, np.ndarray, int | None]:
    """Rows of ``q`` (n, 4) scaled to unit norm, their norms, and the first row whose norm
    is further than :data:`QUATERNION_NORM_TOLERANCE` from 1 (None: every row is within;
    the reader names that row in its own words)."""
    norms = np.linalg.norm(q, axis=1)
    bad = np.flatnonzero(np.abs(norms - 1.0) > QUATERNION_NORM_TOLERANCE)
    with np.errstate(divide="ignore", invalid="ignore"):  # a zero row is the bad one
        unit = q / norms[:, None]
    return unit, norms, (int(bad[0]) if bad.size else None)


def check_geodetic(lat, lon, source: str, names: tuple[str, str], t=None, lines=None) -> None:
    """Refuse a latitude outside [-90, 90] deg or a longitude outside [-180, 180] deg
    (a damaged field, or INT32_MAX, MAVLink's 'unknown'), which the geodetic conversion
    would turn into a position thousands of kilometres away, and a non-finite one;
    ``names``: the two fields' names in the source; for the message, the rows' file
    ``lines`` (a text file's) or else their times ``t`` (s)."""
    for values, name, bound in ((lat, names[0], 90.0), (lon, names[1], 180.0)):
        a = np.atleast_1d(np.asarray(values, dtype=float))
        bad = np.flatnonzero(~(np.abs(a) <= bound))
        if bad.size:
            i = int(bad[0])
            at = "" if t is None else f" at t = {float(np.atleast_1d(t)[i]):.6g} s"
            if lines is not None:
                at = f" on line {int(np.atleast_1d(lines)[i])}"
            rule = f"is outside -{bound:g}..{bound:g}" if np.isfinite(a[i]) else "is not finite"
            raise TelemetryError(f"{source}: {name} = {a[i]:.7g} deg{at} {rule}")


def _vector(name: str, value, size: int, t: float) -> np.ndarray:
    a = np.asarray(value, dtype=float).reshape(-1)
    if a.size != size:
        raise TelemetryError(f"estimate at t = {t:.6g} s: {name} needs {size} values, got {a.size}")
    if not np.all(np.isfinite(a)):
        raise TelemetryError(f"estimate at t = {t:.6g} s: {name} is not finite")
    return a


@dataclass(frozen=True)
class Estimate:
    """One state estimate.

    Attributes
    ----------
    t : float
        Time, s (the source's clock: simulation time for simulated telemetry, time since
        boot for a flight controller).
    position : ndarray (3,)
        UAV position in the ground frame, m (``y`` = height above the origin).
    velocity : ndarray (3,)
        UAV velocity over ground, ground axes, m/s.
    quaternion : ndarray (4,)
        Ground-to-body unit quaternion, scalar first (``physics/rotation.py``).
    body_rates : ndarray (3,)
        UAV angular velocity in its body axes (x nose, y top, z right wing), rad/s.
    position_sigma, velocity_sigma, attitude_sigma, rate_sigma : ndarray (3,) or None
        1-sigma uncertainties (see :data:`SIGMA_NAMES`), when known.

    Raises
    ------
    TelemetryError
        A non-finite value, a wrong length, a quaternion whose norm is not 1 (within
        :data:`QUATERNION_NORM_TOLERANCE`; it is then renormalised exactly), a negative
        uncertainty.
    """

    t: float
    position: np.ndarray
    velocity: np.ndarray
    quaternion: np.ndarray
    body_rates: np.ndarray
    position_sigma: np.ndarray | None = None
    velocity_sigma: np.ndarray | None = None
    attitude_sigma: np.ndarray | None = None
    rate_sigma: np.ndarray | None = None

    def __post_init__(self) -> None:
        t = float(self.t)
        if not math.isfinite(t):
            raise TelemetryError("estimate: time is not finite")
        object.__setattr__(self, "t", t)
        for name in ("position", "velocity", "body_rates"):
            object.__setattr__(self, name, _vector(name, getattr(self, name), 3, t))
        q = _vector("quaternion", self.quaternion, 4, t)
        norm = float(np.linalg.norm(q))
        if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
            raise TelemetryError(f"estimate at t = {t:.6g} s: quaternion norm {norm:.6g} is not 1")
        object.__setattr__(self, "quaternion", q / norm)
        for name in SIGMA_NAMES:
            value = getattr(self, name)
            if value is None:
                continue
            s = _vector(name, value, 3, t)
            if np.any(s < 0):
                raise TelemetryError(f"estimate at t = {t:.6g} s: {name} is negative")
            object.__setattr__(self, name, s)

    @property
    def dcm(self) -> np.ndarray:
        """Direction cosines (3, 3): columns are the body axes in ground axes."""
        return quat_to_dcm_many(self.quaternion[None, :])[0]

    @property
    def pitch_yaw_roll(self) -> tuple[float, float, float]:
        """The output chart's pitch, yaw, roll, rad (``trajectory.csv``'s angles)."""
        p, y, r = dcm_to_pitch_yaw_roll(self.dcm)
        return float(p), float(y), float(r)


@dataclass
class EstimateSeries:
    """A time-ordered series of estimates as arrays (n rows); iterates as :class:`Estimate`.

    The arrays have the meanings and units of :class:`Estimate`'s attributes; a sigma
    array is ``None`` when no row has it.  ``source`` names where the series came from.

    Raises
    ------
    TelemetryError
        As :class:`Estimate` (a non-finite value, a quaternion whose norm is not 1, a
        negative uncertainty), naming the source and the row's time, and time not
        strictly increasing.
    """

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    quaternion: np.ndarray
    body_rates: np.ndarray
    position_sigma: np.ndarray | None = None
    velocity_sigma: np.ndarray | None = None
    attitude_sigma: np.ndarray | None = None
    rate_sigma: np.ndarray | None = None
    source: str = "<memory>"
    notes: list[str] = field(default_factory=list)
    #: What the reader left out and the user should hear about (one line each), e.g. the
    #: record a log ends inside; the CLI prints them as warnings.
    warnings: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.t = np.asarray(self.t, dtype=float).reshape(-1)
        n = self.t.size
        for name, width in (("position", 3), ("velocity", 3), ("quaternion", 4), ("body_rates", 3)):
            setattr(self, name, np.asarray(getattr(self, name), dtype=float).reshape(n, width))
        for name in SIGMA_NAMES:
            if getattr(self, name) is not None:
                setattr(self, name, np.asarray(getattr(self, name), dtype=float).reshape(n, 3))
        self._check_values()
        if n > 1 and np.any(np.diff(self.t) <= 0):
            i = int(np.flatnonzero(np.diff(self.t) <= 0)[0]) + 1
            raise TelemetryError(
                f"{self.source}: estimate {i}: time t = {self.t[i]:.6g} s does not follow "
                f"{self.t[i - 1]:.6g} s (a series is strictly increasing in time)"
            )

    def _check_values(self) -> None:
        """The checks of :class:`Estimate` on the arrays (a reader's more specific error,
        naming its line or field, comes first; this is the net under every series)."""
        if not np.all(np.isfinite(self.t)):
            raise TelemetryError(f"{self.source}: a time is not finite")
        for name in ("position", "velocity", "quaternion", "body_rates", *SIGMA_NAMES):
            values = getattr(self, name)
            if values is None:
                continue
            bad = ~np.all(np.isfinite(values), axis=1)
            rule = "is not finite"
            if not np.any(bad) and name in SIGMA_NAMES:
                bad, rule = np.any(values < 0, axis=1), "is negative (a 1-sigma uncertainty)"
            if not np.any(bad) and name == "quaternion":
                first = unit_quaternions(values)[2]  # the readers' rule, one place
                bad = np.zeros(len(values), dtype=bool)
                if first is not None:
                    bad[first] = True
                rule = "has a norm that is not 1"
            if np.any(bad):
                i = int(np.flatnonzero(bad)[0])
                raise TelemetryError(
                    f"{self.source}: estimate at t = {self.t[i]:.6g} s: {name} {rule}"
                )

    def __len__(self) -> int:
        return int(self.t.size)

    def __getitem__(self, i: int) -> Estimate:
        sig = {n: (None if getattr(self, n) is None else getattr(self, n)[i]) for n in SIGMA_NAMES}
        return Estimate(
            self.t[i],
            self.position[i],
            self.velocity[i],
            self.quaternion[i],
            self.body_rates[i],
            **sig,
        )

    def __iter__(self) -> Iterator[Estimate]:
        return (self[i] for i in range(len(self)))

    @classmethod
    def from_estimates(
        cls, estimates: Sequence[Estimate], source: str = "<memory>"
    ) -> EstimateSeries:
        """Stack estimates (time-ordered) into a series."""
        if not estimates:
            raise TelemetryError(f"{source}: no estimate")
        sig = {}
        for n in SIGMA_NAMES:  # a sigma missing on any row is missing for the series
            values = [getattr(e, n) for e in estimates]
            sig[n] = None if any(v is None for v in values) else np.array(values)
        return cls(
            np.array([e.t for e in estimates]),
            np.array([e.position for e in estimates]),
            np.array([e.velocity for e in estimates]),
            np.array([e.quaternion for e in estimates]),
            np.array([e.body_rates for e in estimates]),
            **sig,
            source=source,
        )

    def select(self, mask) -> EstimateSeries:
        """The rows where ``mask`` is true (or the given indices), as a new series."""
        pick = {
            n: getattr(self, n)[mask]
            for n in ("t", "position", "velocity", "quaternion", "body_rates")
        }
        sig = {
            n: (None if getattr(self, n) is None else getattr(self, n)[mask]) for n in SIGMA_NAMES
        }
        return EstimateSeries(**pick, **sig, source=self.source, notes=list(self.notes))
