"""Live sessions over WebSocket, for every method that serves one (``model_zoo.registry.LiveRoute``).

One session per connection: a client frame (JSON text) is decoded, pushed into the method's session and answered
with its reply; when the push completes one of the session's frames, the reply waits for its update. The updates of
all sessions due in one pass of the worker's event loop run together right after it, one batch per method and model
(``LiveUpdates``), in the loop rather than a thread of their own, which would wait for the interpreter lock behind the
loop's messages (benchmarks/README.md, Dog Code). A frame that cannot be used gets ``{"error": ...}`` and the session
goes on; replies are encoded by orjson. The session's bounds (rate, idle time, frame size) are the service's
``Settings``.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Callable

import orjson
from fastapi import WebSocket, WebSocketDisconnect
from fastapi.concurrency import run_in_threadpool

from api.settings import Settings
from hub.errors import CheckpointError, InputError, RepoNotFoundError
from model_zoo.registry import LiveRoute, LiveSession

__all__ = ["LiveUpdates", "serve_session"]

log = logging.getLogger("motionhub.api")


class LiveUpdates:
    """The batched updates of this worker's live sessions, in its event loop."""

    def __init__(self) -> None:
        self._due: dict[tuple[Callable, object], dict[LiveSession, asyncio.Future]] = {}

    def update(self, session: LiveSession, batch: Callable[[list], None]) -> asyncio.Future:
        """A future done when ``session`` has had its update, made by ``batch`` together with the other sessions due."""
        loop = asyncio.get_running_loop()
        if not self._due:
            loop.call_soon(self._flush)
        due = self._due.setdefault((batch, session.batch_key), {})
        if session not in due:
            due[session] = loop.create_future()
        return due[session]

    def _flush(self) -> None:
        groups, self._due = self._due, {}
        for (batch, _), due in groups.items():
            try:
                batch(list(due))
            except Exception as exc:  # each waiting session gets the error rather than waiting for ever
                for future in due.values():
                    future.set_exception(exc)
                continue
            for future in due.values():
                future.set_result(None)


class _Inbox:
    """The newest frame a session has received and not yet taken; a frame that arrives while one waits replaces it
    (``coalesced`` counts them), so a flood is answered at the session's rate rather than replayed after it."""

    def __init__(self) -> None:
        self.message: dict | None = None  # the ASGI message of the newest frame
        self.coalesced = 0
        self.closed = False  # the client is gone
        self.ready = asyncio.Event()

    def put(self, message: dict) -> None:
        self.coalesced += self.message is not None
        self.message = message
        self.ready.set()

    async def take(self, timeout_s: float) -> tuple[dict | None, int]:
        """(the newest frame, frames dropped for it); None when the client is gone. TimeoutError when idle."""
        await asyncio.wait_for(self.ready.wait(), timeout_s)
        self.ready.clear()
        message, coalesced, self.message, self.coalesced = self.message, self.coalesced, None, 0
        return message, coalesced


async def _receive_into(websocket: WebSocket, inbox: _Inbox) -> None:
    """Read the client's frames as fast as they come (cheap: nothing but keeping the newest)."""
    try:
        while True:
            message = await websocket.receive()
            if message["type"] == "websocket.disconnect":
                break
            inbox.put(message)
    except (WebSocketDisconnect, RuntimeError):  # RuntimeError: the socket closed meanwhile
        pass
    finally:
        inbox.closed = True
        inbox.ready.set()


def _frame(message: dict):
    """The JSON of a text frame; an error naming what is wrong with any other frame."""
    text = message.get("text")
    if text is None:
        raise InputError("binary frames are not read: send each frame as JSON text")
    return orjson.loads(text)  # nesting beyond 1024 levels is a JSONDecodeError, not a RecursionError


async def serve_session(
    websocket: WebSocket, route: LiveRoute, require: Callable, live: LiveUpdates, settings: Settings
) -> None:
    """Run one connection of ``route``: ``require()`` gives the served checkpoint (or raises why there is none).

    Every frame that cannot be used gets ``{"error": ...}`` and the session goes on; at most ``settings.live_rate_hz``
    frames a second are taken in (newer ones replace one that waits; the reply's ``coalesced`` says how many were
    dropped); a session silent for ``settings.live_idle_s`` is closed with code 1001, and one whose update fails with
    code 1011, each with its reason."""
    await websocket.accept()
    try:
        session = route.open(await run_in_threadpool(require))  # loading a new checkpoint revision: off the event loop
    except (RepoNotFoundError, CheckpointError) as exc:
        await websocket.send_json({"error": str(exc)})
        await websocket.close(code=1011, reason="no checkpoint to serve")
        return
    inbox, interval = _Inbox(), 1.0 / settings.live_rate_hz
    reader = asyncio.create_task(_receive_into(websocket, inbox))
    loop = asyncio.get_running_loop()
    try:
        while True:
            try:
                message, coalesced = await inbox.take(settings.live_idle_s)
            except TimeoutError:
                await websocket.close(code=1001, reason=f"idle for {settings.live_idle_s:g} s")
                return
            if message is None:
                return
            taken = loop.time()
            try:
                frame = _frame(message)
                if session.push(frame):
                    await live.update(session, route.update)
                reply = session.reply(frame)
            except (orjson.JSONDecodeError, InputError, TypeError, ValueError) as exc:
                reply = {"error": str(exc)}
            if coalesced:
                reply["coalesced"] = coalesced
            await websocket.send_text(orjson.dumps(reply, option=orjson.OPT_SERIALIZE_NUMPY).decode())
            await asyncio.sleep(max(0.0, taken + interval - loop.time()))  # the session's rate: newer frames wait
    except WebSocketDisconnect:
        pass
    except Exception:
        log.exception("live session of %s failed", route.path)
        if not inbox.closed:
            await websocket.close(code=1011, reason="internal error in the session's update")
    finally:
        reader.cancel()
        session.close()
