"""The hand-offs of the airdrop: how each phase's start state is built from the last end.

Every function here maps numbers to numbers (a state and parameters at an event to the
next model's state and parameters); the phase plans of ``integrate/plan.py`` call them.

* :func:`ejection_state`: the folded UAV with the stowed pack, one free rigid body, at
  the ``[deployment]`` state;
* :func:`line_stretch_state`: the pack leaves the tail (``inflation.pack_ejection_speed``
  rearward) and trails on its own drag (``models/pack.py``);
* :func:`line_stretch_handoff`: the plastic snatch at line stretch (the pack's radial
  velocity relative to the riser joint removed, momentum of UAV, bearing and pack kept,
  the tangential relative velocity becoming the chute's swing rate) and the reduced-order
  inflation schedule ``t_f = n D0 / V_ls`` (Knacke);
* :func:`flight_start`: the cut: the UAV alone with its own state, the wings' clock and
  the pull-up law started (``models/flight.py``);
* :func:`folded_fall_state`: the cut for the folded fall, the UAV alone as a free rigid
  body (``uav_only_params``);
* :func:`initial_state_from_inflated`: an externally computed inflated state (the paper's
  LS-DYNA hand-off).

References
----------
Knacke, T. W., *Parachute Recovery Systems Design Manual*, NWC TP 6575, 1992, sec. 5
(deployment: the pack trails on its drag until line stretch; the filling time) and sec. 6
(the snatch force at line stretch).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from airdropsim.models import flight as flight_model
from airdropsim.models import layout as L
from airdropsim.models.deployment import deployment_attitude, deployment_velocity
from airdropsim.models.flight_params import initial_flight_state, pack_flight_params
from airdropsim.models.linalg import cross3
from airdropsim.models.registry import MODELS
from airdropsim.models.stages import stage_inflation
from airdropsim.models.uav_state import UavState
from airdropsim.physics.environment import Environment, air_density, wind_velocity
from airdropsim.physics.rotation import quat_from_pitch_yaw_roll
from airdropsim.scenario.inflated_state import InflatedState
from airdropsim.scenario.schema import Scenario

__all__ = [
    "FlightStart",
    "Handoff",
    "canopy_debris_params",
    "ejection_state",
    "flight_start",
    "folded_fall_state",
    "free_uav_params",
    "initial_state_from_inflated",
    "line_stretch_handoff",
    "line_stretch_state",
    "uav_only_params",
]

_RIGID = MODELS["rigid"]
_PACK = MODELS["pack"]


# ------------------------------------------------------------- derived parameters
def free_uav_params(p: np.ndarray, pack_mass: float = 0.0) -> np.ndarray:
    """Parameter vector of the rigid kernel for the UAV alone (with its bearing).

    The rigid model's composite properties (``params._pack_rigid``) rebuilt for UAV +
    bearing (+ a stowed canopy pack of ``pack_mass`` at the riser joint); the canopy
    area and apparent mass are zero, so only the folded-UAV loads act.
    """
    q = p.copy()
    m_u, m_b = p[L.P_M_UAV], p[L.P_M_BEARING]
    x_b, x_pk = -p[L.P_L_BEARING], -p[L.P_L_JOINT]
    m_t = m_u + m_b + pack_mass
    x_cm = (m_b * x_b + pack_mass * x_pk) / m_t
    iyy, izz = p[L.P_I_UAV + 1], p[L.P_I_UAV + 2]
    q[L.P_RB_X_UAV] = -x_cm
    q[L.P_RB_X_CANOPY] = x_pk - x_cm
    q[L.P_RB_I_AX] = p[L.P_I_UAV] + p[L.P_I_BEARING_AX]
    q[L.P_RB_I_TR] = (
        0.5 * (iyy + izz)
        + m_u * x_cm**2
        + p[L.P_I_BEARING_TR]
        + m_b * (x_b - x_cm) ** 2
        + pack_mass * (x_pk - x_cm) ** 2
    )
    q[L.P_M_TOTAL] = m_t
    q[L.P_CH_AREA] = 0.0
    q[L.P_CH_APPARENT] = 0.0
    q[L.P_INFL_TF] = 0.0
    return q


def uav_only_params(p: np.ndarray) -> np.ndarray:
    """Parameter vector(s) of the folded UAV alone after the cut (the folded fall).

    ``p`` is (``N_PARAMS``,) or (n, ``N_PARAMS``); a copy is returned.  The link bearing
    leaves with the parachute (the paper's release cuts the riser and the straps, phase
    d), so the UAV falls clean: mass and inertia the UAV's (transverse ``(Iyy + Izz) /
    2``: the rigid kernel is axisymmetric, exact for the reference UAV whose ``Iyy =
    Izz``), the body point its mass centre, no canopy (zero area, no apparent mass).
    """
    q = np.array(p, dtype=float, copy=True)
    one = q.ndim == 1
    q = np.atleast_2d(q)
    m_uav = q[:, L.P_M_UAV]
    i_uav = q[:, L.P_I_UAV : L.P_I_UAV + 3]
    q[:, L.P_M_TOTAL] = m_uav
    q[:, L.P_RB_I_AX] = i_uav[:, 0]
    q[:, L.P_RB_I_TR] = 0.5 * (i_uav[:, 1] + i_uav[:, 2])
    q[:, L.P_RB_X_UAV] = 0.0
    q[:, L.P_RB_X_CANOPY] = 0.0
    q[:, L.P_CH_AREA] = 0.0
    q[:, L.P_CH_APPARENT] = 0.0
    q[:, L.P_MODES_ON] = 0.0
    return q[0] if one else q


def canopy_debris_params(p: np.ndarray) -> np.ndarray:
    """Point-mass parameters of the released canopy (its drag and apparent mass).

    The bearing leaves with the canopy (the release cuts the riser and the straps), so
    the drifting mass is the chute's plus the bearing's.
    """
    q = p.copy()
    q[L.P_M_TOTAL] = p[L.P_M_CHUTE] + p[L.P_M_BEARING]
    q[L.P_UAV_CA] = 0.0
    q[L.P_INFL_TF] = 0.0
    return q


# ------------------------------------------------------------------ the hand-offs
def ejection_state(scenario: Scenario, p_stowed: np.ndarray) -> np.ndarray:
    """Rigid state (``p_stowed``: :func:`free_uav_params` with the pack) at ejection."""
    u0 = UavState(
        np.array([0.0, scenario.deployment.altitude, 0.0]),
        deployment_attitude(scenario),
        deployment_velocity(scenario),
        np.zeros(3),
    )
    return _RIGID.from_uav(u0, None, None, p_stowed)


def line_stretch_state(
    scenario: Scenario, y_ejection: np.ndarray, p_stowed: np.ndarray, p_free: np.ndarray
) -> np.ndarray:
    """State of the line-stretch model (``models/pack.py``) when the pack leaves the tail.

    The pack starts at the riser joint with the joint's velocity plus
    ``inflation.pack_ejection_speed`` rearward along the UAV axis.
    """
    u = _RIGID.uav_state(y_ejection, p_stowed)
    l_joint = p_free[L.P_L_JOINT]
    c = u.dcm
    r_j = u.r - l_joint * c[:, 0]
    v_j = u.v + cross3(c @ u.w, -l_joint * c[:, 0])
    pk = np.concatenate([r_j, v_j - scenario.inflation.pack_ejection_speed * c[:, 0]])
    return np.concatenate([_RIGID.from_uav(u, None, None, p_free), pk])


@dataclass
class Handoff:
    """The descent's start at line stretch (:func:`line_stretch_handoff`)."""

    y: np.ndarray  # descent-model state after the snatch
    p: np.ndarray  # descent parameters with the inflation schedule
    fill_time: float  # s (0: inflated at line stretch)
    line_stretch: dict[str, Any]
    inflation: dict[str, Any]


