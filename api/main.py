"""The motionhub service: ``create_app(settings)`` mounts the routers and the error handlers.

    motionhub serve --host 127.0.0.1 --port 8000 --home ~/.cache/motionhub

Routes: the Hugging Face read API (``api/routes/hf_compat.py``), the catalogue, scoring, health, and the routes of
each registered method that serves (``api/routes/methods.py``, from ``model_zoo.registry``).
A client's mistake never gets a 5xx: motionhub's own errors become 4xx with the field and the reason
(``api.errors``), bodies above ``max_body_bytes`` get 413 before they are read, and CPU-heavy work runs in a bounded
pool (``api.work``: 503 with ``Retry-After`` when it is full). ``motionhub serve`` adds the connection limits and
timeouts (``api.server``).
"""

from __future__ import annotations

import asyncio
import gc
import sys
from contextlib import asynccontextmanager

from fastapi import FastAPI, Request
from fastapi.responses import JSONResponse

from api.errors import install_error_handlers
from api.live import LiveUpdates
from api.pages import routes as pages
from api.repos import RepoIndex
from api.routes import catalogue, hf_compat, robots, scoring
from api.routes.methods import methods_router
from api.schemas import Health, Ready
from api.served import ServedModels
from api.settings import Settings
from api.work import WorkPool
from eval.scoring import Scorer
from hub.store import HubStore

__all__ = ["create_app", "create_app_from_env"]

SWITCH_INTERVAL_S = 0.001


def create_app(settings: Settings | None = None) -> FastAPI:
    settings = settings or Settings()
    store = HubStore(settings.home)

    @asynccontextmanager
    async def lifespan(app: FastAPI):
        from threadpoolctl import threadpool_limits

        # Requests run in parallel threads; one BLAS thread each keeps them from oversubscribing the cores.
        app.state.blas_limit = threadpool_limits(1)
        import torch

        torch.set_num_threads(1)  # the same for torch's own pool (the methods' live updates included)
        # A work thread in Python code hands the interpreter lock to the event loop after 1 ms rather than 5: /health
        # and the live sessions' updates wait less behind scoring and mapping (benchmarks/README.md, the crowd run).
        sys.setswitchinterval(SWITCH_INTERVAL_S)
        index.refresh()
        app.state.scorer = Scorer(
            store,
            limits=settings.limits,
            max_reports=settings.max_reports,
            max_report_bytes=settings.max_report_bytes,
        ).load()
        models.load()
        # What start-up loaded (torch, the models, the index: some 240k objects) is kept out of the cyclic garbage
        # collector: a full collection over it took 60-200 ms here, a pause in whatever request or 20 Hz update it hit.
        gc.freeze()
        app.state.ready = True
        yield
        app.state.scorer.reports.close()

    app = FastAPI(
        title="motionhub",
        version="0.1.0",
        lifespan=lifespan,
        description="Cross-morphology motion hub: Hugging Face-compatible downloads of datasets and models, catalogue, "
        "scoring, and the routes of each method.\n\n" + settings.describe(),
    )
    index = RepoIndex(store)
    models = ServedModels(index)  # the methods' routes are mounted from their registrations below
    app.state.settings, app.state.ready = settings, False
    app.state.index, app.state.models, app.state.live = index, models, LiveUpdates()
    app.state.work = WorkPool(settings.work_threads, settings.work_queue)

    app.add_middleware(BodyLimit, max_bytes=settings.max_body_bytes)
    app.add_middleware(AnswerAtShutdown)  # outermost: it sees what every layer below left unanswered
    install_error_handlers(app)

    @app.get("/health", response_model=Health, tags=["health"])
    def read_health() -> Health:
        """Liveness."""
        return Health(status="ok")

    @app.get(
        "/ready", response_model=Ready, tags=["health"], responses={503: {"description": "the store is not loaded yet"}}
    )
    def read_ready(request: Request):
        """Ready once the store is indexed and the scorer loaded."""
        if not request.app.state.ready:
            return JSONResponse({"detail": "loading the hub store"}, status_code=503)
        index, scorer = request.app.state.index, request.app.state.scorer
        return Ready(
            ready=True,
            datasets=len(index.of_kind("datasets")),
            models=len(index.of_kind("models")),
            metrics=scorer.available,
        )

    app.include_router(catalogue.router)
    app.include_router(scoring.router)
    app.include_router(robots.router)
    app.include_router(methods_router(models))
    app.include_router(hf_compat.router)
    app.include_router(pages.router)
    return app


class _BodyTooLarge(Exception):
    pass


class AnswerAtShutdown:
    """A request still waiting or running when the service stops (uvicorn cancels it after the shutdown grace) is
    answered 503 with ``Retry-After``, not uvicorn's 500 and a CancelledError traceback: the client did nothing wrong
    and may retry on another worker or after the restart. A plain ASGI middleware, as ``BodyLimit``."""

    def __init__(self, app) -> None:
        self.app = app

    async def __call__(self, scope, receive, send) -> None:
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        started = False

        async def tracked_send(message) -> None:
            nonlocal started
            started = started or message["type"] == "http.response.start"
            await send(message)

        try:
            await self.app(scope, receive, tracked_send)
        except asyncio.CancelledError:
            if started:
                raise
            body = b'{"detail":"the service is shutting down; retry"}'
            headers = [(b"content-type", b"application/json"), (b"retry-after", b"1"),
                       (b"content-length", str(len(body)).encode()), (b"connection", b"close")]  # fmt: skip
            await send({"type": "http.response.start", "status": 503, "headers": headers})
            await send({"type": "http.response.body", "body": body})


class BodyLimit:
    """413 for a request body over ``max_bytes``: from its Content-Length, or counted as a chunked body arrives.

    A plain ASGI middleware (not ``BaseHTTPMiddleware``, whose per-request task and stream cost a
    millisecond or more per call)."""

    def __init__(self, app, max_bytes: int) -> None:
        self.app, self.max_bytes = app, max_bytes

    async def __call__(self, scope, receive, send) -> None:
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        length = dict(scope["headers"]).get(b"content-length")
        if length is not None and (not length.isdigit() or int(length) > self.max_bytes):
            return await self._refuse(send)
        received, started = 0, False

        async def counted_receive():
            nonlocal received
            message = await receive()
            received += len(message.get("body", b""))
            if received > self.max_bytes:
                raise _BodyTooLarge
            return message

        async def tracked_send(message) -> None:
            nonlocal started
            started = started or message["type"] == "http.response.start"
            await send(message)

        try:
            await self.app(scope, counted_receive, tracked_send)
        except _BodyTooLarge:
            if not started:
                await self._refuse(send)

    async def _refuse(self, send) -> None:
        await JSONResponse({"detail": f"request body over the limit of {self.max_bytes} bytes"}, status_code=413)(
            {"type": "http"}, None, send
        )


def create_app_from_env() -> FastAPI:
    """The app for ``uvicorn --factory`` with several workers: the settings ``motionhub serve`` put in
    ``MOTIONHUB_SETTINGS`` (JSON), else the defaults with the store of ``MOTIONHUB_HOME``."""
    import os

    text = os.environ.get("MOTIONHUB_SETTINGS")
    return create_app(Settings.from_json(text) if text else Settings(home=os.environ.get("MOTIONHUB_HOME") or None))
