"""Aerodynamics of the folded UAV: a finned body of revolution.

Body axes: ``x`` along the long axis toward the nose.  With ``v`` the velocity
relative to the air in body axes, ``alpha = atan2(|v_yz|, v_x)``::

    axial   F_x = -1/2 rho A C_A v_x |v_x|
    normal  F_n = -q A (C_Na sin a cos a + C_dc (L D / A) sin^2 a) n   at x_cp
    damping M   = 1/4 rho |v| A L^2 C_mq w_yz,   M_x = 1/4 rho |v| A D^2 C_lp p

``A`` is the frontal area, ``n`` the lateral-velocity direction.  The potential-flow
normal-force slope of a slender body is 2 per rad (Munk 1924); the viscous crossflow
term is Allen & Perkins, NACA TR-1048 (1951).  A centre of pressure behind the mass
centre (``x_cp < 0``) makes the body weathercock into the relative wind.
"""

from __future__ import annotations

import math

import numba


@numba.njit(cache=True, nogil=True)
def folded_uav_loads(
    v_rel,
    omega,
    rho,
    length,
    diameter,
    c_axial,
    cn_slope,
    c_crossflow,
    x_cp,
    c_mq,
    c_lp,
    force,
    moment,
):
    """Force (N) at the mass centre and moment (N m) about it, body axes.

    Parameters
    ----------
    v_rel : (3,) array
        Mass-centre velocity relative to the air, body axes, m/s.
    omega : (3,) array
        Angular velocity, body axes, rad/s.
    rho : float
        Air density, kg/m^3.
    """
    for k in range(3):
        force[k] = 0.0
        moment[k] = 0.0
    if rho <= 0.0:
        return
    area = 0.25 * math.pi * diameter * diameter
    vx = v_rel[0]
    vy = v_rel[1]
    vz = v_rel[2]
    speed = math.sqrt(vx * vx + vy * vy + vz * vz)
    if speed < 1e-12:
        return
    force[0] = -0.5 * rho * area * c_axial * vx * abs(vx)
    lat = math.sqrt(vy * vy + vz * vz)
    if lat > 1e-12:
        s = lat / speed
        c = vx / speed
        qbar = 0.5 * rho * speed * speed
        cn = cn_slope * s * c + c_crossflow * (length * diameter / area) * s * s
        f_n = qbar * area * cn
        fy = -f_n * vy / lat
        fz = -f_n * vz / lat
        force[1] = fy
        force[2] = fz
        # moment of the normal force applied at (x_cp, 0, 0)
        moment[1] = -x_cp * fz
        moment[2] = x_cp * fy
    k_pitch = 0.25 * rho * speed * area * length * length * c_mq
    k_roll = 0.25 * rho * speed * area * diameter * diameter * c_lp
    moment[0] += k_roll * omega[0]
    moment[1] += k_pitch * omega[1]
    moment[2] += k_pitch * omega[2]
