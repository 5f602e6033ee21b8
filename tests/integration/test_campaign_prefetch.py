"""The output stage's modules are imported while a campaign's workers run.

``run_campaign`` imports its summary's and files' modules (and the caller's ``prefetch``)
in a thread started by the executor's ``started`` hook: once every chunk is submitted
and, for a forked pool, every worker exists, so that no worker inherits a half-done
import.  Real process pool, real chunks; the module to prefetch is a file written here.
"""

from __future__ import annotations

import json
import sys

from airdropsim.analysis import montecarlo as mc
from airdropsim.analysis.montecarlo.chunks import ChunkTask
from airdropsim.analysis.montecarlo.executors import executor
from airdropsim.scenario.load import reference_scenario


def _tasks(n_chunks: int, size: int = 2) -> list[ChunkTask]:
    s = json.dumps(reference_scenario().to_dict())
    return [
        ChunkTask(s, 5, "multibody", "batch", "folded_fall", c, c * size, (c + 1) * size)
        for c in range(n_chunks)
    ]


def test_started_comes_once_after_the_pool_has_its_workers_before_any_result():
    ex, _ = executor(2, None, None, n_tasks=3)
    events: list[object] = []
    try:

        def started():
            events.append(("started", len(ex.pool._processes)))

        for task, cols in ex.run(_tasks(3), started):
            events.append(task.number)
            assert len(cols["index"]) == 2
    finally:
        ex.close()
    assert events[0] == ("started", 2)  # both workers forked before the hook ran
    assert sorted(events[1:]) == [0, 1, 2]


def test_in_process_executor_calls_started_before_its_first_chunk():
    ex, _ = executor(1, None, None, n_tasks=2)
    events = []
    for task, _cols in ex.run(_tasks(2), lambda: events.append("started")):
        events.append(task.number)
    assert events == ["started", 0, 1]


def test_run_campaign_imports_the_callers_modules_while_it_runs(tmp_path, monkeypatch):
    (tmp_path / "figure_module_for_test.py").write_text("LOADED = True\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    assert "figure_module_for_test" not in sys.modules
    camp = mc.Campaign(reference_scenario(), 5, chunk_size=2)
    mc.run_campaign(camp, 4, tmp_path / "out", workers=2, prefetch=("figure_module_for_test",))
    assert sys.modules["figure_module_for_test"].LOADED  # imported, and the thread joined
    sys.modules.pop("figure_module_for_test")
