"""What an output folder holds: its kind (which command wrote it) and its files, read.

The page is built from these files alone, so that ``airdropsim report DIR`` rebuilds
exactly the page the writing command wrote.
"""

from __future__ import annotations

import csv
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = ["KINDS", "SCENARIO_FILE", "Folder", "NotAnOutputFolder", "read_folder"]

#: Page kinds, one per writing command (``simulate`` with and without ``--mission``).
KINDS = ("simulate", "mission", "sweep", "study", "montecarlo", "carp", "compare", "predict")

#: The scenario of the run as TOML (``airdropsim example`` text), written by the commands
#: beside their results: the scenario table and the replay command read it.
SCENARIO_FILE = "scenario.toml"

#: The models of ``study paper``, one sub-folder each.
STUDY_MODELS = ("multibody", "rigid", "pointmass")


class NotAnOutputFolder(ValueError):
    """The folder holds none of the files an airdropsim command writes."""


@dataclass
class Folder:
    """The files of one output folder, read.

    Attributes
    ----------
    path : pathlib.Path
        The folder.
    kind : str
        One of :data:`KINDS`.
    json : dict[str, Any]
        Each JSON file by name (``summary.json``, ``carp.json``, ...).
    tables : dict[str, dict[str, list[str]]]
        Each CSV file by name (or ``model/sweep.csv``), as columns of text cells.
    scenario : dict or None
        The run's scenario (``scenario.json``, or a campaign's ``campaign.json``).
    """

    path: Path
    kind: str
    json: dict[str, Any] = field(default_factory=dict)
    tables: dict[str, dict[str, list[str]]] = field(default_factory=dict)
    scenario: dict[str, Any] | None = None


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as err:
        raise NotAnOutputFolder(f"{path}: not readable JSON ({err})") from None


def _finite_by_design(name: str) -> bool:
    """Whether every cell of the CSV file ``name`` is a finite number as airdropsim writes
    it: ``trajectory.csv`` and ``compare``'s ``trajectory_MODEL.csv`` (written by
    ``Trajectory.write_csv``, which refuses a non-finite value).  The others may hold
    empty or NaN cells by design (``samples.csv``: empty cells of a failed sample;
    ``sweep.csv``: empty cells of a missing value; ``predictions.csv``: NaN until a window
    fills, and text columns), so their cells are kept as text, unchecked."""
    return name == "trajectory.csv" or (name.startswith("trajectory_") and name.endswith(".csv"))


def _finite_cell(path: Path, line: int, name: str, text: str) -> None:
    """Refuse a cell that is not a finite number (one line: file, line and column)."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise NotAnOutputFolder(
            f"{path}: line {line}, column {name!r}: {text!r} is not a finite number "
            f"(airdropsim writes only finite numbers in {path.name})"
        )


def read_csv_columns(path: Path, *, finite: bool | None = None) -> dict[str, list[str]]:
    """A CSV file as columns of text cells (``#`` lines and empty lines skipped).

    Every row must have as many cells as the header (a row cut short, e.g. a file
    truncated mid-row, is refused by file and line).  With ``finite`` (default: for the
    files airdropsim writes finite, :func:`_finite_by_design`) every cell must be a
    finite number.

    Raises
    ------
    NotAnOutputFolder
        If the file cannot be read as UTF-8 CSV, is empty, has a ragged row or (with
        ``finite``) a cell that is not a finite number; one line naming file and line.
    """
    if finite is None:
        finite = _finite_by_design(path.name)
    header: list[str] | None = None
    body: list[list[str]] = []
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            reader = csv.reader(fh)
            for r in reader:
                if not r or r[0].startswith("#"):
                    continue
                if header is None:
                    header = r
                    continue
                if len(r) != len(header):
                    raise NotAnOutputFolder(
                        f"{path}: line {reader.line_num}: {len(r)} fields, the header has "
                        f"{len(header)} (a row cut short or a damaged file)"
                    )
                if finite:
                    for name, text in zip(header, r, strict=True):
                        _finite_cell(path, reader.line_num, name, text)
                body.append(r)
    except (OSError, UnicodeDecodeError, csv.Error) as err:
        raise NotAnOutputFolder(f"{path}: not a readable CSV file ({err})") from None
    if header is None:
        raise NotAnOutputFolder(f"{path}: empty CSV file")
    columns = list(zip(*body, strict=True)) if body else [() for _ in header]
    return {name: list(cells) for name, cells in zip(header, columns, strict=True)}


def _kind(path: Path) -> str:
    if (path / "carp.json").is_file():
        return "carp"
    if (path / "compare.json").is_file():
        return "compare"
    if (path / "campaign.json").is_file() and (path / "samples.csv").is_file():
        return "montecarlo"
    if (path / "predictions.csv").is_file():
        return "predict"
    if all((path / m / "sweep.csv").is_file() for m in STUDY_MODELS):
        return "study"
    if (path / "sweep.csv").is_file():
        return "sweep"
    if (path / "trajectory.csv").is_file() and (path / "summary.json").is_file():
        traj = path / "trajectory.csv"
        try:
            with traj.open(encoding="utf-8") as fh:
                header = fh.readline().strip().split(",")
        except (OSError, UnicodeDecodeError) as err:
            raise NotAnOutputFolder(f"{traj}: not a readable CSV file ({err})") from None
        return "mission" if "phase" in header else "simulate"
    raise NotAnOutputFolder(
        f"{path}: not an airdropsim output folder (none of trajectory.csv with summary.json, "
        "sweep.csv, samples.csv with campaign.json, carp.json, compare.json, predictions.csv)"
    )


def _scenario(path: Path, folder: Folder) -> dict[str, Any] | None:
    """The run's scenario: ``scenario.toml`` (written beside the results), else the copy in
    ``summary.json`` or ``campaign.json``; None when the folder holds none."""
    toml_path = path / SCENARIO_FILE
    if toml_path.is_file():
        try:
            return tomllib.loads(toml_path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as err:
            raise NotAnOutputFolder(f"{toml_path}: not readable TOML ({err})") from None
    for name in ("summary.json", "campaign.json"):
        sc = folder.json.get(name)
        if isinstance(sc, dict) and isinstance(sc.get("scenario"), dict):
            return sc["scenario"]
    return None


def read_folder(path: str | Path) -> Folder:
    """Read the files of an output folder.

    Raises
    ------
    NotAnOutputFolder
        If ``path`` is not a folder or holds no command's files (one-line message).
    """
    path = Path(path)
    if not path.is_dir():
        raise NotAnOutputFolder(f"{path}: not a folder")
    folder = Folder(path, _kind(path))
    for p in sorted(path.glob("*.json")):
        folder.json[p.name] = _read_json(p)
    for name in ("trajectory.csv", "samples.csv", "sweep.csv", "predictions.csv"):
        if (path / name).is_file():
            folder.tables[name] = read_csv_columns(path / name)
    if folder.kind == "study":
        for m in STUDY_MODELS:
            folder.tables[f"{m}/sweep.csv"] = read_csv_columns(path / m / "sweep.csv")
    folder.scenario = _scenario(path, folder)
    return folder
