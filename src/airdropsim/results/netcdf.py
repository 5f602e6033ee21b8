"""Write a netCDF-4 file of a result's variables with h5netcdf, as xarray would.

A result object (:class:`~airdropsim.results.campaign.CampaignResult`,
:class:`~airdropsim.results.sweep.SweepResult`) describes its dataset once, as a
:class:`DatasetSpec`: the coordinates, the data variables and the global attributes,
each variable as ``(dims, values, attrs)``, the form ``xarray.Dataset`` takes.  Its
``to_xarray()`` builds the Dataset from the spec, and its ``write_netcdf()`` writes the
spec with :func:`write_dataset`.

Why not ``xarray.Dataset.to_netcdf``: on a machine where dask is installed it imports
``dask.distributed`` on every call to learn the scheduler (``xarray.backends.locks.
get_dask_scheduler``), 0.47 s here, and importing xarray itself takes 0.6 s; both
were a tenth of a whole 4,000-sample ``airdropsim montecarlo`` process
(``docs/performance.md``).  The file written here follows xarray's own encoding of
the same Dataset (a test opens both with ``xarray.open_dataset`` and finds them
identical): float variables carry ``_FillValue = NaN``, booleans are stored as
``int8`` with ``dtype = "bool"``, strings as variable-length UTF-8.

Reference: Unidata, *NetCDF Users Guide*, "NetCDF-4 format" (HDF5 dimension scales);
xarray documentation, "Reading and writing files: netCDF" (the CF encoding).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["DatasetSpec", "write_dataset"]

#: one variable: its dimension names, its values and its attributes
Variable = tuple[tuple[str, ...], np.ndarray, dict[str, Any]]


#: The modules :func:`write_dataset` imports when first called (a caller may import them
#: earlier, while it waits for something else).
PREFETCH = ("h5py", "h5netcdf")


@dataclass(frozen=True)
class DatasetSpec:
    """The variables of one dataset, in the form ``xarray.Dataset`` takes.

    Attributes
    ----------
    coords : dict
        Dimension coordinates, ``name -> ((name,), values, attrs)``: each is 1-D along
        the dimension of its own name.
    data : dict
        Data variables, ``name -> (dims, values, attrs)``.
    attrs : dict
        Global attributes (strings or numbers).
    """

    coords: dict[str, Variable]
    data: dict[str, Variable]
    attrs: dict[str, Any] = field(default_factory=dict)

    def to_xarray(self):
        """The ``xarray.Dataset`` of this spec."""
        import xarray as xr

        return xr.Dataset(self.data, coords=self.coords, attrs=self.attrs)


def _encoded(name: str, values: Any) -> tuple[np.ndarray, Any, dict[str, Any]]:
    """``(stored array, fill value, extra attributes)`` of one variable, as xarray
    encodes it."""
    a = np.asarray(values)
    kind = a.dtype.kind
    if kind == "f":
        return a, np.nan, {}
    if kind in "iu":
        return a, None, {}
    if kind == "b":
        return a.astype(np.int8), None, {"dtype": "bool"}
    if kind in "USO":
        import h5py

        if kind == "O" and not all(isinstance(v, str) for v in a.ravel()):
            raise TypeError(f"netCDF variable {name!r}: objects other than strings are not written")
        text = np.array([str(v) for v in a.ravel()], dtype=object).reshape(a.shape)
        return text.astype(h5py.string_dtype("utf-8")), None, {}
    raise TypeError(f"netCDF variable {name!r}: dtype {a.dtype} is not written")


def write_dataset(path: str | Path, spec: DatasetSpec) -> Path:
    """Write ``spec`` to the netCDF-4 file ``path``; return the path.

    Parameters
    ----------
    path : str or Path
        The file to write (replaced when it exists).
    spec : DatasetSpec
        Coordinates, data variables and global attributes.

    Raises
    ------
    ValueError
        A coordinate that is not 1-D along its own dimension, or a variable on a
        dimension with no coordinate, or whose shape disagrees with the coordinates.
    TypeError
        A dtype other than float, integer, boolean or string (an object array must hold
        strings only).
    """
    import h5netcdf

    path = Path(path)
    sizes: dict[str, int] = {}
    for name, (dims, values, _attrs) in spec.coords.items():
        if tuple(dims) != (name,) or np.ndim(values) != 1:
            raise ValueError(f"netCDF coordinate {name!r}: must be 1-D along dimension {name!r}")
        sizes[name] = int(np.shape(values)[0])
    for name, (dims, values, _attrs) in spec.data.items():
        shape = tuple(sizes.get(d, -1) for d in dims)
        if shape != np.shape(values):
            raise ValueError(
                f"netCDF variable {name!r}: shape {np.shape(values)} does not match its "
                f"dimensions {tuple(dims)} of sizes {shape} (-1: no coordinate)"
            )
    with h5netcdf.File(path, "w") as f:
        f.dimensions = dict(sizes)
        for group in (spec.coords, spec.data):
            for name, (dims, values, attrs) in group.items():
                stored, fill, extra = _encoded(name, values)
                var = f.create_variable(
                    name, tuple(dims), dtype=stored.dtype, data=stored, fillvalue=fill
                )
                for key, value in {**extra, **attrs}.items():
                    var.attrs[key] = value
        for key, value in spec.attrs.items():
            f.attrs[key] = value
    return path
