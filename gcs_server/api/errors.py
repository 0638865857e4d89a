"""One JSON error shape for every failure: ``{"detail": "<message>", ...}``, never an HTML page."""

from __future__ import annotations

from typing import Any

import structlog
from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from sqlalchemy.exc import IntegrityError
from starlette.exceptions import HTTPException

from ..errors import DomainError, TooManyRequests

log = structlog.get_logger(__name__)


def _location(loc: tuple[Any, ...]) -> str:
    return ".".join(str(part) for part in loc)


async def _domain_error(_request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, DomainError)
    headers = {"Retry-After": str(exc.retry_after_s)} if isinstance(exc, TooManyRequests) else None
    return JSONResponse(
        {"detail": exc.message, **exc.detail}, status_code=exc.status_code, headers=headers
    )


async def _validation_error(_request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, RequestValidationError)
    errors = [
        {"loc": [str(part) for part in error["loc"]], "msg": error["msg"], "type": error["type"]}
        for error in exc.errors()
    ]
    first = errors[0] if errors else {"loc": [], "msg": "invalid request"}
    summary = (
        f"{_location(tuple(first['loc']))}: {first['msg']}" if first["loc"] else str(first["msg"])
    )
    if len(errors) > 1:
        summary += f" (and {len(errors) - 1} more)"
    return JSONResponse({"detail": summary, "errors": errors}, status_code=422)


async def _http_error(_request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, HTTPException)
    return JSONResponse({"detail": exc.detail}, status_code=exc.status_code, headers=exc.headers)


async def _integrity_error(request: Request, exc: Exception) -> JSONResponse:
    # Services check uniqueness and references first; this only catches a lost race.
    log.warning(
        "request.integrity_error", path=request.url.path, error=str(exc.__cause__ or exc)[:300]
    )
    return JSONResponse(
        {"detail": "the change conflicts with data stored meanwhile; reload and retry"},
        status_code=409,
    )


async def _unexpected(request: Request, exc: Exception) -> JSONResponse:
    log.exception("request.failed", path=request.url.path, method=request.method)
    return JSONResponse(
        {"detail": "internal error; the server log has the details"}, status_code=500
    )


def install_error_handlers(app: FastAPI) -> None:
    app.add_exception_handler(DomainError, _domain_error)
    app.add_exception_handler(RequestValidationError, _validation_error)
    app.add_exception_handler(HTTPException, _http_error)
    app.add_exception_handler(IntegrityError, _integrity_error)
    app.add_exception_handler(Exception, _unexpected)
