"""Independent Newton-Euler reference for the airdropsim equations of motion.

Maximal coordinates with explicit joint reactions, solved as one dense linear
system.  Nothing here uses sympy, ``airdropsim.models.derive`` or the generated
kernels: rotation matrices are built from the bearing angle and the quaternion by
hand, and the generalized accelerations are extracted from the body accelerations.

Conventions (all vectors in UAV body components ``B`` at the current instant; the
inertial frame is taken to coincide with ``B`` at that instant, which is allowed
because the equations do not depend on the UAV's attitude):

* ``R``: bearing frame, ``B`` rotated by the bearing angle about ``B.x``.
* ``C``: chute frame; its axes in ``R`` components are the columns of the
  rotation matrix of the scalar-first unit quaternion ``(e0, e1, e2, e3)``.
* Positions relative to the UAV mass centre: bearing mass centre ``-l_bearing x``,
  spherical joint ``-l_joint x``, chute mass centre ``joint - l_chute C.x``,
  apparent-mass centre ``joint - l_added C.x``.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "rotation_x",
    "quaternion_matrix",
    "skew",
    "multibody_accelerations",
    "rigid_accelerations",
    "random_multibody_params",
    "random_rigid_params",
    "random_multibody_loads",
    "random_rigid_loads",
    "random_speeds",
    "random_multibody_coords",
]

_EX = np.array([1.0, 0.0, 0.0])


def rotation_x(angle: float) -> np.ndarray:
    """Columns: axes of a frame rotated by ``angle`` about x, in the parent's axes."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def quaternion_matrix(q) -> np.ndarray:
    """Columns: child axes in parent axes, for the unit quaternion ``q`` (scalar first).

    Built as ``v -> q v q*`` applied to the parent's unit vectors (Hamilton product),
    so it is written out from the quaternion algebra rather than a memorized table.
    """
    q = np.asarray(q, dtype=float)
    w, r = q[0], q[1:]

    def rotate(v):
        # q v q* = v + 2 w (r x v) + 2 r x (r x v)   for a unit quaternion
        t = np.cross(r, v)
        return v + 2.0 * w * t + 2.0 * np.cross(r, t)

    return np.column_stack([rotate(e) for e in np.eye(3)])


def skew(v) -> np.ndarray:
    """Matrix ``S`` with ``S @ a == cross(v, a)``."""
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def _centripetal(omega, r):
    return np.cross(omega, np.cross(omega, r))


