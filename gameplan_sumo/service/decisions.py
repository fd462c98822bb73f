"""Decisions off the event loop: each area's work runs on a bounded pool of threads, one
job per area at a time, within a deadline. Past the deadline the caller gets 503 with
``Retry-After``; the job still finishes (or fails) as a whole, so the area stays
consistent, and the same batch sent again then gets the answer it produced."""

from __future__ import annotations

import asyncio
import math
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import TypeVar

from .errors import ServiceError
from .state import Area

T = TypeVar("T")


class Decisions:
    """The pool, and each area's turn on it."""

    def __init__(self, workers: int, deadline_s: float) -> None:
        self.pool = ThreadPoolExecutor(workers, thread_name_prefix="gameplan-decide")
        #: Threads that read request bodies (apart, so reading never waits for deciding).
        self.readers = ThreadPoolExecutor(workers, thread_name_prefix="gameplan-read")
        self.deadline_s = deadline_s

    def _busy(self, area: Area) -> ServiceError:
        retry = str(max(1, math.ceil(self.deadline_s)))
        return ServiceError(
            503,
            "area",
            f"area {area.id!r} did not decide within {self.deadline_s} s",
            "busy",
            headers={"Retry-After": retry},
        )

    async def run(self, area: Area, job: Callable[[], T]) -> T:
        """``job()`` on a worker thread, alone on ``area``, within the deadline."""
        loop = asyncio.get_running_loop()
        started = loop.time()
        try:
            await asyncio.wait_for(area.turn.acquire(), self.deadline_s)
        except asyncio.TimeoutError:
            raise self._busy(area) from None
        try:
            future = loop.run_in_executor(self.pool, job)
        except BaseException:
            area.turn.release()
            raise
        future.add_done_callback(lambda f: (area.turn.release(), f.cancelled() or f.exception()))
        left = self.deadline_s - (loop.time() - started)
        try:
            return await asyncio.wait_for(asyncio.shield(future), max(left, 1e-3))
        except asyncio.TimeoutError:
            raise self._busy(area) from None

    async def read(self, area: Area, job: Callable[[], T]) -> T:
        """``job()`` on the event loop while no decision runs on ``area`` (cheap reads)."""
        try:
            await asyncio.wait_for(area.turn.acquire(), self.deadline_s)
        except asyncio.TimeoutError:
            raise self._busy(area) from None
        try:
            return job()
        finally:
            area.turn.release()

    def close(self) -> None:
        self.pool.shutdown(wait=False, cancel_futures=True)
        self.readers.shutdown(wait=False, cancel_futures=True)
