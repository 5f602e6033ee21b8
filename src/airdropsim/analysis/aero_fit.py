"""Linear least-squares fit of the canopy's aerodynamic and modal coupling coefficients.

The fit uses exactly the load model of ``physics/canopy.py`` (docs/model.md §7).  With
``v`` the canopy-centre velocity relative to the air in chute axes, ``v^ = v/|v|``,
``q = 1/2 rho |v|^2``, ``S0 = pi D0^2 / 4``, the incidence ``s = (v^_y, v^_z)`` and,
when modal data are given, ``s_eff = s + eta_asym e_y + sum_lateral eta_i q_i e_i``::

    F / (q S0) = -(C_D0 + sum_i C_D,i q_i + C'_D,i q'_i) (v^_x, 0, 0)
                 - C_Na kappa (0, s_eff)  - sum_lateral C_L,i q_i (0, e_i)
    T / (q S0 D0) = (c_z e_y - c_y e_z),  c = C_m0 s_eff + sum_lateral C_m,i q_i e_i

with ``kappa = canopy.normal_shape(v^_x, |s_eff|, ...)``: 1 for a stable canopy and
``|s_eff| cot(alpha_trim) - v^_x`` for a flat circular one.  Both are linear in the
coefficients once the incidence, the modal data and ``eta`` are known, so every
measured force or moment component is one row of a linear system.  ``eta``,
``eta_asym``, the mode directions, ``D0``, the stability curve and the trim angle are
*not* fitted: they come from the scenario.

The modal couplings are those of the scenario's *reference* canopy
(``parachute.modes.reference_diameter``): the per-metre couplings of the canopy in the
data are ``D_ref / D0`` times them (``physics/canopy_modes.py``), so the design columns
carry that factor and the fitted values go straight into the scenario.

The paper writes a lift coefficient ``C_L0(alpha_eff)``.  airdropsim's base loads are
the body-axis tangential and normal coefficients ``C_T = C_D cos(alpha)`` and
``C_N = C_Na sin(alpha) kappa(alpha)``, so the fitted slope is ``C_Na``
(``parachute.normal_force_slope`` for a stable canopy, ``flat_circular_slope`` for a
flat circular one); the wind-axis lift is ``C_L = C_N cos(alpha) - C_T sin(alpha)``.

The force rows (all force components) and the moment rows are two separate fits.
Each reports the coefficients with standard errors from ``sigma^2 (X^T X)^-1`` and
95 % intervals from Student's t, R^2 (overall and per component), the residuals, the
condition number of the column-scaled design matrix, and warnings naming the
coefficients that the data cannot identify (a zero or linearly dependent column) or
can barely separate (variance inflation above a limit).

The fit data and their readers are in ``aero_data.py``, the result objects and their
scenario form (``--set``, TOML) in ``aero_fit_result.py``; this module exports both.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from airdropsim.analysis.aero_data import (
    FIT_QUANTITIES,
    N_MODES,
    AeroData,
    FitError,
    aero_data_from_columns,
    canopy_history,
    read_aero_data,
)
from airdropsim.analysis.aero_fit_result import (
    AeroFit,
    Coefficient,
    SubFit,
    _fragment_problem,
    _prior_values,
    fit_set_overrides,
    fit_toml_fragment,
    scenario_coefficients,
)
from airdropsim.integrate.errors import SimulationError
from airdropsim.physics.canopy import (
    MODE_AXIAL,
    MODE_DIRECTIONS,
    MODE_Y,
    MODE_Z,
    STABILITY_FLAT_CIRCULAR,
    STABILITY_STABLE,
    normal_shape,
)
from airdropsim.physics.canopy_modes import modal_scale_factors
from airdropsim.scenario.schema import Scenario

__all__ = [
    "COND_WARN",
    "FIT_QUANTITIES",
    "AeroData",
    "AeroFit",
    "Coefficient",
    "FitError",
    "FitFailed",
    "SubFit",
    "aero_data_from_columns",
    "canopy_history",
    "fit_aero",
    "fit_toml_fragment",
    "fit_set_overrides",
    "read_aero_data",
    "scenario_coefficients",
]


#: A column-scaled design matrix with a condition number above this is ill-conditioned.
COND_WARN = 1e4
#: Singular values below RANK_RTOL times the largest count as zero (rank deficiency).
RANK_RTOL = 1e-9
#: Coefficients whose variance inflation factor exceeds this are named in the warning.
VIF_WARN = 1e4


class FitFailed(SimulationError):
    """The least-squares fit failed numerically: a statistic (coefficient, standard error,
    residual sum of squares, R^2, fitted load) is not finite in double precision, or an
    equation's entry is too large to be squared.  A ``SimulationError``, so the CLI reports
    it in one line with exit status 3; raised before any file is written.

    Why a numerical failure and not bad input: the fit takes any canopy, from a model in a
    wind tunnel (loads of grams-force) to a cargo canopy (MN), so no load bound holds for
    every data file; what can be stated exactly is that the fit's sums must be finite.  The
    message names the data sample whose entry dominates the failed fit (its index, data
    row and time), so the offending row of the file is found at once.
    """


def _entry_limit(n_entries: int) -> float:
    """Largest entry of an equation the fit accepts: the squares of ``n_entries`` such
    entries, summed (the fit forms sums of squares), stay a decade below the largest
    double (about 1.3e153 for 100 entries)."""
    return math.sqrt(np.finfo(float).max / max(n_entries, 1)) / 10.0


def _failed(
    what: str,
    label: str,
    x: np.ndarray,
    y: np.ndarray,
    kept: np.ndarray,
    names: Sequence[str],
    unit: str,
    data: AeroData,
) -> FitFailed:
    """The error of a failed fit: what is not finite, and the sample with the largest entry
    in the equations ``x theta = y`` (one row per component and kept sample,
    component-major)."""
    with np.errstate(invalid="ignore"):
        ax = np.where(np.isfinite(x), np.abs(x), np.inf).max(axis=1)
        ay = np.where(np.isfinite(y), np.abs(y), np.inf)
    r = int(np.argmax(np.maximum(ax, ay)))
    c, i = divmod(r, len(kept))
    k = int(kept[i])
    where = f"sample {k} (data row {k + 1}, t = {float(data.t[k]):g} s)"
    if ay[r] >= ax[r]:
        where += f": measured {names[c]} = {float(y[r]):g} {unit}"
    else:
        where += f": dynamic pressure {float(data.qbar[k]):g} Pa"
    return FitFailed(f"fit failed: {data.source}: the {label} fit's {what}; largest entry: {where}")


def _structure(scenario: Scenario):
    p = scenario.parachute
    dirs = np.array([MODE_DIRECTIONS[d] for d in p.modes.direction])
    # per-metre couplings of this canopy over those of the reference canopy
    c = modal_scale_factors(p.diameter, p.modes.reference_diameter, 1.0, 1.0)["coupling"]
    return (
        p.diameter,
        math.pi * p.diameter**2 / 4.0,
        c * np.asarray(p.modes.eta, dtype=float),
        p.modes.eta_asym,
        dirs,
        STABILITY_STABLE if p.stability == "stable" else STABILITY_FLAT_CIRCULAR,
        math.radians(p.trim_angle),
        c,
    )


def _slope_key(scenario: Scenario) -> str:
    """Scenario key of the normal-force slope of the scenario's canopy type."""
    stable = scenario.parachute.stability == "stable"
    return "parachute." + ("normal_force_slope" if stable else "flat_circular_slope")


