"""Validation commands: ``fit-aero``, and the ``--reference`` mode of ``compare``.

``airdropsim compare --reference FILE`` is declared in ``cli/main.py`` and calls
:func:`compare_with_reference` here; ``fit-aero`` registers itself on the shared app.
Bad data (``ReferenceDataError``) become one-line errors with exit status 2.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator
from pathlib import Path
from typing import Annotated

import typer

from airdropsim.cli.common import (
    MODEL_HELP,
    InputError,
    OutOpt,
    ScenarioArg,
    SetOpt,
    app,
    check_model,
    console,
    err_console,
    guarded,
    scenario_from,
    watch_compilation,
    write_page,
)

# ----------------------------------------------------------------- options of `compare`

#: The help text's names of ``analysis.reference.EVENTS`` (a test keeps them equal).
EVENTS_HELP = "ejection or line_stretch"

ReferenceOpt = Annotated[
    Path | None,
    typer.Option(
        "--reference",
        metavar="FILE",
        help="reference trajectory CSV (t,x,y,z or GPS; see docs/validation.md): report the "
        "errors of each model against it",
    ),
]
ModelsOpt = Annotated[
    list[str] | None,
    typer.Option("--model", metavar="NAME", help=f"{MODEL_HELP} (repeatable; default: all three)"),
]
AlignOpt = Annotated[
    str,
    typer.Option(
        "--align", metavar="EVENT", help=f"event to align the reference on: {EVENTS_HELP}"
    ),
]
EventTimeOpt = Annotated[
    float | None,
    typer.Option(
        "--event-time",
        metavar="T",
        help="reference time of the alignment event, s (default: '# event:' in the file, "
        "or the first sample for ejection)",
    ),
]
OriginOpt = Annotated[
    str,
    typer.Option(
        "--origin",
        metavar="MODE",
        help="'file': keep the reference's coordinates; 'event': translate them onto the "
        "simulation at the event; 'auto': 'event' for GPS without '# origin:', else 'file'",
    ),
]
MaxGapOpt = Annotated[
    float | None,
    typer.Option(
        "--max-gap",
        metavar="T",
        help="allow reference time gaps up to this long, s (excluded from the metrics; "
        "without it any gap is an error)",
        min=0.0,
    ),
]


@contextlib.contextmanager
def _bad_data() -> Iterator[None]:
    from airdropsim.analysis.reference import ReferenceDataError

    try:
        yield
    except ReferenceDataError as err:
        raise InputError(str(err)) from None


def selected_models(names: list[str] | None) -> tuple[str, ...]:
    """The ``--model`` values (default: all three), checked."""
    from airdropsim.models.registry import DESCENT_MODELS

    names = list(names or DESCENT_MODELS)
    for n in names:
        check_model(n)
    if len(set(names)) != len(names):
        raise InputError(f"--model: a model is given twice ({', '.join(names)})")
    return tuple(names)


def reject_reference_options(
    align: str, event_time: float | None, origin: str, max_gap: float | None
) -> None:
    """``--align``, ``--event-time``, ``--origin`` and ``--max-gap`` need ``--reference``."""
    given = [
        name
        for name, used in (
            ("--align", align != "ejection"),
            ("--event-time", event_time is not None),
            ("--origin", origin != "auto"),
            ("--max-gap", max_gap is not None),
        )
        if used
    ]
    if given:
        raise InputError(f"{', '.join(given)}: only with --reference FILE")


def _f(v, fmt="{:.2f}") -> str:
    return "-" if v is None else fmt.format(v)


def compare_with_reference(
    scenario_path: Path | None,
    set_: list[str] | None,
    reference: Path,
    models: list[str] | None,
    out: Path,
    align: str = "ejection",
    event_time: float | None = None,
    origin: str = "auto",
    max_gap: float | None = None,
) -> None:
    """The body of ``airdropsim compare --reference FILE``."""
    s = scenario_from(scenario_path, set_)
    names = selected_models(models)
    from rich.table import Table

    from airdropsim.analysis.reference import EVENTS, check_gaps, read_reference
    from airdropsim.analysis.validation import run_reference_comparison
    from airdropsim.report.validation_plots import write_reference_comparison

    if align not in EVENTS:
        raise InputError(f"--align {align!r}: unknown event (known: {', '.join(EVENTS)})")
    if origin not in ("auto", "file", "event"):
        raise InputError(f"--origin {origin!r}: unknown mode (known: auto, file, event)")
    if event_time is not None and not math.isfinite(event_time):
        raise InputError(f"--event-time: must be a finite time in s, got {event_time!r}")
    with _bad_data():
        ref = read_reference(reference)
        gaps = check_gaps(ref, max_gap)
        watch_compilation()
        result = run_reference_comparison(
            s,
            ref,
            names,
            event=align,
            event_time=event_time,
            origin=origin,
            max_gap=max_gap,
        )
    for msg in ref.notes:
        err_console.print(f"note: {msg}", style="dim", highlight=False, markup=False)
    paths = write_reference_comparison(result, out)
    al = result.reference["alignment"]
    title = (
        f"errors against {reference.name} ({len(ref)} samples, aligned on {al['event']}, "
        f"origin {al['origin']}" + (f", {len(gaps)} gap(s) excluded" if gaps else "") + ")"
    )
    table = Table(title=title)
    for col in (
        "model",
        "samples",
        "RMS x (m)",
        "RMS y (m)",
        "RMS z (m)",
        "max |e| (m)",
        "RMS x (%)",
        "RMS y (%)",
        "RMS z (%)",
    ):
        table.add_column(col, justify="right")
    for name, e in result.models.items():
        table.add_row(
            name,
            str(e["n_samples"]),
            _f(e.get("rms_x")),
            _f(e.get("rms_y")),
            _f(e.get("rms_z")),
            _f(e.get("max_abs")),
            _f(e.get("rms_x_percent")),
            _f(e.get("rms_y_percent")),
            _f(e.get("rms_z_percent")),
        )
    console.print(table)
    points = Table(title="errors at the model's stabilisation and release points")
    for col in ("model", "point", "t (s)", "dx (m)", "dy (m)", "dz (m)", "dx (%)", "dy (%)"):
        points.add_column(col, justify="right")
    for name, e in result.models.items():
        for label, key in (("stabilisation", "at_stabilization"), ("release", "at_release")):
            pt = e[key]
            if not pt.get("found") or not pt.get("covered"):
                points.add_row(name, label, _f(pt.get("t")), "-", "-", "-", "-", "-")
                continue
            points.add_row(
                name,
                label,
                _f(pt["t"]),
                _f(pt.get("dx"), "{:+.2f}"),
                _f(pt.get("dy"), "{:+.2f}"),
                _f(pt.get("dz"), "{:+.2f}"),
                _f(pt.get("dx_percent"), "{:.1f}"),
                _f(pt.get("dy_percent"), "{:.1f}"),
            )
    console.print(points)
    for p in paths.values():
        console.print(f"wrote {p}")
    write_page(out, s)


# ----------------------------------------------------------------- fit-aero


@app.command("fit-aero")
@guarded
def fit_aero_command(
    data: Annotated[
        Path,
        typer.Argument(
            metavar="DATA.csv",
            help="CSV of canopy loads, relative velocity or dynamic pressure, incidence and "
            "modal deformations (docs/validation.md)",
        ),
    ],
    scenario: ScenarioArg = None,
    weights: Annotated[
        str,
        typer.Option(
            "--weights",
            metavar="MODE",
            help="'load': residuals in N and N m (fixed measurement noise); 'coefficient': "
            "rows divided by the dynamic pressure times the area",
        ),
    ] = "load",
    cond_max: Annotated[
        float | None,
        typer.Option(
            "--cond-max",
            metavar="C",
            help="warn above this condition number of the scaled design (default 10000)",
        ),
    ] = None,
    fix: Annotated[
        list[str] | None,
        typer.Option(
            "--fix",
            metavar="NAME",
            help="hold a coefficient at the scenario value instead of fitting it, e.g. "
            '--fix "C_D,2" (repeatable)',
        ),
    ] = None,
    out: OutOpt = Path("airdropsim-fit"),
    set_: SetOpt = None,
) -> None:
    """Fit C_D0, C_Na, C_m0 and the modal couplings by linear least squares.

    The scenario supplies what is not fitted: the canopy diameter, the mode
    directions, eta, the stability curve.  Writes aero_fit.json, aero_fit.toml (a
    scenario fragment) and aero_fit_residuals.png.
    """
    from rich.table import Table

    from airdropsim.analysis.aero_fit import COND_WARN, fit_aero, read_aero_data
    from airdropsim.report.validation_plots import write_aero_fit

    s = scenario_from(scenario, set_)
    if weights not in ("load", "coefficient"):
        raise InputError(f"--weights {weights!r}: unknown (known: load, coefficient)")
    if cond_max is None:
        cond_max = COND_WARN
    if not cond_max > 1:
        raise InputError(f"--cond-max {cond_max:g}: must be > 1")
    with _bad_data():
        d = read_aero_data(data)
        fit = fit_aero(d, s, weights=weights, cond_warn=cond_max, fixed=fix or ())
    paths = write_aero_fit(fit, out)
    table = Table(title=f"fit-aero: {data.name}, {len(d)} samples (weights: {weights})")
    for col in ("coefficient", "value", "std. error", "95 % low", "95 % high", "VIF", "key"):
        table.add_column(col, justify="right" if col not in ("coefficient", "key") else "left")
    for c in fit.coefficients:
        if c.fixed:
            table.add_row(c.name, f"{c.value:.6g} (fixed)", "-", "-", "-", "-", c.key)
        elif c.identifiable:
            table.add_row(
                c.name,
                f"{c.value:.6g}",
                f"{c.stderr:.3g}",
                f"{c.ci95[0]:.6g}",
                f"{c.ci95[1]:.6g}",
                f"{c.vif:.3g}",
                c.key,
            )
        else:
            table.add_row(c.name, "unidentifiable", "-", "-", "-", "-", c.key)
    console.print(table)
    for sub in (fit.force, fit.moment):
        comps = ", ".join(f"{k} {v:.6f}" for k, v in sub.component_r2.items())
        console.print(
            f"{sub.name} fit: R^2 = {sub.r2:.6f} ({comps}); residual std {sub.sigma:.4g} "
            f"{sub.unit}; {sub.n_equations} equations, {sub.n_coefficients} coefficients, "
            f"rank {sub.rank}, condition number {sub.condition_number:.3g}",
            markup=False,
        )
    for w in fit.warnings:
        err_console.print(f"warning: {w}", markup=False, highlight=False)
    for p in paths.values():
        console.print(f"wrote {p}")
