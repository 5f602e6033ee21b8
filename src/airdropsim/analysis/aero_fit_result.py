"""The result of the canopy's aerodynamic fit, and the fitted coefficients as scenario
input: their scenario values, ``--set`` overrides and a TOML fragment
(docs/validation.md)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from airdropsim.analysis.aero_data import N_MODES, AeroData
from airdropsim.scenario.schema import Scenario

__all__ = [
    "AeroFit",
    "Coefficient",
    "SubFit",
    "fit_set_overrides",
    "fit_toml_fragment",
    "scenario_coefficients",
]


@dataclass
class Coefficient:
    """One fitted coefficient."""

    name: str
    key: str  # scenario key, e.g. parachute.modes.drag_coupling[0]
    fit: str  # "force" or "moment"
    value: float
    stderr: float | None
    ci95: tuple[float, float] | None
    identifiable: bool
    vif: float | None
    unit: str
    fixed: bool = False

    def to_dict(self) -> dict[str, Any]:
        return {
            "fixed": self.fixed,
            "name": self.name,
            "key": self.key,
            "fit": self.fit,
            "value": self.value,
            "stderr": self.stderr,
            "ci95": None if self.ci95 is None else list(self.ci95),
            "identifiable": self.identifiable,
            "vif": self.vif,
            "unit": self.unit,
        }


@dataclass
class SubFit:
    """Statistics of one least-squares problem (the force fit or the moment fit)."""

    name: str
    unit: str
    n_equations: int
    n_coefficients: int
    rank: int
    dof: int
    rss: float
    sigma: float
    r2: float
    condition_number: float
    component_names: list[str]
    component_r2: dict[str, float]
    component_rms: dict[str, float]
    measured: np.ndarray  # (k, n)
    fitted: np.ndarray  # (k, n)

    @property
    def residuals(self) -> np.ndarray:
        return self.measured - self.fitted

    def to_dict(self) -> dict[str, Any]:
        return {
            "n_equations": self.n_equations,
            "n_coefficients": self.n_coefficients,
            "rank": self.rank,
            "dof": self.dof,
            "rss": self.rss,
            "residual_std": self.sigma,
            "residual_unit": self.unit,
            "r2": self.r2,
            "condition_number": self.condition_number,
            "components": {
                c: {"r2": self.component_r2[c], "rms_residual": self.component_rms[c]}
                for c in self.component_names
            },
        }


@dataclass
class AeroFit:
    """Result of :func:`fit_aero`."""

    coefficients: list[Coefficient]
    force: SubFit
    moment: SubFit
    warnings: list[str]
    data: AeroData
    scenario: Scenario
    weights: str

    def __getitem__(self, name: str) -> Coefficient:
        for c in self.coefficients:
            if c.name == name:
                return c
        raise KeyError(name)

    def to_dict(self) -> dict[str, Any]:
        p = self.scenario.parachute
        return {
            "data": {
                "file": self.data.source,
                "n_samples": len(self.data),
                "time_span": [float(self.data.t[0]), float(self.data.t[-1])],
                "form": self.data.form,
                "modes_with_data": [int(i) + 1 for i in np.flatnonzero(self.data.has_q)],
                "mode_rates_with_data": [int(i) + 1 for i in np.flatnonzero(self.data.has_qd)],
            },
            "model": {
                "diameter": p.diameter,
                "area": math.pi * p.diameter**2 / 4,
                "stability": p.stability,
                "trim_angle": p.trim_angle,
                "mode_directions": list(p.modes.direction),
                "eta": list(p.modes.eta),
                "eta_asym": p.modes.eta_asym,
            },
            "weights": self.weights,
            "coefficients": [c.to_dict() for c in self.coefficients],
            "force_fit": self.force.to_dict(),
            "moment_fit": self.moment.to_dict(),
            "warnings": list(self.warnings),
            "set": fit_set_overrides(self),
        }


def scenario_coefficients(scenario: Scenario) -> dict[str, float]:
    """The scenario's values of every coefficient :func:`fit_aero` can fit, by name."""
    p = scenario.parachute
    m = p.modes
    slope = p.normal_force_slope if p.stability == "stable" else p.flat_circular_slope
    out = {"C_D0": p.drag_coefficient, "C_Na": slope, "C_m0": p.moment_coefficient}
    for i in range(N_MODES):
        out[f"C_D,{i + 1}"] = m.drag_coupling[i]
        out[f"C'_D,{i + 1}"] = m.drag_rate_coupling[i]
        if m.direction[i] != "axial":
            out[f"C_L,{i + 1}"] = m.lift_coupling[i]
            out[f"C_m,{i + 1}"] = m.moment_coupling[i]
    return out


_ARRAYS = ("drag_coupling", "drag_rate_coupling", "lift_coupling", "moment_coupling")


