"""The request-body limit: 413 for a body over ``Settings.max_body_bytes``.

A Content-Length over the limit is refused at once: no byte of the body is read and no
route runs. A body without one (chunked) is counted as it streams in by Starlette's
RequestBodyLimitMiddleware, which stops reading at the limit; its 413 is an HTTPException
that the error handlers turn into the usual JSON body (services.api._errors). Either 413
closes the connection, so the rest of the body is not read (and dropped) either.
"""

from __future__ import annotations

from starlette.datastructures import Headers
from starlette.middleware.body_limit import RequestBodyLimitMiddleware
from starlette.types import ASGIApp, Receive, Scope, Send

from services.api._errors import CLOSE, ErrorResponse, too_large

__all__ = ["BodyLimit"]


class BodyLimit:
    """ASGI middleware: bodies of at most `max_bytes` bytes."""

    def __init__(self, app: ASGIApp, max_bytes: int) -> None:
        self.app = RequestBodyLimitMiddleware(app, max_body_size=max_bytes)
        self.max_bytes = max_bytes

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "http":
            declared = Headers(scope=scope).get("content-length", "")
            if declared.isdigit() and int(declared) > self.max_bytes:
                await ErrorResponse([too_large(self.max_bytes)], 413, CLOSE)(scope, receive, send)
                return
        await self.app(scope, receive, send)
