"""Drawing the report's figures on every core: matplotlib holds the GIL, so figures are
drawn in worker processes (started with ``spawn``: the parent runs JAX's threads and a GL
context, neither of which survives ``fork``), while the parent fits, checks on the GPU
and renders the swatches. The workers start with the run, so their imports overlap the
fitting. Where no worker can be had (one core, no process support, a worker that died)
figures are drawn in the parent; the PNG bytes are the same either way.

``spawn`` imports the parent's ``__main__`` in each worker, as multiprocessing always
does; the command line is safe to import, a user's unguarded script may not be, so
:func:`reports.run_scene` draws in the parent unless asked for workers.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
from collections.abc import Callable, Iterator
from typing import Any, Protocol

__all__ = ["Plotter", "figure_workers", "plotter"]

#: Worker processes at most (the run's own process is busy too).
MAX_WORKERS = 4
#: Seconds to wait for one figure before drawing it here instead: a figure takes well
#: under one; a task whose worker died never completes (multiprocessing.Pool).
FIGURE_TIMEOUT_S = 120.0


class Plotter(Protocol):
    def __call__(self, function: Callable[..., bytes], *args: Any) -> Callable[[], bytes]:
        """Start ``function(*args)`` (a PNG); the returned callable waits for its bytes."""
        ...


def _serial(function: Callable[..., bytes], *args: Any) -> Callable[[], bytes]:
    png = function(*args)
    return lambda: png


def _warm() -> None:
    """Worker start-up, while the parent fits: the plotting stack imported and one figure
    drawn (fonts, text and PNG machinery loaded) before the first real one."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from . import _figures  # noqa: F401

    figure, axes = plt.subplots()
    axes.plot([0, 1], [0, 1], label="warm-up")
    axes.set_yscale("log")
    axes.legend()
    axes.set_title("θ ΔE")
    figure.savefig(io.BytesIO(), format="png")
    plt.close(figure)


def figure_workers() -> int:
    """Workers for figures: the cores this process may use less its own (it renders the
    swatches and draws the figures that need them), at most :data:`MAX_WORKERS`; 0 on
    one core. Each worker costs its start-up (about 1.5 s of imports) on some core."""
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        cores = os.cpu_count() or 1
    return max(0, min(MAX_WORKERS, cores - 1))


@contextlib.contextmanager
def plotter(workers: int = 0) -> Iterator[Plotter]:
    """A :class:`Plotter` over ``workers`` processes (:func:`figure_workers` uses every
    core), stopped on exit; serial with 0 workers or where none can be started."""
    if workers < 1:
        yield _serial
        return
    try:
        pool = multiprocessing.get_context("spawn").Pool(workers, initializer=_warm)
    except (OSError, NotImplementedError):  # no semaphores or processes here
        yield _serial
        return
    try:

        def submit(function: Callable[..., bytes], *args: Any) -> Callable[[], bytes]:
            pending = pool.apply_async(function, args)

            def result() -> bytes:
                try:
                    return pending.get(timeout=FIGURE_TIMEOUT_S)
                except multiprocessing.TimeoutError:  # a worker died (killed, no memory)
                    return function(*args)

            return result

        yield submit
    finally:
        # Every figure was collected (or the run failed): the workers hold nothing, so
        # they are stopped at once instead of waiting for their interpreters to exit.
        pool.terminate()
        pool.join()
