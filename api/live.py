"""Live sessions over WebSocket, for every method that serves one (``model_zoo.registry.LiveRoute``).

One session per connection: a client frame (JSON text) is decoded, pushed into the method's session and answered
with its reply; when the push completes one of the session's frames, the reply waits for its update. The updates of
all sessions due in one pass of the worker's event loop run together right after it, one batch per method and model
(``LiveUpdates``), in the loop rather than a thread of their own, which would wait for the interpreter lock behind the
loop's messages (benchmarks/README.md, Dog Code). A frame that cannot be used gets ``{"error": ...}`` and the session
goes on; replies are encoded by orjson.
"""

from __future__ import annotations

import asyncio
import json
from collections.abc import Callable

import orjson
from fastapi import WebSocket, WebSocketDisconnect
from fastapi.concurrency import run_in_threadpool

from hub.errors import CheckpointError, InputError, RepoNotFoundError
from model_zoo.registry import LiveRoute, LiveSession

__all__ = ["LiveUpdates", "serve_session"]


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


async def serve_session(websocket: WebSocket, route: LiveRoute, require: Callable, live: LiveUpdates) -> None:
    """Run one connection of ``route``: ``require()`` gives the served checkpoint (or raises why there is none)."""
    await websocket.accept()
    try:
        session = route.open(await run_in_threadpool(require))  # loading a new checkpoint revision: off the event loop
    except (RepoNotFoundError, CheckpointError) as exc:
        await websocket.send_json({"error": str(exc)})
        await websocket.close(code=1011)
        return
    try:
        while True:
            text = await websocket.receive_text()
            try:
                message = json.loads(text)
                if session.push(message):
                    await live.update(session, route.update)
                reply = session.reply(message)
            except (json.JSONDecodeError, InputError, TypeError, ValueError) as exc:
                await websocket.send_json({"error": str(exc)})
                continue
            await websocket.send_text(orjson.dumps(reply, option=orjson.OPT_SERIALIZE_NUMPY).decode())
            await asyncio.sleep(0)
    except WebSocketDisconnect:
        pass
    finally:
        session.close()
