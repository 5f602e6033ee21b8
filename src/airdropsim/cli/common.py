"""Shared CLI plumbing: one-line errors with exit codes, scenario options.

This module, like every command module, imports nothing heavy at import time: the
library (scenario schema, kernels, scipy, matplotlib, xarray, dask) is imported inside
the commands that need it, so that ``airdropsim --help``, ``airdropsim CMD --help`` and
a bad-input error start at once (``tests/unit/test_cli_startup.py``).
"""

from __future__ import annotations

import functools
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.console import Console

if TYPE_CHECKING:
    from airdropsim.scenario.schema import Scenario

#: Exit status for bad input (file, TOML, schema, option values).
EXIT_BAD_INPUT = 2
#: Exit status for a numerical failure (blow-up, solver failure).
EXIT_NUMERICAL = 3

# a wide console when output is not a terminal, so tables are not wrapped in files
console = Console(width=None if sys.stdout.isatty() else 120)
err_console = Console(stderr=True)

#: The model names as the help text gives them (the registry, ``models.registry``, is
#: imported only by the commands that run a model; a test keeps the two equal).
MODEL_HELP = "model fidelity: multibody, rigid or pointmass"

#: One meaning of ``--workers`` in every command that has it.
WORKERS_HELP = (
    "worker processes: W >= 2 runs W processes; 1 runs in this process on one thread; "
    "0 runs in this process on the compiled integrator's threads, all cores (a command "
    "without one, sweep and study, runs serially as with 1); default: one process per "
    "core"
)


def folder_problem(option: str, value: Path) -> str | None:
    """Why the output folder ``value`` of ``option`` cannot be written (None: it can): it,
    or its first existing parent, is not a writable directory."""
    existing = value
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if existing == value and not value.is_dir():
        return f"{option} {value}: exists and is not a directory"
    if not existing.is_dir():
        return f"{option} {value}: {existing} is a file, not a directory"
    if not os.access(existing, os.W_OK):
        return f"{option} {value}: {existing} is not writable"
    return None


def _check_out(value: Path | None) -> Path | None:
    """``--out DIR``: refused at once when DIR, or the first existing parent, is a file."""
    problem = None if value is None else folder_problem("--out", value)
    if problem is not None:
        fail(problem, EXIT_BAD_INPUT)
    return value


ScenarioArg = Annotated[
    Path | None,
    typer.Argument(
        metavar="SCENARIO",
        help="scenario TOML file (default: the embedded reference scenario)",
        show_default=False,
    ),
]
SetOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--set", metavar="KEY=VALUE", help="override a scenario key: dotted.key=value (repeatable)"
    ),
]


def _out_path(text: str) -> Path:
    """``--out DIR`` as given: an empty name is refused (``Path('')`` is the current
    folder, which the user did not name)."""
    if not str(text).strip():
        fail("--out: an empty folder name (give a folder, e.g. --out .)", EXIT_BAD_INPUT)
    return Path(text)


def out_option(help_text: str = "output directory") -> Any:
    """The ``--out DIR`` option: checked before any work (:func:`_check_out`)."""
    return typer.Option(
        "--out", metavar="DIR", help=help_text, parser=_out_path, callback=_check_out
    )


OutOpt = Annotated[Path, out_option()]
ModelOpt = Annotated[str, typer.Option("--model", metavar="NAME", help=MODEL_HELP)]


def _check_workers(value: int | None) -> int | None:
    """``--workers W``: 0 or more (one line, exit 2)."""
    if value is not None and value < 0:
        fail(f"--workers: must be 0 or more, got {value}", EXIT_BAD_INPUT)
    return value


WorkersOpt = Annotated[
    int | None,
    typer.Option("--workers", metavar="W", help=WORKERS_HELP, callback=_check_workers),
]

