"""`plumeforge up`'s REST API and dashboard, served from a process of their own, which
`up` starts again when it dies.

In the coordinator's process a request waited for the interpreter lock behind the run
loops and their commits: tiny runs commit as fast as one core lets them, and the p95
of a request was 200 to 300 ms (docs/measurements/api-load.md). In a process of its
own the API holds its own lock. It reads the store directly (SQLite in WAL mode and
PostgreSQL take readers in other processes); its writes (tags, deletions, requested
validations) and what only the coordinator does or knows (submitting and controlling
runs, campaigns, the workers' live state, the events) go over a local RPC channel
(services.coordinator's RpcServer, a Unix socket with a random key), so the
coordinator stays the store's one writer.

The process comes from a fork server (multiprocessing's "forkserver"): a process
started from a fresh interpreter when `up` starts, which imports this module (the API's
every module) once and then forks each API process on request. A fork of `up` itself
would be unsafe once its threads run (the child would hold a copy of every lock another
thread had taken), and a fresh interpreter for each start takes seconds to import the
API; a fork of the single-threaded fork server is both safe and ready in milliseconds,
first start and restarts alike. :meth:`ApiProcess.check`, called by `up` twice a second,
sees a dead process (its end of the pipe reads end-of-file) and starts another on the
same address after a back-off (:class:`plumeforge._supervise.RestartPolicy`); it says
when it gives up. A process ends when `up` asks it to, and at once when `up` is gone:
nothing in it needs saving, since every write is a committed transaction and a requested
validation is stored before it runs (it starts again with the next `up`).
"""

from __future__ import annotations

import contextlib
import gc
import logging
import multiprocessing
import os
import signal
import time
from multiprocessing import forkserver
from multiprocessing.connection import Connection
from typing import Any

from plumeforge._supervise import RestartPolicy, exit_status
from services.api import STREAMED_KINDS, ApiServer, Settings, create_app
from services.campaigns import RemoteCampaigns
from services.coordinator import RemoteCoordinator, RpcAddress, RpcClient
from services.store import open_store

__all__ = ["ApiProcess"]

log = logging.getLogger("plumeforge.api")

_LOG_FORMAT = "%(asctime)s %(name)s %(levelname)s %(message)s"  # as `up`'s own lines
_RESTART_TIMEOUT_S = 60.0  # for a restarted process to serve (the modules are imported)


