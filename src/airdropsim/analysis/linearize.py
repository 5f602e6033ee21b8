"""Stability of the steady descent: a numeric linearisation of the multibody model.

Equilibrium
-----------
Steady vertical descent in calm air (a uniform wind only translates it) at a fixed
height ``h`` (the density is frozen there): the UAV nose down, the chute in line,
no rates, the descent speed ``V`` and the modal displacements ``q`` solving
``u1' = 0`` and ``q'' = 0`` (``scipy.optimize.fsolve``).  The descent's own slow change
of density is ignored (0.01 % per metre).

Minimal coordinates
-------------------
The 34-entry state carries two unit quaternions and the position.  The position is
dropped (the dynamics do not depend on it, the height only through the frozen
density).  Each quaternion is perturbed by a rotation vector in its own (child) axes,
``e = e* (x) exp(dtheta / 2)``, whose rate is ``J_r^-1(dtheta) w`` with ``w`` the
body-axis angular velocity that drives the quaternion (``w_B`` for the UAV, the
relative rate for the chute).  The 29 coordinates are ``dtheta_B (3), phi, dtheta_C
(3), u1..u10, q1..q6, q1'..q6'``.  The Jacobian ``A`` of this reduced right-hand side
is formed by central differences (step ``1e-6 max(1, |x|)``) about the equilibrium, and
its eigenvalues ``s = -zeta w_n +- i w_n sqrt(1 - zeta^2)`` give the modes: frequency
``w_n / 2 pi``, damping ratio ``zeta = -Re s / |s|``, damped period ``2 pi / Im s``.

Naming the modes
----------------
Each eigenvector is split into groups; the *canopy share* is the modal displacement
against the angles times the canopy distance (both in metres).  An oscillatory mode
with a canopy share above 0.5 is the canopy mode of the nearest natural frequency;
the others are rigid-body swings, named by which body tilts more in ground axes:

* *pendulum*: the UAV swings about the riser joint under a nearly steady canopy (the
  chute's absolute tilt below the UAV's) -- the payload pendulum of a parachute
  system;
* *short period*: the canopy turns into its relative wind (weathercocks) about the
  system, its absolute tilt dominating -- the fast, aerodynamically damped mode.

Axisymmetry makes every lateral mode a pair (the two planes); pairs are reported once
with ``multiplicity = 2``.  Real eigenvalues are aperiodic modes: heave subsidence
(the descent speed), lateral drift subsidence (UAV and chute tilting together while
the lateral velocity dies out), roll and bearing decay; eigenvalues within 1e-6 of
zero are neutral (heading about the vertical, the swivel and chute roll angles).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import fsolve

from airdropsim.models import layout as L
from airdropsim.models import multibody
from airdropsim.models.params import pack_params
from airdropsim.models.work import new_work
from airdropsim.physics.environment import Environment, air_density, calm_environment
from airdropsim.physics.rotation import quat_from_pitch_yaw_roll, quat_multiply
from airdropsim.scenario.schema import Scenario

__all__ = [
    "REDUCED_NAMES",
    "Linearization",
    "Mode",
    "from_reduced",
    "linearize",
    "reduced_rhs",
    "steady_descent",
]

#: Names of the 29 minimal coordinates.
REDUCED_NAMES = (
    [f"theta_uav_{a}" for a in "xyz"]
    + ["bearing_angle"]
    + [f"theta_chute_{a}" for a in "xyz"]
    + [f"v_uav_{a}" for a in "xyz"]
    + [f"w_uav_{a}" for a in "xyz"]
    + ["bearing_rate"]
    + [f"w_rel_{a}" for a in "xyz"]
    + [f"q{i}" for i in range(1, 7)]
    + [f"qd{i}" for i in range(1, 7)]
)
N_REDUCED = len(REDUCED_NAMES)
_NEUTRAL = 1e-6


def _quat_exp(theta: np.ndarray) -> np.ndarray:
    a = float(np.linalg.norm(theta))
    if a < 1e-300:
        return np.array([1.0, 0.0, 0.0, 0.0])
    return np.concatenate([[math.cos(0.5 * a)], math.sin(0.5 * a) * theta / a])


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _jr_inv(theta: np.ndarray) -> np.ndarray:
    """Inverse right Jacobian of SO(3): ``dtheta/dt = J_r^-1(theta) w``."""
    a = float(np.linalg.norm(theta))
    k = _skew(theta)
    if a < 1e-6:
        coef = 1.0 / 12.0
    else:
        coef = 1.0 / a**2 - (1.0 + math.cos(a)) / (2.0 * a * math.sin(a))
    return np.eye(3) + 0.5 * k + coef * k @ k


def from_reduced(x: np.ndarray, y_eq: np.ndarray) -> np.ndarray:
    """Full multibody state of the minimal coordinates ``x`` about ``y_eq``."""
    y = y_eq.copy()
    y[L.S_Q_UAV : L.S_Q_UAV + 4] = quat_multiply(y_eq[L.S_Q_UAV : L.S_Q_UAV + 4], _quat_exp(x[0:3]))
    y[L.S_BEARING_ANGLE] = y_eq[L.S_BEARING_ANGLE] + x[3]
    y[L.S_Q_CHUTE : L.S_Q_CHUTE + 4] = quat_multiply(
        y_eq[L.S_Q_CHUTE : L.S_Q_CHUTE + 4], _quat_exp(x[4:7])
    )
    y[L.S_SPEEDS : L.S_SPEEDS + 10] = y_eq[L.S_SPEEDS : L.S_SPEEDS + 10] + x[7:17]
    y[L.S_MODE_Q : L.S_MODE_Q + 12] = y_eq[L.S_MODE_Q : L.S_MODE_Q + 12] + x[17:29]
    return y


def reduced_rhs(x: np.ndarray, y_eq: np.ndarray, p: np.ndarray, env: Environment) -> np.ndarray:
    """Rate of the minimal coordinates at ``x`` (position held, module docstring)."""
    y = from_reduced(x, y_eq)
    d = np.empty_like(y)
    multibody.rhs(0.0, y, p, env, d, new_work())
    out = np.empty(N_REDUCED)
    out[0:3] = _jr_inv(x[0:3]) @ y[L.S_W_UAV : L.S_W_UAV + 3]
    out[3] = y[L.S_BEARING_RATE]
    out[4:7] = _jr_inv(x[4:7]) @ y[L.S_W_REL : L.S_W_REL + 3]
    out[7:17] = d[L.S_SPEEDS : L.S_SPEEDS + 10]
    out[17:29] = d[L.S_MODE_Q : L.S_MODE_Q + 12]
    return out


def steady_descent(
    scenario: Scenario, height: float | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Equilibrium state ``y_eq`` of the steady descent at ``height`` (default: ejection).

    Returns ``(y_eq, p, env)`` (``env``: calm air of the scenario's atmosphere).

    Raises
    ------
    ValueError
        If no equilibrium is found (e.g. vacuum, or a canopy that glides).
    """
    if scenario.atmosphere.model == "vacuum":
        raise ValueError("no steady descent in vacuum")
    h = scenario.deployment.altitude if height is None else float(height)
    p = pack_params(scenario)
    env = calm_environment(ground_elevation=scenario.atmosphere.ground_elevation)
    y = np.zeros(L.MULTIBODY_STATE_SIZE)
    y[L.S_R_UAV + 1] = h
    y[L.S_Q_UAV : L.S_Q_UAV + 4] = quat_from_pitch_yaw_roll(-0.5 * math.pi, 0.0, 0.0)
    y[L.S_Q_CHUTE] = 1.0
    modes_on = scenario.parachute.modes.enabled
    d = np.empty_like(y)
    work = new_work()

    def residual(z: np.ndarray) -> np.ndarray:
        yy = y.copy()
        yy[L.S_V_UAV] = z[0]
        if modes_on:
            yy[L.S_MODE_Q : L.S_MODE_Q + 6] = z[1:7]
        multibody.rhs(0.0, yy, p, env, d, work)
        res = [d[L.S_V_UAV]]
        if modes_on:
            res += list(d[L.S_MODE_QD : L.S_MODE_QD + 6] / p[L.P_OMEGA_N : L.P_OMEGA_N + 6] ** 2)
        return np.array(res)

    rho = air_density(env, h)
    from airdropsim.models.pointmass import drag_area

    v0 = math.sqrt(2.0 * p[L.P_M_TOTAL] * p[L.P_GRAVITY] / (rho * drag_area(p)))
    z0 = np.zeros(7 if modes_on else 1)
    z0[0] = v0
    z, info, ier, msg = fsolve(residual, z0, full_output=True, xtol=1e-13)
    if ier != 1 or np.max(np.abs(residual(z))) > 1e-8:
        raise ValueError(f"no steady descent found at {h:g} m: {msg}")
    y[L.S_V_UAV] = z[0]
    if modes_on:
        y[L.S_MODE_Q : L.S_MODE_Q + 6] = z[1:7]
    # the lateral equilibrium must hold too (a gliding canopy has none about this state)
    x0 = np.zeros(N_REDUCED)
    if np.max(np.abs(reduced_rhs(x0, y, p, env))) > 1e-6:
        raise ValueError(
            f"the vertical descent at {h:g} m is not an equilibrium (asymmetric canopy "
            "loads, e.g. parachute.modes.eta_asym or a flat circular canopy's glide)"
        )
    return y, p, env


