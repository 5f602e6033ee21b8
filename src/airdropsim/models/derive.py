"""Symbolic derivation of the equations of motion with Kane's method.

The parachute-UAV system of Guo et al. (2026) is three rigid bodies in a chain:

* the UAV, a free body (6 DOF);
* the link bearing, a revolute joint about the UAV's long axis ``B.x`` (1 DOF);
* the parachute (canopy and risers), a spherical joint at the bearing (3 DOF).

The canopy's apparent (added) mass is a fourth, weightless body rigidly attached to
the parachute at the canopy centre: an isotropic added mass ``m_a`` with an added
inertia.  Isotropic added mass is RocketPy's model (``a = F / (m_p + m_a)`` on all
three axes); its Munk moment vanishes, so it is exactly representable by a rigid body
that carries inertia but no weight.

The equations are kept in the form ``M(q) u' = f(q, u, loads)``.  The generalized
speeds are body-frame quantities, and gravity enters as the vector ``g`` expressed in
the UAV frame, so neither ``M`` nor ``f`` depends on the UAV's attitude: the attitude is
carried by a quaternion that is integrated outside the symbolic model, and no chart
singularity can stop a run.  The parachute's orientation relative to the bearing is a
quaternion too.

References
----------
Kane, T. R., Levinson, D. A., *Dynamics: Theory and Applications*, McGraw-Hill, 1985.
Guo, H. et al., "Trajectory simulation of multi-body parachute system for
airdrop-capable UAVs based on fluid-structure interaction", PLoS One 21(3), 2026.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sm
import sympy.physics.mechanics as me

__all__ = [
    "MULTIBODY_PARAMS",
    "MULTIBODY_LOADS",
    "RIGID_PARAMS",
    "RIGID_LOADS",
    "Derivation",
    "derive_multibody",
    "derive_rigid",
    "quaternion_rate_matrix",
]

#: Parameter symbols of the multibody model, in the order of the generated kernel.
MULTIBODY_PARAMS = (
    "m_uav",  # UAV mass, kg
    "i_uav_xx",  # UAV principal inertia about its long axis, kg m^2
    "i_uav_yy",
    "i_uav_zz",
    "m_bearing",  # link bearing mass, kg
    "i_bearing_ax",  # bearing inertia about the UAV axis, kg m^2
    "i_bearing_tr",  # bearing transverse inertia, kg m^2
    "l_bearing",  # bearing mass centre behind the UAV mass centre, m
    "l_joint",  # spherical joint behind the UAV mass centre, m
    "m_chute",  # canopy + risers mass, kg
    "i_chute_ax",  # chute inertia about its own axis, about its mass centre, kg m^2
    "i_chute_tr",  # chute transverse inertia about its mass centre, kg m^2
    "l_chute",  # chute mass centre behind the joint, m
    "m_added",  # isotropic apparent mass, kg
    "i_added_ax",  # apparent inertia about the chute axis, kg m^2
    "i_added_tr",  # apparent transverse inertia, kg m^2
    "l_added",  # canopy centre (apparent-mass centre) behind the joint, m
)

#: Load inputs of the multibody kernel (numbers computed at run time).
MULTIBODY_LOADS = (
    "g_x",  # gravity vector in UAV body axes, m/s^2
    "g_y",
    "g_z",
    "f_uav_x",  # aerodynamic force on the UAV at its mass centre, UAV axes, N
    "f_uav_y",
    "f_uav_z",
    "t_uav_x",  # aerodynamic moment on the UAV about its mass centre, UAV axes, N m
    "t_uav_y",
    "t_uav_z",
    "t_bearing",  # torque of the UAV on the bearing about B.x (friction), N m
    "f_chute_x",  # aerodynamic force on the chute at its mass centre, chute axes, N
    "f_chute_y",
    "f_chute_z",
    "t_chute_x",  # aerodynamic moment on the chute about its mass centre, chute axes
    "t_chute_y",
    "t_chute_z",
)

#: Parameters of the one-body rigid model (the paper's RBD).
RIGID_PARAMS = (
    "m_total",  # mass of UAV + bearing + chute, kg
    "i_total_ax",  # inertia about the body axis, about the mass centre, kg m^2
    "i_total_tr",  # transverse inertia about the mass centre, kg m^2
    "m_added",  # isotropic apparent mass, kg
    "i_added_ax",
    "i_added_tr",
    "l_added",  # apparent-mass centre behind the mass centre, m
)

RIGID_LOADS = (
    "g_x",
    "g_y",
    "g_z",
    "f_x",  # total aerodynamic force at the mass centre, body axes, N
    "f_y",
    "f_z",
    "t_x",  # total aerodynamic moment about the mass centre, body axes, N m
    "t_y",
    "t_z",
)


@dataclass(frozen=True)
class Derivation:
    """Result of a symbolic derivation.

    Attributes
    ----------
    mass_matrix, forcing
        ``M`` (n x n) and ``f`` (n) of ``M u' = f``.
    coordinates
        Symbols of the configuration variables on which ``M`` and ``f`` depend.
    speeds
        Symbols of the generalized speeds.
    params, loads
        Parameter and load symbols, in kernel order.
    extras
        Further expressions to generate (name -> matrix), e.g. the direction cosines.
    """

    mass_matrix: sm.Matrix
    forcing: sm.Matrix
    coordinates: tuple
    speeds: tuple
    params: tuple
    loads: tuple
    extras: dict


def quaternion_rate_matrix(e0, e1, e2, e3) -> sm.Matrix:
    """Matrix ``G`` with ``e' = G @ omega`` for a body-frame angular velocity.

    The quaternion follows sympy's ``orient_quaternion`` convention (scalar first);
    ``omega`` is the angular velocity of the child frame expressed in the child frame.
    """
    half = sm.Rational(1, 2)
    return half * sm.Matrix(
        [
            [-e1, -e2, -e3],
            [e0, -e3, e2],
            [e3, e0, -e1],
            [-e2, e1, e0],
        ]
    )


def _to_plain(exprs, dyn_syms, plain_syms):
    """Replace dynamic symbols by plain symbols (no time dependence)."""
    subs = dict(zip(dyn_syms, plain_syms, strict=True))
    return exprs.xreplace(subs)


def derive_multibody() -> Derivation:
    """Derive the 10-DOF parachute-UAV equations with ``KanesMethod``.

    Returns
    -------
    Derivation
        ``M`` is 10 x 10, ``f`` has 10 rows.  Speeds are ordered
        ``[v_uav_body (3), omega_uav_body (3), bearing_rate, omega_chute_rel (3)]``;
        ``omega_chute_rel`` is the chute's angular velocity relative to the bearing,
        in chute axes.  Coordinates are ``[bearing_angle, e0, e1, e2, e3]``, the
        bearing angle about ``B.x`` and the chute-relative quaternion.
    """
    p = dict(zip(MULTIBODY_PARAMS, sm.symbols(MULTIBODY_PARAMS, real=True), strict=True))
    ld = dict(zip(MULTIBODY_LOADS, sm.symbols(MULTIBODY_LOADS, real=True), strict=True))

    phi, e0, e1, e2, e3 = me.dynamicsymbols("phi e0 e1 e2 e3")
    u = me.dynamicsymbols("u1:11")

    frame_n = me.ReferenceFrame("N")  # inertial (only its role as reference matters)
    frame_b = me.ReferenceFrame("B")  # UAV body axes
    frame_r = me.ReferenceFrame("R")  # bearing axes, rotated by phi about B.x
    frame_c = me.ReferenceFrame("C")  # chute axes, x from canopy toward the payload

    frame_b.set_ang_vel(frame_n, u[3] * frame_b.x + u[4] * frame_b.y + u[5] * frame_b.z)
    frame_r.orient_axis(frame_b, frame_b.x, phi)
    frame_r.set_ang_vel(frame_b, u[6] * frame_b.x)
    frame_c.orient_quaternion(frame_r, (e0, e1, e2, e3))
    frame_c.set_ang_vel(frame_r, u[7] * frame_c.x + u[8] * frame_c.y + u[9] * frame_c.z)

    origin = me.Point("O")
    origin.set_vel(frame_n, 0)
    p_uav = me.Point("P_uav")
    p_uav.set_vel(frame_n, u[0] * frame_b.x + u[1] * frame_b.y + u[2] * frame_b.z)
    p_bearing = p_uav.locatenew("P_bearing", -p["l_bearing"] * frame_b.x)
    p_bearing.v2pt_theory(p_uav, frame_n, frame_b)
    p_joint = p_uav.locatenew("P_joint", -p["l_joint"] * frame_b.x)
    p_joint.v2pt_theory(p_uav, frame_n, frame_b)
    p_chute = p_joint.locatenew("P_chute", -p["l_chute"] * frame_c.x)
    p_chute.v2pt_theory(p_joint, frame_n, frame_c)
    p_added = p_joint.locatenew("P_added", -p["l_added"] * frame_c.x)
    p_added.v2pt_theory(p_joint, frame_n, frame_c)

    uav = me.RigidBody(
        "uav",
        p_uav,
        frame_b,
        p["m_uav"],
        (me.inertia(frame_b, p["i_uav_xx"], p["i_uav_yy"], p["i_uav_zz"]), p_uav),
    )
    bearing = me.RigidBody(
        "bearing",
        p_bearing,
        frame_r,
        p["m_bearing"],
        (
            me.inertia(frame_r, p["i_bearing_ax"], p["i_bearing_tr"], p["i_bearing_tr"]),
            p_bearing,
        ),
    )
    chute = me.RigidBody(
        "chute",
        p_chute,
        frame_c,
        p["m_chute"],
        (me.inertia(frame_c, p["i_chute_ax"], p["i_chute_tr"], p["i_chute_tr"]), p_chute),
    )
    added = me.RigidBody(
        "added_mass",
        p_added,
        frame_c,
        p["m_added"],
        (me.inertia(frame_c, p["i_added_ax"], p["i_added_tr"], p["i_added_tr"]), p_added),
    )

    gravity = ld["g_x"] * frame_b.x + ld["g_y"] * frame_b.y + ld["g_z"] * frame_b.z
    f_uav = ld["f_uav_x"] * frame_b.x + ld["f_uav_y"] * frame_b.y + ld["f_uav_z"] * frame_b.z
    t_uav = ld["t_uav_x"] * frame_b.x + ld["t_uav_y"] * frame_b.y + ld["t_uav_z"] * frame_b.z
    f_chute = (
        ld["f_chute_x"] * frame_c.x + ld["f_chute_y"] * frame_c.y + ld["f_chute_z"] * frame_c.z
    )
    t_chute = (
        ld["t_chute_x"] * frame_c.x + ld["t_chute_y"] * frame_c.y + ld["t_chute_z"] * frame_c.z
    )
    t_bearing = ld["t_bearing"] * frame_b.x

    # The added mass carries inertia but no weight (buoyancy of the entrained air
    # cancels it), so gravity acts on the three material bodies only.
    loads = [
        (p_uav, p["m_uav"] * gravity + f_uav),
        (frame_b, t_uav - t_bearing),
        (p_bearing, p["m_bearing"] * gravity),
        (frame_r, t_bearing),
        (p_chute, p["m_chute"] * gravity + f_chute),
        (frame_c, t_chute),
    ]

    quat = (e0, e1, e2, e3)
    quat_rate = quaternion_rate_matrix(*quat) * sm.Matrix(u[7:10])
    kd_eqs = [phi.diff() - u[6]] + [q.diff() - r for q, r in zip(quat, quat_rate, strict=True)]

    kane = me.KanesMethod(frame_n, q_ind=[phi, *quat], u_ind=u, kd_eqs=kd_eqs)
    kane.kanes_equations([uav, bearing, chute, added], loads)
    mass = kane.mass_matrix
    forcing = kane.forcing

    coords = sm.symbols("bearing_angle q_e0 q_e1 q_e2 q_e3", real=True)
    speeds = sm.symbols(
        "v_uav_x v_uav_y v_uav_z w_uav_x w_uav_y w_uav_z bearing_rate w_rel_x w_rel_y w_rel_z",
        real=True,
    )
    dyn = [phi, *quat, *u]
    plain = [*coords, *speeds]
    mass = _to_plain(mass, dyn, plain)
    forcing = _to_plain(forcing, dyn, plain)

    dcm_b_c = _to_plain(frame_b.dcm(frame_c), [phi, *quat], list(coords))
    return Derivation(
        mass_matrix=mass,
        forcing=forcing,
        coordinates=coords,
        speeds=speeds,
        params=tuple(p.values()),
        loads=tuple(ld.values()),
        extras={"dcm_b_c": dcm_b_c},
    )


def derive_rigid() -> Derivation:
    """Derive the one-body (RBD) model: UAV, bearing and chute locked in line.

    The apparent mass sits at the canopy centre, ``l_added`` behind the mass centre,
    so the body's inertial centre and its centre of gravity differ, as they do for
    the multibody system in its hanging configuration.
    """
    p = dict(zip(RIGID_PARAMS, sm.symbols(RIGID_PARAMS, real=True), strict=True))
    ld = dict(zip(RIGID_LOADS, sm.symbols(RIGID_LOADS, real=True), strict=True))
    u = me.dynamicsymbols("u1:7")
    frame_n = me.ReferenceFrame("N")
    frame_b = me.ReferenceFrame("B")
    frame_b.set_ang_vel(frame_n, u[3] * frame_b.x + u[4] * frame_b.y + u[5] * frame_b.z)
    p_cm = me.Point("P_cm")
    p_cm.set_vel(frame_n, u[0] * frame_b.x + u[1] * frame_b.y + u[2] * frame_b.z)
    p_added = p_cm.locatenew("P_added", -p["l_added"] * frame_b.x)
    p_added.v2pt_theory(p_cm, frame_n, frame_b)
    body = me.RigidBody(
        "system",
        p_cm,
        frame_b,
        p["m_total"],
        (me.inertia(frame_b, p["i_total_ax"], p["i_total_tr"], p["i_total_tr"]), p_cm),
    )
    added = me.RigidBody(
        "added_mass",
        p_added,
        frame_b,
        p["m_added"],
        (me.inertia(frame_b, p["i_added_ax"], p["i_added_tr"], p["i_added_tr"]), p_added),
    )
    gravity = ld["g_x"] * frame_b.x + ld["g_y"] * frame_b.y + ld["g_z"] * frame_b.z
    force = ld["f_x"] * frame_b.x + ld["f_y"] * frame_b.y + ld["f_z"] * frame_b.z
    torque = ld["t_x"] * frame_b.x + ld["t_y"] * frame_b.y + ld["t_z"] * frame_b.z
    loads = [(p_cm, p["m_total"] * gravity + force), (frame_b, torque)]
    # KanesMethod needs at least one coordinate with its kinematic equation.  The
    # rigid model's M and f depend on no coordinate (body-frame speeds, gravity given
    # in body axes), so a placeholder coordinate with a trivial equation is enough.
    placeholder = me.dynamicsymbols("placeholder")
    kane = me.KanesMethod(frame_n, q_ind=[placeholder], u_ind=u, kd_eqs=[placeholder.diff() - u[0]])
    kane.kanes_equations([body, added], loads)
    speeds = sm.symbols("v_x v_y v_z w_x w_y w_z", real=True)
    mass = _to_plain(kane.mass_matrix, u, list(speeds))
    forcing = _to_plain(kane.forcing, u, list(speeds))
    return Derivation(
        mass_matrix=mass,
        forcing=forcing,
        coordinates=(),
        speeds=speeds,
        params=tuple(p.values()),
        loads=tuple(ld.values()),
        extras={},
    )
