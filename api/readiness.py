"""Waiting for a motionhub service to be ready (used by the demo, the tests and the load test), and a service on a
free loopback port for the benchmarks and the README's pictures (``serving``)."""

from __future__ import annotations

import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import httpx

__all__ = ["wait_until_ready", "serving"]


def wait_until_ready(url: str, *, timeout_s: float = 60.0) -> bool:
    """Poll ``{url}/ready`` until it answers 200 or ``timeout_s`` passes; True when ready."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            if httpx.get(f"{url}/ready", timeout=1).status_code == 200:
                return True
        except httpx.HTTPError:
            pass
        time.sleep(0.1)
    return False


@contextmanager
def serving(home: Path, timeout_s: float = 120.0) -> Iterator[str]:
    """``motionhub serve`` on the store ``home`` at a free loopback port for the block; its URL."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    motionhub = str(Path(sys.executable).with_name("motionhub"))
    server = subprocess.Popen([motionhub, "serve", "--port", str(port), "--home", str(home)])
    url = f"http://127.0.0.1:{port}"
    try:
        if not wait_until_ready(url, timeout_s=timeout_s):
            raise RuntimeError(f"motionhub serve on {home} did not become ready within {timeout_s:.0f} s")
        yield url
    finally:
        server.terminate()
        server.wait(timeout=30)
