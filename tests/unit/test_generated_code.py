"""The committed numba kernels are up to date with, and equal to, the derivation.

* numeric: the kernels reproduce the symbolic ``M`` and ``f`` of
  ``derive.derive_multibody()`` / ``derive_rigid()`` (evaluated with ``lambdify``);
* staleness: the derivation's source hash and, for the same sympy version, the whole
  rendered text match the committed files;
* ``dcm_uav_chute`` is the direction-cosine matrix of an independently built sympy
  frame chain (and of a hand-built numpy one);
* ``M`` is symmetric positive definite.

If a staleness check fails, regenerate with ``python -m airdropsim.models.codegen``.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sm
import sympy.physics.mechanics as me

from airdropsim.models import codegen, derive
from airdropsim.models._generated import multibody_eom, rigid_eom
from tests.reference.newton_euler import (
    quaternion_matrix,
    random_multibody_coords,
    random_multibody_loads,
    random_multibody_params,
    random_rigid_loads,
    random_rigid_params,
    random_speeds,
    rotation_x,
)

N_STATES = 20
RTOL = 1e-12
REGENERATE = "generated kernels are stale: run `python -m airdropsim.models.codegen`"
MODULES = {"multibody_eom.py": multibody_eom, "rigid_eom.py": rigid_eom}


@pytest.fixture(scope="module")
def multibody():
    """Symbolic 10-DOF derivation and numeric functions of its M and f."""
    d = derive.derive_multibody()
    args = [list(d.coordinates), list(d.speeds), list(d.params), list(d.loads)]
    mass = sm.lambdify(args, d.mass_matrix, modules="numpy")
    forcing = sm.lambdify(args, d.forcing, modules="numpy")
    return d, mass, forcing


@pytest.fixture(scope="module")
def rigid():
    """Symbolic one-body derivation and numeric functions of its M and f."""
    d = derive.derive_rigid()
    assert d.coordinates == ()
    args = [list(d.speeds), list(d.params), list(d.loads)]
    mass = sm.lambdify(args, d.mass_matrix, modules="numpy")
    forcing = sm.lambdify(args, d.forcing, modules="numpy")
    return d, mass, forcing


@pytest.fixture(scope="module")
def rendered():
    """Text that the code generator would write now."""
    return codegen.render()


def _multibody_states(seed):
    rng = np.random.default_rng(seed)
    for _ in range(N_STATES):
        coords = random_multibody_coords(rng)
        speeds = random_speeds(rng, multibody_eom.N_SPEEDS)
        p = random_multibody_params(rng)
        ld = random_multibody_loads(rng)
        params = np.array([p[k] for k in multibody_eom.PARAMS])
        loads = np.array([ld[k] for k in multibody_eom.LOADS])
        yield coords, speeds, params, loads


def _rigid_states(seed):
    rng = np.random.default_rng(seed)
    for _ in range(N_STATES):
        speeds = random_speeds(rng, rigid_eom.N_SPEEDS)
        p = random_rigid_params(rng)
        ld = random_rigid_loads(rng)
        params = np.array([p[k] for k in rigid_eom.PARAMS])
        loads = np.array([ld[k] for k in rigid_eom.LOADS])
        yield speeds, params, loads


def _kernel(module, coords, speeds, params, loads):
    n = module.N_SPEEDS
    mass, forcing = np.full((n, n), np.nan), np.full(n, np.nan)  # every entry is written
    module.mass_forcing(coords, speeds, params, loads, mass, forcing)
    return mass, forcing


def _rel(a, b):
    return np.linalg.norm(a - b) / np.linalg.norm(b)


# --- kernels equal the symbolic expressions ------------------------------------------


def test_kernel_orders_match_derivation(multibody, rigid):
    for module, (d, _, _) in ((multibody_eom, multibody), (rigid_eom, rigid)):
        assert module.PARAMS == tuple(str(s) for s in d.params), REGENERATE
        assert module.LOADS == tuple(str(s) for s in d.loads), REGENERATE
        assert module.N_SPEEDS == d.mass_matrix.shape[0] == len(d.speeds), REGENERATE
    assert multibody_eom.PARAMS == derive.MULTIBODY_PARAMS
    assert multibody_eom.LOADS == derive.MULTIBODY_LOADS
    assert rigid_eom.PARAMS == derive.RIGID_PARAMS
    assert rigid_eom.LOADS == derive.RIGID_LOADS


def test_multibody_kernel_equals_symbolic(multibody):
    _, sym_mass, sym_forcing = multibody
    worst = 0.0
    for coords, speeds, params, loads in _multibody_states(101):
        mass, forcing = _kernel(multibody_eom, coords, speeds, params, loads)
        ref_mass = np.asarray(sym_mass(coords, speeds, params, loads), dtype=float)
        ref_forcing = np.asarray(sym_forcing(coords, speeds, params, loads), dtype=float).ravel()
        worst = max(worst, _rel(mass, ref_mass), _rel(forcing, ref_forcing))
    assert worst < RTOL, f"kernel vs symbolic: {worst:.3e}; {REGENERATE}"


def test_rigid_kernel_equals_symbolic(rigid):
    _, sym_mass, sym_forcing = rigid
    worst = 0.0
    for speeds, params, loads in _rigid_states(102):
        mass, forcing = _kernel(rigid_eom, np.zeros(1), speeds, params, loads)
        ref_mass = np.asarray(sym_mass(speeds, params, loads), dtype=float)
        ref_forcing = np.asarray(sym_forcing(speeds, params, loads), dtype=float).ravel()
        worst = max(worst, _rel(mass, ref_mass), _rel(forcing, ref_forcing))
    assert worst < RTOL, f"kernel vs symbolic: {worst:.3e}; {REGENERATE}"


def test_the_kernels_write_exact_zeros_where_the_solver_assumes_them():
    """The generated solve leaves out the products with ``MASS_ZEROS``; the kernels must
    write exactly 0 there (and symmetrically) at every state, and nowhere else may the
    matrix be structurally zero without being listed (a missed zero only costs time, a
    wrong one gives a wrong solve)."""
    states = [(multibody_eom, s) for s in _multibody_states(103)]
    states += [(rigid_eom, (np.zeros(1), *s)) for s in _rigid_states(104)]
    for module, state in states:
        mass, _ = _kernel(module, *state)
        for i, j in module.MASS_ZEROS:
            assert i > j
            assert mass[i, j] == 0.0 and mass[j, i] == 0.0, (module.__name__, i, j)
        listed = set(module.MASS_ZEROS)
        below = [(i, j) for j in range(module.N_SPEEDS) for i in range(j + 1, module.N_SPEEDS)]
        assert all(mass[i, j] != 0.0 for i, j in below if (i, j) not in listed)


# --- staleness -------------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(MODULES))
def test_derivation_hash_is_current(name):
    assert MODULES[name].DERIVATION_HASH == codegen.derivation_hash(), (
        f"{name}: derive.py changed since generation; {REGENERATE}"
    )


@pytest.mark.parametrize("name", sorted(MODULES))
def test_rendered_text_matches_committed(name, rendered):
    module = MODULES[name]
    if module.SYMPY_VERSION != sm.__version__:
        pytest.skip(
            f"{name} was generated with sympy {module.SYMPY_VERSION}, installed is "
            f"{sm.__version__}: text may differ legitimately (numeric checks still run)"
        )
    committed = (codegen.GENERATED_DIR / name).read_text()
    assert rendered[name] == committed, f"{name} differs from codegen.render(); {REGENERATE}"


# --- direction cosines -----------------------------------------------------------------


@pytest.fixture(scope="module")
def sympy_dcm():
    """``B.dcm(C)`` of a freshly built frame chain B -> R (axis x) -> C (quaternion)."""
    phi, e0, e1, e2, e3 = sm.symbols("phi e0 e1 e2 e3", real=True)
    frame_b = me.ReferenceFrame("B")
    frame_r = me.ReferenceFrame("R")
    frame_c = me.ReferenceFrame("C")
    frame_r.orient_axis(frame_b, frame_b.x, phi)
    frame_c.orient_quaternion(frame_r, (e0, e1, e2, e3))
    args = [phi, e0, e1, e2, e3]
    dcm = sm.lambdify(args, frame_b.dcm(frame_c), modules="numpy")
    axes = sm.Matrix.hstack(*(v.to_matrix(frame_b) for v in (frame_c.x, frame_c.y, frame_c.z)))
    columns = sm.lambdify(args, axes, modules="numpy")
    return dcm, columns


def test_dcm_uav_chute(sympy_dcm):
    dcm, columns = sympy_dcm
    rng = np.random.default_rng(103)
    for _ in range(N_STATES):
        coords = random_multibody_coords(rng)
        out = np.zeros((3, 3))
        multibody_eom.dcm_uav_chute(coords, out)
        np.testing.assert_allclose(out, np.asarray(dcm(*coords), dtype=float), atol=1e-14)
        # columns are the chute axes C.x, C.y, C.z in UAV components
        np.testing.assert_allclose(out, np.asarray(columns(*coords), dtype=float), atol=1e-14)
        hand = rotation_x(coords[0]) @ quaternion_matrix(coords[1:5])
        np.testing.assert_allclose(out, hand, atol=1e-14)
        np.testing.assert_allclose(out.T @ out, np.eye(3), atol=1e-14)
        assert np.linalg.det(out) == pytest.approx(1.0, abs=1e-14)


# --- mass matrix -----------------------------------------------------------------------


def _assert_spd(mass, sym_mass):
    # the kernel mirrors the upper triangle, so check the symbolic lower one too
    assert _rel(sym_mass, sym_mass.T) < RTOL
    assert np.array_equal(mass, mass.T)
    assert np.linalg.eigvalsh(mass).min() > 0.0
    np.linalg.cholesky(mass)


def test_multibody_mass_matrix_spd(multibody):
    _, sym_mass, _ = multibody
    for coords, speeds, params, loads in _multibody_states(104):
        mass, _ = _kernel(multibody_eom, coords, speeds, params, loads)
        _assert_spd(mass, np.asarray(sym_mass(coords, speeds, params, loads), dtype=float))


def test_rigid_mass_matrix_spd(rigid):
    _, sym_mass, _ = rigid
    for speeds, params, loads in _rigid_states(105):
        mass, _ = _kernel(rigid_eom, np.zeros(1), speeds, params, loads)
        _assert_spd(mass, np.asarray(sym_mass(speeds, params, loads), dtype=float))


def test_model_dispatch_matches_the_registry():
    """``models/dispatch.py`` is generated from the registry (``codegen.render_dispatch``):
    a model or a compiled export added to the registry without regenerating it would be
    missing from (or misnumbered in) the switches the integrators call."""
    committed = codegen.DISPATCH_PATH.read_text()
    assert committed == codegen.render_dispatch(), (
        "models/dispatch.py differs from codegen.render_dispatch(); regenerate it with "
        'python -c "from airdropsim.models import codegen; '
        'codegen.DISPATCH_PATH.write_text(codegen.render_dispatch())"'
    )


def _same_bits_but_the_sign_of_zero(a: np.ndarray, b: np.ndarray) -> bool:
    """Bit for bit (``np.array_equal`` alone would take -0.0 for +0.0), but a zero may
    have either sign (``codegen._cholesky_source``)."""
    zero = (a == 0.0) & (b == 0.0)
    return bool(np.all(zero | (a.view(np.uint64) == b.view(np.uint64))))


@pytest.mark.parametrize(("module", "n"), [(multibody_eom, 10), (rigid_eom, 6)])
def test_the_generated_solver_is_the_generic_cholesky_to_the_bit(module, n):
    """``solve_mass`` (``codegen._cholesky_source``: the Cholesky solve unrolled at the
    model's size, without the products that the mass matrix's structural zeros make
    zero) gives exactly the numbers of the generic loops of ``linalg.solve_spd_into`` (bit
    for bit, but for the sign of a zero) on 500 random symmetric positive-definite matrices
    with those zeros (``MASS_ZEROS``; a fill-in entry of the factor left out would change
    them) and condition numbers up to about 1e6, agrees with LAPACK's solve (1e-8
    relative: the condition number times round-off), leaves the matrix as it was, and
    gives NaN for a matrix that is not positive definite."""
    from airdropsim.models.linalg import solve_spd_into

    rng = np.random.default_rng(17)
    rows, cols = np.array(module.MASS_ZEROS, dtype=int).reshape(-1, 2).T
    for _ in range(500):
        a = rng.normal(size=(n, n))
        m = a @ a.T
        m[rows, cols] = m[cols, rows] = 0.0
        m += (max(0.0, -np.linalg.eigvalsh(m)[0]) + 10.0 ** rng.uniform(-4, 1)) * np.eye(n)
        f = rng.normal(size=n)
        ours, ref = np.empty(n), np.empty(n)
        kept = m.copy()
        module.solve_mass(m, f, ours)
        solve_spd_into(m.copy(), f, ref)
        assert _same_bits_but_the_sign_of_zero(ours, ref)
        assert np.array_equal(m, kept)
        np.testing.assert_allclose(ours, np.linalg.solve(kept, f), rtol=1e-8, atol=0)
    m[n - 1, n - 1] = -1.0
    ours = np.zeros(n)
    module.solve_mass(m, f, ours)
    assert np.isnan(ours).all()