def line_stretch_handoff(
    scenario: Scenario,
    model: str,
    p: np.ndarray,
    p_free: np.ndarray,
    y_pack: np.ndarray,
    t: float,
    env: Environment,
) -> Handoff:
    """Snatch at line stretch and the inflation schedule: the descent model's start.

    ``y_pack`` is the line-stretch state at the event time ``t``; ``p`` the scenario's
    packed parameters.  The filling time is ``inflation.fill_time`` or Knacke's
    ``n D0 / V_ls`` with the airspeed at line stretch.
    """
    s, infl = scenario, scenario.inflation
    u = _PACK.uav_state(y_pack, p_free)
    u, axis, omega_c, snatch = _snatch(
        u, y_pack[L.PK_R : L.PK_R + 3], y_pack[L.PK_V : L.PK_V + 3], p
    )
    wind = wind_velocity(env, t, u.r[1])
    v_ls = float(np.linalg.norm(u.v - wind))
    rho = float(air_density(env, float(u.r[1])))
    line_stretch = {
        "t": t,
        "height": float(u.r[1]),
        "airspeed": v_ls,
        "density": rho,
        "dynamic_pressure": 0.5 * rho * v_ls**2,
        "line_length": float(p[L.P_L_ADDED]),
        **snatch,
    }
    p_main = p.copy()
    t_fill = 0.0
    if infl.model == "reduced_order":
        # the first canopy stage's opening (the single canopy's rule without stages)
        opening = stage_inflation(s, 0, max(v_ls, 0.1))
        t_fill = opening.fill_time
        p_main[L.P_INFL_T0] = t
        p_main[L.P_INFL_TF] = t_fill
        p_main[L.P_INFL_EXP] = opening.growth_exponent
        p_main[L.P_INFL_F0] = opening.initial_fraction
        p_main[L.P_INFL_MOMENTUM] = 1.0 if infl.added_mass_momentum else 0.0
    inflation = {
        "model": infl.model,
        "t_line_stretch": t,
        "fill_time": t_fill,
        "growth_exponent": float(p_main[L.P_INFL_EXP]) if t_fill > 0 else infl.growth_exponent,
        "initial_area_fraction": (
            float(p_main[L.P_INFL_F0]) if t_fill > 0 else infl.initial_area_fraction
        ),
        "fill_constant": infl.fill_constant if infl.fill_time <= 0 else None,
        "drag_area": float(p[L.P_CH_CD0] * p[L.P_CH_AREA]),
        "system_mass": float(p[L.P_M_TOTAL]),
        "opening_force_coefficient": infl.opening_force_coefficient,
    }
    y = MODELS[model].from_uav(u, axis, omega_c, p_main)
    return Handoff(y, p_main, t_fill, line_stretch, inflation)