@dataclass(frozen=True)
class Mode:
    """One mode of the linearised descent."""

    name: str
    eigenvalue: complex
    natural_frequency: float  # Hz, |s| / 2 pi
    damped_frequency: float  # Hz, Im s / 2 pi (0 for aperiodic modes)
    damping_ratio: float  # -Re s / |s|
    period: float | None  # s, damped period (None: aperiodic)
    time_constant: float | None  # s, -1 / Re s (None: neutral or unstable)
    multiplicity: int
    shares: dict[str, float]

    @property
    def stable(self) -> bool:
        return self.eigenvalue.real < _NEUTRAL

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "eigenvalue_real": self.eigenvalue.real,
            "eigenvalue_imag": self.eigenvalue.imag,
            "natural_frequency_hz": self.natural_frequency,
            "damped_frequency_hz": self.damped_frequency,
            "damping_ratio": self.damping_ratio,
            "period_s": self.period,
            "time_constant_s": self.time_constant,
            "multiplicity": self.multiplicity,
            "stable": self.stable,
            "shares": self.shares,
        }


@dataclass
class Linearization:
    """The linearised steady descent: equilibrium, Jacobian and modes."""

    height: float
    descent_rate: float
    y_eq: np.ndarray
    params: np.ndarray
    a: np.ndarray
    eigenvalues: np.ndarray
    eigenvectors: np.ndarray
    modes: list[Mode] = field(default_factory=list)

    def mode(self, name: str) -> Mode:
        for m in self.modes:
            if m.name == name:
                return m
        raise KeyError(name)

    def eigenvector(self, name: str) -> np.ndarray:
        """A (complex) eigenvector of the named mode, in the minimal coordinates."""
        target = self.mode(name).eigenvalue
        k = int(np.argmin(np.abs(self.eigenvalues - target)))
        return self.eigenvectors[:, k]

    def to_dict(self) -> dict[str, Any]:
        return {
            "model": "multibody",
            "height": self.height,
            "descent_rate": self.descent_rate,
            "state": list(REDUCED_NAMES),
            "stable": all(m.stable for m in self.modes),
            "modes": [m.to_dict() for m in self.modes],
        }


