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
import signal
import threading
from collections.abc import Callable, Iterator
from typing import Any, Protocol

from shadefit.data.memo import lookup, store

__all__ = ["Plotter", "figure_workers", "plotter"]

#: Worker processes at most (the run's own process is busy too).
MAX_WORKERS = 4
#: The environment variable that sets the number of figure workers.
WORKERS_VARIABLE = "SHADEFIT_FIGURE_WORKERS"
#: Seconds to wait for one figure before drawing it here instead: a figure takes well
#: under one; a task whose worker died never completes (multiprocessing.Pool).
FIGURE_TIMEOUT_S = 120.0


class Plotter(Protocol):
    def __call__(self, function: Callable[..., bytes], *args: Any) -> Callable[[], bytes]:
        """Start ``function(*args)`` (a PNG); the returned callable waits for its bytes."""
        ...


def _drawn(function: Callable[..., bytes], *args: Any) -> Callable[[], bytes]:
    png = function(*args)
    return lambda: png


#: The subpackages whose code draws the figures (with matplotlib's version, in every key).
FIGURE_CODE = ("reports",)


def remembered(plot: Plotter) -> Plotter:
    """``plot``, with every figure kept by :mod:`shadefit.data.memo` under its drawing
    function and arguments: a figure drawn before is not drawn again."""

    def submit(function: Callable[..., bytes], *args: Any) -> Callable[[], bytes]:
        key = (function, args)
        found, png = lookup("reports.figure", key, code=FIGURE_CODE)
        if found:
            return lambda: png
        pending = plot(function, *args)

        def result() -> bytes:
            drawn = pending()
            store("reports.figure", key, drawn, code=FIGURE_CODE)
            return drawn

        return result

    return submit


#: Figures drawn here, in this process, remembered.
_serial: Plotter = remembered(_drawn)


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
    """Workers for figures: ``SHADEFIT_FIGURE_WORKERS`` where it is set (a whole number
    from 0, every figure drawn in the run's own process, to :data:`MAX_WORKERS`: for a
    machine whose cores run other jobs, such as a test suite's workers), else the cores
    this process may use less its own (it renders the swatches and draws the figures
    that need them), at most :data:`MAX_WORKERS`; 0 on one core. Each worker costs its
    start-up (about 1.5 s of imports) on some core."""
    if text := os.environ.get(WORKERS_VARIABLE, "").strip():
        if not (text.isdigit() and int(text) <= MAX_WORKERS):
            from shadefit.fresnel import UserError

            raise UserError(
                f"{WORKERS_VARIABLE}={text!r}: expected a whole number from 0 to {MAX_WORKERS}"
            )
        return int(text)
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        cores = os.cpu_count() or 1
    return max(0, min(MAX_WORKERS, cores - 1))


def _start_pool(workers: int) -> Any:
    """The spawn pool, with SIGINT and SIGTERM held back while its workers are launched:
    an exception raised in the middle of writing a worker's start-up data leaves the
    worker reading a cut pickle, and it prints a traceback as it dies. A signal that
    arrives meanwhile goes to the previous handler once they are all started (and the
    pool is stopped if that raises)."""
    context = multiprocessing.get_context("spawn")
    if threading.current_thread() is not threading.main_thread():
        return context.Pool(workers, initializer=_warm)
    caught: list[int] = []
    previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    for held in previous:
        signal.signal(held, lambda signum, frame: caught.append(signum))
    pool = None
    try:
        pool = context.Pool(workers, initializer=_warm)
    finally:
        for held, handler in previous.items():
            signal.signal(held, handler)
        if caught:
            try:
                _deliver(caught[0], previous[signal.Signals(caught[0])])
            except BaseException:
                if pool is not None:
                    pool.terminate()
                    pool.join()
                raise
    return pool


def _deliver(number: int, handler: Any) -> None:
    """Run the handler a held signal would have reached."""
    if callable(handler):
        handler(number, None)
    elif handler == signal.SIG_DFL:
        signal.raise_signal(number)


@contextlib.contextmanager
def plotter(workers: int = 0) -> Iterator[Plotter]:
    """A :class:`Plotter` over ``workers`` processes (:func:`figure_workers` uses every
    core), stopped on exit; serial with 0 workers or where none can be started."""
    if workers < 1:
        yield _serial
        return
    try:
        pool = _start_pool(workers)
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

        yield remembered(submit)
    finally:
        # Every figure was collected (or the run failed): the workers hold nothing, so
        # they are stopped at once instead of waiting for their interpreters to exit.
        pool.terminate()
        pool.join()
