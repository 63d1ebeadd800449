"""The service's error answers, one place for all: what status each error gets and the body it carries.

- motionhub's own routes (``/v1/...``, ``/health``, ``/ready``): ``{"detail": "what is wrong, naming the field"}``
  (422 a mistake in the request, 413 over a limit, 404 an unknown id, 409 the store lacks what the route needs,
  415 a media type the route does not read, 503 with ``Retry-After`` when every worker is busy);
- every other path, the Hugging Face Hub's routes and unknown paths: the Hub's ``{"error": ...}`` with the
  ``X-Error-Code`` header, so that ``huggingface_hub`` raises its typed errors.

No answer carries a traceback; an error of motionhub's own code is a 500 with ``{"detail": "internal error"}``
and is logged with its traceback.
"""

from __future__ import annotations

import logging
import uuid

from fastapi import FastAPI, HTTPException, Request
from fastapi.responses import JSONResponse, Response
from pydantic import ValidationError
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.requests import ClientDisconnect

from api.work import ServiceBusy
from hub.errors import InputError, LimitExceededError, MotionhubError, NotFoundError, UnknownNameError

__all__ = ["install_error_handlers", "hub_error", "unprocessable"]

log = logging.getLogger("motionhub.api")
OWN_PREFIXES = ("/v1/", "/health", "/ready")
HUB_CODES = {400: "BadRequest", 404: "EntryNotFound", 405: "MethodNotAllowed", 416: "RangeNotSatisfiable"}


def hub_error(status: int, code: str, message: str, headers: dict | None = None) -> JSONResponse:
    """The Hub's error body ``{"error": message}`` with ``X-Error-Code`` (and ``X-Error-Message``, ``X-Request-Id``)."""
    header = message.encode("ascii", "backslashreplace").decode("ascii")  # headers are latin-1: client input may not be
    return JSONResponse(
        {"error": message},
        status_code=status,
        headers={"X-Error-Code": code, "X-Error-Message": header, "X-Request-Id": uuid.uuid4().hex, **(headers or {})},
    )


def status_of(exc: MotionhubError) -> int:
    """413 for a request over a limit, 422 for a mistake in the request (a value, a file, a name), 404 for an id that
    is not there, 409 for a store that lacks what the route needs (a checkpoint: train it first)."""
    if isinstance(exc, LimitExceededError):
        return 413
    if isinstance(exc, InputError | UnknownNameError):
        return 422
    return 404 if isinstance(exc, NotFoundError) else 409


def unprocessable(exc: ValidationError) -> HTTPException:
    """A pydantic error of a request body as FastAPI's 422 (``loc`` from ``body``); invalid JSON in one line."""
    errors = exc.errors()
    if any(e["type"] == "json_invalid" for e in errors):
        return HTTPException(422, detail=f"body: not valid JSON ({errors[0]['msg']})")
    return HTTPException(422, detail=[{"loc": ["body", *e["loc"]], "msg": e["msg"], "type": e["type"]} for e in errors])


def _own(request: Request) -> bool:
    return request.url.path.startswith(OWN_PREFIXES)


def install_error_handlers(app: FastAPI) -> None:
    @app.exception_handler(MotionhubError)
    async def motionhub_error(request: Request, exc: MotionhubError) -> JSONResponse:
        return JSONResponse({"detail": str(exc)}, status_code=status_of(exc))

    @app.exception_handler(ServiceBusy)
    async def service_busy(request: Request, exc: ServiceBusy) -> JSONResponse:
        return JSONResponse({"detail": str(exc)}, status_code=503, headers={"Retry-After": str(exc.retry_after_s)})

    @app.exception_handler(StarletteHTTPException)
    async def http_error(request: Request, exc: StarletteHTTPException) -> JSONResponse:
        if _own(request):
            return JSONResponse({"detail": exc.detail}, status_code=exc.status_code, headers=exc.headers)
        message = f"{exc.detail}: {request.method} {request.url.path}"
        return hub_error(exc.status_code, HUB_CODES.get(exc.status_code, "Error"), message, exc.headers)

    @app.exception_handler(ClientDisconnect)
    async def client_gone(request: Request, exc: ClientDisconnect) -> Response:
        log.debug("client left during %s %s", request.method, request.url.path)
        return Response(status_code=400)  # sent nowhere: the client is gone; logged as nothing worse

    @app.exception_handler(Exception)
    async def internal_error(request: Request, exc: Exception) -> JSONResponse:
        log.exception("internal error on %s %s", request.method, request.url.path)
        return JSONResponse({"detail": "internal error"}, status_code=500)
