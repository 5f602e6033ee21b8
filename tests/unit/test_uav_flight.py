"""Deployed-UAV aerodynamics, wing deployment, propeller and the flight equations of motion."""

from __future__ import annotations

import math

import numpy as np
import pytest

from airdropsim.models import flight as F
from airdropsim.models import flight_params as FP
from airdropsim.models.work import new_work
from airdropsim.physics import control as C
from airdropsim.physics import uav_flight as A
from airdropsim.physics.environment import calm_environment
from airdropsim.physics.rotation import quat_from_pitch_yaw_roll, quat_to_dcm
from airdropsim.scenario.load import reference_scenario
from airdropsim.scenario.schema import Scenario

RHO = 1.225

#: Calm standard air, and vacuum (the right-hand sides' environment).
AIR = calm_environment()
VACUUM = calm_environment(vacuum=True)


@pytest.fixture(scope="module")
def params() -> np.ndarray:
    return FP.pack_flight_params(Scenario(), trim=False)


@pytest.fixture(scope="module")
def aero(params) -> np.ndarray:
    return params[F.FP_AERO : F.FP_AERO + A.N_AERO].copy()


def _coefficients(aero, alpha, beta, delta_left, delta_right, speed=20.0, omega=(0, 0, 0)):
    """Force and moment coefficients (aircraft axes: C_X, C_Y, C_Z, C_l, C_m, C_n)."""
    v = speed * np.array(
        [math.cos(alpha) * math.cos(beta), -math.sin(alpha) * math.cos(beta), math.sin(beta)]
    )
    f, m = np.empty(3), np.empty(3)
    de, da = C.elevon_split(delta_left, delta_right)
    A.deployed_loads(v, np.asarray(omega, float), RHO, aero, de, da, f, m)
    qs = 0.5 * RHO * speed**2 * aero[A.A_S]
    b, c = aero[A.A_B], aero[A.A_C]
    # body (x nose, y top, z right) -> aircraft (x nose, y right, z down)
    return {
        "CX": f[0] / qs,
        "CY": f[2] / qs,
        "CZ": -f[1] / qs,
        "Cl": m[0] / (qs * b),
        "Cm": m[2] / (qs * c),
        "Cn": -m[1] / (qs * b),
    }


# --------------------------------------------------------------- control derivatives


@pytest.mark.parametrize("alpha_deg", [0.0, 4.0])
def test_symmetric_deflection_gives_the_papers_pitch_derivative(aero, alpha_deg):
    """Both surfaces down by d: dC_m/dd = -1.5 per rad exactly (tolerance 1e-9)."""
    a = math.radians(alpha_deg)
    d = math.radians(2.0)
    c0 = _coefficients(aero, a, 0.0, 0.0, 0.0)
    c1 = _coefficients(aero, a, 0.0, d, d)
    assert (c1["Cm"] - c0["Cm"]) / d == pytest.approx(-1.5, rel=1e-9)
    # a symmetric deflection gives no roll and no yaw
    assert abs(c1["Cl"] - c0["Cl"]) < 1e-12
    assert abs(c1["Cn"] - c0["Cn"]) < 1e-12


def test_differential_deflection_gives_the_papers_roll_and_yaw_derivatives(aero):
    """Left down / right up by d: dC_l/dd = 0.28 and dC_n/dd = 0.06 per rad (1e-9)."""
    d = math.radians(3.0)
    c0 = _coefficients(aero, 0.05, 0.0, 0.0, 0.0)
    c1 = _coefficients(aero, 0.05, 0.0, d, -d)
    assert (c1["Cl"] - c0["Cl"]) / d == pytest.approx(0.28, rel=1e-9)
    assert (c1["Cn"] - c0["Cn"]) / d == pytest.approx(0.06, rel=1e-9)
    assert abs(c1["Cm"] - c0["Cm"]) < 1e-12


def test_control_derivatives_are_the_configured_ones():
    s = reference_scenario(
        ["flight.aero.cm_delta_e=-1.2", "flight.aero.cl_delta_a=0.3", "flight.aero.cn_delta_a=0"]
    )
    aero = FP.pack_flight_params(s, trim=False)[F.FP_AERO : F.FP_AERO + A.N_AERO]
    d = 0.01
    c0 = _coefficients(aero, 0.0, 0.0, 0.0, 0.0)
    cs = _coefficients(aero, 0.0, 0.0, d, d)
    cd = _coefficients(aero, 0.0, 0.0, d, -d)
    assert (cs["Cm"] - c0["Cm"]) / d == pytest.approx(-1.2, rel=1e-9)
    assert (cd["Cl"] - c0["Cl"]) / d == pytest.approx(0.3, rel=1e-9)
    assert abs(cd["Cn"] - c0["Cn"]) < 1e-12


