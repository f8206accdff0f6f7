"""Progress on a terminal for the commands that take more than a second: a spinner, the
current step and the elapsed time on stderr (rich), erased when the command ends; off
when stderr is not a terminal (a pipe, a log, CI) or with ``--quiet``."""

from __future__ import annotations

import contextlib
import sys
import threading
from collections.abc import Callable, Iterator
from contextvars import ContextVar
from typing import IO

__all__ = ["STOP", "Cancelled", "Say", "fraction", "fractions", "progress"]

#: Takes one progress message (the current step).
Say = Callable[[str], None]

#: Takes the fraction done (0 to 1) of the current step.
Fraction = Callable[[float], None]
_FRACTION: list[Fraction] = []


#: In a background job (:mod:`shadefit._background`), the event that says its result is
#: no longer wanted; None on the command's own thread.
STOP: ContextVar[threading.Event | None] = ContextVar("shadefit_stop", default=None)


class Cancelled(Exception):
    """Raised by :func:`fraction` in a background job whose result is no longer wanted."""


def fraction(done: int, total: int) -> None:
    """Report that ``done`` of ``total`` units of the current step are done. Long loops
    (the tracer's batches, the texel sums' chunks) call it between units: the terminal
    shows the percentage, and a SIGTERM recorded while a C call held the thread is raised
    here (shadefit/cli.py). In a background job it reports nothing (the terminal shows
    the command's own step) and raises :class:`Cancelled` once the job is cancelled."""
    stop = STOP.get()
    if stop is not None:
        if stop.is_set():
            raise Cancelled("the background job was cancelled")
        return
    for hook in _FRACTION:
        hook(done / total if total > 0 else 1.0)


@contextlib.contextmanager
def fractions(hook: Fraction) -> Iterator[None]:
    """Send every :func:`fraction` report to ``hook`` while the block runs."""
    _FRACTION.append(hook)
    try:
        yield
    finally:
        _FRACTION.remove(hook)


def _silent(message: str) -> None:
    del message


@contextlib.contextmanager
def progress(command: str, quiet: bool, stream: IO[str] | None = None) -> Iterator[Say]:
    """A :data:`Say` for the command ``command`` (see the module docstring); ``stream``
    (default stderr) is written to as a terminal only when it is one."""
    out = sys.stderr if stream is None else stream
    if quiet or not (stream is not None or out.isatty()):
        yield _silent
        return
    from rich.console import Console
    from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

    console = Console(file=out, force_terminal=stream is not None or None)
    with Progress(
        SpinnerColumn(),
        TextColumn(f"shadefit {command}: {{task.description}}"),
        TimeElapsedColumn(),
        console=console,
        transient=True,
    ) as bar:
        task = bar.add_task("starting", total=None)
        current = ["starting"]

        def say(message: str) -> None:
            current[0] = message
            bar.update(task, description=message)

        def done(share: float) -> None:
            bar.update(task, description=f"{current[0]} ({100 * share:.0f} %)")

        with fractions(done):
            yield say