def _design(data: AeroData, scenario: Scenario):
    """Per-sample force and moment matrices, ``F = q S0 A theta_F``, ``T = q S0 D0 B theta_M``.

    Returns ``(force_names, A (n, 3, pF), moment_names, B (n, 3, pM), meta)``.
    """
    d0, s0, eta, eta_asym, dirs, stability, trim, c = _structure(scenario)
    n = len(data)
    vhat = data.vhat
    q, qd = data.q, data.qd
    s = vhat[:, 1:3].copy()
    if data.modes_on:
        s[:, 0] += eta_asym
        for i in range(N_MODES):
            if not data.has_q[i]:
                continue
            if dirs[i] == MODE_Y:
                s[:, 0] += eta[i] * q[:, i]
            elif dirs[i] == MODE_Z:
                s[:, 1] += eta[i] * q[:, i]
    kappa = normal_shape(vhat[:, 0], np.sqrt(np.sum(s * s, axis=1)), stability, trim)
    axial = np.zeros((n, 3))
    axial[:, 0] = vhat[:, 0]

    e_of = {MODE_Y: 1, MODE_Z: 2}
    f_cols: list[np.ndarray] = []
    f_meta: list[tuple[str, str, str]] = []  # name, key, unit
    f_cols.append(-axial)
    f_meta.append(("C_D0", "parachute.drag_coefficient", "-"))
    for i in range(N_MODES):
        if data.has_q[i]:
            f_cols.append(-c * axial * q[:, i : i + 1])
            f_meta.append((f"C_D,{i + 1}", f"parachute.modes.drag_coupling[{i}]", "1/m"))
    for i in range(N_MODES):
        if data.has_qd[i]:
            f_cols.append(-c * axial * qd[:, i : i + 1])
            f_meta.append((f"C'_D,{i + 1}", f"parachute.modes.drag_rate_coupling[{i}]", "s/m"))
    col = np.zeros((n, 3))
    col[:, 1:3] = -kappa[:, None] * s
    f_cols.append(col)
    f_meta.append(("C_Na", _slope_key(scenario), "1/rad"))
    for i in range(N_MODES):
        if data.has_q[i] and dirs[i] != MODE_AXIAL:
            col = np.zeros((n, 3))
            col[:, e_of[int(dirs[i])]] = -c * q[:, i]
            f_cols.append(col)
            f_meta.append((f"C_L,{i + 1}", f"parachute.modes.lift_coupling[{i}]", "1/m"))

    m_cols: list[np.ndarray] = []
    m_meta: list[tuple[str, str, str]] = []
    col = np.zeros((n, 3))
    col[:, 1] = s[:, 1]
    col[:, 2] = -s[:, 0]
    m_cols.append(col)
    m_meta.append(("C_m0", "parachute.moment_coefficient", "-"))
    for i in range(N_MODES):
        if data.has_q[i] and dirs[i] != MODE_AXIAL:
            col = np.zeros((n, 3))
            if dirs[i] == MODE_Y:
                col[:, 2] = -c * q[:, i]
            else:
                col[:, 1] = c * q[:, i]
            m_cols.append(col)
            m_meta.append((f"C_m,{i + 1}", f"parachute.modes.moment_coupling[{i}]", "1/m"))
    a = np.stack(f_cols, axis=2)
    b = np.stack(m_cols, axis=2)
    return a, f_meta, b, m_meta, (s0, d0)