#: The typer application; command modules register their commands on it.  No rich
#: markup in help texts: they print as written (square brackets included).
app = typer.Typer(
    name="airdropsim",
    help="Trajectory simulation of parachute airdrops of tube-launched UAVs.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)


def progress_bar(label: str):
    """A rich progress bar on stderr (samples done, rate, ETA)."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn

    return Progress(
        f"[bold]{label}",
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
        console=err_console,
        transient=True,
    )


class InputError(ValueError):
    """Bad command-line input; reported in one line with exit status 2."""


def one_line(message: str) -> str:
    """``message`` on one line: line breaks in it (from a key or a path) written as
    ``\\n`` and ``\\r``, so that an error is always one line."""
    return str(message).replace("\r", "\\r").replace("\n", "\\n")


def fail(message: str, code: int) -> None:
    """Print ``error: message`` on stderr, on one line, and exit with ``code``."""
    err_console.print(f"error: {one_line(message)}", markup=False, highlight=False, soft_wrap=True)
    raise typer.Exit(code)


def warn(message: str) -> None:
    """Print ``warning: message`` on stderr, on one line (the command goes on)."""
    err_console.print(
        f"warning: {one_line(message)}", markup=False, highlight=False, soft_wrap=True
    )


# Library errors by module and class name.  A class can only have been raised once its
# module is imported, so they are looked up in ``sys.modules`` when an error arrives
# and the CLI need not import the library to catch them.
_BAD_INPUT_ERRORS = (
    ("airdropsim.scenario.errors", "ScenarioError"),
    ("airdropsim.models.registry", "ModelError"),
    ("airdropsim.analysis.sweep", "SweepError"),
    ("airdropsim.telemetry.estimate", "TelemetryError"),
    ("airdropsim.report.html.folder", "NotAnOutputFolder"),
)
_NUMERICAL_ERRORS = (("airdropsim.integrate.errors", "SimulationError"),)


def _loaded(names: tuple[tuple[str, str], ...]) -> tuple[type[BaseException], ...]:
    return tuple(getattr(sys.modules[m], c) for m, c in names if m in sys.modules)


def guarded(func: Callable[..., Any]) -> Callable[..., Any]:
    """Turn known failures into one-line messages and exit codes (no traceback)."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        compiling = sys.modules.get("airdropsim.cli.compile_note")
        if compiling is not None:
            compiling.reset()  # count this command's compilations only
        try:
            result = func(*args, **kwargs)
        except InputError as err:
            fail(str(err), EXIT_BAD_INPUT)
        except OSError as err:
            fail(f"{getattr(err, 'filename', '') or ''}: {err.strerror or err}", EXIT_BAD_INPUT)
        except Exception as err:
            if isinstance(err, _loaded(_BAD_INPUT_ERRORS)):
                fail(str(err), EXIT_BAD_INPUT)
            if isinstance(err, _loaded(_NUMERICAL_ERRORS)):
                fail(f"numerical failure: {err}", EXIT_NUMERICAL)
            raise
        compiling = sys.modules.get("airdropsim.cli.compile_note")
        if compiling is not None:
            compiling.report()  # after a run that ended well (an error stays one line)
        return result

    return wrapper


def scenario_from(path: Path | None, overrides: list[str] | None) -> Scenario:
    """Load the scenario (or the reference) with ``--set`` overrides; the steady-wind
    keys a wind profile replaces are named in a warning when they were set."""
    from airdropsim.scenario.load import load_scenario

    s = load_scenario(path, overrides or [])
    unused = s.wind.unused_with_profile()
    if unused:
        warn(f"{', '.join(unused)}: not used with wind.profile (the profile gives the wind)")
    return s


def check_model(name: str) -> None:
    """``--model NAME``: one of the registry's models (imports the kernels)."""
    from airdropsim.models.registry import get_model

    get_model(name)


def note(message: str) -> None:
    """A progress note on stderr (kept off stdout so tables stay clean)."""
    err_console.print(message, style="dim", highlight=False, markup=False, soft_wrap=True)


def watch_compilation() -> None:
    """From here on, say so on stderr when numba compiles a kernel (``compile_note``)."""
    from airdropsim.cli.compile_note import watch

    watch(note)


def write_page(out: Path, scenario: Scenario | None = None) -> Path:
    """Write ``out/report.html`` (and ``out/scenario.toml``) and say so; return its path."""
    from airdropsim.report.html import write_report

    path = write_report(out, scenario)
    console.print(f"wrote {path}", markup=False, highlight=False)
    return path


def print_stage_openings(rows) -> None:
    """One line per canopy stage: its trigger, the peak opening force and Pflanz's."""
    for r in rows or ():
        peak = r["peak_opening_force"]
        pf = r["pflanz_force"]
        console.print(
            f"stage {r['stage']} ({r['trigger']}) at t = {r['t']:.3f} s, "
            f"{r['height']:.1f} m, {r['airspeed']:.1f} m/s: peak opening force "
            + ("-" if peak is None else f"{peak:.0f} N")
            + ("; Pflanz -" if pf is None else f"; Pflanz {pf:.0f} N"),
            markup=False,
        )
