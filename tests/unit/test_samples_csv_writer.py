"""``samples.csv`` cells: each float as its shortest round-trip ``repr``, NaN as an empty
cell, integers, booleans and strings as ``str``; the file reads back to the same values.

The writer formats whole columns (``tolist`` then ``repr``) instead of cell by cell;
these cases pin what every column kind writes, so a faster writer cannot change a byte.
"""

from __future__ import annotations

import numpy as np

from airdropsim.results.campaign import read_samples_csv, write_samples_csv


def test_every_column_kind_writes_its_text(tmp_path):
    cols = {
        "index": np.array([0, 1, 2], dtype=np.int64),
        "release_t": np.array([3.5999999999999996, np.nan, 1e-300]),
        "impact_x": np.array([-0.0, 1e16, 2.5e-5], dtype=np.float64),
        "mass32": np.array([5.85, 1.0, 0.1], dtype=np.float32),
        "status": np.array(["ok", "failed", "ok"]),
        "ok_flag": np.array([True, False, True]),
        "mixed": np.array([1.5, None, float("nan")], dtype=object),
    }
    path = write_samples_csv(tmp_path / "samples.csv", cols)
    lines = path.read_text().splitlines()
    assert lines[0] == "index,release_t,impact_x,mass32,status,ok_flag,mixed"
    assert lines[1] == "0,3.5999999999999996,-0.0,5.849999904632568,ok,True,1.5"
    assert lines[2] == "1,,1e+16,1.0,failed,False,None"
    assert lines[3] == "2,1e-300,2.5e-05,0.10000000149011612,ok,True,"
    numbers = {k: cols[k] for k in ("index", "release_t", "impact_x")}
    back = read_samples_csv(write_samples_csv(tmp_path / "numbers.csv", numbers))
    np.testing.assert_array_equal(back["release_t"], cols["release_t"])  # NaN == NaN here
    np.testing.assert_array_equal(back["impact_x"], cols["impact_x"])
    assert np.signbit(back["impact_x"][0])


def test_a_campaign_without_rows_writes_its_header(tmp_path):
    cols = {"index": np.array([], dtype=np.int64), "end_x": np.array([])}
    path = write_samples_csv(tmp_path / "samples.csv", cols)
    assert path.read_text() == "index,end_x\n"
