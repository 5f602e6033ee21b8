"""Apparent mass on the inflated radius and its reaction on the air's acceleration.

* ``wind_acceleration_at`` is the material derivative of ``wind_at``: in a 1-cosine
  gust, in interpolated turbulence and through a shear profile with a vertical gust it
  equals ``dw/dt + w_y dw/dh`` formed by central differences of ``wind_at`` (step 1e-6 s
  and 1e-5 m: truncation below 1e-6 m/s^2, the tolerance).
* The apparent mass is ``k_a rho 2/3 pi (D_p / 2)^3`` with ``D_p = 0.7 D0`` by default,
  to 1e-12 relative: 0.19 kg for the 1.2 m canopy at 500 m, not the 0.54 kg of the
  nominal radius.
* A canopy (and UAV) that move with the air, in a gust: no aerodynamic load acts, and
  the chute force that the multibody and rigid models apply is exactly ``m_a Dw/Dt``
  (1e-12 relative); the point mass accelerates at ``(m_a Dw/Dt + m g) / (m + m_a)``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from airdropsim.models import layout as L
from airdropsim.models import multibody, pointmass, rigid
from airdropsim.models.air import environment
from airdropsim.models.loads import chute_apparent_mass
from airdropsim.models.params import pack_params
from airdropsim.models.registry import get_model
from airdropsim.models.work import new_work
from airdropsim.physics.apparent_mass import porosity_factor
from airdropsim.physics.atmosphere import isa_density
from airdropsim.physics.environment import wind_acceleration, wind_velocity
from airdropsim.physics.wind import pack_wind_params, wind_acceleration_at, wind_at
from airdropsim.scenario.load import reference_scenario

NO_TABLE = (0.0, 1.0, np.zeros((1, 3)))


def _numerical_dwdt(t, h, wp, table):
    dt, dh = 1e-6, 1e-5
    dw_dt = (wind_at(t + dt, h, wp, *table) - wind_at(t - dt, h, wp, *table)) / (2 * dt)
    dw_dh = (wind_at(t, h + dh, wp, *table) - wind_at(t, h - dh, wp, *table)) / (2 * dh)
    return dw_dt + wind_at(t, h, wp, *table)[1] * dw_dh


@pytest.mark.parametrize(
    "settings",
    [
        {"gust_amplitude": 6.0, "gust_start_time": 1.0, "gust_duration": 2.0},
        {
            "speed": 8.0,
            "from_heading_deg": 30.0,
            "shear_model": "power",
            "gust_amplitude": 3.0,
            "gust_start_time": 0.5,
            "gust_duration": 3.0,
            "gust_direction": (0.3, 1.0, -0.2),
        },
        {
            "speed": 5.0,
            "shear_model": "log",
            "gust_amplitude": -2.0,
            "gust_start_time": 0.0,
            "gust_duration": 4.0,
            "gust_direction": (0.0, 1.0, 0.0),
        },
    ],
)
def test_air_acceleration_is_the_material_derivative_of_the_wind(settings):
    wp = pack_wind_params(**settings)
    for t in (0.3, 1.37, 1.9, 2.61):
        for h in (35.0, 220.0):
            expected = _numerical_dwdt(t, h, wp, NO_TABLE)
            got = wind_acceleration_at(t, h, wp, *NO_TABLE)
            np.testing.assert_allclose(got, expected, rtol=1e-6, atol=1e-6)


def test_air_acceleration_of_the_turbulence_table_is_its_slope():
    rng = np.random.default_rng(4)
    table = (0.0, 0.05, rng.normal(0.0, 1.5, (40, 3)))
    wp = pack_wind_params(turbulence=True)
    for t in (0.012, 0.43, 1.234, 1.91):  # inside sample intervals
        expected = _numerical_dwdt(t, 100.0, wp, table)
        np.testing.assert_allclose(
            wind_acceleration_at(t, 100.0, wp, *table), expected, rtol=1e-6, atol=1e-6
        )
    # held ends: no acceleration
    assert np.all(wind_acceleration_at(-1.0, 100.0, wp, *table) == 0.0)
    assert np.all(wind_acceleration_at(5.0, 100.0, wp, *table) == 0.0)


def test_apparent_mass_sits_on_the_inflated_radius():
    s = reference_scenario(["parachute.diameter=1.2"])
    p = pack_params(s)
    rho = float(isa_density(500.0))
    r_p = 0.5 * 0.70 * 1.2
    expected = porosity_factor(s.parachute.porosity) * rho * 2.0 / 3.0 * math.pi * r_p**3
    assert chute_apparent_mass(p, rho) == pytest.approx(expected, rel=1e-12)
    assert 0.18 < chute_apparent_mass(p, rho) < 0.20  # the nominal radius would give 0.54 kg


GUST = [
    "wind.gust_amplitude=5.0",
    "wind.gust_start=0.0",
    "wind.gust_direction=[1.0, 0.5, 0.3]",
    "wind.gust_duration=2.0",
    "parachute.modes.enabled=false",
]


def _co_moving_state(name, s, t):
    """Initial state of model ``name`` with every point moving with the (uniform) air."""
    m = get_model(name)
    p = pack_params(s)
    y = m.initial_state(s, p)
    env = environment(s, 5.0)
    w = wind_velocity(env, t, s.deployment.altitude)
    if name == "pointmass":
        y[L.M_V : L.M_V + 3] = w
        return y, p, env
    from airdropsim.physics.rotation import quat_to_dcm

    c = np.empty((3, 3))
    q_slice = slice(L.S_Q_UAV, L.S_Q_UAV + 4) if name == "multibody" else slice(L.R_Q, L.R_Q + 4)
    quat_to_dcm(y[q_slice], c)
    v_slice = slice(L.S_V_UAV, L.S_V_UAV + 3) if name == "multibody" else slice(L.R_V, L.R_V + 3)
    y[v_slice] = c.T @ w
    return y, p, env


@pytest.mark.parametrize("name,module", [("multibody", multibody), ("rigid", rigid)])
def test_chute_force_in_a_gust_is_the_air_acceleration_times_the_apparent_mass(name, module):
    s = reference_scenario(GUST)
    t = 0.6
    y, p, env = _co_moving_state(name, s, t)
    d = np.empty_like(y)
    f_chute, m_a = module.rhs(t, y, p, env, d, new_work())
    # the gust is uniform in space, so the canopy's height does not change Dw/Dt
    a_air = wind_acceleration(env, t, s.deployment.altitude)
    assert np.linalg.norm(a_air) > 1.0
    assert m_a > 0.1
    np.testing.assert_allclose(f_chute, m_a * a_air, rtol=1e-12, atol=1e-12)


def test_point_mass_in_a_gust_accelerates_with_its_apparent_mass():
    s = reference_scenario(GUST)
    t = 0.6
    y, p, env = _co_moving_state("pointmass", s, t)
    d = np.empty_like(y)
    pointmass.rhs(t, y, p, env, d, new_work())
    m = p[L.P_M_TOTAL]
    m_a = chute_apparent_mass(p, float(isa_density(s.deployment.altitude)))
    a_air = wind_acceleration(env, t, s.deployment.altitude)
    g = np.array([0.0, -p[L.P_GRAVITY], 0.0])
    np.testing.assert_allclose(d[L.M_V : L.M_V + 3], (m_a * a_air + m * g) / (m + m_a), rtol=1e-12)


@pytest.mark.parametrize("surface", ["log", "power", "constant"])
@pytest.mark.parametrize("h", [3.0, 75.0, 260.0, 900.0])
def test_air_acceleration_of_a_profile_is_its_material_derivative(surface, h):
    # a sheared profile crossed by a vertical gust: Dw/Dt = dw/dt + w_y dw/dh, against
    # central differences of the wind itself (tolerance 1e-6 m/s^2: the differences'
    # truncation on a piecewise-linear profile away from its levels)
    from airdropsim.physics.environment import calm_environment
    from airdropsim.physics.wind_profile import pack_profile

    heights = np.array([10.0, 150.0, 400.0, 1200.0])
    u = np.array([2.0, 6.0, 9.0, 4.0])
    v = np.array([-1.0, 3.0, 2.5, 8.0])
    table, n = pack_profile(heights, u, v, 30.0, surface=surface)
    gust = pack_wind_params(
        gust_amplitude=4.0, gust_start_time=0.0, gust_duration=3.0, gust_direction=(0, 1, 0)
    )
    env = calm_environment()._replace(wind=gust, profile=table[:n], profile_levels=float(n))
    t, dt, dh = 1.1, 1e-6, 1e-5
    dw_dt = (wind_velocity(env, t + dt, h) - wind_velocity(env, t - dt, h)) / (2 * dt)
    dw_dh = (wind_velocity(env, t, h + dh) - wind_velocity(env, t, h - dh)) / (2 * dh)
    expected = dw_dt + wind_velocity(env, t, h)[1] * dw_dh
    assert abs(wind_velocity(env, t, h)[1]) > 1.0
    np.testing.assert_allclose(wind_acceleration(env, t, h), expected, rtol=0, atol=1e-6)
