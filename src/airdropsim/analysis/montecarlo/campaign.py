"""Run (or resume) a campaign: chunks on an executor, files as they finish, the summary.

The driver writes each finished chunk to ``DIR/chunks/`` at once (atomically: a
temporary file, flushed to disk, renamed into place; workers need no shared disk), and
every other file of the campaign the same way.  ``--resume`` reads each chunk back
whole and checks it against the campaign (its identity key, index range, columns and
their lengths); a chunk that fails the check is rerun, with a one-line note.  A run
killed at any moment (SIGKILL included) therefore resumes to the same ``samples.csv``,
byte for byte.  An interruption (Ctrl-C, SIGTERM) stops the workers and raises
:class:`CampaignInterrupted` with the number of chunks on disk.

Early stop (``until_ci``): after each finished chunk the contiguous prefix of finished
chunks is examined, one prefix length after the other; the campaign stops at the
shortest prefix whose 95 % Wilson interval of the success probability has a half-width
below ``until_ci`` -- the same result whatever the order in which chunks finish.
"""

from __future__ import annotations

import json
import os
import shutil
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from airdropsim.analysis import dispersion_stats
from airdropsim.analysis.beside import start_beside
from airdropsim.analysis.dispersion_stats import wilson_interval
from airdropsim.analysis.montecarlo.chunks import (
    Campaign,
    CampaignError,
    ChunkTask,
    run_nominal,
)
from airdropsim.analysis.montecarlo.executors import check_options, executor
from airdropsim.analysis.montecarlo.summary import successes, summarize
from airdropsim.results import netcdf
from airdropsim.results.campaign import (
    CampaignResult,
    ChunkFileError,
    chunk_path,
    concat_columns,
    read_chunk,
    remove_partial_files,
    write_chunk,
    write_json,
)

__all__ = ["EXIT_AFTER_CHUNKS_ENV", "CampaignInterrupted", "CampaignRun", "run_campaign"]

#: Modules that the summary and the files import when first used (scipy's quadrature and
#: root finder, h5py): imported while the workers run (:func:`_prefetch`).
OUTPUT_MODULES = (*dispersion_stats.PREFETCH, *netcdf.PREFETCH)
#: Longest wait for those imports at the end of a run, s (they take about 1 s).
PREFETCH_JOIN_TIMEOUT = 60.0


class CampaignInterrupted(Exception):  # noqa: N818 - a stop, not an error of the input
    """A campaign stopped by an interruption (Ctrl-C, SIGTERM) with its workers ended.

    ``done``: chunks on disk (checked or written by this run), ``total``: chunks of the
    campaign.
    """

    def __init__(self, done: int, total: int) -> None:
        super().__init__(f"interrupted after {done} of {total} chunks; rerun with --resume")
        self.done = done
        self.total = total


#: Test hook: the driver exits (status 75, no clean-up) after writing this many chunks,
#: as a killed run would.
EXIT_AFTER_CHUNKS_ENV = "AIRDROPSIM_MC_EXIT_AFTER_CHUNKS"


@dataclass
class CampaignRun:
    """What :func:`run_campaign` returns: the result and how it was obtained."""

    result: CampaignResult
    paths: dict[str, Path]
    reused_chunks: int = 0
    computed_chunks: int = 0
    wall_time: float = 0.0
    notes: list[str] = field(default_factory=list)


def _prefix_stop(
    done: dict[int, dict], n_chunks: int, state: dict, centre, tolerance: float, h: float
) -> int | None:
    """Shortest finished prefix (chunks 0..c-1) with a Wilson half-width below ``h``."""
    while state["next"] < n_chunks and state["next"] in done:
        cols = done[state["next"]]
        state["n"] += len(cols["index"])
        state["s"] += int(successes(cols, centre, tolerance).sum())
        state["next"] += 1
        lo, hi = wilson_interval(state["s"], state["n"])
        if 0.5 * (hi - lo) < h:
            return state["next"]
    return None


