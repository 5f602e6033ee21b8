"""Data for the canopy's aerodynamic fit: what a fit file holds, read and checked, and
the canopy loads along a simulated history as fit data.

:func:`read_aero_data` reads an annotated CSV (``scenario/annotated_csv.py``: ``#``
directives, units) of the :data:`FIT_QUANTITIES`; :func:`aero_data_from_columns` checks
the columns and builds :class:`AeroData`; :func:`canopy_history` gives the loads of
``models.loads.chute_loads`` along multibody states as the same columns, so that a
simulated run can be fitted back (docs/validation.md).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from airdropsim.scenario.annotated_csv import ReferenceDataError, read_annotated_csv
from airdropsim.scenario.schema import Scenario

__all__ = [
    "FIT_ALIASES",
    "FIT_QUANTITIES",
    "N_MODES",
    "AeroData",
    "FitError",
    "aero_data_from_columns",
    "canopy_history",
    "read_aero_data",
]

N_MODES = 6

#: Quantities a fit data file may hold, with their kinds (docs/validation.md).
FIT_QUANTITIES: dict[str, str] = {
    "t": "time",
    "vrel_x": "speed",
    "vrel_y": "speed",
    "vrel_z": "speed",
    "airspeed": "speed",
    "rho": "density",
    "qbar": "pressure",
    "alpha": "angle",
    "alpha_plane": "angle",
    "fx": "force",
    "fy": "force",
    "fz": "force",
    "drag": "force",
    "lift": "force",
    "side": "force",
    "my": "moment",
    "mz": "moment",
    "moment": "moment",
    **{f"q{i}": "length" for i in range(1, N_MODES + 1)},
    **{f"qd{i}": "speed" for i in range(1, N_MODES + 1)},
}

FIT_ALIASES = {"time": "t", "density": "rho", "dynamic_pressure": "qbar", "aoa": "alpha"}


class FitError(ReferenceDataError):
    """Fit data that cannot be fitted; one-line message."""


# --------------------------------------------------------------------------- data


@dataclass
class AeroData:
    """Canopy load histories reduced to what the fit needs (chute axes, SI).

    ``vhat`` (n, 3) unit relative-velocity vectors; ``qbar`` (n,) dynamic pressure;
    ``force_dirs`` (k, n, 3) and ``force_values`` (k, n) the measured force components
    (projections of the force on the directions); ``moment_dirs``/``moment_values``
    likewise for the moment; ``q``/``qd`` (n, 6) modal data with ``has_q``/``has_qd``
    telling which modes have data.
    """

    t: np.ndarray
    vhat: np.ndarray
    qbar: np.ndarray
    force_names: list[str]
    force_dirs: np.ndarray
    force_values: np.ndarray
    moment_names: list[str]
    moment_dirs: np.ndarray
    moment_values: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    has_q: np.ndarray
    has_qd: np.ndarray
    source: str = "<memory>"
    form: dict[str, str] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.t)

    @property
    def modes_on(self) -> bool:
        return bool(self.has_q.any() or self.has_qd.any())


def _need(cols: Mapping[str, np.ndarray], names: Sequence[str], what: str, src: str) -> None:
    missing = [n for n in names if n not in cols]
    if missing:
        raise FitError(f"{src}: missing column(s) {', '.join(missing)} ({what})")


def aero_data_from_columns(
    cols: Mapping[str, np.ndarray], source: str = "<memory>", lines: np.ndarray | None = None
) -> AeroData:
    """Build :class:`AeroData` from columns named as in :data:`FIT_QUANTITIES` (SI, deg).

    Kinematics: ``vrel_x, vrel_y, vrel_z`` with ``rho`` or ``qbar``; or ``alpha`` (deg)
    with ``qbar`` or ``airspeed`` and ``rho`` (``alpha_plane``, deg, default 0, turns the
    incidence plane from chute y toward chute z).  Forces: ``fx, fy, fz`` (chute axes)
    or ``drag, lift`` (wind axes, ``side`` optional).  Moments: ``my, mz`` (chute axes)
    or ``moment`` (in the incidence plane, positive increasing the incidence).  Modes:
    any of ``q1..q6`` (m) and ``qd1..qd6`` (m/s).
    """
    src = source
    cols = {k: np.asarray(v, dtype=float) for k, v in cols.items()}
    n = None
    for k, v in cols.items():
        if n is None:
            n = v.size
        if v.size != n:
            raise FitError(f"{src}: column {k!r} has {v.size} values, expected {n}")
        if not np.all(np.isfinite(v)):
            i = int(np.argmax(~np.isfinite(v)))
            where = f"line {lines[i]}" if lines is not None else f"sample {i}"
            raise FitError(f"{src}: {where}: column {k!r} is not finite (NaN or inf)")
    if not n:
        raise FitError(f"{src}: no samples")
    form: dict[str, str] = {}

    # kinematics
    if all(k in cols for k in ("vrel_x", "vrel_y", "vrel_z")):
        v = np.column_stack([cols["vrel_x"], cols["vrel_y"], cols["vrel_z"]])
        speed = np.linalg.norm(v, axis=1)
        if np.any(speed <= 0):
            i = int(np.argmax(speed <= 0))
            raise FitError(f"{src}: sample {i}: zero relative velocity (incidence undefined)")
        vhat = v / speed[:, None]
        if "qbar" in cols:
            qbar = cols["qbar"]
        elif "rho" in cols:
            qbar = 0.5 * cols["rho"] * speed * speed
        else:
            raise FitError(f"{src}: missing column rho or qbar (with vrel_x, vrel_y, vrel_z)")
        phi = np.arctan2(vhat[:, 2], vhat[:, 1])
        form["kinematics"] = "vrel_x, vrel_y, vrel_z"
    elif "alpha" in cols:
        if "qbar" in cols:
            qbar = cols["qbar"]
        elif "airspeed" in cols and "rho" in cols:
            qbar = 0.5 * cols["rho"] * cols["airspeed"] ** 2
        else:
            raise FitError(f"{src}: missing column qbar (or airspeed and rho) with alpha")
        a = np.radians(cols["alpha"])
        phi = np.radians(cols["alpha_plane"]) if "alpha_plane" in cols else np.zeros(n)
        vhat = np.column_stack([np.cos(a), np.sin(a) * np.cos(phi), np.sin(a) * np.sin(phi)])
        form["kinematics"] = "alpha" + (", alpha_plane" if "alpha_plane" in cols else "")
    else:
        raise FitError(
            f"{src}: missing kinematics: need vrel_x, vrel_y, vrel_z (with rho or qbar), "
            "or alpha (with qbar, or airspeed and rho)"
        )
    if np.any(qbar < 0):
        i = int(np.argmax(qbar < 0))
        raise FitError(f"{src}: sample {i}: negative dynamic pressure {qbar[i]:g} Pa")

    # incidence-plane unit vectors (chute axes)
    zeros = np.zeros(n)
    n_y, n_z = np.cos(phi), np.sin(phi)
    sin_a = np.hypot(vhat[:, 1], vhat[:, 2])
    cos_a = vhat[:, 0]
    e_lift = np.column_stack([sin_a, -cos_a * n_y, -cos_a * n_z])
    e_side = np.column_stack([zeros, -n_z, n_y])
    e_pitch = np.column_stack([zeros, n_z, -n_y])  # n x e_x: moment axis raising incidence

    if all(k in cols for k in ("fx", "fy", "fz")):
        f_names = ["fx", "fy", "fz"]
        f_dirs = [np.tile(e, (n, 1)) for e in np.eye(3)]
        f_vals = [cols["fx"], cols["fy"], cols["fz"]]
        form["forces"] = "fx, fy, fz (chute axes)"
    elif "drag" in cols and "lift" in cols:
        f_names = ["drag", "lift"]
        f_dirs = [-vhat, e_lift]
        f_vals = [cols["drag"], cols["lift"]]
        if "side" in cols:
            f_names.append("side")
            f_dirs.append(e_side)
            f_vals.append(cols["side"])
        form["forces"] = ", ".join(f_names) + " (wind axes)"
    else:
        have = [k for k in ("fx", "fy", "fz", "drag", "lift") if k in cols]
        need = "fx, fy, fz" if any(k in have for k in ("fx", "fy", "fz")) else "drag, lift"
        _need(cols, need.split(", "), "forces: fx, fy, fz or drag, lift", src)
        raise AssertionError  # pragma: no cover
    if "my" in cols and "mz" in cols:
        m_names = ["my", "mz"]
        m_dirs = [np.tile(e, (n, 1)) for e in np.eye(3)[1:]]
        m_vals = [cols["my"], cols["mz"]]
        form["moments"] = "my, mz (chute axes)"
    elif "moment" in cols:
        m_names = ["moment"]
        m_dirs = [e_pitch]
        m_vals = [cols["moment"]]
        form["moments"] = "moment (incidence plane)"
    else:
        if "my" in cols or "mz" in cols:
            _need(cols, ["my", "mz"], "moments: my, mz or moment", src)
        raise FitError(f"{src}: missing moment column(s): my, mz (chute axes) or moment")

    q = np.zeros((n, N_MODES))
    qd = np.zeros((n, N_MODES))
    has_q = np.zeros(N_MODES, dtype=bool)
    has_qd = np.zeros(N_MODES, dtype=bool)
    for i in range(N_MODES):
        if f"q{i + 1}" in cols:
            q[:, i] = cols[f"q{i + 1}"]
            has_q[i] = True
        if f"qd{i + 1}" in cols:
            qd[:, i] = cols[f"qd{i + 1}"]
            has_qd[i] = True
    t = cols["t"] if "t" in cols else np.arange(n, dtype=float)
    return AeroData(
        t,
        vhat,
        qbar,
        f_names,
        np.array(f_dirs),
        np.array(f_vals),
        m_names,
        np.array(m_dirs),
        np.array(m_vals),
        q,
        qd,
        has_q,
        has_qd,
        source=src,
        form=form,
    )


def read_aero_data(path) -> AeroData:
    """Read a fit data file (annotated CSV, docs/validation.md)."""
    table = read_annotated_csv(
        path, FIT_QUANTITIES, FIT_ALIASES, extra_directives=("origin", "track", "event")
    )
    if table.directives["origin"] or table.directives["track"] or table.directives["event"]:
        raise FitError(f"{table.path}: '# origin:', '# track:' and '# event:' do not apply here")
    return aero_data_from_columns(table.columns, str(table.path), table.lines)


# ------------------------------------------------------------- simulated fit data


def canopy_history(
    scenario: Scenario, t: np.ndarray, y: np.ndarray, env=None
) -> dict[str, np.ndarray]:
    """The canopy's loads along multibody states ``y`` (n, 34), as fit-data columns.

    Calls ``models.loads.chute_loads``, as ``models.multibody.rhs`` does
    (relative wind at the canopy centre, density at its height).  ``env`` is the air
    of the run (``physics.environment.Environment``); default: the scenario's own, the
    one ``simulate`` flies in.
    Columns: ``t``, ``vrel_x/y/z`` (m/s, chute axes), ``rho``, ``qbar``, ``alpha`` (deg),
    ``fx, fy, fz`` (N, chute axes), ``my, mz`` (N m), ``q1..q6``, ``qd1..qd6``.
    """
    from airdropsim.models import layout as L
    from airdropsim.models import multibody
    from airdropsim.models.air import environment
    from airdropsim.models.loads import chute_loads
    from airdropsim.models.params import pack_params
    from airdropsim.models.work import new_work
    from airdropsim.physics.environment import air_density, wind_velocity

    p = pack_params(scenario)
    env = environment(scenario, scenario.integrator.t_end) if env is None else env
    y = np.asarray(y, dtype=float)
    n = y.shape[0]
    out = {k: np.empty(n) for k in ("vrel_x", "vrel_y", "vrel_z", "rho", "qbar", "alpha")}
    for k in ("fx", "fy", "fz", "my", "mz"):
        out[k] = np.empty(n)
    force = np.empty(3)
    moment = np.empty(3)
    modal = np.empty(6)
    work = new_work()
    for i in range(n):
        yi = np.ascontiguousarray(y[i])
        kin = multibody.kinematics(yi, p, work)
        c_nb, c_nc, coords, v_uav, w_b, w_c, r_joint, r_can, v_can = kin
        h_can = yi[L.S_R_UAV + 1] + r_joint[1] + r_can[1]
        rho = air_density(env, h_can)
        wind = wind_velocity(env, float(t[i]), h_can)
        v_rel = c_nc.T @ (v_can - wind)
        chute_loads(
            p,
            v_rel,
            rho,
            1.0,
            p[L.P_MODES_ON] > 0.5,
            yi[L.S_MODE_Q : L.S_MODE_Q + 6],
            yi[L.S_MODE_QD : L.S_MODE_QD + 6],
            force,
            moment,
            modal,
        )
        speed = float(np.linalg.norm(v_rel))
        out["vrel_x"][i], out["vrel_y"][i], out["vrel_z"][i] = v_rel
        out["rho"][i] = rho
        out["qbar"][i] = 0.5 * rho * speed * speed
        out["alpha"][i] = math.degrees(math.acos(max(-1.0, min(1.0, v_rel[0] / speed))))
        out["fx"][i], out["fy"][i], out["fz"][i] = force
        out["my"][i], out["mz"][i] = moment[1], moment[2]
    cols = {"t": np.asarray(t, dtype=float), **out}
    if not scenario.parachute.modes.enabled:
        return cols  # the loads ignore the modes, so the history has none
    for i in range(N_MODES):
        cols[f"q{i + 1}"] = y[:, L.S_MODE_Q + i].copy()
    for i in range(N_MODES):
        cols[f"qd{i + 1}"] = y[:, L.S_MODE_QD + i].copy()
    return cols
