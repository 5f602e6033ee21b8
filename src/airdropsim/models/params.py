"""Pack a :class:`~airdropsim.scenario.schema.Scenario` into the flat parameter vector.

This is the only place that reads the scenario for the equations of motion; the
compiled kernels see numbers only (see ``layout.py`` for the names).
"""

from __future__ import annotations

import math

import numpy as np

from airdropsim.models import layout as L
from airdropsim.physics.atmosphere import isa_density
from airdropsim.physics.canopy import (
    MODE_DIRECTIONS,
    STABILITY_FLAT_CIRCULAR,
    STABILITY_STABLE,
)
from airdropsim.physics.canopy_modes import modal_scale_factors
from airdropsim.physics.wind import steady_wind_vector
from airdropsim.scenario.schema import Scenario


def chute_geometry(scenario: Scenario) -> dict[str, float]:
    """Derived canopy geometry and inertia.

    The canopy is a thin hemispherical shell of radius ``D0/2`` (inertia ``2/3 m R^2``
    about its axis and ``5/12 m R^2`` transverse about its centroid, Meriam &
    Kraige); the chute's mass centre is put at the canopy centre, ``riser_length +
    canopy_offset_ratio * D0`` behind the joint.
    """
    ch = scenario.parachute
    r = 0.5 * ch.diameter
    l_canopy = ch.riser_length + ch.canopy_offset_ratio * ch.diameter
    return {
        "area": math.pi * r * r,
        "i_ax": 2.0 / 3.0 * ch.mass * r * r,
        "i_tr": 5.0 / 12.0 * ch.mass * r * r,
        "l_canopy": l_canopy,
    }


def pack_params(scenario: Scenario) -> np.ndarray:
    """Return the parameter vector (``layout.N_PARAMS``) of all three models."""
    p = np.zeros(L.N_PARAMS)
    uav, brg, ch = scenario.uav, scenario.bearing, scenario.parachute
    modes = ch.modes
    geo = chute_geometry(scenario)
    p[L.P_M_UAV] = uav.mass
    p[L.P_I_UAV : L.P_I_UAV + 3] = uav.inertia
    p[L.P_M_BEARING] = brg.mass
    p[L.P_I_BEARING_AX] = brg.inertia_axial
    p[L.P_I_BEARING_TR] = brg.inertia_transverse
    p[L.P_L_BEARING] = brg.offset
    p[L.P_L_JOINT] = brg.joint_offset
    p[L.P_M_CHUTE] = ch.mass
    p[L.P_I_CHUTE_AX] = geo["i_ax"]
    p[L.P_I_CHUTE_TR] = geo["i_tr"]
    p[L.P_L_CHUTE] = geo["l_canopy"]
    p[L.P_L_ADDED] = geo["l_canopy"]
    # m_added and its inertia depend on the local density: the RHS fills them.
    p[L.P_GRAVITY] = scenario.atmosphere.gravity
    a = uav.aero
    p[L.P_UAV_LENGTH] = uav.length
    p[L.P_UAV_DIAMETER] = uav.diameter
    p[L.P_UAV_CA] = a.axial_coefficient
    p[L.P_UAV_CNA] = a.normal_force_slope
    p[L.P_UAV_CDC] = a.crossflow_drag
    p[L.P_UAV_XCP] = a.centre_of_pressure
    p[L.P_UAV_CMQ] = a.pitch_damping
    p[L.P_UAV_CLP] = a.roll_damping
    p[L.P_CH_AREA] = geo["area"]
    p[L.P_CH_DIAMETER] = ch.diameter
    p[L.P_CH_CD0] = ch.drag_coefficient
    stable = ch.stability == "stable"
    p[L.P_CH_CNA] = ch.normal_force_slope if stable else ch.flat_circular_slope
    p[L.P_CH_STABILITY] = STABILITY_STABLE if stable else STABILITY_FLAT_CIRCULAR
    p[L.P_CH_TRIM] = math.radians(ch.trim_angle)
    p[L.P_CH_CM0] = ch.moment_coefficient
    p[L.P_CH_APPARENT] = 1.0 if ch.apparent_mass else 0.0
    p[L.P_CH_POROSITY] = ch.porosity
    p[L.P_CH_AI_FACTOR] = ch.apparent_inertia_factor
    p[L.P_BEARING_FRICTION] = brg.friction
    p[L.P_CH_INFLATED_RATIO] = ch.inflated_diameter_ratio
    p[L.P_MODES_ON] = 1.0 if modes.enabled else 0.0
    p[L.P_ETA_ASYM] = modes.eta_asym
    _pack_modes(p, scenario)
    p[L.P_PACK_CDS] = scenario.inflation.pack_drag_area
    _pack_rigid(p, scenario, geo)
    return p


