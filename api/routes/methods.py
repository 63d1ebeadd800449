"""The routes of every method that serves something, mounted from its registration (``model_zoo.registry``).

For each ``HttpRoute``: ``POST path``; the body is read here (bounded by the service's body limit), the method's
handler runs in the service's worker pool (``api.work``), its ``hub.errors`` become 4xx (``api.errors``). For each ``LiveRoute``: a WebSocket
route run by ``api.live``. A new method needs no edit here.
"""

from __future__ import annotations

from fastapi import APIRouter, HTTPException, Request, Response, WebSocket
from fastapi.concurrency import run_in_threadpool
from pydantic import ValidationError

from api.errors import unprocessable
from api.live import serve_session
from api.schemas import errors
from api.served import ServedModels
from hub.input_checks import Limits, count_numbers
from model_zoo.registry import HttpRoute, LiveRoute

__all__ = ["methods_router"]


def _handle(route: HttpRoute, served, body: bytes, media: str, limits: Limits) -> Response:
    """``route.handle`` in a work thread, after the body's numbers are counted (a text body: JSON, BVH), its answer
    serialized there too (pydantic-core, one call): FastAPI would encode a returned model in the event loop, 10 ms
    and more for a mapped motion, a pause for every other client and live session of the worker."""
    if not media.endswith(("parquet", "octet-stream")):
        limits.check_values(count_numbers(body, media))
    try:
        answer = route.handle(served, body, media, limits)
    except ValidationError as exc:
        raise unprocessable(exc) from None
    return Response(answer.model_dump_json(), media_type="application/json")


def _http_endpoint(name: str, route: HttpRoute):
    async def endpoint(request: Request):
        app = request.app
        served = await run_in_threadpool(app.state.models.require, name)  # a new revision loads off the loop
        body = await request.body()
        media = request.headers.get("content-type", "application/json").split(";")[0].strip().lower()
        if media not in route.media_types:
            raise HTTPException(415, detail=f"content-type {media!r}: this route reads {', '.join(route.media_types)}")
        return await app.state.work.run(_handle, route, served, body, media, app.state.settings.limits)

    endpoint.__doc__ = route.summary
    return endpoint


def _live_endpoint(name: str, route: LiveRoute):
    async def endpoint(websocket: WebSocket) -> None:
        app = websocket.app
        await serve_session(
            websocket, route, lambda: app.state.models.require(name), app.state.live, app.state.settings
        )

    endpoint.__doc__ = route.summary
    return endpoint


def methods_router(models: ServedModels) -> APIRouter:
    """A router with the HTTP and WebSocket routes of every served method."""
    router = APIRouter()
    for name, (m, service) in models.methods.items():
        for route in service.http:
            router.add_api_route(
                route.path,
                _http_endpoint(name, route),
                methods=["POST"],
                response_model=route.response_model,
                summary=route.summary.split(". ")[0].rstrip("."),
                description=route.summary,
                openapi_extra={"requestBody": route.request_body},
                responses=errors(409, 413, 415, 422, 503),
                tags=[m.name],
                name=f"{m.name}:{route.path}",
            )
        for route in service.live:
            router.add_api_websocket_route(route.path, _live_endpoint(name, route), name=f"{m.name}:{route.path}")
    return router
