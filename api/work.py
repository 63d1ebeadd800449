"""The service's worker pool: every CPU-heavy step of a request (decoding and scoring a motion, mapping, rendering a
report, and any method's HTTP handler) runs here, off the event loop, so that ``/health`` and the live sessions
never wait behind it.

At most ``threads`` steps run at once (numpy and torch release the interpreter lock for most of their work, so two
threads use two cores) and at most ``queue`` more wait; a request beyond that gets 503 with ``Retry-After`` at once,
rather than a slot in an unbounded queue that would hold its body in memory and answer it after the client gave up.
"""

from __future__ import annotations

import functools
import os
import threading
from collections.abc import Callable
from typing import Any

import anyio.to_thread

__all__ = ["WorkPool", "ServiceBusy"]


class ServiceBusy(Exception):
    """Every worker is busy and the queue is full: 503, come back after ``retry_after_s``."""

    def __init__(self, retry_after_s: int) -> None:
        super().__init__(
            f"the service is busy (every worker thread and queue slot taken); retry after {retry_after_s} s"
        )
        self.retry_after_s = retry_after_s


WORK_NICENESS = (
    19  # the work threads run below the event loop and the live sessions (benchmarks/README.md, the crowd run)
)
_niced = threading.local()


def _niced_call(fn: Callable[[], Any]) -> Any:
    """``fn()`` in a work thread that runs at ``WORK_NICENESS`` (set once per thread; Linux schedules threads one by
    one, so this lowers only the work threads, not the event loop's thread)."""
    if not getattr(_niced, "done", False):
        try:
            os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), WORK_NICENESS)
        except (OSError, AttributeError):
            pass
        _niced.done = True
    return fn()


class WorkPool:
    def __init__(self, threads: int, queue: int) -> None:
        self.limiter = anyio.CapacityLimiter(threads)
        self.capacity = threads + queue
        self.admitted = 0  # running and waiting; only the event loop's thread changes it

    async def run(self, fn: Callable[..., Any], *args: Any) -> Any:
        """``fn(*args)`` in a worker thread, or ``ServiceBusy`` at once when the pool and its queue are full."""
        if self.admitted >= self.capacity:
            raise ServiceBusy(retry_after_s=1)
        self.admitted += 1
        try:
            call = functools.partial(_niced_call, functools.partial(fn, *args))
            return await anyio.to_thread.run_sync(call, limiter=self.limiter)
        finally:
            self.admitted -= 1