def _snatch(u: UavState, r_pack, v_pack, p):
    """Plastic snatch at line stretch: returns the new UAV state, chute axis and rate."""
    c = u.dcm
    w_g = c @ u.w
    b_x = c[:, 0]
    l_joint = p[L.P_L_JOINT]
    r_j = u.r - l_joint * b_x
    v_j = u.v + cross3(w_g, -l_joint * b_x)
    d = r_j - r_pack
    length = float(np.linalg.norm(d))
    e = d / length  # chute axis: from the canopy toward the payload
    v_rel = v_pack - v_j
    vr = float(v_rel @ e)  # < 0 while the pack moves away from the joint
    big = p[L.P_M_UAV] + p[L.P_M_BEARING]
    small = p[L.P_M_CHUTE]
    u_new = UavState(u.r.copy(), u.e.copy(), u.v + (small / (small + big)) * vr * e, u.w.copy())
    v_t = v_rel - vr * e
    omega = cross3(v_t, e) / length + (w_g @ e) * e
    info = {
        "relative_speed": abs(vr),
        "snatch_impulse": small * big / (small + big) * abs(vr),
        "tangential_speed": float(np.linalg.norm(v_t)),
    }
    return u_new, e, omega, info


@dataclass
class FlightStart:
    """The flight model from the riser cut on (:func:`flight_start`).

    ``p`` carries the cut time as the release time (the torsion-spring clock of the
    wings, the motor start and the control engagement run from it); ``y`` is the UAV's
    own state.
    """

    p: np.ndarray
    y: np.ndarray
    t_cut: float
    t_latch: float
    t_engage: float
    alpha_stall: float  # deg
    release_state: dict[str, Any]


