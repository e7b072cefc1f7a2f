"""uvicorn in a thread (of the API's own process under ``plumeforge up``), stopped cleanly."""

from __future__ import annotations

import threading
import time

import uvicorn
from fastapi import FastAPI

__all__ = ["ApiServer"]


class ApiServer:
    """Serve `app` on (host, port) from a daemon thread; :meth:`stop` waits for it."""

    def __init__(self, app: FastAPI, host: str, port: int, log_level: str = "warning") -> None:
        config = uvicorn.Config(app, host=host, port=port, log_level=log_level.lower(),
                                timeout_graceful_shutdown=2, lifespan="on")
        self.app = app
        self.server = uvicorn.Server(config)
        self.thread = threading.Thread(target=self.server.run, name="api", daemon=True)

    def start(self, timeout_s: float = 30.0) -> None:
        """Start and wait until the socket listens (RuntimeError if it cannot bind)."""
        self.thread.start()
        end = time.monotonic() + timeout_s
        while not self.server.started:
            if not self.thread.is_alive() or time.monotonic() > end:
                raise RuntimeError(f"the API could not start on {self.server.config.host}:"
                                   f"{self.server.config.port} (port in use?)")
            time.sleep(0.05)

    @property
    def port(self) -> int:
        """The bound port (the real one when asked for port 0)."""
        for server in self.server.servers:
            for sock in server.sockets:
                return int(sock.getsockname()[1])
        return int(self.server.config.port)

    def stop(self) -> None:
        """End open event streams, then let uvicorn finish requests and close."""
        events = getattr(self.app.state, "events", None)
        if events is not None:
            events.close()
        self.server.should_exit = True
        self.thread.join(timeout=10)
