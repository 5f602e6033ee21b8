"""The environment tables: ``[atmosphere]`` and ``[wind]``."""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field, field_validator, model_validator

from airdropsim.scenario.fields import ScenarioTable, _f, parse_utc

__all__ = ["PROFILE_REPLACES", "Atmosphere", "Wind", "WindUncertainty"]


class Atmosphere(ScenarioTable):
    """Air: the 1976 US Standard Atmosphere, or vacuum (aerodynamics off)."""

    model: Literal["isa", "vacuum"] = _f(
        "isa",
        "-",
        "'isa' (US Standard Atmosphere 1976, compiled; tested against ambiance) or 'vacuum'",
    )
    ground_elevation: float = _f(
        0.0, "m", "ground elevation above mean sea level", ge=-400, le=8000
    )
    gravity: float = _f(9.80665, "m/s^2", "constant gravitational acceleration", gt=0, le=30)


class WindUncertainty(ScenarioTable):
    """Forecast uncertainty of the wind profile (scenario/profiles/uncertainty.py).

    Speed and direction errors correlated in height (Gaussian processes with an
    exponential correlation), and the profile drawn from the hours around the drop or
    from the ensemble members; every draw from seed (give each Monte Carlo sample its
    own with "wind.uncertainty.seed" = "independent()" in [dispersion]).
    """

    seed: int = _f(0, "-", "seed of the profile's draws (reproducible)", ge=0)
    speed_sd: float = _f(
        0.0,
        "m/s",
        "standard deviation of the speed error at every height (0: none; about 1-2 m/s for "
        "a day-ahead forecast in the boundary layer, an estimate, docs/weather.md)",
        ge=0,
        le=30,
    )
    direction_sd: float = _f(
        0.0,
        "deg",
        "standard deviation of the direction error (0: none; about 10-20 deg, an estimate)",
        ge=0,
        le=180,
    )
    correlation_length: float = _f(
        1000.0,
        "m",
        "height over which the errors decorrelate to 1/e (exp(-dh/L)); about the depth of "
        "the boundary layer, an estimate",
        gt=0,
        le=1e5,
    )
    time_window: float = _f(
        0.0,
        "s",
        "draw the profile time uniformly within wind.profile_time +- this (ERA5/GRIB files "
        "with several times); 0: the nominal time",
        ge=0,
        le=30 * 86400,
    )
    draw_member: bool = _f(
        False, "-", "draw one ensemble member uniformly (ERA5/GRIB with a 'number' axis)"
    )


#: The keys of the steady, sheared wind that a profile file replaces (``Wind``;
#: ``models.air.wind_params`` packs the steady speed as 0).  ``shear_exponent`` and
#: ``roughness_length`` are not among them: the profile's surface layer below its lowest
#: level reads them (``profile_surface``, ``models/weather.py``).
PROFILE_REPLACES = ("speed", "from_heading", "shear", "reference_height")


