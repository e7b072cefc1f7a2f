"""Bearer-token guard of mutating requests, and CORS (closed unless origins are given)."""

from __future__ import annotations

import hmac

from fastapi import FastAPI
from fastapi.middleware.cors import CORSMiddleware
from fastapi.security.utils import get_authorization_scheme_param
from starlette.datastructures import Headers
from starlette.types import ASGIApp, Receive, Scope, Send

from services.api._errors import ErrorResponse, problem
from services.api._settings import Settings

__all__ = ["MUTATING", "install_security"]

MUTATING = frozenset({"POST", "PUT", "PATCH", "DELETE"})


def _authorised(header: str | None, token: str) -> bool:
    """``Authorization: Bearer <token>``: the scheme in any case (RFC 7235), the token
    compared in constant time."""
    scheme, credentials = get_authorization_scheme_param(header)
    return scheme.lower() == "bearer" and hmac.compare_digest(credentials.encode(),
                                                             token.encode())


class RequireToken:
    """ASGI middleware: 401 for a mutating request without the token (reads stay open)."""

    def __init__(self, app: ASGIApp, token: str) -> None:
        self.app, self.token = app, token

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "http" and scope["method"] in MUTATING and not _authorised(
                Headers(scope=scope).get("authorization"), self.token):
            refused = ErrorResponse([problem(["header", "Authorization"], "a Bearer token is "
                                             f"required for {scope['method']}", "unauthorized")],
                                    401, headers={"WWW-Authenticate": "Bearer"})
            await refused(scope, receive, send)
            return
        await self.app(scope, receive, send)


def install_security(app: FastAPI, settings: Settings) -> None:
    if settings.api_token:
        app.add_middleware(RequireToken, token=settings.api_token)
    if settings.cors_origins:
        app.add_middleware(CORSMiddleware, allow_origins=settings.cors_origins,
                           allow_methods=["*"], allow_headers=["Authorization",
                                                               "Content-Type"])
