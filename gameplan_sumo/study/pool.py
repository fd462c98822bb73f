"""Where many runs execute: a local process pool or a Dask cluster, both plain
``concurrent.futures`` executors, so one loop serves either.

libsumo runs one simulation per process, so local workers are fresh processes (``spawn``:
nothing inherited from a parent that may have imported libsumo), and Dask workers must run
one thread each (``--nthreads 1``).
"""

from __future__ import annotations

import multiprocessing
import signal
from collections.abc import Callable
from concurrent.futures import Executor, ProcessPoolExecutor
from typing import Any

ExecutorFactory = Callable[[], Executor]


def local_executor(workers: int) -> ExecutorFactory:
    """A factory of process pools with ``workers`` fresh processes each. Workers ignore
    Ctrl-C (SIGINT reaches the whole process group on a terminal): the parent stops them."""
    ctx = multiprocessing.get_context("spawn")
    return lambda: ProcessPoolExecutor(workers, mp_context=ctx, initializer=ignore_interrupts)


def ignore_interrupts() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def dask_executor(address: str, retries: int = 2) -> ExecutorFactory:
    """A Dask cluster's executor. ``pure=False``: identical runs must not be merged; a run
    whose worker dies is retried ``retries`` times, then reported as failed."""

    class DaskExecutor(Executor):
        def __init__(self) -> None:
            from distributed import Client  # optional dependency: gameplan-sumo[dask]

            self.client = Client(address)
            self.inner = self.client.get_executor(pure=False, retries=retries)

        def submit(self, fn, /, *args, **kwargs):  # type: ignore[override]
            return self.inner.submit(fn, *args, **kwargs)

        def shutdown(self, wait: bool = True, **_: Any) -> None:
            self.inner.shutdown(wait=wait)
            self.client.close()

    return DaskExecutor