def _lstsq(
    x: np.ndarray, y: np.ndarray, names: Sequence[str], cond_warn: float, label: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any], list[str]]:
    """Least squares with column scaling; identifiability and conditioning checks.

    Returns ``(theta, stderr, vif, identifiable, stats, warnings)``.
    """
    m, p = x.shape
    norms = np.linalg.norm(x, axis=0)
    zero = norms == 0.0
    scale = np.where(zero, 1.0, norms)
    xs = x / scale
    u, sv, vt = np.linalg.svd(xs, full_matrices=False)
    tol = RANK_RTOL * (sv[0] if sv.size and sv[0] > 0 else 1.0)
    rank = int(np.sum(sv > tol))
    v = vt.T
    inv_s = np.where(sv > tol, 1.0 / np.where(sv > tol, sv, 1.0), 0.0)
    theta_s = v @ (inv_s * (u.T @ y))
    theta = theta_s / scale
    resid = y - x @ theta
    rss = float(resid @ resid)
    dof = m - rank
    sigma2 = rss / dof if dof > 0 else float("nan")
    null = v[:, rank:]
    identifiable = (np.linalg.norm(null, axis=1) < 1e-6) & ~zero
    cov_s = (v * inv_s**2) @ v.T
    vif = np.diag(cov_s).copy()
    stderr = np.sqrt(np.maximum(sigma2 * vif, 0.0)) / scale
    stderr[~identifiable] = np.nan
    vif[~identifiable] = np.nan
    cond = float(sv[0] / sv[rank - 1]) if rank else float("inf")
    warnings: list[str] = []
    if rank < p:
        bad = [names[j] for j in range(p) if not identifiable[j]]
        why = (
            "their data columns are all zero"
            if all(zero[j] for j in range(p) if not identifiable[j])
            else "their columns are zero or linearly dependent"
        )
        warnings.append(
            f"{label} fit: rank-deficient design matrix (rank {rank} of {p}): the data cannot "
            f"identify {', '.join(bad)} ({why}); they are left out of the scenario fragment"
        )
    high = [j for j in range(p) if identifiable[j] and vif[j] > VIF_WARN]
    if rank and (cond > cond_warn or high):
        high_txt = ", ".join(f"{names[j]} ({vif[j]:.1e})" for j in high)
        if cond > cond_warn:
            weak = v[:, rank - 1]
            involved = [names[j] for j in np.argsort(-np.abs(weak)) if abs(weak[j]) > 0.2]
            msg = (
                f"{label} fit: ill-conditioned design matrix (condition number {cond:.2e} after "
                f"column scaling, limit {cond_warn:.0e}): the data barely separate "
                f"{', '.join(involved)}"
            )
            if high:
                msg += f"; variance inflation above {VIF_WARN:.0e}: {high_txt}"
        else:
            msg = (
                f"{label} fit: nearly collinear columns: variance inflation above "
                f"{VIF_WARN:.0e} for {high_txt} (condition number {cond:.2e})"
            )
        warnings.append(
            msg + "; these coefficients are poorly determined by the data (wide intervals); "
            "hold them at the scenario values with --fix NAME if physics allows"
        )
    tss = float(np.sum((y - y.mean()) ** 2))
    stats = {
        "rank": rank,
        "dof": dof,
        "rss": rss,
        "sigma": math.sqrt(sigma2) if dof > 0 else float("nan"),
        "r2": 1.0 - rss / tss if tss > 0 else float("nan"),
        "tss": tss,
        "cond": cond,
    }
    return theta, stderr, vif, identifiable, stats, warnings


