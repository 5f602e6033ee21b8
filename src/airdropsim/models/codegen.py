"""Turn the symbolic Kane equations into numba-compiled numeric kernels, and write the
compiled model dispatch from the registry.

``python -m airdropsim.models.codegen`` rewrites ``models/_generated/``.  The output
is committed; ``tests/unit/test_generated_code.py`` fails when it is stale (the
derivation's source hash changed, the kernels disagree with the symbolic
expressions, or the dispatch does not match ``models/registry.py``).

Each kernel evaluates ``M`` and ``f`` after common-subexpression elimination
(``sympy.cse``), which cuts the 10-DOF model from ~36k operations to ~1.2k.
"""

from __future__ import annotations

import hashlib
import inspect
from pathlib import Path

import sympy as sm
from sympy.printing.pycode import PythonCodePrinter

from airdropsim.models import derive

GENERATED_DIR = Path(__file__).parent / "_generated"
#: The compiled model dispatch (beside the models it imports, not in ``_generated``,
#: which the models themselves import).
DISPATCH_PATH = Path(__file__).parent / "dispatch.py"


def derivation_hash() -> str:
    """SHA-256 of the derivation's source code (what the generated files depend on)."""
    return hashlib.sha256(inspect.getsource(derive).encode()).hexdigest()


class _Printer(PythonCodePrinter):
    """Python printer emitting ``math.*`` calls that numba compiles."""

    def _print_Pow(self, expr, rational=False):
        base, exp = expr.as_base_exp()
        if exp == 2:
            b = self._print(base)
            return f"({b})*({b})"
        if exp == -1:
            return f"1.0/({self._print(base)})"
        return super()._print_Pow(expr, rational)


def _kernel_source(name: str, deriv: derive.Derivation, doc: str) -> str:
    n = deriv.mass_matrix.shape[0]
    upper = [(i, j) for i in range(n) for j in range(i, n)]
    exprs = [deriv.mass_matrix[i, j] for i, j in upper] + list(deriv.forcing)
    replacements, reduced = sm.cse(exprs, symbols=sm.numbered_symbols("x"), optimizations="basic")
    printer = _Printer()

    lines = [
        "@numba.njit(cache=True, nogil=True)",
        f"def {name}(coords, speeds, params, loads, mass, forcing):",
        f'    """{doc}"""',
    ]
    for k, s in enumerate(deriv.coordinates):
        lines.append(f"    {s} = coords[{k}]")
    for k, s in enumerate(deriv.speeds):
        lines.append(f"    {s} = speeds[{k}]")
    for k, s in enumerate(deriv.params):
        lines.append(f"    {s} = params[{k}]")
    for k, s in enumerate(deriv.loads):
        lines.append(f"    {s} = loads[{k}]")
    for sym, expr in replacements:
        lines.append(f"    {sym} = {printer.doprint(expr)}")
    for (i, j), expr in zip(upper, reduced[: len(upper)], strict=True):
        code = printer.doprint(expr)
        lines.append(f"    mass[{i}, {j}] = {code}")
        if i != j:
            lines.append(f"    mass[{j}, {i}] = mass[{i}, {j}]")
    for i, expr in enumerate(reduced[len(upper) :]):
        lines.append(f"    forcing[{i}] = {printer.doprint(expr)}")
    lines.append("")
    return "\n".join(lines)


def structural_zeros(matrix: sm.Matrix) -> frozenset[tuple[int, int]]:
    """The ``(i, j)``, ``i > j``, of the lower triangle whose entry is zero whatever the
    state and parameters: a symbolic zero of the Kane mass matrix, there and at ``(j, i)``
    (the kernel writes the upper entry into both places)."""
    n = matrix.shape[0]
    return frozenset(
        (i, j) for j in range(n) for i in range(j + 1, n) if matrix[i, j] == 0 and matrix[j, i] == 0
    )


def factor_pattern(n: int, zeros: frozenset[tuple[int, int]]) -> list[list[bool]]:
    """``nonzero[i][j]`` (``i > j``): whether the Cholesky factor's entry ``L[i, j]`` can
    be non-zero, given the structural ``zeros`` of the matrix: it is zero where the
    matrix is and no earlier column fills it in (``L[i, k] L[j, k]`` zero for every
    ``k < j``; George and Liu, *Computer Solution of Large Sparse Positive Definite
    Systems*, 1981, ch. 4)."""
    nonzero = [[False] * n for _ in range(n)]
    for j in range(n):
        for i in range(j + 1, n):
            nonzero[i][j] = (i, j) not in zeros or any(
                nonzero[i][k] and nonzero[j][k] for k in range(j)
            )
    return nonzero


