"""The deterministic scenario: pydantic v2 models loaded from TOML.

Every field carries a unit, a description and bounds.  The defaults are the reference
scenario (docs/model.md §16); ``airdropsim example`` prints them as commented TOML.
Stochastic specifications live apart, in ``dispersion.py``.
"""

from __future__ import annotations

import math
from typing import Any, Literal

from pydantic import Field, field_validator, model_validator

from airdropsim.scenario.canopy import CanopyModes, Parachute, stage_canopy
from airdropsim.scenario.dispersion import (
    Distribution,
    reference_dispersion,
    validate_dispersion,
)
from airdropsim.scenario.environment import Atmosphere, Wind
from airdropsim.scenario.fields import ScenarioTable, _f
from airdropsim.scenario.flight import FlightSpec
from airdropsim.scenario.mission import Inflation, Mission, Site
from airdropsim.scenario.vehicle import Bearing, Uav, UavFoldedAero

__all__ = [
    "Atmosphere",
    "Bearing",
    "CanopyModes",
    "Deployment",
    "Inflation",
    "Integrator",
    "Mission",
    "Parachute",
    "ReleaseCriteriaSpec",
    "Scenario",
    "Site",
    "StabilizationSpec",
    "Uav",
    "UavFoldedAero",
    "Wind",
]


class Deployment(ScenarioTable):
    """State at ejection from the carrier (canopy inflated, as the paper's hand-off)."""

    altitude: float = _f(
        500.0,
        "m",
        "ejection altitude above ground",
        "paper: ~500 m operating altitude",
        gt=0,
        le=20000,
    )
    horizontal_speed: float = _f(
        40.0, "m/s", "speed along track (+x)", "paper reference case, 30-50 m/s", ge=0, le=150
    )
    cross_track_speed: float = _f(0.0, "m/s", "speed along +z", ge=-50, le=50)
    track_heading: float = _f(
        0.0,
        "deg",
        "carrier track (the ground frame's +x) clockwise from true north: orients the "
        "north-referenced inputs and outputs (wind profiles from files, telemetry in NED, "
        "geodetic points) in the ground frame",
        ge=-360,
        le=360,
    )
    descent_rate: float = _f(
        10.0,
        "m/s",
        "vertical speed, downward positive (ejection)",
        "paper: compressed-air ejection at ~10 m/s",
        ge=-50,
        le=100,
    )
    pitch: float = _f(0.0, "deg", "UAV pitch (nose up positive; -90 nose down)", ge=-90, le=90)
    yaw: float = _f(0.0, "deg", "UAV yaw (after pitch, about the body y axis)", ge=-180, le=180)
    roll: float = _f(0.0, "deg", "UAV roll about its long axis", ge=-180, le=180)
    chute_pitch: float = _f(
        0.0,
        "deg",
        "chute axis pitch relative to the UAV axis (0: trailing in line)",
        ge=-180,
        le=180,
    )
    chute_yaw: float = _f(0.0, "deg", "chute axis yaw relative to the UAV axis", ge=-180, le=180)


#: The most output rows of a descent (``integrator.t_end / output_dt``): 1 kHz over
#: 200 s.
MAX_OUTPUT_ROWS = 200_000


class Integrator(ScenarioTable):
    """The integration settings of both engines (the compiled RK45 and ``solve_ivp``)."""

    method: Literal["RK45", "DOP853", "RK23", "Radau", "BDF", "LSODA"] = _f(
        "RK45", "-", "solve_ivp method"
    )
    rtol: float = _f(1e-6, "-", "relative tolerance", gt=0, le=0.1)
    atol: float = _f(1e-6, "-", "absolute tolerance (m, m/s, rad, rad/s)", gt=0, le=1)
    t_end: float = _f(60.0, "s", "end time (ground contact stops earlier)", gt=0, le=1e5)
    output_dt: float = _f(0.05, "s", "spacing of the output rows", gt=0, le=10)
    max_step: float = _f(1.0, "s", "largest step", gt=0, le=100)
    max_rhs_evaluations: int = _f(
        2_000_000,
        "-",
        "right-hand-side evaluations after which the run is stopped as a numerical failure",
        ge=100,
        le=1_000_000_000,
    )

    @model_validator(mode="after")
    def _output_rows_bounded(self) -> Integrator:
        """The descent's output grid, ``t_end / output_dt`` rows, is at most
        :data:`MAX_OUTPUT_ROWS`: the compiled engine allocates it at the start, and a
        finer grid fills the memory and the disk (1e-4 s over 60 s took 2.2 GB).  A
        mission's rows end with the mission (level flight, some 15 s), not at
        ``mission.t_end``."""
        rows = self.t_end / self.output_dt
        if rows > MAX_OUTPUT_ROWS:
            raise ValueError(
                f"output_dt: {self.output_dt:g} s gives {rows:.3g} output rows over "
                f"integrator.t_end = {self.t_end:g} s; at most {MAX_OUTPUT_ROWS:,}, so "
                f"output_dt >= {self.t_end / MAX_OUTPUT_ROWS:.3g} s"
            )
        return self


