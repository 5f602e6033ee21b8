"""The three fidelities behind one interface (MODEL.md section 4).

Each :class:`Model` knows its compiled right-hand side, how to build its initial
state from a scenario, where the UAV is, and how to turn states into output columns.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from airdropsim.models import layout as L
from airdropsim.models import multibody, pointmass, rigid
from airdropsim.physics.rotation import (
    dcm_to_pitch_yaw_roll,
    quat_from_pitch_yaw_roll,
    quat_multiply,
    quat_to_dcm,
)
from airdropsim.physics.wind import pack_wind_params
from airdropsim.scenario.schema import Scenario

MODEL_NAMES = ("multibody", "rigid", "pointmass")


class ModelError(ValueError):
    """Unknown model name."""


@dataclass(frozen=True)
class Model:
    """One fidelity level."""

    name: str
    rhs: Callable
    state_size: int
    initial_state: Callable[[Scenario, np.ndarray], np.ndarray]
    positions: Callable[[np.ndarray, np.ndarray], dict]
    uav_height_index: int | None  # state index of the UAV's height, if direct


def wind_params(scenario: Scenario) -> np.ndarray:
    """Flat wind parameter vector read by the compiled wind evaluator.

    Steady wind with its shear profile, the 1-cos gust and the turbulence switch (the
    turbulence samples themselves are the table of :func:`turbulence_table`).
    """
    w = scenario.wind
    return pack_wind_params(
        speed=w.speed,
        from_heading_deg=w.from_heading,
        shear_model=w.shear,
        shear_ref_height=w.reference_height,
        shear_alpha=w.shear_exponent,
        shear_z0=w.roughness_length,
        gust_amplitude=w.gust_amplitude,
        gust_start_time=w.gust_start,
        gust_duration=w.gust_duration,
        gust_direction=w.gust_direction,
        turbulence=w.turbulence != "none",
    )


def no_turbulence() -> tuple[float, float, np.ndarray]:
    """Turbulence table arguments for a run without turbulence."""
    return 0.0, 1.0, np.zeros((1, 3))


#: Sample spacing of the turbulence table, s (10 Hz Nyquist, far above the Dryden
#: break frequencies V / (2 pi L) ~ 0.005-0.1 Hz of a descent; linear in between).
TURBULENCE_DT = 0.05


def turbulence_settings(scenario: Scenario) -> dict[str, float | str]:
    """Height, airspeed and Dryden parameters the scenario's turbulence is built with.

    The MIL-F-8785C scales and intensities are taken at ``wind.turbulence_height``
    (0: the ejection altitude) and the frozen field is flown at
    ``wind.turbulence_airspeed`` (0: the steady descent rate there, the speed of the
    parachute through the air mass).
    """
    from airdropsim.models import pointmass
    from airdropsim.models.params import pack_params
    from airdropsim.physics.atmosphere import isa_density
    from airdropsim.physics.wind import dryden_parameters

    w = scenario.wind
    height = w.turbulence_height if w.turbulence_height > 0 else scenario.deployment.altitude
    airspeed = w.turbulence_airspeed
    if airspeed <= 0:
        rho = (
            0.0
            if scenario.atmosphere.model == "vacuum"
            else float(isa_density(height + scenario.atmosphere.ground_elevation))
        )
        p = pack_params(scenario)
        airspeed = (
            math.sqrt(2.0 * p[L.P_M_TOTAL] * p[L.P_GRAVITY] / (rho * pointmass.drag_area(p)))
            if rho > 0
            else 10.0
        )
    out: dict[str, float | str] = {"height": height, "airspeed": airspeed}
    if w.turbulence != "none":
        names = ("sigma_u", "sigma_v", "sigma_w", "length_u", "length_v", "length_w")
        values = dryden_parameters(height, w.turbulence, w.w20 if w.w20 > 0 else None)
        out.update(dict(zip(names, values, strict=True)))
        out["severity"] = w.turbulence
    return out


def turbulence_table(
    scenario: Scenario, duration: float | None = None, dt: float = TURBULENCE_DT
) -> tuple[float, float, np.ndarray]:
    """The seeded Dryden turbulence table ``(t0, dt, table)`` of the scenario.

    ``wind.turbulence = "none"`` gives :func:`no_turbulence`.  Otherwise the
    MIL-F-8785C Dryden gusts (``physics.wind.dryden_series``: exact discretisation,
    stationary start) at the height and airspeed of :func:`turbulence_settings`, drawn
    from ``numpy.random.default_rng(wind.turbulence_seed)`` (never a global seed), with
    u along the mean wind (along track +x in calm air), v to its right and w down,
    rotated into the ground frame; ``duration`` (default ``integrator.t_end``) plus 1 s
    is covered from t = 0, and ``wind_at`` holds the last row beyond.  The same table
    acts at every body: the frozen field is correlated over its scale lengths (tens to
    hundreds of metres), far more than the 2 m between the UAV and the canopy.
    """
    from airdropsim.physics.wind import dryden_series, gust_uvw_to_ground

    w = scenario.wind
    if w.turbulence == "none":
        return no_turbulence()
    settings = turbulence_settings(scenario)
    length = (scenario.integrator.t_end if duration is None else float(duration)) + 1.0
    rng = np.random.default_rng(w.turbulence_seed)
    params = tuple(
        float(settings[k])
        for k in ("sigma_u", "sigma_v", "sigma_w", "length_u", "length_v", "length_w")
    )
    _, uvw = dryden_series(rng, length, dt, float(settings["airspeed"]), params)
    toward = (w.from_heading + 180.0) if w.speed > 0 else 0.0
    return 0.0, float(dt), np.ascontiguousarray(gust_uvw_to_ground(uvw, toward))


def deployment_velocity(scenario: Scenario) -> np.ndarray:
    """Ground-frame velocity at ejection, m/s."""
    d = scenario.deployment
    return np.array([d.horizontal_speed, -d.descent_rate, d.cross_track_speed])


def deployment_attitude(scenario: Scenario) -> np.ndarray:
    """UAV quaternion (ground -> body) at ejection."""
    d = scenario.deployment
    return quat_from_pitch_yaw_roll(
        math.radians(d.pitch), math.radians(d.yaw), math.radians(d.roll)
    )


def _multibody_initial(scenario: Scenario, p: np.ndarray) -> np.ndarray:
    d = scenario.deployment
    y = np.zeros(L.MULTIBODY_STATE_SIZE)
    y[L.S_R_UAV + 1] = d.altitude
    q = deployment_attitude(scenario)
    y[L.S_Q_UAV : L.S_Q_UAV + 4] = q
    y[L.S_Q_CHUTE : L.S_Q_CHUTE + 4] = quat_multiply(
        quat_from_pitch_yaw_roll(math.radians(d.chute_pitch), 0.0, 0.0),
        quat_from_pitch_yaw_roll(0.0, math.radians(d.chute_yaw), 0.0),
    )
    c_nb = np.empty((3, 3))
    quat_to_dcm(q, c_nb)
    y[L.S_V_UAV : L.S_V_UAV + 3] = c_nb.T @ deployment_velocity(scenario)
    modes = scenario.parachute.modes
    if modes.enabled and modes.initial == "equilibrium":
        _modal_equilibrium(y, p, wind_params(scenario))
    return y


def _modal_equilibrium(y: np.ndarray, p: np.ndarray, wp: np.ndarray, iterations: int = 8) -> None:
    """Set the modal displacements to their static equilibrium under the initial load.

    Fixed-point iteration ``q <- q + q''(q) / w^2`` (the load depends weakly on ``q``
    through the incidence shift).
    """
    omega2 = p[L.P_OMEGA_N : L.P_OMEGA_N + 6] ** 2
    t0, dt, table = no_turbulence()
    d = np.empty_like(y)
    for _ in range(iterations):
        multibody.rhs(0.0, y, p, wp, t0, dt, table, d)
        y[L.S_MODE_Q : L.S_MODE_Q + 6] += d[L.S_MODE_QD : L.S_MODE_QD + 6] / omega2


def _rigid_initial(scenario: Scenario, p: np.ndarray) -> np.ndarray:
    d = scenario.deployment
    y = np.zeros(L.RIGID_STATE_SIZE)
    q = deployment_attitude(scenario)
    c_nb = np.empty((3, 3))
    quat_to_dcm(q, c_nb)
    # the UAV mass centre starts at the origin's vertical, as in the multibody model
    y[L.R_R_CM : L.R_R_CM + 3] = np.array([0.0, d.altitude, 0.0]) - p[L.P_RB_X_UAV] * c_nb[:, 0]
    y[L.R_Q : L.R_Q + 4] = q
    y[L.R_V : L.R_V + 3] = c_nb.T @ deployment_velocity(scenario)
    return y


def _pointmass_initial(scenario: Scenario, p: np.ndarray) -> np.ndarray:
    y = np.zeros(L.POINTMASS_STATE_SIZE)
    y[L.M_R + 1] = scenario.deployment.altitude
    y[L.M_V : L.M_V + 3] = deployment_velocity(scenario)
    return y


MODELS: dict[str, Model] = {
    "multibody": Model(
        "multibody",
        multibody.rhs,
        L.MULTIBODY_STATE_SIZE,
        _multibody_initial,
        multibody.positions,
        L.S_R_UAV + 1,
    ),
    "rigid": Model("rigid", rigid.rhs, L.RIGID_STATE_SIZE, _rigid_initial, rigid.positions, None),
    "pointmass": Model(
        "pointmass",
        pointmass.rhs,
        L.POINTMASS_STATE_SIZE,
        _pointmass_initial,
        pointmass.positions,
        L.M_R + 1,
    ),
}


def get_model(name: str) -> Model:
    """The model called ``name`` (one of :data:`MODEL_NAMES`)."""
    try:
        return MODELS[name]
    except KeyError:
        raise ModelError(f"--model: unknown model {name!r}; choose one of {MODEL_NAMES}") from None


def uav_height(model: Model, y: np.ndarray, p: np.ndarray) -> float:
    """Height of the UAV mass centre above ground for one state."""
    if model.uav_height_index is not None:
        return float(y[model.uav_height_index])
    c = np.empty((3, 3))
    quat_to_dcm(y[L.R_Q : L.R_Q + 4], c)
    return float(y[L.R_R_CM + 1] + p[L.P_RB_X_UAV] * c[1, 0])


def uav_velocity(model: Model, y: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Ground-frame velocity of the UAV mass centre for states (n, size)."""
    n = y.shape[0]
    out = np.empty((n, 3))
    c = np.empty((3, 3))
    for i in range(n):
        if model.name == "multibody":
            quat_to_dcm(y[i, L.S_Q_UAV : L.S_Q_UAV + 4], c)
            out[i] = c @ y[i, L.S_V_UAV : L.S_V_UAV + 3]
        elif model.name == "rigid":
            quat_to_dcm(y[i, L.R_Q : L.R_Q + 4], c)
            w = y[i, L.R_W : L.R_W + 3]
            v_u = y[i, L.R_V : L.R_V + 3] + np.cross(w, [p[L.P_RB_X_UAV], 0.0, 0.0])
            out[i] = c @ v_u
        else:
            out[i] = y[i, L.M_V : L.M_V + 3]
    return out