def _cholesky_source(n: int, zeros: frozenset[tuple[int, int]] = frozenset()) -> str:
    """``solve_mass(mass, forcing, x)``: the Cholesky solve of ``M x = f`` for this
    ``n``, in straight-line code.

    The operations of ``models.linalg.solve_spd_into`` in its order (so the same numbers
    to the bit: each sum is written left to right, as the loop accumulates it), with the
    loops unrolled at the model's size: the factor's entries and the substitutions'
    unknowns live in locals, and no loop of a varying length remains (the generic loops
    cost about a quarter more at n = 10).  The products with an entry of the factor that
    is zero by the structure of the matrix are left out: the matrix's structural
    ``zeros`` less the entries that earlier columns fill in (:func:`factor_pattern`).
    The generic loops subtract those products as exact zeros, so for finite entries the
    numbers are the same to the bit but for the sign of a zero result (the loops'
    ``-0.0 - 0.0`` gives ``+0.0``; here the ``-0.0`` stays).  The 10-DOF solve does 96 of
    the 165 multiply-adds of its factorisation.  It reads the lower triangle of ``mass``
    and leaves ``mass`` as it is; a matrix that is not positive definite gives NaN in
    ``x``.
    """
    nonzero = factor_pattern(n, zeros)

    def chain(first: str, terms: list[str]) -> str:
        return " - ".join([first, *terms])

    lines = [
        "@numba.njit(cache=True, nogil=True)",
        "def solve_mass(mass, forcing, x):",
        f'    """Solve mass x = forcing ({n}x{n} symmetric positive definite) by Cholesky,',
        "    the operations of ``models.linalg.solve_spd_into`` unrolled (codegen), less",
        '    the products with a structural zero of the factor (``codegen.factor_pattern``)."""',
    ]
    for j in range(n):
        squares = [f"l{j}_{k} * l{j}_{k}" for k in range(j) if nonzero[j][k]]
        lines += [f"    s = {chain(f'mass[{j}, {j}]', squares)}", "    if not s > 0.0:"]
        lines += ["        x[:] = math.nan", "        return", f"    d{j} = math.sqrt(s)"]
        for i in range(j + 1, n):
            if not nonzero[i][j]:
                continue
            terms = [f"l{i}_{k} * l{j}_{k}" for k in range(j) if nonzero[i][k] and nonzero[j][k]]
            lines.append(f"    l{i}_{j} = ({chain(f'mass[{i}, {j}]', terms)}) / d{j}")
    for i in range(n):
        terms = [f"l{i}_{k} * y{k}" for k in range(i) if nonzero[i][k]]
        lines.append(f"    y{i} = ({chain(f'forcing[{i}]', terms)}) / d{i}")
    for i in range(n - 1, -1, -1):
        terms = [f"l{k}_{i} * u{k}" for k in range(i + 1, n) if nonzero[k][i]]
        lines.append(f"    u{i} = ({chain(f'y{i}', terms)}) / d{i}")
    lines += [f"    x[{i}] = u{i}" for i in range(n)]
    lines.append("")
    return "\n".join(lines)


def _matrix_function(name: str, matrix: sm.Matrix, args: tuple, doc: str) -> str:
    printer = _Printer()
    rows, cols = matrix.shape
    lines = [
        "@numba.njit(cache=True, nogil=True)",
        f"def {name}(coords, out):",
        f'    """{doc}"""',
    ]
    used = matrix.free_symbols
    for k, s in enumerate(args):
        if s in used:
            lines.append(f"    {s} = coords[{k}]")
    for i in range(rows):
        for j in range(cols):
            lines.append(f"    out[{i}, {j}] = {printer.doprint(matrix[i, j])}")
    lines.append("")
    return "\n".join(lines)


def _header(title: str) -> str:
    return "\n".join(
        [
            f'"""{title}',
            "",
            "GENERATED by ``python -m airdropsim.models.codegen``; do not edit.",
            '"""',
            "",
            "# ruff: noqa",
            "import math",
            "",
            "import numba",
            "",
            f'DERIVATION_HASH = "{derivation_hash()}"',
            f'SYMPY_VERSION = "{sm.__version__}"',
            "",
            "",
        ]
    )


