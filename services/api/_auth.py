"""Bearer-token guard of mutating requests, and CORS (closed unless origins are given)."""

from __future__ import annotations

import hmac
from collections.abc import Awaitable, Callable

from fastapi import FastAPI, Request, Response
from fastapi.middleware.cors import CORSMiddleware
from fastapi.responses import JSONResponse

from services.api._settings import Settings

__all__ = ["MUTATING", "install_security"]

MUTATING = frozenset({"POST", "PUT", "PATCH", "DELETE"})


def _authorised(header: str | None, token: str) -> bool:
    """Constant-time compare of ``Authorization: Bearer <token>``."""
    expected = f"Bearer {token}".encode()
    return hmac.compare_digest((header or "").encode(), expected)


def install_security(app: FastAPI, settings: Settings) -> None:
    token = settings.api_token

    @app.middleware("http")
    async def require_token(request: Request,
                            call_next: Callable[[Request], Awaitable[Response]]) -> Response:
        if token and request.method in MUTATING and not _authorised(
                request.headers.get("authorization"), token):
            return JSONResponse({"detail": [{"loc": ["header", "Authorization"],
                                             "msg": "a Bearer token is required for "
                                             f"{request.method}", "type": "unauthorized",
                                             "input": None}]},
                                status_code=401, headers={"WWW-Authenticate": "Bearer"})
        return await call_next(request)

    if settings.cors_origins:
        app.add_middleware(CORSMiddleware, allow_origins=settings.cors_origins,
                           allow_methods=["*"], allow_headers=["Authorization",
                                                               "Content-Type"])
