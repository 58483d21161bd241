"""Every 4xx (and the rare 5xx) answers a JSON body ``{"detail": "<one line>"}``.

Validation errors keep FastAPI's list under ``errors`` with a one-line ``detail`` on top;
a UserError raised anywhere below a route becomes a 422 with its message.
"""

from __future__ import annotations

import logging

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from sqlalchemy.exc import DataError
from starlette.exceptions import HTTPException as StarletteHTTPException

from accmocap.api.log_redact import redact
from accmocap.errors import UserError

log = logging.getLogger("accmocap.api")


class ApiError(Exception):
    """An HTTP error with a message for a person and optional headers."""

    def __init__(self, status_code: int, detail: str, headers: dict[str, str] | None = None):
        super().__init__(detail)
        self.status_code = status_code
        self.detail = detail
        self.headers = headers or {}


def _json(status: int, body: dict, headers: dict[str, str] | None = None) -> JSONResponse:
    return JSONResponse(body, status_code=status, headers=headers)


def _validation_line(errors: list) -> str:
    if not errors:
        return "the request is not valid"
    first = errors[0]
    where = ".".join(str(p) for p in first.get("loc", ()) if p not in ("body",)) or "request"
    return f"{where}: {first.get('msg', 'not valid')}"


def install(app: FastAPI) -> None:
    @app.exception_handler(ApiError)
    async def _api_error(_req: Request, exc: ApiError):
        return _json(exc.status_code, {"detail": exc.detail}, exc.headers)

    @app.exception_handler(UserError)
    async def _user_error(_req: Request, exc: UserError):
        return _json(422, {"detail": str(exc)})

    @app.exception_handler(StarletteHTTPException)
    async def _http_error(_req: Request, exc: StarletteHTTPException):
        detail = exc.detail if isinstance(exc.detail, str) else str(exc.detail)
        return _json(exc.status_code, {"detail": detail}, getattr(exc, "headers", None))

    @app.exception_handler(RequestValidationError)
    async def _validation_error(_req: Request, exc: RequestValidationError):
        errors = [{k: v for k, v in e.items() if k in ("loc", "msg", "type")} for e in exc.errors()]
        return _json(422, {"detail": _validation_line(errors), "errors": errors})

    @app.exception_handler(DataError)
    async def _data_error(req: Request, exc: DataError):
        # the last line of defence (inputs are validated first): a value the database refuses
        log.warning(
            "database refused a value on %s %s: %s", req.method, redact(req.url.path), exc.orig
        )
        return _json(
            422,
            {
                "detail": "the request holds a value the database cannot store "
                "(a NUL character, or a number out of range)"
            },
        )

    @app.exception_handler(Exception)
    async def _unexpected(req: Request, exc: Exception):
        log.exception("unexpected error on %s %s", req.method, redact(req.url.path))
        return _json(500, {"detail": "the server failed unexpectedly: please report it"})
