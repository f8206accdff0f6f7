"""The figure workers' start: a SIGTERM that arrives while the spawn pool launches its
workers is held until they are all launched (a worker cut off while reading its start-up
data prints a traceback as it dies), then delivered, and the pool is stopped; and how
many there are (``SHADEFIT_FIGURE_WORKERS``, else the cores but one)."""

from __future__ import annotations

import os
import signal
from typing import Any

import pytest

from shadefit.reports import _plotting


class _Pool:
    def __init__(self, log: list[str]) -> None:
        self.log = log

    def terminate(self) -> None:
        self.log.append("terminate")

    def join(self) -> None:
        self.log.append("join")


class _Context:
    def __init__(self, log: list[str]) -> None:
        self.log = log

    def Pool(self, workers: int, initializer: Any) -> _Pool:
        os.kill(os.getpid(), signal.SIGTERM)  # arrives in the middle of the launch
        self.log.append("launched")
        return _Pool(self.log)


class _Terminated(Exception):
    pass


def test_a_sigterm_during_the_launch_waits_for_it(monkeypatch: pytest.MonkeyPatch) -> None:
    log: list[str] = []
    monkeypatch.setattr(_plotting.multiprocessing, "get_context", lambda _: _Context(log))

    def handler(signum: int, frame: object) -> None:
        log.append("handler")
        raise _Terminated

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        with pytest.raises(_Terminated):
            _plotting._start_pool(2)
        assert signal.getsignal(signal.SIGTERM) is handler  # restored
    finally:
        signal.signal(signal.SIGTERM, previous)
    assert log == ["launched", "handler", "terminate", "join"]


def test_without_a_signal_the_pool_is_returned(monkeypatch: pytest.MonkeyPatch) -> None:
    log: list[str] = []

    class Quiet(_Context):
        def Pool(self, workers: int, initializer: Any) -> _Pool:
            return _Pool(self.log)

    monkeypatch.setattr(_plotting.multiprocessing, "get_context", lambda _: Quiet(log))
    assert isinstance(_plotting._start_pool(2), _Pool) and log == []


@pytest.mark.parametrize(("text", "workers"), [("0", 0), ("3", 3), (" 4 ", 4)])
def test_the_variable_sets_the_figure_workers(
    monkeypatch: pytest.MonkeyPatch, text: str, workers: int
) -> None:
    monkeypatch.setenv("SHADEFIT_FIGURE_WORKERS", text)
    assert _plotting.figure_workers() == workers


@pytest.mark.parametrize("text", ["5", "-1", "two", "1.5"])
def test_a_bad_figure_worker_count_is_refused_by_name(
    monkeypatch: pytest.MonkeyPatch, text: str
) -> None:
    from shadefit.fresnel import UserError

    monkeypatch.setenv("SHADEFIT_FIGURE_WORKERS", text)
    with pytest.raises(UserError, match=r"SHADEFIT_FIGURE_WORKERS=.*from 0 to 4"):
        _plotting.figure_workers()


def test_without_the_variable_every_core_but_one_draws(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("SHADEFIT_FIGURE_WORKERS", raising=False)
    monkeypatch.setattr(_plotting.os, "sched_getaffinity", lambda _: {0, 1, 2})
    assert _plotting.figure_workers() == 2
    monkeypatch.setattr(_plotting.os, "sched_getaffinity", lambda _: {0})
    assert _plotting.figure_workers() == 0
    monkeypatch.setattr(_plotting.os, "sched_getaffinity", lambda _: set(range(64)))
    assert _plotting.figure_workers() == _plotting.MAX_WORKERS
