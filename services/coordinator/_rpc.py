"""Calls and events between two processes of one machine: the coordinator's and the API's.

`plumeforge up` serves its REST API from a process of its own, so a request never
waits for the coordinator's interpreter lock (docs/measurements/api-load.md). That
process reads the store itself; what only the coordinator knows or does (submitting
and controlling runs, its workers' live state, its events) comes over this channel.

:class:`RpcServer` listens on a Unix socket (mode 0600 in a private folder) that only a
client holding its random ``authkey`` may use (``multiprocessing.connection``'s HMAC
handshake). Each client thread gets a connection of its own, so slow calls (a pause
waits for its run loop) do not hold up the others; the server has a thread per
connection. A call is ``(target, method, args, kwargs)``; only the methods listed for a
target can be called. An event connection gets every coordinator event of the kinds
it asked for, pickled, as they happen, and the server's status (what the coordinator
knows of its workers) a few times a second, so reading it never waits for the other
process.
"""

from __future__ import annotations

import contextlib
import logging
import os
import queue
import socket
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from multiprocessing.connection import Client, Connection, Listener
from pathlib import Path
from typing import Any

__all__ = ["STATUS", "RpcAddress", "RpcClient", "RpcError", "RpcServer"]

log = logging.getLogger("plumeforge.rpc")

STATUS = "_status"  # the kind of the server's pushed status on an event connection
Subscribe = Callable[[int], "queue.Queue[tuple[str, dict[str, Any]]]"]
Unsubscribe = Callable[["queue.Queue[tuple[str, dict[str, Any]]]"], None]


class RpcError(RuntimeError):
    """The other process cannot be reached, or a call's answer could not be sent."""


class RpcAddress:
    """Where a server listens and the key its clients must hold (made before either
    process starts, so the API's process can be forked first)."""

    def __init__(self) -> None:
        self.folder = Path(tempfile.mkdtemp(prefix="plumeforge-rpc-"))  # mode 0700
        self.path = str(self.folder / "rpc.sock")
        self.authkey = os.urandom(32)

    def remove(self) -> None:
        with contextlib.suppress(OSError):
            os.unlink(self.path)
        with contextlib.suppress(OSError):
            self.folder.rmdir()


