"""Where a campaign's chunks run: this process, a local process pool, or a Dask cluster.

Every executor runs :class:`~airdropsim.analysis.montecarlo.chunks.ChunkTask` s and yields
``(task, columns)`` as they finish; since a sample's draws depend only on ``(seed,
index)`` and samples never interact, the result is the same to the bit whatever runs it.
Single-threaded processes are the default (one per core): they also spread the
per-sample Python work over the cores and share a busy machine better than the batch
integrator's threads.

Bounded resources (:func:`plan_workers`)
    A process pool never has more workers than the cores this process may run on
    (``os.sched_getaffinity``) or than chunks to run, nor more than the memory available
    holds (``MemAvailable`` of ``/proc/meminfo``, of which :data:`MEMORY_FRACTION` is
    used): each worker is estimated at the driver's resident size (a forked worker
    shares the driver's pages until it writes them, so this is an upper bound of its
    copy) plus :data:`BYTES_PER_SAMPLE` per sample of a chunk.  A capped count comes
    with a note.  Workers ignore SIGINT (the driver ends them), and on Linux they ask
    the kernel to kill them when the driver dies (``PR_SET_PDEATHSIG``), so no worker
    outlives the command, however it ends.
"""

from __future__ import annotations

import gc
import os
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from airdropsim.analysis.montecarlo.chunks import CampaignError, ChunkTask, run_chunk

__all__ = [
    "BYTES_PER_SAMPLE",
    "MEMORY_FRACTION",
    "check_options",
    "executor",
    "parse_cluster",
    "plan_workers",
]

#: Working memory of one sample in a worker beyond the driver's image, bytes: its
#: scenario, packed parameters, environment and turbulence tables, state and result row
#: (a generous bound: a few hundred kB are measured for the reference mission).
BYTES_PER_SAMPLE = 1 << 20
#: Share of the available memory that a campaign's workers may take.
MEMORY_FRACTION = 0.8


def parse_cluster(text: str) -> int:
    """``local:K`` -> K."""
    if not text.startswith("local:"):
        raise CampaignError(f"--cluster {text!r}: expected local:K (K workers on this machine)")
    try:
        k = int(text.split(":", 1)[1])
    except ValueError:
        raise CampaignError(f"--cluster {text!r}: K must be an integer") from None
    if k < 1:
        raise CampaignError(f"--cluster {text!r}: K must be at least 1")
    return k


class _Executor(ABC):
    """Runs chunk tasks and yields ``(task, columns)`` as they finish."""

    @abstractmethod
    def run(
        self, tasks: list[ChunkTask], started: Callable[[], None] | None = None
    ) -> Iterator[tuple[ChunkTask, dict]]:
        """Run ``tasks``; yield each with its result columns as it finishes.

        ``started()`` is called once, when every task is submitted and the workers
        exist (so a thread it starts is not inherited by a forked worker).
        """

    def close(self) -> None:  # noqa: B027 - an optional hook; the in-process executor needs none
        """Stop: cancel pending work."""

    def abort(self) -> None:
        """Stop at once (an interruption): end the workers without waiting for them."""
        self.close()


class _InProcess(_Executor):
    def __init__(self, threads: int | None) -> None:
        self.threads = threads

    def run(self, tasks, started=None):
        if started is not None:
            started()
        with _long_lived_frozen():
            for t in tasks:
                yield t, run_chunk(t, self.threads)


@contextmanager
def _long_lived_frozen():
    """Keep the objects alive now (modules, compiled kernels, the scenario: about 10^5
    of them) out of the cyclic collector's full passes while a campaign runs.

    A full pass over them takes 0.1-0.3 s on the project's machine and comes every one
    to two thousand samples; frozen (``gc.freeze``), a pass visits only what the
    campaign made.  Nothing frozen is freed meanwhile; ``gc.unfreeze`` returns them.
    """
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()


def _pool_chunk(task: ChunkTask) -> tuple[ChunkTask, dict]:
    return task, run_chunk(task, 1)


#: ``prctl`` option: the signal the kernel sends a process when its parent dies (Linux).
_PR_SET_PDEATHSIG = 1


def _worker_start(parent: int) -> None:
    """In each pool worker: leave Ctrl-C to the driver, and die with it."""
    import signal
    import sys

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        import ctypes

        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (OSError, AttributeError):  # no prctl: the driver's abort still ends us
            pass
    if os.getppid() != parent:  # the driver died before the request took effect
        os._exit(1)
    gc.freeze()  # the imported modules live as long as the worker (_long_lived_frozen)


class _Pool(_Executor):
    def __init__(self, workers: int) -> None:
        import multiprocessing as mp
        import sys
        from concurrent.futures import ProcessPoolExecutor

        ctx = mp.get_context("fork" if sys.platform.startswith("linux") else "spawn")
        self.pool = ProcessPoolExecutor(
            workers, mp_context=ctx, initializer=_worker_start, initargs=(os.getpid(),)
        )

    def run(self, tasks, started=None):
        from concurrent.futures import as_completed

        # with fork, the pool starts all its workers at the first submit (Python >= 3.9)
        futures = [self.pool.submit(_pool_chunk, t) for t in tasks]
        self.futures = futures
        if started is not None:
            started()
        for f in as_completed(futures):
            yield f.result()

    def close(self) -> None:
        for f in getattr(self, "futures", []):
            f.cancel()
        self.pool.shutdown(wait=True, cancel_futures=True)

    def abort(self) -> None:
        # the pool's own processes (concurrent.futures keeps them by pid); the futures are
        # not cancelled first: the pool, finding its workers gone, fails them itself (a
        # cancelled one would make its manager thread raise, Python 3.11)
        procs = list(getattr(self.pool, "_processes", {}).values())
        for p in procs:
            if p.is_alive():
                p.kill()
        for p in procs:
            p.join(timeout=5.0)
        self.pool.shutdown(wait=True)


