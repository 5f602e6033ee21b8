"""The ``[flight]`` table: the UAV after release (wings unfolding, propeller, pull-up law).

No aerodynamic derivative set of a tube-launched folding-wing UAV is published
(docs/references.md §5).  The defaults therefore build one for the reference vehicle
(then 5.6 kg, now 5.85 kg; 0.9 m long, 0.12 m body) in three steps, and each field says
which step it comes from:

1. **Geometry (a choice).** Two equal straight wings in tandem, span b = 1.40 m (the
   Coyote, the nearest published tube-launched UAV, spans 1.47 m at 5.9 kg) and chord
   c = 0.13 m, so that each folded 0.70 m panel fits along the 0.9 m body; total
   reference area S = 2 b c = 0.364 m^2; quarter chords 0.20 m ahead of and 0.34 m
   behind the mass centre; the two control surfaces on the rear wing.
2. **Published set, non-dimensional coefficients kept (Aerosonde-2020,
   randybeard/mavsim_public ``aerosonde_parameters.py``).** Non-dimensional
   coefficients do not change with scale for a similar shape, so the Aerosonde values
   that do not depend on the wing arrangement (C_L0, C_D0, C_m0, the stall-blending
   sharpness, the lateral-directional derivatives, the propeller's C_T(J), C_Q(J))
   are used with our S, b and c.
3. **Tandem-specific derivatives re-estimated** (a tandem pair is not similar to the
   Aerosonde's wing + tail): C_La, C_Lq, C_ma, C_mq and C_Lde from strip theory on the
   two wings (``physics.uav_flight.tandem_derivative_estimates``: Helmbold slope for
   aspect ratio 10.8 per wing, downwash gradient 0.25 at the rear wing), and the
   control derivatives of the paper (C_mde = -1.5, C_lda = 0.28, C_nda = 0.06 per rad).

The stall angle is lowered from the Aerosonde blending centre (0.47 rad, 27 deg) to a
value typical of low-Reynolds-number airfoils at Re ~ 1e5-2e5.
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field, field_validator, model_validator

from airdropsim.scenario.fields import ScenarioTable, _f

__all__ = [
    "FlightAero",
    "FlightControl",
    "FlightPropeller",
    "FlightPullup",
    "FlightSpec",
    "FlightWing",
]

_AEROSONDE = (
    "Aerosonde-2020 (randybeard/mavsim_public aerosonde_parameters.py, docs/references.md §5)"
)
_TANDEM = "tandem strip-theory estimate (physics.uav_flight.tandem_derivative_estimates)"
_PAPER = "paper, 'Research object' (Guo et al. 2026)"


class FlightWing(ScenarioTable):
    """Deployed tandem-wing geometry, deployed inertia and the torsion-spring unfolding.

    Four panels swing from along the body to spanwise on preloaded torsion springs
    (phi(t) = preload (1 - cos(w t)), w = sqrt(k / J), latched at 90 deg); the lift
    share is the projected span fraction sin(phi) (physics/uav_flight.py).
    """

    span: float = _f(
        1.40,
        "m",
        "span of each of the two wings (reference span b)",
        "choice: close to the Coyote's 1.47 m at 5.9 kg (docs/references.md §5)",
        gt=0.1,
        le=20,
    )
    chord: float = _f(
        0.13,
        "m",
        "chord of each wing (reference chord c); panels of b/2 = 0.70 m fold along the body",
        "choice: aspect ratio 10.8 per wing, folded panel shorter than the 0.9 m body",
        gt=0.01,
        le=5,
    )
    reference_area: float = _f(
        0.364,
        "m^2",
        "reference area S: both wings, 2 b c",
        "geometry: 2 x 1.40 m x 0.13 m",
        gt=0.001,
        le=100,
    )
    inertia_deployed: tuple[float, float, float] = _f(
        (0.0868, 0.476, 0.397),
        "kg m^2",
        "principal inertia with the wings deployed (Ixx roll, Iyy yaw about the top axis, "
        "Izz pitch); linear in the deployment fraction from uav.inertia",
        "estimate: uav.inertia plus four 0.12 kg panels as uniform 0.70 m rods moved from "
        "along the body to spanwise (+0.077, +0.091, +0.012); Aerosonde-2020 Jx scaled by "
        "m b^2 gives 0.098",
    )
    panel_inertia: float = _f(
        0.0196,
        "kg m^2",
        "inertia of one wing panel about its fold pivot",
        "estimate: 0.12 kg uniform rod of 0.70 m about its end, m L^2 / 3",
        gt=0,
        le=100,
    )
    spring_stiffness: float = _f(
        0.38,
        "N m/rad",
        "torsion-spring stiffness k of a panel",
        "choice: with the preload it unfolds the wings in 0.30 s",
        gt=0,
        le=1e4,
    )
    spring_preload: float = _f(
        120.0,
        "deg",
        "spring wind-up when folded (relaxed at this angle); must exceed 45 deg",
        "choice",
        gt=45,
        le=360,
    )

    @field_validator("inertia_deployed")
    @classmethod
    def _inertia(cls, v: tuple[float, float, float]) -> tuple[float, float, float]:
        if any(not math.isfinite(x) or x <= 0 for x in v):
            raise ValueError("every principal moment must be finite and > 0")
        for a, b, c, label in ((v[0], v[1], v[2], "xx"), (v[1], v[2], v[0], "yy")):
            if a > b + c:
                raise ValueError(f"I{label} = {a:g} breaks the triangle inequality")
        if v[2] > v[0] + v[1]:
            raise ValueError(f"Izz = {v[2]:g} breaks the triangle inequality")
        return v


class FlightAero(ScenarioTable):
    """Deployed aerodynamic coefficients (reference S, b, c of [flight.wing]; per rad).

    Beard & McLain (2012) ch. 4 model: lift line blended into a flat plate beyond the
    stall by their sigmoid (eq. 4.10), drag polar C_D0 + C_L^2 / (pi e AR), linear
    moments; body axes mapped as in physics/uav_flight.py.
    """

    cl0: float = _f(
        0.23, "-", "lift coefficient at zero angle of attack C_L0", _AEROSONDE, ge=-1, le=2
    )
    cl_alpha: float = _f(
        4.571,
        "1/rad",
        "lift-curve slope C_La; Helmbold a = 5.224 per wing, rear wing x (1 - 0.25)",
        _TANDEM,
        gt=0,
        le=10,
    )
    cl_q: float = _f(
        5.63, "1/rad", "lift due to pitch rate C_Lq (per q c / 2V)", _TANDEM, ge=-50, le=50
    )
    cl_delta_e: float = _f(
        0.574,
        "1/rad",
        "lift per symmetric deflection C_Lde = C_mde c / x_rear",
        _TANDEM + " with the paper's C_mde",
        ge=-5,
        le=5,
    )
    cd0: float = _f(0.043, "-", "zero-lift (parasite) drag C_D0", _AEROSONDE + " C_D_0", gt=0, le=1)
    oswald: float = _f(
        1.0,
        "-",
        "span efficiency e on AR = b^2 / S; Aerosonde e = 0.9 times the tandem gain "
        "2 / (1 + sigma), Prandtl sigma = 0.73 at gap/span 0.07",
        "Aerosonde-2020 e; Prandtl biplane factor (Anderson, Aircraft Performance, sec. 3.5)",
        gt=0.2,
        le=2,
    )
    cd_delta_e: float = _f(
        0.0135, "1/rad", "drag per |symmetric deflection| C_Dde", _AEROSONDE, ge=0, le=1
    )
    alpha_stall: float = _f(
        14.0,
        "deg",
        "stall angle alpha0, centre of the attached/flat-plate blending; with M = 50 the "
        "lift maximum C_L = 1.04 lies at 11.3 deg",
        "choice: low-Reynolds-number airfoils reach C_Lmax ~ 1.0-1.2 at 10-14 deg (UIUC "
        "low-speed airfoil tests, Selig et al. 1995); the Aerosonde's 27 deg is not a stall",
        gt=2,
        le=40,
    )
    stall_sharpness: float = _f(
        50.0, "1/rad", "sharpness M of the blending sigmoid", _AEROSONDE + " M", gt=1, le=500
    )
    flat_plate_normal: float = _f(
        2.0,
        "-",
        "post-stall normal-force coefficient (lift 2 sin^2 a cos a, Beard & McLain eq. 4.9)",
        "Beard & McLain (2012) eq. 4.9",
        gt=0,
        le=3,
    )
    cm0: float = _f(0.0135, "-", "pitching moment at zero alpha C_m0", _AEROSONDE, ge=-1, le=1)
    cm_alpha: float = _f(
        -1.105,
        "1/rad",
        "pitch stiffness C_ma = C_La x_np / c (static margin 0.24 c)",
        _TANDEM,
        ge=-20,
        le=5,
    )
    cm_q: float = _f(-48.1, "1/rad", "pitch damping C_mq (per q c / 2V)", _TANDEM, ge=-500, le=0)
    cm_delta_e: float = _f(
        -1.5, "1/rad", "pitching moment per symmetric deflection C_mde", _PAPER, ge=-10, le=10
    )
    cy_beta: float = _f(-0.98, "1/rad", "side force per sideslip C_Yb", _AEROSONDE, ge=-10, le=1)
    cy_p: float = _f(0.0, "1/rad", "side force per roll rate C_Yp", _AEROSONDE, ge=-5, le=5)
    cy_r: float = _f(0.0, "1/rad", "side force per yaw rate C_Yr", _AEROSONDE, ge=-5, le=5)
    cy_delta_a: float = _f(
        0.075, "1/rad", "side force per differential deflection C_Yda", _AEROSONDE, ge=-5, le=5
    )
    cl_beta: float = _f(
        -0.13, "1/rad", "roll moment per sideslip (dihedral effect) C_lb", _AEROSONDE, ge=-5, le=5
    )
    cl_p: float = _f(-0.51, "1/rad", "roll damping C_lp (per p b / 2V)", _AEROSONDE, ge=-10, le=0)
    cl_r: float = _f(0.25, "1/rad", "roll moment per yaw rate C_lr", _AEROSONDE, ge=-5, le=5)
    cl_delta_a: float = _f(
        0.28, "1/rad", "roll moment per differential deflection C_lda", _PAPER, ge=-5, le=5
    )
    cn_beta: float = _f(
        0.073, "1/rad", "yaw moment per sideslip (weathercock) C_nb", _AEROSONDE, ge=-5, le=5
    )
    cn_p: float = _f(0.069, "1/rad", "yaw moment per roll rate C_np", _AEROSONDE, ge=-5, le=5)
    cn_r: float = _f(-0.095, "1/rad", "yaw damping C_nr", _AEROSONDE, ge=-10, le=5)
    cn_delta_a: float = _f(
        0.06, "1/rad", "yaw moment per differential deflection C_nda", _PAPER, ge=-5, le=5
    )


class FlightPropeller(ScenarioTable):
    """Rear pusher propeller: T = rho n^2 D^4 C_T(J), Q = rho n^2 D^5 C_Q(J), J = V/(nD).

    C_T and C_Q are the quadratic fits of the mavsim_public propeller addendum
    (McLain), non-dimensional and so transferred to this diameter; the rotor speed is
    a first-order state toward throttle x max_speed.
    """

    diameter: float = _f(
        0.30,
        "m",
        "propeller diameter (folding blades)",
        "choice: cruise at 22 m/s needs ~80 % of max_speed",
        gt=0.02,
        le=5,
    )
    ct0: float = _f(0.09357, "-", "C_T(J) = ct0 + ct1 J + ct2 J^2", _AEROSONDE, ge=0, le=1)
    ct1: float = _f(-0.06044, "-", "linear thrust-fit coefficient", _AEROSONDE, ge=-2, le=2)
    ct2: float = _f(-0.1079, "-", "quadratic thrust-fit coefficient", _AEROSONDE, ge=-2, le=2)
    cq0: float = _f(0.005230, "-", "C_Q(J) = cq0 + cq1 J + cq2 J^2", _AEROSONDE, ge=0, le=1)
    cq1: float = _f(0.004970, "-", "linear torque-fit coefficient", _AEROSONDE, ge=-1, le=1)
    cq2: float = _f(-0.01664, "-", "quadratic torque-fit coefficient", _AEROSONDE, ge=-1, le=1)
    max_speed: float = _f(
        170.0,
        "rev/s",
        "rotor speed at full throttle (10,200 rpm); static thrust 26.9 N",
        "choice: static thrust / weight ~0.5, typical of small electric UAVs",
        gt=0,
        le=2000,
    )
    spin_up_time: float = _f(
        0.15,
        "s",
        "time constant of the rotor speed (first order)",
        "choice: small brushless motor with a 12 in propeller",
        gt=0.001,
        le=10,
    )
    start_delay: float = _f(
        0.0,
        "s",
        "motor start after the wings have latched (paper phase e: the propeller starts "
        "once the wings are deployed)",
        ge=0,
        le=60,
    )
    spin_direction: Literal[1, -1] = _f(
        1, "-", "+1: propeller turns positively about the nose axis (reaction torque -Q)"
    )


class FlightControl(ScenarioTable):
    """Actuators and the pull-up law (physics/control.py); gains in coefficient units."""

    actuator_time_constant: float = _f(
        0.025,
        "s",
        "first-order time constant of each surface actuator (paper: response <= 50 ms)",
        _PAPER,
        gt=0.001,
        le=0.05,
    )
    surface_limit: float = _f(30.0, "deg", "deflection limit of each surface", _PAPER, gt=0, le=30)
    cruise_speed: float = _f(
        22.0,
        "m/s",
        "airspeed held in level flight (1.40 x the 15.7 m/s sea-level stall speed at 5.85 kg)",
        "choice",
        gt=5,
        le=100,
    )
    flight_path_gain: float = _f(
        0.8, "1/s", "K_g: commanded flight-path rate per flight-path error", "tuned", gt=0, le=20
    )
    flight_path_integral_gain: float = _f(
        0.2, "1/s^2", "K_gi: integral gain of the flight-path loop", "tuned", ge=0, le=20
    )
    integral_band: float = _f(
        5.0, "deg", "flight-path error within which the integrator is active", "tuned", gt=0, le=90
    )
    integral_leak: float = _f(
        1.0, "s", "time in which the integrator leaks away outside the band", "tuned", gt=0, le=100
    )
    load_factor_max: float = _f(
        3.0,
        "-",
        "largest load-factor command (load-factor limiting)",
        "choice: below the 4 g limit of [flight.pullup]",
        gt=1,
        le=15,
    )
    load_factor_min: float = _f(0.0, "-", "smallest load-factor command", "choice", ge=-5, lt=1)
    alpha_max: float = _f(
        9.0,
        "deg",
        "stall protection: largest angle-of-attack command (below the lift maximum)",
        "choice: 2.3 deg below the 11.3 deg lift maximum of the default lift curve",
        gt=0,
        le=40,
    )
    alpha_min: float = _f(-4.0, "deg", "smallest angle-of-attack command", "choice", ge=-40, lt=0)
    pitch_stiffness: float = _f(
        0.5,
        "1/rad",
        "K_a: pitch moment coefficient added per rad of alpha error",
        "tuned",
        ge=0,
        le=20,
    )
    pitch_damping: float = _f(
        40.0, "-", "K_q: pitch moment coefficient added per unit q c / 2V", "tuned", ge=0, le=500
    )
    roll_gain: float = _f(
        4.0, "1/s", "K_r: roll-rate command per rad of roll error", "tuned", gt=0, le=50
    )
    roll_rate_max: float = _f(120.0, "deg/s", "largest roll-rate command", "choice", gt=0, le=1000)
    roll_damping: float = _f(
        0.3,
        "-",
        "K_p: roll moment coefficient per unit p b / 2V of roll-rate error",
        "tuned",
        ge=0,
        le=20,
    )
    speed_gain: float = _f(
        0.05, "1/(m/s)", "throttle per m/s of airspeed error", "tuned", ge=0, le=10
    )
    roll_authority: float = _f(
        0.25,
        "-",
        "share of the surface limit kept for roll when pitch saturates",
        "choice",
        ge=0,
        le=1,
    )
    heading_gain: float = _f(
        1.0, "-", "K_h: bank command per rad of heading error", "tuned", ge=0, le=10
    )
    bank_max: float = _f(
        20.0, "deg", "largest bank command of the heading hold", "choice", ge=0, le=60
    )
    heading_mode: Literal["release", "fixed"] = _f(
        "release",
        "-",
        "'release': pull up in the plane of the nose and the top (body y) at release, no "
        "roll needed; 'fixed': toward heading",
    )
    heading: float = _f(
        0.0,
        "deg",
        "pull-up heading for heading_mode = 'fixed', clockwise from track +x seen from above",
        ge=-360,
        le=360,
    )
    engage_delay: float = _f(
        0.0, "s", "control-law engagement after the wings have latched", "choice", ge=0, le=60
    )


class FlightPullup(ScenarioTable):
    """Simulation horizon and the success criteria of the pull-up (analysis/pullup.py)."""

    duration: float = _f(30.0, "s", "simulated time after release", gt=0, le=1000)
    output_dt: float = _f(0.02, "s", "spacing of the output rows", gt=0, le=1)
    level_gamma: float = _f(2.0, "deg", "level flight: |flight-path angle| below this", gt=0, le=30)
    level_rate: float = _f(3.0, "deg/s", "level flight: |pitch rate| below this", gt=0, le=90)
    level_dwell: float = _f(1.0, "s", "level flight: both must hold this long", ge=0, le=60)
    load_factor_limit: float = _f(
        4.0,
        "-",
        "structural load-factor limit; exceeding it fails the pull-up",
        "choice: typical small-UAV limit (no published value for the vehicle)",
        gt=1,
        le=20,
    )
    min_height: float = _f(
        20.0,
        "m",
        "a pull-up whose lowest point is below this height above ground fails",
        "choice",
        ge=0,
        le=5000,
    )
    method: Literal["RK45", "DOP853", "RK23", "Radau", "LSODA"] = _f(
        "RK45", "-", "solve_ivp method"
    )
    rtol: float = _f(1e-6, "-", "relative tolerance", gt=0, le=0.1)
    atol: float = _f(1e-6, "-", "absolute tolerance", gt=0, le=1)
    max_step: float = _f(0.1, "s", "largest step", gt=0, le=10)


class FlightSpec(ScenarioTable):
    """The UAV after release: wings, aerodynamics, propeller, control and the pull-up."""

    wing: FlightWing = Field(default_factory=FlightWing, description="tandem wings")
    aero: FlightAero = Field(default_factory=FlightAero, description="deployed aerodynamics")
    propeller: FlightPropeller = Field(default_factory=FlightPropeller, description="propeller")
    control: FlightControl = Field(default_factory=FlightControl, description="control law")
    pullup: FlightPullup = Field(default_factory=FlightPullup, description="pull-up criteria")

    @model_validator(mode="after")
    def _protection_below_stall(self) -> FlightSpec:
        if self.control.alpha_max >= self.aero.alpha_stall:
            raise ValueError(
                f"flight.control.alpha_max ({self.control.alpha_max:g} deg) must be below "
                f"flight.aero.alpha_stall ({self.aero.alpha_stall:g} deg)"
            )
        if self.control.load_factor_max > self.pullup.load_factor_limit:
            raise ValueError(
                f"flight.control.load_factor_max ({self.control.load_factor_max:g}) must not "
                f"exceed flight.pullup.load_factor_limit ({self.pullup.load_factor_limit:g})"
            )
        return self