def ejection_dynamic_pressure(scenario: Scenario) -> float:
    """Dynamic pressure of the ejection airspeed at the ejection height, Pa (0 in vacuum).

    The airspeed is the deployment velocity less the steady wind (without shear); with a
    wind profile, which replaces the steady wind (``Wind.steady_speed`` is 0, as the wind
    the integrator flies), the deployment velocity itself (the profile's own wind is not
    read here).
    """
    if scenario.atmosphere.model == "vacuum":
        return 0.0
    d, w = scenario.deployment, scenario.wind
    v = np.array([d.horizontal_speed, -d.descent_rate, d.cross_track_speed])
    v_air = v - np.asarray(steady_wind_vector(w.steady_speed, w.from_heading))
    rho = float(isa_density(d.altitude + scenario.atmosphere.ground_elevation))
    return 0.5 * rho * float(v_air @ v_air)


def _pack_modes(p: np.ndarray, scenario: Scenario) -> None:
    """The modal data carried from the reference canopy to this one (canopy_modes.py).

    The frequencies are packed at the ejection dynamic pressure (``P_MODE_QBAR``), where
    the modal equilibrium of the initial state is found; at run time the stiffness
    follows the canopy's own dynamic pressure.  Without air the reference pressure is
    used (the modes are then unloaded and unstiffened).
    """
    modes = scenario.parachute.modes
    qbar = ejection_dynamic_pressure(scenario)
    if qbar <= 0.0:
        qbar = modes.reference_dynamic_pressure
    k = modal_scale_factors(
        scenario.parachute.diameter,
        modes.reference_diameter,
        qbar,
        modes.reference_dynamic_pressure,
    )
    p[L.P_MODE_QBAR] = qbar
    p[L.P_OMEGA_N : L.P_OMEGA_N + 6] = 2.0 * np.pi * k["frequency"] * np.asarray(modes.frequency)
    p[L.P_ZETA : L.P_ZETA + 6] = modes.damping_ratio
    p[L.P_MODAL_MASS : L.P_MODAL_MASS + 6] = k["mass"] * np.asarray(modes.modal_mass)
    c = k["coupling"]
    p[L.P_ETA : L.P_ETA + 6] = c * np.asarray(modes.eta)
    p[L.P_CD_I : L.P_CD_I + 6] = c * np.asarray(modes.drag_coupling)
    p[L.P_CDR_I : L.P_CDR_I + 6] = c * np.asarray(modes.drag_rate_coupling)
    p[L.P_CL_I : L.P_CL_I + 6] = c * np.asarray(modes.lift_coupling)
    p[L.P_CM_I : L.P_CM_I + 6] = c * np.asarray(modes.moment_coupling)
    p[L.P_MODE_DIR : L.P_MODE_DIR + 6] = [MODE_DIRECTIONS[d] for d in modes.direction]
    p[L.P_PARTICIPATION : L.P_PARTICIPATION + 6] = modes.participation


def _pack_rigid(p: np.ndarray, scenario: Scenario, geo: dict[str, float]) -> None:
    """Locked, in-line configuration: UAV ahead, bearing, then the chute behind."""
    uav, brg, ch = scenario.uav, scenario.bearing, scenario.parachute
    # positions along the body x axis measured from the UAV mass centre
    x_b = -brg.offset
    x_c = -(brg.joint_offset + geo["l_canopy"])
    m_tot = uav.mass + brg.mass + ch.mass
    x_cm = (brg.mass * x_b + ch.mass * x_c) / m_tot
    i_ax = uav.inertia[0] + brg.inertia_axial + geo["i_ax"]
    i_tr = (
        0.5 * (uav.inertia[1] + uav.inertia[2])
        + uav.mass * x_cm**2
        + brg.inertia_transverse
        + brg.mass * (x_b - x_cm) ** 2
        + geo["i_tr"]
        + ch.mass * (x_c - x_cm) ** 2
    )
    p[L.P_RB_X_UAV] = -x_cm
    p[L.P_RB_X_CANOPY] = x_c - x_cm
    p[L.P_RB_I_AX] = i_ax
    p[L.P_RB_I_TR] = i_tr
    p[L.P_M_TOTAL] = m_tot