class _Dask(_Executor):
    def __init__(self, scheduler: str | None, local_workers: int | None) -> None:
        from dask.distributed import Client, LocalCluster

        self.cluster = None
        if local_workers is not None:
            self.cluster = LocalCluster(
                n_workers=local_workers,
                threads_per_worker=1,
                host="127.0.0.1",
                processes=True,
                dashboard_address=None,
            )
            self.client = Client(self.cluster)
        else:
            try:
                self.client = Client(scheduler, timeout="20s")
            except (OSError, TimeoutError) as err:
                raise CampaignError(f"--scheduler {scheduler}: cannot connect ({err})") from None
            except ValueError as err:  # not an address: no port, an unknown protocol
                raise CampaignError(
                    f"--scheduler {scheduler}: not a scheduler address ({err}; e.g. "
                    "tcp://127.0.0.1:8786)"
                ) from None

    def run(self, tasks, started=None):
        from dask.distributed import as_completed

        futures = [self.client.submit(_pool_chunk, t, pure=False) for t in tasks]
        self.futures = futures
        if started is not None:
            started()
        for f in as_completed(futures):
            yield f.result()

    def close(self) -> None:
        for f in getattr(self, "futures", []):
            f.cancel()
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def check_options(
    n_samples: int,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    cluster: str | None = None,
    until_ci: float | None = None,
) -> None:
    """Reject bad campaign options before any work (one-line :class:`CampaignError`)."""
    if isinstance(n_samples, bool) or not isinstance(n_samples, int) or n_samples < 1:
        raise CampaignError(f"--samples: must be at least 1, got {n_samples}")
    if until_ci is not None and not (0 < until_ci < 1):
        raise CampaignError(f"--until-ci: must be a half-width in (0, 1), got {until_ci}")
    if sum(x is not None for x in (workers, scheduler, cluster)) > 1:
        raise CampaignError("choose one of --workers, --scheduler and --cluster")
    if cluster is not None:
        parse_cluster(cluster)
    if workers is not None and workers < 0:
        raise CampaignError(f"--workers: must be 0 (threads) or more, got {workers}")


def available_cores() -> int:
    """Cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def available_memory() -> int | None:
    """``MemAvailable`` of ``/proc/meminfo``, bytes (None where there is none)."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def resident_memory() -> int:
    """This process's resident set size, bytes (0 where unknown)."""
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return 0
    return 0


def plan_workers(
    requested: int | None,
    n_tasks: int,
    chunk_size: int,
    *,
    cores: int | None = None,
    memory: int | None = None,
    per_worker: int | None = None,
) -> tuple[int, list[str]]:
    """The worker-process count of a campaign and the notes that explain a cap.

    ``requested``: ``--workers`` (None: one per core; 0 and 1 run in this process and
    are kept).  Capped at the cores, the chunks to run and what the available memory
    holds (module docstring); the estimates may be given for a test.
    """
    cores = available_cores() if cores is None else cores
    notes: list[str] = []
    if requested is not None and requested <= 1:
        return requested, notes
    n = min(cores, n_tasks) if requested is None else requested
    if n > cores:
        notes.append(f"--workers {requested} capped at the {cores} cores available")
        n = cores
    if n > n_tasks:
        notes.append(f"--workers capped at {n_tasks}: the number of chunks to run")
        n = n_tasks
    per = (resident_memory() + chunk_size * BYTES_PER_SAMPLE) if per_worker is None else per_worker
    avail = available_memory() if memory is None else memory
    if n > 1 and avail is not None and per > 0:
        fit = int(MEMORY_FRACTION * avail // per)
        if fit < n:
            m = max(fit, 1)
            notes.append(
                f"--workers capped at {m}: each worker needs about {per / 2**20:.0f} MiB and "
                f"{avail / 2**20:.0f} MiB are available"
                + ("; running in this process" if m == 1 else "")
            )
            n = m
    return max(n, 1), notes


def executor(
    workers: int | None,
    scheduler: str | None,
    cluster: str | None,
    n_tasks: int,
    chunk_size: int = 1,
) -> tuple[_Executor, list[str]]:
    """The executor of the options and the notes of a capped worker count (module
    docstring; ``workers=None``: one per core)."""
    if cluster is not None:
        k, notes = plan_workers(parse_cluster(cluster), n_tasks, chunk_size)
        return _Dask(None, k), notes
    if scheduler is not None:
        return _Dask(scheduler, None), []
    workers, notes = plan_workers(workers, n_tasks, chunk_size)
    if workers == 0:
        return _InProcess(None), notes
    if workers == 1:
        return _InProcess(1), notes
    return _Pool(workers), notes
