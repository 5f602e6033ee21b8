"""The output columns of a trajectory, from any model's states: one builder for all.

:func:`trajectory_columns` turns the states of one model (rows of a segment) into the
columns of ``results.trajectory.COLUMNS`` and ``results.mission.MISSION_COLUMN_UNITS``
(docs/outputs.md): the UAV's position, ground and air-relative velocity, attitude in the
output chart, rates, the canopy's position, the riser force, the load factors and the
air angles.  Everything comes from the registry's compiled exports (``uav_motion``,
``canopy_point``, ``acceleration_from``, ``riser_load``) evaluated row by row in one
compiled loop, so the columns say exactly what the events and criteria read.

Angles are in degrees and rates in deg/s in the columns (SI otherwise).
"""

from __future__ import annotations

import numba
import numpy as np

from airdropsim.models import dispatch
from airdropsim.models import work as W
from airdropsim.physics.environment import wind_velocity
from airdropsim.physics.layout import Layout
from airdropsim.physics.rotation import dcm_to_pitch_yaw_roll

__all__ = ["DESCENT_COLUMNS", "trajectory_columns"]

# --- the per-row numbers of the compiled loop ------------------------------------------
ROW = Layout()
R_POS = ROW.add("r_uav_ground", 3)
R_VEL = ROW.add("v_uav_ground", 3)
R_WIND = ROW.add("wind_at_uav", 3)
R_DCM = ROW.add("dcm_uav", 9)
R_OMEGA = ROW.add("omega_uav_body", 3)
R_CHUTE = ROW.add("r_canopy_ground", 3)
R_ACC = ROW.add("a_uav_ground", 3)
R_RISER = ROW.add("f_riser_ground", 3)
ROW_SIZE = ROW.size

#: Columns of a plain descent (``simulate``), in file order.
DESCENT_COLUMNS = (
    "t",
    "x",
    "y",
    "z",
    "vx",
    "vy",
    "vz",
    "descent_rate",
    "speed",
    "airspeed",
    "vx_air",
    "vy_air",
    "vz_air",
    "pitch",
    "yaw",
    "roll",
    "pitch_deviation",
    "tilt",
    "angular_rate",
    "wx_body",
    "wy_body",
    "wz_body",
    "cm_x",
    "cm_y",
    "cm_z",
    "chute_x",
    "chute_y",
    "chute_z",
    "riser_angle",
    "riser_force",
)


@numba.njit(cache=True, nogil=True)
def _rows(model_id, t, y, p, env, accelerations, out):
    """Fill ``out`` (n, ``ROW_SIZE``) from the states ``y`` (n, m) at times ``t``."""
    n = y.shape[0]
    dcm = np.empty((3, 3))
    r = np.empty(3)
    v = np.empty(3)
    w = np.empty(3)
    rc = np.empty(3)
    vc = np.empty(3)
    a = np.empty(3)
    f = np.empty(3)
    dydt = np.empty(y.shape[1])
    row = np.empty(y.shape[1])
    work = np.empty(W.WORK_SIZE)
    for i in range(n):
        row[:] = y[i]
        dispatch.uav_motion(model_id, row, p, dcm, r, v, w)
        dispatch.canopy_point(model_id, row, p, rc, vc, work)
        wind = wind_velocity(env, t[i], r[1])
        o = out[i]
        for k in range(3):
            o[R_POS + k] = r[k]
            o[R_VEL + k] = v[k]
            o[R_WIND + k] = wind[k]
            o[R_OMEGA + k] = w[k]
            o[R_CHUTE + k] = rc[k]
            for m in range(3):
                o[R_DCM + 3 * k + m] = dcm[k, m]
        if accelerations:
            dispatch.rhs(model_id, t[i], row, p, env, dydt, work)
            dispatch.acceleration_from(model_id, row, p, dydt, a, work)
            dispatch.riser_load(model_id, t[i], row, p, env, f, work)
            for k in range(3):
                o[R_ACC + k] = a[k]
                o[R_RISER + k] = f[k]
        else:
            for k in range(3):
                o[R_ACC + k] = np.nan
                o[R_RISER + k] = np.nan


