"""Canopy aerodynamics with six modal couplings (Guo et al. 2026; MODEL.md section 3).

Forces act at the canopy centre.  With ``v`` the canopy's velocity relative to the
air in chute axes (``x`` from the canopy toward the payload, the direction of motion
in a steady descent), the *incidence vector* is ``s = (v_y, v_z) / |v|``: its length is
``sin(alpha)`` (total angle of attack) and it points along the lateral velocity.

The paper's effective angle of attack is written for one plane.  In three dimensions
we keep it as a vector, so that every load is smooth when the lateral velocity
passes through zero (a scalar total angle would flip direction there and make the
loads discontinuous).  Each mode has a direction: ``axial`` (breathing: symmetric
deformation) or ``y``/``z`` (lateral bending in that chute axis).  Lateral modes
shift the incidence (paper's ``eta_i q_i``), the asymmetric-deformation term
``eta_asym`` shifts it along chute ``y``::

    s_eff = s + sum_lateral(eta_i q_i e_i) + eta_asym e_y

With ``alpha_eff = asin(|s_eff|)`` and ``n = s_eff / |s_eff|``::

    drag   D = q S0 (C_D0 + sum(C_D,i q_i + C'_D,i q_i'))              along -v/|v|
    normal N = q S0 (C_N(alpha_eff) n + sum_lateral(C_L,i q_i e_i))      along -(...)
    moment M = q S0 D0 (C_m0 s_eff + sum_lateral(C_m,i q_i e_i)) x e_x  (rotated)

``C_N > 0`` opposes the lateral velocity: it turns the canopy axis into the relative
wind (restoring).  ``C_m > 0`` increases the incidence.  The baseline moment is
``C_m0`` times ``sin(alpha_eff)``, so it vanishes at zero incidence as symmetry
requires.  ``C_N(alpha)`` is ``C_Na sin a cos a`` for a statically stable canopy
(conical, ribbon, guide surface; Knacke, *Parachute Recovery Systems Design Manual*,
NWC TP 6575, 1992, section 5.1), or ``-C_Na sin a cos a (1 - sin^2 a / sin^2 a_trim)``
for a solid flat circular canopy, which is unstable about zero incidence and glides
at ``a_trim``.

The modal force is not given in the paper; we define it as dynamic pressure times
area times a participation factor ``p_i``, applied to the symmetric pressure load for
axial modes and to the lateral load for lateral modes::

    F_i = q S0 p_i              (axial)
    F_i = q S0 p_i s_eff . e_i  (lateral)
"""

from __future__ import annotations

import math

import numba
import numpy as np

STABILITY_STABLE = 0
STABILITY_FLAT_CIRCULAR = 1

N_MODES = 6
MODE_AXIAL = 0
MODE_Y = 1
MODE_Z = 2
MODE_DIRECTIONS = {"axial": MODE_AXIAL, "y": MODE_Y, "z": MODE_Z}


@numba.njit(cache=True, nogil=True)
def normal_force_coefficient(alpha, slope, stability, trim_angle):
    """Normal-force coefficient C_N(alpha) of the canopy (see module docstring).

    Parameters
    ----------
    alpha : float
        Effective total angle of attack, rad.
    slope : float
        ``C_Na``, 1/rad.
    stability : int
        ``STABILITY_STABLE`` or ``STABILITY_FLAT_CIRCULAR``.
    trim_angle : float
        Glide angle of the flat circular canopy, rad.
    """
    s = math.sin(alpha)
    c = math.cos(alpha)
    if stability == STABILITY_STABLE:
        return slope * s * c
    st = math.sin(trim_angle)
    return -slope * s * c * (1.0 - (s * s) / (st * st))


