"""The netCDF writer (``results/netcdf.py``) against xarray's own ``to_netcdf``.

The writer replaces ``xarray.Dataset.to_netcdf`` for ``montecarlo.nc`` and ``sweep.nc``
(that call imports ``dask.distributed``).  The reference is xarray itself: the same
spec written both ways must open as identical Datasets with identical encodings, and
the HDF5 attributes of every variable must be the same.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

import h5py
import numpy as np
import pytest
import xarray as xr

from airdropsim.results.netcdf import DatasetSpec, write_dataset

_BOOKKEEPING = {"DIMENSION_LIST", "REFERENCE_LIST"}  # HDF5 object references differ by file


def _mixed_spec() -> DatasetSpec:
    rng = np.random.default_rng(3)
    n, m = 5, 4
    x = rng.normal(size=n)
    x[2] = np.nan
    return DatasetSpec(
        coords={
            "case": (("case",), np.arange(n, dtype=np.int64), {}),
            "t": (("t",), np.linspace(0.0, 1.5, m), {"units": "s"}),
        },
        data={
            "x": (("case",), x, {"units": "m", "long_name": "a float with a gap"}),
            "count": (("case",), np.array([3, 1, 4, 1, 5], dtype=np.int64), {"units": "-"}),
            "status": (("case",), np.array(["ok", "", "ground: t", "ok", "é"], dtype=object), {}),
            "flag": (("case",), np.array([True, False, True, True, False]), {}),
            "path": (("case", "t"), rng.normal(size=(n, m)), {"long_name": "a 2-D variable"}),
        },
        attrs={"title": "test", "summary": '{"a": 1}', "n": 5},
    )


def _both(tmp_path, spec):
    ours = write_dataset(tmp_path / "ours.nc", spec)
    ref = tmp_path / "xarray.nc"
    spec.to_xarray().to_netcdf(ref, engine="h5netcdf")
    return ours, ref


def _same(u, v) -> bool:
    u, v = np.asarray(u), np.asarray(v)
    if u.dtype.kind == "f" and v.dtype.kind == "f":
        return np.array_equal(u, v, equal_nan=True)
    return u.dtype == v.dtype and np.array_equal(u, v)


def _encoding(ds: xr.Dataset) -> dict:
    skip = {"source", "original_shape"}
    return {
        v: repr({k: e for k, e in ds[v].encoding.items() if k not in skip}) for v in ds.variables
    }


def test_written_file_opens_as_the_same_dataset_as_xarrays_own(tmp_path):
    ours, ref = _both(tmp_path, _mixed_spec())
    with (
        xr.open_dataset(ours, engine="h5netcdf") as a,
        xr.open_dataset(ref, engine="h5netcdf") as b,
    ):
        xr.testing.assert_identical(a, b)
        assert _encoding(a) == _encoding(b)
        assert a["flag"].dtype == bool and np.isnan(a["x"].values[2])


def test_hdf5_attributes_match_xarrays_encoding(tmp_path):
    ours, ref = _both(tmp_path, _mixed_spec())
    with h5py.File(ours) as a, h5py.File(ref) as b:
        assert set(a) == set(b)
        assert {k: a.attrs[k] for k in a.attrs if k != "_NCProperties"} == {
            k: b.attrs[k] for k in b.attrs if k != "_NCProperties"
        }
        for name in b:
            keys = set(b[name].attrs) - _BOOKKEEPING
            assert set(a[name].attrs) - _BOOKKEEPING == keys, name
            for k in keys:
                assert _same(a[name].attrs[k], b[name].attrs[k]), (name, k)
            assert a[name].dtype == b[name].dtype, name


def test_campaign_and_sweep_results_write_their_to_xarray_dataset(tmp_path):
    from airdropsim.results.campaign import CampaignResult
    from airdropsim.results.sweep import SweepResult

    cols = {
        "index": np.arange(3),
        "status": np.array(["ok", "ok", "ground: never released"]),
        "impact_x": np.array([1.0, 2.5, np.nan]),
        "uav.inertia[1]": np.array([0.1, 0.2, 0.3]),
    }
    result = CampaignResult(cols, ["uav.inertia[1]"], {"impact_x": 2.0}, {"samples": 3})
    path = result.write_netcdf(tmp_path / "montecarlo.nc")
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        xr.testing.assert_identical(ds, result.to_xarray())
        assert ds["uav.inertia_1"].attrs["scenario_key"] == "uav.inertia[1]"

    axes = {"deployment.horizontal_speed": [30.0, 40.0], "parachute.diameter": [0.8, 1.0, 1.2]}
    rows = [
        {"deployment.horizontal_speed": v, "parachute.diameter": d, "steady_descent_rate": v / d}
        for v in axes["deployment.horizontal_speed"]
        for d in axes["parachute.diameter"]
    ]
    t = np.linspace(0.0, 2.0, 5)
    sweep = SweepResult("rigid", axes, rows, t, {"y": np.ones((2, 3, 5))})
    path = sweep.write_netcdf(tmp_path / "sweep.nc")
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        xr.testing.assert_identical(ds, sweep.to_xarray())
        assert ds["diameter"].attrs["scenario_key"] == "parachute.diameter"


def test_writing_imports_neither_xarray_nor_dask(tmp_path):
    # xarray's to_netcdf imports dask.distributed to learn the scheduler (0.47 s here);
    # writing a campaign's file must not pay that, nor xarray's own import.
    code = textwrap.dedent(
        f"""
        import sys
        import numpy as np
        from airdropsim.results.campaign import CampaignResult
        cols = {{"index": np.arange(2), "status": np.array(["ok", "ok"]), "impact_x": np.ones(2)}}
        CampaignResult(cols, [], {{}}, {{}}).write_netcdf({str(tmp_path / "m.nc")!r})
        heavy = [m for m in ("xarray", "dask", "distributed") if m in sys.modules]
        assert not heavy, heavy
        """
    )
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.mark.parametrize(
    ("spec", "error", "words"),
    [
        (DatasetSpec({"t": (("x",), np.arange(3.0), {})}, {}), ValueError, "along dimension 't'"),
        (
            DatasetSpec({"t": (("t",), np.arange(3.0), {})}, {"y": (("t",), np.ones(4), {})}),
            ValueError,
            "variable 'y': shape (4,)",
        ),
        (
            DatasetSpec({"t": (("t",), np.arange(2.0), {})}, {"y": (("u",), np.ones(2), {})}),
            ValueError,
            "-1: no coordinate",
        ),
        (
            DatasetSpec({"t": (("t",), np.arange(2.0), {})}, {"z": (("t",), np.ones(2) * 1j, {})}),
            TypeError,
            "variable 'z': dtype complex128",
        ),
        (
            DatasetSpec(
                {"t": (("t",), np.arange(2.0), {})},
                {"o": (("t",), np.array(["ok", None], dtype=object), {})},
            ),
            TypeError,
            "variable 'o': objects other than strings",
        ),
    ],
)
def test_a_spec_the_writer_cannot_store_is_refused_by_name(tmp_path, spec, error, words):
    with pytest.raises(error) as info:
        write_dataset(tmp_path / "bad.nc", spec)
    assert words in str(info.value)