def multibody_accelerations(coords, speeds, params: dict, loads: dict) -> np.ndarray:
    """Generalized accelerations ``u'`` of the 10-DOF model by Newton-Euler.

    Parameters
    ----------
    coords
        ``[bearing_angle, e0, e1, e2, e3]``.
    speeds
        ``[v_uav (B, 3), omega_B (B, 3), bearing_rate, omega_rel (C, 3)]``.
    params, loads
        Mappings from the parameter / load names to numbers.
    """
    p, ld = params, loads
    phi = coords[0]
    c_br = rotation_x(phi)
    c_bc = c_br @ quaternion_matrix(coords[1:5])

    v_u = np.asarray(speeds[0:3], dtype=float)
    w_b = np.asarray(speeds[3:6], dtype=float)
    rate = float(speeds[6])
    w_rel = c_bc @ np.asarray(speeds[7:10], dtype=float)  # relative angular velocity, B
    w_rb = rate * _EX  # angular velocity of R relative to B
    w_r = w_b + w_rb
    w_c = w_r + w_rel

    # Geometry, relative to the UAV mass centre.
    cx = c_bc[:, 0]
    r_r = -p["l_bearing"] * _EX
    r_j = -p["l_joint"] * _EX
    r_c = r_j - p["l_chute"] * cx
    r_a = r_j - p["l_added"] * cx
    d_ca = r_a - r_c  # chute mass centre -> apparent-mass centre

    # Inertia dyadics in B components, about each body's own centre.
    i_u = np.diag([p["i_uav_xx"], p["i_uav_yy"], p["i_uav_zz"]])
    i_r = c_br @ np.diag([p["i_bearing_ax"], p["i_bearing_tr"], p["i_bearing_tr"]]) @ c_br.T
    i_c = c_bc @ np.diag([p["i_chute_ax"], p["i_chute_tr"], p["i_chute_tr"]]) @ c_bc.T
    i_a = c_bc @ np.diag([p["i_added_ax"], p["i_added_tr"], p["i_added_tr"]]) @ c_bc.T
    m_u, m_r, m_c, m_a = p["m_uav"], p["m_bearing"], p["m_chute"], p["m_added"]

    g = np.array([ld["g_x"], ld["g_y"], ld["g_z"]])
    f_u = np.array([ld["f_uav_x"], ld["f_uav_y"], ld["f_uav_z"]])
    t_u = np.array([ld["t_uav_x"], ld["t_uav_y"], ld["t_uav_z"]])
    t_b = ld["t_bearing"] * _EX
    f_c = c_bc @ np.array([ld["f_chute_x"], ld["f_chute_y"], ld["f_chute_z"]])
    t_c = c_bc @ np.array([ld["t_chute_x"], ld["t_chute_y"], ld["t_chute_z"]])

    # Unknowns: body accelerations (inertial, B components) and joint reactions.
    #   a_u, alpha_b  UAV mass centre / angular
    #   a_r, alpha_r  bearing mass centre / angular
    #   a_c, alpha_c  chute mass centre / angular (apparent mass welded on)
    #   f_rev (3), t_rev (2: along B.y, B.z)  UAV -> bearing, applied at the bearing
    #       mass centre (a point of the revolute axis)
    #   f_sph (3)  bearing -> chute at the joint point
    idx = {}
    n = 0
    for name, size in [
        ("a_u", 3),
        ("al_b", 3),
        ("a_r", 3),
        ("al_r", 3),
        ("a_c", 3),
        ("al_c", 3),
        ("f_rev", 3),
        ("t_rev", 2),
        ("f_sph", 3),
    ]:
        idx[name] = slice(n, n + size)
        n += size
    a_mat = np.zeros((n, n))
    rhs = np.zeros(n)
    eye = np.eye(3)
    t_perp = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])  # t_rev -> B vector
    row = 0

    def block(rows, name, value):
        a_mat[rows, idx[name]] += value

    # --- UAV, Newton: m_u a_u = m_u g + f_u - f_rev
    rows = slice(row, row + 3)
    block(rows, "a_u", m_u * eye)
    block(rows, "f_rev", eye)
    rhs[rows] = m_u * g + f_u
    row += 3
    # --- UAV, Euler about its mass centre:
    # I a + w x I w = t_u - t_b - t_rev + r_r x (-f_rev)
    rows = slice(row, row + 3)
    block(rows, "al_b", i_u)
    block(rows, "t_rev", t_perp)
    block(rows, "f_rev", skew(r_r))
    rhs[rows] = t_u - t_b - np.cross(w_b, i_u @ w_b)
    row += 3
    # --- Bearing, Newton: m_r a_r = m_r g + f_rev - f_sph
    rows = slice(row, row + 3)
    block(rows, "a_r", m_r * eye)
    block(rows, "f_rev", -eye)
    block(rows, "f_sph", eye)
    rhs[rows] = m_r * g
    row += 3
    # --- Bearing, Euler about its mass centre:
    # I a + w x I w = t_b + t_rev + (r_j - r_r) x (-f_sph)
    rows = slice(row, row + 3)
    block(rows, "al_r", i_r)
    block(rows, "t_rev", -t_perp)
    block(rows, "f_sph", skew(r_j - r_r))
    rhs[rows] = t_b - np.cross(w_r, i_r @ w_r)
    row += 3
    # --- Chute + apparent mass.  Apparent-mass centre acceleration:
    # a_a = a_c + alpha_c x d_ca + w_c x (w_c x d_ca)
    cen_a = _centripetal(w_c, d_ca)
    # Newton: m_c a_c + m_a a_a = m_c g + f_c + f_sph
    rows = slice(row, row + 3)
    block(rows, "a_c", (m_c + m_a) * eye)
    block(rows, "al_c", -m_a * skew(d_ca))
    block(rows, "f_sph", -eye)
    rhs[rows] = m_c * g + f_c - m_a * cen_a
    row += 3
    # Euler about the chute mass centre (moments of the inertia forces of both parts):
    # (I_c + I_a) alpha + w x (I_c + I_a) w + d_ca x m_a a_a = t_c + (r_j - r_c) x f_sph
    rows = slice(row, row + 3)
    i_ca = i_c + i_a
    block(rows, "al_c", i_ca - m_a * skew(d_ca) @ skew(d_ca))
    block(rows, "a_c", m_a * skew(d_ca))
    block(rows, "f_sph", -skew(r_j - r_c))
    rhs[rows] = t_c - np.cross(w_c, i_ca @ w_c) - m_a * np.cross(d_ca, cen_a)
    row += 3

    # --- Revolute joint: bearing mass centre is a point of the UAV
    # a_r = a_u + alpha_b x r_r + w_b x (w_b x r_r)
    rows = slice(row, row + 3)
    block(rows, "a_r", eye)
    block(rows, "a_u", -eye)
    block(rows, "al_b", skew(r_r))
    rhs[rows] = _centripetal(w_b, r_r)
    row += 3
    # alpha_r = alpha_b + rate' x + w_b x (rate x): components along B.y and B.z
    rows = slice(row, row + 2)
    block(rows, "al_r", t_perp.T)
    block(rows, "al_b", -t_perp.T)
    rhs[rows] = t_perp.T @ np.cross(w_b, w_rb)
    row += 2
    # --- Spherical joint: the joint point's acceleration seen from bearing and chute
    # a_r + alpha_r x (r_j - r_r) + w_r x (w_r x (r_j - r_r))
    #   = a_c + alpha_c x (r_j - r_c) + w_c x (w_c x (r_j - r_c))
    rows = slice(row, row + 3)
    block(rows, "a_r", eye)
    block(rows, "al_r", -skew(r_j - r_r))
    block(rows, "a_c", -eye)
    block(rows, "al_c", skew(r_j - r_c))
    rhs[rows] = _centripetal(w_c, r_j - r_c) - _centripetal(w_r, r_j - r_r)
    row += 3
    assert row == n

    x = np.linalg.solve(a_mat, rhs)
    a_u, al_b, al_r, al_c = x[idx["a_u"]], x[idx["al_b"]], x[idx["al_r"]], x[idx["al_c"]]

    # Generalized accelerations from the body accelerations.
    # v_uav is B-component: d/dt_N v = v' + w_b x v  ->  v' = a_u - w_b x v
    v_dot = a_u - np.cross(w_b, v_u)
    # omega_B's derivative in N equals its derivative in B
    w_b_dot = al_b
    # alpha_r = alpha_b + rate' x + w_b x (rate x); the last term is normal to x
    rate_dot = float(_EX @ (al_r - al_b))
    # alpha_c = alpha_r + (d/dt_C w_rel) + w_c x w_rel = alpha_r + c_bc w_rel' + w_r x w_rel
    w_rel_dot = c_bc.T @ (al_c - al_r - np.cross(w_r, w_rel))
    return np.concatenate([v_dot, w_b_dot, [rate_dot], w_rel_dot])


