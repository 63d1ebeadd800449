"""Running the service under uvicorn with its connection bounds (``motionhub serve``).

uvicorn bounds idle keep-alive connections (``timeout_keep_alive``) and open connections (``limit_concurrency``:
503 beyond it) but not a request that arrives slowly: its keep-alive timer stops at the first byte, so a client
sending a header byte every few seconds, or a body that never ends, holds its connection for ever.
``BoundedHttpToolsProtocol`` (uvicorn's httptools protocol) gives each request ``request_timeout_s`` from its first
byte (or from the connection's opening) to arrive whole, headers and body, and closes the connection otherwise; it
refuses headers over ``MAX_HEADER_BYTES`` with 400 (uvicorn's plain-text answer to a malformed request). Its settings come from ``MOTIONHUB_SETTINGS``, as the workers'
apps do (``api.main.create_app_from_env``).
"""

from __future__ import annotations

import asyncio
import functools
import os

from uvicorn.protocols.http.httptools_impl import HttpToolsProtocol

from api.settings import Settings

__all__ = ["BoundedHttpToolsProtocol", "serve", "uvicorn_options", "MAX_HEADER_BYTES"]

MAX_HEADER_BYTES = 64 * 1024
SHUTDOWN_GRACE_S = 5  # on a stop signal, requests and live sessions still open after this are closed


@functools.cache
def _settings() -> Settings:
    text = os.environ.get("MOTIONHUB_SETTINGS")
    return Settings.from_json(text) if text else Settings()


class BoundedHttpToolsProtocol(HttpToolsProtocol):
    """uvicorn's httptools protocol with a deadline for each request to arrive whole, and a header size limit."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._request_timeout_s = _settings().request_timeout_s
        self._deadline: asyncio.TimerHandle | None = None
        self._header_bytes = 0

    def _arm(self) -> None:
        if self._deadline is None:
            self._deadline = self.loop.call_later(self._request_timeout_s, self._expire)

    def _disarm(self) -> None:
        if self._deadline is not None:
            self._deadline.cancel()
            self._deadline = None

    def _expire(self) -> None:
        self._deadline = None
        if not self.transport.is_closing():
            self.transport.close()  # an app waiting for the rest of the body gets http.disconnect

    def connection_made(self, transport) -> None:
        super().connection_made(transport)
        self._arm()

    def connection_lost(self, exc) -> None:
        self._disarm()
        super().connection_lost(exc)

    def on_message_begin(self) -> None:
        super().on_message_begin()
        self._header_bytes = 0
        self._arm()

    def on_header(self, name: bytes, value: bytes) -> None:
        self._header_bytes += len(name) + len(value)
        if self._header_bytes > MAX_HEADER_BYTES:  # the parser stops: uvicorn answers 400 and closes
            raise ValueError(f"request headers over {MAX_HEADER_BYTES} bytes")
        super().on_header(name, value)

    def on_message_complete(self) -> None:
        self._disarm()
        super().on_message_complete()

    def handle_websocket_upgrade(self) -> None:
        self._disarm()  # the WebSocket session has its own idle timeout (api.live)
        super().handle_websocket_upgrade()


def uvicorn_options(settings: Settings) -> dict:
    """uvicorn's settings from the service's: the protocol above, the connection limit, keep-alive, WebSocket frames.

    No permessage-deflate on the live routes: compressing each ~1 KB pose reply cost the worker 70 us of the ~0.5 ms a
    frame takes it (benchmarks/README.md), for a live stream whose client is on the local network."""
    return {
        "http": "api.server:BoundedHttpToolsProtocol",
        "limit_concurrency": settings.max_connections,
        "timeout_keep_alive": settings.keep_alive_s,
        "timeout_graceful_shutdown": SHUTDOWN_GRACE_S,
        "ws_max_size": settings.live_max_frame_bytes,
        "ws_per_message_deflate": False,
        "log_level": "warning",
    }


def serve(settings: Settings, host: str, port: int, workers: int = 1) -> None:
    """Run the service until interrupted; ``workers`` > 1 starts that many processes, each building the app from
    ``MOTIONHUB_SETTINGS``."""
    import uvicorn

    os.environ["MOTIONHUB_SETTINGS"] = settings.to_json()  # for the protocol and for the workers' apps
    _settings.cache_clear()
    options = {"host": host, "port": port, **uvicorn_options(settings)}
    if workers > 1:
        uvicorn.run("api.main:create_app_from_env", factory=True, workers=workers, **options)
    else:
        from api.main import create_app

        uvicorn.run(create_app(settings), **options)