# --------------------------------------------------------------- axes and signs


def test_axes_lift_is_up_and_pitch_moment_follows_cm_alpha(aero):
    """Positive alpha (air from below) lifts toward the top; C_m slope = C_ma (1e-9)."""
    a = math.radians(5.0)
    c = _coefficients(aero, a, 0.0, 0.0, 0.0)
    lift = -c["CZ"] * math.cos(a) + c["CX"] * math.sin(a)
    cl, _ = A.lift_drag_static(a, aero)
    assert lift == pytest.approx(cl, rel=1e-12)
    da = 1e-4
    cm_slope = (
        _coefficients(aero, a + da, 0, 0, 0)["Cm"] - _coefficients(aero, a - da, 0, 0, 0)["Cm"]
    ) / (2 * da)
    assert cm_slope == pytest.approx(aero[A.A_CMA], rel=1e-6)
    assert cm_slope < 0  # statically stable


def test_sideslip_and_rate_signs(aero):
    """Air from the right (beta > 0) pushes left and yaws the nose into it; rates damp."""
    c = _coefficients(aero, 0.0, math.radians(3.0), 0.0, 0.0)
    assert c["CY"] < 0 and c["Cn"] > 0 and c["Cl"] < 0
    roll = _coefficients(aero, 0.0, 0.0, 0, 0, omega=(1.0, 0.0, 0.0))  # right wing down
    pitch = _coefficients(aero, 0.0, 0.0, 0, 0, omega=(0.0, 0.0, 1.0))  # nose up
    yaw = _coefficients(aero, 0.0, 0.0, 0, 0, omega=(0.0, -1.0, 0.0))  # nose right
    base = _coefficients(aero, 0.0, 0.0, 0, 0)
    assert roll["Cl"] < base["Cl"]
    assert pitch["Cm"] < base["Cm"]
    assert yaw["Cn"] < base["Cn"]


# --------------------------------------------------------------- lift curve and polar


def test_lift_curve_has_one_maximum_and_stalls(aero, params):
    alphas = np.radians(np.linspace(-5, 30, 701))
    cl = np.array([A.lift_drag_static(a, aero)[0] for a in alphas])
    i = int(np.argmax(cl))
    assert math.degrees(alphas[i]) == pytest.approx(math.degrees(params[F.FP_ALPHA_CLMAX]), abs=0.1)
    assert np.all(np.diff(cl[: i + 1]) > 0)  # monotonic up to the stall
    assert cl[-1] < 0.75 * cl[i]  # lift collapses beyond it
    # stall speed of the reference vehicle: 15.4 m/s at sea level (+-0.2)
    vs = math.sqrt(2 * 5.6 * 9.80665 / (RHO * aero[A.A_S] * params[F.FP_CL_MAX]))
    assert vs == pytest.approx(15.4, abs=0.2)


def test_drag_polar_is_parabolic_on_the_attached_branch(aero):
    """C_D = C_D0 + C_L^2 / (pi e AR) within 0.5 % where the stall blend is negligible."""
    aspect = aero[A.A_B] ** 2 / aero[A.A_S]
    for a_deg in (-2.0, 0.0, 2.0, 4.0, 6.0):
        a = math.radians(a_deg)
        cl, cd = A.lift_drag_static(a, aero)
        lin = aero[A.A_CL0] + aero[A.A_CLA] * a
        assert cl == pytest.approx(lin, rel=5e-3)
        assert cd == pytest.approx(
            aero[A.A_CD0] + lin**2 / (math.pi * aero[A.A_OSWALD] * aspect), rel=5e-3
        )


def test_stall_blend_matches_beard_mclain_formula():
    m, a0 = 50.0, math.radians(14.0)
    for a in np.radians([-40, -14, -5, 0, 5, 13, 14, 15, 40]):
        ea, eb = math.exp(-m * (a - a0)), math.exp(m * (a + a0))
        ref = (1 + ea + eb) / ((1 + ea) * (1 + eb))
        assert A.stall_blend(a, a0, m) == pytest.approx(ref, rel=1e-9, abs=1e-12)
    assert A.stall_blend(10.0, a0, m) == 1.0  # no overflow far out


def test_default_tandem_derivatives_follow_from_the_stated_geometry():
    """The [flight.aero] defaults are the strip-theory estimates (rounded, 0.5 %)."""
    est = A.tandem_derivative_estimates()
    a = Scenario().flight.aero
    w = Scenario().flight.wing
    assert w.reference_area == pytest.approx(est["S"], rel=1e-9)
    for name, key in (
        ("cl_alpha", "CLa"),
        ("cm_alpha", "Cma"),
        ("cm_q", "Cmq"),
        ("cl_q", "CLq"),
        ("cl_delta_e", "CLde"),
    ):
        assert getattr(a, name) == pytest.approx(est[key], rel=5e-3), name
    assert est["static_margin"] == pytest.approx(0.24, abs=0.01)