def rigid_accelerations(speeds, params: dict, loads: dict) -> np.ndarray:
    """Generalized accelerations ``u'`` of the one-body model by Newton-Euler.

    A material body (mass ``m_total``, weight and loads at its mass centre) carries a
    weightless apparent mass ``m_added`` with inertia at ``-l_added x``.
    """
    p, ld = params, loads
    v = np.asarray(speeds[0:3], dtype=float)
    w = np.asarray(speeds[3:6], dtype=float)
    m_t, m_a = p["m_total"], p["m_added"]
    i_t = np.diag([p["i_total_ax"], p["i_total_tr"], p["i_total_tr"]])
    i_a = np.diag([p["i_added_ax"], p["i_added_tr"], p["i_added_tr"]])
    d = -p["l_added"] * _EX
    g = np.array([ld["g_x"], ld["g_y"], ld["g_z"]])
    f = np.array([ld["f_x"], ld["f_y"], ld["f_z"]])
    t = np.array([ld["t_x"], ld["t_y"], ld["t_z"]])
    cen = _centripetal(w, d)
    # Unknowns [a (3), alpha (3)];  a_a = a + alpha x d + w x (w x d)
    a_mat = np.zeros((6, 6))
    rhs = np.zeros(6)
    # Newton: m_t a + m_a a_a = m_t g + f
    a_mat[0:3, 0:3] = (m_t + m_a) * np.eye(3)
    a_mat[0:3, 3:6] = -m_a * skew(d)
    rhs[0:3] = m_t * g + f - m_a * cen
    # Euler about the mass centre: I_t al + w x I_t w + I_a al + w x I_a w + d x m_a a_a = t
    a_mat[3:6, 0:3] = m_a * skew(d)
    a_mat[3:6, 3:6] = i_t + i_a - m_a * skew(d) @ skew(d)
    rhs[3:6] = t - np.cross(w, (i_t + i_a) @ w) - m_a * np.cross(d, cen)
    a, alpha = np.split(np.linalg.solve(a_mat, rhs), 2)
    return np.concatenate([a - np.cross(w, v), alpha])


