"""The deterministic scenario: pydantic v2 models loaded from TOML.

Every field carries a unit, a description and bounds.  The defaults are the reference
scenario (MODEL.md section 7); ``airdropsim example`` prints them as commented TOML.
Stochastic specifications live apart, in ``dispersion.py``.
"""

from __future__ import annotations

import math
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from airdropsim.scenario.dispersion import (
    REFERENCE_DISPERSION,
    Distribution,
    validate_dispersion,
)
from airdropsim.scenario.flight import FlightSpec
from airdropsim.scenario.mission import Inflation, Mission, Site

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


def _f(default: Any, unit: str, description: str, source: str = "", **bounds: Any) -> Any:
    """A field with a unit, a description and the source of its default value.

    All three are printed by ``airdropsim example``.
    """
    extra = {"unit": unit, "source": source} if source else {"unit": unit}
    return Field(default, description=description, json_schema_extra=extra, **bounds)


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True, allow_inf_nan=False)


def _check_triangle(name: str, ixx: float, iyy: float, izz: float) -> None:
    """Principal moments of a rigid body obey the triangle inequality."""
    for a, b, c, label in ((ixx, iyy, izz, "xx"), (iyy, izz, ixx, "yy"), (izz, ixx, iyy, "zz")):
        if a > b + c:
            raise ValueError(
                f"{name} inertia breaks the triangle inequality: I{label} = {a:g} > "
                f"{b:g} + {c:g} (sum of the other two principal moments)"
            )


class UavFoldedAero(_Model):
    """Aerodynamics of the UAV body with its wings folded (a finned body of revolution).

    Axial force ``1/2 rho A C_A v_x |v_x|`` (axial velocity only), normal force
    ``q A (C_Na sin a cos a + C_dc (L D / A) sin^2 a)`` acting at the centre of pressure,
    damping moments ``q A L C_mq (w L / 2V)`` and
    ``q A D C_lp (p D / 2V)``; ``A`` is the frontal area.  Slender-body theory gives
    ``C_Na = 2`` per rad for the nose (Munk); the crossflow term is Allen & Perkins
    (NACA TR-1048, 1951).
    """

    axial_coefficient: float = _f(
        0.35, "-", "axial force coefficient C_A on frontal area", ge=0, le=5
    )
    normal_force_slope: float = _f(
        2.0, "1/rad", "normal-force slope C_Na (slender-body theory: 2)", ge=0, le=20
    )
    crossflow_drag: float = _f(
        1.2, "-", "crossflow drag coefficient C_dc of a circular cylinder", ge=0, le=3
    )
    centre_of_pressure: float = _f(
        -0.08,
        "m",
        "centre of pressure along the body x axis from the mass centre (negative: behind)",
        ge=-2,
        le=2,
    )
    pitch_damping: float = _f(
        -8.0,
        "-",
        "pitch/yaw damping derivative C_mq (reference length: body length)",
        le=0,
        ge=-200,
    )
    roll_damping: float = _f(
        -0.5, "-", "roll damping derivative C_lp (reference length: body diameter)", le=0, ge=-50
    )


class Uav(_Model):
    """The UAV in its folded, tube-launched configuration."""

    mass: float = _f(
        5.6, "kg", "UAV mass", "MODEL.md 7 (a ~5.5 kg tube-launched UAV)", gt=0, le=1e4
    )
    inertia: tuple[float, float, float] = _f(
        (0.0101, 0.385, 0.385),
        "kg m^2",
        "principal inertia (Ixx about the long axis, Iyy, Izz) about the mass centre",
        "uniform solid cylinder of 5.6 kg, 0.9 m x 0.12 m",
    )
    length: float = _f(0.9, "m", "body length", "MODEL.md 7", gt=0, le=50)
    diameter: float = _f(0.12, "m", "body diameter", "MODEL.md 7", gt=0, le=5)
    aero: UavFoldedAero = Field(default_factory=UavFoldedAero, description="folded aerodynamics")

    @field_validator("inertia")
    @classmethod
    def _inertia_positive(cls, v: tuple[float, float, float]) -> tuple[float, float, float]:
        if any(not math.isfinite(x) or x <= 0 for x in v):
            raise ValueError("every principal moment must be finite and > 0")
        _check_triangle("uav", *v)
        return v


