"""A campaign's files are written whole, even when Ctrl-C or SIGTERM comes mid-write.

An interrupt raised inside ``np.savez`` would be replaced by the zip file's clean-up
error (a traceback, exit 1, instead of the campaign's "interrupted ... rerun with
--resume"); the atomic write holds the signal until the file is in place and then
delivers it to the handler that was installed.
"""

from __future__ import annotations

import signal

import numpy as np
import pytest

from airdropsim.results.campaign import TMP_SUFFIX, atomic_write, read_chunk, write_chunk


@pytest.fixture
def ctrl_c_raises():
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def test_an_interrupt_during_a_write_is_delivered_once_the_file_is_in_place(
    tmp_path, ctrl_c_raises
):
    def writer(fh):
        fh.write(b"first half,")
        signal.raise_signal(signal.SIGINT)
        fh.write(b" second half")

    path = tmp_path / "file.bin"
    with pytest.raises(KeyboardInterrupt):
        atomic_write(path, writer)
    assert path.read_bytes() == b"first half, second half"
    assert not list(tmp_path.glob(f"*{TMP_SUFFIX}"))
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # restored


def test_a_chunk_interrupted_inside_savez_is_whole(tmp_path, ctrl_c_raises, monkeypatch):
    real_savez = np.savez

    def interrupted_savez(fh, **arrays):
        signal.raise_signal(signal.SIGINT)  # arrives while the zip file is being written
        real_savez(fh, **arrays)

    monkeypatch.setattr(np, "savez", interrupted_savez)
    cols = {"index": np.arange(3.0), "end_x": np.array([1.0, 2.0, np.nan])}
    path = tmp_path / "chunk_00000.npz"
    with pytest.raises(KeyboardInterrupt):
        write_chunk(path, cols, {"campaign_key": "k", "first": 0, "count": 3})
    columns, meta = read_chunk(path)
    assert np.array_equal(columns["end_x"], cols["end_x"], equal_nan=True)
    assert meta["count"] == 3