# --- Random test states ------------------------------------------------------------


def _axisymmetric_inertia(rng, scale):
    """(axial, transverse) principal moments that satisfy the triangle inequality."""
    a, b = rng.uniform(0.05, 1.0, size=2) * scale
    return 2.0 * b, a + b  # axial <= 2 transverse


def random_multibody_params(rng) -> dict:
    """Random positive parameters of the 10-DOF model (physically admissible inertias)."""
    a, b, c = rng.uniform(0.02, 1.0, size=3)
    ax_b, tr_b = _axisymmetric_inertia(rng, 0.01)
    ax_c, tr_c = _axisymmetric_inertia(rng, 0.5)
    ax_a, tr_a = _axisymmetric_inertia(rng, 0.5)
    return {
        "m_uav": rng.uniform(1.0, 10.0),
        "i_uav_xx": b + c,
        "i_uav_yy": a + c,
        "i_uav_zz": a + b,
        "m_bearing": rng.uniform(0.05, 1.0),
        "i_bearing_ax": ax_b,
        "i_bearing_tr": tr_b,
        "l_bearing": rng.uniform(0.1, 1.0),
        "l_joint": rng.uniform(0.1, 1.5),
        "m_chute": rng.uniform(0.2, 3.0),
        "i_chute_ax": ax_c,
        "i_chute_tr": tr_c,
        "l_chute": rng.uniform(0.3, 4.0),
        "m_added": rng.uniform(0.1, 5.0),
        "i_added_ax": ax_a,
        "i_added_tr": tr_a,
        "l_added": rng.uniform(0.3, 5.0),
    }


def random_rigid_params(rng) -> dict:
    """Random positive parameters of the one-body model."""
    ax_t, tr_t = _axisymmetric_inertia(rng, 2.0)
    ax_a, tr_a = _axisymmetric_inertia(rng, 0.5)
    return {
        "m_total": rng.uniform(1.0, 15.0),
        "i_total_ax": ax_t,
        "i_total_tr": tr_t,
        "m_added": rng.uniform(0.1, 5.0),
        "i_added_ax": ax_a,
        "i_added_tr": tr_a,
        "l_added": rng.uniform(0.1, 5.0),
    }


def _gravity(rng) -> np.ndarray:
    d = rng.normal(size=3)
    return 9.81 * d / np.linalg.norm(d)


def random_multibody_loads(rng) -> dict:
    g = _gravity(rng)
    values = [*g, *rng.uniform(-50, 50, 3), *rng.uniform(-10, 10, 3), rng.uniform(-2, 2)]
    values += [*rng.uniform(-100, 100, 3), *rng.uniform(-20, 20, 3)]
    names = (
        "g_x g_y g_z f_uav_x f_uav_y f_uav_z t_uav_x t_uav_y t_uav_z t_bearing "
        "f_chute_x f_chute_y f_chute_z t_chute_x t_chute_y t_chute_z"
    ).split()
    return dict(zip(names, values, strict=True))


def random_rigid_loads(rng) -> dict:
    g = _gravity(rng)
    values = [*g, *rng.uniform(-100, 100, 3), *rng.uniform(-20, 20, 3)]
    names = "g_x g_y g_z f_x f_y f_z t_x t_y t_z".split()
    return dict(zip(names, values, strict=True))


def random_speeds(rng, n: int) -> np.ndarray:
    """Speeds of magnitude 1 to 10 with random signs."""
    return rng.uniform(1.0, 10.0, n) * rng.choice([-1.0, 1.0], n)


def random_multibody_coords(rng) -> np.ndarray:
    """``[bearing_angle, e0..e3]`` with a random unit quaternion."""
    q = rng.normal(size=4)
    return np.concatenate([[rng.uniform(-np.pi, np.pi)], q / np.linalg.norm(q)])