def run_campaign(
    campaign: Campaign,
    n_samples: int,
    out_dir: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    cluster: str | None = None,
    resume: bool = False,
    until_ci: float | None = None,
    progress: Callable[[int, int], None] | None = None,
    notify: Callable[[str], None] | None = None,
    prefetch: Sequence[str] = (),
    beside: tuple[str, Callable[[CampaignResult], object]] | None = None,
    workers_done: Callable[[], None] | None = None,
) -> CampaignRun:
    """Run (or resume) a campaign of ``n_samples`` samples and write its files.

    Writes ``DIR/chunks/*.npz`` as chunks finish, then ``samples.csv``,
    ``montecarlo.nc`` and ``summary.json`` (the figure is the report layer's,
    ``report.dispersion_plot``).  ``progress(done, total)`` is called with sample counts;
    ``notify(line)`` with each note as it arises (a corrupt chunk rerun, the worker
    count capped); the notes are also in :attr:`CampaignRun.notes`.  ``prefetch``: more
    modules (the caller's figures) to import with :data:`OUTPUT_MODULES` while the
    workers run.  ``beside``: ``(label, job)``, a job on the result (the caller's figure)
    run in a forked child while the files are written (:mod:`.beside`); the run returns
    once it is done and raises its exception.  ``workers_done()`` is called once the
    workers have ended, before the summary and the files (the CLI stops its progress
    bar there: its refresh thread would keep ``beside`` from forking).

    Raises
    ------
    CampaignInterrupted
        On ``KeyboardInterrupt`` (Ctrl-C; the CLI turns SIGTERM into one too), after the
        workers are ended; every chunk finished before it is on disk.
    """
    check_options(
        n_samples, workers=workers, scheduler=scheduler, cluster=cluster, until_ci=until_ci
    )
    out = Path(out_dir)
    start_time = time.perf_counter()
    notes: list[str] = []

    def say(line: str) -> None:
        notes.append(line)
        if notify is not None:
            notify(line)

    size = campaign.chunk_size
    n_chunks = (n_samples + size - 1) // size
    done: dict[int, dict] = {}
    try:
        return _run(
            campaign, n_samples, out, workers, scheduler, cluster, resume, until_ci,
            progress, say, notes, done, start_time, (*OUTPUT_MODULES, *prefetch), beside,
            workers_done,
        )  # fmt: skip
    except KeyboardInterrupt:
        raise CampaignInterrupted(len(done), n_chunks) from None


def _check_chunk(path: Path, task: ChunkTask, key: str) -> tuple[dict | None, str]:
    """The columns of a chunk file that is whole and belongs to ``task``, or a reason."""
    try:
        cols, meta = read_chunk(path)
    except (OSError, ChunkFileError) as err:
        return None, str(err)
    if meta.get("key") != _short_key(key):
        return None, "written by another campaign"
    if (meta.get("start"), meta.get("stop")) != (task.start, task.stop):
        return None, f"holds samples {meta.get('start')}..{meta.get('stop')}, not this range"
    index = cols.get("index")
    if index is None or list(index) != list(range(task.start, task.stop)):
        return None, "incomplete (its sample indices are not the chunk's)"
    return cols, ""


def _prefetch(modules: Sequence[str]) -> threading.Thread:
    """Import ``modules`` in a background thread; return it (to join).

    Started once the chunks are submitted: the driver then only waits for them, so the
    imports of the output stage (about 1 s: scipy's quadrature, matplotlib) run beside
    the workers instead of before or after them.  An import that fails here fails again
    where the module is used, with its own error.
    """
    import importlib

    def load() -> None:
        for name in modules:
            try:
                importlib.import_module(name)
            except Exception:  # noqa: BLE001, S110 - reported where the module is used
                pass

    thread = threading.Thread(target=load, name="airdropsim-prefetch", daemon=True)
    thread.start()
    return thread


