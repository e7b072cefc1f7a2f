"""The Host check: a request is answered only for the host names the API serves.

A page on another site can make a browser send requests to 127.0.0.1 under a name that
site controls (DNS rebinding); the Host header then carries that name. So every request
whose Host is not one of ``Settings.hosts`` gets a 400 before anything else runs: by default
the address `up --host` binds (and localhost, 127.0.0.1 and ::1 when it is loopback), any
name when it binds 0.0.0.0 or ::, or what ``--allowed-hosts`` / PLUMEFORGE_ALLOWED_HOSTS
lists. The same check as starlette's TrustedHostMiddleware, with the API's JSON error body.
"""

from __future__ import annotations

from starlette.datastructures import Headers
from starlette.types import ASGIApp, Receive, Scope, Send

from services.api._errors import ErrorResponse, problem

__all__ = ["AllowedHosts", "host_of"]


def host_of(header: str) -> str:
    """The host name of a Host header, without its port (``[::1]:8000`` → ``::1``)."""
    header = header.strip().lower()
    if header.startswith("["):
        return header[1:header.find("]")] if "]" in header else header
    if header.count(":") == 1:
        return header.split(":")[0]
    return header


class AllowedHosts:
    """ASGI middleware: 400 for a request whose Host is not allowed (the API has no
    WebSocket route)."""

    def __init__(self, app: ASGIApp, hosts: list[str]) -> None:
        self.app = app
        self.any = "*" in hosts
        self.exact = {h for h in hosts if not h.startswith("*")}
        self.suffixes = tuple(h[1:] for h in hosts if h.startswith("*."))
        self.hosts = hosts

    def allowed(self, host: str) -> bool:
        return self.any or host in self.exact or (bool(self.suffixes)
                                                  and host.endswith(self.suffixes))

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "http":
            header = Headers(scope=scope).get("host", "")
            if not self.allowed(host_of(header)):
                refused = ErrorResponse([problem(
                    ["header", "Host"], f"this API does not serve the host {header[:100]!r}; "
                    f"allowed: {', '.join(self.hosts)} (setting allowed_hosts, env "
                    "PLUMEFORGE_ALLOWED_HOSTS, `plumeforge up --allowed-hosts`)",
                    "invalid_host", header[:100])], 400)
                await refused(scope, receive, send)
                return
        await self.app(scope, receive, send)