class Wind(ScenarioTable):
    """Wind: steady (sheared with height), Dryden turbulence and a discrete 1-cos gust.

    from_heading is meteorological (where the wind comes from, clockwise from track +x
    seen from above; 180 is a tailwind).  With shear, speed applies at reference_height.
    Turbulence: MIL-F-8785C Dryden, seeded (turbulence_seed), frozen at one height and
    airspeed (physics/wind.py; docs/weather.md).  A profile file (profile) replaces the
    steady wind and its shear (speed, from_heading, shear): north-referenced, turned into
    the ground frame by deployment.track_heading; turbulence and the gust add to it.
    """

    profile: str = _f(
        "",
        "-",
        "wind profile file ('': none, the steady wind): CSV, Wyoming TEXT:LIST sounding, "
        "ERA5/CF pressure levels (netCDF) or GRIB, relative to the working directory",
    )
    profile_format: Literal["auto", "csv", "wyoming", "era5", "grib"] = _f(
        "auto",
        "-",
        "format of the profile file; 'auto': netCDF/GRIB by extension or signature, a "
        "'PRES HGHT TEMP' table a Wyoming sounding, other text a CSV",
    )
    profile_height_reference: Literal["auto", "agl", "asl"] = _f(
        "auto",
        "-",
        "heights of a CSV profile above ground ('agl') or sea level ('asl'); 'auto': the "
        "height unit says it ('m AGL')",
    )
    profile_time: str = _f(
        "",
        "-",
        "time of the profile, ISO 8601 UTC (e.g. 2020-02-23T16:00Z), for ERA5/GRIB files; "
        "'': the file's only time",
    )
    profile_member: int = _f(
        0, "-", "ensemble member (index along 'number') of an ERA5/GRIB file", ge=0
    )
    profile_surface: Literal["log", "power", "constant"] = _f(
        "log",
        "-",
        "below the profile's lowest level: 'log' ln(h/z0)/ln(h1/z0) with roughness_length, "
        "'power' (h/h1)^a with shear_exponent, or 'constant'",
        "MIL-F-8785C (log law of the surface layer)",
    )
    uncertainty: WindUncertainty = Field(
        default_factory=WindUncertainty,
        description="forecast uncertainty of the profile",
        json_schema_extra={"unit": "-"},
    )

    speed: float = _f(
        0.0, "m/s", "steady wind speed (at reference_height when sheared)", ge=0, le=60
    )
    from_heading: float = _f(
        0.0,
        "deg",
        "direction the wind comes from, clockwise from track +x seen from above (180: tailwind)",
        ge=-360,
        le=360,
    )
    shear: Literal["none", "power", "log"] = _f(
        "none",
        "-",
        "height profile: 'none' (uniform), 'power' (h/h_ref)^a or 'log' ln(h/z0)/ln(h_ref/z0) "
        "(MIL-F-8785C)",
    )
    shear_exponent: float = _f(
        1.0 / 7.0,
        "-",
        "power-law exponent a (1/7 neutral; open water 0.10 ... city 0.40)",
        ge=0,
        le=1,
    )
    roughness_length: float = _f(
        0.15 * 0.3048,
        "m",
        "log-law roughness z0 (MIL-F-8785C: 0.15 ft terminal phases, 2.0 ft others)",
        gt=0,
        le=10,
    )
    reference_height: float = _f(
        10.0,
        "m",
        "height above ground at which speed applies (10 m anemometer; MIL-F-8785C 20 ft)",
        gt=0,
        le=1000,
    )
    turbulence: Literal["none", "light", "moderate", "severe"] = _f(
        "none", "-", "Dryden turbulence severity (MIL-F-8785C): none, light, moderate, severe"
    )
    turbulence_seed: int = _f(0, "-", "seed of the turbulence noise (reproducible)", ge=0)
    w20: float = _f(
        0.0,
        "m/s",
        "wind speed at 20 ft for the low-altitude Dryden model; 0: the severity's 15/30/45 kt",
        ge=0,
        le=60,
    )
    turbulence_height: float = _f(
        0.0,
        "m",
        "height above ground at which the Dryden scales and intensities are taken; "
        "0: the ejection altitude",
        ge=0,
        le=20000,
    )
    turbulence_airspeed: float = _f(
        0.0,
        "m/s",
        "speed through the frozen turbulence field (tau = L/V); 0: the steady descent rate",
        ge=0,
        le=300,
    )
    gust_amplitude: float = _f(0.0, "m/s", "peak speed of the 1-cos gust pulse", ge=0, le=60)
    gust_start: float = _f(0.0, "s", "time after ejection at which the gust starts", ge=0, le=1e5)
    gust_duration: float = _f(
        0.0, "s", "duration of the 1-cos pulse (peak at half of it); 0: no gust", ge=0, le=1e4
    )
    gust_direction: tuple[float, float, float] = _f(
        (1.0, 0.0, 0.0),
        "-",
        "ground-frame direction the gust air moves toward (x track, y up, z cross track)",
    )

    @field_validator("gust_direction")
    @classmethod
    def _direction_nonzero(cls, v: tuple[float, float, float]) -> tuple[float, float, float]:
        if math.sqrt(sum(x * x for x in v)) < 1e-9:
            raise ValueError("must be a non-zero vector")
        return v

    @field_validator("profile_time")
    @classmethod
    def _iso_time(cls, v: str) -> str:
        if v.strip():
            parse_utc(v)
        return v.strip()

    @property
    def steady_speed(self) -> float:
        """The steady wind's speed at the reference height, m/s: ``speed``, or 0 with a
        ``profile``, which replaces the steady wind (:data:`PROFILE_REPLACES`)."""
        return 0.0 if self.profile else self.speed

    def unused_with_profile(self) -> list[str]:
        """The steady-wind keys set away from their defaults that a ``profile`` replaces,
        so they are not used (:data:`PROFILE_REPLACES`; empty without a profile)."""
        if not self.profile:
            return []
        fields = type(self).model_fields
        return [f"wind.{k}" for k in PROFILE_REPLACES if getattr(self, k) != fields[k].default]

    @model_validator(mode="after")
    def _roughness_below_reference(self) -> Wind:
        if self.roughness_length >= self.reference_height:
            raise ValueError(
                f"wind.roughness_length ({self.roughness_length:g} m) must be below "
                f"wind.reference_height ({self.reference_height:g} m)"
            )
        return self