def _not_finite(
    theta: np.ndarray, stderr: np.ndarray, identifiable: np.ndarray, stats: dict[str, Any]
) -> str | None:
    """Which of a fit's statistics is not finite (None: all are).  NaN by design, not
    reported: the standard error of a coefficient the data cannot identify, and R^2 when
    the measured loads do not vary (zero total sum of squares)."""
    if not np.all(np.isfinite(theta)):
        return "coefficients are"
    if not np.all(np.isfinite(stderr[identifiable])):
        return "standard errors are"
    if not math.isfinite(stats["rss"]):
        return "residual sum of squares is"
    if not (math.isfinite(stats["sigma"]) or stats["dof"] <= 0):
        return "residual standard deviation is"
    if not (math.isfinite(stats["r2"]) or stats["tss"] == 0.0):
        return "R^2 is"
    return None


def fit_aero(
    data: AeroData,
    scenario: Scenario | None = None,
    *,
    weights: str = "load",
    cond_warn: float = COND_WARN,
    fixed: Sequence[str] = (),
) -> AeroFit:
    """Fit the canopy coefficients to ``data`` (module docstring).

    Parameters
    ----------
    data : AeroData
        The load histories (:func:`read_aero_data` or :func:`aero_data_from_columns`).
    scenario : Scenario, optional
        Supplies ``D0``, the mode directions, ``eta``, ``eta_asym``, the stability
        curve and the trim angle (default: the reference scenario).
    weights : str
        ``"load"`` fits the measured forces (N) and moments (N m) as they are (right
        when the measurement noise is a fixed load); ``"coefficient"`` divides every row
        by ``q S0`` (or ``q S0 D0``), which is right when the noise is proportional to
        the dynamic pressure.
    cond_warn : float
        Condition number above which the design matrix is reported ill-conditioned.
    fixed : sequence of str
        Coefficients (names as ``C_D,2`` or scenario keys) held at the scenario's
        values instead of fitted; their contribution is subtracted from the data.

    Raises
    ------
    FitError
        Fewer samples than coefficients, an unknown name in ``fixed``, or no
        equation left.
    FitFailed
        A statistic of the fit is not finite (:class:`FitFailed`), naming the sample
        that dominates the failed equations.
    """
    from scipy import stats as sps

    scenario = scenario or Scenario()
    if weights not in ("load", "coefficient"):
        raise FitError(f"unknown weights {weights!r} (known: load, coefficient)")
    a, f_meta, b, m_meta, (s0, d0) = _design(data, scenario)
    prior = _prior_values(scenario)
    known = {mm[0]: mm for mm in f_meta + m_meta} | {mm[1]: mm for mm in f_meta + m_meta}
    fixed_names = set()
    for item in fixed:
        if item not in known:
            raise FitError(
                f"--fix {item!r}: not a coefficient of this data "
                f"(known: {', '.join(mm[0] for mm in f_meta + m_meta)})"
            )
        fixed_names.add(known[item][0])
    n = len(data)
    n_coef = len(f_meta) + len(m_meta) - len(fixed_names)
    if n < n_coef:
        raise FitError(
            f"{data.source}: {n} sample(s) for {n_coef} coefficients; the fit needs at least "
            "as many samples as coefficients"
        )
    qs = data.qbar * s0
    if weights == "coefficient":
        keep = qs > 0
        if int(keep.sum()) < n_coef:
            raise FitError(f"{data.source}: too few samples with a dynamic pressure above zero")
    else:
        keep = np.ones(n, dtype=bool)

    coefficients: list[Coefficient] = []
    warnings: list[str] = []
    subfits = []
    for label, mat, meta, dirs_, vals, names, ref, unit in (
        ("force", a, f_meta, data.force_dirs, data.force_values, data.force_names, 1.0, "N"),
        ("moment", b, m_meta, data.moment_dirs, data.moment_values, data.moment_names, d0, "N m"),
    ):
        k = len(names)
        factor = qs * ref  # load per coefficient unit
        w = (
            np.where(keep, 1.0 / np.where(keep, factor, 1.0), 0.0)
            if weights == "coefficient"
            else np.ones(n)
        )
        rows = []
        ys = []
        for c in range(k):
            # projection of the per-sample matrix on the measured direction
            proj = np.einsum("ni,nip->np", dirs_[c], mat) * factor[:, None]
            rows.append((proj * w[:, None])[keep])
            ys.append((vals[c] * w)[keep])
        x_all = np.vstack(rows)
        y = np.concatenate(ys)
        free = np.array([mm[0] not in fixed_names for mm in meta])
        theta_fixed = np.array(
            [0.0 if f else prior[mm[1]] for mm, f in zip(meta, free, strict=True)]
        )
        y = y - x_all @ theta_fixed
        x = x_all[:, free]
        if x.shape[1] == 0:
            raise FitError(f"{data.source}: every {label} coefficient is fixed")
        if x.shape[0] <= x.shape[1]:
            raise FitError(
                f"{data.source}: {x.shape[0]} {label} equations for {x.shape[1]} coefficients"
            )
        coef_names = [mm[0] for mm, f in zip(meta, free, strict=True) if f]
        kept = np.flatnonzero(keep)
        y_unit = unit if weights == "load" else "(coefficient units)"

        failed = (label, x, y, kept, names, y_unit, data)  # where a failure is told
        limit = _entry_limit(x.size + y.size)
        if not (np.all(np.abs(x) <= limit) and np.all(np.abs(y) <= limit)):
            what = f"equations have an entry above {limit:.1e}, too large to square"
            raise _failed(what, *failed)
        with np.errstate(all="ignore"):
            th, se_f, vif_f, ident_f, st, warn = _lstsq(x, y, coef_names, cond_warn, label)
        bad = _not_finite(th, se_f, ident_f, st)
        if bad:
            raise _failed(f"{bad} not finite", *failed)
        warnings.extend(warn)
        # back to all coefficients of this fit (fixed ones: scenario value, no error)
        theta = theta_fixed.copy()
        theta[free] = th
        se = np.full(len(meta), np.nan)
        se[free] = se_f
        vif = np.full(len(meta), np.nan)
        vif[free] = vif_f
        ident = np.zeros(len(meta), dtype=bool)
        ident[free] = ident_f
        tq = float(sps.t.ppf(0.975, st["dof"])) if st["dof"] > 0 else float("nan")
        for j, (name, key, cunit) in enumerate(meta):
            ok = bool(ident[j]) and math.isfinite(se[j])
            coefficients.append(
                Coefficient(
                    name,
                    key,
                    label,
                    float(theta[j]),
                    float(se[j]) if ok else None,
                    (float(theta[j] - tq * se[j]), float(theta[j] + tq * se[j])) if ok else None,
                    bool(ident[j]),
                    float(vif[j]) if ok else None,
                    cunit,
                    fixed=not bool(free[j]),
                )
            )
        # residuals in the fitted units, per component, on all samples
        fitted = np.array(
            [np.einsum("ni,nip->np", dirs_[c], mat) @ theta * factor for c in range(k)]
        )
        measured = np.asarray(vals, dtype=float)
        if weights == "coefficient":
            scale = np.where(keep, 1.0 / np.where(keep, factor, 1.0), np.nan)
            fitted = fitted * scale
            measured = measured * scale
        comp_r2, comp_rms = {}, {}
        for c, cname in enumerate(names):
            mk = measured[c][keep]
            with np.errstate(all="ignore"):
                rk = mk - fitted[c][keep]
                tss = float(np.sum((mk - mk.mean()) ** 2))
                comp_r2[cname] = 1.0 - float(rk @ rk) / tss if tss > 0 else float("nan")
                comp_rms[cname] = float(np.sqrt(np.mean(rk * rk)))
            if not (math.isfinite(tss) and math.isfinite(comp_rms[cname])):
                raise _failed(f"{cname} residuals are not finite", *failed)
        subfits.append(
            SubFit(
                label,
                unit if weights == "load" else "-",
                int(x.shape[0]),
                int(x.shape[1]),
                st["rank"],
                st["dof"],
                st["rss"],
                st["sigma"],
                st["r2"],
                st["cond"],
                list(names),
                comp_r2,
                comp_rms,
                measured,
                fitted,
            )
        )
    if data.modes_on and not scenario.parachute.modes.enabled:
        warnings.append(
            "the data have modal columns but the scenario has parachute.modes.enabled = false: "
            "the fitted couplings act only in a run with the modes enabled"
        )
    fit = AeroFit(coefficients, subfits[0], subfits[1], warnings, data, scenario, weights)
    problem = _fragment_problem(fit)
    if problem:
        fit.warnings.append(problem)
    return fit


# --------------------------------------------------------------------------- scenario I/O
