"""The run's background thread (shadefit/_background.py): a job's result comes back; a
job cancelled while it runs stops at its next progress report instead of running to
its end; a job not yet started never starts; a job's reports never reach the
terminal's hooks, the command's own do."""

from __future__ import annotations

import threading

import pytest

from shadefit._background import Background
from shadefit._progress import Cancelled, fraction, fractions

#: Units of the looping job: far more than it can finish while the test waits for it.
UNITS = 10_000_000


def _looping(started: threading.Event, done: list[int]) -> int:
    started.set()
    for unit in range(UNITS):
        done[0] = unit
        fraction(unit, UNITS)
    return UNITS


def test_a_job_returns_its_result() -> None:
    with Background() as background:
        future = background.submit(lambda: 6 * 7)
        assert future.result() == 42


def test_closing_stops_a_running_job_and_cancels_a_waiting_one() -> None:
    started, done = threading.Event(), [0]
    ran = []
    background = Background()
    running = background.submit(lambda: _looping(started, done))
    waiting = background.submit(lambda: ran.append(True))
    assert started.wait(60)
    background.close()  # returns once the running job has ended
    assert running.done() and waiting.cancelled() and not ran
    with pytest.raises(Cancelled):
        running.result()
    assert done[0] < UNITS - 1  # it ended at a report, not at its end


def test_an_error_leaving_the_block_stops_the_job() -> None:
    started, done = threading.Event(), [0]
    with pytest.raises(KeyboardInterrupt), Background() as background:
        running = background.submit(lambda: _looping(started, done))
        assert started.wait(60)
        raise KeyboardInterrupt  # Ctrl-C on the command's thread
    assert running.done() and isinstance(running.exception(), Cancelled)


def test_a_jobs_reports_stay_off_the_terminal() -> None:
    seen: list[float] = []
    with fractions(seen.append):
        fraction(1, 4)  # the command's own step
        with Background() as background:
            background.submit(lambda: [fraction(i, 8) for i in range(8)]).result()
    assert seen == [0.25]
