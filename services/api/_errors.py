"""Errors as JSON bodies a person can act on: 404 unknown ids, 409 wrong state, 422 bad input.

Every error body has FastAPI's shape, a list of ``{loc, msg, type, input}`` problems:
FastAPI's own 422s, the service's errors (an ApiError), Starlette's HTTP errors (unknown
path, 405, 413 from the body limit) and config errors. A validation error's ``input``
echoes the value sent only when it is a number, a boolean or a string (its first
MAX_ECHO characters); an object or a list (a whole document) is not echoed, and neither is
pydantic's ``ctx`` (an exception raised while validating can carry anything, e.g. a JSON
error the whole text it was parsing). ``input`` is encoded to be JSON whatever it is: NaN
and ±Infinity (which Python's JSON reader accepts) come out as the strings "NaN",
"Infinity", "-Infinity", bytes as their repr. Anything else is a bug: logged with its
traceback, answered 500 without one.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from typing import Any

from fastapi import FastAPI, Request
from fastapi.encoders import jsonable_encoder
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from pydantic_core import to_json
from starlette.exceptions import HTTPException
from starlette.routing import compile_path

__all__ = ["CLOSE", "ApiError", "ConflictError", "ErrorResponse", "InvalidError", "NotFoundError",
           "install_error_handlers", "problem", "validation_problem"]

log = logging.getLogger("plumeforge.api")
MAX_ECHO = 200  # characters of a string input a validation error echoes


def problem(loc: list[str | int], msg: str, kind: str, value: Any = None) -> dict[str, Any]:
    return {"loc": loc, "msg": msg, "type": kind, "input": value}


class ErrorResponse(JSONResponse):
    """``{"detail": [problems]}``, JSON even when a problem's input is not."""

    def __init__(self, problems: list[dict[str, Any]], status_code: int,
                 headers: dict[str, str] | None = None) -> None:
        super().__init__({"detail": problems}, status_code=status_code, headers=headers)

    def render(self, content: Any) -> bytes:
        return to_json(jsonable_encoder(content, custom_encoder={bytes: repr}),
                       inf_nan_mode="strings")


class ApiError(Exception):
    """An error of the service layer with its HTTP status and problem list."""

    status = 400

    def __init__(self, msg: str, loc: list[str | int] | None = None, value: Any = None,
                 kind: str = "value_error") -> None:
        super().__init__(msg)
        self.errors = [problem(loc or [], msg, kind, value)]


class NotFoundError(ApiError):
    status = 404


class ConflictError(ApiError):
    status = 409


class InvalidError(ApiError):
    status = 422


CLOSE = {"Connection": "close"}  # with a 413: the rest of the body is not read either


def too_large(limit: int) -> dict[str, Any]:
    return problem(["body"], f"the request body is over the limit of {limit} bytes (setting "
                   "max_body_bytes, env PLUMEFORGE_MAX_BODY_BYTES)", "too_large")


HTTP_METHODS = frozenset({"get", "put", "post", "delete", "options", "head", "patch", "trace"})


def allowed_methods(request: Request) -> list[str]:
    """The methods /openapi.json lists for this request's path (every route sharing it)."""
    paths: dict[str, dict[str, Any]] = request.app.openapi()["paths"]
    return sorted({method.upper() for template, item in paths.items()
                   if compile_path(template)[0].match(request.url.path)
                   for method in item if method in HTTP_METHODS})


def _http_problem(request: Request, exc: HTTPException) -> tuple[dict[str, Any], dict[str, str]]:
    """Starlette's HTTP errors as problems; a 405's Allow lists every route of the path."""
    headers = dict(exc.headers or {})
    if exc.status_code == 405:
        headers["Allow"] = ", ".join(allowed_methods(request)) or headers.get("Allow", "")
        return problem(["method"], f"{request.method} is not allowed on {request.url.path}; "
                       f"allowed: {headers['Allow']}", "method_not_allowed",
                       request.method), headers
    if exc.status_code == 404:
        return problem(["path"], "no such path (the API is under /api, see /docs)",
                       "not_found", request.url.path), headers
    if exc.status_code == 413:
        limit = request.app.state.settings.max_body_bytes
        return too_large(limit), {**headers, **CLOSE}
    loc: list[str | int] = ["body"] if exc.status_code == 400 else []
    return problem(loc, str(exc.detail), f"http_{exc.status_code}"), headers


async def _api_error(request: Request, exc: Exception) -> ErrorResponse:
    assert isinstance(exc, ApiError)
    return ErrorResponse(exc.errors, exc.status)


def validation_problem(error: Mapping[str, Any]) -> dict[str, Any]:
    """A pydantic error as a problem: where, what is allowed, and the value sent only when
    it is a scalar (a string cut to MAX_ECHO characters); never its `ctx`."""
    value = error.get("input")
    if isinstance(value, str) and len(value) > MAX_ECHO:
        value = value[:MAX_ECHO] + "..."
    elif isinstance(value, bytes) and len(value) > MAX_ECHO:
        value = value[:MAX_ECHO] + b"..."
    elif not isinstance(value, str | int | float | bool | bytes | None):
        value = None
    return problem(list(error.get("loc", ())), str(error.get("msg", "")),
                   str(error.get("type", "value_error")), value)


async def _invalid_request(request: Request, exc: Exception) -> ErrorResponse:
    assert isinstance(exc, RequestValidationError)
    return ErrorResponse([validation_problem(e) for e in exc.errors()], 422)


async def _http_error(request: Request, exc: Exception) -> ErrorResponse:
    assert isinstance(exc, HTTPException)
    body, headers = _http_problem(request, exc)
    return ErrorResponse([body], exc.status_code, headers)


async def _unexpected(request: Request, exc: Exception) -> ErrorResponse:
    log.exception("unhandled error on %s %s", request.method, request.url.path, exc_info=exc)
    return ErrorResponse([problem([], "internal error (logged)", "internal")], 500)


def install_error_handlers(app: FastAPI) -> None:
    app.add_exception_handler(ApiError, _api_error)
    app.add_exception_handler(RequestValidationError, _invalid_request)
    app.add_exception_handler(HTTPException, _http_error)
    app.add_exception_handler(Exception, _unexpected)
