"""Vacuum verification (docs/verification.md): energy and the mass-centre parabola.

With the aerodynamics off and a frictionless swivel, the only external force is
uniform gravity and every internal force is a workless joint reaction, so

* the total mechanical energy is constant, and
* the system mass centre moves on the exact parabola ``r0 + v0 t + g t^2 / 2``,

whatever the bodies do relative to each other.  The runs start with large relative
rates (UAV tumbling, bearing spinning, chute swinging), so the checks exercise the
coupled joint dynamics, not a rigid translation.

Tolerances (the integrator runs DOP853 at rtol = atol = 1e-12; DOP853 is used
because it reaches that accuracy in a few hundred steps where RK45 needs thousands;
1e-12 rather than 1e-11 because the rigid model's translational error at 1e-11,
6e-8 m in height, is 7e-6 J of potential energy, above the second energy bound
below; the error falls tenfold per decade of tolerance, i.e. it is truncation):

* energy: ``|E(t) - E(0)| / |E(0)| <= 1e-6`` over 20 s (the criterion of docs/model.md,
  "Verification").
  ``E(0)`` is dominated by the potential energy at 5 km, an arbitrary datum, so the
  test also requires ``|E(t) - E(0)| <= 1e-6 * K_rel(0)``, where ``K_rel`` is the
  kinetic energy of the motion relative to the mass centre: the part a wrong
  joint term would disturb.  A wrong term gives errors of order ``K_rel`` itself.
* parabola: ``1e-6 m`` on the position (the integrator's global error at 1e-11 is
  ~1e-8 m over 20 s) and ``1e-6 m/s`` on the mass-centre velocity.
"""

from __future__ import annotations

import numpy as np
import pytest

from airdropsim.integrate.simulate import integrate, output_columns
from airdropsim.models import layout as L
from airdropsim.models import multibody
from airdropsim.models.params import pack_params
from airdropsim.models.registry import MODELS
from airdropsim.physics.rotation import quat_to_dcm
from airdropsim.scenario.load import reference_scenario

VACUUM = [
    'atmosphere.model="vacuum"',
    "bearing.friction=0",
    'integrator.method="DOP853"',
    "integrator.rtol=1e-12",
    "integrator.atol=1e-12",
    "integrator.t_end=20",
    "integrator.output_dt=0.01",
    "deployment.altitude=5000",  # free fall for 20 s drops ~2.2 km: never reaches ground
    "deployment.cross_track_speed=3",  # a fully 3-D initial velocity
]

ENERGY_REL_TOL = 1e-6
PARABOLA_POS_TOL = 1e-6  # m
PARABOLA_VEL_TOL = 1e-6  # m/s

# initial relative motion (rad/s): UAV body rates, swivel rate, chute rates rel. bearing
W_UAV = (1.0, 2.0, -1.5)
BEARING_RATE = 5.0
W_CHUTE_REL = (2.0, 3.0, 2.0)


def _dcm(q: np.ndarray) -> np.ndarray:
    out = np.empty((3, 3))
    quat_to_dcm(np.asarray(q, dtype=float), out)
    return out


