"""`plumeforge up`'s REST API and dashboard, served from a process of their own.

In the coordinator's process a request waited for the interpreter lock behind the run
loops and their commits: tiny runs commit as fast as one core lets them, and the p95
of a request was 200 to 300 ms (docs/measurements/api-load.md). In a process of its
own the API holds its own lock. It reads the store directly (SQLite in WAL mode and
PostgreSQL take readers in other processes); its writes (tags, deletions, requested
validations) and what only the coordinator does or knows (submitting and controlling
runs, campaigns, the workers' live state, the events) go over a local RPC channel
(services.coordinator's RpcServer, a Unix socket with a random key), so the
coordinator stays the store's one writer.

The process is forked before `up` starts its first thread (the coordinator, Zenoh),
so it starts in milliseconds with every module already imported, and never holds a
copy of a lock another thread had taken. It ends when `up` asks it to, and at once
when `up` is gone (its end of a pipe reads end-of-file): nothing in it needs saving,
since every write is a committed transaction and a requested validation is stored
before it runs (it starts again with the next `up`).
"""

from __future__ import annotations

import contextlib
import gc
import logging
import multiprocessing
import os
import signal
import threading
from multiprocessing.connection import Connection

from services.api import STREAMED_KINDS, ApiServer, Settings, create_app
from services.campaigns import RemoteCampaigns
from services.coordinator import RemoteCoordinator, RpcAddress, RpcClient
from services.store import open_store

__all__ = ["ApiProcess"]

log = logging.getLogger("plumeforge.api")


class ApiProcess:
    """The API's process over store `db`, reaching the coordinator at `address`; forked
    now (call it before starting any thread), serving from :meth:`listening` on."""

    def __init__(self, db: str, address: RpcAddress, settings: Settings,
                 log_level: str = "warning") -> None:
        if threading.active_count() > 1:
            log.warning("forking the API's process with %d threads running",
                        threading.active_count())
        ctx = multiprocessing.get_context("fork")
        self._conn, child = ctx.Pipe()
        # daemon: however `up` exits (an error before it serves included), multiprocessing
        # ends this process instead of waiting for it
        self.process = ctx.Process(target=_serve, name="plumeforge-api", daemon=True,
                                   args=(child, self._conn, db, address, settings, log_level))
        self.process.start()
        child.close()

    def listening(self, timeout_s: float = 120.0) -> int:
        """Start serving (the store is made and the coordinator answers by now) and return
        the port the API listens on, once it does; RuntimeError if it cannot start."""
        with contextlib.suppress(OSError):
            self._conn.send("serve")
        if not self._conn.poll(timeout_s):
            raise RuntimeError(f"the API's process did not start within {timeout_s:.0f} s")
        try:
            kind, value = self._conn.recv()
        except EOFError:
            self.process.join(5)
            raise RuntimeError(f"the API's process ended (exit code {self.process.exitcode})"
                               ) from None
        if kind == "error":
            raise RuntimeError(value)
        return int(value)

    def stop(self, timeout_s: float = 15.0) -> None:
        """End the event streams and requests in hand, then the process."""
        with contextlib.suppress(OSError):
            self._conn.send("stop")
        self.process.join(timeout_s)
        if self.process.is_alive():
            self.process.kill()
            self.process.join(5)
        self._conn.close()


def _serve(conn: Connection, parent_end: Connection, db: str, address: RpcAddress,
           settings: Settings, log_level: str) -> None:
    """The API's process: serve until `up` says stop, or is gone."""
    parent_end.close()  # else the pipe would never read end-of-file when `up` dies
    # What the fork brought (every imported module) is never garbage: kept out of the
    # collector, as the coordinator does (Coordinator.start), so no full collection walks
    # it, and its pages stay shared with `up`'s.
    gc.freeze()
    gc.set_threshold(50_000, 50, 100)
    # Ctrl-C reaches the terminal's whole process group; `up` then stops this process
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:  # `up` says when: it opens (and migrates) the store first, or fails to
        if conn.recv() != "serve":
            return
    except (EOFError, OSError):
        os._exit(0)
    try:
        store = open_store(db)
        rpc = RpcClient(address)
        coordinator = RemoteCoordinator(rpc, store, STREAMED_KINDS)
        server = ApiServer(create_app(settings, coordinator,
                                      RemoteCampaigns(rpc, coordinator.store)),
                           settings.host, settings.port, log_level)
        server.start()
    except Exception as err:
        conn.send(("error", str(err)))
        return
    conn.send(("listening", server.port))
    try:
        conn.recv()  # "stop"
    except (EOFError, OSError):  # `up` is gone: leave now, nothing here to save
        os._exit(0)
    server.stop()
    store.close()