class StabilizationSpec(ScenarioTable):
    """What 'stabilised' means, and its thresholds (docs/model.md, "Stabilisation").

    The paper does not define it.  ``definition`` picks the attitude condition: none
    (``"descent_rate"``: the descent rate within its tolerance of the steady value and
    the body rates below their limit), the pitch from the hanging attitude
    (``"hanging"``) or the pitch from the flight path through the air
    (``"flight_path"``); the last two add the pitch band to the first's conditions.
    """

    definition: Literal["descent_rate", "hanging", "flight_path"] = _f(
        "hanging",
        "-",
        "stabilisation definition: 'descent_rate' (steady descent rate and low body rates), "
        "'hanging' (also pitch within pitch_band of hanging) or 'flight_path' (also pitch "
        "within pitch_band of the flight path through the air)",
        "hanging: the one definition under which every published trend holds (docs/model.md, "
        "'Stabilisation'; the paper study reports all three)",
    )
    pitch_band: float = _f(
        5.0,
        "deg",
        "pitch band about the hanging attitude or the flight path (definition)",
        gt=0,
        le=90,
    )
    rate_limit: float = _f(10.0, "deg/s", "angular-rate magnitude limit", gt=0, le=1000)
    descent_rate_tolerance: float = _f(
        0.05, "-", "relative tolerance of the descent rate about its steady value", gt=0, le=1
    )
    steady_window: float = _f(3.0, "s", "window for the steady descent rate", gt=0, le=100)


#: Default ``release.watch_interval``, s: a window of holding this long is always seen,
#: as by a release computer's watch at 100 Hz (``integrate.events.watch_points``).
WATCH_INTERVAL = 0.01
#: Finest ``release.watch_interval`` accepted (other than 0), s: 100 tests a millisecond.
WATCH_INTERVAL_MIN = 1e-4


