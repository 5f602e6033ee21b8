"""After the release: the folded UAV alone, from the riser cut to the ground.

The Monte Carlo engine (``analysis/montecarlo.py``) runs every sample through three
segments: the descent under the canopy until the release criteria hold, the release
mechanism's delay (still under the canopy), and, from the cut, the post-release phase
selected by its *end point* (:data:`END_POINTS`).  This module holds the pieces of the
post-release phase that know the models: the UAV-alone parameter vector, the state at
the cut, the signals the release detector reads, and the scipy (``solve_ivp``) runs of
the last two segments.  The batch (compiled) runs go through ``batch.integrate_batch``
with the same inputs.

End point ``"folded_fall"``: the UAV falls as one free rigid body in its folded
configuration.  Its equations are the ones of the ``rigid`` model (the generated Kane
kernel ``_generated/rigid_eom.py`` and the same folded-UAV loads ``physics/uav_aero.py``
as under the canopy), with a UAV-only parameter vector (:func:`uav_only_params`):

* total mass = the UAV's, inertia = the UAV's (axial ``Ixx``; transverse
  ``(Iyy + Izz) / 2``: the rigid kernel is axisymmetric, exact for the reference UAV
  whose ``Iyy = Izz``);
* the body point is the UAV mass centre (``rigid_x_uav = 0``);
* no canopy: zero canopy area (no canopy force or moment, no modal load), no apparent
  mass, canopy point at the mass centre.

The link bearing leaves with the parachute: the paper's release cuts the riser *and*
the straps (phase d), and the bearing is the riser's attachment, so the UAV falls
clean (its 0.06 kg would move the mass centre 5 mm aft).

The state at the cut (:func:`cut_state`) is the UAV's own: its mass-centre position,
attitude quaternion, body-axis velocity and body-axis angular velocity, taken from the
multibody state directly, from the rigid state through the rigid-body kinematics of the
UAV point (``v_u = v + w x r_u``), and, for the ``pointmass`` descent, its position and
velocity (the fall is then a point mass too: ``m_uav`` with the folded axial drag area
``C_A A`` only).  Mass properties jump at the cut (canopy, bearing and apparent mass
leave), velocities do not: the cut is an impulse-free separation.

Ground impact is the UAV mass centre reaching height 0, as the descent's ground event.
"""

from __future__ import annotations

import numpy as np

from airdropsim.integrate.solve import RawSolution, integrate
from airdropsim.models import layout as L
from airdropsim.physics.rotation import quat_to_dcm_many
from airdropsim.physics.wind import wind_at
from airdropsim.scenario.schema import Scenario

__all__ = [
    "END_POINTS",
    "FALL_MODEL",
    "cut_state",
    "fall_model",
    "release_signals",
    "scipy_delay",
    "scipy_fall",
    "uav_only_params",
    "uav_state",
]

#: The post-release phase of a descent campaign (the mission end point ``level_flight``
#: is ``analysis/mission_samples.py``, with the phases of ``integrate/phases.py``).
END_POINTS = ("folded_fall",)

#: The model the folded UAV falls with, for each descent model.
FALL_MODEL = {"multibody": "rigid", "rigid": "rigid", "pointmass": "pointmass"}


def fall_model(end_point: str, descent_model: str) -> str:
    """The model of the post-release phase ``end_point`` after ``descent_model``."""
    if end_point not in END_POINTS:
        raise ValueError(f"--end-point: unknown end point {end_point!r}; choose {END_POINTS}")
    return FALL_MODEL[descent_model]


