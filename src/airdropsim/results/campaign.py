"""Results of a Monte Carlo campaign: per-sample columns, chunk files and summary.  Plain data.

The engine (``analysis/montecarlo.py``) fills it; the plots and the CLI read it.

Files of a campaign directory
-----------------------------
``chunks/chunk_00012.npz``
    One vectorised batch of consecutive samples (``numpy.savez``, no pickles): every
    column of :data:`SAMPLE_COLUMNS` plus one per dispersed input, and ``meta`` (a JSON
    string: campaign key, chunk number and index range).  Written atomically (a
    temporary file renamed into place) as soon as its batch finishes, so a killed run
    keeps every finished chunk and ``--resume`` skips them.
``campaign.json``
    The campaign's identity (scenario, seed, model, engine, end point, chunk size); a
    resume refuses a directory whose identity differs.
``samples.csv``, ``montecarlo.nc``, ``summary.json``
    Assembled from the chunk files in index order; floats in the CSV are written with
    ``repr`` (the shortest text that reads back to the same bits), a missing value is an
    empty cell.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import os
import signal
import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from airdropsim.results.netcdf import DatasetSpec, write_dataset

__all__ = [
    "SAMPLE_COLUMNS",
    "TMP_SUFFIX",
    "CampaignResult",
    "atomic_write",
    "ChunkFileError",
    "chunk_path",
    "concat_columns",
    "read_chunk",
    "read_samples_csv",
    "remove_partial_files",
    "write_chunk",
    "write_json",
    "write_samples_csv",
]

#: Fixed columns of samples.csv (the dispersed inputs come after ``index``), with units.
SAMPLE_COLUMNS: dict[str, tuple[str, str]] = {
    "index": ("-", "sample index k (its draws come from SeedSequence(seed) child k)"),
    "status": ("-", "'ok', or the failure: '<category>: <reason>'"),
    "failure": ("-", "failure category ('' when ok)"),
    "release_t": (
        "s",
        "release time: first output row meeting the release criteria (folded_fall), or "
        "the end of the verified dwell of the mission's release event (level_flight)",
    ),
    "release_x": ("m", "UAV mass centre at release, along track"),
    "release_y": ("m", "UAV mass centre at release, height above ground"),
    "release_z": ("m", "UAV mass centre at release, cross track"),
    "release_vx": ("m/s", "along-track speed at release"),
    "release_vz": ("m/s", "cross-track speed at release"),
    "release_descent_rate": ("m/s", "descent rate at release"),
    "release_pitch_deviation": ("deg", "pitch from the hanging attitude at release"),
    "cut_t": ("s", "riser cut: release time + mechanism delay"),
    "cut_x": ("m", "UAV mass centre at the cut, along track"),
    "cut_y": ("m", "UAV mass centre at the cut, height above ground"),
    "cut_z": ("m", "UAV mass centre at the cut, cross track"),
    "impact_t": ("s", "ground impact time since ejection"),
    "impact_x": ("m", "impact point, along track"),
    "impact_z": ("m", "impact point, cross track"),
    "impact_vx": ("m/s", "UAV velocity at impact, along track"),
    "impact_vy": ("m/s", "UAV velocity at impact, upward (negative: falling)"),
    "impact_vz": ("m/s", "UAV velocity at impact, cross track"),
    "impact_speed": ("m/s", "UAV ground speed at impact"),
    "impact_pitch": ("deg", "UAV pitch at impact (-90: nose straight down)"),
    "line_stretch_t": ("s", "line stretch (mission end point only)"),
    "level_t": ("s", "level flight reached: start of the verified level interval (mission)"),
    "level_x": ("m", "UAV mass centre at level flight, along track (mission)"),
    "level_y": ("m", "UAV mass centre at level flight, height above ground (mission)"),
    "level_z": ("m", "UAV mass centre at level flight, cross track (mission)"),
    "level_airspeed": ("m/s", "airspeed at level flight (mission)"),
    "altitude_loss": ("m", "height at the cut minus the lowest height up to level flight"),
    "pullup_min_height": ("m", "lowest UAV height from the cut to verified level flight"),
    "pullup_peak_load_factor": ("-", "largest load factor along the UAV's top axis, ditto"),
    "pullup_max_alpha": ("deg", "largest angle of attack after the wings latched, ditto"),
    "end_t": ("s", "the campaign's end point: impact (folded_fall) or level flight"),
    "end_x": ("m", "end point, along track (the dispersion statistics use it)"),
    "end_z": ("m", "end point, cross track"),
    "descent_rhs_evaluations": ("-", "right-hand-side evaluations, descent to the release"),
    "fall_rhs_evaluations": ("-", "right-hand-side evaluations, delay and fall"),
}
STRING_COLUMNS = ("status", "failure")
INT_COLUMNS = ("index", "descent_rhs_evaluations", "fall_rhs_evaluations")


def chunk_path(directory: str | Path, number: int) -> Path:
    """``DIR/chunks/chunk_00012.npz`` of chunk ``number``."""
    return Path(directory) / "chunks" / f"chunk_{number:05d}.npz"


def write_chunk(path: str | Path, columns: dict[str, np.ndarray], meta: dict[str, Any]) -> Path:
    """Write one chunk atomically (temporary file, then rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays = {f"col:{k}": _plain(v) for k, v in columns.items()}
    arrays["meta"] = np.array(json.dumps(meta))
    atomic_write(path, lambda fh: np.savez(fh, **arrays))
    return path


#: Suffix of the temporary files that an atomic write renames into place (a killed
#: writer can leave one behind; ``remove_partial_files`` clears them).
TMP_SUFFIX = ".tmp"


@contextlib.contextmanager
def _interrupts_deferred():
    """Hold Ctrl-C and SIGTERM until the block ends, then deliver them.

    A ``KeyboardInterrupt`` raised inside a writer (``np.savez`` closing its zip file)
    is replaced by the writer's own clean-up error, so the campaign's interrupt
    handling would not see it.  In the main thread the two signals are recorded while
    the block runs and raised again, to the handlers that were installed, at its end.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []
    held = (signal.SIGINT, signal.SIGTERM)
    previous = {sig: signal.getsignal(sig) for sig in held}
    for sig in held:
        signal.signal(sig, lambda signum, frame: pending.append(signum))
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, signal.SIG_DFL if handler is None else handler)
        for sig in dict.fromkeys(pending):
            signal.raise_signal(sig)


def atomic_write(path: Path, write) -> None:
    """``write(fh)`` into a temporary file beside ``path``, flushed to disk, then renamed
    over ``path``: a reader sees the old file or the whole new one, never a part.  An
    interrupt during the write is delivered when the file is in place.  A rename that
    fails (a folder at ``path``, say) is an ``OSError`` naming ``path``, the file the
    user knows, not the temporary one."""
    tmp = path.with_name(f"{path.name}.{os.getpid()}{TMP_SUFFIX}")
    with _interrupts_deferred():
        try:
            with open(tmp, "wb") as fh:
                write(fh)
                fh.flush()
                os.fsync(fh.fileno())
            try:
                os.replace(tmp, path)
            except OSError as err:
                raise OSError(err.errno, err.strerror, str(path)) from None
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise


def remove_partial_files(directory: str | Path) -> int:
    """Delete the temporary files of interrupted atomic writes in ``directory``."""
    d = Path(directory)
    if not d.is_dir():
        return 0
    stale = list(d.glob(f"*{TMP_SUFFIX}"))
    for p in stale:
        p.unlink(missing_ok=True)
    return len(stale)


class ChunkFileError(ValueError):
    """A chunk file that cannot be read back whole (truncated, corrupt, incomplete)."""


def read_chunk(path: str | Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Columns and meta of a chunk file.

    Raises
    ------
    ChunkFileError
        With a one-line reason, for any file that is not a whole chunk: truncated or
        corrupt archive, missing ``meta`` or column, columns of unequal length.
    """
    try:
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            cols = {k[4:]: np.asarray(data[k]) for k in data.files if k.startswith("col:")}
    except Exception as err:  # zipfile, zlib, EOF, JSON, missing member: all "corrupt"
        reason = " ".join(str(err).split()) or type(err).__name__
        raise ChunkFileError(f"unreadable ({type(err).__name__}: {reason})") from None
    if not isinstance(meta, dict):
        raise ChunkFileError("unreadable (meta is not a JSON object)")
    order = meta.get("columns") or list(cols)
    missing = [k for k in order if k not in cols]
    if missing:
        raise ChunkFileError(f"incomplete (missing column {missing[0]!r})")
    cols = {k: cols[k] for k in order}
    lengths = {len(v) for v in cols.values()}
    if len(lengths) > 1:
        raise ChunkFileError("incomplete (columns of unequal length)")
    return cols, meta


def _plain(v: np.ndarray) -> np.ndarray:
    a = np.asarray(v)
    if a.dtype == object:
        a = a.astype(str)
    return a


def concat_columns(parts: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """Concatenate chunk columns in the given order (all parts share their keys)."""
    if not parts:
        return {}
    keys = list(parts[0])
    return {k: np.concatenate([np.asarray(p[k]) for p in parts]) for k in keys}


def _csv_cell(v: Any) -> str:
    if isinstance(v, float | np.floating):
        f = float(v)
        return "" if math.isnan(f) else repr(f)
    if isinstance(v, np.integer):
        return str(int(v))
    return str(v)


def _csv_cells(values: np.ndarray) -> list[str]:
    """The cells of one column, as :func:`_csv_cell` writes each (floats as ``repr`` of
    the double, the shortest round trip; NaN empty; integers and strings as ``str``),
    a whole column at once for the numeric and string kinds."""
    a = np.asarray(values)
    if a.dtype.kind == "f":
        items = a.astype(np.float64, copy=False).tolist()
        cells = list(map(repr, items))
        if np.isnan(a).any():
            cells = ["" if v != v else c for v, c in zip(items, cells, strict=True)]
        return cells
    if a.dtype.kind == "O":
        return [_csv_cell(v) for v in a]
    return list(map(str, a.tolist()))  # Python ints, bools and strs of the same values


def write_samples_csv(path: str | Path, columns: dict[str, np.ndarray]) -> Path:
    """Write ``samples.csv`` (atomically): one row per sample, the columns in order."""
    path = Path(path)
    names = list(columns)
    buf = io.StringIO(newline="")
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(names)
    w.writerows(zip(*(_csv_cells(columns[k]) for k in names), strict=True))
    data = buf.getvalue().encode("utf-8")
    atomic_write(path, lambda fh: fh.write(data))
    return path


def read_samples_csv(path: str | Path) -> dict[str, np.ndarray]:
    """Read ``samples.csv`` back (numbers as float, empty cells as NaN)."""
    with Path(path).open(newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    names, body = rows[0], rows[1:]
    out: dict[str, np.ndarray] = {}
    for j, name in enumerate(names):
        values = [r[j] for r in body]
        if name in STRING_COLUMNS:
            out[name] = np.array(values, dtype=str)
        else:
            out[name] = np.array([float(v) if v != "" else math.nan for v in values])
    return out


def write_json(path: str | Path, payload: dict[str, Any]) -> Path:
    """JSON with NaN written as null (strict JSON)."""
    path = Path(path)
    text = json.dumps(_finite(payload), indent=2, allow_nan=False) + "\n"
    atomic_write(path, lambda fh: fh.write(text.encode()))
    return path


def _finite(v: Any) -> Any:
    if isinstance(v, dict):
        return {str(k): _finite(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_finite(x) for x in v]
    if isinstance(v, np.ndarray):
        return _finite(v.tolist())
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


@dataclass
class CampaignResult:
    """An assembled campaign.

    Attributes
    ----------
    columns : dict[str, numpy.ndarray]
        Per-sample columns in index order: ``index``, the dispersed inputs (named by
        their scenario keys), then :data:`SAMPLE_COLUMNS`.
    dispersed : list[str]
        The dispersed scenario keys (the input columns).
    nominal : dict
        The undispersed run: its status, release and impact values.
    summary : dict
        Statistics (``summary.json``).
    config : dict
        Campaign identity: seed, model, engine, end point, chunk size, scenario.
    """

    columns: dict[str, np.ndarray]
    dispersed: list[str]
    nominal: dict[str, Any]
    summary: dict[str, Any] = field(default_factory=dict)
    config: dict[str, Any] = field(default_factory=dict)

    @property
    def n_samples(self) -> int:
        return int(len(self.columns.get("index", ())))

    def ok(self) -> np.ndarray:
        """Samples with an impact point."""
        return np.asarray(self.columns["status"]) == "ok"

    def write_csv(self, path: str | Path) -> Path:
        return write_samples_csv(path, self.columns)

    def write_summary(self, path: str | Path) -> Path:
        return write_json(path, self.summary)

    def dataset_spec(self) -> DatasetSpec:
        """The variables of ``montecarlo.nc``: the ``sample`` dimension, every column with
        its units, and the campaign's identity, nominal and summary as JSON attributes."""
        index = np.asarray(self.columns["index"], dtype=np.int64)
        data = {}
        for name, values in self.columns.items():
            if name == "index":
                continue
            a = np.asarray(values)
            attrs: dict[str, Any] = {}
            if name in SAMPLE_COLUMNS:
                unit, desc = SAMPLE_COLUMNS[name]
                attrs = {"units": unit, "long_name": desc}
            elif name in self.dispersed:
                attrs = {"long_name": f"dispersed input {name}", "scenario_key": name}
            if a.dtype.kind in "US":
                a = a.astype(object)
            data[_var_name(name)] = (("sample",), a, attrs)
        attrs = {
            "title": "airdropsim Monte Carlo campaign",
            "config": json.dumps(_finite(self.config)),
            "nominal": json.dumps(_finite(self.nominal)),
            "summary": json.dumps(_finite(self.summary)),
            "dispersed_inputs": json.dumps(self.dispersed),
        }
        return DatasetSpec({"sample": (("sample",), index, {})}, data, attrs)

    def to_xarray(self):
        """``xarray.Dataset`` on the ``sample`` dimension, units and inputs as attributes."""
        return self.dataset_spec().to_xarray()

    def write_netcdf(self, path: str | Path) -> Path:
        """Write ``montecarlo.nc`` (the Dataset of :meth:`to_xarray`, with h5netcdf)."""
        return write_dataset(path, self.dataset_spec())


def _var_name(key: str) -> str:
    """A netCDF-safe variable name for a dispersed key (``uav.inertia[1]`` -> ...)."""
    return key.replace("[", "_").replace("]", "")