class ReleaseCriteriaSpec(ScenarioTable):
    """Release (jettison) criteria; paper defaults."""

    pitch_max: float = _f(5.0, "deg", "|pitch deviation| below this", gt=0, le=90)
    along_track_speed_max: float = _f(3.0, "m/s", "along-track speed below this", gt=0, le=100)
    cross_track_speed_max: float = _f(1.0, "m/s", "|cross-track speed| at most this", gt=0, le=100)
    descent_rate_min: float = _f(10.0, "m/s", "descent rate at least this", ge=0, le=200)
    descent_rate_max: float = _f(20.0, "m/s", "descent rate at most this", gt=0, le=200)
    dwell: float = _f(0.0, "s", "all criteria must hold this long", ge=0, le=100)
    velocity_frame: Literal["ground", "air"] = _f(
        "air",
        "-",
        "velocities the speed criteria test: 'air' (relative to the air at the UAV: the "
        "post-separation dynamics and control the criteria protect; the default) or "
        "'ground' (e.g. GPS; under the canopy the system drifts with the wind, so a "
        "crosswind above cross_track_speed_max or a tailwind above along_track_speed_max "
        "never releases); the two agree in calm air (docs/mission.md)",
    )
    hanging_pitch: float = _f(
        -90.0, "deg", "steady hanging pitch from which the deviation is measured", ge=-90, le=90
    )
    detection: Literal["continuous", "sampled"] = _f(
        "continuous",
        "-",
        "how the release and level-flight watches see their criteria: 'continuous' (on the "
        "integrator's dense output: the first time they hold, located to ~1e-12 s, then "
        "held for the dwell; tested at the step ends and every watch_interval or less "
        "inside a step) or 'sampled' (at the output rows, integrator.output_dt apart, "
        "as on a sampled record); docs/mission.md",
    )
    watch_interval: float = _f(
        WATCH_INTERVAL,
        "s",
        "longest time between two tests of a continuous watch's criteria inside an "
        "integration step (release, level flight, a canopy stage's trigger on the "
        "state): a window of holding this long is always seen; 0: at the step ends "
        "only, as solve_ivp's events (faster, and a window inside one step is missed); "
        "otherwise at least 1e-4 s",
        ge=0,
        le=1,
    )
    mechanism_delay: float = _f(
        0.2,
        "s",
        "from the first time the criteria hold to the UAV free of the riser (release "
        "command, detection latency and cutter or hook actuation)",
        "assumption: a servo-driven release hook opens in 0.1-0.3 s (a pyrotechnic cutter "
        "in ~0.02 s), plus one 20 Hz navigation update",
        ge=0,
        le=10,
    )

    @field_validator("watch_interval")
    @classmethod
    def _interval_usable(cls, v: float) -> float:
        if 0.0 < v < WATCH_INTERVAL_MIN:
            raise ValueError(
                f"must be 0 (the step ends only) or at least {WATCH_INTERVAL_MIN:g} s "
                "(a finer watch tests a step at too many points)"
            )
        return v

    @model_validator(mode="after")
    def _window(self) -> ReleaseCriteriaSpec:
        if self.descent_rate_min >= self.descent_rate_max:
            raise ValueError(
                f"release.descent_rate_min ({self.descent_rate_min:g}) must be below "
                f"release.descent_rate_max ({self.descent_rate_max:g})"
            )
        return self


class StudySpec(ScenarioTable):
    """Parametric-study settings (paper: extreme regime, speed >= 45 m/s with D < 0.8 m)."""

    extreme_speed_min: float = _f(
        45.0, "m/s", "extreme regime: ejection speed at or above this", ge=0, le=200
    )
    extreme_diameter_max: float = _f(
        0.8, "m", "extreme regime: canopy diameter below this", gt=0, le=50
    )


#: ISA 1976 sea-level density, kg/m^3, and speed of sound, m/s (U.S. Standard
#: Atmosphere 1976, table 1).
RHO_SEA_LEVEL = 1.225
SPEED_OF_SOUND_SEA_LEVEL = 340.294
#: Largest Mach number of the canopy aerodynamics: its coefficients are low-speed
#: (incompressible) wind-tunnel values, held to Mach 0.3 (docs/model.md, choices).
MACH_MAX_CANOPY = 0.3


def descent_rate_limit_diameter(
    mass: float, gravity: float, drag_coefficient: float, rate_max: float
) -> float:
    """Smallest canopy diameter D0 whose steady descent at sea level is at most ``rate_max``.

    From ``v = sqrt(2 m g / (rho0 C_D0 S0))`` with ``S0 = pi D0^2 / 4``: the canopy's
    own drag area (the UAV's is left out), at the densest air of the model.  m, kg;
    g, m/s^2; rate, m/s; returns m.
    """
    area = 2.0 * mass * gravity / (RHO_SEA_LEVEL * drag_coefficient * rate_max**2)
    return math.sqrt(4.0 * area / math.pi)