def flight_start(scenario: Scenario, u: UavState, t_cut: float) -> FlightStart:
    """The flight model's parameters and state at the cut (module docstring)."""
    release_state = u.release_state(t_cut)
    p = pack_flight_params(scenario, release_state)
    return FlightStart(
        p,
        initial_flight_state(release_state),
        float(t_cut),
        float(t_cut) + float(p[flight_model.FP_T_DEPLOY]),
        float(t_cut) + float(p[flight_model.FP_ENGAGE]),
        math.degrees(float(p[flight_model.FP_ALPHA_CLMAX])),
        release_state,
    )


def folded_fall_state(u: UavState, p_fall: np.ndarray, falls_as: str) -> np.ndarray:
    """State of the folded UAV alone at the cut: its own motion in ``falls_as``'s layout.

    Mass properties jump at the cut (canopy, bearing and apparent mass leave),
    velocities do not: the cut is an impulse-free separation.
    """
    return MODELS[falls_as].from_uav(u, None, None, p_fall)


def initial_state_from_inflated(
    scenario: Scenario,
    model: str,
    state: InflatedState,
    p: np.ndarray | None = None,
    env: Environment | None = None,
) -> np.ndarray:
    """Initial state of ``model`` from an externally computed inflated state.

    The chute axis comes from the canopy position (which must lie at the model's
    canopy distance from the riser joint, within 5 % + 5 cm), else the chute trails
    in line.  Modes not given start at static equilibrium (``modes.initial =
    "equilibrium"``) or undeformed.  The rigid and point-mass models use the UAV state
    only.  ``p`` and ``env`` default to the scenario's parameters and steady air.

    Raises
    ------
    airdropsim.scenario.errors.ScenarioError
        If the canopy position does not fit the scenario's riser geometry.
    """
    from airdropsim.models.air import environment
    from airdropsim.models.params import pack_params
    from airdropsim.scenario.errors import ScenarioError

    p = pack_params(scenario) if p is None else p
    env = environment(scenario, 0.0) if env is None else env

    e = quat_from_pitch_yaw_roll(*np.radians(state.uav_attitude))
    u = UavState(
        np.asarray(state.uav_position, dtype=float),
        e,
        np.asarray(state.uav_velocity, dtype=float),
        np.radians(state.uav_angular_rate),
    )
    c_nb = u.dcm
    axis = -c_nb[:, 0]
    if state.chute_position is not None:
        r_joint = u.r - p[L.P_L_JOINT] * c_nb[:, 0]
        d = r_joint - np.asarray(state.chute_position, dtype=float)
        dist = float(np.linalg.norm(d))
        expected = p[L.P_L_ADDED]
        if abs(dist - expected) > 0.05 * expected + 0.05:
            raise ScenarioError(
                f"{state.source}: chute position is {dist:.3f} m from the riser joint; the "
                f"scenario's riser_length + canopy_offset_ratio D0 puts the canopy centre at "
                f"{expected:.3f} m"
            )
        axis = d / dist
    omega = None if state.chute_angular_rate is None else np.radians(state.chute_angular_rate)
    spec = MODELS[model]
    y = spec.from_uav(
        u,
        axis,
        omega,
        p,
        bearing_angle=math.radians(state.bearing_angle),
        bearing_rate=math.radians(state.bearing_rate),
        modal_q=state.modal_q,
        modal_qdot=state.modal_qdot,
    )
    modes = scenario.parachute.modes
    if (
        spec.equilibrium is not None
        and state.modal_q is None
        and modes.enabled
        and modes.initial == "equilibrium"
    ):
        spec.equilibrium(y, p, env, float(state.t))
    return y