def trajectory_columns(
    spec,
    t: np.ndarray,
    y: np.ndarray,
    p: np.ndarray,
    env,
    *,
    hanging_pitch: float,
    chute: np.ndarray | None = None,
    loads: bool = True,
) -> dict[str, np.ndarray]:
    """Every output column of the states ``y`` (n, m) of model ``spec`` at times ``t``.

    Parameters
    ----------
    spec : models.registry.ModelSpec
        The model the states belong to.
    t, y, p, env
        Times (s), states, the parameter vector and the air
        (:class:`~airdropsim.physics.environment.Environment`).
    hanging_pitch : float
        The steady hanging pitch the ``pitch_deviation`` column is measured from, deg.
    chute : (n, 3) array, optional
        The canopy's positions where the model has none of its own (after the cut).
    loads : bool
        Also the accelerations, the riser force and the load factors (one more
        right-hand-side evaluation per row).
    """
    t = np.ascontiguousarray(t, dtype=float)
    y = np.ascontiguousarray(y, dtype=float)
    n = len(t)
    rows = np.empty((n, ROW_SIZE))
    _rows(spec.model_id, t, y, np.ascontiguousarray(p, dtype=float), env, loads, rows)
    r = rows[:, R_POS : R_POS + 3]
    v = rows[:, R_VEL : R_VEL + 3]
    wind = rows[:, R_WIND : R_WIND + 3]
    dcm = rows[:, R_DCM : R_DCM + 9].reshape(n, 3, 3)
    w = rows[:, R_OMEGA : R_OMEGA + 3]
    ch = rows[:, R_CHUTE : R_CHUTE + 3] if chute is None else np.asarray(chute, dtype=float)
    pitch, yaw, roll = dcm_to_pitch_yaw_roll(dcm)
    nose = dcm[:, :, 0]
    v_air = v - wind
    cols: dict[str, np.ndarray] = {"t": t.copy()}
    cols["x"], cols["y"], cols["z"] = r[:, 0], r[:, 1], r[:, 2]
    cols["vx"], cols["vy"], cols["vz"] = v[:, 0], v[:, 1], v[:, 2]
    cols["descent_rate"] = -v[:, 1]
    cols["speed"] = np.linalg.norm(v, axis=1)
    cols["airspeed"] = np.linalg.norm(v_air, axis=1)
    cols["vx_air"], cols["vy_air"], cols["vz_air"] = v_air[:, 0], v_air[:, 1], v_air[:, 2]
    cols["pitch"] = np.degrees(pitch)
    cols["yaw"] = np.degrees(yaw)
    cols["roll"] = np.degrees(roll)
    cols["pitch_deviation"] = cols["pitch"] - hanging_pitch
    cols["tilt"] = np.degrees(np.arccos(np.clip(-nose[:, 1], -1.0, 1.0)))
    if spec.rotates:
        cols["angular_rate"] = np.degrees(np.linalg.norm(w, axis=1))
        w_body = w
    else:  # the turn rate of the velocity vector stands in for the body rate
        step = np.gradient(t) if n > 1 else np.ones(1)
        turn = np.gradient(nose, axis=0) / step[:, None] if n > 1 else np.zeros_like(nose)
        cols["angular_rate"] = np.degrees(np.linalg.norm(turn, axis=1))
        # the nose's turn-rate vector nose x d(nose)/dt, in the chart's body axes
        w_body = np.einsum("nji,nj->ni", dcm, np.cross(nose, turn))
    cols["wx_body"], cols["wy_body"], cols["wz_body"] = np.degrees(w_body).T
    if spec.mass_centre is not None:
        cm = spec.mass_centre(y, p)
        cols["cm_x"], cols["cm_y"], cols["cm_z"] = cm[:, 0], cm[:, 1], cm[:, 2]
    cols["chute_x"], cols["chute_y"], cols["chute_z"] = ch[:, 0], ch[:, 1], ch[:, 2]
    riser_dir = ch - r
    norm = np.linalg.norm(riser_dir, axis=1)
    with np.errstate(invalid="ignore"):
        cosang = np.where(
            norm > 0, -np.einsum("ij,ij->i", nose, riser_dir) / np.where(norm > 0, norm, 1), 1
        )
    cols["riser_angle"] = np.degrees(np.arccos(np.clip(cosang, -1.0, 1.0)))
    if loads:
        g = float(p[spec.gravity_index])
        specific = rows[:, R_ACC : R_ACC + 3] - np.array([0.0, -g, 0.0])
        cols["riser_force"] = np.linalg.norm(rows[:, R_RISER : R_RISER + 3], axis=1)
        cols["load_factor"] = np.linalg.norm(specific, axis=1) / g
        cols["normal_load_factor"] = np.einsum("ij,ij->i", specific, dcm[:, :, 1]) / g
    v_air_b = np.einsum("ikj,ik->ij", dcm, v_air)
    cols["alpha"] = np.degrees(np.arctan2(-v_air_b[:, 1], v_air_b[:, 0]))
    air = np.maximum(cols["airspeed"], 1e-12)
    cols["gamma"] = np.degrees(np.arcsin(np.clip(v_air[:, 1] / air, -1.0, 1.0)))
    if spec.extra_columns is not None:
        cols.update(spec.extra_columns(y))
    return cols