def _prior_values(scenario: Scenario) -> dict[str, float]:
    """The scenario's value of every fittable coefficient, by scenario key."""
    p = scenario.parachute
    out = {
        "parachute.drag_coefficient": p.drag_coefficient,
        "parachute.normal_force_slope": p.normal_force_slope,
        "parachute.flat_circular_slope": p.flat_circular_slope,
        "parachute.moment_coefficient": p.moment_coefficient,
    }
    for name in _ARRAYS:
        for i, v in enumerate(getattr(p.modes, name)):
            out[f"parachute.modes.{name}[{i}]"] = float(v)
    return out


def _fitted_values(fit: AeroFit) -> tuple[dict[str, float], dict[str, list[float]], list[str]]:
    """Scalars and modal arrays to write: fitted where identifiable, else the scenario's."""
    p = fit.scenario.parachute
    scalars: dict[str, float] = {}
    arrays = {name: list(getattr(p.modes, name)) for name in _ARRAYS}
    kept: list[str] = []
    for c in fit.coefficients:
        if not c.identifiable or c.fixed:
            continue
        kept.append(c.name)
        key = c.key.removeprefix("parachute.")
        if key.startswith("modes."):
            arr, idx = key.removeprefix("modes.").rstrip("]").split("[")
            arrays[arr][int(idx)] = c.value
        else:
            scalars[key] = c.value
    return scalars, arrays, kept


def _fragment_dict(fit: AeroFit) -> dict[str, Any]:
    scalars, arrays, _ = _fitted_values(fit)
    touched = {c.key.split("[")[0].removeprefix("parachute.modes.") for c in fit.coefficients}
    modes = {k: v for k, v in arrays.items() if k in touched}
    return {"parachute": {**scalars, "modes": modes}}


def _fragment_problem(fit: AeroFit) -> str | None:
    """A warning when the fitted values do not pass the scenario schema, else None."""
    from airdropsim.scenario.load import ScenarioError, validate

    data = fit.scenario.to_dict()
    frag = _fragment_dict(fit)["parachute"]
    data["parachute"].update({k: v for k, v in frag.items() if k != "modes"})
    data["parachute"]["modes"].update(frag["modes"])
    try:
        validate(data)
    except ScenarioError as err:
        return (
            f"the fitted values break the scenario schema ({err}); the fragment is written "
            "but will be rejected until that value is changed"
        )
    return None


def fit_set_overrides(fit: AeroFit) -> list[str]:
    """The fit as ``--set`` overrides (``dotted.key=value``)."""
    frag = _fragment_dict(fit)["parachute"]
    out = [f"parachute.{k}={v!r}" for k, v in frag.items() if k != "modes"]
    for k, v in frag["modes"].items():
        out.append(f"parachute.modes.{k}=[{', '.join(repr(float(x)) for x in v)}]")
    return out


def fit_toml_fragment(fit: AeroFit) -> str:
    """A TOML scenario fragment with the fitted coefficients (comments: SE and 95 % CI).

    A scenario file needs only the keys that differ from the reference, so the
    fragment can be passed to any command as the scenario; :func:`fit_set_overrides`
    gives the same values as ``--set`` arguments.
    """
    p = fit.scenario.parachute
    by_key = {c.key: c for c in fit.coefficients}
    frag = _fragment_dict(fit)["parachute"]

    def note(c: Coefficient | None) -> str:
        if c is None:
            return "not fitted (scenario value)"
        if c.fixed:
            return f"{c.name} held at the scenario value (--fix)"
        if not c.identifiable:
            return "NOT identifiable from the data (scenario value kept)"
        if c.ci95 is None or c.stderr is None:
            return f"{c.name} = {c.value:.6g} (no standard error or 95 % interval)"
        lo, hi = c.ci95
        return f"{c.name} = {c.value:.6g} +- {c.stderr:.2g} (95 %: {lo:.6g} .. {hi:.6g})"

    lines = [
        f"# airdropsim fit-aero: canopy coefficients fitted to {fit.data.source}",
        f"# ({len(fit.data)} samples; force fit R^2 = {fit.force.r2:.6f}, moment fit "
        f"R^2 = {fit.moment.r2:.6f}; weights: {fit.weights}).",
        f"# Reference area S0 = pi D0^2 / 4 with D0 = {p.diameter:g} m; stability "
        f"{p.stability!r}; mode directions {list(p.modes.direction)}; eta and eta_asym "
        "as the fitting scenario.",
        "# Use it as the scenario file of any command (missing keys take the reference",
        "# values), or pass the same values with --set (see aero_fit.json, key 'set').",
    ]
    for w in fit.warnings:
        lines.append(f"# warning: {w}")
    lines.append("")
    lines.append("[parachute]")
    for k, v in frag.items():
        if k == "modes":
            continue
        lines.append(f"{k} = {v!r}  # {note(by_key.get('parachute.' + k))}")
    lines.append("")
    lines.append("[parachute.modes]")
    for k, values in frag["modes"].items():
        lines.append(f"{k} = [{', '.join(repr(float(x)) for x in values)}]")
        for i in range(N_MODES):
            c = by_key.get(f"parachute.modes.{k}[{i}]")
            lines.append(f"#   [{i}] {note(c)}")
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- synthetic data