def _jacobian(y_eq, p, env, rel_step: float) -> np.ndarray:
    x0 = np.zeros(N_REDUCED)
    base = np.concatenate(
        [
            np.zeros(7),
            y_eq[L.S_SPEEDS : L.S_SPEEDS + 10],
            y_eq[L.S_MODE_Q : L.S_MODE_Q + 12],
        ]
    )
    a = np.empty((N_REDUCED, N_REDUCED))
    for j in range(N_REDUCED):
        h = rel_step * max(1.0, abs(base[j]))
        xp, xm = x0.copy(), x0.copy()
        xp[j] += h
        xm[j] -= h
        a[:, j] = (reduced_rhs(xp, y_eq, p, env) - reduced_rhs(xm, y_eq, p, env)) / (2.0 * h)
    return a


def _shares(v: np.ndarray, l_canopy: float) -> dict[str, float]:
    mag = np.abs(v)
    uav_tilt = float(np.linalg.norm(mag[1:3]))
    chute_rel_tilt = float(np.linalg.norm(mag[5:7]))
    chute_tilt = float(np.linalg.norm(np.abs(v[1:3] + v[5:7])))
    roll = float(mag[0] + mag[3] + mag[4])
    modal = float(np.linalg.norm(mag[17:23]))
    angles = float(np.linalg.norm(mag[0:7])) * l_canopy
    heave = float(mag[7])
    return {
        "uav_tilt": uav_tilt,
        "chute_relative_tilt": chute_rel_tilt,
        "chute_tilt": chute_tilt,
        "roll_bearing": roll,
        "canopy": modal / (modal + angles) if modal + angles > 0 else 0.0,
        "heave": heave / (float(np.linalg.norm(mag)) or 1.0),
    }


