"""A minimal W3C WebDriver client (HTTP + JSON through urllib) for Debian's chromium and
chromium-driver: enough to open a page in headless Chromium and run a script in it."""

from __future__ import annotations

import json
import socket
import subprocess
import time
import urllib.error
import urllib.request
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

#: Seconds to wait for chromedriver to listen, and for one WebDriver command.
STARTUP_TIMEOUT_S = 20.0
COMMAND_TIMEOUT_S = 120.0


class Browser:
    """One WebDriver session."""

    def __init__(self, base: str, session: str) -> None:
        self.base = base
        self.session = session

    def command(self, method: str, path: str, body: dict[str, Any] | None = None) -> Any:
        return _call(self.base, method, f"/session/{self.session}{path}", body)

    def open(self, url: str) -> None:
        self.command("POST", "/url", {"url": url})

    def run(self, script: str) -> Any:
        """Run ``script`` (a function body; ``return`` gives the value) in the page."""
        return self.command("POST", "/execute/sync", {"script": script, "args": []})


def _call(base: str, method: str, path: str, body: dict[str, Any] | None = None) -> Any:
    data = None if body is None else json.dumps(body).encode()
    request = urllib.request.Request(
        base + path, data=data, method=method, headers={"Content-Type": "application/json"}
    )
    try:
        with urllib.request.urlopen(request, timeout=COMMAND_TIMEOUT_S) as response:
            return json.loads(response.read())["value"]
    except urllib.error.HTTPError as error:
        raise RuntimeError(f"WebDriver {method} {path}: {error.read().decode()[:2000]}") from None


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


@contextmanager
def headless_chromium(chromium: str, chromedriver: str) -> Iterator[Browser]:
    """A headless Chromium session, closed (with its driver) on exit."""
    port = _free_port()
    driver = subprocess.Popen(
        [chromedriver, f"--port={port}"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + STARTUP_TIMEOUT_S
        while True:
            try:
                _call(base, "GET", "/status")
                break
            except OSError:
                if time.monotonic() > deadline or driver.poll() is not None:
                    raise RuntimeError(f"{chromedriver} did not start on port {port}") from None
                time.sleep(0.1)
        options = {
            "binary": chromium,
            "args": ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"],
        }
        capabilities = {"alwaysMatch": {"browserName": "chrome", "goog:chromeOptions": options}}
        session = _call(base, "POST", "/session", {"capabilities": capabilities})["sessionId"]
        browser = Browser(base, session)
        try:
            yield browser
        finally:
            _call(base, "DELETE", f"/session/{session}")
    finally:
        driver.terminate()
        driver.wait(timeout=30)