def uav_only_params(p: np.ndarray) -> np.ndarray:
    """Parameter vector(s) of the UAV alone (module docstring), from packed ones.

    ``p`` is (``N_PARAMS``,) or (n, ``N_PARAMS``); a copy is returned.  Every entry the
    UAV keeps (its mass, inertia, folded aerodynamics, atmosphere, gravity) is the
    packed scenario's.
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


def cut_state(descent_model: str, y: np.ndarray, p: np.ndarray) -> np.ndarray:
    """States (n, fall size) of the folded UAV at the cut, from descent states (n, size).

    ``p`` are the descent's parameter vectors (n, ``N_PARAMS``) or one shared vector.
    """
    y = np.atleast_2d(np.asarray(y, dtype=float))
    n = y.shape[0]
    p = np.broadcast_to(np.asarray(p, dtype=float), (n, L.N_PARAMS))
    if descent_model == "pointmass":
        return y[:, : L.POINTMASS_STATE_SIZE].copy()
    out = np.zeros((n, L.RIGID_STATE_SIZE))
    if descent_model == "multibody":
        out[:, L.R_R_CM : L.R_R_CM + 3] = y[:, L.S_R_UAV : L.S_R_UAV + 3]
        out[:, L.R_Q : L.R_Q + 4] = y[:, L.S_Q_UAV : L.S_Q_UAV + 4]
        out[:, L.R_V : L.R_V + 3] = y[:, L.S_V_UAV : L.S_V_UAV + 3]
        out[:, L.R_W : L.R_W + 3] = y[:, L.S_W_UAV : L.S_W_UAV + 3]
        return out
    if descent_model != "rigid":
        raise ValueError(f"unknown descent model {descent_model!r}")
    dcm = quat_to_dcm_many(y[:, L.R_Q : L.R_Q + 4])
    x_u = p[:, L.P_RB_X_UAV]
    w = y[:, L.R_W : L.R_W + 3]
    out[:, L.R_R_CM : L.R_R_CM + 3] = y[:, L.R_R_CM : L.R_R_CM + 3] + x_u[:, None] * dcm[:, :, 0]
    out[:, L.R_Q : L.R_Q + 4] = y[:, L.R_Q : L.R_Q + 4]
    v = y[:, L.R_V : L.R_V + 3].copy()
    v[:, 1] += w[:, 2] * x_u  # v + w x (x_u, 0, 0)
    v[:, 2] -= w[:, 1] * x_u
    out[:, L.R_V : L.R_V + 3] = v
    out[:, L.R_W : L.R_W + 3] = w
    return out


def uav_state(model: str, y: np.ndarray, p: np.ndarray) -> dict[str, np.ndarray]:
    """UAV mass-centre position, ground velocity and output pitch of states (n, size).

    The same formulas as the output columns (``solve.output_columns``): the Z-Y-X chart
    pitch of the UAV (of the velocity vector for the point mass), in degrees.  ``model``
    is the model the states belong to; ``p`` its parameter vector(s).  Returns arrays
    ``x, y, z, vx, vy, vz, pitch`` of shape (n,).
    """
    y = np.atleast_2d(np.asarray(y, dtype=float))
    n = y.shape[0]
    p = np.broadcast_to(np.asarray(p, dtype=float), (n, L.N_PARAMS))
    if model == "pointmass":
        r = y[:, L.M_R : L.M_R + 3]
        v = y[:, L.M_V : L.M_V + 3]
        speed = np.linalg.norm(v, axis=1, keepdims=True)
        nose = v / np.where(speed > 0, speed, 1.0)
        pitch = np.arctan2(nose[:, 1], nose[:, 0])
    else:
        if model == "multibody":
            q = y[:, L.S_Q_UAV : L.S_Q_UAV + 4]
            r = y[:, L.S_R_UAV : L.S_R_UAV + 3]
            vb = y[:, L.S_V_UAV : L.S_V_UAV + 3]
        elif model == "rigid":
            q = y[:, L.R_Q : L.R_Q + 4]
            x_u = p[:, L.P_RB_X_UAV]
            w = y[:, L.R_W : L.R_W + 3]
            vb = y[:, L.R_V : L.R_V + 3].copy()
            vb[:, 1] += w[:, 2] * x_u
            vb[:, 2] -= w[:, 1] * x_u
            r = None
        else:
            raise ValueError(f"unknown model {model!r}")
        dcm = quat_to_dcm_many(q)
        if r is None:
            r = y[:, L.R_R_CM : L.R_R_CM + 3] + p[:, L.P_RB_X_UAV][:, None] * dcm[:, :, 0]
        v = np.einsum("nij,nj->ni", dcm, vb)
        pitch = np.arctan2(dcm[:, 1, 0], dcm[:, 0, 0])
    return {
        "x": r[:, 0].copy(),
        "y": r[:, 1].copy(),
        "z": r[:, 2].copy(),
        "vx": v[:, 0].copy(),
        "vy": v[:, 1].copy(),
        "vz": v[:, 2].copy(),
        "pitch": np.degrees(pitch),
    }


def release_signals(
    model: str,
    y: np.ndarray,
    p: np.ndarray,
    hanging_pitch: float,
    air: tuple[np.ndarray, np.ndarray, tuple[float, float, np.ndarray]] | None = None,
) -> dict[str, np.ndarray]:
    """The inputs of ``analysis.release.find_release`` for states (n, size) on a grid.

    ``pitch_deviation`` (deg, from ``hanging_pitch``), ``vx``, ``vz`` and
    ``descent_rate`` (m/s) of the UAV mass centre, as in the output columns; with
    ``air = (t, wind_params, turbulence)`` relative to the air at the UAV
    (``release.velocity_frame = "air"``: the ``vx_air``, ``vz_air``, ``-vy_air`` columns).
    """
    s = uav_state(model, y, p)
    n_rows = len(s["y"])
    vx, vy, vz = s["vx"], s["vy"], s["vz"]
    if air is not None:
        t, wp, (tt0, tdt, table) = air
        heights = s["y"]
        w = np.array(
            [wind_at(float(t[i]), float(heights[i]), wp, tt0, tdt, table) for i in range(n_rows)]
        ).reshape(-1, 3)
        vx, vy, vz = vx - w[:, 0], vy - w[:, 1], vz - w[:, 2]
    return {
        "pitch_deviation": s["pitch"] - hanging_pitch,
        "vx": vx,
        "vz": vz,
        "descent_rate": -vy,
    }


def _with_integrator(scenario: Scenario, **update: float) -> Scenario:
    # model_copy does not re-validate: the values are checked by the callers
    return scenario.model_copy(update={"integrator": scenario.integrator.model_copy(update=update)})


def scipy_delay(
    scenario: Scenario,
    model: str,
    y_release: np.ndarray,
    t_release: float,
    delay: float,
    params: np.ndarray,
    turbulence: tuple[float, float, np.ndarray],
) -> RawSolution:
    """``solve.integrate`` of the mechanism delay: from the release row for ``delay`` s.

    The last row is the state at the cut (``t_release + delay``), unless the ground
    event stopped the run first (``status == "ground"``).  ``delay > 0``.
    """
    s = _with_integrator(scenario, t_end=float(delay), output_dt=float(delay))
    return integrate(s, model, y0=y_release, t0=t_release, params=params, turbulence=turbulence)


def scipy_fall(
    scenario: Scenario,
    descent_model: str,
    y_cut_fall: np.ndarray,
    t_cut: float,
    params: np.ndarray,
    turbulence: tuple[float, float, np.ndarray],
) -> RawSolution:
    """``solve.integrate`` of the folded fall from the cut to ground contact.

    ``y_cut_fall`` is the fall-model state (:func:`cut_state`), ``params`` the descent's
    packed vector (made UAV-only here).  The run ends at ground contact (the last row)
    or ``t_cut + integrator.t_end``.
    """
    s = _with_integrator(scenario, output_dt=float(scenario.integrator.t_end))
    return integrate(
        s,
        FALL_MODEL[descent_model],
        y0=y_cut_fall,
        t0=t_cut,
        params=uav_only_params(params),
        turbulence=turbulence,
    )