def _classify(lin: Linearization, scenario: Scenario) -> list[Mode]:
    p = lin.params
    l_can = p[L.P_L_ADDED]
    omega = p[L.P_OMEGA_N : L.P_OMEGA_N + 6]
    directions = scenario.parachute.modes.direction
    modes_on = scenario.parachute.modes.enabled
    lam, vec = lin.eigenvalues, lin.eigenvectors
    used = np.zeros(len(lam), dtype=bool)
    groups: list[tuple[complex, list[int]]] = []
    order = np.argsort(np.abs(lam))
    for k in order:
        if used[k] or lam[k].imag < -1e-9:
            continue
        same = [
            j
            for j in order
            if not used[j]
            and lam[j].imag >= -1e-9
            and abs(lam[j] - lam[k]) <= 1e-5 * max(1.0, abs(lam[k]))
        ]
        for j in same:
            used[j] = True
        groups.append((complex(lam[k]), same))
    rigid: list[tuple[complex, int, dict]] = []
    out: list[Mode] = []
    for s, members in groups:
        sh = _shares(vec[:, members[0]], l_can)
        mult = len(members)
        wn = abs(s)
        osc = abs(s.imag) > 1e-7
        zeta = -s.real / wn if wn > _NEUTRAL else 0.0
        tc = -1.0 / s.real if s.real < -_NEUTRAL else None
        if wn < _NEUTRAL:
            name = "neutral"
        elif osc and modes_on and sh["canopy"] > 0.5:
            i = int(np.argmin(np.abs(omega - wn)))
            same = [j for j in range(6) if abs(omega[j] - omega[i]) <= 1e-9 * omega[i]]
            if mult > 1 and len(same) > 1:
                name = (
                    f"canopy modes {', '.join(str(j + 1) for j in same)} "
                    f"({', '.join(directions[j] for j in same)})"
                )
            else:
                name = f"canopy mode {i + 1} ({directions[i]})"
        elif osc:
            rigid.append((s, mult, sh))
            continue
        elif sh["heave"] > 0.5:
            name = "heave subsidence"
        elif sh["roll_bearing"] > max(sh["uav_tilt"], sh["chute_relative_tilt"]):
            name = "roll / bearing"
        else:
            name = "lateral drift subsidence"
        out.append(_mode(name, s, wn, zeta, tc, mult, sh))
    # rigid-body swings: in the pendulum the UAV swings under a nearly steady canopy,
    # in the short period the canopy turns (weathercocks) into its relative wind
    rigid.sort(key=lambda r: abs(r[0]))
    names_used: set[str] = set()
    for s, mult, sh in rigid:
        if sh["roll_bearing"] > max(sh["uav_tilt"], sh["chute_relative_tilt"]):
            name = "roll / bearing oscillation"
        elif sh["chute_tilt"] < sh["uav_tilt"] and "pendulum" not in names_used:
            name = "pendulum"
        elif sh["chute_tilt"] >= sh["uav_tilt"] and "short period" not in names_used:
            name = "short period"
        else:
            name = "swing"
        names_used.add(name)
        wn = abs(s)
        tc = -1.0 / s.real if s.real < -_NEUTRAL else None
        out.append(_mode(name, s, wn, -s.real / wn, tc, mult, sh))
    out.sort(key=lambda m: m.natural_frequency)
    return out


def _mode(name, s, wn, zeta, tc, mult, sh) -> Mode:
    osc = abs(s.imag) > 1e-7
    return Mode(
        name=name,
        eigenvalue=complex(s),
        natural_frequency=wn / (2.0 * math.pi),
        damped_frequency=abs(s.imag) / (2.0 * math.pi),
        damping_ratio=float(zeta),
        period=2.0 * math.pi / abs(s.imag) if osc else None,
        time_constant=tc,
        multiplicity=mult,
        shares={k: float(v) for k, v in sh.items()},
    )


def linearize(
    scenario: Scenario, height: float | None = None, *, rel_step: float = 1e-6
) -> Linearization:
    """Linearise the multibody steady descent and name its modes (module docstring)."""
    y_eq, p, env = steady_descent(scenario, height)
    a = _jacobian(y_eq, p, env, rel_step)
    lam, vec = np.linalg.eig(a)
    lin = Linearization(
        height=float(y_eq[L.S_R_UAV + 1]),
        descent_rate=float(y_eq[L.S_V_UAV]),
        y_eq=y_eq,
        params=p,
        a=a,
        eigenvalues=lam,
        eigenvectors=vec,
    )
    lin.modes = _classify(lin, scenario)
    return lin
