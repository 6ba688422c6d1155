"""Where the tuners evaluate: in-process, a local process pool, or an existing Dask cluster.

Every tuner maps a pure function over chunks of candidates with ``Executor.map`` (results in
submission order), so a front never depends on where it was computed. ``scheduler`` is the
address of a running Dask distributed scheduler (``tcp://HOST:PORT``); its workers must be able
to import ``exo_tuner`` (the same environment as here). Dask's ``Client.get_executor`` gives a
``concurrent.futures.Executor`` over the cluster, so nothing else changes.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Iterator
from concurrent.futures import Executor, ProcessPoolExecutor
from contextlib import contextmanager

from exo_tuner.errors import ExoTunerError

CONNECT_TIMEOUT_S = 10.0


@contextmanager
def evaluation_pool(workers: int, scheduler: str | None = None) -> Iterator[Executor | None]:
    """``None`` (in-process) for one worker, a pool of spawned processes, or a Dask cluster.

    Spawned, not forked: a worker starts from a clean interpreter whatever threads the parent
    runs, and imports the cores once for all its evaluations.

    Raises:
        ExoTunerError: ``workers`` < 1, or the scheduler cannot be reached.
    """
    if workers < 1:
        raise ExoTunerError(f"workers must be >= 1, got {workers}")
    if scheduler:
        from distributed import Client

        try:
            client = Client(  # type: ignore[no-untyped-call]
                scheduler, timeout=CONNECT_TIMEOUT_S, set_as_default=False
            )
        except (OSError, TimeoutError) as err:
            raise ExoTunerError(f"cannot reach the Dask scheduler at {scheduler}: {err}") from None
        try:
            yield client.get_executor(pure=False)  # type: ignore[no-untyped-call]
        finally:
            client.close()  # type: ignore[no-untyped-call]
        return
    if workers == 1:
        yield None
        return
    context = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=context)
    try:
        yield pool
    finally:  # an interrupted search drops the evaluations not yet started
        pool.shutdown(wait=True, cancel_futures=True)


def worker_count(executor: Executor | None, workers: int) -> int:
    """How many chunks to split a generation into: the pool's size, or the cluster's threads."""
    if executor is None:
        return 1
    client = getattr(executor, "_client", None)
    if client is not None:
        return max(1, int(sum(client.nthreads().values())))
    return max(1, workers)