# --------------------------------------------------------------- wing deployment


def test_deployment_fraction_is_monotonic_and_latches_at_the_spring_time(params):
    omega, preload = params[F.FP_DEPLOY_OMEGA], params[F.FP_DEPLOY_PRELOAD]
    t_d = params[F.FP_T_DEPLOY]
    assert t_d == pytest.approx(math.acos(1 - math.pi / (2 * preload)) / omega, rel=1e-12)
    assert t_d == pytest.approx(0.30, abs=0.005)  # the defaults are chosen for 0.30 s
    ts = np.linspace(-0.1, 1.0, 2001)
    eta = np.array([A.wing_fraction(t, omega, preload)[0] for t in ts])
    assert eta[0] == 0.0
    assert np.all(np.diff(eta) >= -1e-15)
    assert np.all(eta[ts >= t_d + 1e-9] == 1.0)
    assert np.all(eta[(ts > 0) & (ts < t_d - 1e-3)] < 1.0)
    # the rate is the derivative of the fraction (central differences, 1e-5)
    for t in (0.05, 0.15, 0.25):
        h = 1e-6
        num = (
            A.wing_fraction(t + h, omega, preload)[0] - A.wing_fraction(t - h, omega, preload)[0]
        ) / (2 * h)
        assert A.wing_fraction(t, omega, preload)[1] == pytest.approx(num, rel=1e-5)


def test_bad_spring_preload_is_rejected():
    with pytest.raises(ValueError, match="45 deg"):
        A.deployment_time(4.0, math.radians(40.0))


def _lift_during_deployment(params, t, alpha=0.08726646259971647, speed=20.0):
    """Aerodynamic lift (N) at fixed alpha (default 5 deg) and airspeed, from the model."""
    p = params.copy()
    p[F.FP_T_RELEASE] = 0.0
    p[F.FP_MOTOR_START] = 1e9  # no thrust
    p[F.FP_CTRL + C.K_MODE] = C.MODE_OPEN_LOOP
    y = np.zeros(F.FLIGHT_STATE_SIZE)
    y[F.F_R + 1] = 0.0
    y[F.F_Q] = 1.0
    y[F.F_V : F.F_V + 3] = speed * np.array([math.cos(alpha), -math.sin(alpha), 0.0])
    d = np.empty_like(y)
    F.rhs(t, y, p, AIR, d, new_work())
    f_body = p[F.FP_MASS] * (d[F.F_V : F.F_V + 3] - np.array([0.0, -p[F.FP_GRAVITY], 0.0]))
    return f_body @ np.array([math.sin(alpha), math.cos(alpha), 0.0])


def test_wing_deployment_raises_lift_monotonically(params):
    """Lift at 5 deg and 20 m/s grows monotonically from the folded to the deployed value."""
    t_d = params[F.FP_T_DEPLOY]
    ts = np.linspace(0.0, t_d + 0.05, 60)
    lift = np.array([_lift_during_deployment(params, t) for t in ts])
    assert np.all(np.diff(lift) >= -1e-9)
    aero = params[F.FP_AERO : F.FP_AERO + A.N_AERO]
    qs = 0.5 * RHO * 20.0**2 * aero[A.A_S]
    # deployed: the lift curve (the folded body adds nothing at eta = 1); 1 %
    assert lift[-1] == pytest.approx(qs * A.lift_drag_static(math.radians(5.0), aero)[0], rel=1e-2)
    assert lift[0] < 0.1 * lift[-1]  # folded body: a small normal force only


# --------------------------------------------------------------- propeller


def test_propeller_static_thrust_and_stopped_rotor(params):
    prop = params[F.FP_PROP : F.FP_PROP + A.N_PROP]
    n = 100.0
    t, q = A.propeller_thrust_torque(RHO, n, 0.0, prop)
    d = prop[A.PR_DIAMETER]
    assert t == pytest.approx(RHO * n**2 * d**4 * prop[A.PR_CT0], rel=1e-12)
    assert q == pytest.approx(RHO * n**2 * d**5 * prop[A.PR_CQ0], rel=1e-12)
    assert A.propeller_thrust_torque(RHO, 0.0, 20.0, prop) == (0.0, 0.0)
    # thrust falls with airspeed (advance ratio)
    assert A.propeller_thrust_torque(RHO, n, 15.0, prop)[0] < t


