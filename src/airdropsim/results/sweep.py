"""Results of a parameter sweep: one table row per case, trajectories on case axes.

Plain data: the sweep engine (analysis/sweep.py) fills it; plots and reports read it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from airdropsim.results.netcdf import DatasetSpec, write_dataset

#: Required columns of sweep.csv, with units.
SWEEP_COLUMNS: dict[str, str] = {
    "horizontal_speed": "m/s",
    "diameter": "m",
    "stabilization_time": "s",
    "stabilization_x": "m",
    "stabilization_drop": "m",
    "release_found": "-",
    "release_t": "s",
    "release_x": "m",
    "release_drop": "m",
    "release_z": "m",
    "release_descent_rate": "m/s",
    "release_pitch": "deg",
    "extreme_regime": "-",
}

#: Trajectory columns stored in sweep.nc.
TRAJECTORY_VARIABLES = ("x", "y", "z", "vx", "vy", "vz", "descent_rate", "pitch", "pitch_deviation")


@dataclass
class SweepResult:
    """A sweep over named scenario keys.

    Attributes
    ----------
    model : str
        Model fidelity of every case.
    axes : dict[str, list[float]]
        Swept dotted keys and their values, in case order (first axis slowest).
    rows : list[dict]
        One row per case: the swept values, :data:`SWEEP_COLUMNS` and extras
        (``release_reason``, ``steady_descent_rate``...).
    t : numpy.ndarray
        Common output time grid of the stored trajectories, s.
    trajectories : dict[str, numpy.ndarray]
        Each variable of :data:`TRAJECTORY_VARIABLES` on ``axes + (t,)``; entries after
        a case's ground contact are NaN (missing, not results).
    """

    model: str
    axes: dict[str, list[float]]
    rows: list[dict[str, Any]]
    t: np.ndarray
    trajectories: dict[str, np.ndarray] = field(default_factory=dict)

    def column(self, name: str) -> np.ndarray:
        """A table column as an array (None -> NaN)."""
        return np.array(
            [np.nan if r.get(name) is None else r[name] for r in self.rows], dtype=float
        )

    def grid(self, name: str) -> np.ndarray:
        """A table column reshaped onto the case axes."""
        shape = tuple(len(v) for v in self.axes.values())
        return self.column(name).reshape(shape)

    def write_csv(self, path: str | Path) -> Path:
        """Write ``sweep.csv``: swept keys first, then the required columns, then extras."""
        import csv

        path = Path(path)
        keys: list[str] = []
        for r in self.rows:
            for k in r:
                if k not in keys:
                    keys.append(k)
        lead = [k for k in SWEEP_COLUMNS if k in keys]
        swept = [k for k in self.axes if k in keys]
        names = swept + lead + [k for k in keys if k not in lead and k not in swept]
        with path.open("w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=names)
            w.writeheader()
            for r in self.rows:
                w.writerow({k: _csv_value(r.get(k)) for k in names})
        return path

    def dataset_spec(self) -> DatasetSpec:
        """The variables of ``sweep.nc``: the trajectories and the table on the case axes
        (each axis a coordinate with its scenario key) and on time."""
        dims = [_dim(k) for k in self.axes]
        coords = {
            d: ((d,), np.asarray(v, dtype=float), {"scenario_key": k})
            for d, (k, v) in zip(dims, self.axes.items(), strict=True)
        }
        coords["t"] = (("t",), self.t, {"units": "s"})
        data = {
            name: ((*dims, "t"), values, {"long_name": f"trajectory {name}"})
            for name, values in self.trajectories.items()
        }
        for name, unit in SWEEP_COLUMNS.items():
            if name in dims or name in self.axes:
                continue
            values = self.grid(name)
            data[name] = (tuple(dims), values, {"units": unit})
        return DatasetSpec(coords, data, {"model": self.model})

    def to_xarray(self):
        """``xarray.Dataset`` of the trajectories and the table on the case axes."""
        return self.dataset_spec().to_xarray()

    def write_netcdf(self, path: str | Path) -> Path:
        """Write ``sweep.nc`` (the Dataset of :meth:`to_xarray`, with h5netcdf)."""
        return write_dataset(path, self.dataset_spec())


def _dim(key: str) -> str:
    """Dimension name of a swept key: its last part for the paper's two axes."""
    short = {"deployment.horizontal_speed": "horizontal_speed", "parachute.diameter": "diameter"}
    return short.get(key, key)


def _csv_value(v: Any) -> Any:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:.10g}"
    return v
