"""Work that overlaps the command's own, on one worker thread (issue 27): XLA, NumPy and
the tracer's batches release the GIL, so a job computing references runs on one core
while the command's thread drives the GL device, g++ and the figure workers on the
other.

A job runs in a copy of the submitting thread's context with :data:`shadefit._progress.STOP`
set to the pool's stop event: its loops' :func:`shadefit._progress.fraction` calls report
nothing and raise :class:`shadefit._progress.Cancelled` once the pool is closed, so
closing (leaving the ``with`` block, on success, an error, Ctrl-C or SIGTERM) ends an
unfinished job within one batch of its loop, and waits for it, instead of leaving it
running past the command's end.
"""

from __future__ import annotations

import contextvars
import threading
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from types import TracebackType
from typing import TypeVar

from ._progress import STOP

__all__ = ["Background"]

T = TypeVar("T")


class Background:
    """One worker thread for jobs whose results the command collects later
    (:meth:`submit` returns a :class:`~concurrent.futures.Future`); a context manager
    that cancels and waits for what is unfinished when it is left."""

    def __init__(self) -> None:
        self._stop = threading.Event()
        self._pool = ThreadPoolExecutor(1, thread_name_prefix="shadefit-background")

    def submit(self, job: Callable[[], T]) -> Future[T]:
        """Run ``job()`` on the worker thread, after the jobs submitted before it."""
        context = contextvars.copy_context()

        def run() -> T:
            STOP.set(self._stop)
            return job()

        return self._pool.submit(context.run, run)

    def close(self) -> None:
        """Cancel the jobs not yet started, stop the running one at its next
        :func:`~shadefit._progress.fraction`, and wait for it."""
        self._stop.set()
        self._pool.shutdown(wait=True, cancel_futures=True)

    def __enter__(self) -> Background:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()