class Bearing(_Model):
    """Link bearing: a swivel on the UAV's long axis carrying the riser."""

    mass: float = _f(0.06, "kg", "bearing mass", "estimate: small metal swivel", gt=0, le=100)
    inertia_axial: float = _f(1.2e-5, "kg m^2", "inertia about the UAV axis", gt=0, le=10)
    inertia_transverse: float = _f(1.0e-5, "kg m^2", "transverse inertia", gt=0, le=10)
    offset: float = _f(
        0.47, "m", "bearing mass centre behind the UAV mass centre along -x", ge=0, le=20
    )
    joint_offset: float = _f(
        0.48, "m", "spherical (riser) joint behind the UAV mass centre along -x", ge=0, le=20
    )
    friction: float = _f(
        2.0e-4,
        "N m s/rad",
        "viscous friction of the swivel (torque per relative rate)",
        ge=0,
        le=10,
    )

    @model_validator(mode="after")
    def _inertia_triangle(self) -> Bearing:
        _check_triangle(
            "bearing", self.inertia_axial, self.inertia_transverse, self.inertia_transverse
        )
        return self


class CanopyModes(_Model):
    """Six canopy vibration modes, M q'' + C q' + K q = F_aero (MODEL.md section 3).

    No modal analysis of a small canopy is published (REFERENCE-DATA.md section 4):
    the defaults are a plausible set for a ~1 m canopy (two breathing modes, two pairs
    of lateral bending modes), with the paper's damping ratio 0.03, and coupling
    coefficients small enough for the paper's small-deformation assumption (a few
    per cent of drag at steady descent).  The modal force is
    ``F_i = q S0 p_i`` for axial modes and ``q S0 p_i (s_eff . e_i)`` for lateral ones,
    with ``s_eff`` the effective incidence vector (physics/canopy.py).
    """

    enabled: bool = _f(True, "-", "integrate the modes and couple them to the aerodynamics")
    initial: Literal["equilibrium", "undeformed"] = _f(
        "equilibrium",
        "-",
        "initial deformation: static equilibrium under the initial load (an inflated, loaded "
        "canopy, as the paper's LS-DYNA hand-off) or undeformed",
    )
    direction: tuple[Literal["axial", "y", "z"], ...] = _f(
        ("axial", "y", "z", "axial", "y", "z"),
        "-",
        "mode shape: 'axial' (breathing) or lateral bending along chute 'y' or 'z'",
    )
    frequency: tuple[float, ...] = _f(
        (2.5, 3.2, 3.2, 5.5, 7.0, 7.0), "Hz", "natural frequencies f_i = w_i / 2 pi"
    )
    damping_ratio: tuple[float, ...] = _f(
        (0.03,) * 6, "-", "modal damping ratios (fabric: 0.03, paper)"
    )
    modal_mass: tuple[float, ...] = _f((0.02,) * 6, "kg", "modal masses m_i")
    participation: tuple[float, ...] = _f(
        (1.6e-3, 2.0e-3, 2.0e-3, 4.0e-4, 6.0e-4, 6.0e-4),
        "-",
        "p_i: modal participation of the pressure load (modal force per q S0)",
    )
    eta: tuple[float, ...] = _f(
        (0.0, 0.5, 0.5, 0.0, 0.3, 0.3),
        "rad/m",
        "eta_i: incidence change per modal displacement (lateral modes only)",
    )
    eta_asym: float = _f(
        0.0, "rad", "incidence offset from asymmetric deformation (along chute y)", ge=-0.5, le=0.5
    )
    drag_coupling: tuple[float, ...] = _f(
        (0.5, 0.0, 0.0, 0.2, 0.0, 0.0), "1/m", "C_D,i: drag per modal displacement"
    )
    drag_rate_coupling: tuple[float, ...] = _f(
        (0.005, 0.0, 0.0, 0.002, 0.0, 0.0), "s/m", "C'_D,i: drag per modal rate"
    )
    lift_coupling: tuple[float, ...] = _f(
        (0.0, 0.3, 0.3, 0.0, 0.15, 0.15),
        "1/m",
        "C_L,i: lateral force per modal displacement (lateral modes only)",
    )
    moment_coupling: tuple[float, ...] = _f(
        (0.0, 0.05, 0.05, 0.0, 0.02, 0.02),
        "1/m",
        "C_m,i: moment per modal displacement (lateral modes only)",
    )

    @field_validator("direction")
    @classmethod
    def _six_directions(cls, v: tuple[str, ...]) -> tuple[str, ...]:
        if len(v) != 6:
            raise ValueError(f"needs exactly 6 values (one per mode), got {len(v)}")
        return v

    @field_validator(
        "frequency",
        "damping_ratio",
        "modal_mass",
        "participation",
        "eta",
        "drag_coupling",
        "drag_rate_coupling",
        "lift_coupling",
        "moment_coupling",
    )
    @classmethod
    def _six(cls, v: tuple[float, ...], info: Any) -> tuple[float, ...]:
        if len(v) != 6:
            raise ValueError(f"needs exactly 6 values (one per mode), got {len(v)}")
        if any(not math.isfinite(x) for x in v):
            raise ValueError("values must be finite")
        if info.field_name in ("frequency", "modal_mass") and any(x <= 0 for x in v):
            raise ValueError("every value must be > 0")
        if info.field_name == "damping_ratio" and any(x < 0 or x >= 1 for x in v):
            raise ValueError("every damping ratio must be in [0, 1)")
        if info.field_name == "frequency" and any(x > 200 for x in v):
            raise ValueError("every frequency must be <= 200 Hz")
        return v

    @model_validator(mode="after")
    def _axial_modes_do_not_tilt(self) -> CanopyModes:
        for name in ("eta", "lift_coupling", "moment_coupling"):
            values = getattr(self, name)
            for i, d in enumerate(self.direction):
                if d == "axial" and values[i] != 0.0:
                    raise ValueError(
                        f"parachute.modes.{name}[{i}] must be 0 for an axial (breathing) mode "
                        "(a symmetric deformation cannot tilt the incidence)"
                    )
        return self