def render_dispatch() -> str:
    """The compiled dispatch of ``models/registry.py``: one switch per compiled export.

    numba cannot cache a function that takes another compiled function as an argument
    (the cache key holds the dispatcher's identity, new in every process), so the
    integrators select a model by its integer id through these switches.
    """
    from airdropsim.models.registry import COMPILED_EXPORTS, MODELS

    signatures = {
        "rhs": "t, y, p, env, dydt, work",
        "uav_motion": "y, p, dcm, r, v, w",
        "uav_frame": "y, p, q, vb",
        "uav_height": "y, p, dcm",
        "canopy_point": "y, p, r, v, work",
        "acceleration_from": "y, p, dydt, a, work",
        "riser_load": "t, y, p, env, out, work",
        "oscillators": "t, y, p, env, osc, work",
    }
    returns = {"uav_height": "0.0", "oscillators": "0"}
    modules = sorted({spec.module.__name__.rsplit(".", 1)[1] for spec in MODELS.values()})
    lines = [
        '"""Compiled dispatch of the model registry: model id -> the model\'s function.',
        "",
        "GENERATED from ``models/registry.py`` by ``python -m airdropsim.models.codegen``;",
        "do not edit.",
        '"""',
        "",
        "# ruff: noqa",
        "import numba",
        "",
        f"from airdropsim.models import {', '.join(modules)}",
        "",
        f"DESCENT_MODELS = {tuple(MODELS)!r}",
        "",
    ]
    for export in COMPILED_EXPORTS:
        args = signatures[export]
        lines += ["", "@numba.njit(cache=True, nogil=True)", f"def {export}(model_id, {args}):"]
        lines.append(f'    """``{export}`` of model ``model_id`` (``DESCENT_MODELS`` order)."""')
        for i, spec in enumerate(MODELS.values()):
            module = spec.module.__name__.rsplit(".", 1)[1]
            keyword = "if" if i == 0 else "elif"
            call = f"{module}.{export}({args})"
            lines.append(f"    {keyword} model_id == {i}:")
            lines.append(f"        {'return ' if export in returns else ''}{call}")
        if export in returns:
            lines.append(f"    return {returns[export]}")
        lines.append("")
    return "\n".join(lines)


def render() -> dict[str, str]:
    """Return the generated modules' text, keyed by file name."""
    mb = derive.derive_multibody()
    rb = derive.derive_rigid()
    files = {}
    files["multibody_eom.py"] = (
        _header("Kane equations of the 10-DOF parachute-UAV model, M(q) u' = f.")
        + f"N_SPEEDS = {mb.mass_matrix.shape[0]}\n"
        + f"PARAMS = {tuple(str(s) for s in mb.params)!r}\n"
        + f"LOADS = {tuple(str(s) for s in mb.loads)!r}\n"
        + f"MASS_ZEROS = {tuple(sorted(structural_zeros(mb.mass_matrix)))!r}\n\n\n"
        + _kernel_source(
            "mass_forcing",
            mb,
            "Fill mass (10x10) and forcing (10) from coords, speeds, params, loads.",
        )
        + "\n\n"
        + _matrix_function(
            "dcm_uav_chute",
            mb.extras["dcm_b_c"],
            mb.coordinates,
            "Direction cosines: columns are the chute axes in UAV axes.",
        )
        + "\n\n"
        + _cholesky_source(mb.mass_matrix.shape[0], structural_zeros(mb.mass_matrix))
    )
    files["rigid_eom.py"] = (
        _header("Kane equations of the one-body (RBD) model, M u' = f.")
        + f"N_SPEEDS = {rb.mass_matrix.shape[0]}\n"
        + f"PARAMS = {tuple(str(s) for s in rb.params)!r}\n"
        + f"LOADS = {tuple(str(s) for s in rb.loads)!r}\n"
        + f"MASS_ZEROS = {tuple(sorted(structural_zeros(rb.mass_matrix)))!r}\n\n\n"
        + _kernel_source(
            "mass_forcing", rb, "Fill mass (6x6) and forcing (6) from speeds, params, loads."
        )
        + "\n\n"
        + _cholesky_source(rb.mass_matrix.shape[0], structural_zeros(rb.mass_matrix))
    )
    return files


def write(directory: Path = GENERATED_DIR) -> list[Path]:
    """Regenerate the kernels into ``directory``; return the written paths."""
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    init = directory / "__init__.py"
    if not init.exists():
        init.write_text('"""Generated numeric kernels (see airdropsim.models.codegen)."""\n')
    for name, text in render().items():
        path = directory / name
        path.write_text(text)
        paths.append(path)
    dispatch = DISPATCH_PATH if directory == GENERATED_DIR else directory / "dispatch.py"
    dispatch.write_text(render_dispatch())
    paths.append(dispatch)
    return paths


if __name__ == "__main__":  # pragma: no cover - exercised by the staleness test
    for written in write():
        print(f"wrote {written}")
