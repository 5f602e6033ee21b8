"""A wind profile as plain data: heights above ground, winds toward east and north.

Every reader of ``[wind] profile`` returns a :class:`WindProfile`: levels of strictly
increasing height above ground (m), the wind components toward east ``u`` and toward
north ``v`` (m/s, the meteorological convention of reanalyses), optional temperature (K)
and pressure (Pa), and a one-line source.  The ground frame (``deployment.track_heading``)
and the compiled evaluator are applied later (``physics/wind_profile.py``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from airdropsim.scenario.errors import ScenarioError

__all__ = [
    "ECMWF_EARTH_RADIUS",
    "ECMWF_G0",
    "WindProfile",
    "geometric_height",
    "uv_from_speed_direction",
]

#: Gravitational acceleration of the ECMWF IFS, m/s^2: geopotential height = z / g0.
ECMWF_G0 = 9.80665
#: Earth radius of the IFS's spherical Earth, m (geometric from geopotential height).
ECMWF_EARTH_RADIUS = 6371229.0


def geometric_height(geopotential_height):
    """Geometric height above mean sea level from geopotential height, m.

    ``h = R H / (R - H)`` with the IFS's spherical Earth of radius ``R`` = 6 371 229 m
    (ECMWF, "ERA5: compute pressure and geopotential on model levels, geopotential height
    and geometric height", neglecting horizontal variations of gravity).  At 1 500 m the
    correction is 0.35 m, at 10 km 16 m.
    """
    h = np.asarray(geopotential_height, dtype=float)
    return ECMWF_EARTH_RADIUS * h / (ECMWF_EARTH_RADIUS - h)


def uv_from_speed_direction(speed, direction_from_deg):
    """Components toward east and north of a wind of ``speed`` from ``direction`` (deg).

    Meteorological direction: where the wind comes from, clockwise from true north
    (WMO-No. 8), so a wind from 270 (west) blows toward east, ``u > 0``.
    """
    d = np.radians(np.asarray(direction_from_deg, dtype=float))
    s = np.asarray(speed, dtype=float)
    return -s * np.sin(d), -s * np.cos(d)


#: The strongest horizontal wind a profile level may hold, m/s: above the strongest
#: upper-air winds measured (jet-stream cores of about 110 m/s), far below a unit or
#: file error (a profile of every format is refused above it).
MAX_PROFILE_WIND = 150.0


@dataclass(frozen=True)
class WindProfile:
    """Horizontal wind, and optionally temperature and pressure, against height.

    Attributes
    ----------
    height : ndarray
        Levels, m, strictly increasing: above ground (the first at or above 0) once
        loaded; a reader may return them above sea level (:meth:`above_ground`).
    u_east, v_north : ndarray
        Wind toward east and toward north, m/s.
    temperature : ndarray or None
        Static temperature, K (with ``pressure``, or neither).
    pressure : ndarray or None
        Static pressure, Pa.
    source : str
        One line: the file, its format and what was selected from it.
    """

    height: np.ndarray
    u_east: np.ndarray
    v_north: np.ndarray
    temperature: np.ndarray | None = None
    pressure: np.ndarray | None = None
    source: str = "<memory>"

    def __post_init__(self) -> None:
        n = np.asarray(self.height).shape
        arrays = {"height": self.height, "u_east": self.u_east, "v_north": self.v_north}
        if (self.temperature is None) != (self.pressure is None):
            raise ScenarioError(
                f"wind.profile: {self.source}: temperature and pressure go together "
                "(give both, for the density, or neither, for ISA)"
            )
        if self.temperature is not None:
            arrays.update(temperature=self.temperature, pressure=self.pressure)
        for name, a in arrays.items():
            a = np.asarray(a, dtype=float)
            if a.ndim != 1 or a.shape != n:
                raise ScenarioError(
                    f"wind.profile: {self.source}: {name} has shape {a.shape}, the heights {n}"
                )
            if not np.all(np.isfinite(a)):
                raise ScenarioError(
                    f"wind.profile: {self.source}: {name} is not finite at level "
                    f"{int(np.argmax(~np.isfinite(a)))}"
                )
            a = a.copy()
            a.setflags(write=False)  # a loaded profile is shared by the cache
            object.__setattr__(self, name, a)
        if n[0] == 0:
            raise ScenarioError(f"wind.profile: {self.source}: no level at or above the ground")
        speed = np.hypot(self.u_east, self.v_north)
        if np.any(speed > MAX_PROFILE_WIND):
            i = int(np.argmax(speed > MAX_PROFILE_WIND))
            raise ScenarioError(
                f"wind.profile: {self.source}: level {i} ({self.height[i]:g} m): wind "
                f"{speed[i]:g} m/s, above {MAX_PROFILE_WIND:g} m/s (stronger than any "
                "measured wind: a unit or file error)"
            )
        steps = np.diff(self.height)
        if np.any(steps <= 0):
            i = int(np.argmax(steps <= 0)) + 1
            raise ScenarioError(
                f"wind.profile: {self.source}: heights not increasing at level {i} "
                f"({self.height[i]:g} m after {self.height[i - 1]:g} m)"
            )
        if self.temperature is not None:
            if np.any(self.temperature <= 0) or np.any(self.pressure <= 0):
                raise ScenarioError(
                    f"wind.profile: {self.source}: temperature and pressure must be > 0 (K, Pa)"
                )

    def __len__(self) -> int:
        return len(self.height)

    @property
    def speed(self) -> np.ndarray:
        """Horizontal wind speed, m/s."""
        return np.hypot(self.u_east, self.v_north)

    @property
    def direction(self) -> np.ndarray:
        """Meteorological direction, deg in [0, 360): where the wind comes from."""
        return np.degrees(np.arctan2(-self.u_east, -self.v_north)) % 360.0

    def with_winds(self, u_east, v_north, note: str) -> WindProfile:
        """The same levels with other winds; ``note`` is appended to the source."""
        return replace(self, u_east=u_east, v_north=v_north, source=f"{self.source}; {note}")

    def above_ground(self, ground_elevation: float) -> WindProfile:
        """Heights above sea level to above ground; the levels below the ground dropped.

        Reanalyses and soundings give levels below the ground (extrapolated pressure
        levels, the standard levels under a high station); they carry no real air.
        """
        h = self.height - ground_elevation
        keep = h >= 0.0
        cut = int(np.count_nonzero(~keep))
        note = f"; {cut} level(s) below the ground ({ground_elevation:g} m ASL) dropped" * bool(cut)
        if not np.any(keep):
            raise ScenarioError(
                f"wind.profile: {self.source}: every level is below the ground "
                f"(atmosphere.ground_elevation = {ground_elevation:g} m; the highest level "
                f"is at {self.height[-1]:g} m ASL)"
            )
        thermo = self.temperature is not None
        return WindProfile(
            h[keep],
            self.u_east[keep],
            self.v_north[keep],
            self.temperature[keep] if thermo else None,
            self.pressure[keep] if thermo else None,
            self.source + note,
        )
