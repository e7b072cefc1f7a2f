"""Errors as JSON bodies a person can act on: 404 unknown ids, 409 wrong state, 422 bad input.

FastAPI's own 422 lists ``{loc, msg, type, input}`` per problem; config errors
(pydantic ValidationError of an ExperimentConfig, ConfigError, a controller
that does not parse) are given the same shape, so a client reads one format.
Anything else is a bug: logged with its traceback, answered 500 without one.
"""

from __future__ import annotations

import logging
from typing import Any

from fastapi import FastAPI, Request
from fastapi.encoders import jsonable_encoder
from fastapi.responses import JSONResponse
from pydantic import ValidationError

__all__ = ["ApiError", "ConflictError", "InvalidError", "NotFoundError", "install_error_handlers"]

log = logging.getLogger("plumeforge.api")


class ApiError(Exception):
    """An error of the service layer with its HTTP status and problem list."""

    status = 400

    def __init__(self, msg: str, loc: list[str | int] | None = None, value: Any = None,
                 kind: str = "value_error") -> None:
        super().__init__(msg)
        self.errors = [{"loc": loc or [], "msg": msg, "type": kind, "input": value}]


class NotFoundError(ApiError):
    status = 404


class ConflictError(ApiError):
    status = 409


class InvalidError(ApiError):
    status = 422

    @classmethod
    def of_validation(cls, err: ValidationError, prefix: list[str | int]) -> InvalidError:
        out = cls("invalid input")
        out.errors = [{"loc": [*prefix, *e["loc"]], "msg": e["msg"], "type": e["type"],
                       "input": e.get("input")} for e in err.errors()]
        return out


def _body(errors: list[dict[str, Any]]) -> dict[str, Any]:
    return {"detail": jsonable_encoder(errors, custom_encoder={bytes: repr})}


async def _api_error(request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, ApiError)
    return JSONResponse(_body(exc.errors), status_code=exc.status)


async def _unexpected(request: Request, exc: Exception) -> JSONResponse:
    log.exception("unhandled error on %s %s", request.method, request.url.path, exc_info=exc)
    return JSONResponse({"detail": [{"loc": [], "msg": "internal error (logged)",
                                     "type": "internal", "input": None}]}, status_code=500)


def install_error_handlers(app: FastAPI) -> None:
    app.add_exception_handler(ApiError, _api_error)
    app.add_exception_handler(Exception, _unexpected)