class ApiProcess:
    """The API's process over store `db`, reaching the coordinator at `address`.

    Made early (before `up` lowers its priority: the fork server and every API process
    keep the normal one), it starts the fork server, whose imports then overlap `up`'s
    own start; :meth:`listening` starts the first API process, :meth:`check` the next
    ones, :meth:`stop` ends it.
    """

    def __init__(self, db: str, address: RpcAddress, settings: Settings,
                 log_level: str = "warning", policy: RestartPolicy | None = None) -> None:
        self._ctx = multiprocessing.get_context("forkserver")
        self._ctx.set_forkserver_preload([__name__])
        forkserver.ensure_running()  # no wait: it imports while `up` opens its store
        self.db, self.address, self.settings, self.log_level = db, address, settings, log_level
        self.policy = policy or RestartPolicy()
        self.process: Any = None  # the current one (a forkserver multiprocessing.Process)
        self._conn: Connection | None = None  # its pipe; end-of-file once it is gone
        self._started = 0.0  # monotonic time it began serving
        self._next_start: float | None = None  # after a death: when to start another
        self._ended = ""  # how the last one ended, for the log line of the next start
        self._delay = 0.0  # the back-off before that start

    def listening(self, timeout_s: float = 120.0) -> int:
        """Start serving (the store is made and the coordinator answers by now) and return
        the port the API listens on, once it does; RuntimeError if it cannot start."""
        port = self._start(timeout_s)
        # every later process on the same address (the port chosen, for --port 0)
        self.settings = self.settings.model_copy(update={"port": port})
        return port

    def _start(self, timeout_s: float) -> int:
        """A new API process, once it serves; RuntimeError (and no process) if it does not."""
        conn, child = self._ctx.Pipe()
        process = self._ctx.Process(target=_serve, name="plumeforge-api", daemon=True,
                                    args=(child, self.db, self.address, self.settings,
                                          self.log_level))
        process.start()
        child.close()
        try:
            if not conn.poll(timeout_s):
                raise RuntimeError(f"the API's process did not start within {timeout_s:.0f} s")
            try:
                kind, value = conn.recv()
            except EOFError:
                process.join(5)
                raise RuntimeError(f"the API's process ended before serving "
                                   f"({exit_status(process.exitcode)})") from None
            if kind == "error":
                raise RuntimeError(value)
        except BaseException:
            _end(process, conn, 5.0)
            raise
        self.process, self._conn, self._started = process, conn, time.monotonic()
        return int(value)

    def check(self) -> str | None:
        """Supervise the process (call it often: `up` does every 0.5 s): notice that it is
        gone, start another once the back-off is over. None, or why `up` must give up."""
        now = time.monotonic()
        if self._conn is not None:
            if not self._conn.poll(0):
                return None  # serving: the process sends nothing after its first word
            served = now - self._started
            with contextlib.suppress(EOFError, OSError):
                self._conn.recv()  # end-of-file, or a stray word: either way it is over
            _end(self.process, self._conn, 2.0)
            self._conn = None
            self._ended = (f"the API's process (pid {self.process.pid}) died "
                           f"({exit_status(self.process.exitcode)}) after {served:.1f} s")
            return self._failed(served, now)
        if self._next_start is None or now < self._next_start:
            return None
        # logged now, not when it died: a signal that stops `up` (SIGTERM to its process
        # group) may end this process a moment before `up`, which then restarts nothing
        log.warning("%s; starting another (back-off %g s)", self._ended, self._delay)
        try:
            port = self._start(_RESTART_TIMEOUT_S)
        except RuntimeError as err:
            self._ended = f"the new API process did not serve: {err}"
            return self._failed(0.0, time.monotonic())
        self._next_start = None
        log.warning("the API's process is back: pid %d serving on %s:%d", self.process.pid,
                    self.settings.host, port)
        return None

    def _failed(self, served_s: float, now: float) -> str | None:
        delay = self.policy.failed(served_s)
        if delay is None:
            self._next_start = None
            return (f"the API's process cannot be started again: {self.policy.failures} "
                    f"failures in a row, the last: {self._ended}")
        self._next_start, self._delay = now + delay, delay
        return None

    def stop(self, timeout_s: float = 15.0) -> None:
        """End the event streams and requests in hand, then the process."""
        self._next_start = None
        if self._conn is None:
            return
        with contextlib.suppress(OSError):
            self._conn.send("stop")
        _end(self.process, self._conn, timeout_s)
        self._conn = None


def _end(process: Any, conn: Connection, timeout_s: float) -> None:
    """Wait for `process` to end (its pipe reads end-of-file: the process's exit code
    comes from the fork server, which may be gone), kill it if it does not, reap it."""
    with contextlib.suppress(OSError):
        if not conn.poll(timeout_s) and process.pid is not None:
            with contextlib.suppress(ProcessLookupError):
                os.kill(process.pid, signal.SIGKILL)
    conn.close()
    process.join(5)


def _serve(conn: Connection, db: str, address: RpcAddress, settings: Settings,
           log_level: str) -> None:
    """The API's process: serve until `up` says stop, or is gone."""
    # What the fork server imported (every module) is never garbage: kept out of the
    # collector, as the coordinator does (Coordinator.start), so no full collection walks
    # it, and its pages stay shared with the fork server's.
    gc.freeze()
    gc.set_threshold(50_000, 50, 100)
    logging.basicConfig(level=log_level.upper(), format=_LOG_FORMAT)
    # Ctrl-C reaches the terminal's whole process group; `up` then stops this process
    signal.signal(signal.SIGINT, signal.SIG_IGN)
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