class Parachute(_Model):
    """Canopy with risers, attached to the bearing by a spherical joint.

    Base aerodynamics: drag ``C_D0`` along the relative wind plus a normal force
    ``C_N(alpha)`` in the canopy plane (physics/canopy.py).  ``stability = "stable"`` uses
    ``C_N = C_Na sin(a) cos(a)``: a restoring normal force, as of conical, ribbon or
    guide-surface canopies (Knacke 1992, section 5.1).  ``"flat_circular"`` uses
    ``C_N = -C_Na sin(a) cos(a) (1 - sin^2 a / sin^2 a_trim)``: unstable about zero,
    trimming (gliding) at ``a_trim``, the classic behaviour of solid flat canopies.
    """

    diameter: float = _f(1.0, "m", "nominal diameter D0 (S0 = pi D0^2 / 4)", gt=0, le=50)
    drag_coefficient: float = _f(
        0.85, "-", "C_D0 on S0 (small-UAV wind tunnel, Vu Dinh Quy et al. 2021)", gt=0, le=3
    )
    mass: float = _f(
        0.10,
        "kg",
        "canopy, lines and risers mass",
        "fabric 40 g/m2 (MIL-C-44378, REFERENCE-DATA 4) on S0 = 0.79 m2, plus ~0.07 kg lines",
        gt=0,
        le=1000,
    )
    riser_length: float = _f(
        1.2, "m", "joint to the lines' confluence (Ls/D0 = 1.2, Widmark-Kaue)", ge=0, le=100
    )
    canopy_offset_ratio: float = _f(
        0.35,
        "-",
        "confluence to canopy centre, per D0 (centre of pressure, apparent mass)",
        ge=0,
        le=3,
    )
    stability: Literal["stable", "flat_circular"] = _f(
        "stable", "-", "normal-force curve: 'stable' or 'flat_circular'"
    )
    normal_force_slope: float = _f(0.6, "1/rad", "C_Na of the normal-force curve", ge=0, le=10)
    trim_angle: float = _f(15.0, "deg", "glide (trim) angle of a flat circular canopy", gt=0, lt=60)
    moment_coefficient: float = _f(
        0.0, "-", "C_m0, aerodynamic-centre offset moment coefficient (ref. S0 D0)", ge=-1, le=1
    )
    apparent_mass: bool = _f(True, "-", "include the canopy's apparent (added) mass")
    porosity: float = _f(
        0.0432,
        "-",
        "geometric porosity p in k_a = 1.068(1 - 1.465p - 0.25975p^2 + 1.2626p^3)",
        ge=0,
        le=0.5,
    )
    apparent_inertia_factor: float = _f(
        1.0, "-", "scale of the apparent inertia (entrained air hemisphere)", ge=0, le=10
    )
    modes: CanopyModes = Field(default_factory=CanopyModes, description="canopy vibration modes")