class Scenario(ScenarioTable):
    """A complete deterministic airdrop scenario."""

    name: str = _f("reference", "-", "scenario name")
    uav: Uav = Field(default_factory=Uav, description="UAV (folded)")
    bearing: Bearing = Field(default_factory=Bearing, description="link bearing")
    parachute: Parachute = Field(default_factory=Parachute, description="parachute")
    atmosphere: Atmosphere = Field(default_factory=Atmosphere, description="atmosphere")
    wind: Wind = Field(default_factory=Wind, description="wind")
    deployment: Deployment = Field(default_factory=Deployment, description="ejection state")
    integrator: Integrator = Field(default_factory=Integrator, description="integrator")
    stabilization: StabilizationSpec = Field(
        default_factory=StabilizationSpec, description="stabilisation thresholds"
    )
    release: ReleaseCriteriaSpec = Field(
        default_factory=ReleaseCriteriaSpec, description="release criteria"
    )
    study: StudySpec = Field(default_factory=StudySpec, description="parametric-study settings")
    inflation: Inflation = Field(
        default_factory=Inflation,
        description="canopy deployment and inflation (mission)",
        json_schema_extra={"unit": "-"},
    )
    mission: Mission = Field(
        default_factory=Mission,
        description="mission phases and end point",
        json_schema_extra={"unit": "-"},
    )
    site: Site = Field(
        default_factory=Site,
        description="geodetic origin (optional)",
        json_schema_extra={"unit": "-"},
    )
    flight: FlightSpec = Field(
        default_factory=FlightSpec,
        description="UAV flight after release: wings, aerodynamics, propeller, pull-up law",
        json_schema_extra={"unit": "-"},
    )
    # keep ``dispersion`` the last field: its validator checks the keys against the
    # fields validated before it (scenario/dispersion.py)
    dispersion: dict[str, Distribution] = Field(
        default=None,
        validate_default=True,
        description="Monte Carlo dispersion: dotted.key = distribution (scenario/dispersion.py)",
        json_schema_extra={"unit": "-"},
    )

    @field_validator("dispersion", mode="before")
    @classmethod
    def _dispersion(cls, v: Any, info: Any) -> dict[str, Any]:
        if v is None:  # not given: the reference spec of the scenario's own wind
            wind = info.data.get("wind")
            v = reference_dispersion(wind.speed if wind is not None else 0.0)
        return validate_dispersion(v, info.data, cls.model_fields)

    @model_validator(mode="after")
    def _canopy_decelerates(self) -> Scenario:
        """A canopy too small to bring the descent within the model's speeds is refused.

        The floor: the steady descent rate at sea-level density under the canopy alone
        must not exceed Mach 0.3 (102 m/s), the range of the canopy's incompressible
        coefficients; below it the canopy cannot decelerate the system into the model's
        validity (a smaller canopy is a free fall with a streamer).
        """
        mass = self.uav.mass + self.bearing.mass + self.parachute.mass
        rate_max = MACH_MAX_CANOPY * SPEED_OF_SOUND_SEA_LEVEL
        d_min = descent_rate_limit_diameter(
            mass, self.atmosphere.gravity, self.parachute.drag_coefficient, rate_max
        )
        if self.parachute.diameter < d_min:
            raise ValueError(
                f"parachute.diameter: {self.parachute.diameter:g} m cannot decelerate the "
                f"system: below {d_min:.3g} m its steady descent at sea level exceeds "
                f"{rate_max:.0f} m/s (Mach {MACH_MAX_CANOPY:g}, the limit of the canopy "
                f"aerodynamics) for {mass:g} kg and C_D0 {self.parachute.drag_coefficient:g}"
            )
        return self

    @model_validator(mode="after")
    def _stage_masses(self) -> Scenario:
        """A canopy stage cannot take more mass from the UAV than it has."""
        for k in range(len(self.parachute.stages)):
            extra = stage_canopy(self.parachute, k).mass - self.parachute.mass
            if self.uav.mass - extra <= 0:
                raise ValueError(
                    f"parachute.stages[{k}].mass: the stage's canopies "
                    f"({self.parachute.mass + extra:g} kg) take more than the UAV's "
                    f"{self.uav.mass:g} kg beyond parachute.mass (the total is kept)"
                )
        return self

    @model_validator(mode="after")
    def _wind_profile_reads(self) -> Scenario:
        """A wind profile file is read (cached) and checked when the scenario is."""
        if self.wind.profile:
            from airdropsim.scenario.profiles.uncertainty import check_profile

            site = (self.site.latitude, self.site.longitude) if self.site.geodetic else None
            check_profile(self.wind, site, self.atmosphere.ground_elevation)
        return self

    def to_dict(self) -> dict[str, Any]:
        """Plain nested dict (round-trips through :meth:`from_dict`)."""
        return self.model_dump(mode="json")

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Scenario:
        """Validate a nested dict into a scenario."""
        return cls.model_validate(data)
