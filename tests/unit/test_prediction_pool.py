"""The prediction pool's samples: the campaign's samples of the pool seed, the invalid
draws skipped in index order, drawn a chunk at a time (predict/pool.py)."""

from __future__ import annotations

import pytest

from airdropsim.analysis.montecarlo import sample_scenario
from airdropsim.predict.pool import MAX_TRIES_PER_SAMPLE, draw_pool
from airdropsim.scenario.load import reference_scenario


def test_pool_holds_the_first_valid_samples_in_index_order():
    # about a third of these draws break uav.mass > 0 (normal about 0.05 kg, sd 0.2 kg)
    s = reference_scenario(['dispersion={"uav.mass" = "normal(0.05, 0.2)"}'])
    pool = draw_pool(s, 8, seed=5, duration=1.0)
    one_by_one = [(k, sample_scenario(s, 5, k)[1]) for k in range(40)]
    valid = [(k, sc) for k, sc in one_by_one if sc is not None][:8]
    assert len(valid) < 40 and pool.indices.tolist() == [k for k, _ in valid]
    assert pool.indices[-1] > 7  # some draws were skipped: the case under test
    assert all(a == b for a, (_, b) in zip(pool.scenarios, valid, strict=True))
    assert pool.params.shape[0] == 8


def test_pool_of_invalid_draws_says_how_many_were_tried():
    s = reference_scenario(['dispersion={"wind.speed" = "normal(-10, 1)"}'])
    with pytest.raises(ValueError, match=f"only 0 of {MAX_TRIES_PER_SAMPLE * 4} draws"):
        draw_pool(s, 4, seed=0, duration=1.0)