@numba.njit(cache=True, nogil=True)
def canopy_loads(
    v_rel,
    rho,
    area,
    diameter,
    cd0,
    cn_slope,
    stability,
    trim_angle,
    cm0,
    modes_on,
    q_modal,
    qd_modal,
    direction,
    participation,
    eta,
    eta_asym,
    cd_i,
    cdr_i,
    cl_i,
    cm_i,
    force,
    moment,
    modal_force,
):
    """Aerodynamic force, moment (chute axes, N and N m) and modal forces (N).

    Parameters
    ----------
    v_rel : (3,) array
        Canopy-centre velocity relative to the air, chute axes, m/s.
    rho : float
        Air density, kg/m^3.
    area, diameter : float
        Nominal area S0 (m^2) and diameter D0 (m).
    q_modal, qd_modal : (6,) arrays
        Modal displacements (m) and rates (m/s).
    direction : (6,) array
        Mode directions: ``MODE_AXIAL`` (0), ``MODE_Y`` (1) or ``MODE_Z`` (2).
    force, moment, modal_force : arrays
        Outputs, overwritten.
    """
    vx = v_rel[0]
    vy = v_rel[1]
    vz = v_rel[2]
    speed = math.sqrt(vx * vx + vy * vy + vz * vz)
    for k in range(3):
        force[k] = 0.0
        moment[k] = 0.0
    for i in range(N_MODES):
        modal_force[i] = 0.0
    if speed < 1e-12 or rho <= 0.0:
        return
    qbar_s = 0.5 * rho * speed * speed * area
    sy = vy / speed
    sz = vz / speed
    cd = cd0
    ly = 0.0  # modal lateral-force coefficients along chute y and z
    lz = 0.0
    my = 0.0  # modal moment coefficients (incidence-vector form)
    mz = 0.0
    if modes_on:
        sy += eta_asym
        for i in range(N_MODES):
            cd += cd_i[i] * q_modal[i] + cdr_i[i] * qd_modal[i]
            d = int(direction[i])
            if d == MODE_Y:
                sy += eta[i] * q_modal[i]
                ly += cl_i[i] * q_modal[i]
                my += cm_i[i] * q_modal[i]
            elif d == MODE_Z:
                sz += eta[i] * q_modal[i]
                lz += cl_i[i] * q_modal[i]
                mz += cm_i[i] * q_modal[i]
        for i in range(N_MODES):
            d = int(direction[i])
            if d == MODE_Y:
                modal_force[i] = qbar_s * participation[i] * sy
            elif d == MODE_Z:
                modal_force[i] = qbar_s * participation[i] * sz
            else:
                modal_force[i] = qbar_s * participation[i]
    s_mag = math.sqrt(sy * sy + sz * sz)
    # C_N(alpha) n, written through the incidence vector so it is smooth at s = 0
    cn_over_s = 0.0
    if s_mag < 1.0:
        cos_a = math.sqrt(1.0 - s_mag * s_mag)
        if stability == STABILITY_STABLE:
            cn_over_s = cn_slope * cos_a
        else:
            st = math.sin(trim_angle)
            cn_over_s = -cn_slope * cos_a * (1.0 - (s_mag * s_mag) / (st * st))
    f_drag = qbar_s * cd / speed
    force[0] = -f_drag * vx
    force[1] = -f_drag * vy - qbar_s * (cn_over_s * sy + ly)
    force[2] = -f_drag * vz - qbar_s * (cn_over_s * sz + lz)
    # moment of the incidence-vector coefficients (cy, cz): about (e_y, e_z) x e_x
    m_ref = qbar_s * diameter
    cy = cm0 * sy + my
    cz = cm0 * sz + mz
    moment[1] = m_ref * cz
    moment[2] = -m_ref * cy


@numba.njit(cache=True, nogil=True)
def modal_accelerations(q_modal, qd_modal, modal_force, omega_n, zeta, modal_mass, out):
    """``q'' = F / m - 2 zeta w q' - w^2 q`` for each mode (MODEL.md section 3)."""
    for i in range(N_MODES):
        w = omega_n[i]
        out[i] = (
            modal_force[i] / modal_mass[i] - 2.0 * zeta[i] * w * qd_modal[i] - w * w * q_modal[i]
        )


def steady_descent_rate(mass, gravity, rho, cd_area):
    """Analytic terminal velocity ``sqrt(2 m g / (rho C_D S))``, m/s."""
    return float(np.sqrt(2.0 * mass * gravity / (rho * cd_area)))