def _rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def multibody_cm_kinematics(y: np.ndarray, p: np.ndarray):
    """Mass centre position and velocity of the three bodies, from the state alone.

    Written from the joint definitions (docs/model.md §2, ``derive.py``), not from
    the model's own helpers: the chute frame is UAV -> swivel rotation about UAV x ->
    relative quaternion; each body's velocity is ``v_uav + w x r`` along the chain.
    Returns ``(r_cm, v_cm, kinetic energy of the mass centre motion)``.
    """
    c_nb = _dcm(y[L.S_Q_UAV : L.S_Q_UAV + 4])
    c_nc = c_nb @ _rot_x(y[L.S_BEARING_ANGLE]) @ _dcm(y[L.S_Q_CHUTE : L.S_Q_CHUTE + 4])
    x_b, x_c = c_nb[:, 0], c_nc[:, 0]
    r_u = y[L.S_R_UAV : L.S_R_UAV + 3]
    v_u = c_nb @ y[L.S_V_UAV : L.S_V_UAV + 3]
    w_b = c_nb @ y[L.S_W_UAV : L.S_W_UAV + 3]
    w_c = w_b + y[L.S_BEARING_RATE] * x_b + c_nc @ y[L.S_W_REL : L.S_W_REL + 3]
    l_b, l_j, l_c = p[L.P_L_BEARING], p[L.P_L_JOINT], p[L.P_L_CHUTE]
    m_u, m_b, m_c = p[L.P_M_UAV], p[L.P_M_BEARING], p[L.P_M_CHUTE]
    r_b = r_u - l_b * x_b
    v_b = v_u + np.cross(w_b, -l_b * x_b)
    r_c = r_u - l_j * x_b - l_c * x_c
    v_c = v_u + np.cross(w_b, -l_j * x_b) + np.cross(w_c, -l_c * x_c)
    m = m_u + m_b + m_c
    r_cm = (m_u * r_u + m_b * r_b + m_c * r_c) / m
    v_cm = (m_u * v_u + m_b * v_b + m_c * v_c) / m
    return r_cm, v_cm, 0.5 * m * v_cm @ v_cm


def _parabola(t, r0, v0, g):
    gvec = np.array([0.0, -g, 0.0])
    return r0 + np.outer(t, v0) + 0.5 * np.outer(t**2, gvec), v0 + np.outer(t, gvec)


@pytest.fixture(scope="module")
def multibody_run():
    sc = reference_scenario(VACUUM)
    p = pack_params(sc)
    y0 = MODELS["multibody"].initial_state(sc, p)
    y0[L.S_W_UAV : L.S_W_UAV + 3] = W_UAV
    y0[L.S_BEARING_RATE] = BEARING_RATE
    y0[L.S_W_REL : L.S_W_REL + 3] = W_CHUTE_REL
    raw = integrate(sc, "multibody", y0=y0, params=p)
    assert raw.status == "t_end"
    assert raw.t[-1] == pytest.approx(20.0)
    return sc, p, y0, raw


def test_multibody_energy_conserved(multibody_run):
    sc, p, y0, raw = multibody_run
    e = multibody.energy(raw.y, p)
    de = np.max(np.abs(e - e[0]))
    _, _, k_cm = multibody_cm_kinematics(y0, p)
    h_cm = multibody.positions(y0[None, :], p)["cm"][0, 1]
    k_rel = e[0] - p[L.P_GRAVITY] * p[L.P_M_TOTAL] * h_cm - k_cm
    assert k_rel > 1.0  # J: the relative motion carries real energy
    assert de / abs(e[0]) <= ENERGY_REL_TOL
    assert de <= ENERGY_REL_TOL * k_rel


def test_multibody_mass_centre_parabola(multibody_run):
    sc, p, y0, raw = multibody_run
    r0, v0, _ = multibody_cm_kinematics(y0, p)
    # my kinematics and the model's positions() agree on where the mass centre is
    assert np.allclose(r0, multibody.positions(y0[None, :], p)["cm"][0], rtol=0, atol=1e-12)
    r_exact, v_exact = _parabola(raw.t, r0, v0, p[L.P_GRAVITY])
    r_cm = multibody.positions(raw.y, p)["cm"]
    assert np.max(np.abs(r_cm - r_exact)) <= PARABOLA_POS_TOL
    v_cm = np.array([multibody_cm_kinematics(y, p)[1] for y in raw.y])
    assert np.max(np.abs(v_cm - v_exact)) <= PARABOLA_VEL_TOL
    # the UAV itself does not follow a parabola: the check is not trivially satisfied
    r_u0 = y0[L.S_R_UAV : L.S_R_UAV + 3]
    v_u0 = _dcm(y0[L.S_Q_UAV : L.S_Q_UAV + 4]) @ y0[L.S_V_UAV : L.S_V_UAV + 3]
    r_u_exact, _ = _parabola(raw.t, r_u0, v_u0, p[L.P_GRAVITY])
    assert np.max(np.abs(raw.y[:, L.S_R_UAV : L.S_R_UAV + 3] - r_u_exact)) > 0.05