class RpcServer:
    """Serve `targets` (name → (object, allowed method names)) and the events of
    `subscribe`/`unsubscribe` at `address`, from daemon threads, until :meth:`close`."""

    def __init__(self, address: RpcAddress, targets: dict[str, tuple[object, frozenset[str]]],
                 subscribe: Subscribe, unsubscribe: Unsubscribe,
                 status: Callable[[], Any] | None = None, status_every_s: float = 0.25,
                 status_before: frozenset[str] = frozenset()) -> None:
        self.address = address
        self.targets = targets
        self._subscribe, self._unsubscribe = subscribe, unsubscribe
        self._status, self._status_every_s = status, status_every_s
        self._status_before = status_before
        self._listener = Listener(address.path, "AF_UNIX", authkey=address.authkey)
        os.chmod(address.path, 0o600)
        self._closed = threading.Event()
        self._connections: set[Connection] = set()
        self._lock = threading.Lock()
        threading.Thread(target=self._accept, name="rpc-accept", daemon=True).start()

    def close(self) -> None:
        self._closed.set()
        # closing a socket does not wake a thread blocked on it: one last connection ends
        # the accept thread's wait, and a shutdown the reads of the connection threads
        with contextlib.suppress(OSError), socket.socket(socket.AF_UNIX) as wake:
            wake.connect(self.address.path)
        self._listener.close()
        with self._lock:
            connections = list(self._connections)
        for conn in connections:
            with contextlib.suppress(OSError), socket.fromfd(
                    conn.fileno(), socket.AF_UNIX, socket.SOCK_STREAM) as sock:
                sock.shutdown(socket.SHUT_RDWR)
            with contextlib.suppress(OSError):
                conn.close()
        self.address.remove()

    def _accept(self) -> None:
        while not self._closed.is_set():
            try:
                conn = self._listener.accept()
            except Exception:  # a client without the key, or one that hung up at once
                if self._closed.is_set():
                    return
                log.warning("rpc: refused a connection", exc_info=True)
                continue
            with self._lock:
                self._connections.add(conn)
            threading.Thread(target=self._serve, args=(conn,), name="rpc", daemon=True).start()

    def _serve(self, conn: Connection) -> None:
        try:
            kind, kinds = conn.recv()  # what the connection is for
            if kind == "events":
                self._events(conn, frozenset(kinds))
            else:
                self._calls(conn)
        except (EOFError, OSError):  # the client went away
            pass
        except Exception:  # a closed connection read on, a message that does not unpickle
            if not self._closed.is_set():
                log.warning("rpc: a connection failed", exc_info=True)
        finally:
            with self._lock:
                self._connections.discard(conn)
            with contextlib.suppress(OSError):
                conn.close()

    def _calls(self, conn: Connection) -> None:
        while True:
            target, method, args, kwargs = conn.recv()
            obj, allowed = self.targets.get(target, (None, frozenset()))
            if obj is None or method not in allowed:
                conn.send(("err", RpcError(f"{target}.{method} cannot be called")))
                continue
            try:
                answer: tuple[str, Any] = ("ok", getattr(obj, method)(*args, **kwargs))
            except Exception as err:  # the caller gets it, as if it had called in-process
                answer = ("err", err)
            try:
                conn.send(answer)
            except (EOFError, OSError):
                raise
            except Exception as err:  # an answer or an error that does not pickle
                conn.send(("err", RpcError(f"{target}.{method}: {type(err).__name__}: {err}")))

    def _events(self, conn: Connection, kinds: frozenset[str]) -> None:
        """The events of `kinds`; with a `status`, also ``(STATUS, status())`` every
        `status_every_s` and right before each event of `status_before` (so a client that
        sees such an event already holds the status that follows it)."""
        source = self._subscribe(10_000)
        sent = 0.0
        try:
            while not self._closed.is_set():
                try:
                    kind, data = source.get(timeout=self._status_every_s)
                except queue.Empty:
                    kind, data = "", {}
                if self._status is not None and (
                        kind in self._status_before
                        or time.monotonic() - sent >= self._status_every_s):
                    conn.send((STATUS, self._status()))
                    sent = time.monotonic()
                if kind in kinds:
                    try:
                        conn.send((kind, data))
                    except (EOFError, OSError):
                        raise
                    except Exception:  # an event that does not pickle: that event only
                        log.warning("rpc: event %s not sent", kind, exc_info=True)
        finally:
            self._unsubscribe(source)


class RpcClient:
    """Calls into an :class:`RpcServer` from any thread (a connection per thread)."""

    def __init__(self, address: RpcAddress, connect_timeout_s: float = 60.0) -> None:
        self.address = address
        self.connect_timeout_s = connect_timeout_s
        self._local = threading.local()

    def _connect(self, kind: str, kinds: tuple[str, ...] = ()) -> Connection:
        """A new connection for calls or events; the server may still be starting (the
        API's process is forked before the coordinator is made), so a missing socket is
        tried again for a while."""
        end = time.monotonic() + self.connect_timeout_s
        while True:
            try:
                conn = Client(self.address.path, "AF_UNIX", authkey=self.address.authkey)
                conn.send((kind, list(kinds)))
                return conn
            except (FileNotFoundError, ConnectionRefusedError) as err:
                if time.monotonic() > end:
                    raise RpcError(f"the coordinator's process does not answer at "
                                   f"{self.address.path}: {err}") from None
                time.sleep(0.05)
            except (EOFError, OSError) as err:  # it hung up in the handshake (closing)
                raise RpcError(f"the coordinator's process hung up: {err!r}") from None

    def call(self, target: str, method: str, *args: Any, **kwargs: Any) -> Any:
        conn = getattr(self._local, "conn", None)
        if conn is None:
            conn = self._local.conn = self._connect("calls")
        try:
            conn.send((target, method, args, kwargs))
            status, value = conn.recv()
        except (EOFError, OSError) as err:
            self._local.conn = None
            raise RpcError(f"the coordinator's process went away ({target}.{method}): "
                           f"{err or type(err).__name__}") from None
        if status == "err":
            raise value
        return value

    def events(self, kinds: tuple[str, ...]) -> Iterator[tuple[str, dict[str, Any]]]:
        """Every event of `kinds` from now on, until the server goes away."""
        conn = self._connect("events", kinds)
        try:
            while True:
                try:
                    yield conn.recv()
                except (EOFError, OSError):
                    return
        finally:
            with contextlib.suppress(OSError):
                conn.close()