def _run(
    campaign, n_samples, out, workers, scheduler, cluster, resume, until_ci, progress,
    say, notes, done, start_time, prefetch, beside, workers_done,
) -> CampaignRun:  # fmt: skip
    """The body of :func:`run_campaign`; ``done`` is filled as chunks are on disk."""
    ident_path = out / "campaign.json"
    key = campaign.key()
    if resume and ident_path.exists():
        try:
            old = json.loads(ident_path.read_text())
        except (OSError, ValueError) as err:
            raise CampaignError(
                f"--resume: {ident_path} is not readable JSON ({err.__class__.__name__}); "
                "use another --out or drop --resume"
            ) from None
        if json.dumps(old) != key:
            raise CampaignError(
                f"--resume: {out} holds a different campaign (scenario, seed, model, engine, "
                "end point or chunk size differ); use another --out or drop --resume"
            )
    out.mkdir(parents=True, exist_ok=True)
    chunk_dir = out / "chunks"
    if not resume and chunk_dir.exists():
        shutil.rmtree(chunk_dir)
    remove_partial_files(chunk_dir)  # left by a writer killed before its rename
    remove_partial_files(out)
    write_json(ident_path, campaign.identity())

    size = campaign.chunk_size
    n_chunks = (n_samples + size - 1) // size
    scenario_json = json.dumps(campaign.scenario.to_dict())
    tasks = [
        ChunkTask(
            scenario_json,
            campaign.seed,
            campaign.model,
            campaign.engine,
            campaign.end_point,
            c,
            c * size,
            min(n_samples, (c + 1) * size),
        )
        for c in range(n_chunks)
    ]
    if resume:
        for t in tasks:
            path = chunk_path(out, t.number)
            if not path.exists():
                continue
            cols, why = _check_chunk(path, t, key)
            if cols is None:
                say(f"note: {path.name}: {why}; rerunning chunk {t.number}")
                path.unlink(missing_ok=True)
                continue
            done[t.number] = cols
        if done:
            say(f"resumed: {len(done)} of {n_chunks} chunks already done")
    reused = len(done)

    # the nominal run also loads the compiled kernels before any worker is forked
    nominal = run_nominal(campaign)
    centre = (nominal["end_x"], nominal["end_z"]) if nominal["status"] == "ok" else (None, None)
    stop_at: int | None = None
    ci_state = {"next": 0, "n": 0, "s": 0}

    def check_stop() -> int | None:
        if until_ci is None:
            return None
        c = centre
        if c[0] is None:  # nominal failed: the running mean of the prefix is the centre
            return None
        return _prefix_stop(done, n_chunks, ci_state, c, campaign.tolerance, until_ci)

    total_done = sum(len(c["index"]) for c in done.values())
    if progress:
        progress(total_done, n_samples)
    stop_at = check_stop()
    todo = [t for t in tasks if t.number not in done]
    computed = 0
    exit_after = int(os.environ.get(EXIT_AFTER_CHUNKS_ENV, "0") or 0)
    loaders: list[threading.Thread] = []
    writing: ChunkTask | None = None  # the chunk whose file is being written
    if stop_at is None and todo:
        import scipy.special  # noqa: F401 - the workers' draws use it: loaded before they fork

        ex, capped = executor(workers, scheduler, cluster, len(todo), campaign.chunk_size)
        for line in capped:
            say(f"note: {line}")
        try:
            for t, cols in ex.run(todo, lambda: loaders.append(_prefetch(prefetch))):
                meta = {
                    "number": t.number,
                    "start": t.start,
                    "stop": t.stop,
                    "key": _short_key(key),
                    "columns": list(cols),
                }
                writing = t
                write_chunk(chunk_path(out, t.number), cols, meta)
                done[t.number] = cols
                writing = None
                computed += 1
                if exit_after and computed >= exit_after:
                    os._exit(75)  # test hook: die as a killed run would
                total_done += len(cols["index"])
                if progress:
                    progress(total_done, n_samples)
                stop_at = check_stop()
                if stop_at is not None:
                    break
        except BaseException:
            ex.abort()  # end the workers now: no process outlives the command
            if writing is not None and chunk_path(out, writing.number).exists():
                done[writing.number] = cols  # stopped after its file was renamed into place
            raise
        else:
            ex.close()
        finally:  # no import is left half done in this process, whatever forks next
            for loader in loaders:
                loader.join(timeout=PREFETCH_JOIN_TIMEOUT)
    if workers_done is not None:
        workers_done()
    n_final = n_chunks if stop_at is None else stop_at
    parts = [done[c] for c in range(n_final)]
    cols = concat_columns(parts)
    summary = summarize(
        cols,
        nominal,
        campaign,
        requested=n_samples,
        until_ci=until_ci,
    )
    wall = time.perf_counter() - start_time
    summary["wall_time_s"] = wall
    summary["chunks_reused"] = reused
    result = CampaignResult(
        columns=cols,
        dispersed=campaign.dispersed,
        nominal=nominal,
        summary=summary,
        config={**campaign.identity(), "samples": n_samples, "tolerance": campaign.tolerance},
    )
    job = None if beside is None else start_beside(*beside, result)
    try:
        paths = {
            "samples": result.write_csv(out / "samples.csv"),
            "netcdf": result.write_netcdf(out / "montecarlo.nc"),
            "summary": result.write_summary(out / "summary.json"),
        }
    except BaseException:
        if job is not None:
            job.cancel()
        raise
    if job is not None:
        job.wait()
    return CampaignRun(result, paths, reused, computed, wall, notes)


def _short_key(key: str) -> str:
    import hashlib

    return hashlib.sha256(key.encode()).hexdigest()[:16]