def test_multibody_relative_motion_persists(multibody_run):
    """The swivel keeps turning and the chute keeps swinging relative to the UAV.

    Thresholds: riser angle (UAV axis to riser) must span > 10 deg over the run and
    also over its second half (no locking after a transient); the swivel must turn
    more than one full revolution relative to the UAV (no friction, 5 rad/s start).
    """
    sc, p, y0, raw = multibody_run
    cols = output_columns(MODELS["multibody"], sc, raw.t, raw.y, p)
    riser = cols["riser_angle"]
    late = raw.t >= 10.0
    assert np.ptp(riser) > 10.0
    assert np.ptp(riser[late]) > 10.0
    assert np.ptp(cols["bearing_angle"]) > 360.0
    assert np.ptp(cols["bearing_angle"][late]) > 360.0


# --- rigid model ---------------------------------------------------------------------

W_RIGID = (1.0, 2.0, -1.5)  # rad/s, body axes: a skew tumble


def rigid_energy(y: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Kinetic + potential energy of the one-body model (no apparent mass in vacuum).

    The state's velocity is that of the system mass centre in body axes and the
    inertia is the composite ``diag(I_ax, I_tr, I_tr)`` about it (``params._pack_rigid``).
    """
    v = y[:, L.R_V : L.R_V + 3]
    w = y[:, L.R_W : L.R_W + 3]
    m = p[L.P_M_TOTAL]
    kin = 0.5 * m * np.sum(v * v, axis=1)
    rot = 0.5 * (p[L.P_RB_I_AX] * w[:, 0] ** 2 + p[L.P_RB_I_TR] * (w[:, 1] ** 2 + w[:, 2] ** 2))
    return kin + rot + m * p[L.P_GRAVITY] * y[:, L.R_R_CM + 1]


@pytest.fixture(scope="module")
def rigid_run():
    sc = reference_scenario(VACUUM)
    p = pack_params(sc)
    y0 = MODELS["rigid"].initial_state(sc, p)
    y0[L.R_W : L.R_W + 3] = W_RIGID
    raw = integrate(sc, "rigid", y0=y0, params=p)
    assert raw.status == "t_end"
    return sc, p, y0, raw


def test_rigid_energy_conserved(rigid_run):
    sc, p, y0, raw = rigid_run
    e = rigid_energy(raw.y, p)
    de = np.max(np.abs(e - e[0]))
    w0 = y0[L.R_W : L.R_W + 3]
    k_rot = 0.5 * (p[L.P_RB_I_AX] * w0[0] ** 2 + p[L.P_RB_I_TR] * (w0[1] ** 2 + w0[2] ** 2))
    assert k_rot > 1.0
    assert de / abs(e[0]) <= ENERGY_REL_TOL
    assert de <= ENERGY_REL_TOL * k_rot


def test_rigid_mass_centre_parabola(rigid_run):
    sc, p, y0, raw = rigid_run
    r0 = y0[L.R_R_CM : L.R_R_CM + 3]
    v0 = _dcm(y0[L.R_Q : L.R_Q + 4]) @ y0[L.R_V : L.R_V + 3]
    r_exact, v_exact = _parabola(raw.t, r0, v0, p[L.P_GRAVITY])
    r_cm = MODELS["rigid"].positions(raw.y, p)["cm"]
    assert np.max(np.abs(r_cm - r_exact)) <= PARABOLA_POS_TOL
    v_cm = np.array([_dcm(y[L.R_Q : L.R_Q + 4]) @ y[L.R_V : L.R_V + 3] for y in raw.y])
    assert np.max(np.abs(v_cm - v_exact)) <= PARABOLA_VEL_TOL
    # and it does tumble: the body axis turns through a large angle
    nose = MODELS["rigid"].positions(raw.y, p)["dcm_uav"][:, :, 0]
    assert np.min(nose @ nose[0]) < 0.0