def attitude(model: Model, y: np.ndarray, positions: dict, v_uav: np.ndarray) -> dict:
    """UAV attitude columns (radians) and body angular rate (rad/s)."""
    if model.name == "pointmass":
        # aligned with the flight path: nose along the velocity, no roll, in the same
        # Z-Y-X chart as the other models (nose = (cos p cos y, sin p cos y, -sin y)),
        # which is regular at nose-down
        speed = np.linalg.norm(v_uav, axis=1, keepdims=True)
        nose = v_uav / np.where(speed > 0, speed, 1.0)
        yaw = np.arcsin(np.clip(-nose[:, 2], -1.0, 1.0))
        pitch = np.arctan2(nose[:, 1], nose[:, 0])
        return {"pitch": pitch, "yaw": yaw, "roll": np.zeros_like(pitch), "nose": nose}
    dcm = positions["dcm_uav"]
    pitch, yaw, roll = dcm_to_pitch_yaw_roll(dcm)
    return {"pitch": pitch, "yaw": yaw, "roll": roll, "nose": dcm[:, :, 0]}


def angular_rate(model: Model, y: np.ndarray) -> np.ndarray:
    """Magnitude of the UAV's angular velocity, rad/s (pointmass: none, see caller)."""
    if model.name == "multibody":
        return np.linalg.norm(y[:, L.S_W_UAV : L.S_W_UAV + 3], axis=1)
    if model.name == "rigid":
        return np.linalg.norm(y[:, L.R_W : L.R_W + 3], axis=1)
    raise ValueError("the point-mass model has no body rates")
