"""Waiting for a motionhub service to be ready (used by the demo, the tests and the load test)."""

from __future__ import annotations

import time

import httpx

__all__ = ["wait_until_ready"]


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