class Atmosphere(_Model):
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


class Wind(_Model):
    """Wind: steady (sheared with height), Dryden turbulence and a discrete 1-cos gust.

    from_heading is meteorological (where the wind comes from, clockwise from track +x
    seen from above; 180 is a tailwind).  With shear, speed applies at reference_height.
    Turbulence: MIL-F-8785C Dryden, seeded (turbulence_seed), frozen at one height and
    airspeed (physics/wind.py; docs/mission.md).
    """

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

    @model_validator(mode="after")
    def _roughness_below_reference(self) -> Wind:
        if self.roughness_length >= self.reference_height:
            raise ValueError(
                f"wind.roughness_length ({self.roughness_length:g} m) must be below "
                f"wind.reference_height ({self.reference_height:g} m)"
            )
        return self


class Deployment(_Model):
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


class Integrator(_Model):
    """The scipy ``solve_ivp`` settings."""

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


class StabilizationSpec(_Model):
    """Thresholds that define 'settled' (issue: stabilisation metrics)."""

    pitch_band: float = _f(
        5.0, "deg", "pitch deviation band about the hanging attitude", gt=0, le=90
    )
    rate_limit: float = _f(10.0, "deg/s", "angular-rate magnitude limit", gt=0, le=1000)
    descent_rate_tolerance: float = _f(
        0.05, "-", "relative tolerance of the descent rate about its steady value", gt=0, le=1
    )
    steady_window: float = _f(3.0, "s", "window for the steady descent rate", gt=0, le=100)


class ReleaseCriteriaSpec(_Model):
    """Release (jettison) criteria; paper defaults."""

    pitch_max: float = _f(5.0, "deg", "|pitch deviation| below this", gt=0, le=90)
    along_track_speed_max: float = _f(3.0, "m/s", "along-track speed below this", gt=0, le=100)
    cross_track_speed_max: float = _f(1.0, "m/s", "|cross-track speed| at most this", gt=0, le=100)
    descent_rate_min: float = _f(10.0, "m/s", "descent rate at least this", ge=0, le=200)
    descent_rate_max: float = _f(20.0, "m/s", "descent rate at most this", gt=0, le=200)
    dwell: float = _f(0.0, "s", "all criteria must hold this long", ge=0, le=100)
    velocity_frame: Literal["ground", "air"] = _f(
        "ground",
        "-",
        "velocities the speed criteria test: 'ground' (the paper's, e.g. GPS) or 'air' "
        "(relative to the air at the UAV; in a crosswind above cross_track_speed_max the "
        "canopy drifts with the air, so only 'air' ever releases)",
    )
    hanging_pitch: float = _f(
        -90.0, "deg", "steady hanging pitch from which the deviation is measured", ge=-90, le=90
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

    @model_validator(mode="after")
    def _window(self) -> ReleaseCriteriaSpec:
        if self.descent_rate_min >= self.descent_rate_max:
            raise ValueError(
                f"release.descent_rate_min ({self.descent_rate_min:g}) must be below "
                f"release.descent_rate_max ({self.descent_rate_max:g})"
            )
        return self


class StudySpec(_Model):
    """Parametric-study settings (paper: extreme regime, speed >= 45 m/s with D < 0.8 m)."""

    extreme_speed_min: float = _f(
        45.0, "m/s", "extreme regime: ejection speed at or above this", ge=0, le=200
    )
    extreme_diameter_max: float = _f(
        0.8, "m", "extreme regime: canopy diameter below this", gt=0, le=50
    )


class Scenario(_Model):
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
        default_factory=lambda: dict(REFERENCE_DISPERSION),
        description="Monte Carlo dispersion: dotted.key = distribution (scenario/dispersion.py)",
        json_schema_extra={"unit": "-"},
    )

    @field_validator("dispersion", mode="before")
    @classmethod
    def _dispersion(cls, v: Any, info: Any) -> dict[str, Any]:
        return validate_dispersion(v, info.data)

    def to_dict(self) -> dict[str, Any]:
        """Plain nested dict (round-trips through :meth:`from_dict`)."""
        return self.model_dump(mode="json")

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Scenario:
        """Validate a nested dict into a scenario."""
        return cls.model_validate(data)