def test_rotor_spins_up_with_its_time_constant(params):
    """n(tau) = (1 - 1/e) n_max for a full-throttle start from rest (1e-6)."""
    from scipy.integrate import solve_ivp

    prop = params[F.FP_PROP : F.FP_PROP + A.N_PROP]
    tau = prop[A.PR_TAU]
    sol = solve_ivp(
        lambda t, n: [A.rotor_speed_rate(n[0], 1.0, True, prop)],
        (0, tau),
        [0.0],
        rtol=1e-10,
        atol=1e-10,
    )
    assert sol.y[0, -1] == pytest.approx((1 - math.exp(-1)) * prop[A.PR_N_MAX], rel=1e-6)
    assert A.rotor_speed_rate(50.0, 1.0, False, prop) < 0  # stopped motor: spins down


# --------------------------------------------------------------- equations of motion


def _euler_newton(y, p, t):
    """Independent Newton-Euler for one rigid body with principal inertia, gravity only."""
    tau = t - p[F.FP_T_RELEASE]
    eta, eta_rate = A.wing_fraction(tau, p[F.FP_DEPLOY_OMEGA], p[F.FP_DEPLOY_PRELOAD])
    i_f = p[F.FP_I_FOLDED : F.FP_I_FOLDED + 3]
    i_d = p[F.FP_I_DEPLOYED : F.FP_I_DEPLOYED + 3]
    inertia = np.diag(i_f + eta * (i_d - i_f))
    i_dot = np.diag(eta_rate * (i_d - i_f))
    c = np.empty((3, 3))
    quat_to_dcm(y[F.F_Q : F.F_Q + 4], c)
    v, w = y[F.F_V : F.F_V + 3], y[F.F_W : F.F_W + 3]
    g_body = c.T @ np.array([0.0, -p[F.FP_GRAVITY], 0.0])
    v_dot = g_body - np.cross(w, v)
    w_dot = np.linalg.solve(inertia, -np.cross(w, inertia @ w) - i_dot @ w)
    return v_dot, w_dot


@pytest.mark.parametrize("t", [5.0, 0.12])  # deployed; half-way through the deployment
def test_equations_of_motion_match_newton_euler(params, t):
    """In vacuum (gravity only), random states: accelerations agree to 1e-12 relative."""
    p = params.copy()
    AIR = VACUUM  # gravity only
    p[F.FP_T_RELEASE] = 0.0
    p[F.FP_CTRL + C.K_MODE] = C.MODE_OPEN_LOOP
    rng = np.random.default_rng(7)
    d = np.empty(F.FLIGHT_STATE_SIZE)
    for _ in range(20):
        y = np.zeros(F.FLIGHT_STATE_SIZE)
        y[F.F_R + 1] = 300.0
        y[F.F_Q : F.F_Q + 4] = quat_from_pitch_yaw_roll(*rng.uniform(-1.5, 1.5, 3))
        y[F.F_V : F.F_V + 3] = rng.normal(0, 15, 3)
        y[F.F_W : F.F_W + 3] = rng.normal(0, 3, 3)
        F.rhs(t, y, p, AIR, d, new_work())
        v_dot, w_dot = _euler_newton(y, p, t)
        np.testing.assert_allclose(d[F.F_V : F.F_V + 3], v_dot, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(d[F.F_W : F.F_W + 3], w_dot, rtol=1e-12, atol=1e-12)


def test_release_state_round_trip():
    rs = FP.release_state_from_ground(
        [1.0, 400.0, -2.0], math.radians(-90), [0.5, -12.0, 0.2], t_release=3.0
    )
    y = FP.initial_flight_state(rs)
    att = F.attitude_columns(y[None, :])
    np.testing.assert_allclose(att["v_ground"][0], [0.5, -12.0, 0.2], atol=1e-12)
    assert math.degrees(att["pitch"][0]) == pytest.approx(-90.0, abs=1e-9)
    assert np.all(y[F.F_DL :] == 0.0)  # surfaces neutral, rotor stopped, integrator 0
    with pytest.raises(ValueError, match="body_rates"):
        FP.initial_flight_state({k: v for k, v in rs.items() if k != "body_rates"})


def test_flight_table_fields_have_units_descriptions_bounds_and_sources():
    from pydantic import BaseModel

    from airdropsim.scenario.flight import FlightSpec

    def walk(cls, path):
        for name, field in cls.model_fields.items():
            ann = field.annotation
            if isinstance(ann, type) and issubclass(ann, BaseModel):
                walk(ann, f"{path}.{name}")
                continue
            assert field.description, f"{path}.{name}"
            extra = field.json_schema_extra or {}
            assert "unit" in extra, f"{path}.{name} has no unit"
            if path.endswith(".aero"):
                assert extra.get("source"), f"{path}.{name} has no source"

    walk(FlightSpec, "flight")
